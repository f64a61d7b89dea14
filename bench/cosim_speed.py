"""Co-simulation speed, measured side by side in one run (wall-clock s per simulated s; 2-core
machine, best of a few repeats where cheap).

    .venv/bin/python bench/cosim_speed.py [--duration 0.5]

1. the paper's scenario, rigid and compliant, at slave rates 1, 5, 10 and 20 kHz;
2. the rigid arm with n = 3, 6, 12, 24 generated modules at 10 kHz, with the fitted exponent (the
   paper's gains do not keep the generated compliant arms stable);
3. the plant alone at the same steps with the torques replayed from a recorded run, and the ratio
   (and the same steps in one Exudyn call, no exchange: the floor of a loop that exchanges per tick);
4. the controller FMUs alone through the run's own calls (the compiled tick and ideal cycle) versus
   libcosim for the same steps;
5. one run's loop split by part, each measured alone: plant, FMU calls, Python bookkeeping,
   logging (the run's side and the writer process), with the largest own times of a profile;
6. a period's later ticks as one C call (loop.c) against the Python loop, period by period.
"""
from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import tempfile
import time
from pathlib import Path

import numpy as np

from controllers.description.robot import generated_robot
from orchestrator.cosim import CoSimulation
from orchestrator.fmu_cache import fmu_paths
from orchestrator.run import execute
from orchestrator.runlog import read_topics
from orchestrator.scenario import Scenario, load_scenario
from plant_exudyn.plant import Plant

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


def part2(duration):
    print("2. rigid, 10 kHz slaves, generated robots (s per simulated s)")
    ns, walls = (3, 6, 12, 24), []
    base, _ = scenario("paper_3module", f"duration={duration}")
    for n in ns:
        robot = generated_robot(n, seed=n, twisted=False)
        sc = Scenario.model_validate({**base.model_dump(by_alias=True), "robot": robot.model_dump(),
                                      "name": f"n{n}", "trajectory": {"type": "quintic", "start": 0.0,
                                                                      "end": 0.05, "duration": 1.0}})
        fmu_paths(sc, n, TMP / "fmus")  # build the master FMU for n modules outside the timing
        walls.append(timed_run(sc, robot, repeats=1)[0])
    exponent = np.polyfit(np.log(ns), np.log(walls), 1)[0]
    print("   " + "  ".join(f"n={n}: {w:.3f}" for n, w in zip(ns, walls)) + f"   growth n^{exponent:.2f}")
    return exponent


def part3(results) -> dict:
    print("3. plant alone at the same steps, torques replayed from the run (10 kHz slaves)")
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
    return alone


def part4(duration):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    from orchestrator.ssp import export_ssp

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


def part5(duration, results, plant_alone):
    print("5. where one compliant 10 kHz run's loop time goes (s per simulated s, each part measured alone)")
    sc, robot = scenario("paper_3module_compliant", f"duration={duration}")
    with_log = results[("compliant", 10000)][0]
    before = os.times()
    execute(sc, robot, TMP / "writer.mcap", fmu_dir=TMP / "fmus")
    after = os.times()  # the log is written here, by the supervisor; the loop is its child process
    writer = (after.user + after.system - before.user - before.system) / duration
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
    sim, prof = CoSimulation(sc, robot, fmu_dir=TMP / "fmus"), cProfile.Profile()
    prof.enable()
    sim.run()
    prof.disable()
    sim.close()
    plant = plant_alone["compliant"]
    rows = [("plant: Exudyn steps, encoders, torques in (part 3)", plant),
            ("controller FMU calls: ticks and A–D cycles, in C", fmus),
            ("loop, cycle bookkeeping, statistics (Python)", no_log - plant - fmus),
            ("logging, the run's side (rows handed over)", with_log - no_log)]
    for what, w in rows:
        print(f"   {what:<52} {w:6.3f}  {100 * w / with_log:5.1f} %")
    print(f"   {'= the co-simulation loop (part 1)':<52} {with_log:6.3f}")
    print(f"   {'logging, the supervisor writing it (CPU, the other core)':<52} {writer:6.3f}")
    stats = pstats.Stats(prof).stats
    total = sum(v[2] for v in stats.values())
    top = sorted(stats.items(), key=lambda kv: -kv[1][2])[:6]
    print("   largest own times under cProfile (which inflates Python calls): " + ", ".join(
        f"{func if file == '~' else Path(file).name + ':' + func} {100 * v[2] / total:.0f} %"
        for (file, _, func), v in top))


def part6(duration):
    """The period block in C (loop.c) against the Python loop for the same ticks, alternating period
    by period in one run, so that the machine's drift hits both alike."""
    print("6. a period's ticks after its first: the C block (loop.c) vs the Python loop, alternating periods")
    for variant, name in (("rigid", "paper_3module"), ("compliant", "paper_3module_compliant")):
        sc, robot = scenario(name, f"duration={max(duration, 0.5)}")
        sim = CoSimulation(sc, robot, fmu_dir=TMP / "fmus")
        tl, tick, block = sim.timeline, sim.exchange.tick, sim.block
        spent = {True: [], False: []}
        for p in range(tl.periods):
            ticks = tl.ticks_of(p)
            tick(ticks[0], p, 0)
            start = time.perf_counter()
            if p % 2 == 0:
                block(np.array(ticks[1:]))
            else:
                for j, t in enumerate(ticks[1:], start=1):
                    tick(t, p, j)
            spent[p % 2 == 0].append((time.perf_counter() - start) / (len(ticks) - 1))
        sim.close()
        py, c = (1e6 * np.median(spent[k]) for k in (False, True))
        print(f"   {variant:<10} Python loop {py:.2f} µs a tick, C block {c:.2f} µs a tick, ratio {c / py:.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.5, help="simulated s per measurement")
    args = ap.parse_args()
    results = part1(args.duration)
    exponent = part2(min(args.duration, 0.5))
    plant_alone = part3(results)
    libcosim = part4(args.duration)
    part5(args.duration, results, plant_alone)
    part6(args.duration)
    compliant = results[("compliant", 10000)][0]
    ratios = [results[(v, 10000)][0] / plant_alone[v] for v in ("rigid", "compliant")]
    print("goals (issue 8)")
    for goal, value, met in [
            ("compliant, 10 kHz: ≥ 10× real time", f"×{1 / compliant:.1f}", 1 / compliant >= 10),
            ("co-simulation ≤ 1.5× the plant alone (rigid, compliant)", " / ".join(f"{r:.2f}" for r in ratios),
             max(ratios) <= 1.5),
            ("controller FMUs ≤ libcosim's cost", f"{libcosim:.2f}", libcosim <= 1.0),
            ("growth with n ≤ n^1.5", f"n^{exponent:.2f}", exponent <= 1.5)]:
        print(f"   {goal:<58} {value:>14}  {'met' if met else 'NOT met'}")


if __name__ == "__main__":
    main()
