"""Desired joint trajectories: samples of q_d, q̇_d, q̈_d at a time t (a scalar: arrays per joint;
a column of P times: (P, n) arrays, the same numbers row by row)."""
from __future__ import annotations

import numpy as np


def quintic(t, p0: float, pf: float, tf: float):
    """The paper's §4 profile 6Δ(t/t_f)^5 − 15Δ(t/t_f)^4 + 10Δ(t/t_f)^3 + p_0, held at p_f after t_f."""
    s = np.clip(np.asarray(t, dtype=float) / tf, 0.0, 1.0)
    moving = (np.asarray(t) >= 0) & (np.asarray(t) <= tf)
    d = pf - p0
    s2 = s * s  # products, not powers: numpy's vectorised pow differs from the scalar one in the last bit
    s3 = s2 * s
    s4 = s3 * s
    q = p0 + d * (10 * s3 - 15 * s4 + 6 * s4 * s)
    qd = np.where(moving, d * (30 * s2 - 60 * s3 + 30 * s4) / tf, 0.0)
    qdd = np.where(moving, d * (60 * s - 180 * s2 + 120 * s3) / (tf * tf), 0.0)
    return q, qd, qdd


def paper_experiment(t, n: int = 3, pf: float = 0.0785, tf: float = 1.0):
    """q_kd = k q_d for k = 1..n (paper §4); returns three (n,) arrays."""
    q, qd, qdd = quintic(t, 0.0, pf, tf)
    k = np.arange(1, n + 1, dtype=float)
    return k * q, k * qd, k * qdd


def quintic_blend(t, q0, q1, duration):
    """Rest-to-rest quintic from q0 to q1 over duration (arrays per joint), held outside [0, duration]."""
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    s, sd, sdd = quintic(t, 0.0, 1.0, duration)
    return q0 + (q1 - q0) * s, (q1 - q0) * sd, (q1 - q0) * sdd


def sinusoid(t, offset, amplitude, frequency, phase):
    """q = offset + A sin(2π f t + φ) per joint."""
    w = 2 * np.pi * np.asarray(frequency, dtype=float)
    arg = w * t + np.asarray(phase, dtype=float)
    A = np.asarray(amplitude, dtype=float)
    return np.asarray(offset, dtype=float) + A * np.sin(arg), A * w * np.cos(arg), -A * w * w * np.sin(arg)


def segments(t, start, waypoints, durations):
    """Quintic blends through waypoints: rest at each one, then hold the last."""
    t = np.asarray(t, dtype=float)
    last = np.asarray(waypoints[-1], dtype=float)
    zero = np.zeros(np.broadcast_shapes(t.shape, last.shape))
    q, qd, qdd = last + zero, zero, zero
    ends = np.cumsum(durations)
    points = [np.asarray(start, dtype=float)] + [np.asarray(w, dtype=float) for w in waypoints]
    for i in reversed(range(len(durations))):  # the first segment whose end is ahead of t
        t0 = ends[i - 1] if i else 0.0
        here = t < ends[i]
        qi, qdi, qddi = quintic_blend(t - t0, points[i], points[i + 1], durations[i])
        q, qd, qdd = np.where(here, qi, q), np.where(here, qdi, qd), np.where(here, qddi, qdd)
    return q, qd, qdd
