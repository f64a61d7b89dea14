"""Build PythonPD.fmu beside this file from python_pd.py with pythonfmu (a test dependency of
vdcsim: make test installs it, or pip install pythonfmu).

    .venv/bin/python examples/python_controller/build.py
"""
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent


def build(out: Path = HERE / "PythonPD.fmu", source: Path = HERE / "python_pd.py") -> Path:
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(source), "-d", tmp], check=True,
                       capture_output=True, text=True)
        shutil.move(Path(tmp) / "PythonPD.fmu", out)
    return out


if __name__ == "__main__":
    print(build())
