"""Memory over a long run: peak RSS after 10 s and after 120 s of simulated time (paper scenario).

    .venv/bin/python bench/long_run.py [--duration 120]

Prints the peak resident set size at both points, their ratio, and checks the log reads back.
"""
from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

from orchestrator.run import execute
from orchestrator.runlog import read_topics
from orchestrator.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper_3module.yaml"


def peak_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=120.0)
    args = ap.parse_args()
    sc, robot = load_scenario(SCENARIO, [f"duration={args.duration}"])
    marks = {}

    def progress(t, wall):
        for mark in (10.0, args.duration):
            if mark not in marks and t >= mark - 1e-9:
                marks[mark] = (peak_rss_mib(), wall)

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "long.mcap"
        start = time.perf_counter()
        execute(sc, robot, out, progress)
        wall = time.perf_counter() - start
        size = out.stat().st_size / 2**20
        records = len(read_topics(out)["/joints"]["t"])
    for mark, (rss, w) in sorted(marks.items()):
        print(f"t = {mark:6.1f} s simulated: peak RSS {rss:7.1f} MiB  (wall {w:6.1f} s)")
    (r10, _), (rend, _) = marks[10.0], marks[args.duration]
    print(f"peak RSS ratio {args.duration:g} s / 10 s: {rend / r10:.3f}")
    print(f"log: {size:.1f} MiB, {records} /joints records read back; total wall {wall:.1f} s")


if __name__ == "__main__":
    main()
