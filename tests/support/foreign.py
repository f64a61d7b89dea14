"""The mixed-toolchain examples' PD controller FMUs (examples/pd_controller in C, examples/python_controller
with pythonfmu), built by the tests."""
import importlib.util

from tests.support.checks import ROOT

PD_BUILD = ROOT / "examples" / "pd_controller" / "build.py"
PYTHON_PD_BUILD = ROOT / "examples" / "python_controller" / "build.py"


def _builder(script):
    spec = importlib.util.spec_from_file_location(script.parent.name + "_build", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.build


def pd_builder():
    """The C example's build(out, source) function."""
    return _builder(PD_BUILD)


def python_pd_builder():
    """The pythonfmu example's build(out, source) function."""
    return _builder(PYTHON_PD_BUILD)
