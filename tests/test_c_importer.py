"""The pythonfmu example FMU in a C importer (as fmusim and the FMU Compliance Checker load FMUs):
its binary does not link libpython, so it loads only with that Python preloaded and told where it
and pythonfmu live — exactly what docs/exchange.md says an importer needs. A minimal importer in C
(tests/support/c_importer) shows both: refused as it is, and the PD law's torque with the three
variables set."""
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy import read_model_description

from tests.support.foreign import python_pd_builder

HERE = Path(__file__).resolve().parent / "support" / "c_importer"
pytestmark = pytest.mark.skipif(shutil.which("cc") is None, reason="the importer is compiled here")


@pytest.fixture(scope="module")
def unpacked(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("c-importer")
    fmu = python_pd_builder()(tmp / "PythonPD.fmu")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp / "fmu")
    importer = tmp / "importer"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Werror", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
                    "-o", str(importer), str(HERE / "importer.c"), "-ldl"], check=True)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    binary = next((tmp / "fmu" / "binaries").glob("*/*.so"))
    args = [str(importer), str(binary), md.guid, (tmp / "fmu" / "resources").as_uri(), str(vr["q_ref"]), "0.1",
            str(vr["torque"]), "5", "1e-4"]
    return args, md


def run(args, env):
    return subprocess.run(args, capture_output=True, text=True, timeout=120, env=env)


def test_as_it_is_the_binary_does_not_load_in_a_c_importer(unpacked):
    args, _ = unpacked
    out = run(args, {"PATH": "/usr/bin:/bin"})
    assert out.returncode == 2 and "undefined symbol: _Py" in out.stderr, out.stderr


def test_with_its_python_preloaded_and_found_it_runs_the_pd_law(unpacked):
    args, md = unpacked
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    site = Path(fmpy.__file__).parent.parent  # the environment's site-packages, which holds pythonfmu too
    env = {"PATH": "/usr/bin:/bin", "LD_PRELOAD": str(libpython), "PYTHONHOME": sys.base_prefix,
           "PYTHONPATH": str(site)}
    out = run(args, env)
    assert out.returncode == 0, out.stderr
    kp = float(next(v.start for v in md.modelVariables if v.name == "kp"))
    assert [float(x) for x in out.stdout.split()] == [kp * 0.1] * 5  # τ = kp (q_ref − 0), from the first step
