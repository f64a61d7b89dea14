"""What the drives' hysteresis and transmission error cost each compliance mode, side by side in one
run: the paper scenario (2 s, estimates 30 % off, ideal network) for controller.compliance none,
deflection and dual, dual with the drive damping and with the transmission error's map too, on the paper arm's drives
as they are, with hysteresis, with the transmission error, and with both (robots/paper_3module_real_drives.yaml),
and each case's wall time.

    .venv/bin/python bench/drive_imperfections.py [--quantised] [--te-scale 0.5 1 2]

Per case: the link error's maximum and RMS per joint (µrad), the controller's own error
max |q_d − q_A| (what it holds q̂ to), the peak torque and the wall time per simulated second.
--quantised adds the 2^17-count motor encoder with a differenced velocity; --te-scale runs the
transmission error's cases with its amplitudes times each factor (how the error scales with it).
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from orchestrator.log.runlog import read_topics
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute
from controllers.description.robot import load_robot
from orchestrator.process import interrupts

ROOT = Path(__file__).resolve().parent.parent
MODES = {"none": "paper_3module_compliant", "deflection": "paper_3module_compliant_deflection",
         "dual": "paper_3module_compliant_dual", "damped": "paper_3module_compliant_damped",
         "mapped": "paper_3module_real_drives_mapped"}  # damped, and the transmission error's map (exact: the robot's)
QUANTISED = ["plant.encoder.counts_per_rev=131072", "plant.encoder.velocity=difference"]


def drives(te_scales=(1.0,)):
    """The drive cases: the real drives' robot with neither, either or both extras (the transmission
    error's amplitudes times each scale)."""
    real = load_robot(ROOT / "scenarios/robots/paper_3module_real_drives.yaml")

    def keep(hysteresis: bool, te: float):
        return real.model_copy(update={"name": real.name, "modules": [m.model_copy(update={
            "harmonic_drive": m.harmonic_drive.model_copy(update={
                "hysteresis": m.harmonic_drive.hysteresis if hysteresis else None,
                "transmission_error": [h.model_copy(update={"amplitude": te * h.amplitude})
                                       for h in m.harmonic_drive.transmission_error] if te else []})})
            for m in real.modules]})

    def te(scale):
        return "" if scale == 1.0 else f" ×{scale:g}"

    return {"ideal": keep(False, 0.0), "hysteresis": keep(True, 0.0),
            **{f"transmission error{te(x)}": keep(False, x) for x in te_scales},
            **{f"both{te(x)}": keep(True, x) for x in te_scales}}


def row(x, scale=1e6, f="{:7.1f}"):
    return " ".join(f.format(v * scale) for v in x)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quantised", action="store_true", help="2^17 counts a turn, differenced velocity")
    ap.add_argument("--te-scale", type=float, nargs="+", default=[1.0], help="the transmission error's amplitudes "
                                                                           "times these factors (default 1)")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    print(f"{'mode':<11}{'drives':<24}{'max |e| µrad':>24}{'RMS e µrad':>24}{'max|q_d−q_A| µrad':>24}"
          f"{'peak τ N m':>22}{'wall s/s':>10}")
    robots = drives(args.te_scale)
    for mode, name in MODES.items():
        for label, robot in robots.items():
            sc, _ = load_scenario(ROOT / "scenarios" / f"{name}.yaml", QUANTISED if args.quantised else [])
            sc = sc.model_copy(update={"robot": robot})
            out = tmp / f"{mode}-{label}.mcap".replace(" ", "_")
            s = execute(sc, robot, out, fmu_dir=tmp / "fmus")
            j = read_topics(out)["/joints"]
            held = np.abs(j["qd"] - j["q_measured"]).max(axis=0)

            print(f"{mode:<11}{label:<24}{row(s.max_error):>24}{row(s.rms_error):>24}{row(held):>24}"
                  f"{row(s.peak_torque, 1.0, '{:6.3f}'):>22}{s.wall_time / sc.duration:>10.2f}")


if __name__ == "__main__":
    interrupts.script(main)
