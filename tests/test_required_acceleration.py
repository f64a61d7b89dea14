"""The exact required accelerations of spec §5.1 against a central difference of (5)–(7)."""
import numpy as np
import pytest

from controllers import kinematics as kin
from controllers import module_control as mc
from controllers.description.robot import generated_robot

LAM = 30.0


def trajectory(t, n):
    """A smooth measured motion and a smooth desired one that it does not follow exactly."""
    k = np.arange(1, n + 1)
    q = 0.7 * np.sin(1.3 * k * t + k)
    qdot = 0.7 * 1.3 * k * np.cos(1.3 * k * t + k)
    qd = 0.5 * np.sin(0.9 * t + 0.3 * k) + 0.1
    qd_dot = 0.45 * np.cos(0.9 * t + 0.3 * k)
    qd_ddot = -0.405 * np.sin(0.9 * t + 0.3 * k)
    return q, qdot, qd, qd_dot, qd_ddot


def required(chain, t):
    q, qdot, qd, qd_dot, _ = trajectory(t, chain.n)
    return kin.velocities(chain, q, kin.required_joint_velocity(qd, qd_dot, q, LAM))


@pytest.mark.parametrize("n", [1, 3, 7])
def test_exact_required_accelerations_equal_finite_differences(n):
    chain = kin.Chain.from_robot(generated_robot(n, seed=10 + n, twisted=True))
    h = 1e-5
    for t in np.linspace(0.0, 3.0, 7):
        q, qdot, qd, qd_dot, qd_ddot = trajectory(t, n)
        qddot_r = kin.required_joint_acceleration(qd_dot, qd_ddot, qdot, LAM)
        Vr = required(chain, t)
        dC, dA = kin.required_accelerations(chain, q, qdot, qddot_r, Vr.C)
        fd_C = (required(chain, t + h).C - required(chain, t - h).C) / (2 * h)
        fd_A = (required(chain, t + h).A - required(chain, t - h).A) / (2 * h)
        scale = np.abs(fd_A).max()
        assert np.abs(dC - fd_C).max() <= 1e-6 * scale
        assert np.abs(dA - fd_A).max() <= 1e-6 * scale
        # the slave's own d/dt(A_kVr) from what B carries is the same quantity
        for k in range(n):
            assert np.allclose(kin.link_required_acceleration(q[k], qdot[k], qddot_r[k], Vr.C[k], dC[k]), dA[k], atol=1e-13)


def test_frame_rate_term_uses_the_measured_joint_rate():
    """Using q̇_r instead of q̇ in the last term of §5.1 is wrong: the difference shows."""
    chain = kin.Chain.from_robot(generated_robot(3, seed=5, twisted=True))
    t, h = 0.4, 1e-5
    q, qdot, qd, qd_dot, qd_ddot = trajectory(t, 3)
    qdot_r = kin.required_joint_velocity(qd, qd_dot, q, LAM)
    qddot_r = kin.required_joint_acceleration(qd_dot, qd_ddot, qdot, LAM)
    Vr = required(chain, t)
    fd_A = (required(chain, t + h).A - required(chain, t - h).A) / (2 * h)
    _, wrong = kin.required_accelerations(chain, q, qdot_r, qddot_r, Vr.C)
    assert np.abs(wrong - fd_A).max() > 1e-2 * np.abs(fd_A).max()


def test_desired_extrapolation_is_exact_for_a_quadratic():
    B = mc.BMessage(0.0, np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(3), qd=0.2, qd_dot=-0.5, qd_ddot=3.0)
    qd, qd_dot, qd_ddot = mc.desired_at(B, 0.01)
    assert (qd, qd_dot, qd_ddot) == pytest.approx((0.2 - 0.005 + 1.5e-4, -0.5 + 0.03, 3.0), rel=1e-15)
