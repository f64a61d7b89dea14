"""Wall-clock seconds per simulated second of the Exudyn plant alone, torques updated at 1 kHz.

    .venv/bin/python bench/plant_speed.py [--duration 1.0]

Robots are generated (controllers.description.robot.generated_robot, alternating axes) for n = 3, 6, 12, 24;
the held torque is the static torque plus a 1 kHz sampled sinusoid. Two step sizes: 1 ms without
friction (the friction's smooth sign makes h = 1 ms unstable) and the default 0.1 ms with it.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from controllers.description.robot import generated_robot
from plant_exudyn.plant import Plant
from plant_exudyn.settings import PlantSettings
from orchestrator.process import interrupts

T = 1e-3  # torque update period


def seconds_per_second(robot, settings: PlantSettings, duration: float, repeats: int = 3) -> float:
    """The best of a few runs: this machine is shared and noisy."""
    best = np.inf
    for _ in range(repeats):
        plant = Plant(robot, settings)
        tau0 = plant.static_torque(np.zeros(robot.n))
        steps = int(round(duration / T))
        start = time.perf_counter()
        for i in range(steps):
            plant.set_torque(tau0 + 0.5 * np.sin(2 * np.pi * 2.0 * i * T))
            plant.advance((i + 1) * T)
        best = min(best, (time.perf_counter() - start) / duration)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0, help="simulated seconds per measurement")
    args = ap.parse_args()
    cases = [("rigid", 1e-3, False), ("compliant", 1e-3, False), ("rigid", 1e-4, True), ("compliant", 1e-4, True)]
    ns = (3, 6, 12, 24)
    print(f"{'variant':<10} {'step':>7} {'friction':>8} " + " ".join(f"{'n=' + str(n):>9}" for n in ns)
          + f" {'growth':>8}")
    for variant, step, friction in cases:
        walls = [seconds_per_second(generated_robot(n, seed=n, twisted=False),
                                    PlantSettings(variant=variant, step=step, friction=friction), args.duration)
                 for n in ns]
        exponent = np.polyfit(np.log(ns), np.log(walls), 1)[0]
        print(f"{variant:<10} {step:>7.0e} {str(friction):>8} " + " ".join(f"{w:>9.4f}" for w in walls)
              + f" {'n^' + format(exponent, '.2f'):>8}")
    print("(wall-clock s per simulated s; below 1 is faster than real time)")


if __name__ == "__main__":
    interrupts.script(main)
