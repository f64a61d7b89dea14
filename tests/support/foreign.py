"""The mixed-toolchain example's PD controller FMU (examples/pd_controller), built by the tests."""
import importlib.util

from tests.support.checks import ROOT

PD_BUILD = ROOT / "examples" / "pd_controller" / "build.py"


def pd_builder():
    """The example's build(out, source) function."""
    spec = importlib.util.spec_from_file_location("pd_build", PD_BUILD)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.build
