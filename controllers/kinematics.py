"""The master node's computations (paper §2.3, steps 2 and 6; spec §4, §5.1).

Arrays are indexed by module: ``C_V[k]`` is C_kV (6,), ``U_BC[k]`` is B_kU_C_k (6×6). The base is
fixed (B_1V = 0) and the tip is free (T_nF = 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .description.robot import Robot
from .description.spatial import Rz, U_joint, dU_joint_T_times, z_tau


@dataclass(frozen=True)
class Chain:
    """The constant geometry of the chain, taken from the robot description."""

    U_BC: np.ndarray  # (n,6,6) B_kU_C_k
    U_AT: np.ndarray  # (n,6,6) A_kU_T_k
    U_TB: np.ndarray  # (n,6,6) T_kU_B(k+1); the last one is the tip interface
    R_IB1: np.ndarray  # (3,3) base orientation IRB_1
    p_IB1: np.ndarray  # (3,) base position
    g: np.ndarray  # (3,) Ig

    @classmethod
    def from_robot(cls, robot: Robot) -> "Chain":
        mods = robot.modules
        return cls(
            U_BC=np.array([m.B_U_C.U for m in mods]),
            U_AT=np.array([m.A_U_T.U for m in mods]),
            U_TB=np.array([m.T_U_Bnext.U for m in mods]),
            R_IB1=robot.base.rotation.R.copy(),
            p_IB1=np.array(robot.base.translation, dtype=float),
            g=robot.g,
        )

    @property
    def n(self) -> int:
        return len(self.U_BC)


@dataclass(frozen=True)
class ChainVelocities:
    B: np.ndarray  # (n,6) B_kV
    C: np.ndarray  # (n,6) C_kV
    A: np.ndarray  # (n,6) A_kV
    T: np.ndarray  # (n,6) T_kV


@dataclass(frozen=True)
class ChainForces:
    A: np.ndarray  # (n,6) A_kF
    B: np.ndarray  # (n,6) B_kF
    T: np.ndarray  # (n,6) T_kF


def required_joint_velocity(qd, qd_dot, q, lam):
    """q̇_kr = q̇_kd + λ(q_kd − q_k)   (1)"""
    return qd_dot + lam * (qd - q)


def required_joint_acceleration(qd_dot, qd_ddot, qdot, lam):
    """q̈_kr = q̈_kd + λ(q̇_kd − q̇_k)   (spec §5.1, the derivative of (1))"""
    return qd_ddot + lam * (qd_dot - qdot)


def velocities(chain: Chain, q, rate) -> ChainVelocities:
    """(2)–(4) with rate = q̇, or (5)–(7) with rate = q̇_r; A_kV from (8)/(9). B_1V = 0."""
    n = chain.n
    B, C, A, T = (np.zeros((n, 6)) for _ in range(4))
    B_k = np.zeros(6)
    for k in range(n):
        B[k] = B_k
        C[k] = chain.U_BC[k].T @ B_k  # (2), (5)
        A[k] = U_joint(q[k]).T @ C[k] + z_tau * rate[k]  # (8), (9)
        T[k] = chain.U_AT[k].T @ A[k]  # (3), (6): C_kU_T_k^T C_kV + A_kU_T_k^T zτ q̇_k
        B_k = chain.U_TB[k].T @ T[k]  # (4), (7)
    return ChainVelocities(B, C, A, T)


def required_accelerations(chain: Chain, q, qdot, qddot_r, C_Vr) -> tuple[np.ndarray, np.ndarray]:
    """d/dt(C_kVr) and d/dt(A_kVr), the exact derivative of (5)–(7) (spec §5.1).

    The frames turn with the measured q̇_k, so q̇_k (not q̇_kr) multiplies the frame-rate term.
    """
    n = chain.n
    dC, dA = np.zeros((n, 6)), np.zeros((n, 6))
    dB_k = np.zeros(6)
    for k in range(n):
        dC[k] = chain.U_BC[k].T @ dB_k
        dA[k] = link_required_acceleration(q[k], qdot[k], qddot_r[k], C_Vr[k], dC[k])
        dB_k = chain.U_TB[k].T @ (chain.U_AT[k].T @ dA[k])
    return dC, dA


def link_required_acceleration(q_k, qdot_k, qddot_rk, C_Vr_k, dC_Vr_k):
    """d/dt(A_kVr) = zτ q̈_kr + C_kU_A_k^T d/dt(C_kVr) − q̇_k diag(ẑ×, ẑ×) C_kU_A_k^T C_kVr."""
    return z_tau * qddot_rk + U_joint(q_k).T @ dC_Vr_k + dU_joint_T_times(q_k, qdot_k, C_Vr_k)


@dataclass(frozen=True)
class FramePoses:
    """Poses in {I}: rotation IR_X (n,3,3) and origin Ip_X (n,3) of {C_k} (= origin of {A_k}) and {T_k}."""

    R_C: np.ndarray
    p_C: np.ndarray
    R_A: np.ndarray
    R_T: np.ndarray
    p_T: np.ndarray


def frame_poses(chain: Chain, q) -> FramePoses:
    """Forward kinematics of every module's frames, for energies, logs and visualisation."""
    n = chain.n
    R_C, R_A, R_T = np.zeros((n, 3, 3)), np.zeros((n, 3, 3)), np.zeros((n, 3, 3))
    p_C, p_T = np.zeros((n, 3)), np.zeros((n, 3))
    R, p = chain.R_IB1, chain.p_IB1
    for k in range(n):
        R_C[k], p_C[k] = R @ chain.U_BC[k][:3, :3], p + R @ _origin(chain.U_BC[k])
        R_A[k] = R_C[k] @ Rz(q[k])
        R_T[k], p_T[k] = R_A[k] @ chain.U_AT[k][:3, :3], p_C[k] + R_A[k] @ _origin(chain.U_AT[k])
        R, p = R_T[k] @ chain.U_TB[k][:3, :3], p_T[k] + R_T[k] @ _origin(chain.U_TB[k])
    return FramePoses(R_C, p_C, R_A, R_T, p_T)


def _origin(AUB: np.ndarray) -> np.ndarray:
    """ArAB from AUB: the lower-left block is (r×) ARB."""
    S = AUB[3:, :3] @ AUB[:3, :3].T
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def gravity_in_C(chain: Chain, q) -> np.ndarray:
    """C_kR_I g for every module (n,3), as Communication B carries it."""
    return np.einsum("kji,j->ki", frame_poses(chain, q).R_C, chain.g)


def forces(chain: Chain, q, A_Fstar, C_Fstar) -> ChainForces:
    """(20)–(22) with the required net forces, or (23)–(25) with the true ones; T_nF = 0."""
    n = chain.n
    A, B, T = np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 6))
    T_k = np.zeros(6)
    for k in range(n - 1, -1, -1):
        T[k] = T_k
        A[k] = A_Fstar[k] + chain.U_AT[k] @ T_k  # (20)
        B[k] = chain.U_BC[k] @ (C_Fstar[k] + U_joint(q[k]) @ A[k])  # (21): B_kU_A_k = B_kU_C_k C_kU_A_k
        if k > 0:
            T_k = chain.U_TB[k - 1] @ B[k]  # (22)
    return ChainForces(A, B, T)


def joint_torque_shares(A_F) -> np.ndarray:
    """τ_ak = zτ^T A_kF_r   (26)"""
    return A_F @ z_tau
