"""The drive damping's gain rule and inputs (docs/drive-damping.md); what it does to the paper arm's
drive modes is in tests/test_paper.py."""
import numpy as np
import pinocchio as pin
import pytest

from controllers.description.robot import generated_robot
from controllers.settings import DriveDamping, damping_gains, link_inertia, module_settings
from orchestrator.scenario.load import load_scenario
from tests.support.checks import ROOT
from tests.support.cli import vdcsim
from tests.support.pinocchio_model import build

DAMPED = ROOT / "scenarios" / "paper_3module_compliant_damped.yaml"


@pytest.mark.parametrize("n, seed", [(3, 4), (6, 2)])
def test_the_gain_is_twice_the_ratio_times_the_drives_frequency_with_its_rotor_held(n, seed, rng):
    """α_k = 2 ratio √(K1_k / J_k), J_k the link side's inertia about joint k with the others held:
    Pinocchio's joint-space inertia (CRBA, no armature) at a random pose."""
    robot = generated_robot(n, seed)
    q0 = rng.uniform(-1, 1, n)
    model = build(robot)
    J = np.diag(pin.crba(model, model.createData(), q0))
    K1 = np.array([m.harmonic_drive.K1 for m in robot.modules])
    assert link_inertia(robot, q0) == pytest.approx(J, rel=1e-9)
    J_k = link_inertia(robot, q0)
    assert damping_gains(DriveDamping(ratio=0.4), robot, J_k) == pytest.approx(0.8 * np.sqrt(K1 / J), rel=1e-9)
    assert damping_gains(DriveDamping(gain=[10.0 * k for k in range(n)]), robot, J_k) == pytest.approx(10.0 * np.arange(n))


def test_the_scenario_gives_each_module_its_gain_corner_and_inertia():
    """α_k, ω_d, ω_g,k = roll_off ω_k and J_k (the desired acceleration's wind-up J_k q̈_kd / K1 left
    undamped) per module; J_k from Pinocchio's CRBA at the start pose, also where the gains are given
    per joint."""
    sc, robot = load_scenario(DAMPED, [])
    d = sc.controller.compliance.damping
    J = np.diag(pin.crba(model := build(robot), model.createData(), np.zeros(robot.n)))
    K1 = np.array([m.harmonic_drive.K1 for m in robot.modules])
    got = [s.compliance for s in module_settings(sc.controller, robot, sc.T)]
    assert [c.alpha for c in got] == pytest.approx(0.6 * np.sqrt(K1 / J), rel=1e-9) and d.ratio == 0.3
    assert all(c.omega_d == d.corner == 10.0 and c.mode == "dual" for c in got)
    assert [c.J for c in got] == pytest.approx(J, rel=1e-9)
    assert d.roll_off == 4.0 and [c.omega_g for c in got] == pytest.approx(4.0 * np.sqrt(K1 / J), rel=1e-9)
    given = load_scenario(DAMPED, ["controller.compliance.damping={gain: [50, 60, 70]}"])[0]
    got = [s.compliance for s in module_settings(given.controller, robot, sc.T)]
    assert [c.alpha for c in got] == [50, 60, 70] and [c.J for c in got] == pytest.approx(J, rel=1e-9)
    assert [c.omega_g for c in got] == pytest.approx(4.0 * np.sqrt(K1 / J), rel=1e-9)
    off = [s.compliance for s in module_settings(load_scenario(DAMPED, ["controller.compliance.damping=null"])[0]
                                                 .controller, robot, sc.T)]
    assert all(c.alpha == 0.0 for c in off)


@pytest.mark.parametrize("override, message", [
    ("controller.compliance.mode=deflection", "controller.compliance: damping needs mode: dual"),
    ("controller.compliance.damping.gain=100", "give ratio (α from the robot's data) or gain (α per joint, 1/s), "
                                               "not both or neither"),
    ("controller.compliance.damping={gain: [1, 2]}", "controller.compliance.damping.gain: 2 values given; the robot "
                                                     "has 3 joints"),
    ("controller.compliance.damping={gain: [1, -5, 2]}", "joint 2: α = -5 1/s; the drive damping's gain must be at "
                                                         "least 0"),
    ("controller.compliance.damping={ratio: 500}", "controller.compliance.damping.ratio: the drive damping's α = "),
    ("controller.compliance.damping.corner=0", "controller.compliance.damping.corner: Input should be greater than 0"),
])
def test_bad_damping_is_refused_naming_the_key(override, message):
    run = vdcsim("validate", DAMPED, "--set", override)
    assert run.returncode == 2 and message in run.stderr and "Traceback" not in run.stderr, run.stderr


MAPPED = ROOT / "scenarios" / "paper_3module_real_drives_mapped.yaml"


@pytest.mark.parametrize("overrides, message", [
    (["controller.compliance.damping=null", "controller.compliance.mode=none"],
     "controller.compliance: transmission_error needs mode: deflection or dual"),
    (["controller.compliance.transmission_error.scale=-1"],
     "controller.compliance.transmission_error.scale: Input should be greater than or equal to 0"),
    (["controller.compliance.transmission_error.offest=1"], "unknown key (did you mean 'offset'?)"),
])
def test_a_bad_transmission_error_map_is_refused_naming_the_key(overrides, message):
    run = vdcsim("validate", MAPPED, *(x for o in overrides for x in ("--set", o)))
    assert run.returncode == 2 and message in run.stderr and "Traceback" not in run.stderr, run.stderr


def test_a_map_beyond_the_fmus_harmonics_is_refused_and_one_of_drives_without_an_error_warned(tmp_path):
    harmonics = "".join(f"\n          - {{order: {i}, amplitude: 1.0e-5}}" for i in range(1, 6))
    (tmp_path / "robot.yaml").write_text(
        f"robot:\n  extends: {ROOT / 'scenarios/robots/paper_3module_real_drives.yaml'}\n  modules:\n"
        f"    module2:\n      harmonic_drive:\n        transmission_error:{harmonics}\n")
    (tmp_path / "s.yaml").write_text(f"extends: {MAPPED}\nrobot: robot.yaml\n")
    run = vdcsim("validate", tmp_path / "s.yaml")
    line = next(i for i, text in enumerate(MAPPED.read_text().splitlines(), 1) if "transmission_error:" in text)
    assert run.returncode == 2 and (f"{MAPPED.name}:{line}: controller.compliance.transmission_error: joint 2's "
                                    "drive has 5 transmission-error harmonics") in run.stderr, run.stderr
    run = vdcsim("validate", DAMPED, "--set", "controller.compliance.transmission_error={scale: 1}")
    assert run.returncode == 0 and "the robot's drives have no transmission error" in run.stderr, run.stderr
