"""The scenario's keys as pydantic models, and what a scenario implies (the desired trajectory, the
resolved scenario a log stores).

Units are SI (s, Hz, rad, N m). Every problem is reported at once as file:line: key: reason.
"""
from __future__ import annotations

from typing import Annotated, Literal, Optional, Union

from pydantic import Field, model_validator

from controllers import trajectory as traj
from controllers.description.robot import Robot
from controllers.description.schema import FileName, Finite, NonNegative, PerJoint, Positive, Strict, per_joint
from controllers.settings import Controller
from plant_exudyn.settings import PlantSettings

# bounds on what a scenario implies, checked before anything is allocated or run
MIN_RATE, MAX_RATE = 1.0, 1e6  # Hz, of the master and of the slaves
MAX_DURATION = 1e7  # simulated s
MAX_PERIODS = 1e9  # duration × master rate
MAX_SEGMENTS = 10_000  # waypoints of a `segments` trajectory


# -- delays -----------------------------------------------------------------------------------
class Fixed(Strict):
    type: Literal["fixed"] = Field(description="every message takes the same time")
    value: NonNegative = Field(description="the time every draw gives, s")


class Uniform(Strict):
    type: Literal["uniform"] = Field(description="a latency drawn uniformly from [low, high]")
    low: NonNegative = Field(description="the shortest time, s")
    high: NonNegative = Field(description="the longest time, s")

    @model_validator(mode="after")
    def _ordered(self):
        if self.low > self.high:
            raise ValueError(f"low = {self.low} is above high = {self.high}")
        return self


class Normal(Strict):
    """Normal jitter, truncated at zero."""

    type: Literal["normal"] = Field(description="a normal latency, truncated at zero")
    mean: NonNegative = Field(description="the mean before truncation, s")
    std: NonNegative = Field(description="the standard deviation before truncation, s")


Delay = Annotated[Union[Fixed, Uniform, Normal], Field(discriminator="type")]
ZERO = Fixed(type="fixed", value=0.0)


class Bus(Strict):
    """A SpaceWire-like daisy chain: the master polls A and C from each module in turn and broadcasts
    B and D in one frame; a frame takes (header + payload bits)/bit_rate on the wire plus one
    hop_delay per module it passes, so far modules wait longer."""

    type: Literal["bus"] = Field(description="a daisy-chained bus, frame by frame")
    bit_rate: Positive = Field(100e6, description="bit/s")
    hop_delay: NonNegative = Field(0.6e-6, description="per module passed, s")
    header_bits: Annotated[int, Field(ge=0)] = Field(64, description="per frame")
    word_bits: Literal[32, 64] = Field(64, description="bits per transmitted number")
    jitter: Delay = Field(ZERO, description="extra delay per frame")


class Network(Strict):
    latency: Annotated[Union[Fixed, Uniform, Normal, Bus], Field(discriminator="type")] = Field(
        ZERO, description="how long each message takes (its `type` picks the model), s")
    loss: Annotated[float, Field(ge=0, lt=1)] = Field(0.0, description="probability that a message is lost")
    deadline: Annotated[float, Field(gt=0, le=1)] = Field(
        1.0, description="fraction of the period by which a cycle's messages must arrive; later ones are late")
    policy: Literal["hold", "skip"] = Field(
        "hold", description="hold: a lost or late message is replaced by the last one received; "
                            "skip: the rest of that cycle is not run")
    compute_master: Delay = Field(ZERO, description="master computation time per step (2 and 6)")
    compute_slave: Delay = Field(ZERO, description="slave computation time for step 4")
    coupling: Literal["messages", "jacobi"] = Field(
        "messages", description="messages: A–D travel as the latency model says (ideal: the whole exchange at "
                                "the period start); jacobi: as a fixed-step FMI master (libcosim, fmpy) couples "
                                "FMUs, every connection and the plant carrying their source's output from the "
                                "previous slave tick; needs an ideal network")

    @property
    def ideal(self) -> bool:
        zero = lambda d: isinstance(d, Fixed) and d.value == 0  # noqa: E731
        return zero(self.latency) and zero(self.compute_master) and zero(self.compute_slave) and self.loss == 0

    @model_validator(mode="after")
    def _jacobi_is_ideal(self):
        if self.coupling == "jacobi" and not self.ideal:
            raise ValueError("coupling 'jacobi' has only the co-simulation's own one-tick delay per connection: "
                             "latency, compute times and loss must be zero")
        return self


class Rates(Strict):
    master: Annotated[float, Field(ge=MIN_RATE, le=MAX_RATE, allow_inf_nan=False)] = Field(
        1000.0, description=f"Hz ({MIN_RATE:g} to {MAX_RATE:g}): the communication period T = 1/master")
    slave: Annotated[float, Field(ge=MIN_RATE, le=MAX_RATE, allow_inf_nan=False)] = Field(
        10000.0, description=f"Hz ({MIN_RATE:g} to {MAX_RATE:g}): the slaves' local loop, a multiple of master")

    @model_validator(mode="after")
    def _multiple(self):
        ratio = self.slave / self.master
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"slave rate {self.slave:g} Hz must be a whole multiple of master rate {self.master:g} Hz")
        return self


# -- trajectory -------------------------------------------------------------------------------
class Quintic(Strict):
    type: Literal["quintic"] = Field(description="a quintic blend from start to end, at rest at both")
    start: PerJoint = Field(0.0, description="rad")
    end: PerJoint = Field(description="rad")
    duration: Positive = Field(description="s; held at end afterwards")


class Sinusoid(Strict):
    type: Literal["sinusoid"] = Field(description="offset + amplitude sin(2π frequency t + phase)")
    offset: PerJoint = Field(0.0, description="rad")
    amplitude: PerJoint = Field(description="rad")
    frequency: PerJoint = Field(description="Hz")
    phase: PerJoint = Field(0.0, description="rad")


class Segment(Strict):
    to: PerJoint = Field(description="rad")
    duration: Positive = Field(description="s")


class Segments(Strict):
    type: Literal["segments"] = Field(description="quintic blends through waypoints, at rest at each")
    start: PerJoint = Field(0.0, description="rad")
    segments: Annotated[list[Segment], Field(min_length=1, max_length=MAX_SEGMENTS)] = Field(
        description="the waypoints in order, each with its blend's duration")


Trajectory = Annotated[Union[Quintic, Sinusoid, Segments], Field(discriminator="type")]


class ForeignFMU(Strict):
    """An FMU from another toolchain in the place of a node: its file, which of its variables carries
    each of our ports (ports it lacks are left out), and its own parameters."""

    path: str = Field(description="the .fmu file, relative to the scenario")
    mapping: dict[str, str] = Field(default_factory=dict,
                                    description="our port (e.g. q, tau, B.qd, A[1].q) → the FMU's variable name")
    parameters: dict[str, Finite] = Field(default_factory=dict, description="FMU variable name → start value, in the unit the FMU declares for it")


class PlantSpec(PlantSettings):
    """The plant section: vdcsim's Exudyn arm, or a co-simulation FMU in its place (fmu)."""

    fmu: Optional[ForeignFMU] = Field(
        None, description="a plant FMU (FMI 2 or 3, co-simulation) in place of the Exudyn arm: joint torques tau[k] in; "
                          "q[k], qdot[k] out, and theta[k], theta_dot[k] where variant is compliant (mapping: our port "
                          "→ its variable); stepped from exchange to exchange as the Exudyn arm is, integrating as it "
                          "does itself: solver and disturbance are then its own, and friction says only whether the "
                          "log's drive torques count the drive's damping")


class FMUs(Strict):
    fmi_version: Literal[2, 3] = Field(2, description="FMI version of vdcsim's own FMUs (2.0 or 3.0)")
    master: Optional[Union[str, ForeignFMU]] = Field(
        None, description="a master FMU: a path (vdcsim's variable names) or a foreign FMU with its mapping; "
                          "default: vdcsim's, built for n modules")
    module: Optional[str] = Field(None, description="path of a module-controller FMU; default: vdcsim's")
    precision: Literal["double", "single"] = Field(
        "double", description="the arithmetic of vdcsim's own module FMU: single computes in float, as a part "
                              "with a single-precision FPU only (Cortex-M4F class) would; times stay double")
    modules: dict[Annotated[int, Field(ge=1)], ForeignFMU] = Field(
        default_factory=dict, description="module number (1 = base) → a foreign controller in its place")

    @property
    def master_path(self) -> str | None:
        """The master's file, whichever way it is given; None: vdcsim's own, built on demand."""
        return self.master.path if isinstance(self.master, ForeignFMU) else self.master

    @property
    def master_spec(self) -> ForeignFMU | None:
        """A foreign master, with its mapping and parameters; None where the master uses vdcsim's
        variable names (vdcsim's own FMU, or a file given by its path)."""
        return self.master if isinstance(self.master, ForeignFMU) else None


class Logging(Strict):
    display_rate: Positive = Field(30.0, description="Hz of the Foxglove link poses")
    flush_interval: Positive = Field(0.1, description="simulated s between flushes of the MCAP file")
    plant_rate: Positive = Field(100.0, description="Hz of the plant's energies, deflections and torques (/plant)")
    power_flow_rate: NonNegative = Field(
        20.0, description="Hz of the virtual power flows (41), (42) (each needs the plant's accelerations); 0: off")
    sensors: bool = Field(False, description="write /sensors (every slave tick's readings and applied torques) and "
                                             "/deliveries (every B and D a module got): every input of the module "
                                             "controllers, for replaying them elsewhere (vdcsim embedded run)")


class Divergence(Strict):
    """When a run is declared diverged and stopped: beyond the robot's position limits or velocity
    limit, a non-finite state, or a tracking error above max_error."""

    max_error: Positive = Field(0.5, description="rad")


class Watchdog(Strict):
    """A run whose loop makes no progress for this long — hands over no period, starts no slave
    tick and no FMU call — is ended as stuck, naming the FMU call it was in: a tick takes
    microseconds, so only a call that never returns (or a loop outside any) is ended."""

    timeout: Positive = Field(30.0, description="wall-clock s without progress")


class Scenario(Strict):
    """``extends: base.yaml`` (a key of the file, not of this model) starts from another scenario."""

    name: FileName = Field(description="names the run's files (runs/<name>.mcap): a plain file name")
    description: str = Field("", description="free text, kept in the log")
    seed: Annotated[int, Field(ge=0)] = Field(0, description="seeds every random draw of the run (latencies, loss)")
    duration: Annotated[float, Field(gt=0, le=MAX_DURATION, allow_inf_nan=False)] = Field(
        description=f"simulated s (at most {MAX_DURATION:g}, and at most {MAX_PERIODS:.0e} periods)")
    robot: Union[str, Robot] = Field(description="a robot YAML (path relative to the scenario) or the robot inline")
    plant: PlantSpec = Field(PlantSpec(), description="the arm: variant, integrator, step, friction, encoders; or a plant FMU")
    controller: Controller = Field(Controller(), description="the VDC gains, adaptation and friction compensation")
    network: Network = Field(Network(), description="how A–D travel: latency, loss, deadline, policy, coupling")
    rates: Rates = Field(Rates(), description="the master's and the slaves' rates, Hz")
    trajectory: Trajectory = Field(description="the desired joint motion q_d(t); its `type` picks the form")
    fmus: FMUs = Field(FMUs(), description="which controller FMUs run: vdcsim's (FMI 2 or 3) or your own")
    logging: Logging = Field(Logging(), description="what the MCAP log holds and how often it is flushed")
    divergence: Divergence = Field(Divergence(), description="when a run is declared diverged and stopped")
    watchdog: Watchdog = Field(Watchdog(), description="when a loop that makes no progress is ended")

    @property
    def T(self) -> float:
        return 1.0 / self.rates.master

    @property
    def slave_period(self) -> float:
        return 1.0 / self.rates.slave


def resolved(sc: Scenario, robot: Robot) -> dict:
    """The scenario with the robot inline and every default filled in: what a log stores."""
    out = sc.model_dump(mode="json", by_alias=True)
    out["robot"] = robot.model_dump(mode="json")
    return out


# -- what the scenario implies ----------------------------------------------------------------
def desired(sc: Scenario, n: int):
    """t → (q_d, q̇_d, q̈_d) for the scenario's trajectory."""
    tj = sc.trajectory
    if isinstance(tj, Quintic):
        q0, q1 = per_joint(tj.start, n), per_joint(tj.end, n)
        return lambda t: traj.quintic_blend(t, q0, q1, tj.duration)
    if isinstance(tj, Sinusoid):
        args = [per_joint(getattr(tj, f), n) for f in ("offset", "amplitude", "frequency", "phase")]
        return lambda t: traj.sinusoid(t, *args)
    start = per_joint(tj.start, n)
    ways = [per_joint(s.to, n) for s in tj.segments]
    durs = [s.duration for s in tj.segments]
    return lambda t: traj.segments(t, start, ways, durs)
