"""The compiled helpers (one C call per tick, the ideal A–D exchange in one C call) give the same
run as the Python tick and the event handlers, which run where no C compiler is at hand."""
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
