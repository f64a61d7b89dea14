"""The scenario: one YAML file that says everything about a run, validated as a whole.

Units are SI (s, Hz, rad, N m). Every problem is reported at once as file:line: key: reason.
"""
from __future__ import annotations

import copy
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

import numpy as np
from pydantic import Field, model_validator

from controllers import trajectory as traj
from controllers.description.robot import Robot, load_robot
from controllers.description.schema import FileName, Finite, NonNegative, PerJoint, Positive, Strict, per_joint
from controllers.description.yamlio import (InputError, Problem, key_path, merged, parse_value, problem_at,
                                              read_yaml, validate)
from controllers.settings import Controller
from plant_exudyn.settings import PlantSettings

# bounds on what a scenario implies, checked before anything is allocated or run
MIN_RATE, MAX_RATE = 1.0, 1e6  # Hz, of the master and of the slaves
MAX_DURATION = 1e7  # simulated s
MAX_PERIODS = 1e9  # duration × master rate
MAX_SEGMENTS = 10_000  # waypoints of a `segments` trajectory
MAX_EXTENDS = 16  # scenarios in an `extends:` chain
GAIN_RATES = 10.0  # × the slave rate: the largest λ, k/I_m a scenario may ask for (stable ones are below 2×)
MAX_STEPS_PER_SECOND = 1e7  # of the plant, and of each module's adaptation: ~20 s of wall time per simulated s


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
    plant: PlantSettings = Field(PlantSettings(), description="the Exudyn arm: variant, integrator, step, friction, encoders")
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


# -- loading ----------------------------------------------------------------------------------
def apply_overrides(data: dict, overrides: list[str], lines: dict, sources: list[str] | None = None) -> dict:
    """--set key.path=value: the value is read as YAML; the key path must name an existing mapping.
    Each overridden key goes into lines as its own source (sources: what to call each override;
    default '--set key=value'), so that a problem with it is reported there, not at a line of the file."""
    data = copy.deepcopy(data)
    problems = []
    for i, item in enumerate(overrides):
        key, sep, raw = item.partition("=")
        source = sources[i] if sources else f"--set {item if len(item) <= 80 else item[:77] + '...'}"
        if not sep or not key or "" in key.split("."):
            problems.append(Problem(source, None, "", "expected key.path=value"))
            continue
        try:
            value = parse_value(raw)
        except ValueError as exc:
            problems.append(Problem(source, None, key, f"the value is not YAML: {exc}"))
            continue
        parts, node, loc = key.split("."), data, ()
        for depth, part in enumerate(parts):
            if not isinstance(node, dict):
                problems.append(Problem(source, None, key, f"'{key_path(loc)}' is not a mapping"))
                break
            part = _key(node, part)
            loc += (part,)
            if depth < len(parts) - 1:
                lines.setdefault(loc, (source, None))  # a mapping the file lacks: this --set made it
                node = node.setdefault(part, {})
                continue
            node[part] = value
            for known in [k for k in lines if k[:len(loc)] == loc]:
                del lines[known]  # what the file said there is gone: its problems are this --set's
            lines[loc] = (source, None)
    if problems:
        raise InputError(problems)
    return data


def _key(node: dict, part: str):
    """A key path's part as the mapping holds it: a number where YAML reads the key as one
    (fmus.modules.3), unless the mapping has it as text."""
    return int(part) if part.isdigit() and part not in node else part


def resolve_robot(sc: Scenario, scenario_path: Path, lines) -> Robot:
    if isinstance(sc.robot, Robot):
        return sc.robot
    path = Path(sc.robot)
    if not path.is_absolute():
        path = scenario_path.parent / path
    if not path.is_file():
        what = "is a folder, not a robot YAML" if path.is_dir() else "not found"
        raise InputError([problem_at(str(scenario_path), lines, ("robot",),
                                     f"robot file '{sc.robot}' {what} (looked for {path})")])
    return load_robot(path)


def check_against_robot(sc: Scenario, robot: Robot, file: str, lines) -> None:
    """What depends on the robot: list lengths, the plant step, the drive data a variant needs."""
    n, problems = robot.n, []

    def per_joint(loc, value):
        if isinstance(value, list) and len(value) != n:
            problems.append(problem_at(file, lines, loc, f"{len(value)} values given; the robot has {n} joints"))

    c = sc.controller
    if c.k is not None:
        per_joint(("controller", "k"), c.k)
    tj = sc.trajectory
    for field in ("start", "end", "offset", "amplitude", "frequency", "phase"):
        if hasattr(tj, field):
            per_joint(("trajectory", field), getattr(tj, field))
    if isinstance(tj, Segments):
        for i, seg in enumerate(tj.segments):
            per_joint(("trajectory", "segments", i, "to"), seg.to)
    for loc, step, what in ((("plant", "step"), sc.plant.step, "plant steps"),
                            (("controller", "adaptation", "step"), sc.controller.adaptation.step,
                             "adaptation sub-steps per module")):
        if step < 1.0 / MAX_STEPS_PER_SECOND:  # work no run gets through: refused before it starts
            problems.append(problem_at(file, lines, loc, f"{step:g} s means {1 / step:.3g} {what} per simulated "
                                                         f"second; at most {MAX_STEPS_PER_SECOND:.0e} "
                                                         f"(a step of at least {1 / MAX_STEPS_PER_SECOND:g} s)"))
    mode = c.compliance.mode
    if mode != "none":  # an estimate of the link angle from the motor side of a harmonic drive
        loc = ("controller", "compliance", "mode")
        if sc.plant.variant != "compliant":
            problems.append(problem_at(file, lines, loc, f"'{mode}' estimates a harmonic drive's wind-up: it needs "
                                                         "plant.variant: compliant (a rigid joint has none)"))
        if sc.plant.encoder.side != "motor":
            problems.append(problem_at(file, lines, loc, f"'{mode}' reads the motor encoder: it needs "
                                                         "plant.encoder.side: motor (a link encoder measures q itself)"))
        if missing := [m.name for m in robot.modules if m.harmonic_drive is None]:
            problems.append(problem_at(file, lines, loc, f"'{mode}' needs each module's harmonic_drive data (its "
                                                         f"stiffness law); missing in: {', '.join(missing)}"))
    if sc.duration * sc.rates.master > MAX_PERIODS:
        problems.append(problem_at(file, lines, ("duration",), f"{sc.duration:g} s at {sc.rates.master:g} Hz is "
                                                               f"{sc.duration * sc.rates.master:.3g} periods; at most "
                                                               f"{MAX_PERIODS:.0e}"))
    if problems:
        raise InputError(problems)
    ratio = sc.slave_period / sc.plant.step
    if abs(ratio - round(ratio)) > 1e-6 * ratio or round(ratio) < 1:
        problems.append(problem_at(file, lines, ("plant", "step"),
                                   f"the slave period {sc.slave_period:g} s is not a whole multiple of the plant "
                                   f"step {sc.plant.step:g} s"))
    if sc.plant.variant == "compliant":
        for m in robot.modules:
            if m.harmonic_drive is None:
                problems.append(problem_at(file, lines, ("plant", "variant"),
                                           f"'compliant' needs harmonic_drive data; module '{m.name}' has none"))
    from .portmap import fmu_problem, modules_of_master, parameter_problems, resolve

    def fmu(base, path, role, spec=None):
        """An FMU's file, then a foreign one's mapping and parameters, or a master's module count;
        base: the key of its entry (a foreign FMU's file is its `path`)."""
        loc = base + ("path",) if spec is not None else base
        if path is None:
            return
        if not Path(path).exists():
            builder = Path(path).with_name("build.py")  # an example shipped as its source and build script
            hint = f"; it is built by: python {_shown(builder)}" if builder.exists() else ""
            problems.append(problem_at(file, lines, loc, f"FMU file '{path}' not found{hint}"))
            return
        if (why := fmu_problem(path)) is not None:
            problems.append(problem_at(file, lines, loc, f"{path}: {why}"))
            return
        name = Path(path).name
        if spec is not None:
            for text in resolve(path, role, n, spec.mapping)[1]:
                problems.append(problem_at(file, lines, base + ("mapping",), f"{name}: {text}"))
            for text in parameter_problems(path, spec.parameters):
                problems.append(problem_at(file, lines, base + ("parameters",), f"{name}: {text}"))
        elif role == "master" and (served := modules_of_master(path)) != n:
            problems.append(problem_at(file, lines, loc, f"{name} is a master for {served} modules; the robot has {n}"))

    fmu(("fmus", "master"), sc.fmus.master_path, "master", sc.fmus.master_spec)
    fmu(("fmus", "module"), sc.fmus.module, "module")
    if sc.fmus.precision != "double" and sc.fmus.module is not None:
        problems.append(problem_at(file, lines, ("fmus", "precision"),
                                   f"'{sc.fmus.precision}' builds vdcsim's own module FMU; fmus.module names a file "
                                   f"of its own ({sc.fmus.module})"))
    for k, spec in sc.fmus.modules.items():
        if k > n:
            problems.append(problem_at(file, lines, ("fmus", "modules", k), f"module {k} does not exist ({n} modules)"))
        else:
            fmu(("fmus", "modules", k), spec.path, "module", spec)
    if not problems:
        problems += _unit_problems(sc, robot, file, lines) or _integration_problems(sc, robot, file, lines)
    if problems:
        raise InputError(problems)


def _trajectory_extremes(sc: Scenario, n: int):
    """(the key, per joint the lowest and highest q_d, the fastest |q̇_d|) of the trajectory's
    start and each of its legs, in closed form (rest-to-rest quintics are monotone, their peak rate
    15/8 of the mean)."""
    tj = sc.trajectory
    if isinstance(tj, Sinusoid):
        off, amp, freq = (per_joint(getattr(tj, f), n) for f in ("offset", "amplitude", "frequency"))
        yield ("trajectory", "amplitude"), off - np.abs(amp), off + np.abs(amp), 2 * np.pi * np.abs(freq * amp)
        return
    start = per_joint(tj.start, n)
    yield ("trajectory", "start"), start, start, np.zeros(n)
    legs = ([(("trajectory", "end"), per_joint(tj.end, n), tj.duration)] if isinstance(tj, Quintic) else
            [(("trajectory", "segments", i, "to"), per_joint(seg.to, n), seg.duration)
             for i, seg in enumerate(tj.segments)])
    for loc, to, duration in legs:
        yield loc, np.minimum(start, to), np.maximum(start, to), 15 / 8 * np.abs(to - start) / duration
        start = to


def _least_delay(d) -> float:
    """The shortest time a delay model gives (a normal's mean: half its draws are longer)."""
    return d.value if isinstance(d, Fixed) else d.low if isinstance(d, Uniform) else d.mean


def _mean_delay(d) -> float:
    return d.value if isinstance(d, Fixed) else (d.low + d.high) / 2 if isinstance(d, Uniform) else d.mean


def _unit_problems(sc: Scenario, robot: Robot, file: str, lines) -> list:
    """Values that are valid numbers but cannot be meant in the unit the key has: a motion beyond
    the joints' limits (degrees for rad?), gains no loop follows, a latency at or beyond the period
    (µs for s?), a bus slower than one frame a period (Mbit/s for bit/s?), a run shorter than a period."""
    problems = []
    if sc.duration < sc.T:
        problems.append(problem_at(file, lines, ("duration",), f"{sc.duration:g} s is shorter than one period "
                                   f"(T = 1/rates.master = {sc.T:g} s): the run would have nothing to log"))
    for why in (_trajectory_problems(sc, robot), _gain_problems(sc, robot), _network_problems(sc)):
        problems += [problem_at(file, lines, loc, text) for loc, text in why]
    return problems


def _trajectory_problems(sc: Scenario, robot: Robot) -> list:
    out = []
    for loc, lo, hi, rate in _trajectory_extremes(sc, robot.n):
        for k, joint in enumerate(m.joint for m in robot.modules):
            low, high = joint.position_limits
            if lo[k] < low or hi[k] > high:
                reach = hi[k] if hi[k] > high else lo[k]
                out.append((loc, f"joint {k + 1}'s desired angle reaches {reach:g} rad, beyond its position limits "
                                 f"[{low:g}, {high:g}] rad (robot file): angles are in rad ({reach:g}° would be "
                                 f"{np.radians(reach):.4g} rad)"))
            elif rate[k] > joint.velocity_limit:
                out.append((loc, f"joint {k + 1}'s desired rate reaches {rate[k]:.4g} rad/s, beyond its velocity "
                                 f"limit {joint.velocity_limit:g} rad/s (robot file), where a run is stopped as "
                                 "diverged: angles in rad, durations in s"))
    return out


def _gain_problems(sc: Scenario, robot: Robot) -> list:
    out, c, fastest = [], sc.controller, GAIN_RATES * sc.rates.slave  # 1/s: a loop of that rate follows no faster
    I_m = np.array([m.joint.I_m for m in robot.modules])
    k = per_joint(c.k, robot.n) if c.k is not None else c.k_ratio * I_m
    for loc, rate, what in ((("controller", "lambda"), np.array([c.lambda_]), "λ"),
                            (("controller", "k" if c.k is not None else "k_ratio"), k / I_m, "k / I_m")):
        if (bad := np.flatnonzero(~(rate <= fastest))).size:
            out.append((loc, f"{what} = {rate[bad[0]]:.4g} 1/s is above {GAIN_RATES:g} × the slave rate "
                             f"({fastest:g} 1/s): no loop of that rate follows it (gains are in 1/s, k in N m s/rad)"))
    if c.k is not None and (bad := np.flatnonzero(~(k > 0))).size:
        out.append((("controller", "k"), f"joint {bad[0] + 1}: {k[bad[0]]:g} N m s/rad; a joint's gain k must be "
                                         "above 0"))
    return out


def _network_problems(sc: Scenario) -> list:
    out, net, T = [], sc.network, sc.T
    for key, d in (("latency", net.latency), ("compute_master", net.compute_master),
                   ("compute_slave", net.compute_slave)):
        if isinstance(d, Bus):
            frame = (d.header_bits + d.word_bits) / d.bit_rate  # the shortest frame on the wire
            if frame >= T:
                out.append((("network", key, "bit_rate"), f"{d.bit_rate:g} bit/s takes {frame:g} s for the shortest "
                            f"frame, at or beyond the period T = {T:g} s: every message would be late (bit rates "
                            "are in bit/s: 100 Mbit/s is 1e8)"))
        elif (least := _least_delay(d)) >= T:
            field = {"fixed": "value", "uniform": "low", "normal": "mean"}[d.type]
            out.append((("network", key, field), f"{least:g} s is at or beyond the period T = 1/rates.master = "
                                                 f"{T:g} s: every message would be late (times are in s: 100 µs "
                                                 "is 1e-4)"))
    return out


def _integration_problems(sc: Scenario, robot: Robot, file: str, lines) -> list:
    """The plant step against the arm's stability limit, where the run starts (the plant is built,
    as the run builds it; a validate finds what the run would)."""
    from plant_exudyn.plant import Plant

    qd0, qd_dot0, _ = desired(sc, robot.n)(0.0)
    try:
        Plant(robot, sc.plant, q0=qd0, qdot0=qd_dot0)
    except ValueError as exc:
        return [problem_at(file, lines, ("plant", "step"), str(exc))]
    return []


def _shown(path: Path) -> str:
    """A path as a user types it: relative to the working folder where it lies below it."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _absolute_paths(data: dict, folder: Path) -> dict:
    """Paths in a scenario are relative to its own file: fix them before another file extends it."""
    data = copy.deepcopy(data)
    if isinstance(data.get("robot"), str):
        data["robot"] = str((folder / data["robot"]).resolve())
    fm = data.get("fmus")
    if isinstance(fm, dict):
        for key in ("master", "module"):
            if isinstance(fm.get(key), str):
                fm[key] = str((folder / fm[key]).resolve())
        for spec in [fm.get("master"), *(fm.get("modules") or {}).values()]:
            if isinstance(spec, dict) and isinstance(spec.get("path"), str):
                spec["path"] = str((folder / spec["path"]).resolve())
    return data


def read_scenario(path: Path, chain: tuple = ()) -> tuple[dict, dict]:
    """A scenario's data and key lines; ``extends: other.yaml`` starts from another scenario."""
    if len(chain) >= MAX_EXTENDS:
        raise InputError([Problem(str(chain[-1]), None, "extends", f"more than {MAX_EXTENDS} scenarios extend "
                                                                  "one another")])
    data, lines = read_yaml(path)
    if not isinstance(data, dict):
        raise InputError([Problem(str(path), 1, "", "expected a mapping of scenario keys")])
    if "extends" not in data:
        return data, lines
    base_name = data.pop("extends")
    if not isinstance(base_name, str):
        raise InputError([problem_at(str(path), lines, ("extends",), "expected the path of a scenario file")])
    base = (path.parent / base_name).resolve()
    if base in chain or base == path.resolve():
        raise InputError([problem_at(str(path), lines, ("extends",), f"'{base_name}' extends itself")])
    if not base.exists():
        raise InputError([problem_at(str(path), lines, ("extends",), f"scenario '{base_name}' not found ({base})")])
    base_data, base_lines = read_scenario(base, chain + (path.resolve(),))
    merged_lines = {k: v if isinstance(v, tuple) else (str(base), v) for k, v in base_lines.items()}
    merged_lines.update(lines)
    return merged(_absolute_paths(base_data, base.parent), data), merged_lines


def load_scenario(path: str | Path, overrides: list[str] = (), sources: list[str] | None = None
                  ) -> tuple[Scenario, Robot]:
    """The scenario of a file, with overrides (key.path=value; sources: where each comes from, for
    the messages) applied, validated whole against its robot."""
    path = Path(path)
    data, lines = read_scenario(path)
    if overrides:
        data = apply_overrides(data, list(overrides), lines, sources)
    sc = validate(Scenario, data, str(path), lines)
    # relative FMU paths are relative to the scenario file
    def here(v):
        return str((path.parent / v).resolve()) if v and not Path(v).is_absolute() else v

    foreign = sc.fmus.master_spec
    fmus = {"master": foreign.model_copy(update={"path": here(foreign.path)}) if foreign
            else here(sc.fmus.master), "module": here(sc.fmus.module)}
    fmus["modules"] = {k: spec.model_copy(update={"path": here(spec.path)}) for k, spec in sc.fmus.modules.items()}
    sc = sc.model_copy(update={"fmus": sc.fmus.model_copy(update=fmus)})
    robot = resolve_robot(sc, path, lines)
    check_against_robot(sc, robot, str(path), lines)
    return sc, robot


START_AT_REST = 1e-6  # rad/s: a desired velocity at t = 0 above this starts the arm moving


def warnings(sc: Scenario, robot: Robot) -> list[str]:
    """What is valid but probably not meant: a trajectory that does not start at rest (the run puts
    the arm in that motion at t = 0, which no real arm does; the controller answers with a torque
    transient that the peak torque and the first periods' errors then hold); a network on which a
    cycle's mean time is past its deadline (most cycles late); records asked for faster than the
    periods that make them."""
    out = []
    _, qd_dot0, _ = desired(sc, robot.n)(0.0)
    moving = [f"joint {k + 1}: {v:.4g} rad/s" for k, v in enumerate(qd_dot0) if abs(v) > START_AT_REST]
    if moving:
        out.append(f"trajectory: the desired velocity at t = 0 is not zero ({', '.join(moving)}); the arm is "
                   "started moving at it, as no real arm starts, and the controller answers with a torque transient "
                   "at t = 0. A trajectory that starts at rest avoids it (a quintic or segments; a sinusoid with "
                   "phase ±π/2)")
    net, T = sc.network, sc.T
    if not isinstance(net.latency, Bus):  # A, B, C, D one after another, the master computing twice
        cycle = 4 * _mean_delay(net.latency) + 2 * _mean_delay(net.compute_master) + _mean_delay(net.compute_slave)
        if cycle > net.deadline * T:
            out.append(f"network: a cycle takes {cycle:g} s on average (4 latencies, 2 master and 1 slave "
                       f"computations), past its deadline {net.deadline:g} × T = {net.deadline * T:g} s: most "
                       "cycles will be late (times are in s)")
    for key in ("display_rate", "plant_rate", "power_flow_rate"):
        if (rate := getattr(sc.logging, key)) > sc.rates.master:
            out.append(f"logging.{key}: {rate:g} Hz is above the master rate {sc.rates.master:g} Hz; these "
                       "records are made at period starts, so at most once a period")
    return out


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
