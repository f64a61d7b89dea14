"""Sweeps on a local Dask cluster: the same metrics as single runs, failures recorded, resumable."""
import csv

import pytest
import yaml

from orchestrator.run import execute
from orchestrator.scenario import load_scenario
from orchestrator.sweep import execute_sweep, plan, load_sweep, run_id
from scenario_factory import scenario, write


@pytest.fixture
def sweep_file(tmp_path):
    base = write(tmp_path, scenario(duration=0.02), "base.yaml")
    sw = {"name": "small", "base": base.name, "output": "out", "set": {"network.latency.type": "fixed"},
          "axes": [{"key": "network.latency.value", "values": [0.0, 5e-5, 1e-4, 1.5e-4]},
                   {"key": "controller.k_ratio", "values": [200.0, 300.0]}]}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(sw))
    return path


def test_sweep_on_a_local_cluster_equals_single_runs_and_resumes(sweep_file, tmp_path):
    table, rows = execute_sweep(sweep_file, workers=2)
    assert len(rows) == 8 and all(r["status"] == "ok" for r in rows)
    sw = load_sweep(sweep_file)
    by_id = {r["run_id"]: r for r in rows}
    for overrides in plan(sw)[::3]:  # a few of them, run alone in this process
        sc, robot = load_scenario(tmp_path / "base.yaml", [f"{k}={v}" for k, v in overrides.items()])
        alone = execute(sc, robot, tmp_path / "alone.mcap")
        row = by_id[run_id(overrides)]
        for j in range(3):
            assert float(row[f"max_error_{j + 1}"]) == alone.max_error[j]
            assert float(row[f"peak_torque_{j + 1}"]) == alone.peak_torque[j]
    before = table.stat().st_mtime_ns
    table2, rows2 = execute_sweep(sweep_file, workers=2)  # everything is done: nothing reruns
    assert table2.stat().st_mtime_ns == before and len(rows2) == 8


def test_a_failing_run_is_recorded_and_the_sweep_goes_on(sweep_file):
    data = yaml.safe_load(sweep_file.read_text())
    data["axes"][1]["values"] = [300.0, -1.0]  # k_ratio = -1 is refused by the scenario's validation
    sweep_file.write_text(yaml.safe_dump(data))
    table, rows = execute_sweep(sweep_file, workers=2)
    failed = [r for r in rows if r["status"] == "failed"]
    assert len(rows) == 8 and len(failed) == 4
    assert all("controller.k_ratio" in r["error"] and "greater than 0" in r["error"] for r in failed)
    with open(table) as f:
        assert len(list(csv.DictReader(f))) == 8
