"""The mixed-toolchain examples' FMUs, built by the tests: the PD controllers (examples/pd_controller
in C, examples/python_controller with pythonfmu) and the Pinocchio plant (examples/pinocchio_plant)."""
import importlib.util

from tests.support.checks import ROOT

PD_BUILD = ROOT / "examples" / "pd_controller" / "build.py"
PYTHON_PD_BUILD = ROOT / "examples" / "python_controller" / "build.py"
PINOCCHIO_ARM_BUILD = ROOT / "examples" / "pinocchio_plant" / "build.py"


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


def pinocchio_arm_builder():
    """The Pinocchio plant example's build(out, robot, source) function."""
    return _builder(PINOCCHIO_ARM_BUILD)


def faulty_pd_scenarios(folder, faults: dict, duration: float, headers: str = "") -> dict:
    """fault → a scenario (the paper's, `duration` s, flushed every 0.01 s) whose module 3 is the C PD
    example with that fault: faults maps a name to (an anchor in pd_controller.c, the code put after
    it); headers go before the source (the includes the code needs)."""
    import yaml

    source, build, out = (ROOT / "examples" / "pd_controller" / "pd_controller.c").read_text(), pd_builder(), {}
    for name, (anchor, code) in faults.items():
        assert source.count(anchor) == 1, name
        patched = folder / f"{name}.c"
        patched.write_text(headers + source.replace(anchor, anchor + code + "\n"))
        fmu = build(folder / f"{name}.fmu", patched)
        data = yaml.safe_load((ROOT / "scenarios" / "mixed_toolchain.yaml").read_text())
        data.update(extends=str(ROOT / "scenarios" / "paper_3module.yaml"), duration=duration,
                    logging={"flush_interval": 0.01})
        data["fmus"]["modules"][3]["path"] = str(fmu)
        out[name] = folder / f"{name}.yaml"
        out[name].write_text(yaml.safe_dump(data))
    return out
