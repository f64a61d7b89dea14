"""Sweep throughput on this machine: runs per minute with 1 and 2 Dask workers, side by side, and
a run's set-up (its FMUs instantiated, its plant built) measured alone.

    .venv/bin/python bench/sweep_throughput.py [--runs 8] [--duration 0.5]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import yaml

from orchestrator.apps.sweep import execute_sweep
from orchestrator.process import interrupts

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def set_up() -> None:
    """A run's set-up in a loop's process, median of 7: the whole CoSimulation (the FMUs unpacked,
    loaded, instantiated and initialised; the plant; the compiled helpers) and the plant alone."""
    import numpy as np

    from orchestrator.cosim.loop import CoSimulation
    from orchestrator.scenario.load import load_scenario
    from plant_exudyn.plant import Plant

    sc, robot = load_scenario(SCENARIOS / "paper_3module.yaml")
    CoSimulation(sc, robot).close()  # the FMUs and helpers built, outside the timing
    whole, plant = [], []
    for _ in range(7):
        start = time.perf_counter()
        sim = CoSimulation(sc, robot)
        whole.append(time.perf_counter() - start)
        sim.close()
        start = time.perf_counter()
        Plant(robot, sc.plant, q0=np.zeros(robot.n))
        plant.append(time.perf_counter() - start)
    w, pl = np.median(whole) * 1e3, np.median(plant) * 1e3
    print(f"a run's set-up: {w:.1f} ms, of which the plant {pl:.1f} ms and the FMUs with the rest {w - pl:.1f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--duration", type=float, default=0.5, help="simulated s per run")
    args = ap.parse_args()
    set_up()
    rates = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            sweep = {"name": "bench", "base": str(SCENARIOS / "paper_3module.yaml"), "output": tmp,
                     "set": {"duration": args.duration},
                     "axes": [{"key": "seed", "values": list(range(args.runs))}]}
            path = Path(tmp) / "sweep.yaml"
            path.write_text(yaml.safe_dump(sweep))
            start = time.perf_counter()
            _, rows, _ = execute_sweep(path, workers=workers)
            wall = time.perf_counter() - start
            assert all(r["status"] == "ok" for r in rows)
            rates[workers] = len(rows) / wall * 60
            print(f"{workers} worker(s): {len(rows)} runs of {args.duration:g} s in {wall:.1f} s = "
                  f"{rates[workers]:.1f} runs/min (cluster start included)")
    print(f"speed-up 2 / 1 workers: {rates[2] / rates[1]:.2f}")


if __name__ == "__main__":
    interrupts.script(main)
