"""The robot description as URDF, and the simple shapes that draw it.

Links are named after the frames of spec §2, so that a viewer poses them from the log's /tf:
``C<k>`` is module k's link b (frame {C_k}: inertial data of link b), ``A<k>`` its link a (frame
{A_k}), ``T<n>`` the tool flange, ``world`` the inertial frame {I}. Joint ``joint<k>`` is the
revolute joint about z of {C_k} (C_kR_A_k = Rz(q_k)); the constant transforms are fixed joints:
``world`` → ``C1`` is IU_B1·B_1U_C_1 and ``A<k>`` → ``C<k+1>`` is A_kU_T_k·T_kU_B(k+1)·B(k+1)U_C(k+1).
URDF's inertia entries are the tensor's (ixy = −∫xy dm), as ours. Joint friction and damping go
into <dynamics>, the gear into a standard <transmission>; URDF has no place for the rotor inertia
and the flexspline, which stay in the robot YAML (an XML comment on each joint gives N²J_m).
"""
from __future__ import annotations

import html
import sys
from typing import NamedTuple

import numpy as np

from .robot import Robot, Transform
from .spatial import rpy_from_rotation, segment

HOUSING, TUBE, MOTOR = (0.35, 0.4, 0.45, 1.0), (0.75, 0.78, 0.8, 1.0), (0.9, 0.5, 0.1, 1.0)  # RGBA


class Shape(NamedTuple):
    """A cylinder from p0 to p1 in a link's frame."""

    link: str
    p0: tuple
    p1: tuple
    diameter: float  # m
    rgba: tuple


def shapes(robot: Robot) -> list[Shape]:
    """Each module drawn as cylinders: link b's housing from its input interface {B_k} to the joint
    with the motor across the joint axis, link a's tube from the joint to its output interface."""
    out = []
    for k, mod in enumerate(robot.modules, start=1):
        back = -mod.B_U_C.rotation.R.T @ np.array(mod.B_U_C.translation)  # {B_k}'s origin in {C_k}
        out += [Shape(f"C{k}", tuple(back), (0.0, 0.0, 0.0), 0.07, HOUSING),
                Shape(f"C{k}", (0.0, 0.0, -0.04), (0.0, 0.0, 0.04), 0.09, MOTOR),
                Shape(f"A{k}", (0.0, 0.0, 0.0), tuple(mod.A_U_T.translation), 0.06, TUBE)]
    return out


def _num(x) -> str:
    return repr(float(x) + 0.0)  # the shortest text that reads back as the same double (no "-0.0")


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def _origin(R: np.ndarray, p) -> str:
    return f'<origin xyz="{_vec(p)}" rpy="{_vec(rpy_from_rotation(R))}"/>'


def _compose(*tfs: Transform) -> tuple[np.ndarray, np.ndarray]:
    R, p = np.eye(3), np.zeros(3)
    for tf in tfs:
        p = p + R @ np.array(tf.translation, dtype=float)
        R = R @ tf.rotation.R
    return R, p


class Fixed(NamedTuple):
    """A constant transform of the tree: the pose of child in parent."""

    parent: str
    child: str
    R: np.ndarray
    p: np.ndarray


def fixed_joints(robot: Robot) -> list[Fixed]:
    """world → C1, A<k> → C<k+1>, A<n> → T<n>: with the joints C<k> → A<k> (Rz(q_k)), the whole tree."""
    mods, out = robot.modules, [Fixed("world", "C1", *_compose(robot.base, robot.modules[0].B_U_C))]
    for k in range(1, robot.n):
        out.append(Fixed(f"A{k}", f"C{k + 1}", *_compose(mods[k - 1].A_U_T, mods[k - 1].T_U_Bnext, mods[k].B_U_C)))
    return out + [Fixed(f"A{robot.n}", f"T{robot.n}", *_compose(mods[-1].A_U_T))]


# what xml.sax.saxutils.quoteattr writes for a name without quotes, without its import of urllib's
# HTTP client (~50 ms of every run's start: the run's log carries the arm's URDF)
_WHITESPACE = str.maketrans({"\n": "&#10;", "\r": "&#13;", "\t": "&#9;"})


def _quoted(value: str) -> str:
    """An XML attribute's value, quoted."""
    return '"' + html.escape(value, quote=True).translate(_WHITESPACE) + '"'


def _link(name: str, link=None, drawn: list[Shape] = ()) -> list[str]:
    out = [f"  <link name={_quoted(name)}>"]
    if link is not None:
        I = link.inertia
        out += ["    <inertial>", f"      <origin xyz=\"{_vec(link.com)}\" rpy=\"0 0 0\"/>",
                f"      <mass value=\"{_num(link.mass)}\"/>",
                f"      <inertia ixx=\"{_num(I.xx)}\" ixy=\"{_num(I.xy)}\" ixz=\"{_num(I.xz)}\" iyy=\"{_num(I.yy)}\" "
                f"iyz=\"{_num(I.yz)}\" izz=\"{_num(I.zz)}\"/>", "    </inertial>"]
    for i, s in enumerate(drawn):
        mid, R, length = segment(s.p0, s.p1)
        out += [f"    <visual name=\"{name}_{i}\">", f"      {_origin(R, mid)}",
                f"      <geometry><cylinder radius=\"{_num(s.diameter / 2)}\" length=\"{_num(max(length, 1e-3))}\"/>"
                "</geometry>",
                f"      <material name=\"{name}_{i}\"><color rgba=\"{_vec(s.rgba)}\"/></material>", "    </visual>"]
    return out + ["  </link>"]


def _fixed(f: Fixed) -> list[str]:
    return [f"  <joint name=\"{f.parent}_to_{f.child}\" type=\"fixed\">", f"    <parent link=\"{f.parent}\"/>",
            f"    <child link=\"{f.child}\"/>", f"    {_origin(f.R, f.p)}", "  </joint>"]


UNLIMITED_EFFORT = sys.float_info.max  # N m: a joint without a torque limit


def urdf(robot: Robot) -> str:
    """The arm as a URDF document (numbers written so that they read back exactly)."""
    drawn, fixed = shapes(robot), fixed_joints(robot)
    lines = ['<?xml version="1.0"?>', f"<robot name={_quoted(robot.name)}>",
             f"  <!-- vdcsim: {robot.n} modules; gravity (upward, m/s^2) {_vec(robot.g)} -->", *_link("world")]
    mods = robot.modules
    for k, mod in enumerate(mods, start=1):
        j = mod.joint
        lines += _link(f"C{k}", mod.link_b, [s for s in drawn if s.link == f"C{k}"])
        lines += _link(f"A{k}", mod.link_a, [s for s in drawn if s.link == f"A{k}"])
        lines += _fixed(fixed[k - 1])
        # URDF requires an effort on a revolute joint; without a torque limit the arm has none, and
        # the largest finite number says so to a consumer that enforces it (0 would lock the joint)
        effort = j.torque_limit if j.torque_limit is not None else UNLIMITED_EFFORT
        lines += [f"  <joint name=\"joint{k}\" type=\"revolute\">",
                  f"    <!-- rotor inertia reflected to the joint N^2 J_m = {_num(j.I_m)} kg m^2 (not a URDF quantity) -->",
                  f"    <parent link=\"C{k}\"/>", f"    <child link=\"A{k}\"/>", '    <origin xyz="0 0 0" rpy="0 0 0"/>',
                  '    <axis xyz="0 0 1"/>',
                  f"    <limit lower=\"{_num(j.position_limits[0])}\" upper=\"{_num(j.position_limits[1])}\" "
                  f"velocity=\"{_num(j.velocity_limit)}\" effort=\"{_num(effort)}\"/>",
                  f"    <dynamics damping=\"{_num(j.viscous)}\" friction=\"{_num(j.coulomb)}\"/>", "  </joint>",
                  f"  <transmission name=\"transmission{k}\">",
                  "    <type>transmission_interface/SimpleTransmission</type>",
                  f"    <joint name=\"joint{k}\"><hardwareInterface>hardware_interface/EffortJointInterface"
                  "</hardwareInterface></joint>",
                  f"    <actuator name=\"motor{k}\"><mechanicalReduction>{_num(j.gear_ratio)}</mechanicalReduction>"
                  "</actuator>", "  </transmission>"]
    lines += _link(f"T{robot.n}") + _fixed(fixed[-1])
    return "\n".join(lines + ["</robot>", ""])
