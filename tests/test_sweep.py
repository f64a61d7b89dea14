"""Sweeps on a local Dask cluster: the same metrics as single runs, failures recorded, resumable.

Each sweep runs in a child process: a Dask client leaves threads behind in its process, and a
process with threads writes its logs in-process — the other tests' runs must not inherit that."""
import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from orchestrator.apps.sweep import _read_sweep, check_points, plan, load_sweep, run_id
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute
from tests.support.checks import ROOT
from tests.support.pace import bound
from tests.support.waiting import left_in_session, until
from tests.support.scenarios import scenario, write

pytestmark = pytest.mark.slow  # closed-loop runs and subprocesses: pytest -m 'not slow' skips them

CHILD = """
import json, sys
from orchestrator.apps.sweep import execute_sweep
seen = []
table, rows, earlier = execute_sweep(sys.argv[1], workers=2, progress=lambda done, total: seen.append((done, total)))
print(json.dumps({"table": str(table), "rows": rows, "done_before": seen[0][0], "earlier": earlier}))
"""


def execute_sweep(path, workers=2, earlier=0):
    """The sweep in a child process: (results table, rows, runs already done before it started); earlier:
    how many rows of another base scenario or plan it must have set aside."""
    assert workers == 2
    res = subprocess.run([sys.executable, "-c", CHILD, str(path)], capture_output=True, text=True, timeout=bound(240))
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["earlier"] == earlier
    return Path(out["table"]), out["rows"], out["done_before"]


def as_read(rows):
    """Rows by run, each value as the CSV holds it."""
    return {r["run_id"]: {k: str(v) for k, v in r.items()} for r in rows}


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
    table, rows, before = execute_sweep(sweep_file)
    assert before == 0 and len(rows) == 8 and all(r["status"] == "ok" for r in rows)
    sw = load_sweep(sweep_file)
    by_id = {r["run_id"]: r for r in rows}
    loaded = [(o, load_scenario(tmp_path / "base.yaml", [f"{k}={v}" for k, v in o.items()])) for o in plan(sw)]
    assert set(by_id) == {run_id(o, *scenario) for o, scenario in loaded}
    for overrides, (sc, robot) in loaded[::3]:  # a few of them, run alone in this process
        alone = execute(sc, robot, tmp_path / "alone.mcap")
        row = by_id[run_id(overrides, sc, robot)]
        for j in range(3):
            assert float(row[f"max_error_{j + 1}"]) == alone.max_error[j]
            assert float(row[f"peak_torque_{j + 1}"]) == alone.peak_torque[j]
    _, rows2, before = execute_sweep(sweep_file)  # everything is done: nothing reruns
    assert before == 8 and as_read(rows2) == as_read(rows)
    with open(table) as f:  # an interrupted sweep: two runs never finished
        kept = list(csv.DictReader(f))[2:]
    with open(table, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(kept[0]))
        w.writeheader()
        w.writerows(kept)
    _, rows3, before = execute_sweep(sweep_file)
    assert before == 6 and len(rows3) == 8  # only the two missing runs ran
    assert as_read(rows3) == as_read(rows)
    base = tmp_path / "base.yaml"  # the base scenario edited: no row of it is reused, none is lost
    base.write_text(base.read_text() + "controller: {lambda: 40}\n")
    _, rows4, before = execute_sweep(sweep_file, earlier=8)
    assert before == 0 and len(rows4) == 8 and not set(as_read(rows4)) & set(as_read(rows))
    assert all(r4["max_error"] != r["max_error"] for r4, r in zip(rows4, rows))
    assert as_read(list(csv.DictReader(open(table.with_name("results.earlier.csv"))))) == as_read(rows)


def test_an_invalid_point_refuses_the_whole_sweep_before_any_run_naming_its_axis_and_value(sweep_file):
    """(A run that fails is recorded and the sweep goes on: tests/test_supervision.py.)"""
    data = yaml.safe_load(sweep_file.read_text())
    data["axes"][1]["values"] = [300.0, -1.0]  # k_ratio = -1 is refused by the scenario's validation
    sweep_file.write_text(yaml.safe_dump(data))
    res = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", str(sweep_file)], capture_output=True,
                         text=True, timeout=bound(240))
    line = next(i for i, text in enumerate(sweep_file.read_text().splitlines(), 1) if "controller.k_ratio" in text)
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert res.stderr.splitlines() == [f"error: {sweep_file}:{line}: axes[1] gives controller.k_ratio = -1.0: "
                                       "controller.k_ratio: Input should be greater than 0 (got -1.0)"]  # once, not per point
    assert not (sweep_file.parent / "out" / "results.csv").exists()  # no run started

def test_the_sweep_figure_names_each_axis_by_its_quantity_unit_and_key(tmp_path):
    """A swept key's axis: a name, the unit its schema description gives (small times in µs or ms,
    the tick values scaled to match), and the key as written; errors in µrad on a log colour scale."""
    from orchestrator.apps.sweep import PlotSpec, key_axis, plot_sweep

    assert key_axis("network.latency.mean", [0.0, 2.5e-4]) == ("latency mean (µs)\nnetwork.latency.mean", 1e6)
    assert key_axis("network.latency.std", [0.0, 0.02]) == ("latency std (ms)\nnetwork.latency.std", 1e3)
    assert key_axis("network.loss", [0.0, 0.1]) == ("network loss (probability)\nnetwork.loss", 1.0)
    assert key_axis("rates.slave", [1e3, 1e4]) == ("rates slave (Hz)\nrates.slave", 1.0)
    assert key_axis("plant.step", [1e-4]) == ("plant step (µs)\nplant.step", 1e6)
    assert key_axis("seed", [1, 2]) == ("seed\nseed", 1.0)
    rows = [{"network.latency.mean": m, "seed": s, "max_error": 1e-5 * (1 + m * 1e4) * s, "status": "ok"}
            for m in (0.0, 1e-4) for s in (1, 2)]
    out = plot_sweep(rows, PlotSpec(x="network.latency.mean", y="seed"), tmp_path / "map.svg", "map")
    svg = out.read_text()
    for text in ("latency mean (µs)", "network.latency.mean", "max |e| of the worst joint (µrad), log scale",
                 "<!-- 100 -->", "<!-- 10 -->", "<!-- 20 -->", "<!-- 40 -->"):  # tick at 100 µs; cells in µrad
        assert text in svg, text  # matplotlib's SVG keeps each text as a comment beside its glyphs


def test_a_faceted_sweep_figure_draws_a_map_per_value_on_one_colour_scale(tmp_path):
    """plot.facet: a map per value of a third axis, each titled by it, their cells on one colour scale
    (a cell of one map and the same number in another get the same colour); facet without y is refused."""
    from pydantic import ValidationError

    from orchestrator.apps.sweep import PlotSpec, plot_sweep

    rows = [{"network.latency.mean": m, "seed": s, "controller.compliance.mode": mode,
             "max_error": (1e-5 if mode == "dual" else 1e-4) * (1 + m * 1e4) * s, "status": "ok"}
            for mode in ("none", "dual") for m in (0.0, 1e-4) for s in (1, 2)]
    spec = PlotSpec(x="network.latency.mean", y="seed", facet="controller.compliance.mode")
    svg = plot_sweep(rows, spec, tmp_path / "maps.svg", "maps").read_text()
    for text in ("controller.compliance.mode = none", "controller.compliance.mode = dual", "maps: mean over the runs",
                 "<!-- 400 -->", "<!-- 10 -->"):  # none's largest cell and dual's smallest, in µrad
        assert text in svg, text
    # one scale from dual's 10 µrad to none's 400: both colour bars carry the decades 10 and 100
    assert svg.count("<!-- $\\mathdefault{10^{1}}$ -->") == svg.count("<!-- $\\mathdefault{10^{2}}$ -->") == 2
    with pytest.raises(ValidationError, match="facet splits a map: it needs y"):
        PlotSpec(x="seed", facet="controller.compliance.mode")


def test_ctrl_c_ends_a_sweep_with_one_line_keeping_its_finished_runs_and_no_process(tmp_path):
    """A terminal's Ctrl-C reaches the whole process group (the sweep, its Dask workers, their loop
    servers and loops): the sweep's own process ends the cluster in order, and only it speaks."""
    import os
    import signal

    base = write(tmp_path, scenario(duration=0.3), "base.yaml")
    sw = {"name": "long", "base": base.name, "output": "out", "axes": [{"key": "seed", "values": list(range(40))}]}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(sw))
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "sweep", str(path), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    table = tmp_path / "out" / "results.csv"
    until(lambda: table.exists() and len(table.read_text().splitlines()) >= 3, proc, "two runs finished")
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=bound(60))
    assert proc.returncode == 1 and err == "interrupted\n", err
    rows = table.read_text().splitlines()
    assert 3 <= len(rows) < 41 and all(",ok," in r for r in rows[1:])
    assert left_in_session(proc.pid) == []  # the workers and what they started end with the cluster


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "scenarios").glob("network_study*.yaml")))
def test_every_run_of_a_shipped_sweep_is_a_valid_scenario(name):
    path = ROOT / "scenarios" / name
    sw, lines = _read_sweep(path)
    runs = check_points(path, sw, lines, str(path.parent / sw.base))  # raises on an invalid one
    assert len(runs) == len(plan(sw)) > 1  # each its own name
