"""The robot as URDF, checked by Pinocchio reading it: its dynamics are ours (RNEA), its frames are
our kinematics, its joints carry our limits and friction; the log carries it, and the log's /tf
poses its links where the URDF's own kinematics put them."""
import sys
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoder
from mcap_ros2.decoder import DecoderFactory as Ros2Decoder
from tests.support.checks import PAPER_ROBOT
from tests.support.scenarios import scenario, write

from controllers import kinematics as kin
from controllers.description.robot import Robot, generated_robot, load_robot
from controllers.description.urdf import urdf
from controllers.reference import inverse_dynamics
from orchestrator import cli
from orchestrator.apps.arm_view import read_view, visuals, world_poses
from orchestrator.log.runlog import read_topics
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute


def seven_modules() -> Robot:
    """A generated 7-module arm with random rotations in every interface and a turned, moved base."""
    data = generated_robot(7, seed=11, twisted=True).model_dump()
    data["base"] = {"rotation": {"rpy": [0.4, -1.1, 2.5]}, "translation": [0.3, -0.2, 0.5]}
    data["modules"][2]["joint"]["torque_limit"] = 12.5
    return Robot.model_validate(data)


ROBOTS = {"paper": lambda: load_robot(PAPER_ROBOT), "seven": seven_modules}


@pytest.mark.parametrize("name", ROBOTS)
def test_pinocchio_reading_the_urdf_has_our_dynamics_kinematics_and_joint_data(name, rng):
    robot = ROBOTS[name]()
    model = pin.buildModelFromXML(urdf(robot))
    assert model.nq == robot.n and list(model.names)[1:] == [f"joint{k + 1}" for k in range(robot.n)]
    model.gravity.linear = -robot.g  # ours is the upward vector (spec §3), Pinocchio's the acceleration
    data = model.createData()
    I_m = np.array([m.joint.I_m for m in robot.modules])  # not a URDF quantity: added here as ours adds it
    chain = kin.Chain.from_robot(robot)
    for _ in range(20):
        q, qdot, qddot = rng.uniform(-np.pi, np.pi, robot.n), rng.normal(size=robot.n), rng.normal(size=robot.n)
        expected = inverse_dynamics(robot, q, qdot, qddot, chain)
        tau = pin.rnea(model, data, q, qdot, qddot) + I_m * qddot
        assert np.abs(tau - expected).max() <= 1e-12 * np.abs(expected).max()
        pin.framesForwardKinematics(model, data, q)
        poses = kin.frame_poses(chain, q)
        for k in range(robot.n):
            for frame, R, p in ((f"C{k + 1}", poses.R_C[k], poses.p_C[k]), (f"A{k + 1}", poses.R_A[k], poses.p_C[k])):
                placement = data.oMf[model.getFrameId(frame)]
                assert np.abs(placement.rotation - R).max() < 1e-12 and np.abs(placement.translation - p).max() < 1e-12
        tool = data.oMf[model.getFrameId(f"T{robot.n}")]
        assert np.abs(tool.translation - poses.p_T[-1]).max() < 1e-12
    joints = [m.joint for m in robot.modules]
    assert np.array_equal(model.lowerPositionLimit, [j.position_limits[0] for j in joints])
    assert np.array_equal(model.upperPositionLimit, [j.position_limits[1] for j in joints])
    assert np.array_equal(model.velocityLimit, [j.velocity_limit for j in joints])
    # no torque limit: no limit for a consumer that enforces one (never 0, which would hold the joint)
    assert np.array_equal(model.effortLimit, [sys.float_info.max if j.torque_limit is None else j.torque_limit
                                              for j in joints])
    assert np.array_equal(model.damping, [j.viscous for j in joints])
    assert np.array_equal(model.friction, [j.coulomb for j in joints])


def test_a_robot_name_with_xmls_special_characters_reads_back_as_written():
    for name in ('arm "A" & <B>', "it's\tmine\n", "plain"):
        robot = Robot.model_validate({**load_robot(PAPER_ROBOT).model_dump(), "name": name})
        assert ElementTree.fromstring(urdf(robot)).get("name") == name


def test_the_log_carries_the_urdf_and_its_tf_poses_the_links_as_the_urdf_does(tmp_path):
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.1)))
    out = tmp_path / "run.mcap"
    execute(sc, robot, out)
    description, tfs = None, []
    with open(out, "rb") as f:
        reader = make_reader(f, decoder_factories=[ProtobufDecoder(), Ros2Decoder()])
        attached = {a.name: a for a in reader.iter_attachments()}
        for schema, channel, message, decoded in reader.iter_decoded_messages(topics=["/robot_description", "/tf"]):
            if channel.topic == "/robot_description":
                assert schema.name == "std_msgs/msg/String" and message.log_time == 0
                description = decoded.data
            else:
                tfs.append((message.log_time, decoded))
    assert description == urdf(robot) == attached["robot.urdf"].data.decode()
    assert attached["robot.urdf"].media_type == "application/xml"
    model = pin.buildModelFromXML(description)
    data = model.createData()
    joints = read_topics(out)["/joints"]
    stamps = np.round(joints["t"] * 1e9).astype(int)
    assert len(tfs) >= 3
    for stamp, msg in tfs:  # the logged tree composed to the world frame, as a viewer does (arm_view)
        world = {link: pin.SE3(R, p) for link, (R, p) in world_poses(msg.transforms).items()}
        q = joints["q"][int(np.flatnonzero(stamps == stamp)[0])]
        pin.framesForwardKinematics(model, data, q)
        for link, pose in world.items():
            if link != "world":
                expected = data.oMf[model.getFrameId(link)]
                assert np.abs(pose.rotation - expected.rotation).max() < 1e-12, link
                assert np.abs(pose.translation - expected.translation).max() < 1e-12, link
        assert set(world) == {"world", *(f"{x}{k}" for x in "CA" for k in (1, 2, 3)), "T3"}


def test_vdcsim_robot_writes_the_urdf(tmp_path, capsys):
    out = tmp_path / "arm.urdf"
    assert cli.main(["robot", str(PAPER_ROBOT), "--urdf", str(out)]) == 0
    assert out.read_text() == urdf(load_robot(PAPER_ROBOT)) and f"URDF: {out}" in capsys.readouterr().out


def test_the_arm_figure_draws_the_urdfs_visuals_posed_by_the_logs_tf(tmp_path):
    """The headless view reads only the log: its cylinders are the URDF's (the links' shapes), its
    poses the /tf records; `vdcsim plot` draws it."""
    from controllers.description.spatial import segment
    from controllers.description.urdf import shapes

    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.05)))
    out = tmp_path / "run.mcap"
    execute(sc, robot, out)
    description, views = read_view(out)
    drawn = visuals(description)
    assert len(drawn) == len(shapes(robot)) == 3 * robot.n
    for (link, R, p, radius, length, rgba), s in zip(drawn, shapes(robot)):
        mid, R_s, length_s = segment(s.p0, s.p1)
        assert link == s.link and radius == s.diameter / 2 and rgba == s.rgba
        assert np.abs(R - R_s).max() < 1e-12 and np.abs(p - mid).max() < 1e-15 and length == max(length_s, 1e-3)
    assert [round(t, 9) for t, _ in views] == [0.0, 0.034]  # /tf at 30 Hz on the 1 ms period grid
    assert cli.main(["plot", str(out), "-o", str(tmp_path)]) == 0 and (tmp_path / "run_arm.png").exists()
