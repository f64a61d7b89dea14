"""The plants side by side in one run: the paper's scenarios on the Exudyn arm, on the same arm
exported as a C plant FMU (`vdcsim export-plant`, stepped by the compiled loop through its FMI
functions) and, where pythonfmu and Pinocchio are installed, on the Pinocchio arm of
examples/pinocchio_plant (a Python FMU); each a supervised run with its log, alternating, best of
a few rounds (and the real-time factor its summary gives: the loop beside its log's writer); and
each run's loop alone (no log, no process of its own). Real-time factors (simulated s per wall s)
and each plant's against Exudyn's.

    .venv/bin/python bench/plant_fmu.py [--rounds 3] [--duration 2.0]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import yaml

from orchestrator.apps.export_plant import export_plant
from orchestrator.cosim.loop import CoSimulation
from orchestrator.process import interrupts
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"


def _with_plant(folder: Path, name: str, fmu: dict) -> Path:
    path = folder / f"{name}_{Path(fmu['path']).stem}.yaml"
    path.write_text(yaml.safe_dump({"extends": str(SCENARIOS / f"{name}.yaml"), "plant": {"fmu": fmu}}))
    return path


def _pinocchio(folder: Path) -> dict | None:
    """The Pinocchio example's plant entry (its scenario's mapping and parameters), built; None
    without pythonfmu or Pinocchio."""
    try:
        import pinocchio  # noqa: F401 - only whether it is there
        import pythonfmu  # noqa: F401 - only whether it is there
    except ImportError:
        return None
    import importlib.util

    spec = importlib.util.spec_from_file_location("pinocchio_build", ROOT / "examples" / "pinocchio_plant" / "build.py")
    build = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build)
    entry = yaml.safe_load((SCENARIOS / "pinocchio_plant.yaml").read_text())["plant"]["fmu"]
    return {**entry, "path": str(build.build(folder / "PinocchioArm.fmu"))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=2.0, help="simulated s per run")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        pinocchio = _pinocchio(folder)
        cases = []
        for name in ("paper_3module", "paper_3module_compliant"):
            sc, robot = load_scenario(SCENARIOS / f"{name}.yaml")
            fmu = export_plant(sc, robot, folder / f"{name}_plant.fmu", sc.fmus.fmi_version, SCENARIOS / f"{name}.yaml")
            plants = {"Exudyn": SCENARIOS / f"{name}.yaml", "C plant FMU": _with_plant(folder, name, {"path": str(fmu)})}
            if pinocchio and name == "paper_3module":
                plants["Pinocchio FMU"] = _with_plant(folder, name, pinocchio)
            cases.append((name, plants))
        sets = [f"duration={args.duration}"]
        print(f"{'scenario':<24} {'plant':<14} {'run s':>7} {'× real time':>12} {'vs Exudyn':>10} {'loop s':>7} "
              f"{'× real time':>12} {'vs Exudyn':>10} {'logged loop ×':>14}")
        for name, plants in cases:
            run, loop = ({label: float("inf") for label in plants} for _ in range(2))
            logged = {label: 0.0 for label in plants}
            for _ in range(args.rounds):
                for label, path in plants.items():
                    sc, robot = load_scenario(path, sets)
                    start = time.perf_counter()
                    summary = execute(sc, robot, folder / "run.mcap")
                    run[label] = min(run[label], time.perf_counter() - start)
                    logged[label] = max(logged[label], summary.real_time_factor)
                    sim = CoSimulation(sc, robot)
                    try:
                        start = time.perf_counter()
                        sim.run()
                        loop[label] = min(loop[label], time.perf_counter() - start)
                    finally:
                        sim.close()
            for label in plants:
                print(f"{name:<24} {label:<14} " + " ".join(
                    f"{w[label]:>7.3f} {args.duration / w[label]:>12.2f} {w['Exudyn'] / w[label]:>9.2f}×"
                    for w in (run, loop)) + f" {logged[label]:>14.1f}")
    print("(run: a supervised run with its MCAP log, its process's start-up included; loop: the run loop alone; "
          "logged loop: the run's own real-time factor, its loop beside the log's writer; "
          f"best of {args.rounds}, alternating; vs Exudyn > 1: faster than the Exudyn plant in the same run)")


if __name__ == "__main__":
    interrupts.script(main)
