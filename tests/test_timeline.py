"""The run's timeline: ticks and periods, the order of events between ticks, the trajectory's samples."""
import numpy as np

from controllers import trajectory as tj
from orchestrator.cosim.timeline import DESIRED_BLOCK, PRIO_A, PRIO_B, PRIO_D, SAME_INSTANT, Timeline


def timeline(**kw):
    return Timeline(T=1e-3, ticks=10, duration=kw.pop("duration", 0.01),
                    desired=lambda t: tj.quintic_blend(t, [0.0, 0.1], [0.5, -0.2], 0.7))


def test_ticks_and_periods():
    tl = timeline(duration=2.0)
    assert tl.periods == 2000 and tl.h == 1e-4
    assert tl.time(3, 0) == 3e-3 and tl.time(3, 7) == 3e-3 + 7e-4
    assert tl.end(3) == 3e-3 + 1e-3  # the deadline instant of period 3, as the network computes it


def test_events_run_in_time_then_message_order_and_a_tick_goes_first_at_its_instant():
    tl, seen = timeline(), []
    for t, prio, name in [(2e-4, PRIO_D, "D"), (1e-4, PRIO_B, "B"), (1e-4, PRIO_A, "A"), (3e-4, PRIO_A, "late"),
                          (1e-4, PRIO_A, "A2")]:
        tl.push(t, prio, lambda te, n: seen.append((te, n)), name)
    tl.run_before(1e-4)  # the tick at 1e-4 runs before the events of that instant
    assert seen == []
    tl.run_before(2e-4)
    assert seen == [(1e-4, "A"), (1e-4, "A2"), (1e-4, "B")]  # by priority, then in the order pushed
    tl.run_through(3e-4 - SAME_INSTANT / 2)  # an event at the end of a period counts to it
    assert [n for _, n in seen] == ["A", "A2", "B", "D", "late"]
    tl.push(4e-4, PRIO_A, lambda te: seen.append((te, "next")))
    tl.run_through(3.5e-4)  # and none after it
    assert seen[-1][1] == "late"


def test_an_event_can_push_another_that_runs_in_the_same_pass():
    tl, seen = timeline(), []

    def first(t):
        seen.append("first")
        tl.push(t + 1e-5, PRIO_B, lambda te: seen.append("second"))

    tl.push(1e-4, PRIO_A, first)
    tl.run_through(1e-3)
    assert seen == ["first", "second"]


def test_the_sampled_trajectory_is_the_trajectory_at_each_period_start():
    tl = timeline(duration=1.0)
    f = lambda t: tj.quintic_blend(t, [0.0, 0.1], [0.5, -0.2], 0.7)  # noqa: E731
    for p in (0, 1, DESIRED_BLOCK - 1, DESIRED_BLOCK, 3 * DESIRED_BLOCK + 5, 999):
        for got, want in zip(tl.desired_at(p), f(p * 1e-3)):
            assert np.array_equal(got, want), p


def test_progress_is_reported_a_few_times_a_second_of_wall_time_and_at_the_end():
    from orchestrator.supervision.supervise import PROGRESS_INTERVAL, Reports

    seen = []
    report = Reports(lambda t, wall: seen.append((t, wall)))
    for i, now in enumerate([100.0, 100.05, 100.19, 100.21, 100.3, 100.42, 100.43]):
        report(i * 1e-3, i * 0.5, now)  # the loop's own wall time is what gets reported
    report(9e-3, 7.0, 100.5, last=True)
    assert PROGRESS_INTERVAL == 0.2
    assert seen == [(0.0, 0.0), (3e-3, 1.5), (5e-3, 2.5), (9e-3, 7.0)]
