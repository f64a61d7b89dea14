"""Virtual stability bookkeeping (paper §3): accompanying functions and virtual power flows."""
from __future__ import annotations

import numpy as np


def nu_link(M, Vr, V, theta, theta_hat, rho) -> float:
    """ν_A or ν_C: ½ΔVᵀ M ΔV + ½ Σ (θ_γ − θ̂_γ)²/ρ_γ   (37), (38)"""
    dV = Vr - V
    return 0.5 * dV @ M @ dV + 0.5 * np.sum((theta - theta_hat) ** 2 / rho)


def nu_joint(I_m, qdot_r, qdot, I_m_hat, rho_m, d, d_hat, rho_d) -> float:
    """ν_k = ½ I_m (q̇_r − q̇)² + ½ (I_m − Î_m)²/ρ_m + ½ (d − d̂)²/ρ_d   (39)"""
    return 0.5 * I_m * (qdot_r - qdot) ** 2 + 0.5 * (I_m - I_m_hat) ** 2 / rho_m + 0.5 * (d - d_hat) ** 2 / rho_d


def virtual_power(Vr, V, Fr, F):
    """p = (Vr − V)ᵀ (Fr − F) at an interface, (41) and (42); rows are modules."""
    return np.einsum("...i,...i->...", Vr - V, Fr - F)


def interface_forces(chain, robot, q, qdot, qddot):
    """The true interface forces (23)–(25) of the motion (q, q̇, q̈), from the links' true net forces
    (14), (15) with the measured ω."""
    from . import kinematics as kin
    from .description.rigid_body import link_dynamics
    from .description.spatial import Rz

    V = kin.velocities(chain, q, qdot)
    dC, dA = kin.required_accelerations(chain, q, qdot, qddot, V.C)  # with q̈, the true accelerations
    C_g = kin.gravity_in_C(chain, q)
    F_A, F_C = [], []
    for k, m in enumerate(robot.modules):
        a, b = m.link_a, m.link_b
        F_A.append(link_dynamics(a.mass, np.array(a.com), a.inertia.matrix, dA[k], V.A[k], V.A[k][3:], Rz(q[k]).T @ C_g[k]))
        F_C.append(link_dynamics(b.mass, np.array(b.com), b.inertia.matrix, dC[k], V.C[k], V.C[k][3:], C_g[k]))
    return kin.forces(chain, q, np.array(F_A), np.array(F_C))


def virtual_power_flows(chain, robot, lam, q_A, qd, qd_dot, A_Fstar_r, C_Fstar_r, q, qdot, qddot):
    """p_B and p_T of every module, (41), (42): required velocities from A's samples by (1)–(7),
    required forces from C by (20)–(22), against the true motion (q, q̇, q̈) and its interface forces."""
    from . import kinematics as kin

    qdot_r = kin.required_joint_velocity(qd, qd_dot, q_A, lam)
    Vr, V = kin.velocities(chain, q_A, qdot_r), kin.velocities(chain, q, qdot)
    Fr = kin.forces(chain, q_A, A_Fstar_r, C_Fstar_r)
    F = interface_forces(chain, robot, q, qdot, qddot)
    return virtual_power(Vr.B, V.B, Fr.B, F.B), virtual_power(Vr.T, V.T, Fr.T, F.T)
