"""With exact θ, q̇_r = q̇, q̈_r = q̈ and zero gains, (28) is the rigid arm's inverse dynamics."""
import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_ROBOT, rel_err
from pinocchio_model import build

from controllers import kinematics as kin
from controllers.spatial import Rz
from controllers.reference import inverse_dynamics
from controllers.robot import generated_robot, load_robot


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
