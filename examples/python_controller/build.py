"""Build PythonPD.fmu beside this file from python_pd.py with pythonfmu (a test dependency of
vdcsim: make test installs it, or pip install pythonfmu).

    .venv/bin/python examples/python_controller/build.py
"""
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from orchestrator.process import interrupts

HERE = Path(__file__).resolve().parent


def build(out: Path = HERE / "PythonPD.fmu", source: Path = HERE / "python_pd.py") -> Path:
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(source), "-d", tmp], check=True,
                       capture_output=True, text=True)
        shutil.move(Path(tmp) / "PythonPD.fmu", out)
    return out


def main() -> int:
    try:
        import pythonfmu  # noqa: F401 - it builds the FMU, in a process of its own
    except ImportError:
        print("error: pythonfmu is not installed: make test installs it (or: .venv/bin/pip install "
              "-c constraints.txt pythonfmu)", file=sys.stderr)
        return 2
    try:
        print(build())
    except subprocess.CalledProcessError as exc:  # pythonfmu's own message, without our traceback
        print(f"error: pythonfmu could not build the FMU:\n{exc.stderr.strip()}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    interrupts.script(main)
