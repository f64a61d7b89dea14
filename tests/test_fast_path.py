"""The fast path (raw FMI calls through preallocated arrays) gives the same run as fmpy's wrappers."""
import numpy as np
import pytest
from scenario_factory import scenario, write

from orchestrator.cosim import CoSimulation
from orchestrator.runlog import RunLog, read_topics
from orchestrator.scenario import load_scenario


@pytest.mark.parametrize("fmi", [2, 3])
def test_fast_and_straightforward_paths_log_the_same_run(tmp_path, fmi):
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.05, fmus={"fmi_version": fmi},
                                                       network={"latency": {"type": "uniform", "low": 0.0,
                                                                            "high": 2e-4}, "loss": 0.02})))
    logs = {}
    for fast in (True, False):
        out = tmp_path / f"{fast}.mcap"
        log = RunLog(out, 0.1)
        sim = CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus", fast=fast)
        sim.run()
        sim.close()
        log.close()
        logs[fast] = read_topics(out)
    for topic, fields in logs[True].items():
        for name, values in fields.items():
            assert np.allclose(values, logs[False][topic][name], rtol=0, atol=0, equal_nan=True), (topic, name)  # bit-identical


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_compiled_ideal_cycle_logs_the_same_run_as_the_event_handlers(tmp_path, fmi):
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.1, fmus={"fmi_version": fmi},
                                                       logging={"power_flow_rate": 100.0})))
    logs = {}
    for fast in (True, False):
        out = tmp_path / f"{fast}.mcap"
        log = RunLog(out, 0.1)
        sim = CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus", fast=fast)
        assert (sim._cycle_c is not None) == fast
        sim.run()
        sim.close()
        log.close()
        logs[fast] = read_topics(out)
    for topic, fields in logs[True].items():
        for name, values in fields.items():
            assert np.allclose(values, logs[False][topic][name], rtol=0, atol=0, equal_nan=True), (topic, name)
