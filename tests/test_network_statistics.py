"""The network model's randomness against the distributions the scenario declares, and the bus's
arrival times against hand-computed ones. Every expected value here comes from the distribution's
closed form or from the frame arithmetic written out below, never from the model under test."""
import math

import numpy as np
import pytest

from orchestrator.cosim.network import DELIVERED, LATE, LOST, NetworkModel
from orchestrator.scenario.model import Network

N_DRAWS = 20_000
N_MODULES = 3


def model(seed=11, **network) -> NetworkModel:
    return NetworkModel(Network.model_validate(network), N_MODULES, np.random.default_rng(seed))


def latencies(net: NetworkModel, kind="A", periods=N_DRAWS // N_MODULES) -> np.ndarray:
    out = []
    for p in range(periods):
        t0 = p * 1e-3
        if kind in "AC":
            msgs = net.uplink(kind, p, [t0] * N_MODULES, t0 + 1.0)
        else:
            msgs = net.downlink(kind, p, t0, t0 + 1.0)
        out += [m.t_arrival - m.t_send for m in msgs]
    return np.array(out)


def phi(x):
    return math.exp(-0.5 * x * x) / math.sqrt(2 * math.pi)


def Phi(x):
    return 0.5 * (1 + math.erf(x / math.sqrt(2)))


def within(sample_mean, mean, std, n, sigmas=4.5):
    """|x̄ − μ| within a few standard errors (a 4.5 σ band: false alarms ~1e-5 per check)."""
    return abs(sample_mean - mean) <= sigmas * std / math.sqrt(n)


@pytest.mark.parametrize("kind", ["A", "B", "C", "D"])
def test_uniform_latency_has_the_uniform_mean_spread_and_bounds(kind):
    low, high = 20e-6, 80e-6
    lat = latencies(model(latency={"type": "uniform", "low": low, "high": high}), kind)
    mean, std = (low + high) / 2, (high - low) / math.sqrt(12)
    assert within(lat.mean(), mean, std, lat.size)
    assert lat.std() == pytest.approx(std, rel=0.03)
    assert lat.min() >= low and lat.max() <= high
    # the whole interval is used: both ends are approached (P(no draw in the outer 1 %) ≈ e^-200)
    assert lat.min() < low + 0.01 * (high - low) and lat.max() > high - 0.01 * (high - low)
    # and evenly: each tenth of it holds a tenth of the draws (a binomial band)
    counts, _ = np.histogram(lat, bins=10, range=(low, high))
    p = 0.1
    assert np.all(np.abs(counts - lat.size * p) <= 4.5 * math.sqrt(lat.size * p * (1 - p)))


@pytest.mark.parametrize("mean, std", [(50e-6, 20e-6), (10e-6, 20e-6)])
def test_normal_latency_is_a_normal_clipped_at_zero(mean, std):
    """max(0, X) with X ~ N(μ, σ²): E = μΦ(a) + σφ(a), E[·²] = (μ² + σ²)Φ(a) + μσφ(a), a = μ/σ, and
    a mass Φ(−a) at exactly zero."""
    lat = latencies(model(latency={"type": "normal", "mean": mean, "std": std}))
    a = mean / std
    m1 = mean * Phi(a) + std * phi(a)
    m2 = (mean**2 + std**2) * Phi(a) + mean * std * phi(a)
    sd = math.sqrt(m2 - m1**2)
    assert within(lat.mean(), m1, sd, lat.size)
    assert lat.std() == pytest.approx(sd, rel=0.03)
    p0 = Phi(-a)
    zeros = np.count_nonzero(lat == 0.0)
    assert abs(zeros - lat.size * p0) <= 4.5 * math.sqrt(lat.size * p0 * (1 - p0)) + 1
    # above zero, the draws are the normal's: its quartiles there
    for qtile in (0.25, 0.5, 0.75):
        level = p0 + qtile * (1 - p0)  # of the clipped variable
        z = _normal_quantile(level)
        assert np.quantile(lat, level) == pytest.approx(mean + std * z, abs=0.03 * std)


def _normal_quantile(p):
    lo, hi = -10.0, 10.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if Phi(mid) < p else (lo, mid)
    return 0.5 * (lo + hi)


def test_fixed_latency_is_exact():
    lat = latencies(model(latency={"type": "fixed", "value": 37e-6}), periods=10)
    assert np.abs(lat - 37e-6).max() <= 1e-18  # t_arrival − t_send: exact up to the times' rounding


@pytest.mark.parametrize("loss", [0.01, 0.2])
def test_loss_is_a_binomial_with_the_declared_rate_and_independent_of_kind(loss):
    net = model(loss=loss)
    fates = []
    for p in range(N_DRAWS // (4 * N_MODULES)):
        for kind in "ABCD":
            msgs = (net.uplink(kind, p, [0.0] * N_MODULES, 1.0) if kind in "AC" else net.downlink(kind, p, 0.0, 1.0))
            fates += [(kind, m.fate) for m in msgs]
    n = len(fates)
    lost = sum(f == LOST for _, f in fates)
    assert abs(lost - n * loss) <= 4.5 * math.sqrt(n * loss * (1 - loss))
    for kind in "ABCD":  # each kind alone too
        mine = [f for k, f in fates if k == kind]
        lost_k = sum(f == LOST for f in mine)
        assert abs(lost_k - len(mine) * loss) <= 4.5 * math.sqrt(len(mine) * loss * (1 - loss))
    # and the counts the summary reports are these
    assert sum(int(net.counts[k][LOST]) for k in "ABCD") == lost
    assert sum(int(net.counts[k][DELIVERED]) for k in "ABCD") == n - lost


def test_no_loss_loses_nothing_and_late_is_arrival_after_the_deadline():
    net = model(latency={"type": "uniform", "low": 0.0, "high": 1e-4})
    msgs = [m for p in range(2000) for m in net.uplink("A", p, [0.0] * N_MODULES, 5e-5)]
    lat = np.array([m.t_arrival for m in msgs])
    fates = np.array([m.fate for m in msgs])
    assert np.array_equal(fates == LATE, lat > 5e-5) and np.all((fates == LATE) | (fates == DELIVERED))
    assert abs(np.count_nonzero(fates == LATE) - msgs.__len__() / 2) <= 4.5 * math.sqrt(len(msgs) / 4)


def test_the_draws_are_the_seeds_in_the_documented_order():
    """No loss to draw: the latencies of A are the seed's normal draws, module by module, clipped at 0."""
    net = model(seed=21, latency={"type": "normal", "mean": 5e-5, "std": 2e-5})
    got = [m.t_arrival - m.t_send for m in net.uplink("A", 0, [0.0] * N_MODULES, 1.0)]
    want = np.maximum(0.0, np.random.default_rng(21).normal(5e-5, 2e-5, N_MODULES))
    assert np.allclose(got, want, rtol=0, atol=1e-18)


def test_same_seed_same_draws_other_seed_other_draws():
    spec = {"latency": {"type": "normal", "mean": 5e-5, "std": 2e-5}, "loss": 0.05}
    a, b, c = (latencies(model(seed=s, **spec), periods=100) for s in (4, 4, 5))
    assert np.array_equal(a, b) and not np.array_equal(a, c)


# -- the bus: absolute arrival times, from the frame arithmetic -------------------------------------
# payload per module: A 2 numbers (q, q̇), B 27 (q̇_r, C_kV, C_kVr, d/dt C_kVr, C_kR_I g, q_d, q̇_d, q̈_d,
# seq, t0), C 12 (A_kF*_r, C_kF*_r), D 1 (τ_a)
RATE, HOP, HEADER, WORD = 10e6, 2e-6, 64, 64


def bus(**extra) -> NetworkModel:
    return model(latency={"type": "bus", "bit_rate": RATE, "hop_delay": HOP, "header_bits": HEADER,
                          "word_bits": WORD, **extra})


def test_bus_uplink_polls_module_after_module_with_hops_to_each():
    net = bus()
    msgs = net.uplink("A", 0, [1e-4] * 3, 1.0)
    wire = (64 + 2 * 64) / 10e6  # 19.2 µs per reply
    # module 1: starts at 100 µs; module 2 is polled once module 1's reply is in, and so on
    a1 = 1e-4 + wire + 1 * HOP
    a2 = a1 + wire + 2 * HOP
    a3 = a2 + wire + 3 * HOP
    assert [m.t_arrival for m in msgs] == pytest.approx([a1, a2, a3], abs=1e-15)
    assert [m.t_send for m in msgs] == pytest.approx([1e-4, a1, a2], abs=1e-15)
    assert [m.bits for m in msgs] == [192] * 3
    # C, ready at different times: a module ready late waits for itself, not for the bus
    wire_c = (64 + 12 * 64) / 10e6
    c = net.uplink("C", 0, [5e-4, 5e-4, 9e-4], 1.0)
    c1 = 5e-4 + wire_c + HOP
    c2 = c1 + wire_c + 2 * HOP
    c3 = 9e-4 + wire_c + 3 * HOP
    assert [m.t_arrival for m in c] == pytest.approx([c1, c2, c3], abs=1e-15)


def test_bus_downlink_is_one_broadcast_frame_and_each_hop_delays_it():
    net = bus()
    wire = (64 + 3 * 27 * 64) / 10e6  # one frame with every module's B: 525.2 µs
    msgs = net.downlink("B", 0, 2e-4, 1.0)
    end = 2e-4 + wire
    assert [m.t_arrival for m in msgs] == pytest.approx([end + HOP, end + 2 * HOP, end + 3 * HOP], abs=1e-15)
    assert all(m.t_send == 2e-4 and m.bits == 64 + 3 * 27 * 64 for m in msgs)
    # the bus is busy until the frame is out: a D ready earlier waits for it
    d = net.downlink("D", 0, 3e-4, 1.0)
    end_d = end + (64 + 3 * 64) / 10e6
    assert [m.t_arrival for m in d] == pytest.approx([end_d + HOP, end_d + 2 * HOP, end_d + 3 * HOP], abs=1e-15)


def test_bus_word_size_and_jitter_per_frame():
    net = bus(word_bits=32, jitter={"type": "fixed", "value": 7e-6})
    msgs = net.downlink("D", 0, 0.0, 1.0)
    end = (64 + 3 * 32) / 10e6 + 7e-6
    assert [m.t_arrival for m in msgs] == pytest.approx([end + HOP, end + 2 * HOP, end + 3 * HOP], abs=1e-15)
    up = net.uplink("A", 1, [1e-3] * 3, 2e-3)
    a1 = 1e-3 + (64 + 2 * 32) / 10e6 + HOP + 7e-6
    assert up[0].t_arrival == pytest.approx(a1, abs=1e-15) and up[0].bits == 128


def test_bus_jitter_is_drawn_once_per_frame_from_its_distribution():
    net = bus(jitter={"type": "uniform", "low": 0.0, "high": 4e-6})
    extra = []
    for p in range(3000):
        t0 = p * 1.0  # far apart: the bus is free at each start
        msgs = net.downlink("D", p, t0, t0 + 1.0)
        base = t0 + (64 + 3 * 64) / 10e6
        extra.append(msgs[0].t_arrival - base - HOP)
        # one draw per frame: every module sees the same jitter
        assert msgs[2].t_arrival - msgs[0].t_arrival == pytest.approx(2 * HOP, abs=1e-12)
    extra = np.array(extra)
    assert within(extra.mean(), 2e-6, 4e-6 / math.sqrt(12), extra.size, sigmas=5)
    assert extra.min() >= -1e-12 and extra.max() <= 4e-6 + 1e-12


def test_compute_times_follow_their_distributions():
    net = model(compute_master={"type": "uniform", "low": 1e-5, "high": 3e-5},
                compute_slave={"type": "normal", "mean": 4e-5, "std": 5e-6})
    cm = np.array([net.compute_master() for _ in range(N_DRAWS)])
    cs = np.array([net.compute_slave() for _ in range(N_DRAWS)])
    assert within(cm.mean(), 2e-5, 2e-5 / math.sqrt(12), cm.size) and cm.min() >= 1e-5 and cm.max() <= 3e-5
    assert within(cs.mean(), 4e-5, 5e-6, cs.size) and cs.std() == pytest.approx(5e-6, rel=0.03)


def test_a_message_at_its_deadline_is_in_time_and_one_after_it_late():
    net = model(latency={"type": "fixed", "value": 5e-4})
    on_time = net.uplink("A", 0, [0.0] * N_MODULES, 5e-4)  # arrives exactly at the deadline
    late = net.uplink("A", 1, [0.0] * N_MODULES, 5e-4 - 1e-9)
    assert all(m.fate == DELIVERED for m in on_time) and all(m.fate == LATE for m in late)
