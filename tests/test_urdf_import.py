"""Robots read from URDF: real arms (example-robot-data's UR5 and Panda) converted and checked by
Pinocchio reading the original file — its RNEA and ABA are our inverse and forward dynamics, its
link placements our kinematics; what a URDF cannot be converted from is refused by name; the
paper's motion on both arms stays within 1e-4 rad with gains derived by one rule, which serves an
arm it was not tuned on."""
from __future__ import annotations

from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from tests.support.cli import vdcsim

from controllers import kinematics as kin
from controllers.description.from_urdf import convert
from controllers.description.robot import Robot, generated_robot, load_robot
from controllers.reference import inverse_dynamics
from orchestrator.log.runlog import read_topics
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute
from plant_exudyn.plant import Plant
from plant_exudyn.settings import PlantSettings

ROOT = Path(__file__).resolve().parent.parent
ARMS = {"ur5": "robots/ur_description/urdf/ur5_robot.urdf", "panda": "robots/panda_description/urdf/panda.urdf"}


def shipped(name: str) -> Path:
    """A URDF of example-robot-data, found in its distribution's file list."""
    files = [f for f in metadata.distribution("example-robot-data").files if f.as_posix().endswith(ARMS[name])]
    return Path(files[0].locate())


def pinocchio_of(path: Path, robot: Robot) -> pin.Model:
    """The original URDF in Pinocchio, what lies beyond the arm's tip locked at 0 (as the converter
    carries it), the reflected rotor inertias as armature, our upward gravity as its acceleration."""
    model = pin.buildModelFromUrdf(str(path))
    ours = [m.name for m in robot.modules]
    locked = [model.getJointId(name) for name in list(model.names)[1:] if name not in ours]
    if locked:
        model = pin.buildReducedModel(model, locked, pin.neutral(model))
    assert list(model.names)[1:] == ours
    model.gravity.linear = -robot.g
    model.armature = np.array([m.joint.I_m for m in robot.modules])
    return model


@pytest.mark.parametrize("arm", ARMS)
def test_pinocchio_on_the_original_urdf_has_our_dynamics_and_kinematics(arm, rng):
    path = shipped(arm)
    robot = Robot.model_validate(convert(path).data)
    assert robot.n == {"ur5": 6, "panda": 7}[arm]
    model = pinocchio_of(path, robot)
    data = model.createData()
    plant = Plant(robot, PlantSettings(friction=False, disturbance=False))
    chain = kin.Chain.from_robot(robot)
    for _ in range(20):
        q, qdot, qddot = rng.uniform(-np.pi, np.pi, robot.n), rng.normal(size=robot.n), rng.normal(size=robot.n)
        tau = pin.rnea(model, data, q, qdot, qddot)  # armature included: the rotors' N² J_m q̈
        assert np.abs(inverse_dynamics(robot, q, qdot, qddot, chain) - tau).max() <= 1e-10 * np.abs(tau).max()
        torque = rng.normal(scale=10, size=robot.n)
        expected = pin.aba(model, data, q, qdot, np.clip(torque, -robot.torque_limits, robot.torque_limits))  # effort
        assert np.abs(plant.accelerations(q, qdot, torque) - expected).max() <= 1e-10 * np.abs(expected).max()
        pin.framesForwardKinematics(model, data, q)
        poses = kin.frame_poses(chain, q)
        for k, joint in enumerate(model.names[1:]):  # {T_k} is the URDF frame of the link joint k turns
            placement = data.oMi[model.getJointId(joint)]
            assert np.abs(placement.translation - poses.p_T[k]).max() < 1e-12
            turned = placement.rotation.T @ poses.R_T[k]  # the joint's frame and its child link's agree at q
            assert np.abs(turned - np.eye(3)).max() < 1e-12


def test_the_converted_joints_carry_the_urdfs_limits_and_the_drives_scaled_to_their_effort():
    conv = convert(shipped("ur5"), drives={"gear_ratio": 50.0, "rotor_inertia": 1e-4, "rated_torque": 25.0,
                                          "harmonic_drive": {"K1": 1e4, "K2": 2e4, "K3": 3e4, "T1": 2.0, "T2": 5.0}})
    robot = Robot.model_validate(conv.data)
    shoulder, wrist = robot.modules[1], robot.modules[4]
    assert shoulder.joint.torque_limit == 150.0 and wrist.joint.torque_limit == 28.0  # the URDF's efforts
    assert shoulder.joint.velocity_limit == 3.15 and shoulder.joint.position_limits == [-6.28318530718, 6.28318530718]
    assert shoulder.joint.gear_ratio == 50.0 and shoulder.joint.rotor_inertia == pytest.approx(1e-4 * 150 / 25)
    assert wrist.harmonic_drive.K1 == pytest.approx(1e4 * 28 / 25) and wrist.harmonic_drive.T2 == pytest.approx(5 * 28 / 25)
    # one entry per joint: the others get the default, and the conversion says so
    conv = convert(shipped("ur5"), drives={"elbow_joint": {"gear_ratio": 160.0, "rotor_inertia": 2e-5}})
    robot = Robot.model_validate(conv.data)
    assert robot.modules[2].joint.gear_ratio == 160.0 and robot.modules[0].joint.gear_ratio == 100.0
    assert any("drives of shoulder_pan_joint, shoulder_lift_joint, wrist_1_joint" in n and "default" in n
               for n in conv.notes), conv.notes


ARM = """<robot name="toy">
  <link name="base"><inertial><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="l1"><inertial><origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/><mass value="1.5"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.015"/></inertial>
    <visual><geometry><mesh filename="package://nowhere/l1.dae"/></geometry></visual></link>
  {l1_extra}
  <link name="l2"><inertial><origin xyz="0.15 0 0"/><mass value="1"/><inertia ixx="0.005" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.1 0.01 0"/><mass value="0.5"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit effort="40" lower="-2" upper="2" velocity="3"/><dynamics damping="0.1" friction="0.2"/></joint>
  <joint name="j2" type="{j2}"><parent link="{j2_parent}"/><child link="l2"/><origin xyz="0 0.05 0.3" rpy="1.5708 0 0"/>
    <axis xyz="0 1 0"/><limit effort="30" lower="-2" upper="2" velocity="3"/></joint>
  <joint name="j3" type="{j3}"><parent link="l2"/><child link="l3"/><origin xyz="0.3 0 0"/><axis xyz="0.6 0 -0.8"/>
    <limit effort="20" lower="-3" upper="3" velocity="4"/></joint>
  {joints}
</robot>"""


BRANCH = ('<link name="side"/><joint name="branch" type="revolute"><parent link="l1"/><child link="side"/>'
          '<axis xyz="0 0 1"/><limit effort="1" velocity="1"/></joint>')


def toy(tmp_path, name="toy.urdf", j2="revolute", j3="revolute", j2_parent="l1", l1_extra="", joints="") -> Path:
    path = tmp_path / name
    path.write_text(ARM.format(j2=j2, j3=j3, j2_parent=j2_parent, l1_extra=l1_extra, joints=joints))
    return path


def test_a_link_split_by_a_fixed_joint_is_one_body_and_missing_meshes_do_not_matter(tmp_path, rng):
    """l1 as two links joined by a fixed joint (half the mass on each side, j2 hanging off the second)
    converts to the dynamics Pinocchio reads off that URDF (an oblique axis too); a continuous joint
    has no position limits to speak of."""
    split = toy(tmp_path, "split.urdf", j2_parent="l1b", l1_extra="""
  <link name="l1b"><inertial><origin xyz="0.02 0 0.05"/><mass value="0.7"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.003"/></inertial></link>""",
                joints='<joint name="f" type="fixed"><parent link="l1"/><child link="l1b"/><origin xyz="0 0 0.1" rpy="0 0 0.4"/></joint>')
    for path in (toy(tmp_path), split):
        conv = convert(path)
        robot = Robot.model_validate(conv.data)
        assert robot.n == 3 and robot.modules[2].joint.position_limits == [-3.0, 3.0]
        assert robot.modules[0].joint.viscous == 0.1 and robot.modules[0].joint.coulomb == 0.2
        model = pinocchio_of(path, robot)
        data = model.createData()
        for _ in range(10):
            q, qdot, qddot = rng.uniform(-np.pi, np.pi, 3), rng.normal(size=3), rng.normal(size=3)
            tau = pin.rnea(model, data, q, qdot, qddot)
            assert np.abs(inverse_dynamics(robot, q, qdot, qddot) - tau).max() <= 1e-10 * np.abs(tau).max()
    assert any("l1b merged" in n for n in convert(split).notes)
    continuous = Robot.model_validate(convert(toy(tmp_path, "c.urdf", j3="continuous")).data)
    assert continuous.modules[2].joint.position_limits == [-1e3, 1e3]


@pytest.mark.parametrize("change, flags, message", [
    ({"j2": "prismatic"}, [], "joint 'j2' is a prismatic joint"),
    ({"j2": "floating"}, [], "joint 'j2' is a floating joint"),
    ({"joints": BRANCH}, [], "link 'l1' branches into joints j2, branch: name the arm's end with --tip"),
    ({"joints": BRANCH}, ["--tip", "l3"], "joint 'branch' (revolute) leaves the chain at link 'l1': a branch"),
    ({"joints": '<joint name="loop" type="revolute"><parent link="base"/><child link="l2"/><axis xyz="0 0 1"/>'
                '<limit effort="1" velocity="1"/></joint>'}, [], "link 'l2' is the child of joints 'j2' and 'loop': a closed chain"),
    ({"l1_extra": '<link name="empty"/>', "j2_parent": "empty",
      "joints": '<joint name="e" type="revolute"><parent link="l1"/><child link="empty"/><axis xyz="0 0 1"/>'
                '<limit effort="1" velocity="1"/></joint>'}, [], "the body after joint 'e' has no mass"),
    ({}, ["--tip", "nowhere"], "--tip 'nowhere': no such link"),
    ({"joints": '<joint name="bad" type="revolute"><parent link="l3"/><child link="base2"/><axis xyz="0 0 one"/></joint>'
                '<link name="base2"/>'}, [], "joint 'bad': axis '0 0 one' is not 3 numbers"),
    ({}, ["--base", "l2", "--tip", "l1"], "--tip 'l1' is not below --base 'l2'"),
])
def test_what_cannot_be_converted_is_refused_by_name(tmp_path, change, flags, message):
    path = toy(tmp_path, **change)
    run = vdcsim("robot", "--from-urdf", path, *flags, "-o", tmp_path / "arm.yaml")
    assert run.returncode == 2 and message in run.stderr and "Traceback" not in run.stderr, run.stderr
    assert not (tmp_path / "arm.yaml").exists()


def test_from_urdf_writes_a_robot_file_a_scenario_runs_and_a_robot_file_may_name_the_urdf(tmp_path):
    path = toy(tmp_path)
    run = vdcsim("robot", "--from-urdf", path, "--tip", "l3", "-o", tmp_path / "toy.yaml", "--duration", "0.1")
    assert run.returncode == 0, run.stderr
    assert "default" in run.stderr and (tmp_path / "toy.yaml").read_text().startswith("# vdcsim robot --from-urdf")
    written = load_robot(tmp_path / "toy.yaml")
    (tmp_path / "named.yaml").write_text(yaml.safe_dump({"robot": {"urdf": "toy.urdf", "tip": "l3"}}))
    assert load_robot(tmp_path / "named.yaml").model_dump() == written.model_dump()  # the urdf: form, the same
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "extends": str(ROOT / "scenarios" / "paper_3module.yaml"), "robot": "named.yaml", "duration": 0.2}))
    assert vdcsim("run", tmp_path / "s.yaml", "-o", tmp_path / "s.mcap", "-q").returncode == 0
    again = vdcsim("robot", "--from-urdf", path, "-o", ROOT / "scenarios" / "robots" / "paper_3module.yaml")
    assert again.returncode == 2 and "not replaced" in again.stderr  # a robot file written by hand is an input
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump({"robot": {"urdf": {"package": "no-such-dist", "file": "a.urdf"}}}))
    run = vdcsim("robot", tmp_path / "bad.yaml")
    assert run.returncode == 2 and "'no-such-dist' is not installed" in run.stderr, run.stderr


def test_a_robot_files_drives_are_checked_where_they_are_written(tmp_path):
    toy(tmp_path)
    (tmp_path / "arm.yaml").write_text("robot:\n  urdf: toy.urdf\n  drives:\n    j2: {gear_ratio: -5}\n")
    run = vdcsim("robot", tmp_path / "arm.yaml")
    assert run.returncode == 2 and "arm.yaml:3: drives: j2: gear_ratio: -5: expected a positive number" in run.stderr, \
        run.stderr
    (tmp_path / "arm.yaml").write_text("robot:\n  urdf: toy.urdf\n  drives:\n    j9: {gear_ratio: 50}\n")
    run = vdcsim("robot", tmp_path / "arm.yaml")
    assert run.returncode == 2 and "'j9' is neither a drive key" in run.stderr and "j1, j2, j3" in run.stderr, run.stderr


def max_errors(scenario: Path, tmp_path, overrides=()) -> np.ndarray:
    sc, robot = load_scenario(scenario, list(overrides))
    execute(sc, robot, tmp_path / "run.mcap")
    return np.abs(read_topics(tmp_path / "run.mcap")["/joints"]["error"]).max(axis=0)


@pytest.mark.parametrize("scenario", ["ur5", "panda"])
def test_the_papers_motion_on_real_arms_stays_within_1e_4_rad(scenario, tmp_path):
    """Rigid, ideal network, the adaptation starting 30 % off; the gains by the bandwidth rule."""
    errors = max_errors(ROOT / "scenarios" / f"{scenario}.yaml", tmp_path)
    assert np.all(errors <= 1e-4), errors


def test_the_gain_rule_serves_arms_it_was_not_tuned_on(tmp_path):
    """K_X = 1000 1/s × M_X (chosen on the UR5 and the Panda) on arms it never saw: the 5-module arm
    with twisted axes, and a generated 6-module arm (random interfaces, lighter towards the tip) on
    which the paper's fixed K leave the bound."""
    rule = ["controller.K_A={bandwidth: 1000}", "controller.K_C={bandwidth: 1000}"]
    assert np.all(max_errors(ROOT / "scenarios" / "arm_5module.yaml", tmp_path, rule) <= 1e-4)
    (tmp_path / "arm6.yaml").write_text(yaml.safe_dump({"robot": generated_robot(6, seed=5).model_dump(mode="json")}))
    six = tmp_path / "six.yaml"
    six.write_text(yaml.safe_dump({"extends": str(ROOT / "scenarios" / "paper_3module.yaml"), "robot": "arm6.yaml",
                                   "trajectory": {"type": "quintic", "start": 0.0, "duration": 1.0,
                                                  "end": [0.0785 * k for k in range(1, 7)]}}))
    assert np.all(max_errors(six, tmp_path, rule) <= 1e-4)
    assert max_errors(six, tmp_path).max() > 1e-4  # the paper's K: the rule's reason to be
