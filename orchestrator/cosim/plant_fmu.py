"""A co-simulation FMU in the place of the Exudyn plant: the same interface as plant_exudyn.Plant
(hold a torque, advance to a time, read the sensors, a snapshot for the log), its ports mapped by
the scenario's plant.fmu onto the exported plant's variable names (tau[k] in; q[k], qdot[k] out;
theta[k], theta_dot[k] where compliant; tau_s[k] and slider[k] where it has them).

The encoders (quantisation, motor or link side) are vdcsim's, applied to the FMU's outputs as to
the Exudyn arm's; the log's energies, drive torques and poses come from the robot file at the FMU's
state (the robot file gives the kinematics). An FMU gives no accelerations: no power flows."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.description.robot import Robot
from plant_exudyn.plant import OutputsModel, Snapshot
from plant_exudyn.sensors import Encoders
from plant_exudyn.variants import VARIANTS

from orchestrator.fmi.fmu import FMUError, FMUInstance
from orchestrator.fmi.portmap import resolve


@dataclass(frozen=True)
class FMUStepping:
    """As plant_exudyn.plant.Stepping, for the compiled loop (native/loop.c) to call the FMU's FMI
    functions: the coordinates x (q, then θ where compliant) and rates v as its ports, the torques'."""

    m: int
    angle: np.ndarray  # per module: the encoder angle's coordinate, its rate's, the link angle's
    rate: np.ndarray
    link: np.ndarray
    angle_resolution: np.ndarray
    link_resolution: np.ndarray
    limit: np.ndarray
    d: np.ndarray  # zeros: the FMU loads itself
    fmu: FMUInstance
    x: object
    v: object
    tau: object
    sliders: object  # the hysteresis sliders' port (None: none), and the joint of each
    slider_at: np.ndarray

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        return self.fmu.read(self.x), self.fmu.read(self.v)


class FMUPlant:
    """open: index is the FMU's place in the run (after the master and the modules) for the activity
    record; into where it is unpacked (default: a folder of its own)."""

    gives_accelerations = False

    def __init__(self, robot: Robot, settings):
        self.robot, self.settings, n = robot, settings, robot.n
        self.variant = VARIANTS[settings.variant](robot, settings.friction)
        self.outputs_model = OutputsModel(robot, self.variant)
        self.chain = self.outputs_model.chain
        self.encoders = Encoders(settings.encoder, np.array([m.joint.gear_ratio for m in robot.modules]))
        self._motor_side = settings.encoder.side == "motor"
        self.fmu = None
        self.t, self._now = 0.0, None
        self._applied = np.zeros(n)

    def open(self, activity, index: int, into=None) -> None:
        """Load and initialise the FMU (after the log's header: a crash in its loading loses nothing)."""
        spec, n = self.settings.fmu, self.robot.n
        names, _ = resolve(spec.path, f"{self.settings.variant} plant", n, spec.mapping)
        self.fmu = FMUInstance(spec.path, "plant", into, activity=activity, index=index)
        self.fmu.initialize(dict(spec.parameters))
        self._tau = self.fmu.port([names[f"tau[{k}]"] for k in range(1, n + 1)])
        kinds = ("q", "qdot", "theta", "theta_dot") if self.settings.variant == "compliant" else ("q", "qdot")
        self._state_port = self.fmu.port([names[f"{x}[{k}]"] for x in kinds for k in range(1, n + 1)])
        sliders = [names.get(f"slider[{k + 1}]") for k in range(n)]
        hysteretic = [k for k in getattr(self.variant, "hysteretic", []) if sliders[k]]
        self._sliders = (np.array(hysteretic, dtype=int),
                         self.fmu.port([sliders[k] for k in hysteretic]) if hysteretic else None)

    def set_torque(self, tau) -> None:
        """Hold τ_k: the FMU is given the command; the robot file's torque limits say what it applies."""
        self.fmu.write(self._tau, tau)
        self._applied = self.robot.applied(tau)

    def advance(self, t_end: float) -> None:
        if t_end <= self.t:
            return
        self.fmu.step(self.t, t_end - self.t)
        self.t, self._now = t_end, None
        x = np.concatenate(self._state())
        if not np.isfinite(x).all():
            raise self.not_finite(x)

    def not_finite(self, x) -> FMUError:
        return FMUError(f"FMU 'plant' ({self.fmu.path.name}): its angles and rates are not finite at t = {self.t:.9g} s "
                        f"({', '.join(f'{v:g}' for v in x)}): the plant diverged or failed")

    def _state(self):
        if self._now is None:
            x = self.fmu.read(self._state_port)
            x.flags.writeable = False
            n = self.robot.n
            q, qdot = x[:n], x[n:2 * n]
            self._now = (q, qdot, x[2 * n:3 * n], x[3 * n:]) if x.size > 2 * n else (q, qdot, q, qdot)
        return self._now

    def state(self):
        """q, q̇, θ_m/N, θ̇_m/N now (θ = q when rigid)."""
        return self._state()

    def read(self):
        """As Plant.read: each module's encoder angle and rate, and the output encoder's angle."""
        state = self._state()
        return (*self.encoders.read(self.t, *(state[2:] if self._motor_side else state[:2])),
                self.encoders.link(state[0]))

    def stepping(self) -> FMUStepping | None:
        """What the compiled loop needs to step, read and set the FMU as advance, read and set_torque do
        (the same FMI calls with the same values); None where the encoders keep a history."""
        enc, n = self.encoders, self.robot.n
        if enc.settings.velocity != "exact":
            return None
        compliant = self.settings.variant == "compliant"
        ports = self._state_port.vrs
        x = ports[:n] + ports[2 * n:3 * n] if compliant else ports[:n]
        v = ports[n:2 * n] + ports[3 * n:] if compliant else ports[n:2 * n]
        joints = np.arange(n)
        side = joints + n if compliant and self._motor_side else joints
        return FMUStepping(len(x), side, side, joints, np.zeros(n) if enc.resolution is None else
                           np.asarray(enc.resolution, dtype=float), np.full(n, enc.link_resolution or 0.0),
                           self.robot.torque_limits.astype(float), np.zeros(n), self.fmu, self.fmu.port(x),
                           self.fmu.port(v), self._tau, self._sliders[1], self._sliders[0])

    snapshot_is_state = True  # as Plant's: the compiled loop reads the slider ports too

    def resume(self, t: float, applied: np.ndarray) -> None:
        """After a compiled loop stepped the FMU to t, holding the torques applied."""
        self.t, self._now, self._applied = t, None, applied.copy()
        self.fmu.time = t

    @property
    def torque(self) -> np.ndarray:
        return self._applied.copy()

    def snapshot(self) -> Snapshot:
        sliders = np.full(self.robot.n, np.nan)
        at, port = self._sliders
        if port is not None:
            sliders[at] = self.fmu.read(port)
        return Snapshot(self.t, *self._state(), self._applied.copy(), sliders)

    def close(self) -> None:
        if self.fmu is not None:
            self.fmu.close()
            self.fmu = None
