"""The monitor: the divergence check names the joint and the bound it crossed; the summary's
statistics of no period and the real-time factor."""
import numpy as np
import pytest

from orchestrator.cosim.monitor import Monitor, RunFailed, Summary
from orchestrator.cosim.network import FATES, KINDS
from tests.support.checks import PAPER_ROBOT

from controllers.description.robot import load_robot


@pytest.fixture
def monitor():
    return Monitor(load_robot(PAPER_ROBOT), max_error=0.5, T=1e-3)  # limits ±3.14 rad, 10 rad/s


@pytest.mark.parametrize("joint, q, qdot, e, reason", [
    (2, [0.0, 0.1, 0.0], [0.0, 10.5, 0.0], [0.0, 0.0, 0.0], "exceeded its velocity limit"),
    (3, [0.0, 0.0, 3.2], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "left its position limits"),
    (3, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.1, -0.6], "exceeded divergence.max_error"),
    (2, [0.0, np.nan, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "has a non-finite state"),
])
def test_the_first_bound_crossed_is_named_with_its_joint(monitor, joint, q, qdot, e, reason):
    with pytest.raises(RunFailed) as info:
        monitor.check(0.25, np.array(q), np.array(qdot), np.array(e))
    assert str(info.value).startswith(f"diverged: joint {joint} {reason} at t = 0.25 s"), str(info.value)


def test_within_every_bound_nothing_happens(monitor):
    monitor.check(0.1, np.array([3.1, -3.1, 0.0]), np.array([9.9, -9.9, 0.0]), np.array([0.49, -0.49, 0.0]))


def test_statistics_of_no_period_and_of_some(monitor):
    counts = np.zeros((len(KINDS), len(FATES)), dtype=np.int64)
    empty = monitor.summary(0.0, "interrupted", counts)
    assert empty.duration == 0.0 and np.array_equal(empty.rms_error, np.zeros(3)) and empty.stopped == "interrupted"
    monitor.period(np.zeros(3), np.array([3.0, -4.0, 0.0]), np.array([1.0, -2.0, 0.5]))
    assert np.array_equal(monitor.summary(0.1, None, counts).rms_error, [3.0, 4.0, 0.0])  # one period: |e|
    monitor.period(np.zeros(3), np.array([-4.0, 3.0, 1.0]), np.array([0.5, 1.0, -0.25]))
    s = monitor.summary(0.5, None, counts)
    assert s.duration == pytest.approx(2e-3) and np.array_equal(s.max_error, [4.0, 4.0, 1.0])
    assert np.allclose(s.rms_error, [np.sqrt(12.5), np.sqrt(12.5), np.sqrt(0.5)], rtol=1e-15)
    assert np.array_equal(s.peak_torque, [1.0, 2.0, 0.5])


def test_real_time_factor():
    s = Summary(2.0, 0.5, np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), {})
    assert s.real_time_factor == 4.0 and s.as_dict()["real_time_factor"] == 4.0
    assert Summary(2.0, 0.0, np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), {}).real_time_factor == float("inf")
