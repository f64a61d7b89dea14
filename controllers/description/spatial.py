"""6-D vector algebra of VDC (spec §1): linear part first, force/moment transforms ``U``.

``AUB`` maps forces from {B} to {A} (``AF = AUB BF``) and its transpose maps velocities the other
way (``BV = AUB^T AV``). A frame pair is stored as (ARB, ArAB): the rotation from {B} to {A} and
the origin of {B} in {A}.
"""
from __future__ import annotations

import numpy as np

z_tau = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])  # zτ: the joint axis as a 6-D direction
_z_hat = np.array([0.0, 0.0, 1.0])


def cross(a, b) -> np.ndarray:
    """a × b of two 3-vectors with np.cross's arithmetic (a1 b2 − a2 b1, …: the same numbers) without
    its axis handling, which made it ~40 % of the log writer's power flows."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def skew(r: np.ndarray) -> np.ndarray:
    """(r×): skew(r) @ b == cross(r, b)."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def Rz(q: float) -> np.ndarray:
    c, s = np.cos(q), np.sin(q)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def U(R: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Force/moment transformation AUB from ARB and ArAB (Zhu's (2.65))."""
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, :3] = skew(r) @ R
    out[3:, 3:] = R
    return out


def U_joint(q: float) -> np.ndarray:
    """C_kU_A_k for a rotation q about the common z axis of two frames with a common origin."""
    return U(Rz(q), np.zeros(3))


def dU_joint_T_times(q: float, qdot: float, V: np.ndarray) -> np.ndarray:
    """d/dt(C_kU_A_k^T) V = −q̇ diag(ẑ×, ẑ×) C_kU_A_k^T V (spec §5.1)."""
    W = U_joint(q).T @ V
    return -qdot * np.concatenate([cross(_z_hat, W[:3]), cross(_z_hat, W[3:])])


def rotation_from_rpy(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def rpy_from_rotation(R: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) with rotation_from_rpy(rpy) = R; at pitch ±π/2, roll 0."""
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if np.hypot(R[0, 0], R[1, 0]) < 1e-12:
        return np.array([0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])])
    return np.array([np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])])


def segment(p0, p1) -> tuple[np.ndarray, np.ndarray, float]:
    """A body standing on its z axis (a cylinder) from p0 to p1: its centre, the rotation that turns
    z onto p1 − p0, and its length."""
    p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    d = p1 - p0
    length = float(np.linalg.norm(d))
    if length == 0:
        return 0.5 * (p0 + p1), np.eye(3), 0.0
    u = d / length
    axis, c = cross(_z_hat, u), float(u @ _z_hat)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:  # along z: no turn, or half a turn about x
        return 0.5 * (p0 + p1), np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0]), length
    K = skew(axis / s)
    return 0.5 * (p0 + p1), np.eye(3) + s * K + (1 - c) * K @ K, length  # Rodrigues
