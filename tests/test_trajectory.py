"""Desired trajectories: derivatives by central differences, the paper's profile, continuity."""
import numpy as np
import pytest
from tests.support.scenarios import scenario, write

from controllers import trajectory as tj
from orchestrator.log.runlog import read_topics
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute

CASES = {
    "quintic": lambda t: tj.quintic_blend(t, [0.1, -0.2], [0.5, 0.3], 1.3),
    "sinusoid": lambda t: tj.sinusoid(t, [0.1, 0.0], [0.2, 0.05], [1.5, 3.0], [0.3, -1.0]),
    "segments": lambda t: tj.segments(t, [0.0, 0.0], [[0.2, -0.1], [0.1, 0.4], [0.3, 0.3]], [0.5, 0.7, 0.4]),
}


@pytest.mark.parametrize("name", CASES)
def test_rates_are_the_derivatives_of_the_positions(name):
    f, h = CASES[name], 1e-6
    for t in np.linspace(0.01, 1.9, 40):
        q, qd, qdd = f(t)
        assert np.allclose((f(t + h)[0] - f(t - h)[0]) / (2 * h), qd, atol=1e-7)
        assert np.allclose((f(t + h)[1] - f(t - h)[1]) / (2 * h), qdd, atol=1e-5)


@pytest.mark.parametrize("name", CASES)
def test_a_column_of_times_gives_the_scalar_samples_bit_for_bit(name):
    f = CASES[name]
    t = np.concatenate([np.linspace(-0.1, 2.0, 997), [0.5, 1.2, 1.3, 1.6]])  # segment ends and blend ends too
    column = f(t[:, None])
    for i, ti in enumerate(t):
        for got, want in zip(column, f(float(ti))):
            assert np.array_equal(got[i], want), (name, ti)


def test_segments_rest_at_each_waypoint_and_hold_the_last():
    ways, durs = [[0.2, -0.1], [0.1, 0.4]], [0.5, 0.7]
    for t_end, target in ((0.5, ways[0]), (1.2, ways[1]), (5.0, ways[1])):
        q, qd, qdd = tj.segments(t_end, [0.0, 0.0], ways, durs)
        assert np.allclose(q, target) and np.allclose(qd, 0) and np.allclose(qdd, 0, atol=1e-9)


def test_the_papers_profile():
    q, qd, qdd = tj.paper_experiment(1.0)
    assert np.allclose(q, [0.0785, 0.157, 0.2355]) and np.allclose(qd, 0) and np.allclose(qdd, 0, atol=1e-12)
    q, qd, _ = tj.paper_experiment(0.5)
    assert np.allclose(q, 0.5 * np.array([0.0785, 0.157, 0.2355])) and np.all(qd > 0)


def _rest_to_rest(t, q0, q1, T):
    """The quintic s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ from q0 to q1 over T, written out here."""
    tau = np.clip(t / T, 0.0, 1.0)
    return q0 + (q1 - q0) * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)


def _sinusoid(t):
    return np.array([0.02, 0.03, 0.04]) * np.sin(2 * np.pi * 2.0 * t + np.array([0.0, 0.5, -0.3]))


def _segments(t):
    first = _rest_to_rest(t, 0.0, np.array([0.02, 0.04, 0.06]), 0.03)
    return first if t < 0.03 else _rest_to_rest(t - 0.03, np.array([0.02, 0.04, 0.06]), 0.0, 0.03)


@pytest.mark.parametrize("spec, closed_form, bound", [
    ({"type": "sinusoid", "offset": 0.0, "amplitude": [0.02, 0.03, 0.04], "frequency": 2.0, "phase": [0.0, 0.5, -0.3]},
     _sinusoid, 8e-5),
    ({"type": "segments", "start": 0.0, "segments": [{"to": [0.02, 0.04, 0.06], "duration": 0.03},
                                                     {"to": 0.0, "duration": 0.03}]}, _segments, 2.5e-3),
], ids=["sinusoid", "segments"])
def test_scenarios_run_every_trajectory_type_and_log_its_samples(tmp_path, spec, closed_form, bound):
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.06, trajectory=spec)))
    out = tmp_path / "traj.mcap"
    execute(sc, robot, out)
    j = read_topics(out)["/joints"]
    assert len(j["t"]) == 60
    assert np.allclose(j["qd"], [closed_form(t) for t in j["t"]], rtol=0, atol=1e-15)
    # the arm follows: the slow sinusoid to the paper's precision; the segments are a hard test (0.06 rad
    # in 30 ms from rest, while the estimates are still 30 % off): measured 60 µrad and 1.9 mrad
    err = np.abs(j["error"]).max()
    print(f"\n{spec['type']}: max |e| {err:.3g} rad")
    assert err < bound
