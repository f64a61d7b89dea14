"""Networked runs against the ideal network, side by side in one run: wall-clock s per simulated s of
the run loop (Summary.wall_time), best of the rounds, the cases alternating within each round.

    .venv/bin/python bench/network_speed.py [--rounds 3] [--duration 1] [--against REF [--sweep-rounds 1]]

1. the paper's arm on the ideal network (whole periods in C), on the daisy-chain bus
   (paper_3module_bus) and on the lossy network (paper_3module_lossy: U(50, 150) µs, 1 % loss), each
   with its log as `vdcsim run` runs it (supervised: the records made by the supervisor) and without;
2. the two networks' loops with their messages on the Python event path (network.c left out: the
   reference it is tested against, the period's ticks after the last message still in C);
3. with --against REF: the network study's sweep (scenarios/network_study.yaml, 63 runs of 2 s on
   two workers) in runs per minute, this tree and REF's (a temporary git worktree run with this
   tree's environment), alternately.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from orchestrator.cosim.loop import CoSimulation
from orchestrator.process import interrupts
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute

ROOT = Path(__file__).resolve().parent.parent
NETWORKS = ("paper_3module", "paper_3module_bus", "paper_3module_lossy")  # the first: the ideal network


def loop_time(name: str, duration: float, how: str, tmp: Path) -> float:
    """One run's loop, s per simulated s: how = log (supervised, with its log), nolog, or events (no
    log, the messages on the Python event path)."""
    sc, robot = load_scenario(ROOT / "scenarios" / f"{name}.yaml", [f"duration={duration}"])
    if how == "log":
        return execute(sc, robot, tmp / f"{name}.mcap", fmu_dir=tmp / "fmus").wall_time / duration
    sim = CoSimulation(sc, robot, fmu_dir=tmp / "fmus")
    try:
        assert sim.periods is not None, name  # whole periods in C
        if how == "events":
            sim.periods = None
        return sim.run().wall_time / duration
    finally:
        sim.close()


def loops(rounds: int, duration: float) -> None:
    cases = [(name, how) for how in ("log", "nolog") for name in NETWORKS] + [
        (name, "events") for name in NETWORKS[1:]]
    best: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, how in cases:  # a first run builds the FMUs and the helpers
            loop_time(name, 0.05, how, Path(tmp))
        for _ in range(rounds):
            for case in cases:
                best[case] = min(best.get(case, float("inf")), loop_time(*case[:1], duration, case[1], Path(tmp)))
    ideal = NETWORKS[0]
    print(f"run loop, s per simulated s (best of {rounds} rounds of {duration:g} s each)")
    print(f"{'scenario':<22} {'with log':>9} {'/ ideal':>8} {'no log':>8} {'/ ideal':>8} {'events':>8} {'C / events':>11}")
    for name in NETWORKS:
        log, nolog = best[name, "log"], best[name, "nolog"]
        events = best.get((name, "events"))
        tail = f" {events:8.3f} {nolog / events:11.2f}" if events else ""
        print(f"{name:<22} {log:9.3f} {log / best[ideal, 'log']:8.2f} {nolog:8.3f} "
              f"{nolog / best[ideal, 'nolog']:8.2f}{tail}")


def sweep_rate(tree: Path, out: Path) -> float:
    """Runs per minute of the network study's sweep in tree, on two workers (cluster start included)."""
    sweep = tree / "scenarios" / "network_study.yaml"
    text = sweep.read_text().replace("name: network_study\n", f"name: network_study\noutput: {out}\n", 1)
    path = out.parent / f"{out.name}.yaml"
    path.write_text(text.replace("base: paper_3module.yaml", f"base: {tree / 'scenarios' / 'paper_3module.yaml'}"))
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", str(path), "--workers", "2"], cwd=tree,
                   env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}, check=True, capture_output=True)
    wall = time.perf_counter() - start
    runs = sum(1 for _ in open(out / "results.csv")) - 1
    return runs / wall * 60


def sweeps(against: str, rounds: int) -> None:
    other = Path(tempfile.mkdtemp(prefix="vdcsim-before-")) / "tree"
    subprocess.run(["git", "worktree", "add", "--detach", str(other), against], cwd=ROOT, check=True,
                   capture_output=True)
    rates: dict = {}
    try:
        for tree in (other, ROOT):  # each tree's FMUs and compiled helpers built before the timing
            subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", "scenarios/paper_3module_bus.yaml",
                            "--set", "duration=0.01", "-q", "-o", str(other.parent / "warm.mcap")], cwd=tree,
                           env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}, check=True, capture_output=True)
        for r in range(rounds):
            for which, tree in (("before", other), ("after", ROOT)):
                rate = sweep_rate(tree, other.parent / f"{which}{r}")
                rates[which] = max(rates.get(which, 0.0), rate)
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(other)], cwd=ROOT, capture_output=True)
    print(f"network study sweep (63 runs of 2 s, 2 workers), best of {rounds}: {against} {rates['before']:.1f} "
          f"runs/min, this tree {rates['after']:.1f} runs/min: ×{rates['after'] / rates['before']:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=1.0, help="simulated s per run")
    ap.add_argument("--against", help="also the network study's sweep against this commit")
    ap.add_argument("--sweep-rounds", type=int, default=1, help="the sweeps' rounds, best of (each ~1.5 min a pair)")
    args = ap.parse_args()
    loops(args.rounds, args.duration)
    if args.against:
        sweeps(args.against, args.sweep_rounds)


if __name__ == "__main__":
    interrupts.script(main)
