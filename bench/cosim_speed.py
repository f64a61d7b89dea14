"""Co-simulation speed, measured side by side in one run (wall-clock s per simulated s; 2-core
machine, best of a few repeats where cheap).

    .venv/bin/python bench/cosim_speed.py [--duration 0.5]

1. the paper's scenario, rigid and compliant, at slave rates 1, 5, 10 and 20 kHz (the run loop,
   supervised, with its log);
2. the rigid and the compliant arm with n = 3, 6, 12, 24 generated modules at 10 kHz, with the
   fitted exponents, and Exudyn's own steps alone for each (the paper's gains do not keep the
   generated compliant arms beyond a few modules stable: those runs are named, not timed);
3. the loop without a log against Exudyn's own integration of the same steps in one call (the
   floor of a loop that exchanges per tick), alternating; and the plant alone at the same steps
   stepped from Python per tick, with the torques replayed from a recorded run;
4. the controller FMUs alone through the run's own calls (the compiled tick and ideal cycle) versus
   libcosim for the same steps;
5. where one compliant 10 kHz run's loop time goes, each part measured alone, and the largest own
   times of a profile;
6. the three loops side by side, alternating: whole periods in C (PeriodBlock), a period's later
   ticks in C (BlockTicks), the Python loop;
7. whole `vdcsim run` commands, a 12 s run less a 2 s one (start-up cancels), rigid and compliant,
   with the log writer's CPU against the loop's per simulated second.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from controllers.description.robot import generated_robot
from orchestrator.cosim.loop import CoSimulation
from orchestrator.fmi.fmu_cache import fmu_paths
from orchestrator.log.runlog import read_topics
from orchestrator.scenario.load import load_scenario
from orchestrator.scenario.model import Scenario
from orchestrator.supervision.run import execute
from plant_exudyn.plant import Plant
from orchestrator.process import interrupts

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
TMP = Path(tempfile.mkdtemp(prefix="vdcsim-bench-"))


def scenario(name: str, *sets: str):
    return load_scenario(SCENARIOS / f"{name}.yaml", list(sets))


def timed_run(sc, robot, repeats=2) -> tuple[float, Path]:
    """The run loop's wall time per simulated second (Summary.wall_time: setting up the FMUs and the
    plant and finishing the log are a fixed cost per run, printed apart in part 1)."""
    best, out = np.inf, TMP / f"{sc.name}.mcap"
    for _ in range(repeats):
        best = min(best, execute(sc, robot, out, fmu_dir=TMP / "fmus").wall_time)
    return best / sc.duration, out


def fixed_cost(sc, robot) -> float:
    """Wall time of a whole run (set-up, loop, log finished) less its loop: the cost per run."""
    start = time.perf_counter()
    loop = execute(sc, robot, TMP / "fixed.mcap", fmu_dir=TMP / "fmus").wall_time
    return time.perf_counter() - start - loop


def part1(duration):
    print("1. paper scenario, s per simulated s (×real time)")
    print(f"   {'variant':<10}" + "".join(f"{r // 1000:>7d} kHz" for r in (1000, 5000, 10000, 20000)))
    results = {}
    for variant in ("rigid", "compliant"):
        row = []
        for rate in (1000, 5000, 10000, 20000):
            step = min(1e-4, 1.0 / rate)
            name = "paper_3module" if variant == "rigid" else "paper_3module_compliant"
            sc, robot = scenario(name, f"rates.slave={rate}", f"plant.step={step}", f"duration={duration}")
            w, out = timed_run(sc, robot, repeats=3)
            results[(variant, rate)] = (w, out, sc, robot)
            row.append(w)
        print(f"   {variant:<10}" + "".join(f"{w:7.3f} ×{1 / w:4.1f}" for w in row))
    sc, robot = results[("compliant", 10000)][2:]
    print(f"   and per run, set-up and finishing the log: {fixed_cost(sc, robot):.3f} s")
    return results


def generated(n: int, variant: str, duration: float):
    robot = generated_robot(n, seed=n, twisted=False)
    base, _ = scenario("paper_3module" if variant == "rigid" else "paper_3module_compliant", f"duration={duration}")
    sc = Scenario.model_validate({**base.model_dump(by_alias=True), "robot": robot.model_dump(), "name": f"n{n}",
                                  "trajectory": {"type": "quintic", "start": 0.0, "end": 0.05, "duration": 1.0}})
    fmu_paths(sc, n, TMP / "fmus")  # build the master FMU for n modules outside the timing
    return sc, robot


def part2(duration):
    """The loop with its log, and Exudyn's own steps in one call (the floor), per n. A run that
    diverges is named, its loop not timed."""
    from orchestrator.cosim.monitor import RunFailed

    print("2. 10 kHz slaves, generated robots (s per simulated s): the loop with its log / Exudyn's steps alone")
    ns, out = (3, 6, 12, 24), {}
    for variant in ("rigid", "compliant"):
        loops, floors, cells = [], [], []
        for n in ns:
            sc, robot = generated(n, variant, duration)
            floors.append(floor_of(sc, robot))
            try:
                loops.append(timed_run(sc, robot, repeats=1)[0])
                cells.append(f"n={n}: {loops[-1]:.3f} / {floors[-1]:.3f}")
            except RunFailed:
                loops.append(np.nan)
                cells.append(f"n={n}: diverged / {floors[-1]:.3f}")
        fit = [(n, w) for n, w in zip(ns, loops) if np.isfinite(w)]
        exponent = np.polyfit(np.log([n for n, _ in fit]), np.log([w for _, w in fit]), 1)[0] if len(fit) > 1 \
            else np.nan
        floor_exponent = np.polyfit(np.log(ns), np.log(floors), 1)[0]
        print(f"   {variant:<10}" + "  ".join(cells) + f"   growth n^{exponent:.2f} / n^{floor_exponent:.2f}")
        out[variant] = exponent, loops[-1], floors[-1]
    return out


def floor_of(sc, robot) -> float:
    """Exudyn's own integration of a run's steps in one call, torques held (s per simulated s)."""
    plant = Plant(robot, sc.plant, q0=np.zeros(robot.n))
    plant.set_torque(plant.static_torque(np.zeros(robot.n)))
    start = time.perf_counter()
    plant.advance(sc.duration)
    return (time.perf_counter() - start) / sc.duration


def loop_alone(sc, robot) -> float:
    """The run loop without a log (s per simulated s)."""
    sim = CoSimulation(sc, robot, fmu_dir=TMP / "fmus")
    wall = sim.run().wall_time
    sim.close()
    return wall / sc.duration


def part3(results, duration) -> dict:
    print("3. the loop without a log against Exudyn's own integration of the same steps in one call, alternating")
    ratios = {}
    for variant, name in (("rigid", "paper_3module"), ("compliant", "paper_3module_compliant")):
        sc, robot = scenario(name, f"duration={duration}")
        floors, loops = zip(*[(floor_of(sc, robot), loop_alone(sc, robot)) for _ in range(4)])
        ratios[variant] = min(loops) / min(floors)
        print(f"   {variant:<10} loop {min(loops):.3f} s/s, Exudyn alone {min(floors):.3f} s/s: ratio {ratios[variant]:.2f}")
    print("   the plant alone at the same steps, stepped from Python per tick, torques replayed from the run")
    alone = {}
    for variant in ("rigid", "compliant"):
        w_cosim, out, sc, robot = results[(variant, 10000)]
        tau = read_topics(out)["/torques"]["tau"]
        qd0 = np.array(sc.trajectory.start if isinstance(sc.trajectory.start, list) else [sc.trajectory.start] * 3)
        best = np.inf
        for _ in range(3):
            plant = Plant(robot, sc.plant, q0=qd0)
            ticks = int(round(sc.rates.slave / sc.rates.master))
            h = sc.T / ticks
            start = time.perf_counter()
            for p, row in enumerate(tau):
                for j in range(ticks):
                    t = p * sc.T + j * h
                    plant.advance(t)
                    plant.read()
                    plant.set_torque(row)
            best = min(best, (time.perf_counter() - start) / sc.duration)
        plant = Plant(robot, sc.plant, q0=qd0)
        plant.set_torque(tau[0])
        start = time.perf_counter()
        plant.advance(sc.duration)  # the same steps in one solver call: Exudyn's own cost, no exchange
        floor = (time.perf_counter() - start) / sc.duration
        print(f"   {variant:<10} plant alone {best:.3f} s/s, co-simulation {w_cosim:.3f} s/s, ratio {w_cosim / best:.2f}"
              f"; the steps in one Exudyn call {floor:.3f} s/s")
        alone[variant] = best
    return alone, ratios


def part4(duration):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    from orchestrator.apps.ssp import export_ssp

    print("4. controller FMUs alone, 10 kHz steps: our calls vs libcosim (same FMUs, same step count)")
    sc, robot = scenario("paper_3module", f"duration={duration}")
    sim = CoSimulation(sc, robot, fmu_dir=TMP / "fmus")
    steps = int(round(duration * sc.rates.slave))
    h = 1.0 / sc.rates.slave
    nodes, cycle, ticks = sim.nodes, sim.exchange.cycle, sim.timeline.ticks  # the run's own calls (ideal network)
    desired = sim.timeline.desired_at(0)
    nodes.sensors[:] = np.tile([0.01, 0.0, 0.01], (sim.n, 1))
    start = time.perf_counter()
    for i in range(steps):  # per tick the modules' part, per period the whole A–D exchange
        t = i * h
        nodes.tick(t)
        if i % ticks == 0:
            cycle(i // ticks, t, *desired)
    ours = time.perf_counter() - start
    sim.close()
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(export_ssp(sc, robot, TMP / "net.ssp", fmu_dir=TMP / "fmus")),
                                      step_size=int(round(h * 1e9)))
    start = time.perf_counter()
    ex.step(steps)
    cosim = time.perf_counter() - start
    print(f"   {steps} steps: ours {ours / steps * 1e6:.1f} µs/step, libcosim {cosim / steps * 1e6:.1f} µs/step "
          f"(it exchanges all 126 connections every step), ratio ours/libcosim {ours / cosim:.2f}")
    return ours / cosim


def part5(duration, results):
    print("5. where one compliant 10 kHz run's loop time goes (s per simulated s, each part measured alone)")
    sc, robot = scenario("paper_3module_compliant", f"duration={duration}")
    with_log = results[("compliant", 10000)][0]
    before = os.times()
    execute(sc, robot, TMP / "writer.mcap", fmu_dir=TMP / "fmus")
    after = os.times()  # the log is written here, by the supervisor; the loop is its child process
    writer = (after.user + after.system - before.user - before.system) / duration
    floor = min(floor_of(sc, robot) for _ in range(3))
    sim = CoSimulation(sc, robot, fmu_dir=TMP / "fmus")
    no_log = sim.run().wall_time / duration
    # the controller FMUs' share: the same C calls again, per tick and per period, on the finished run
    tl, nodes, cycle = sim.timeline, sim.nodes, sim.exchange.cycle
    ticks, t_end = int(round(duration * sc.rates.slave)), sim.plant.t
    desired = tl.desired_at(0)
    start = time.perf_counter()
    for i in range(1, ticks + 1):
        nodes.tick(t_end + i * tl.h)
        if i % tl.ticks == 0:
            cycle(i // tl.ticks, t_end + i * tl.h, *desired)
    fmus = (time.perf_counter() - start) / duration
    sim.close()
    rows = [("Exudyn's steps (the same steps in one call)", floor),
            ("controller FMU calls: ticks and A–D cycles (C, from Python)", fmus),
            ("Exudyn called per tick (pybind11), the periods' bookkeeping", no_log - floor - fmus),
            ("logging, the run's side (rows handed over)", with_log - no_log)]
    for what, w in rows:
        print(f"   {what:<62} {w:6.3f}  {100 * w / with_log:5.1f} %")
    print(f"   {'= the co-simulation loop (part 1)':<62} {with_log:6.3f}")
    print(f"   {'logging, the supervisor writing it (CPU, the other core)':<62} {writer:6.3f}")


def part6(duration):
    """The three loops for the same run, alternating run by run, so that the machine's drift hits
    them alike (tests/test_fast_path.py: the same log, bit for bit)."""
    print("6. the three loops, the same runs alternating (s per simulated s, no log)")
    for variant, name in (("rigid", "paper_3module"), ("compliant", "paper_3module_compliant")):
        sc, robot = scenario(name, f"duration={duration}")
        spent = {"periods": [], "block": [], "python": []}
        for _ in range(3):
            for mode in spent:
                sim = CoSimulation(sc, robot, fmu_dir=TMP / "fmus")
                if mode != "periods":
                    sim.periods = None
                if mode == "python":
                    sim.block = None
                spent[mode].append(sim.run().wall_time / duration)
                sim.close()
        best = {mode: min(v) for mode, v in spent.items()}
        print(f"   {variant:<10} whole periods in C {best['periods']:.3f}, later ticks in C {best['block']:.3f}, "
              f"Python loop {best['python']:.3f}: {best['periods'] / best['python']:.2f}× the Python loop")


def part7(rounds: int = 2) -> dict:
    """vdcsim run as a user runs it: the CLI in a fresh process, a 12 s run less a 2 s one; and, in
    this process as the supervisor (run.execute), its CPU (the log writer's) against the loop's."""
    import subprocess
    import sys

    print("7. vdcsim run, 12 s less 2 s (×real time), and the log writer's CPU against the loop's, s per simulated s")
    out = {}
    for variant, name in (("rigid", "paper_3module"), ("compliant", "paper_3module_compliant")):
        wall, cpu, loop = {}, {}, {}
        for _ in range(rounds):
            for duration in (2, 12):
                start = time.perf_counter()
                subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(SCENARIOS / f"{name}.yaml"),
                                "--set", f"duration={duration}", "-o", str(TMP / "cli.mcap"), "-q"], check=True,
                               capture_output=True)  # on Ctrl-C the bench alone says "interrupted"
                wall.setdefault(duration, []).append(time.perf_counter() - start)
                sc, robot = scenario(name, f"duration={duration}")
                before = os.times()
                loop.setdefault(duration, []).append(execute(sc, robot, TMP / "e2e.mcap", fmu_dir=TMP / "fmus").wall_time)
                after = os.times()
                cpu.setdefault(duration, []).append(after.user + after.system - before.user - before.system)
        e2e, writer, looped = ((min(x[12]) - min(x[2])) / 10 for x in (wall, cpu, loop))
        out[variant] = e2e, writer, looped
        print(f"   {variant:<10} {e2e:.3f} s/s (×{1 / e2e:.1f} real time); the log writer {writer:.3f} s/s of CPU, "
              f"the loop {looped:.3f}")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.5, help="simulated s per measurement")
    args = ap.parse_args()
    results = part1(args.duration)
    growth = part2(min(args.duration, 0.5))
    _, floor_ratios = part3(results, args.duration)
    libcosim = part4(args.duration)
    part5(args.duration, results)
    part6(args.duration)
    e2e = part7()
    print("speed goals")
    for goal, value, met in [
            ("vdcsim run, compliant and rigid, 10 kHz, log: ≥ 10× real time",
             " / ".join(f"×{1 / e2e[v][0]:.1f}" for v in ("compliant", "rigid")), max(e2e[v][0] for v in e2e) <= 0.1),
            ("loop ≤ 1.3× Exudyn's own steps in one call (rigid, compliant)",
             " / ".join(f"{floor_ratios[v]:.2f}" for v in ("rigid", "compliant")), max(floor_ratios.values()) <= 1.3),
            ("log writer's CPU ≤ the loop's (rigid, compliant)",
             " / ".join(f"{e2e[v][1] / e2e[v][2]:.2f}" for v in ("rigid", "compliant")),
             all(e2e[v][1] <= e2e[v][2] for v in e2e)),
            ("controller FMUs ≤ libcosim's cost", f"{libcosim:.2f}", libcosim <= 1.0),
            ("growth with n ≤ n^1.5 (rigid, compliant; the loops that ran)",
             " / ".join(f"n^{growth[v][0]:.2f}" for v in ("rigid", "compliant")),
             all(g[0] <= 1.5 for g in growth.values())),  # NaN (no two loops ran): not met
            ("n = 24 compliant at 10 kHz ≥ 1× real time (Exudyn's steps alone)",
             f"×{1 / growth['compliant'][1]:.2f} (×{1 / growth['compliant'][2]:.2f})", growth["compliant"][1] <= 1.0)]:
        print(f"   {goal:<66} {value:>16}  {'met' if met else 'NOT met'}")


if __name__ == "__main__":
    interrupts.script(main)
