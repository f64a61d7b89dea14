"""Desired joint trajectories: samples of q_d, q̇_d, q̈_d at a time t."""
from __future__ import annotations

import numpy as np


def quintic(t, p0: float, pf: float, tf: float):
    """The paper's §4 profile 6Δ(t/t_f)^5 − 15Δ(t/t_f)^4 + 10Δ(t/t_f)^3 + p_0, held at p_f after t_f."""
    s = np.clip(np.asarray(t, dtype=float) / tf, 0.0, 1.0)
    moving = (np.asarray(t) >= 0) & (np.asarray(t) <= tf)
    d = pf - p0
    q = p0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    qd = np.where(moving, d * (30 * s**2 - 60 * s**3 + 30 * s**4) / tf, 0.0)
    qdd = np.where(moving, d * (60 * s - 180 * s**2 + 120 * s**3) / tf**2, 0.0)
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
    q0, t0 = np.asarray(start, dtype=float), 0.0
    for q1, d in zip(waypoints, durations):
        if t < t0 + d:
            return quintic_blend(t - t0, q0, q1, d)
        q0, t0 = np.asarray(q1, dtype=float), t0 + d
    zero = np.zeros_like(q0)
    return q0, zero, zero
