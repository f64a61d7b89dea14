"""The transmission error's map from a calibration run's log: each joint's measured θ − q_link at
every tick (/sensors, logged with `logging.sensors: true`) is the flexspline's wind-up less the
gear's kinematic error, φ − e(N θ). Fitted by linear least squares in the motor angle's domain as
−Σ_i (c_i sin(i N θ) + d_i cos(i N θ)) plus a Legendre polynomial in θ — the wind-up the pose and
the motion's torques cause, smooth in θ where the joint turns one way slowly (the drive's modes far
above the error's frequencies: `scenarios/paper_3module_te_calibration.yaml`). a_i sin(i N θ + p_i)
with a_i = hypot(c_i, d_i), p_i = atan2(d_i, c_i): the harmonics
`controller.compliance.transmission_error.harmonics` takes."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre

from controllers.description.robot import Robot
from controllers.description.yamlio import InputError, Problem
from orchestrator.log.runlog import read_topics, scenario_of

ORDERS = (1, 2)  # the harmonics catalogs name: once and twice per wave-generator turn
DEGREE = 8  # of the polynomial in θ that takes the wind-up
LEAST_SAMPLES = 1000  # sensor records in the window
LEAST_TURNS = 4.0  # wave-generator turns below which orders 1 and 2 are not told from the polynomial


@dataclass(frozen=True)
class JointMap:
    harmonics: list[tuple[int, float, float]]  # (order, a_i rad at the link, p_i rad)
    residual: float  # RMS of θ − q_link the fit leaves, rad
    turns: float  # wave-generator turns the joint made


def fit(theta: np.ndarray, q_link: np.ndarray, N: float, orders=ORDERS, degree: int = DEGREE) -> JointMap:
    """One joint's map from its motor (link side) and link encoders' angles."""
    x, y = N * theta, theta - q_link
    span = theta.max() - theta.min()
    u = 2 * (theta - theta.min()) / span - 1 if span > 0 else np.zeros_like(theta)
    columns = [f(i * x) for i in orders for f in (np.sin, np.cos)]
    A = np.column_stack(columns + [legendre.legvander(u, degree)])
    c, *_ = np.linalg.lstsq(A, y, rcond=None)
    out = [(int(i), float(np.hypot(c[2 * j], c[2 * j + 1])), float(np.arctan2(-c[2 * j + 1], -c[2 * j])))
           for j, i in enumerate(orders)]  # y holds −e: the phase of −(c sin + d cos)
    return JointMap(out, float(np.sqrt(np.mean((y - A @ c) ** 2))), float(N * span / (2 * np.pi)))


def of_log(path, orders=ORDERS, degree: int = DEGREE, start: float | None = None,
           end: float | None = None) -> list[JointMap]:
    """Every joint's map from a run's log, over [start, end] s (default: the whole run)."""
    topics = read_topics(path)
    if "/sensors" not in topics:
        raise InputError([Problem(str(path), None, "/sensors", "no sensor records: run the calibration with "
                                                               "logging.sensors: true")])
    robot = Robot.model_validate(scenario_of(path)["robot"])
    s = topics["/sensors"]
    sel = (s["t"] >= (start if start is not None else -np.inf)) & (s["t"] <= (end if end is not None else np.inf))
    if sel.sum() < LEAST_SAMPLES:
        raise InputError([Problem(str(path), None, "--start/--end", f"{sel.sum()} sensor records in the window "
                                  f"({s['t'][0]:.3g} to {s['t'][-1]:.3g} s logged); a fit needs {LEAST_SAMPLES}")])
    if not np.any(s["q"][sel] - s["q_link"][sel]):
        raise InputError([Problem(str(path), None, "/sensors", "θ − q_link is zero throughout: a rigid plant has "
                                                               "neither a wind-up nor a transmission error to fit")])
    out = []
    for k, mod in enumerate(robot.modules):
        m = fit(s["q"][sel, k], s["q_link"][sel, k], mod.joint.gear_ratio, orders, degree)
        if m.turns < LEAST_TURNS:
            raise InputError([Problem(str(path), None, "/sensors", f"joint {k + 1} turned its wave generator "
                                      f"{m.turns:.2f} times in the window; a map needs at least {LEAST_TURNS:g} "
                                      "(a slow calibration motion of the joint, one way)")])
        out.append(m)
    return out


def scenario_fragment(maps: list[JointMap]) -> dict:
    """The map as the scenario's keys."""
    return {"controller": {"compliance": {"transmission_error": {"harmonics": [
        [{"order": i, "amplitude": float(f"{a:.4g}"), "phase": float(f"{p:.4f}")} for i, a, p in m.harmonics]
        for m in maps]}}}}
