"""This tree against another commit, side by side in one run: the run loop's and `vdcsim run`'s
speed, measured alternately in both trees (so that the machine's drift hits both alike).

    .venv/bin/python bench/before_after.py [--against HEAD~1] [--rounds 3]

The other commit is checked out in a temporary git worktree and run with this tree's virtual
environment (its code first on the path). Cases: the run loop (Summary.wall_time per simulated s,
best of the rounds' best of 4) with and without the log, on the compiled ideal cycle and on an
event-driven lossy network; and whole `vdcsim run` commands, a 12 s run less a 2 s one (start-up
and finishing cancel).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from orchestrator.process import interrupts

ROOT = Path(__file__).resolve().parent.parent

LOOP = r"""
import json, sys, tempfile
from pathlib import Path
try:  # the orchestrator's rooms; a tree from before them has its modules side by side
    from orchestrator.cosim.loop import CoSimulation
    from orchestrator.scenario.load import load_scenario
    from orchestrator.supervision.run import execute
except ModuleNotFoundError:
    from orchestrator.cosim import CoSimulation
    from orchestrator.run import execute
    from orchestrator.scenario import load_scenario
sc, robot = load_scenario(sys.argv[2], sys.argv[3:])
tmp = Path(tempfile.mkdtemp())
def once():
    if sys.argv[1] == "log":
        return execute(sc, robot, tmp / "r.mcap", fmu_dir=tmp / "f").wall_time
    sim = CoSimulation(sc, robot, fmu_dir=tmp / "f")
    wall = sim.run().wall_time
    sim.close()
    return wall
once()
print(json.dumps(min(once() for _ in range(4)) / sc.duration))
"""
LOSSY = ["network.loss=0.02", "network.latency={type: uniform, low: 0, high: 2e-4}"]
CASES = [("compliant 10 kHz, log", "log", "paper_3module_compliant", ["duration=1"]),
         ("rigid 10 kHz, log", "log", "paper_3module", ["duration=1"]),
         ("rigid 1 kHz, log", "log", "paper_3module", ["duration=2", "rates.slave=1000"]),
         ("lossy network (events), log", "log", "paper_3module", ["duration=1", *LOSSY]),
         ("compliant 10 kHz, no log", "nolog", "paper_3module_compliant", ["duration=1"]),
         ("rigid 10 kHz, no log", "nolog", "paper_3module", ["duration=1"]),
         ("lossy network (events), no log", "nolog", "paper_3module", ["duration=1", *LOSSY])]


def in_tree(tree: Path, *args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], cwd=tree, env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"},
                          capture_output=True, text=True, check=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", default="HEAD~1", help="the other commit (default HEAD~1)")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    other = Path(tempfile.mkdtemp(prefix="vdcsim-before-")) / "tree"
    subprocess.run(["git", "worktree", "add", "--detach", str(other), args.against], cwd=ROOT, check=True,
                   capture_output=True)
    trees = {"before": other, "after": ROOT}
    loop, e2e = {}, {}
    try:
        for _ in range(args.rounds):
            for label, log, name, sets in CASES:
                for which, tree in trees.items():
                    out = in_tree(tree, "-c", LOOP, log, f"scenarios/{name}.yaml", *sets)
                    loop.setdefault((label, which), []).append(json.loads(out.stdout.strip().splitlines()[-1]))
            for name in ("paper_3module", "paper_3module_compliant"):
                for which, tree in trees.items():
                    for duration in (2, 12):
                        start = time.perf_counter()
                        in_tree(tree, "-m", "orchestrator.cli", "run", f"scenarios/{name}.yaml", "--set",
                                f"duration={duration}", "-o", str(other.parent / "run.mcap"), "-q")
                        e2e.setdefault((name, which, duration), []).append(time.perf_counter() - start)
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(other)], cwd=ROOT, capture_output=True)
    print(f"before = {args.against}, after = this tree; s per simulated s, best of {args.rounds} rounds")
    print(f"{'run loop':<34} {'before':>7} {'after':>7} {'after/before':>13}")
    for label, *_ in CASES:
        b, a = min(loop[(label, "before")]), min(loop[(label, "after")])
        print(f"{label:<34} {b:7.3f} {a:7.3f} {a / b:13.3f}")
    print(f"{'vdcsim run, 12 s less 2 s':<34}")
    for name in ("paper_3module", "paper_3module_compliant"):
        b, a = ((min(e2e[(name, w, 12)]) - min(e2e[(name, w, 2)])) / 10 for w in trees)
        print(f"{name:<34} {b:7.3f} {a:7.3f} {a / b:13.3f}   (×{1 / b:.2f} and ×{1 / a:.2f} real time)")


if __name__ == "__main__":
    interrupts.script(main)
