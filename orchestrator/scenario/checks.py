"""What a scenario must satisfy against its robot, checked before a run: list lengths, steps, the
drive data a variant needs, the FMUs' files and ports, units that cannot be meant; and what is valid
but probably not meant (warnings).
"""
from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np

from controllers.description.robot import Robot
from controllers.description.schema import per_joint
from controllers.description.yamlio import InputError, problem_at
from controllers.module_control import TE_HARMONICS
from controllers.settings import Bandwidth, damping_gains, link_inertia
from plant_exudyn.stability import check_step

from orchestrator.fmi.portmap import fmu_problem, modules_of_master, parameter_problems, resolve
from orchestrator.scenario.model import (MAX_PERIODS, Bus, Fixed, Quintic, Scenario, Segments, Sinusoid, Uniform,
                                         desired)

GAIN_RATES = 10.0  # × the slave rate: the largest λ, k/I_m a scenario may ask for (stable ones are below 2×)
MAX_STEPS_PER_SECOND = 1e7  # of the plant, and of each module's adaptation: ~20 s of wall time per simulated s

def check_against_robot(sc: Scenario, robot: Robot, file: str, lines) -> None:
    """What depends on the robot: list lengths, the plant step, the drive data a variant needs, the
    FMUs' files and ports; then units that cannot be meant and the plant's stability limit."""
    at = partial(problem_at, file, lines)  # a problem at a key of this file
    problems = (_length_problems(sc, robot.n, at) + _step_problems(sc, at) + _compliance_problems(sc, robot, at)
                + _period_problems(sc, at))
    if problems:
        raise InputError(problems)
    problems = _variant_problems(sc, robot, at) + _fmu_problems(sc, robot.n, at)
    if not problems:
        problems += _unit_problems(sc, robot, file, lines) or _integration_problems(sc, robot, file, lines)
    if problems:
        raise InputError(problems)


def _length_problems(sc: Scenario, n: int, at) -> list:
    """Per-joint lists of another length than the robot's joints."""
    tj, lists = sc.trajectory, [(("controller", "k"), sc.controller.k)]
    if (damping := sc.controller.compliance.damping) is not None:
        lists.append((("controller", "compliance", "damping", "gain"), damping.gain))
    lists += [(("trajectory", f), getattr(tj, f)) for f in ("start", "end", "offset", "amplitude", "frequency", "phase")
              if hasattr(tj, f)]
    if isinstance(tj, Segments):
        lists += [(("trajectory", "segments", i, "to"), seg.to) for i, seg in enumerate(tj.segments)]
    return [at(loc, f"{len(value)} values given; the robot has {n} joints") for loc, value in lists
            if isinstance(value, list) and len(value) != n]


def _step_problems(sc: Scenario, at) -> list:
    """Steps so small that no run gets through them."""
    out = []
    for loc, step, what in ((("plant", "step"), sc.plant.step, "plant steps"),
                            (("controller", "adaptation", "step"), sc.controller.adaptation.step,
                             "adaptation sub-steps per module")):
        if step < 1.0 / MAX_STEPS_PER_SECOND:
            out.append(at(loc, f"{step:g} s means {1 / step:.3g} {what} per simulated second; at most "
                               f"{MAX_STEPS_PER_SECOND:.0e} (a step of at least {1 / MAX_STEPS_PER_SECOND:g} s)"))
    return out


def _period_problems(sc: Scenario, at) -> list:
    periods = sc.duration * sc.rates.master
    return [at(("duration",), f"{sc.duration:g} s at {sc.rates.master:g} Hz is {periods:.3g} periods; at most "
                              f"{MAX_PERIODS:.0e}")] if periods > MAX_PERIODS else []


def _compliance_problems(sc: Scenario, robot: Robot, at) -> list:
    """An estimate of the link angle from the motor side of a harmonic drive needs one to estimate."""
    mode, loc, out = sc.controller.compliance.mode, ("controller", "compliance", "mode"), []
    if mode == "none":
        return out
    if sc.plant.variant != "compliant":
        out.append(at(loc, f"'{mode}' estimates a harmonic drive's wind-up: it needs plant.variant: compliant (a "
                           "rigid joint has none)"))
    if sc.plant.encoder.side != "motor":
        out.append(at(loc, f"'{mode}' reads the motor encoder: it needs plant.encoder.side: motor (a link encoder "
                           "measures q itself)"))
    if missing := [m.name for m in robot.modules if m.harmonic_drive is None]:
        out.append(at(loc, f"'{mode}' needs each module's harmonic_drive data (its stiffness law); missing in: "
                           f"{', '.join(missing)}"))
    return out


def _variant_problems(sc: Scenario, robot: Robot, at) -> list:
    """The plant step within the slave period, and the drive data a compliant plant is built from."""
    out, ratio = [], sc.slave_period / sc.plant.step
    if abs(ratio - round(ratio)) > 1e-6 * ratio or round(ratio) < 1:
        out.append(at(("plant", "step"), f"the slave period {sc.slave_period:g} s is not a whole multiple of the "
                                         f"plant step {sc.plant.step:g} s"))
    if sc.plant.variant == "compliant":
        out += [at(("plant", "variant"), f"'compliant' needs harmonic_drive data; module '{m.name}' has none")
                for m in robot.modules if m.harmonic_drive is None]
    return out


def _fmu_problems(sc: Scenario, n: int, at) -> list:
    """Each FMU's file; a foreign one's mapping and parameters, a master's module count."""
    out = []

    def fmu(base, path, role, spec=None):
        """base: the key of its entry (a foreign FMU's file is its `path`)."""
        loc = base + ("path",) if spec is not None else base
        if path is None:
            return
        if not Path(path).exists():
            builder = Path(path).with_name("build.py")  # an example shipped as its source and build script
            hint = f"; it is built by: python {_shown(builder)}" if builder.exists() else ""
            out.append(at(loc, f"FMU file '{path}' not found{hint}"))
            return
        if (why := fmu_problem(path)) is not None:
            out.append(at(loc, f"{path}: {why}"))
            return
        name = Path(path).name
        if spec is not None:
            out.extend(at(base + ("mapping",), f"{name}: {text}") for text in resolve(path, role, n, spec.mapping)[1])
            out.extend(at(base + ("parameters",), f"{name}: {text}")
                       for text in parameter_problems(path, spec.parameters))
        elif role == "master" and (served := modules_of_master(path)) != n:
            out.append(at(loc, f"{name} is a master for {served} modules; the robot has {n}"))

    fmu(("fmus", "master"), sc.fmus.master_path, "master", sc.fmus.master_spec)
    fmu(("fmus", "module"), sc.fmus.module, "module")
    if sc.fmus.precision != "double" and sc.fmus.module is not None:
        out.append(at(("fmus", "precision"), f"'{sc.fmus.precision}' builds vdcsim's own module FMU; fmus.module "
                                             f"names a file of its own ({sc.fmus.module})"))
    for k, spec in sc.fmus.modules.items():
        if k > n:
            out.append(at(("fmus", "modules", k), f"module {k} does not exist ({n} modules)"))
        else:
            fmu(("fmus", "modules", k), spec.path, "module", spec)
    if sc.plant.fmu is not None:
        fmu(("plant", "fmu"), sc.plant.fmu.path, f"{sc.plant.variant} plant", sc.plant.fmu)
    return out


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
    for why in (_trajectory_problems(sc, robot), _gain_problems(sc, robot), _network_problems(sc),
                _map_problems(sc, robot)):
        problems += [problem_at(file, lines, loc, text) for loc, text in why]
    return problems


def _map_problems(sc: Scenario, robot: Robot) -> list:
    """A transmission-error map with harmonics for another number of joints, or more than a module FMU
    holds."""
    te, key = sc.controller.compliance.transmission_error, ("controller", "compliance", "transmission_error")
    if te is None:
        return []
    if te.harmonics is not None:
        if len(te.harmonics) != robot.n:
            return [((*key, "harmonics"), f"{len(te.harmonics)} joints' harmonics given; the robot has {robot.n} "
                                          "joints (one list each)")]
        return [((*key, "harmonics", k), f"joint {k + 1}: {len(h)} harmonics; the module FMU's map holds at most "
                                         f"{TE_HARMONICS}") for k, h in enumerate(te.harmonics) if len(h) > TE_HARMONICS]
    return [(key, f"joint {k + 1}'s drive has {len(h)} transmission-error harmonics (robot file); the module FMU's "
                  f"map holds at most {TE_HARMONICS}") for k, mod in enumerate(robot.modules)
            if len(h := _harmonics(mod)) > TE_HARMONICS]


def _harmonics(mod) -> list:
    return mod.harmonic_drive.transmission_error if mod.harmonic_drive is not None else []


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
    rates = [(("controller", "lambda"), np.array([c.lambda_]), "λ"),
             (("controller", "k" if c.k is not None else "k_ratio"), k / I_m, "k / I_m")]
    rates += [(("controller", key, "bandwidth"), np.array([K.bandwidth]), f"the bandwidth of {key}")
              for key, K in (("K_A", c.K_A), ("K_C", c.K_C)) if isinstance(K, Bandwidth)]
    if (damping := c.compliance.damping) is not None:
        loc = ("controller", "compliance", "damping", "gain" if damping.gain is not None else "ratio")
        # at the pose the run starts in, as the run computes it
        alpha = damping_gains(damping, robot, link_inertia(robot, desired(sc, robot.n)(0.0)[0]))
        if (bad := np.flatnonzero(~(alpha >= 0))).size:
            out.append((loc, f"joint {bad[0] + 1}: α = {alpha[bad[0]]:g} 1/s; the drive damping's gain must be at "
                             "least 0"))
        rates.append((loc, alpha, "the drive damping's α"))
    for loc, rate, what in rates:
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
    """The plant step against the arm's stability limit where the run starts, as the plant checks
    it when a run builds it (plant_exudyn/stability.py: no Exudyn needed)."""
    if sc.plant.fmu is not None:  # a plant FMU integrates as it does: its step is its own concern
        return []
    try:
        check_step(robot, sc.plant, desired(sc, robot.n)(0.0)[0])
    except ValueError as exc:
        return [problem_at(file, lines, ("plant", "step"), str(exc))]
    return []


def _shown(path: Path) -> str:
    """A path as a user types it: relative to the working folder where it lies below it."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)

START_AT_REST = 1e-6  # rad/s: a desired velocity at t = 0 above this starts the arm moving


def warnings(sc: Scenario, robot: Robot) -> list[str]:
    """What is valid but probably not meant: a trajectory that does not start at rest (the run puts
    the arm in that motion at t = 0, which no real arm does; the controller answers with a torque
    transient that the peak torque and the first periods' errors then hold); a network on which a
    cycle's mean time is past its deadline (most cycles late); a transmission-error map of drives
    without one; records asked for faster than the periods that make them."""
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
    if (te := sc.controller.compliance.transmission_error) is not None and te.harmonics is None and not any(
            _harmonics(m) for m in robot.modules):
        out.append("controller.compliance.transmission_error: the robot's drives have no transmission error "
                   "(harmonic_drive.transmission_error): the map is empty and corrects nothing")
    for key in ("display_rate", "plant_rate", "power_flow_rate"):
        if (rate := getattr(sc.logging, key)) > sc.rates.master:
            out.append(f"logging.{key}: {rate:g} Hz is above the master rate {sc.rates.master:g} Hz; these "
                       "records are made at period starts, so at most once a period")
    return out

