"""The plant's variants: rigid joints, or harmonic drives with flexspline compliance.

A variant owns what differs between them — its coordinates (how Exudyn's state vector splits
into link and motor angles), what it adds to the Exudyn model (the motor side, the flexsplines),
its drives' stiffness (for the step's stability bound) and their torque and energy (for the
outputs). Plant and the log's writer hold one and never ask which it is; a variant pickles (it
keeps the robot's data, not Exudyn's handles)."""
from __future__ import annotations

import numpy as np

from controllers.description.robot import Robot

from .model import flexspline_torque_function  # first: it loads Exudyn's fast build, quietly
from exudyn.advancedUtilities import CreateSymbolicUserFunction  # noqa: E402
from exudyn.itemInterface import (MarkerNodeCoordinate, NodeGenericODE2,  # noqa: E402
                                  ObjectConnectorCoordinateSpringDamperExt, ObjectGenericODE2)


class Rigid:
    """One coordinate per joint, the link angle q; the rotor turns with the link (θ = q)."""

    name = "rigid"

    def __init__(self, robot: Robot, friction: bool):
        self.n = robot.n

    @property
    def coordinates(self) -> int:
        return self.n

    def split(self, x, v):
        """q, q̇, θ, θ̇ from Exudyn's coordinates and rates."""
        return x, v, x, v

    def join(self, q, qdot, theta, theta_dot):
        return np.asarray(q, dtype=float), np.asarray(qdot, dtype=float)

    def wound_up(self, q0, load) -> np.ndarray:
        """θ at rest at q0 under the joint load: nothing to wind."""
        return q0

    def tree_damping(self, b: np.ndarray) -> list:
        """Viscous friction −b q̇ as the tree's D-control (on the link: there is no motor side)."""
        return list(b)

    def add_motor_side(self, mbs, link_node, I_m, b):
        """The reflected rotor inertia on the joint coordinate: (the object the torque acts on and its
        parameter, the node friction acts on, the motor node)."""
        n = self.n
        rotor = mbs.AddObject(ObjectGenericODE2(
            nodeNumbers=[link_node], massMatrix=np.diag(I_m), stiffnessMatrix=np.zeros((n, n)),
            dampingMatrix=np.zeros((n, n)), forceVector=[0.0] * n))
        return rotor, link_node, None

    def add_drives(self, mbs, link_node, motor_node, keep_alive) -> list:
        return []

    def coupling(self) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness and damping between the coordinates, linearised at their stiffest (n × n)."""
        return np.zeros((self.n, self.n)), np.zeros((self.n, self.n))

    def drives(self, phi, phidot) -> tuple[np.ndarray, float]:
        """The torque each drive transmits at a wind-up φ, and their energy: none."""
        return np.zeros_like(phi), 0.0


class Compliant(Rigid):
    """A second coordinate per joint, the reflected motor angle θ = θ_m/N (inertia N²J_m, the motor
    torque, friction and disturbance), tied to the link by the flexspline: the catalog's piecewise
    stiffness and damping (the latter with friction on)."""

    name = "compliant"

    def __init__(self, robot: Robot, friction: bool):
        super().__init__(robot, friction)
        for m in robot.modules:
            if m.harmonic_drive is None:
                raise ValueError(f"module '{m.name}' has no harmonic_drive data; the compliant plant needs it")
        self.hds = [m.harmonic_drive for m in robot.modules]
        self.damping = np.array([hd.damping if friction else 0.0 for hd in self.hds])

    @property
    def coordinates(self) -> int:
        return 2 * self.n

    def split(self, x, v):
        n = self.n
        return x[:n], v[:n], x[n:], v[n:]

    def join(self, q, qdot, theta, theta_dot):
        return np.concatenate([q, theta]), np.concatenate([qdot, theta_dot])

    def wound_up(self, q0, load) -> np.ndarray:
        """θ = q0 + φ: each flexspline wound up to carry its joint's load at rest."""
        return q0 + np.array([hd.deflection(t) for hd, t in zip(self.hds, load)])

    def tree_damping(self, b: np.ndarray) -> list:
        return [0.0] * self.n  # friction acts on the motor side

    def add_motor_side(self, mbs, link_node, I_m, b):
        n, zeros = self.n, [0.0] * self.n
        motor_node = mbs.AddNode(NodeGenericODE2(referenceCoordinates=zeros, initialCoordinates=zeros,
                                                 initialCoordinates_t=zeros, numberOfODE2Coordinates=n))
        rotor = mbs.AddObject(ObjectGenericODE2(
            nodeNumbers=[motor_node], massMatrix=np.diag(I_m), stiffnessMatrix=np.zeros((n, n)),
            dampingMatrix=np.diag(b), forceVector=zeros))
        return rotor, motor_node, motor_node

    def add_drives(self, mbs, link_node, motor_node, keep_alive) -> list:
        springs = []
        for k, hd in enumerate(self.hds):
            extra = {}
            if not hd.K1 == hd.K2 == hd.K3:  # plain stiffness where the law is linear
                uf = CreateSymbolicUserFunction(mbs, flexspline_torque_function(hd), "springForceUserFunction",
                                                itemTypeName="ObjectConnectorCoordinateSpringDamperExt")
                keep_alive.append(uf)
                extra["springForceUserFunction"] = uf
            m_link = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=link_node, coordinate=k))
            m_motor = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=motor_node, coordinate=k))
            # deflection φ = θ_k − q_k; the connector pulls θ back and drives the link
            springs.append(mbs.AddObject(ObjectConnectorCoordinateSpringDamperExt(
                markerNumbers=[m_link, m_motor], stiffness=hd.K1, damping=float(self.damping[k]), **extra)))
        return springs

    def coupling(self) -> tuple[np.ndarray, np.ndarray]:
        k = np.diag([max(hd.K1, hd.K2, hd.K3) for hd in self.hds])
        c = np.diag(self.damping)
        return np.block([[k, -k], [-k, k]]), np.block([[c, -c], [-c, c]])

    def drives(self, phi, phidot) -> tuple[np.ndarray, float]:
        torque = np.array([hd.spring_torque(p) + c * v for hd, p, c, v in zip(self.hds, phi, self.damping, phidot)])
        return torque, float(sum(hd.spring_energy(p) for hd, p in zip(self.hds, phi)))


VARIANTS = {cls.name: cls for cls in (Rigid, Compliant)}
