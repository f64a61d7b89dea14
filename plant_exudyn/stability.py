"""The largest step of Exudyn's RK44 that keeps the arm stable, from the robot's data alone: what a
scenario's check asks before a run, without building (or importing) Exudyn.

Stiff terms: the flexsplines (K at its largest segment plus the hysteresis spring, damping, the
rotor side scaled by g = 1 + N Σ i a_i, the steepest the transmission error makes the gear) and the
Coulomb friction, whose smooth sign acts near rest as a damper F_c/ε. The bound solves |R(hλ)| ≤ 1
for every eigenvalue λ of the arm linearised at q, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24.
"""
from __future__ import annotations

import numpy as np

from controllers.description.robot import Robot
from controllers.reference import joint_inertia

from .settings import PlantSettings


def coupling(robot: Robot, friction: bool) -> tuple[np.ndarray, np.ndarray]:
    """The drives' stiffness and damping between (q, θ), linearised at their stiffest (2n × 2n)."""
    hds, N = [m.harmonic_drive for m in robot.modules], np.array([m.joint.gear_ratio for m in robot.modules])
    k = np.array([max(hd.K1, hd.K2, hd.K3) + (hd.hysteresis_stiffness if hd.hysteresis else 0.0) for hd in hds])
    g = 1 + N * np.array([sum(h.order * h.amplitude for h in hd.transmission_error) for hd in hds])
    c = np.array([hd.damping if friction else 0.0 for hd in hds])

    def block(x):
        return np.block([[np.diag(x), -np.diag(g * x)], [-np.diag(g * x), np.diag(g * g * x)]])

    return block(k), block(c)


# The bounds worked out in this process, by the robot's data, what of the plant they depend on and q:
# a sweep checks every point's scenario, mostly of one arm.
_BOUNDS: dict[tuple, float] = {}
BOUNDS_KEPT = 64


def max_stable_step(robot: Robot, settings: PlantSettings, q) -> float:
    """The largest RK44 step that keeps the arm, linearised at the link angles q, stable (inf: none)."""
    key = (robot.model_dump_json(), settings.variant, settings.friction, tuple(np.asarray(q, dtype=float).tolist()))
    if (h := _BOUNDS.get(key)) is None:
        if len(_BOUNDS) >= BOUNDS_KEPT:
            _BOUNDS.pop(next(iter(_BOUNDS)))
        h = _BOUNDS[key] = _max_stable_step(robot, settings, q)
    return h


def _max_stable_step(robot: Robot, settings: PlantSettings, q) -> float:
    n, joints = robot.n, [m.joint for m in robot.modules]
    I_m = np.array([j.I_m for j in joints])
    M = joint_inertia(robot, np.asarray(q, dtype=float))
    if settings.variant == "compliant":
        M = np.block([[M - np.diag(I_m), np.zeros((n, n))], [np.zeros((n, n)), np.diag(I_m)]])
        K, C = coupling(robot, settings.friction)
    else:
        K, C = np.zeros((n, n)), np.zeros((n, n))
    m = M.shape[0]
    friction = np.array([(j.coulomb / j.coulomb_smoothing + j.viscous) if settings.friction else 0.0 for j in joints])
    C[-n:, -n:] += np.diag(friction)  # on the rotor: q (rigid) or θ (compliant)
    Minv = np.linalg.inv(M)
    lam = np.linalg.eigvals(np.block([[np.zeros((m, m)), np.eye(m)], [-Minv @ K, -Minv @ C]]))
    lam = lam[np.abs(lam) > 1e-9]
    lam = np.minimum(lam.real, 0.0) + 1j * lam.imag  # Re λ ≤ 0 for SPD M and PSD K, C: drop round-off
    if lam.size == 0:
        return np.inf

    def stable(h):
        z = h * lam
        return np.all(np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) <= 1 + 1e-12)

    lo, hi = 0.0, 4.0 / np.abs(lam).max()
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def check_step(robot: Robot, settings: PlantSettings, q) -> None:
    """ValueError where the plant step is above RK44's stability limit at q."""
    if settings.solver == "RK44" and settings.step > (h := max_stable_step(robot, settings, q)):
        raise ValueError(f"the step {settings.step:g} s is above the RK44 stability limit {h:.3g} s "
                         "of this arm (stiffest drive or Coulomb smoothing); use a smaller step")
