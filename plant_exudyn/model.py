"""The Exudyn model of the arm: a minimal-coordinate kinematic tree, optionally with drive compliance
(the variant's part: variants.py).

Rigid: one ``NodeGenericODE2`` holds the joint angles q; an ``ObjectKinematicTree`` carries the
links; an ``ObjectGenericODE2`` on the same node adds the reflected rotor inertia N²J_m; the joint
torque minus the disturbance enters through ``jointForceVector``, viscous friction through the
tree's D-control terms, and Coulomb friction F_c tanh(q̇/ε) through a symbolic (C++) user function of
a ``CoordinateSpringDamperExt`` to ground, per joint: the paper's joint model (27).

Compliant: a second ``NodeGenericODE2`` holds the reflected motor angles θ = θ_m/N (inertia N²J_m,
which keeps the connector Jacobians exact), with the motor torque, disturbance and friction; per
joint a ``CoordinateSpringDamperExt`` from q_k to θ_k is the flexspline: the catalog's piecewise
stiffness (a symbolic user function; plain stiffness when K1 = K2 = K3) and damping. A drive with
hysteresis or a transmission error is instead a term of one ``ObjectGenericODE2`` on both nodes
whose symbolic force function sees θ_k itself (variants.py).
"""
from __future__ import annotations

import contextlib
import io
import sys
from dataclasses import dataclass

import numpy as np

from controllers.description.robot import HarmonicDrive, Robot
from controllers.description.tree import tree_data

sys.exudynFast = True  # the build without range checks: 18–27 % faster (field notes)
with contextlib.redirect_stdout(io.StringIO()):  # it announces itself on stdout
    import exudyn as exu
from exudyn.advancedUtilities import CreateSymbolicUserFunction  # noqa: E402
from exudyn.itemInterface import (MarkerNodeCoordinate, NodeGenericODE2, NodePointGround,  # noqa: E402
                                  ObjectConnectorCoordinateSpringDamperExt, ObjectKinematicTree)

esym = exu.symbolic


def _coulomb(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset, velocityOffset,
             dynamicFrictionForce, staticFrictionOffsetForce, exponentialDecayStatic, viscousFrictionFactor,
             frictionProportionalZone):
    """F_c tanh(v/ε): F_c travels as dynamicFrictionForce, ε as frictionProportionalZone."""
    return dynamicFrictionForce * esym.tanh(velocity / frictionProportionalZone)


def catalog_torque(hd: HarmonicDrive, phi):
    """HarmonicDrive.spring_torque in Exudyn's symbolic algebra (compiled into the user functions); a
    linear law stays one product."""
    K1, K2, K3, T1, T2 = hd.K1, hd.K2, hd.K3, hd.T1, hd.T2
    if K1 == K2 == K3:
        return K1 * phi
    phi1, phi2 = hd.phi1, hd.phi2
    a = esym.abs(phi)
    T = esym.IfThenElse(a <= phi1, K1 * a, esym.IfThenElse(a <= phi2, T1 + K2 * (a - phi1), T2 + K3 * (a - phi2)))
    return esym.sign(phi) * T


def flexspline_torque_function(hd: HarmonicDrive):
    """The piecewise stiffness law of HarmonicDrive.spring_torque, plus damping, as a user function."""

    def flexspline(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset, velocityOffset,
                   dynamicFrictionForce, staticFrictionOffsetForce, exponentialDecayStatic, viscousFrictionFactor,
                   frictionProportionalZone):
        return catalog_torque(hd, displacement) + damping * velocity

    return flexspline


@dataclass
class Model:
    """Handles of the built Exudyn system."""

    SC: object
    mbs: object
    tree: object  # ObjectKinematicTree
    rotor: object  # ObjectGenericODE2 carrying N²J_m and the joint torque of the variant's motor side
    force: tuple  # (object, parameter name) the joint torque command goes into
    springs: list  # the drives' connectors (compliant: the flexsplines)
    sliders: object  # the hysteresis sliders' memory (variants.Sliders), or None
    keep_alive: list  # symbolic user functions must outlive the system


def build(robot: Robot, variant, friction: bool) -> Model:
    """The arm in Exudyn: the kinematic tree on the link angles, and what the variant (variants.py)
    adds — the motor side the torque acts on, the drives between them."""
    n = robot.n
    td = tree_data(robot)
    joints = [m.joint for m in robot.modules]
    I_m = np.array([j.I_m for j in joints])
    b = np.array([j.viscous for j in joints]) if friction else np.zeros(n)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    zeros = [0.0] * n
    link_node = mbs.AddNode(NodeGenericODE2(referenceCoordinates=zeros, initialCoordinates=zeros,
                                            initialCoordinates_t=zeros, numberOfODE2Coordinates=n))
    tree = mbs.AddObject(ObjectKinematicTree(
        nodeNumber=link_node, jointTypes=[exu.JointType.RevoluteZ] * n, linkParents=list(range(-1, n - 1)),
        jointTransformations=exu.Matrix3DList(td.rotations), jointOffsets=exu.Vector3DList(td.offsets),
        linkInertiasCOM=exu.Matrix3DList(td.inertias), linkCOMs=exu.Vector3DList(td.coms), linkMasses=td.masses,
        gravity=list(-robot.g), baseOffset=[0.0, 0.0, 0.0], jointForceVector=zeros,
        # D-control with zero velocity offset is viscous friction −b q̇
        jointPControlVector=zeros, jointDControlVector=variant.tree_damping(b),
        jointPositionOffsetVector=zeros, jointVelocityOffsetVector=zeros))
    rotor, friction_node, motor_node = variant.add_motor_side(mbs, link_node, I_m, b)
    keep_alive: list = []
    if friction and any(j.coulomb > 0 for j in joints):
        ground = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=mbs.AddNode(NodePointGround()), coordinate=0))
        uf = CreateSymbolicUserFunction(mbs, _coulomb, "springForceUserFunction",
                                        itemTypeName="ObjectConnectorCoordinateSpringDamperExt")
        keep_alive.append(uf)
        for k, j in enumerate(joints):
            if j.coulomb > 0:
                mk = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=friction_node, coordinate=k))
                mbs.AddObject(ObjectConnectorCoordinateSpringDamperExt(
                    markerNumbers=[ground, mk], dynamicFrictionForce=j.coulomb,
                    frictionProportionalZone=j.coulomb_smoothing, springForceUserFunction=uf))
    springs, sliders = variant.add_drives(mbs, link_node, motor_node, keep_alive)
    # the torque acts where the rotor is: the tree's joints (rigid) or the motor node (compliant)
    force = (tree, "jointForceVector") if motor_node is None else (rotor, "forceVector")
    mbs.Assemble()
    return Model(SC, mbs, tree, rotor, force, springs, sliders, keep_alive)
