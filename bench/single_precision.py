"""The module controller in single precision (fmus.precision: single, float arithmetic as on a
Cortex-M4F) against the double build, side by side: the paper scenario's link error in the closed
loop, rigid and compliant, and, open loop on one recorded run, how far each of the controller's
quantities drifts from the double build's.

    .venv/bin/python bench/single_precision.py
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from orchestrator.apps.embedded.replay import host_replay, recorded, run_parameters
from orchestrator.fmi.fmu_cache import default_fmu
from orchestrator.process import interrupts
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute

ROOT = Path(__file__).resolve().parent.parent
QUANTITIES = ["tau", "tau_star", "qdot_r", "C.A_Fstar_r[1]", "theta_hat_A[1]", "theta_hat_C[1]", "I_m_hat", "d_hat"]


def closed_loop() -> None:
    print("closed loop, max |e| per joint (µrad)")
    for name in ("paper_3module", "paper_3module_compliant"):
        for precision in ("double", "single"):
            sc, robot = load_scenario(ROOT / "scenarios" / f"{name}.yaml", [f"fmus.precision={precision}"])
            e = execute(sc, robot, None).max_error * 1e6
            print(f"  {name:<26} {precision:<7} " + " ".join(f"{x:9.4f}" for x in e))


def open_loop() -> None:
    sc, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml", ["logging.sensors=true", "fmus.fmi_version=2"])
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "paper.mcap"
        execute(sc, robot, log)
        print("open loop on the recorded run, module 2: max |single − double| / max |double|")
        rec, parameters = recorded(log)[1], run_parameters(sc, robot)[1]
        y = {precision: host_replay(default_fmu("module", robot.n, 2, precision=precision), parameters, rec,
                                    outputs=QUANTITIES) for precision in ("double", "single")}
    scale = np.abs(y["double"]).max(axis=0)
    for i, name in enumerate(QUANTITIES):
        gap = np.abs(y["single"][:, i] - y["double"][:, i]).max()
        print(f"  {name:<16} {gap / scale[i]:9.2e}  (max |double| {scale[i]:.4g})")


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # --help: this, not the bench
    closed_loop()
    open_loop()


if __name__ == "__main__":
    interrupts.script(main)
