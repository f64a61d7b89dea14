"""Values that are valid numbers but not what the user meant in the key's unit: refused with exit 2,
the value and the unit expected (a trajectory in degrees, a latency in µs, a bus in Mbit/s, a run
shorter than a period), or warned before the run (most cycles late, records asked for faster than
the periods that make them). Each check is held against the arithmetic it stands for."""
import numpy as np
import yaml
import pytest

from controllers.trajectory import quintic_blend
from orchestrator import cli
from orchestrator.scenario.checks import warnings
from orchestrator.scenario.load import load_scenario
from tests.support.checks import ROOT

PAPER = str(ROOT / "scenarios" / "paper_3module.yaml")


def validate(capsys, *overrides):
    code = cli.main(["validate", PAPER, *(a for o in overrides for a in ("--set", o))])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("override, key, texts", [
    ("trajectory.end=[4.5,9,13.5]", "trajectory.end", ["joint 2's desired angle reaches 9 rad", "(9° would be 0.1571 rad)"]),
    ("trajectory.start=-3.5", "trajectory.start", ["joint 1's desired angle reaches -3.5 rad"]),
    ("network.latency.value=100", "network.latency.value", ["100 s is at or beyond the period",
                                                             "T = 1/rates.master = 0.001 s", "100 µs is 1e-4"]),
    ("network.compute_slave={type: uniform, low: 2e-3, high: 3e-3}", "network.compute_slave.low",
     ["0.002 s is at or beyond the period"]),
    ("network.latency={type: bus, bit_rate: 100}", "network.latency.bit_rate",
     ["100 bit/s takes 1.28 s for the shortest frame", "100 Mbit/s is 1e8"]),
    ("duration=5e-4", "duration", ["0.0005 s is shorter than one period"]),
])
def test_a_value_in_the_wrong_unit_is_refused_with_the_unit_it_expects(capsys, override, key, texts):
    code, err = validate(capsys, override)
    assert code == 2 and f"--set {override}: {key}: " in err, err
    for text in texts:
        assert text in err, (text, err)


def test_the_joint_limits_and_the_peak_rate_are_the_trajectorys_own(capsys):
    """Just inside passes and just outside fails, at the limits the robot file gives (±π rad,
    10 rad/s) and at the quintic's peak rate 15/8 Δq/T (from the blend itself, by differences)."""
    assert validate(capsys, "trajectory.end=[3.14,0.1,0.1]")[0] == 0
    assert validate(capsys, "trajectory.end=[3.1416,0.1,0.1]")[0] == 2
    t = np.linspace(0, 0.3, 30001)
    q = np.array([quintic_blend(ti, [0.0], [1.0], 0.3)[0][0] for ti in t])
    peak = np.max(np.diff(q) / np.diff(t))  # rad/s for 1 rad in 0.3 s
    assert peak == pytest.approx(15 / 8 / 0.3, rel=1e-6)
    reach = 10.0 / peak  # the step that reaches 10 rad/s
    assert validate(capsys, f"trajectory.end=[{reach * 0.999},0,0]", "trajectory.duration=0.3")[0] == 0
    code, err = validate(capsys, f"trajectory.end=[{reach * 1.001},0,0]", "trajectory.duration=0.3")
    assert code == 2 and "beyond its velocity limit 10 rad/s" in err, err
    code, err = validate(capsys, "trajectory={type: sinusoid, amplitude: 0.5, frequency: 4, phase: 1.5708}")
    assert code == 2 and "12.57 rad/s" in err  # 2π · 4 Hz · 0.5 rad


def test_a_latency_just_below_the_period_runs_but_is_warned_for(capsys, tmp_path):
    code, err = validate(capsys, "network.latency.value=9.9e-4")
    assert code == 0 and "a cycle takes 0.00396 s on average" in err and "most cycles will be late" in err
    sc, robot = load_scenario(PAPER, ["network.latency.value=2.4e-4"])
    assert warnings(sc, robot) == []  # 4 × 240 µs fits a 1 ms period
    sc, robot = load_scenario(PAPER, ["network.latency.value=2.4e-4", "network.compute_master={type: fixed, value: 1e-4}"])
    assert any("0.00116 s on average" in w for w in warnings(sc, robot))  # + 2 master computations


def test_records_asked_for_faster_than_the_periods_are_warned_for(capsys):
    code, err = validate(capsys, "logging.plant_rate=5000")
    assert code == 0 and "logging.plant_rate: 5000 Hz is above the master rate 1000 Hz" in err
    assert "logging.display_rate" not in err


@pytest.mark.parametrize("override, text", [
    ("controller.lambda=1e308", "λ = 1e+308 1/s is above 10 × the slave rate (100000 1/s)"),
    ("controller.k_ratio=1e308", "k / I_m = 1e+308 1/s is above 10 × the slave rate"),
    ("controller.k=0", "joint 1: 0 N m s/rad; a joint's gain k must be above 0"),
    ("controller.k=[0.5,1,-2]", "joint 3: -2 N m s/rad"),
])
def test_gains_no_loop_can_follow_are_refused(capsys, override, text):
    code, err = validate(capsys, override)
    assert code == 2 and text in err, err
    assert validate(capsys, "controller.lambda=99000")[0] == 0  # just below the bound: valid (if unwise)


@pytest.mark.parametrize("change, key", [
    ({"joint": {"gear_ratio": 1e308}}, "joint.gear_ratio"), ({"link_a": {"mass": 1e308}}, "link_a.mass"),
    ({"A_U_T": {"translation": [1e308, 0, 0]}}, "A_U_T.translation[0]"),
    ({"joint": {"rotor_inertia": 1e300}}, "joint.rotor_inertia"),
])
def test_robot_data_whose_products_overflow_are_refused_at_their_key(tmp_path, capsys, change, key):
    robot = tmp_path / "big.yaml"
    robot.write_text(yaml.safe_dump({"robot": {"extends": str(ROOT / "scenarios" / "robots" / "paper_3module.yaml"),
                                               "name": "big", "modules": {"module1": change}}}))
    assert cli.main(["robot", str(robot)]) == 2
    err = capsys.readouterr().err
    assert f"robot.modules[0].{key}: Input should be less than or equal to" in err and "Traceback" not in err, err
