"""What a command costs before and after its work, against Python importing numpy, measured side by
side (the commands alternate, so that the machine's drift hits them alike):

    .venv/bin/python bench/startup.py [--rounds 5]

Prints the median wall time of each, its ratio to `python -c "import numpy"`, and for `vdcsim run`
of the paper scenario (2 s) the whole command against its loop's own time (the log's summary
wall_time): what start-up, the supervisor's child, the FMU loads and the log's end add.
"""
from __future__ import annotations

import argparse
import json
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


def timed(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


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
        timed(cases["vdcsim run (paper, 2 s)"])  # FMU builds and the native loop cached, as for a user's second run
        times = {name: [] for name in cases}
        loops = []
        for _ in range(args.rounds):
            for name, command in cases.items():
                times[name].append(timed(command))
            loops.append(loop_time(log))
    base = statistics.median(times["python -c 'import numpy'"])
    print(f"{'command':<28} {'median s':>9} {'× numpy':>8}")
    for name, values in times.items():
        print(f"{name:<28} {statistics.median(values):>9.3f} {statistics.median(values) / base:>8.2f}")
    whole, loop = statistics.median(times["vdcsim run (paper, 2 s)"]), statistics.median(loops)
    print(f"vdcsim run: the whole command {whole:.3f} s, its loop {loop:.3f} s: {whole / loop:.2f}× the loop")


if __name__ == "__main__":
    interrupts.script(main)
