"""One VDC control cycle of the whole arm, composed from the master's and the slaves' blocks."""
from __future__ import annotations

import numpy as np

from . import kinematics as kin
from . import module_control as mc
from .robot import Robot


def communication_B(chain: kin.Chain, lam: float, q, qdot, qd, qd_dot, qd_ddot) -> list[mc.BMessage]:
    """Step 2 after Communication A: (1)–(7), §5.1 and C_kR_I g, packed per slave (step 3)."""
    qdot_r = kin.required_joint_velocity(qd, qd_dot, q, lam)  # (1)
    qddot_r = kin.required_joint_acceleration(qd_dot, qd_ddot, qdot, lam)
    V = kin.velocities(chain, q, qdot)  # (2)–(4)
    Vr = kin.velocities(chain, q, qdot_r)  # (5)–(7)
    dC_Vr, _ = kin.required_accelerations(chain, q, qdot, qddot_r, Vr.C)
    C_g = kin.gravity_in_C(chain, q)
    return [mc.BMessage(qdot_r[k], V.C[k], Vr.C[k], dC_Vr[k], C_g[k], qd[k], qd_dot[k], qd_ddot[k])
            for k in range(chain.n)]


def communication_D(chain: kin.Chain, q, A_Fstar_r, C_Fstar_r) -> np.ndarray:
    """Step 6 after Communication C: (20)–(22) from the tip, then τ_ak (26)."""
    return kin.joint_torque_shares(kin.forces(chain, q, np.asarray(A_Fstar_r), np.asarray(C_Fstar_r)).A)


def exact_estimates(robot: Robot) -> list[mc.Estimates]:
    """The true θ_A, θ_C, I_m and d of every module."""
    return [mc.Estimates(m.link_a.theta, m.link_b.theta, m.joint.I_m, m.joint.disturbance) for m in robot.modules]


def inverse_dynamics(robot: Robot, q, qdot, qddot, chain: kin.Chain | None = None) -> np.ndarray:
    """τ of (28) with exact θ, q̇_r = q̇, q̈_r = q̈ and zero gains: the rigid arm's inverse dynamics
    with the reflected rotor inertia, without friction and disturbance."""
    chain = chain or kin.Chain.from_robot(robot)
    gains = mc.Gains(np.zeros((6, 6)), np.zeros((6, 6)), 0.0, 0.0)
    est = [mc.Estimates(e.theta_A, e.theta_C, e.I_m, 0.0) for e in exact_estimates(robot)]
    B = communication_B(chain, 0.0, q, qdot, q, qdot, qddot)
    steps = [mc.link_step(q[k], qdot[k], B[k], est[k], gains) for k in range(robot.n)]
    tau_a = communication_D(chain, q, [s.A_Fstar_r for s in steps], [s.C_Fstar_r for s in steps])
    tau_star = [mc.joint_command(q[k], qdot[k], q[k], qdot[k], qddot[k], est[k], gains, mc.Friction())[0]
                for k in range(robot.n)]
    return mc.joint_torque(np.array(tau_star), tau_a)
