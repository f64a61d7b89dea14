"""An independent rigid-body model of a robot description, built with Pinocchio (the oracle)."""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from controllers.description.robot import Robot, Transform


def se3(tf: Transform) -> pin.SE3:
    return pin.SE3(tf.rotation.R, np.array(tf.translation, dtype=float))


def build(robot: Robot) -> pin.Model:
    """Joint k is a revolute z joint whose frame is {C_k} at q = 0 and {A_k} when turned."""
    model = pin.Model()
    model.gravity.linear = -robot.g  # Pinocchio's gravity is the acceleration, ours the upward load
    parent, to_B = 0, se3(robot.base)
    for mod in robot.modules:
        to_C = to_B * se3(mod.B_U_C)
        jid = model.addJoint(parent, pin.JointModelRZ(), to_C, mod.name)
        for link, joint, placement in ((mod.link_b, parent, to_C), (mod.link_a, jid, pin.SE3.Identity())):
            inertia = pin.Inertia(link.mass, np.array(link.com, dtype=float), link.inertia.matrix)
            model.appendBodyToJoint(joint, inertia, placement)
        parent, to_B = jid, se3(mod.A_U_T) * se3(mod.T_U_Bnext)
    model.armature = np.zeros(model.nv)  # the rotor inertia is added explicitly where a test needs it
    return model
