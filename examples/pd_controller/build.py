"""Build pd_controller.fmu beside this file: the C source compiled against the FMI 2.0 headers
(as fmpy ships them), packed with its modelDescription.xml and sources.

    .venv/bin/python examples/pd_controller/build.py
"""
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import fmpy

from orchestrator.process import interrupts

HERE = Path(__file__).resolve().parent


def build(out: Path = HERE / "pd_controller.fmu", source: Path = HERE / "pd_controller.c") -> Path:
    cc = shutil.which("cc") or shutil.which("gcc")
    with tempfile.TemporaryDirectory() as tmp:
        lib = Path(tmp) / "pd_controller.so"
        subprocess.run([cc, "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror",
                        f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-o", str(lib), str(source)],
                       check=True)
        with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(HERE / "modelDescription.xml", "modelDescription.xml")
            z.write(lib, f"binaries/{fmpy.platform}/pd_controller.so")
            z.write(source, "sources/pd_controller.c")
    return out


def main() -> int:
    try:
        print(build(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE / "pd_controller.fmu"))
    except subprocess.CalledProcessError as exc:  # the compiler said why on stderr
        print(f"error: compiling {exc.cmd[-1]} failed (exit {exc.returncode})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    interrupts.script(main)
