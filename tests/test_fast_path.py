"""The compiled helpers (one C call per tick, the ideal A–D exchange in one C call) give the same
run as the Python tick and the event handlers, which run where no C compiler is at hand."""
from pathlib import Path

import numpy as np
import pytest
from tests.support.checks import assert_same_logs
from tests.support.scenarios import scenario, write

from orchestrator.cosim import CoSimulation
from orchestrator.exchange import InstantCycle, Messages
from orchestrator.runlog import RunLog, read_metadata, read_topics
from orchestrator.scenario import load_scenario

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


def test_without_a_log_the_compiled_cycle_gives_the_event_handlers_summary(tmp_path):
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.1)))
    summaries = {}
    for compiled in (True, False):
        sim = CoSimulation(sc, robot, fmu_dir=tmp_path / "fmus", compiled=compiled)
        assert isinstance(sim.exchange, InstantCycle) == compiled  # no diagnostics read: no log to feed
        summaries[compiled] = sim.run()
        sim.close()
    for field in ("max_error", "rms_error", "peak_torque"):
        assert np.array_equal(getattr(summaries[True], field), getattr(summaries[False], field)), field
    assert summaries[True].max_error.max() > 0
    assert summaries[True].messages == summaries[False].messages
    assert summaries[True].messages["D"]["delivered"] == 100 * 3  # 0.1 s of 1 kHz periods, 3 modules


def test_a_supervised_run_logs_what_the_loop_logs_in_this_process(tmp_path):
    """run.execute (the loop in a child process, its records written by the supervisor) and the same
    loop with its log in this process give bit-identical records."""
    from orchestrator.run import execute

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


def block_or_not(tmp_path, path, *overrides) -> dict:
    """One scenario run with a period's later ticks in one C call (loop.c) and with the Python loop."""
    sc, robot = load_scenario(path, list(overrides))
    logs = {}
    for block in (True, False):
        out = tmp_path / f"block{block}.mcap"
        log = RunLog(out, 0.1)
        sim = CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus")
        assert sim.block is not None
        if not block:
            sim.block = None
        sim.run()
        sim.close()
        log.close()
        logs[block] = read_topics(out)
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
    assert_same_logs(logs[True], logs[False])
    if "LIMITED" in "".join(overrides) or str(limited) in "".join(overrides):
        assert np.abs(logs[True]["/torques"]["tau_applied"][:, 1]).max() == 4.0


def test_the_period_block_is_left_out_where_python_is_needed_between_ticks(tmp_path):
    """A per-tick log, a differenced velocity (the encoders' history), a non-ideal network."""
    for changes in ({"logging": {"sensors": True}}, {"plant": {"variant": "rigid", "step": 1e-4,
                                                              "encoder": {"velocity": "difference"}}},
                    {"network": {"loss": 0.01}}):
        sc, robot = load_scenario(write(tmp_path, scenario(**changes)))
        sim = CoSimulation(sc, robot, log=RunLog(tmp_path / "x.mcap", 0.1), fmu_dir=tmp_path / "fmus")
        assert sim.block is None, changes
        sim.close()
        sim.log.close()
