"""The ``vdcsim`` command line. Exit codes: 0 ok, 1 run failed, 2 bad input."""
from __future__ import annotations

import argparse
import sys

import numpy as np
from rich.console import Console
from rich.table import Table

from controllers import codegen
from fmus import build as fmu_build
from controllers.reference import inverse_dynamics
from controllers.robot import load_robot
from controllers.trajectory import paper_experiment
from controllers.yamlio import InputError

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def cmd_robot(args) -> int:
    """Validate a robot description and report its data and the torques of the paper's motion."""
    robot = load_robot(args.robot)
    out = Console()
    table = Table(title=f"{robot.name}: {robot.n} modules ({args.robot})")
    for col in ("module", "link a kg", "link b kg", "I_m kg m²", "N", "F_c N m", "b N m s", "d N m", "harmonic drive K1/K2/K3 N m/rad"):
        table.add_column(col, justify="right")
    for m in robot.modules:
        hd = m.harmonic_drive
        table.add_row(m.name, f"{m.link_a.mass:g}", f"{m.link_b.mass:g}", f"{m.joint.I_m:.4g}", f"{m.joint.gear_ratio:g}",
                      f"{m.joint.coulomb:g}", f"{m.joint.viscous:g}", f"{m.joint.disturbance:g}",
                      f"{hd.K1:.3g}/{hd.K2:.3g}/{hd.K3:.3g}" if hd else "rigid")
    out.print(table)
    # The feed-forward torques the paper's motion (q_kd = k q_d, §4) needs, by the VDC inverse dynamics.
    t = np.arange(0.0, args.duration + 1e-12, 1e-3)
    tau = np.array([inverse_dynamics(robot, *paper_experiment(ti, robot.n)) for ti in t])
    table = Table(title=f"rigid-body torques along the paper's trajectory, {t[-1]:g} s at 1 kHz (no friction)")
    for col in ("joint", "q_d(end) rad", "τ(0) N m", "max |τ| N m", "at t s"):
        table.add_column(col, justify="right")
    q_end = paper_experiment(t[-1], robot.n)[0]
    for k in range(robot.n):
        i = int(np.argmax(np.abs(tau[:, k])))
        table.add_row(str(k + 1), f"{q_end[k]:.4f}", f"{tau[0, k]:.4f}", f"{abs(tau[i, k]):.4f}", f"{t[i]:.3f}")
    out.print(table)
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="vdcsim", description="Networked VDC co-simulation workbench")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("robot", help="validate a robot YAML and show its data and the paper's torques")
    p.add_argument("robot", help="robot description YAML (top-level key 'robot')")
    p.add_argument("--duration", type=float, default=2.0, help="seconds of the paper's trajectory (default 2)")
    p.set_defaults(func=cmd_robot)
    for name, module, text in (("build-fmus", fmu_build, "build the controller FMUs (FMI 2.0 and 3.0)"),
                               ("codegen", codegen, "generate the CasADi regressor C code into fmus/generated")):
        p = sub.add_parser(name, help=text, description=text)
        module.add_arguments(p)
        p.set_defaults(func=module.run)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as exc:
        for problem in exc.problems:
            print(f"error: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
