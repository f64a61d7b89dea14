"""The transmission error's map fitted to a calibration run (orchestrator/apps/te_map.py): against a
closed-form signal, against the plant's own error (the robot file's harmonics, which the fit never
reads), and as the map the damped run then uses."""
import numpy as np
import pytest
import yaml

from orchestrator.apps.te_map import fit, of_log, scenario_fragment
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute
from tests.support.checks import ROOT
from tests.support.cli import vdcsim

SCENARIOS = ROOT / "scenarios"


def test_the_fit_recovers_harmonics_under_a_smooth_wind_up():
    """θ − q_link = φ(θ) − e(N θ): a wind-up smooth in θ (gravity's cosine, a drift) and two harmonics."""
    theta = np.linspace(-0.3, 0.8, 40_000)
    N, truth = 80.0, [(1, 4e-5, 0.7), (2, 1.2e-4, -2.1)]
    e = sum(a * np.sin(i * N * theta + p) for i, a, p in truth)
    got = fit(theta, theta - (2e-4 * np.cos(theta) + 3e-5 * theta ** 2 - e), N)
    for (i, a, p), (gi, ga, gp) in zip(truth, got.harmonics):
        assert gi == i and ga == pytest.approx(a, rel=1e-6) and gp == pytest.approx(p, abs=1e-6)
    assert got.residual < 1e-10 and got.turns == pytest.approx(N * 1.1 / (2 * np.pi))


@pytest.fixture(scope="module")
def calibration(tmp_path_factory):
    folder = tmp_path_factory.mktemp("te_map")
    sc, robot = load_scenario(SCENARIOS / "paper_3module_te_calibration.yaml", [])
    execute(sc, robot, folder / "calibration.mcap", fmu_dir=folder / "fmus")
    return folder, robot


def test_the_calibration_run_gives_the_drives_own_error_and_its_map_keeps_the_link_within_1e_4(calibration):
    folder, robot = calibration
    maps = of_log(folder / "calibration.mcap")
    for k, (m, mod) in enumerate(zip(maps, robot.modules), start=1):
        truth = [(h.order, h.amplitude, h.phase) for h in mod.harmonic_drive.transmission_error]
        print(f"\njoint {k}: fitted", [(i, round(a * 1e6, 2), round(p, 4)) for i, a, p in m.harmonics],
              "truth", [(i, a * 1e6, p) for i, a, p in truth], f"residual {m.residual * 1e6:.2f} µrad")
        for (i, a, p), (ti, ta, tp) in zip(m.harmonics, truth):
            assert i == ti and a == pytest.approx(ta, rel=0.02) and abs(np.angle(np.exp(1j * (p - tp)))) < 0.01
        assert m.residual < 5e-6
    (folder / "calibrated.yaml").write_text(yaml.safe_dump(
        {"extends": str(SCENARIOS / "paper_3module_real_drives_mapped.yaml"), "name": "calibrated",
         **scenario_fragment(maps)}))
    sc, robot = load_scenario(folder / "calibrated.yaml", [])
    assert sc.controller.compliance.transmission_error.harmonics is not None
    summary = execute(sc, robot, folder / "calibrated.mcap", fmu_dir=folder / "fmus")
    print("the calibrated map's run: max |e| µrad", summary.max_error * 1e6)
    assert np.all(summary.max_error <= 1e-4)


def test_te_map_prints_the_map_and_its_scenario_keys(calibration):
    folder, _ = calibration
    table = vdcsim("te-map", folder / "calibration.mcap")
    assert table.returncode == 0 and "residual RMS µrad" in table.stdout, table.stderr
    keys = vdcsim("te-map", folder / "calibration.mcap", "--yaml")
    assert keys.returncode == 0 and len(yaml.safe_load(keys.stdout)["controller"]["compliance"]
                                        ["transmission_error"]["harmonics"]) == 3


def test_a_log_that_cannot_calibrate_is_refused_naming_why(tmp_path):
    without = tmp_path / "plain.mcap"
    assert vdcsim("run", SCENARIOS / "paper_3module_compliant_real_drives.yaml", "--set", "duration=0.2",
                  "-o", without, "-q").returncode == 0
    run = vdcsim("te-map", without)
    assert run.returncode == 2 and "logging.sensors: true" in run.stderr and "Traceback" not in run.stderr, run.stderr
    short = tmp_path / "short.mcap"  # the paper's motion: joint 1 turns its wave generator 1.25 times
    assert vdcsim("run", SCENARIOS / "paper_3module_compliant_real_drives.yaml", "--set", "logging.sensors=true",
                  "-o", short, "-q").returncode == 0
    run = vdcsim("te-map", short)
    assert run.returncode == 2 and "joint 1 turned its wave generator 1.25 times" in run.stderr, run.stderr
    run = vdcsim("te-map", short, "--start", "50")
    assert run.returncode == 2 and "--start/--end: 0 sensor records in the window" in run.stderr, run.stderr
    rigid = tmp_path / "rigid.mcap"
    assert vdcsim("run", SCENARIOS / "paper_3module.yaml", "--set", "logging.sensors=true", "--set", "duration=0.2",
                  "-o", rigid, "-q").returncode == 0
    run = vdcsim("te-map", rigid)
    assert run.returncode == 2 and "a rigid plant has neither a wind-up nor a transmission error" in run.stderr, \
        run.stderr


def test_harmonics_for_another_number_of_joints_are_refused_naming_the_key():
    run = vdcsim("validate", SCENARIOS / "paper_3module_real_drives_mapped.yaml", "--set",
                 "controller.compliance.transmission_error.harmonics=[[{order: 1, amplitude: 1.0e-5}]]")
    assert run.returncode == 2 and ("controller.compliance.transmission_error.harmonics: 1 joints' harmonics given; "
                                    "the robot has 3 joints") in run.stderr, run.stderr
