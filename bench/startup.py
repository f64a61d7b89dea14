"""What a command costs before and after its work, against Python importing numpy, measured side by
side (the commands alternate, so that the machine's drift hits them alike):

    .venv/bin/python bench/startup.py [--rounds 5]

Prints the median wall time of each, its ratio to `python -c "import numpy"`, and for `vdcsim run`
of the paper scenario (2 s) the whole command against its loop's own time (the log's summary
wall_time): what start-up, the supervisor's child, the FMU loads and the log's end add; where
a run's time goes: the interpreter's start and exit, the imports, the scenario, the loop and what is
around it; and the imports one by one, in the order a run makes them (each the time it adds to
those before it).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from orchestrator.process import interrupts

ROOT = Path(__file__).resolve().parent.parent
VDCSIM = [sys.executable, "-m", "orchestrator.cli"]
PAPER = str(ROOT / "scenarios" / "paper_3module.yaml")


# as a user's Python runs them: with the modules' bytecode cached (where the environment says not to
# write it, vdcsim's own modules would be compiled from source by every command, ~0.15 s)
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def timed(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=ENV)
    return time.perf_counter() - start


# what `vdcsim run -q` does, its steps timed: the process's own clock from the first line
PHASES = """
import time; t0 = time.perf_counter()
import gc, json, sys
import orchestrator.cli
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute
t1 = time.perf_counter()
sc, robot = load_scenario(sys.argv[1], [])
t2 = time.perf_counter()
loop = execute(sc, robot, sys.argv[2]).wall_time
t3 = time.perf_counter()
print(json.dumps({"imports": t1 - t0, "scenario": t2 - t1, "loop": loop, "around the loop": t3 - t2 - loop}))
gc.freeze()
"""


# the libraries a run imports, then vdcsim's modules that use them: each step's time is what it adds
IMPORTS = ["numpy", "pydantic", "yaml", "controllers.description.robot", "orchestrator.scenario.load",
           "exudyn", "fmpy", "google.protobuf", "mcap", "mcap_protobuf.writer", "orchestrator.supervision.run",
           "orchestrator.cosim.loop"]
IMPORTING = """
import importlib, json, sys, time
out = {}
for name in sys.argv[1:]:
    t = time.perf_counter(); importlib.import_module(name); out[name] = time.perf_counter() - t
print(json.dumps(out))
"""


def imports() -> dict[str, float]:
    out = subprocess.run([sys.executable, "-c", IMPORTING, *IMPORTS], check=True, capture_output=True,
                         text=True, env=ENV).stdout
    return json.loads(out)


def phases(log: Path) -> dict[str, float]:
    """Where the time of a run goes: the steps PHASES times, and the interpreter's start and exit (the
    whole process's wall time less theirs)."""
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", PHASES, PAPER, str(log)], check=True, capture_output=True,
                         text=True, env=ENV).stdout
    whole, parts = time.perf_counter() - start, json.loads(out)
    return {"interpreter start and exit": whole - sum(parts.values()), **parts}


def loop_time(log: Path) -> float:
    from orchestrator.log.runlog import read_metadata

    return json.loads(read_metadata(log)["summary"]["json"])["wall_time"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "paper.mcap"
        cases = {"python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
                 "vdcsim --version": [*VDCSIM, "--version"],
                 "vdcsim validate (paper)": [*VDCSIM, "validate", PAPER],
                 "vdcsim run (paper, 2 s)": [*VDCSIM, "run", PAPER, "-o", str(log), "-q"]}
        timed(cases["vdcsim run (paper, 2 s)"])  # FMU builds, the native loop and bytecode cached, as for a user's second run
        times = {name: [] for name in cases}
        loops, steps, each = [], [], []
        for _ in range(args.rounds):
            for name, command in cases.items():
                times[name].append(timed(command))
            loops.append(loop_time(log))
            steps.append(phases(log))
            each.append(imports())
    base = statistics.median(times["python -c 'import numpy'"])
    print(f"{'command':<28} {'median s':>9} {'× numpy':>8}")
    for name, values in times.items():
        print(f"{name:<28} {statistics.median(values):>9.3f} {statistics.median(values) / base:>8.2f}")
    whole, loop = statistics.median(times["vdcsim run (paper, 2 s)"]), statistics.median(loops)
    print(f"vdcsim run: the whole command {whole:.3f} s, its loop {loop:.3f} s: {whole / loop:.2f}× the loop")
    print("where a run's time goes (medians; the set-up, the loop's process's start and the log's end are "
          "'around the loop'):")
    for name in steps[0]:
        value = statistics.median(s[name] for s in steps)
        print(f"  {name:<30} {value:>6.3f} s  {value / base:>5.2f}× numpy")
    print("the imports one by one (medians; each what it adds to those above it):")
    for name in IMPORTS:
        value = statistics.median(e[name] for e in each)
        print(f"  {name:<30} {value:>6.3f} s  {value / base:>5.2f}× numpy")


if __name__ == "__main__":
    interrupts.script(main)
