"""With exact θ, q̇_r = q̇, q̈_r = q̈ and zero gains, (28) is the rigid arm's inverse dynamics."""
import numpy as np
import pinocchio as pin
import pytest
from tests.support.checks import PAPER_ROBOT, rel_err
from tests.support.pinocchio_model import build

from controllers import kinematics as kin
from controllers.description.spatial import Rz
from controllers.reference import inverse_dynamics
from controllers.description.robot import generated_robot, load_robot


@pytest.mark.parametrize("n", [1, 3, 7])
def test_vdc_torques_equal_pinocchio_rnea(n, rng):
    robot = generated_robot(n, seed=n, twisted=True)
    model = build(robot)
    data = model.createData()
    I_m = np.array([m.joint.I_m for m in robot.modules])
    chain = kin.Chain.from_robot(robot)
    for _ in range(20):
        q, qdot, qddot = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(scale=5, size=n)
        expected = pin.rnea(model, data, q, qdot, qddot) + I_m * qddot
        assert rel_err(inverse_dynamics(robot, q, qdot, qddot, chain), expected) <= 1e-10


def test_paper_robot_gravity_torques_match_pinocchio(rng):
    robot = load_robot(PAPER_ROBOT)
    model = build(robot)
    q = rng.uniform(-1, 1, robot.n)
    expected = pin.computeGeneralizedGravity(model, model.createData(), q)
    assert rel_err(inverse_dynamics(robot, q, np.zeros(3), np.zeros(3)), expected) <= 1e-10


def test_forward_kinematics_matches_pinocchio(rng):
    robot = generated_robot(7, seed=3, twisted=True)
    model = build(robot)
    data = model.createData()
    q = rng.uniform(-np.pi, np.pi, robot.n)
    pin.forwardKinematics(model, data, q)
    poses = kin.frame_poses(kin.Chain.from_robot(robot), q)
    for k in range(robot.n):
        # Pinocchio's joint k frame is {A_k} = {C_k} turned by q_k about z
        assert np.allclose(poses.R_C[k] @ Rz(q[k]), data.oMi[k + 1].rotation, atol=1e-13)
        assert np.allclose(poses.R_A[k], data.oMi[k + 1].rotation, atol=1e-13)
        assert np.allclose(poses.p_C[k], data.oMi[k + 1].translation, atol=1e-13)


@pytest.mark.parametrize("n", [1, 3, 7])
def test_true_interface_forces_equal_pinocchios_joint_forces(n, rng):
    """(23)–(25) from the true motion, as the log's power flows use them, against Pinocchio's RNEA:
    A_kF is the force the joint transmits to the rest of the arm (data.f, in the joint's frame {A_k}),
    B_kF what module k takes at its input: link b's net force plus A_kF, carried to {B_k}."""
    from controllers.stability import interface_forces
    from tests.support.pinocchio_model import se3

    robot = generated_robot(n, seed=40 + n, twisted=True)
    chain = kin.Chain.from_robot(robot)
    model = build(robot)
    data = model.createData()
    for _ in range(10):
        q, qdot, qddot = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(scale=5, size=n)
        F = interface_forces(chain, robot, q, qdot, qddot)
        pin.rnea(model, data, q, qdot, qddot)
        scale = max(np.abs(F.A).max(), 1.0)
        for k, mod in enumerate(robot.modules):
            f_A = data.f[k + 1]  # linear part first, like ours (spec §1)
            assert np.abs(F.A[k] - f_A.vector).max() <= 1e-10 * scale, k
            assert F.A[k] @ np.array([0, 0, 0, 0, 0, 1.0]) == pytest.approx(data.tau[k], abs=1e-10 * scale)
            # link b rides on the parent joint (the base for module 1): its net force there
            to_B = se3(robot.base) if k == 0 else se3(robot.modules[k - 1].A_U_T) * se3(robot.modules[k - 1].T_U_Bnext)
            to_C = to_B * se3(mod.B_U_C)
            b = mod.link_b
            inertia = to_C.act(pin.Inertia(b.mass, np.array(b.com, dtype=float), b.inertia.matrix))
            v, a = data.v[k], data.a_gf[k]  # a_gf: with gravity as an upward acceleration of the frame
            f_b = inertia * a + v.cross(inertia * v)
            to_A = to_C * pin.SE3(pin.utils.rotate("z", q[k]), np.zeros(3))
            B_F = to_B.actInv(f_b + to_A.act(f_A))
            assert np.abs(F.B[k] - B_F.vector).max() <= 1e-10 * max(np.abs(F.B).max(), 1.0), k
