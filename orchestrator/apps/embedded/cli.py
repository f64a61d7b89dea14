"""vdcsim embedded: the module controller on a slave's microcontroller.

    vdcsim embedded build  [--target T] [--precision P]   flash and RAM per module
    vdcsim embedded run    SCENARIO [--set K=V] [--target T] [--precision P] [--log RUN.mcap]
                           the scenario run on the host (or its run's log), then each module's
                           controller replayed on the emulated part on the run's recorded inputs,
                           against the host FMU
    vdcsim embedded budget SCENARIO [--target T] [--periods N]
                           instructions per slave tick and per period at 1, 2, 5, 10 kHz; the
                           slave rate a 480 MHz core sustains at CPI 1 and 2
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fmus.embedded.build import TARGETS, Image, ToolchainMissing, available, build
from orchestrator.apps.console import positive_int, steps

CLOCK = 480e6  # Hz: a Cortex-M7 part's (STM32H7), the budget's reference core
RATES = (1000.0, 2000.0, 5000.0, 10000.0)  # Hz: the slave rates of the precision study
# the emulated part against the host FMU, every output at every tick, relative to its variable's
# largest magnitude in the run (a small output is held to its own size, not to the torque's): a
# double build to the last bits (the two C libraries' sin, cos, tanh round alike but for the last
# one); a single build to float rounding, which the adaptation integrates
TOLERANCE = {"double": 1e-12, "single": 1e-5}


def _targets(names) -> list:
    return [TARGETS[n] for n in names] if names else list(TARGETS.values())


def _scenario(path: str, overrides: list[str]):
    from controllers.description.yamlio import InputError, Problem
    from orchestrator.scenario.load import load_scenario
    sc, robot = load_scenario(path, [*overrides, "logging.sensors=true", "fmus.fmi_version=2"])
    why = ("its coupling is jacobi (the replay follows the event-driven exchange)" if sc.network.coupling == "jacobi"
           else "it runs foreign module controllers" if sc.fmus.module or sc.fmus.modules else None)
    if why:
        raise InputError([Problem(path, None, "", f"the embedded replay runs vdcsim's own module controller: {why}")])
    return sc, robot


@dataclass
class Replayed:
    module: int
    deviation: float  # max over every output and tick of |emulated − host| / its variable's largest |host|
    host_vs_log: float  # the host replay's τ against the run's: the replay is the run's
    stack: int
    counts: dict


def replay_run(sc, robot, image: Image, log: Path | None = None, periods: int | None = None,
               count: bool = False, progress=None) -> list[Replayed]:
    """Run sc (unless log is a run of it), then replay every module on the host FMU and on image's
    emulated part: the whole run, or its first periods; count: the instructions of every call;
    progress(what): told as the run goes and as each module is replayed."""
    progress = progress or (lambda what: None)
    from orchestrator.apps.embedded.emulator import Controller
    from orchestrator.apps.embedded.replay import NAMES, OUTPUTS, host_replay, recorded, replay, run_parameters
    from orchestrator.fmi.fmu_cache import default_fmu
    from orchestrator.supervision.run import execute

    with tempfile.TemporaryDirectory() as tmp:
        if log is None:  # run with the image's arithmetic: the host FMU replayed is then the run's
            log = Path(tmp) / f"{sc.name}.mcap"
            execute(sc.model_copy(update={"fmus": sc.fmus.model_copy(update={"precision": image.precision})}), robot,
                    log, lambda t, wall: progress(f"the run: t = {t:.3f} s"))
        fmu = default_fmu("module", robot.n, 2, precision=image.precision)
        out = []
        for k, (rec, parameters) in enumerate(zip(recorded(log), run_parameters(sc, robot))):
            if periods is not None:
                rec.events = [e for e in rec.events if e[0] < periods * sc.T]
                rec.tau = rec.tau[:sum(1 for e in rec.events if e[1] == "tick")]
            y_host = host_replay(fmu, parameters, rec)
            emulated = Controller(image, NAMES)
            emulated.core.count(count)
            y_emu = replay(emulated, parameters, rec)
            tau = OUTPUTS.index("tau")
            progress(f"module {k + 1} replayed")
            out.append(Replayed(k + 1, relative_deviation(y_emu, y_host, OUTPUTS),
                                float(np.max(np.abs(y_host[:, tau] - rec.tau))), emulated.core.stack_peak(),
                                emulated.counts))
    return out


def relative_deviation(y, reference, names: list[str]) -> float:
    """max |y − reference| over ticks (rows) and outputs (columns, FMI names), each relative to its
    variable's largest |reference| (an array's, s_A[1]…s_A[13] as one: an element that is the small
    difference of large terms rounds as they do); a variable the reference holds at 0 must be 0."""
    variable = np.array([name.split("[")[0] for name in names])
    size = np.abs(reference).max(axis=0, initial=0.0)
    scale = np.array([size[variable == v].max() for v in variable])
    off = np.abs(y - reference).max(axis=0, initial=0.0)
    return float(np.max(np.where(scale > 0, off / np.where(scale > 0, scale, 1.0), np.where(off > 0, np.inf, 0.0)),
                        initial=0.0))


def cmd_build(args) -> int:
    """Every build asked for; exit 1 (NoTarget) where none could be made, each one's reason said."""
    print(f"{'target':<12} {'build':<7} {'flash B':>8} {'RAM B':>7}   (RAM: .data + .bss; the stack's peak: 'embedded run')")
    built = 0
    for t in _targets(args.target):
        for precision in [args.precision] if args.precision else t.precisions:
            if precision not in t.precisions:
                continue
            try:
                im = build(t, precision)
            except ToolchainMissing as exc:
                print(f"{t.name:<12} {precision:<7} not built: {exc}")
                continue
            built += 1
            print(f"{t.name:<12} {precision:<7} {im.flash:>8} {im.ram:>7}   {im.elf}")
    if not built:
        raise NoTarget("nothing built: none of the targets asked for has its toolchain and that precision "
                       "(make embedded-toolchains installs them)")
    return 0


class NoTarget(Exception):
    pass


def _images(args) -> list[Image]:
    """The images of the targets asked for that have their toolchain (the others named on stderr);
    NoTarget where none has."""
    out = []
    for t in _targets(args.target):
        p = getattr(args, "precision", None) or t.precisions[0]
        if not available(t):
            print(f"{t.name}: not built ({t.cc} not found: make embedded-toolchains installs it)", file=sys.stderr)
        elif p in t.precisions:
            out.append(build(t, p))
    if not out:
        raise NoTarget("no target to run: none of those asked for has its toolchain and that precision")
    return out


def cmd_run(args) -> int:
    sc, robot = _scenario(args.scenario, args.set)
    log = Path(args.log) if args.log else None
    if log is not None:
        _check_log(log)

    ok, images = True, _images(args)
    print(f"{sc.name}: {sc.duration:g} s, slave {sc.rates.slave:g} Hz; every output at every tick, emulated − host FMU")
    for im in images:
        tolerance = TOLERANCE[im.precision]
        # a given log was run in the scenario's precision: only a build of that precision is its run
        same = log is None or im.precision == sc.fmus.precision
        with steps(f"{im.target.name} ({im.precision})", None) as show:
            replayed = replay_run(sc, robot, im, log, progress=lambda what: show(status=what))
        for r in replayed:
            ok &= r.deviation <= tolerance and (r.host_vs_log == 0.0 or not same)
            print(f"{im.target.name:<12} {im.precision:<7} module {r.module}: max |emulated − host|, relative "
                  f"{r.deviation:.3g} (≤ {tolerance:g}), host replay − run τ {r.host_vs_log:.3g}, stack peak {r.stack} B")
    print(f"the emulated controllers equal the host FMU: {'yes' if ok else 'NO'}")
    return 0 if ok else 1


def _check_log(log: Path) -> None:
    """A run's log with the module controllers' inputs (logging.sensors), or exit 2 naming it."""
    from controllers.description.yamlio import InputError, Problem

    from orchestrator.apps.embedded.replay import has_inputs
    from mcap.exceptions import McapError
    if not log.exists():
        raise FileNotFoundError(2, "no such file", str(log))
    try:
        inputs = has_inputs(log)
    except McapError as exc:
        raise InputError([Problem(str(log), None, "", f"not a complete MCAP log ({exc})")]) from None
    if not inputs:
        raise InputError([Problem(str(log), None, "", "no /sensors and /deliveries: run the scenario with "
                                                      "--set logging.sensors=true")])


def budget_rows(sc, robot, image: Image, periods: int, rates=RATES, done=lambda rate: None) -> list[dict]:
    """Per slave rate: mean and max instructions of a tick (step + evaluation of its readings), of
    a period's step 4 (the evaluation after B) and D, and the load of a CLOCK core at CPI 1 and 2;
    done(rate) is told as each rate is counted."""
    rows = []
    for rate in rates:
        s = sc.model_copy(update={"rates": sc.rates.model_copy(update={"slave": rate}),
                                  "duration": (periods + 1) * sc.T})
        counts = {}
        for r in replay_run(s, robot, image, periods=periods, count=True):
            for label, values in r.counts.items():
                counts.setdefault(label, []).extend(values)
        tick = np.array(counts["step"]) + np.mean(counts["tick"])  # each tick: a step, then its readings
        per_period = rate * sc.T * tick.mean() + np.mean(counts["B"]) + np.mean(counts["D"])
        per_second = per_period / sc.T
        rows.append({"rate": rate, "substeps": math.ceil(1.0 / rate / sc.controller.adaptation.step - 1e-9),
                     "tick_mean": float(tick.mean()), "tick_max": float(np.max(counts["step"]) + np.max(counts["tick"])),
                     "step4": float(np.mean(counts["B"])), "D": float(np.mean(counts["D"])),
                     "per_period": float(per_period), "load1": per_second / CLOCK, "load2": 2 * per_second / CLOCK})
        done(rate)
    return rows


def max_rate(row: dict, T: float, cpi: float) -> float:
    """The slave rate a CLOCK core sustains at cpi, one adaptation sub-step per tick (a rate at or
    above the adaptation step's): f · tick + (step 4 + D) / T = CLOCK / cpi."""
    return (CLOCK / cpi - (row["step4"] + row["D"]) / T) / row["tick_mean"]


def cmd_budget(args) -> int:

    sc, robot = _scenario(args.scenario, args.set)
    for im in _images(args):
        with steps(f"{im.target.name} ({im.precision})", len(RATES)) as show:
            rows = budget_rows(sc, robot, im, args.periods,
                               done=lambda rate: show(advance=1, status=f"{rate / 1e3:g} kHz counted"))
        print(f"{im.target.name} ({im.precision}), {sc.name}, {args.periods} periods per rate, instructions "
              f"(issued, counted on the emulator); load of a {CLOCK / 1e6:g} MHz core")
        print(f"{'slave Hz':>9} {'sub-steps':>9} {'tick mean':>10} {'tick max':>9} {'step 4':>7} {'D':>5} "
              f"{'per period':>11} {'CPI 1':>7} {'CPI 2':>7}")
        for r in rows:
            print(f"{r['rate']:>9g} {r['substeps']:>9d} {r['tick_mean']:>10.0f} {r['tick_max']:>9.0f} {r['step4']:>7.0f} "
                  f"{r['D']:>5.0f} {r['per_period']:>11.0f} {r['load1']:>7.2%} {r['load2']:>7.2%}")
        fast = max(rows, key=lambda r: r["rate"])
        if fast["substeps"] == 1:
            print(f"the fastest slave loop at {CLOCK / 1e6:g} MHz: {max_rate(fast, sc.T, 1) / 1e3:.0f} kHz at CPI 1, "
                  f"{max_rate(fast, sc.T, 2) / 1e3:.0f} kHz at CPI 2")
    return 0


def add_arguments(ap: argparse.ArgumentParser) -> None:
    sub = ap.add_subparsers(dest="action", required=True)
    for name, fn, text in (("build", cmd_build, "cross-build the module controller; flash and RAM per module"),
                           ("run", cmd_run, "replay a run's module controllers on the emulated part, against the host"),
                           ("budget", cmd_budget, "instructions per slave tick and period; the slave rate a core sustains")):
        p = sub.add_parser(name, help=text, description=text)
        if name != "build":
            p.add_argument("scenario", help="scenario YAML (vdcsim's own module controller, an event-driven exchange)")
            p.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scenario key")
        p.add_argument("--target", action="append", choices=sorted(TARGETS), help="a target (default: every one)")
        if name == "budget":
            p.add_argument("--periods", type=positive_int, default=50, help="periods counted per rate (default 50)")
        else:
            p.add_argument("--precision", choices=("double", "single"), help="the build (default: the target's first)")
        if name == "run":
            p.add_argument("--log", metavar="RUN.mcap", help="replay this run of the scenario (made with "
                                                             "logging.sensors: true) instead of running it")
        p.set_defaults(embedded=fn)


def run(args) -> int:
    from orchestrator.apps.embedded.emulator import EmulationError
    try:
        return args.embedded(args)
    except (NoTarget, EmulationError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
