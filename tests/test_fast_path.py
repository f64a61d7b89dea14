"""The compiled helpers (one C call per tick, the ideal A–D exchange in one C call) give the same
run as the Python tick and the event handlers, which run where no C compiler is at hand."""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from tests.support.checks import assert_same_logs, assert_same_records
from tests.support.scenarios import scenario, write

from orchestrator.cosim.exchange import InstantCycle, Messages
from orchestrator.cosim.loop import CoSimulation, RunFailed
from orchestrator.log.runlog import RunLog, read_metadata, read_topics
from orchestrator.scenario.load import load_scenario

pytestmark = pytest.mark.slow  # closed-loop runs and subprocesses: pytest -m 'not slow' skips them


def both_paths(tmp_path, **changes) -> dict:
    sc, robot = load_scenario(write(tmp_path, scenario(**changes)))
    logs = {}
    for compiled in (True, False):
        out = tmp_path / f"{compiled}.mcap"
        log = RunLog(out, 0.1)
        sim = CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus", compiled=compiled)
        logs[compiled, "exchange"] = type(sim.exchange)
        assert sim.nodes.compiled == compiled
        sim.run()
        sim.close()
        log.close()
        logs[compiled] = read_topics(out)
    return logs


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_compiled_tick_logs_the_same_run_as_the_python_tick(tmp_path, fmi):
    logs = both_paths(tmp_path, duration=0.05, fmus={"fmi_version": fmi},
                      network={"latency": {"type": "uniform", "low": 0.0, "high": 2e-4}, "loss": 0.02})
    assert logs[True, "exchange"] is logs[False, "exchange"] is Messages
    assert_same_logs(logs[True], logs[False])


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_compiled_ideal_cycle_logs_the_same_run_as_the_event_handlers(tmp_path, fmi):
    logs = both_paths(tmp_path, duration=0.1, fmus={"fmi_version": fmi}, logging={"power_flow_rate": 100.0})
    assert logs[True, "exchange"] is InstantCycle and logs[False, "exchange"] is Messages
    assert_same_logs(logs[True], logs[False])


@pytest.mark.parametrize("network", [{}, {"latency": {"type": "uniform", "low": 5e-5, "high": 1.5e-4}, "loss": 0.01}])
def test_without_a_log_the_compiled_cycle_gives_the_event_handlers_summary(tmp_path, network):
    """A sweep's run (no log, no diagnostics read): whole periods in C, on the ideal cycle or on a
    lossy network's messages, and the Python path give the same statistics."""
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.1, network=network)))
    summaries = {}
    for compiled in (True, False):
        sim = CoSimulation(sc, robot, fmu_dir=tmp_path / "fmus", compiled=compiled)
        assert isinstance(sim.exchange, InstantCycle) == (compiled and not network)
        assert (sim.periods is not None) == compiled
        summaries[compiled] = sim.run()
        sim.close()
    for field in ("max_error", "rms_error", "peak_torque"):
        assert np.array_equal(getattr(summaries[True], field), getattr(summaries[False], field)), field
    assert summaries[True].max_error.max() > 0
    assert summaries[True].messages == summaries[False].messages
    assert sum(summaries[True].messages["D"].values()) == 100 * 3  # 0.1 s of 1 kHz periods, 3 modules
    assert (summaries[True].messages["D"]["delivered"] == 100 * 3) == (not network)


def test_a_supervised_run_logs_what_the_loop_logs_in_this_process(tmp_path):
    """run.execute (the loop in a child process, its records written by the supervisor) and the same
    loop with its log in this process give bit-identical records."""
    from orchestrator.supervision.run import execute

    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.05, logging={"flush_interval": 0.01,
                                                                              "sensors": True})))
    execute(sc, robot, tmp_path / "supervised.mcap", fmu_dir=tmp_path / "fmus")
    log = RunLog(tmp_path / "here.mcap", sc.logging.flush_interval)
    sim = CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus")
    sim.run()
    sim.close()
    log.close()
    supervised, here = read_topics(tmp_path / "supervised.mcap"), read_topics(tmp_path / "here.mcap")
    assert len(supervised["/sensors"]["t"]) == 500 and len(supervised["/joints"]["t"]) == 50
    assert_same_logs(supervised, here)
    assert {"scenario", "versions", "summary"} <= set(read_metadata(tmp_path / "supervised.mcap"))


def test_without_a_c_compiler_the_run_takes_the_python_tick_and_the_event_handlers(tmp_path, monkeypatch):
    """The FMUs built, then no compiler on PATH for the run's helpers: it runs all the same."""
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.05)))
    logs = {}
    for where in ("compiler", "none"):
        cache = tmp_path / f"fmus-{where}"
        CoSimulation(sc, robot, fmu_dir=cache).close()  # builds the FMUs (and the helpers) into the cache
        if where == "none":
            for lib in cache.glob("vdcsim_tick_*.so"):
                lib.unlink()
            monkeypatch.setenv("PATH", str(tmp_path / "empty"))
        log = RunLog(tmp_path / f"{where}.mcap", 0.1)
        sim = CoSimulation(sc, robot, log=log, fmu_dir=cache)
        assert sim.nodes.compiled == (where == "compiler")
        assert isinstance(sim.exchange, InstantCycle if where == "compiler" else Messages)
        sim.run()
        sim.close()
        log.close()
        logs[where] = read_topics(tmp_path / f"{where}.mcap")
    assert_same_logs(logs["compiler"], logs["none"])


MODES = ("periods", "block", "python")  # whole periods in C, a period's later ticks in C, the Python loop


def in_mode(sim: CoSimulation, mode: str) -> CoSimulation:
    assert sim.block is not None and sim.periods is not None
    if mode != "periods":
        sim.periods = None
    if mode == "python":
        sim.block = None
    return sim


def block_or_not(tmp_path, path, *overrides) -> dict:
    """One scenario run with whole periods in one C call, with a period's later ticks in one C call
    (loop.c) and with the Python loop."""
    sc, robot = load_scenario(path, list(overrides))
    logs = {}
    for mode in MODES:
        out = tmp_path / f"{mode}.mcap"
        log = RunLog(out, 0.1)
        sim = in_mode(CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus"), mode)
        sim.run()
        sim.close()
        log.close()
        logs[mode] = read_topics(out)
    return logs


@pytest.mark.parametrize("name,overrides", [
    ("paper_3module", ["plant.encoder.counts_per_rev=4096"]),
    ("paper_3module_compliant", []),
    ("paper_3module_compliant_dual", ["plant.encoder.link_counts_per_rev=65536"]),
    ("paper_3module_compliant_real_drives", []),  # hysteresis: Exudyn's Python pre-step function inside the C loop
    ("paper_3module", ["robot=LIMITED"]),  # module 2 clipped to 4 N m (it needs ~8)
])
def test_the_period_block_in_c_logs_the_same_run_as_the_python_loop(tmp_path, name, overrides):
    root = Path(__file__).resolve().parents[1] / "scenarios"
    limited = tmp_path / "limited.yaml"
    limited.write_text(f"robot:\n  extends: {root / 'robots' / 'paper_3module.yaml'}\n  modules:\n"
                       "    module2:\n      joint:\n        torque_limit: 4.0\n")
    overrides = [o.replace("LIMITED", str(limited)) for o in overrides]
    logs = block_or_not(tmp_path, root / f"{name}.yaml", "duration=0.05", *overrides)
    assert_same_logs(logs["periods"], logs["python"])
    assert_same_logs(logs["block"], logs["python"])
    if str(limited) in "".join(overrides):
        assert np.abs(logs["periods"]["/torques"]["tau_applied"][:, 1]).max() == 4.0


def test_whole_periods_in_c_stop_at_the_bound_the_python_loop_stops_at_with_the_same_log(tmp_path):
    """A bound crossed inside a block of periods: the same message, the same records up to it (the
    crossing period's row, no /network record of it) and the same statistics as the Python loop."""
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.2, divergence={"max_error": 1.2e-5})))
    logs, messages, states = {}, {}, {}
    for mode in ("periods", "python"):
        out = tmp_path / f"{mode}.mcap"
        log = RunLog(out, 0.1)
        sim = in_mode(CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus"), mode)
        with pytest.raises(RunFailed) as info:
            sim.run()
        sim.close()
        log.close()
        logs[mode], messages[mode], states[mode] = read_topics(out), str(info.value), sim.state()[:3]
    assert messages["periods"] == messages["python"] and "exceeded divergence.max_error" in messages["periods"]
    assert states["periods"] == states["python"]
    assert_same_logs(logs["periods"], logs["python"])
    last = round(logs["periods"]["/joints"]["t"][-1] * 1000)  # the crossing period: inside a block
    assert last % 10 and len(logs["periods"]["/network"]["t"]) == last


def test_a_stop_request_ends_whole_periods_in_c_after_a_period_with_its_records(tmp_path):
    """The supervisor's stop request (the shared activity) made inside a block, in period 12 (from
    Exudyn's pre-step function): the run stops after that period, and the log holds exactly the
    periods the statistics count."""
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.1, logging={"plant_rate": 1.0,
                                                                            "display_rate": 1.0,
                                                                            "power_flow_rate": 0.0})))
    log = RunLog(tmp_path / "stop.mcap", 10.0)
    sim = CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus")
    assert sim.periods is not None

    def request(mbs, t):
        if t > 0.0125:
            sim.activity.requested = 1
        return True

    sim.plant.model.mbs.SetPreStepUserFunction(request)
    with pytest.raises(KeyboardInterrupt):
        sim.run()
    sim.close()
    log.close()
    d = read_topics(tmp_path / "stop.mcap")
    assert sim.state().periods == 13  # periods 0–12: the block of periods 11–20 ended after 12
    assert np.array_equal(d["/joints"]["t"], np.arange(13) * 1e-3)
    assert np.array_equal(d["/network"]["period"], np.arange(13))
    assert sim.net.table[:, 0].sum() == 4 * 3 * 13  # every message of those periods delivered, no more
    assert sim.plant.t == pytest.approx(0.0129, abs=1e-12)  # the stopped period's last tick


def test_a_c_loop_whose_self_test_fails_is_left_out_with_a_notice(tmp_path, monkeypatch, capsys):
    """Coordinates that are not the m doubles the C loop reads (here: one more announced) fail the
    start-up self-test: the run takes the Python loop, says so in one line, and is the same run."""
    from orchestrator.cosim import native
    from plant_exudyn.plant import Plant

    monkeypatch.setattr(native, "_noticed", set())
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.03)))
    reference = CoSimulation(sc, robot, log=RunLog(tmp_path / "c.mcap", 0.1), fmu_dir=tmp_path / "fmus")
    assert reference.block is not None and reference.periods is not None
    capsys.readouterr()
    stepping = Plant.stepping
    monkeypatch.setattr(Plant, "stepping", lambda self: dataclasses.replace(stepping(self), m=stepping(self).m + 1))
    sim = CoSimulation(sc, robot, log=RunLog(tmp_path / "py.mcap", 0.1), fmu_dir=tmp_path / "fmus")
    assert sim.block is None and sim.periods is None
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("vdcsim: notice:")]
    assert len(lines) == 1 and "self-test" in lines[0] and "the Python path" in lines[0], lines
    for run in (reference, sim):
        run.run()
        run.close()
        run.log.close()
    assert_same_logs(read_topics(tmp_path / "c.mcap"), read_topics(tmp_path / "py.mcap"))


def test_the_period_block_is_left_out_where_python_is_needed_between_ticks(tmp_path):
    """A per-tick log, a differenced velocity (the encoders' history): no ticks in C, on an ideal
    network or on one with losses."""
    for changes in ({"logging": {"sensors": True}}, {"plant": {"variant": "rigid", "step": 1e-4,
                                                              "encoder": {"velocity": "difference"}}}):
        for network in ({}, {"network": {"loss": 0.01}}):
            sc, robot = load_scenario(write(tmp_path, scenario(**changes, **network)))
            sim = CoSimulation(sc, robot, log=RunLog(tmp_path / "x.mcap", 0.1), fmu_dir=tmp_path / "fmus")
            assert sim.periods is None and sim.block is None, (changes, network)
            sim.close()
            sim.log.close()


@pytest.mark.parametrize("name,overrides", [
    ("paper_3module_bus", []),
    ("paper_3module_bus", ["network.loss=0.05", "network.policy=skip", "fmus.fmi_version=3",
                           "network.latency.jitter={type: normal, mean: 1.0e-5, std: 5.0e-6}"]),
    ("paper_3module", ["network.loss=0.02", "network.latency={type: uniform, low: 5.0e-5, high: 1.5e-4}"]),
    ("paper_3module", ["network.loss=0.05", "network.policy=skip", "network.deadline=0.9",
                       "network.latency={type: normal, mean: 1.0e-4, std: 5.0e-5}"]),
    ("paper_3module_compliant_dual", ["network.latency={type: fixed, value: 2.0e-4}",
                                      "network.compute_slave={type: uniform, low: 1.0e-6, high: 2.0e-5}",
                                      "plant.encoder.link_counts_per_rev=65536"]),
])
def test_on_a_network_whole_periods_in_c_log_the_python_loops_run_record_for_record(tmp_path, name, overrides):
    """The event path in C (network.c: the queue, the draws from the run's generator, lost, late and
    skipped messages, the bus), the messages in Python with a period's ticks after the last one due
    in one C call, and the Python loop: the same log, every record in the file's order at its log
    time, and the same statistics."""
    sc, robot = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / f"{name}.yaml",
                              ["duration=0.1", *overrides])
    summaries, calls = {}, []
    for mode in MODES:
        log = RunLog(tmp_path / f"{mode}.mcap", 0.1)
        sim = in_mode(CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus"), mode)
        assert isinstance(sim.exchange, Messages)
        if mode == "block":
            block = sim.block
            sim.block = lambda times: calls.append(len(times)) or block(times)
        summaries[mode] = sim.run()
        sim.close()
        log.close()
    for mode in ("periods", "block"):
        assert_same_records(tmp_path / f"{mode}.mcap", tmp_path / "python.mcap")
        assert summaries[mode].messages == summaries["python"].messages
        for field in ("max_error", "rms_error", "peak_torque"):
            assert np.array_equal(getattr(summaries[mode], field), getattr(summaries["python"], field)), field
    assert len(calls) > 0.5 * 100 and sum(calls) >= 100  # most periods end in C
    messages = summaries["python"].messages
    assert messages["D"]["delivered"] > 0
    if sc.network.loss:
        assert sum(messages[kind]["lost"] for kind in "ABCD") > 0
        if sc.network.policy == "skip":
            assert messages["D"]["not sent"] > 0


def test_a_block_of_periods_puts_every_number_of_its_rows_where_the_topics_name_it(tmp_path):
    """The writer's records of three periods at once, from rows of distinct numbers: each field holds
    the row's value of its name (PeriodRow's blocks, the diagnostics by ports.DIAGNOSTICS), module by
    module; each /network record its period's ideal cycle."""
    from orchestrator.cosim.recording import PeriodRow
    from orchestrator.fmi import ports

    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.01)))
    log = RunLog(tmp_path / "rows.mcap", 0.1)
    sim = CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus")
    n, P, first, names = 3, 3, 7, ports.DIAGNOSTICS
    layout = PeriodRow(n)
    rows = np.arange(P * (7 + len(names)) * n, dtype=float).reshape(P, -1) * 1e-3 + 0.5
    ts = (first + np.arange(P)) * sc.T
    sim.recorder.writer.periods(log, ts, rows.tobytes(), first, 2)
    sim.close()
    log.close()
    d = read_topics(tmp_path / "rows.mcap")

    def diag(name):  # (P, n): module k's diagnostic of that name
        return rows[:, layout.diag].reshape(P, n, -1)[:, :, names.index(name)]

    assert np.array_equal(d["/joints"]["t"], ts) and np.array_equal(d["/network"]["period"], [first, first + 1])
    for field, block in (("qd", "qd"), ("q", "q"), ("qdot", "qdot"), ("q_measured", "q_A"), ("qdot_measured", "qdot_A")):
        assert np.array_equal(d["/joints"][field], rows[:, layout.at[block]]), field
    assert np.array_equal(d["/joints"]["error"], rows[:, layout.at["qd"]] - rows[:, layout.at["q"]])
    assert np.array_equal(d["/torques"]["tau"], rows[:, layout.at["tau"]])
    assert np.array_equal(d["/torques"]["tau_star"], diag("tau_star"))
    for field, name in (("nu_a", "nu_A"), ("nu_c", "nu_C"), ("nu_joint", "nu_joint"), ("nu_m", "nu_m")):
        assert np.array_equal(d["/stability"][field], diag(name)), field
    assert np.allclose(d["/stability"]["nu"], diag("nu_m").sum(axis=1), rtol=1e-15)
    for field in ("tau_s_hat", "phi_hat", "delta_hat", "drive_damping"):
        assert np.array_equal(d["/drive"][field], diag(field)), field
    for k in range(n):
        est = d[f"/module{k + 1}/estimates"]
        assert np.array_equal(est["d_hat"], diag("d_hat")[:, k])
        assert np.array_equal(est["theta_hat_a"][:, 0], diag("theta_hat_A[1]")[:, k])
    net = d["/network"]
    assert np.array_equal(net["t_send"], np.repeat(ts[:2, None], 4 * n, axis=1)) and np.array_equal(net["t_arrival"],
                                                                                                   net["t_send"])
    assert np.array_equal(net["kind"][0], np.repeat(np.arange(4.0), n))


@pytest.mark.parametrize("name, hysteresis", [("paper_3module", False), ("paper_3module_compliant_real_drives", True)])
def test_a_block_of_periods_takes_the_periods_whose_plant_records_are_due(tmp_path, name, hysteresis):
    """/plant (100 Hz) and /tf (30 Hz) need the plant's state alone: whole periods in C keep it and the
    writer makes the records (the same log: the tests above). Only drives with hysteresis, whose
    sliders Python reads, still take those periods to Python: in 0.2 s at 1 kHz, every 10th period
    and those at or after each k/30 s."""
    sc, robot = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / f"{name}.yaml",
                              ["duration=0.2", "logging.power_flow_rate=0"])
    log = RunLog(tmp_path / "run.mcap", 0.1)
    sim = CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus")
    starts, start = [], sim.exchange.start
    sim.exchange.start = lambda p, t0: starts.append(p) or start(p, t0)
    sim.run()
    sim.close()
    log.close()
    due = set(range(0, 200, 10)) | {math.ceil(k * 1000 / 30 - 1e-9) for k in range(6)}  # k/30 s < 0.2 s
    assert starts == (sorted(due) if hysteresis else [])
    topics = read_topics(tmp_path / "run.mcap")
    assert len(topics["/plant"]["t"]) == 20 and len(topics["/joints"]["t"]) == 200


def test_whole_periods_in_c_write_the_records_in_the_python_loops_order(tmp_path):
    """Not only the same values per topic: the same records, byte for byte, in the same order in the
    file (a period's own, then /plant and /tf, then its /network), as a reader that follows the file
    meets them."""
    from mcap.reader import make_reader

    path = Path(__file__).resolve().parents[1] / "scenarios" / "paper_3module_compliant.yaml"
    sc, robot = load_scenario(path, ["duration=0.1"])
    records = {}
    for mode in ("periods", "python"):
        log = RunLog(tmp_path / f"{mode}.mcap", 0.1)
        sim = in_mode(CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus"), mode)
        sim.run()
        sim.close()
        log.close()
        with open(tmp_path / f"{mode}.mcap", "rb") as f:
            records[mode] = [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages(log_time_order=False)]
    assert {"/plant", "/tf", "/network"} <= {topic for topic, _, _ in records["python"]}
    assert records["periods"] == records["python"]
