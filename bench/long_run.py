"""Memory over a long run: peak RSS of a 10 s and of a long run (paper scenario), side by side.

    .venv/bin/python bench/long_run.py [--duration 120]

Each run is a fresh `execute` in a process of its own, so that each peak is that run's: the
supervisor's (it writes the log) and the loop's (its child process). Prints both peaks for both
runs, their ratios, and checks the long run's log reads back.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from orchestrator.process import interrupts

SCENARIO = Path(__file__).resolve().parent.parent / "scenarios" / "paper_3module.yaml"

CHILD = r"""
import json, resource, sys, time
from orchestrator.log.runlog import read_topics
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute
sc, robot = load_scenario(sys.argv[1], [f"duration={sys.argv[2]}"])
start = time.perf_counter()
execute(sc, robot, sys.argv[3])
wall = time.perf_counter() - start
peak = {who: resource.getrusage(getattr(resource, f"RUSAGE_{who.upper()}")).ru_maxrss / 1024
        for who in ("self", "children")}
print(json.dumps({"wall": wall, **peak, "records": len(read_topics(sys.argv[3])["/joints"]["t"])}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=120.0)
    args = ap.parse_args()
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for duration in (10.0, args.duration):
            out = Path(tmp) / f"{duration:g}.mcap"
            res = subprocess.run([sys.executable, "-c", CHILD, str(SCENARIO), str(duration), str(out)],
                                 capture_output=True, text=True, check=True)
            runs[duration] = {**json.loads(res.stdout.strip().splitlines()[-1]), "size": out.stat().st_size / 2**20}
    for duration, r in runs.items():
        print(f"{duration:6.1f} s simulated: peak RSS supervisor {r['self']:7.1f} MiB, loop {r['children']:7.1f} MiB "
              f"(wall {r['wall']:6.1f} s; log {r['size']:.1f} MiB, {r['records']} /joints records read back)")
    short, long = runs[10.0], runs[args.duration]
    print(f"peak RSS ratio {args.duration:g} s / 10 s: supervisor {long['self'] / short['self']:.3f}, "
          f"loop {long['children'] / short['children']:.3f}")


if __name__ == "__main__":
    interrupts.script(main)
