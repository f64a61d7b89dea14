"""A run's reported numbers against what its own log shows, and the loss policies by the values the
controllers hold: the summary is recomputed from the logged topics, τ_a from the logged torques."""
import math

import numpy as np
import pytest
from tests.support.scenarios import scenario, write

from orchestrator.cosim.network import DELIVERED, FATES, KINDS, LOST, NOT_SENT
from orchestrator.log.runlog import messages, read_topics, summary_of
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute

PERIODS = 150
LIMIT = 6.0  # N m: joint 2 of the paper motion needs more in its first periods (8.4 N m peak)


@pytest.fixture(scope="module")
def fmu_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("fmu-cache")


def run(tmp_path, fmu_cache, name, **changes):
    sc, robot = load_scenario(write(tmp_path, scenario(duration=PERIODS * 1e-3, **changes), f"{name}.yaml"))
    out = tmp_path / f"{name}.mcap"
    summary = execute(sc, robot, out, fmu_dir=fmu_cache)
    return summary, read_topics(out), out


@pytest.mark.parametrize("network", [
    {},  # ideal: the compiled cycle
    {"latency": {"type": "normal", "mean": 1e-4, "std": 1e-4}, "loss": 0.05, "deadline": 0.4},
])
def test_the_summary_is_what_the_log_shows(tmp_path, fmu_cache, network):
    summary, d, out = run(tmp_path, fmu_cache, "summary", network=network)
    e, tau = d["/joints"]["error"], d["/torques"]["tau"]
    assert e.shape == (PERIODS, 3)
    for reported in (summary.as_dict(), summary_of(out)):  # what the run returns and what the log keeps
        assert reported["duration"] == pytest.approx(PERIODS * 1e-3, abs=1e-15)
        assert np.array_equal(reported["max_error"], np.abs(e).max(axis=0))
        assert np.allclose(reported["rms_error"], np.sqrt((e**2).mean(axis=0)), rtol=1e-12, atol=0)
        assert np.array_equal(reported["peak_torque"], np.abs(tau).max(axis=0))
        net = messages(d)
        for i, kind in enumerate(KINDS):
            for fate, name in FATES.items():
                logged = int(np.count_nonzero((net["kind"] == i) & (net["fate"] == fate)))
                assert reported["messages"][kind][name] == logged, (kind, name)
            assert sum(reported["messages"][kind].values()) == PERIODS * 3
    if network:  # the lossy run: lost and late messages happened and were counted
        assert 0 < summary.messages["B"]["lost"] and 0 < summary.messages["D"]["late"]


def tau_a(d):
    """τ_a of each module at each period start: τ − τ* as the FMU applies it (26), (28)."""
    return d["/torques"]["tau"] - d["/torques"]["tau_star"]


def test_hold_a_lost_d_leaves_tau_a_as_it_was_and_a_delivered_one_changes_it(tmp_path, fmu_cache):
    _, d, _ = run(tmp_path, fmu_cache, "hold", network={"loss": 0.1, "policy": "hold"})
    net = messages(d)
    ta = tau_a(d)
    scale = np.abs(ta).max()
    D = net["kind"] == 3
    held, changed = [], []
    for p, k, fate in zip(net["period"][D].astype(int), net["module"][D].astype(int) - 1, net["fate"][D]):
        if p + 1 >= len(ta):
            continue
        step = abs(ta[p + 1, k] - ta[p, k])  # τ_a at the next period start: what D of period p left
        (held if fate != DELIVERED else changed).append(step)
    assert len(held) > 10 and len(changed) > 100
    assert max(held) <= 1e-12 * scale  # the last τ_a received stays in force
    assert np.median(changed) > 1e-6 * scale  # a delivered D brings a new one


def test_skip_a_broken_cycle_sends_no_d_and_every_module_holds_its_tau_a(tmp_path, fmu_cache):
    _, d, _ = run(tmp_path, fmu_cache, "skip", network={"loss": 0.05, "policy": "skip"})
    net = messages(d)
    ta = tau_a(d)
    scale = np.abs(ta).max()
    broken = 0
    for p in range(PERIODS - 1):
        mine = net["period"] == p
        fates, kinds, module = net["fate"][mine], net["kind"][mine], net["module"][mine].astype(int) - 1
        if np.any(fates[kinds < 3] == LOST):  # A, B or C lost: the cycle stops before D
            broken += 1
            assert np.all(fates[kinds == 3] == NOT_SENT)
        assert np.all(net["bits"][mine][fates == NOT_SENT] == 0)  # nothing went on the wire
        for k in range(3):
            delivered = fates[(kinds == 3) & (module == k)][0] == DELIVERED
            step = abs(ta[p + 1, k] - ta[p, k])
            if delivered:  # a new τ_a, once the motion has started (at rest it barely moves)
                assert step > 1e-9 * scale or p < 5, (p, k)
            else:
                assert step <= 1e-12 * scale, (p, k)
    assert 10 < broken < PERIODS - 10  # 1 − 0.95⁹ ≈ 37 % of the cycles break before D


def test_the_logged_latencies_are_the_declared_distribution(tmp_path, fmu_cache):
    low, high = 5e-6, 6e-5
    _, d, _ = run(tmp_path, fmu_cache, "uniform", network={"latency": {"type": "uniform", "low": low, "high": high}})
    net = messages(d)
    lat = net["t_arrival"] - net["t_send"]
    assert lat.size == PERIODS * 12
    mean, std = (low + high) / 2, (high - low) / math.sqrt(12)
    assert abs(lat.mean() - mean) <= 4.5 * std / math.sqrt(lat.size)
    assert lat.std() == pytest.approx(std, rel=0.06)
    assert lat.min() >= low - 1e-15 and lat.max() <= high + 1e-15
    # each message leaves when the one it answers is in (no compute times here): A at the period
    # start, B at the last A's arrival, module k's C at its B's, D at the last C's
    for p in (0, 7, PERIODS - 1):
        mine = net["period"] == p
        order = np.lexsort((net["module"][mine], net["kind"][mine]))  # logged in arrival order
        kinds, send, arrive = (net[f][mine][order] for f in ("kind", "t_send", "t_arrival"))
        assert np.allclose(send[kinds == 0], p * 1e-3, rtol=0, atol=1e-15)
        assert np.allclose(send[kinds == 1], arrive[kinds == 0].max(), rtol=0, atol=1e-15)
        assert np.allclose(send[kinds == 2], arrive[kinds == 1], rtol=0, atol=1e-15)
        assert np.allclose(send[kinds == 3], arrive[kinds == 2].max(), rtol=0, atol=1e-15)


def test_a_torque_limit_is_applied_counted_and_logged_where_it_acts(tmp_path, fmu_cache):
    """Joint 2 limited below the paper motion's torque: the log shows the command and the delivered
    torque apart exactly where the command is beyond the limit, the summary counts those periods, the
    joints without a limit are untouched, and the error grows where the actuator falls short."""
    import yaml

    from tests.support.scenarios import ROBOT

    data = yaml.safe_load(open(ROBOT))
    data["robot"]["modules"][1]["joint"]["torque_limit"] = LIMIT
    (tmp_path / "limited_robot.yaml").write_text(yaml.safe_dump(data))
    free, d_free, _ = run(tmp_path, fmu_cache, "free")
    summary, d, _ = run(tmp_path, fmu_cache, "limited", robot=str(tmp_path / "limited_robot.yaml"))
    tq = d["/torques"]
    beyond = np.abs(tq["tau"]) > np.array([np.inf, LIMIT, np.inf])
    assert beyond[:, 1].sum() > 0 and not beyond[:, [0, 2]].any()
    assert np.array_equal(summary.saturated, beyond.sum(axis=0))
    assert np.array_equal(tq["tau_applied"][~beyond], tq["tau"][~beyond])
    assert np.all(np.abs(tq["tau_applied"][beyond[:, 1], 1]) == LIMIT)
    assert not free.saturated.any() and np.array_equal(d_free["/torques"]["tau_applied"], d_free["/torques"]["tau"])
    assert summary.max_error[1] > free.max_error[1]
