"""Build PinocchioArm.fmu beside this file: the paper's arm written as URDF by vdcsim, packed with
pinocchio_arm.py by pythonfmu (test dependencies of vdcsim: make test installs them).

    .venv/bin/python examples/pinocchio_plant/build.py [ROBOT.yaml]
"""
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from controllers.description.robot import load_robot
from controllers.description.urdf import urdf
from orchestrator.process import interrupts

HERE = Path(__file__).resolve().parent
PAPER_ARM = HERE.parent.parent / "scenarios" / "robots" / "paper_3module.yaml"


def build(out: Path = HERE / "PinocchioArm.fmu", robot: Path = PAPER_ARM, source: Path = HERE / "pinocchio_arm.py") -> Path:
    with tempfile.TemporaryDirectory() as tmp:
        description = Path(tmp) / "arm.urdf"
        description.write_text(urdf(load_robot(robot)))
        subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(source), "-d", tmp,
                        str(description)], check=True, capture_output=True, text=True)
        shutil.move(Path(tmp) / "PinocchioArm.fmu", out)
    return out


def main() -> int:
    try:
        import pinocchio  # noqa: F401 - the FMU's dynamics
        import pythonfmu  # noqa: F401 - it builds the FMU, in a process of its own
    except ImportError as exc:
        print(f"error: {exc.name} is not installed: make test installs it (or: .venv/bin/pip install "
              "-c constraints.txt pythonfmu pin)", file=sys.stderr)
        return 2
    try:
        print(build(robot=Path(sys.argv[1]) if len(sys.argv) > 1 else PAPER_ARM))
    except subprocess.CalledProcessError as exc:
        print(f"error: pythonfmu could not build the FMU:\n{exc.stderr.strip()}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    interrupts.script(main)
