"""Parameter sweeps and Monte Carlo studies on Dask: a base scenario, axes over any scenario key,
one row of metrics per run in a CSV table, resumable, failures recorded and the sweep going on.

    vdcsim sweep SWEEP.yaml [--workers N] [--scheduler ADDRESS]
"""
from __future__ import annotations

import csv
import hashlib
import itertools
import json
import logging
import math
import os
import re
import signal
from pathlib import Path
from typing import Annotated, Any, Literal, NamedTuple, Optional

import numpy as np
from pydantic import Field, field_validator, model_validator

from controllers.description.schema import FileName, Strict
from controllers.description.yamlio import InputError, Problem, field_at, key_path, problem_at, read_yaml, validate
from orchestrator.log.outputs import locked

SCHEDULER_TIMEOUT = 10  # s to reach a given Dask scheduler
METRICS = ("max_error", "rms_error", "peak_torque", "messages_lost", "messages_late", "stable", "precise")


MAX_POINTS = 10_000  # runs of one sweep: each is checked before any starts (~10 ms a point)


class Range(Strict):
    start: float
    stop: float
    num: Annotated[int, Field(ge=2, le=MAX_POINTS)]


class Random(Strict):
    low: float
    high: float
    count: Annotated[int, Field(ge=1, le=MAX_POINTS)]


class Axis(Strict):
    """One axis: explicit values, a linear range, or random draws (from the sweep's seed)."""

    key: str = Field(description="a scenario key path, e.g. network.latency.mean")
    values: Optional[Annotated[list[Any], Field(min_length=1, max_length=MAX_POINTS)]] = None
    range: Optional[Range] = None
    random: Optional[Random] = None

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in ("values", "range", "random") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of values, range, random (got {', '.join(given) or 'none'})")
        return self

    @property
    def count(self) -> int:
        return len(self.values) if self.values is not None else self.range.num if self.range else self.random.count

    def points(self, rng: np.random.Generator) -> list:
        if self.values is not None:
            return list(self.values)
        if self.range is not None:
            return np.linspace(self.range.start, self.range.stop, self.range.num).tolist()
        return rng.uniform(self.random.low, self.random.high, self.random.count).tolist()


class PlotSpec(Strict):
    x: str
    y: Optional[str] = None
    metric: Literal["max_error", "rms_error", "peak_torque", "messages_lost", "stable"] = "max_error"
    facet: Optional[str] = Field(None, description="a third axis' key: with y, one map per its value, on one "
                                                   "colour scale")

    @model_validator(mode="after")
    def _facet_of_a_map(self):
        if self.facet is not None and self.y is None:
            raise ValueError("facet splits a map: it needs y as well")
        return self


class Sweep(Strict):
    name: FileName = Field(description="names the sweep's folder (runs/<name>) where output is not given")
    base: str = Field(description="the base scenario, relative to the sweep file")
    set: dict[str, Any] = Field(default_factory=dict, description="overrides applied to every run")
    axes: Annotated[list[Axis], Field(min_length=1)]
    seed: Annotated[int, Field(ge=0)] = 0
    save_logs: bool = False
    output: Optional[str] = Field(None, description="folder of results.csv (and logs/); default runs/<name>")
    plot: Optional[PlotSpec] = None

    @field_validator("axes")
    @classmethod
    def _bounded(cls, axes):
        total = math.prod(axis.count for axis in axes)
        if total > MAX_POINTS:
            raise ValueError(f"the axes make {total} runs ({' × '.join(str(a.count) for a in axes)}); a sweep "
                             f"has at most {MAX_POINTS}")
        return axes


def _text(value) -> str:
    return json.dumps(value) if not isinstance(value, str) else value


def plan(sw: Sweep) -> list[dict[str, Any]]:
    """Every run's overrides: the grid of all axes (random axes drawn once from the sweep's seed)."""
    rng = np.random.default_rng(sw.seed)
    points = [[(axis.key, v) for v in axis.points(rng)] for axis in sw.axes]
    return [dict(sw.set, **dict(combo)) for combo in itertools.product(*points)]


def dask_setup(worker) -> None:
    """Run by Dask in each local worker as it starts (the cluster's preload): a terminal's Ctrl-C
    reaches the whole process group, and the sweep's own process ends the cluster in order; a
    worker that acted on it too would die mid-task with tracebacks. (SIGTERM stays: the cluster
    ends its workers with it.) The worker's loop server starts here."""
    for sig in (signal.SIGINT, signal.SIGHUP, signal.SIGQUIT):
        signal.signal(sig, signal.SIG_IGN)
    from orchestrator.supervision.supervise import start_loop_server

    start_loop_server()  # its imports beside the cluster's start (a worker has threads: its runs need one)


def run_id(overrides: dict, sc, robot) -> str:
    """A run's name in the table and its log's: its overrides and the whole scenario they give, robot
    included, so that a row is reused only while the base scenario and its robot are what it ran."""
    from orchestrator.scenario.model import resolved

    text = json.dumps([overrides, resolved(sc, robot)], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _row(name: str, overrides: dict) -> dict:
    return {"run_id": name, **{k: _text(v) for k, v in overrides.items()}}


def run_one(base: str, name: str, overrides: dict, log_path: str | None) -> dict:
    """One run (name: its run_id), in a worker: its metrics, or the error that stopped it (never raises)."""
    from orchestrator.cosim.loop import RunFailed
    from orchestrator.scenario.load import load_scenario
    from orchestrator.supervision.run import execute

    row = _row(name, overrides)
    try:
        sc, robot = load_scenario(base, [f"{k}={_text(v)}" for k, v in overrides.items()])
        try:
            summary, status, error = execute(sc, robot, log_path), "ok", ""  # no log_path: no log written
        except RunFailed as exc:
            summary, status, error = getattr(exc, "summary", None), "diverged" if "diverged" in str(exc) else \
                "failed", str(exc)
    except InputError as exc:
        return {**row, "status": "failed", "error": str(exc)}
    except Exception as exc:  # recorded, the sweep goes on
        return {**row, "status": "failed", "error": f"{type(exc).__name__}: {exc}"}
    row.update(status=status, error=error)
    if summary is not None:
        for j, v in enumerate(summary.max_error):
            row[f"max_error_{j + 1}"] = float(v)
        for j, v in enumerate(summary.rms_error):
            row[f"rms_error_{j + 1}"] = float(v)
        for j, v in enumerate(summary.peak_torque):
            row[f"peak_torque_{j + 1}"] = float(v)
        row["max_error"] = float(summary.max_error.max())
        row["rms_error"] = float(summary.rms_error.max())
        row["peak_torque"] = float(summary.peak_torque.max())
        row["saturated"] = int(summary.saturated.sum())  # periods that started at a torque limit
        row["messages_lost"] = sum(m["lost"] for m in summary.messages.values())
        row["messages_late"] = sum(m["late"] for m in summary.messages.values())
        row["simulated"] = summary.duration
    row["stable"] = int(status == "ok")
    row["precise"] = int(status == "ok" and row.get("max_error", np.inf) <= 1e-4)
    return row


def read_results(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_results(path: Path, rows: list[dict]) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)  # a crash never leaves a half-written table


def load_sweep(path: str | Path) -> Sweep:
    return _read_sweep(path)[0]


def _read_sweep(path: str | Path) -> tuple[Sweep, dict]:
    data, lines = read_yaml(path)
    sw = validate(Sweep, data, str(path), lines)
    base = Path(path).parent / sw.base
    if not base.exists():
        raise InputError([problem_at(str(path), lines, ("base",), f"base scenario '{sw.base}' not found ({base})")])
    return sw, lines


def check_points(path: Path, sw: Sweep, lines: dict, base: str) -> dict[str, dict]:
    """Every planned run's scenario, validated before any starts; its problems (each once) name
    the sweep file's line of the axis or `set` entry that gave the value. The runs' overrides by
    their run_id."""
    from orchestrator.scenario.load import load_scenario

    origin = {axis.key: ("axes", i) for i, axis in enumerate(sw.axes)}
    problems: dict[str, Problem] = {}
    runs: dict[str, dict] = {}
    for point in plan(sw):
        sources = []
        for key, value in point.items():
            loc = origin.get(key, ("set", key))
            where = problem_at(str(path), lines, loc, "")
            sources.append(f"{where.file}:{where.line}: {key_path(loc)} gives {key} = {_text(value)}")
        try:
            runs[run_id(point, *load_scenario(base, [f"{k}={_text(v)}" for k, v in point.items()], sources))] = point
        except InputError as exc:
            for problem in exc.problems:
                problems.setdefault(str(problem), problem)
    if problems:
        raise InputError(list(problems.values()))
    return runs


class Swept(NamedTuple):
    table: Path
    rows: list[dict]  # the plan's, all finished
    set_aside: int  # rows of another plan or base scenario, moved from the table to results.earlier.csv


def execute_sweep(path: str | Path, workers: int | None = None, scheduler: str | None = None,
                  progress=None) -> Swept:
    """Run every planned run not yet in results.csv; the table's path and all its rows."""
    cores = os.cpu_count() or 1
    if workers is not None and workers > cores:  # each runs a loop and its supervisor: more only queue
        raise InputError([Problem("--workers", None, "", f"{workers}: this machine has {cores} cores; at most "
                                                          f"{cores} local workers")])
    path = Path(path)
    sw, lines = _read_sweep(path)
    base = str((path.parent / sw.base).resolve())
    runs = check_points(path, sw, lines, base)
    out_dir = Path(sw.output) if sw.output else Path("runs") / sw.name
    if not out_dir.is_absolute() and sw.output:
        out_dir = path.parent / out_dir
    table = out_dir / "results.csv"
    with locked(table):  # one sweep at a time writes a table
        rows, earlier = _this_plans(table, runs)
        return Swept(table, _run_points(sw, runs, rows, base, table, workers, scheduler, progress), earlier)


def _this_plans(table: Path, runs: dict[str, dict]) -> tuple[list[dict], int]:
    """The table's rows of these runs; the others (an edited base scenario, robot or axes ran them)
    appended to results.earlier.csv first, then left out of the table."""
    rows = read_results(table)
    mine = [r for r in rows if r.get("run_id") in runs]
    if len(mine) < len(rows):
        aside = table.with_name("results.earlier.csv")
        write_results(aside, read_results(aside) + [r for r in rows if r.get("run_id") not in runs])
        write_results(table, mine)
    return mine, len(rows) - len(mine)


def _run_points(sw: Sweep, runs: dict[str, dict], rows: list[dict], base: str, table: Path, workers, scheduler,
                progress) -> list[dict]:
    """The runs not yet in rows, on Dask, each row written as it comes in; all the rows."""
    # Dask's own messages as the cluster ends (tasks cancelled by a Ctrl-C, a worker killed, a
    # worker's heartbeat to a scheduler already closed, logged as an error with its traceback) are
    # not the user's: a run that failed is a row with its reason. In this process and in the local
    # workers it starts (they read Dask's configuration from the environment).
    os.environ["DASK_LOGGING__DISTRIBUTED"] = "critical"
    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    from dask.distributed import Client, LocalCluster, as_completed

    out_dir = table.parent
    done = {r["run_id"] for r in rows}
    todo = {name: o for name, o in runs.items() if name not in done}
    total = len(rows) + len(todo)
    if progress:
        progress(len(rows), total)
    if todo:
        logs = out_dir / "logs"
        if sw.save_logs:
            logs.mkdir(exist_ok=True)
        cluster = None
        if scheduler:
            client = _scheduler_client(scheduler)
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                                   preload=["orchestrator.apps.sweep"])  # dask_setup: Ctrl-C is this process's
            client = Client(cluster)
        try:
            futures = {client.submit(run_one, base, name, o, str(logs / f"{name}.mcap") if sw.save_logs else None,
                                     key=f"run-{name}", pure=False): name for name, o in todo.items()}
            for fut in as_completed(futures):
                try:
                    rows.append(fut.result())
                except Exception as exc:  # its worker died (each run is supervised, so not by the run itself)
                    name = futures[fut]
                    rows.append({**_row(name, todo[name]), "status": "failed",
                                 "error": f"its worker process was lost: {type(exc).__name__}: {exc}"})
                write_results(table, rows)  # resumable: finished runs survive an interrupted sweep
                if progress:
                    progress(len(rows), total)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return rows


def _scheduler_client(address: str):
    """A client of the Dask scheduler at address, with a worker to run on; exit 2 naming the address
    where none answers as a Dask scheduler within SCHEDULER_TIMEOUT s (a silent listener, another
    server, a scheduler without workers): the whole handshake is bounded, not only the connect."""
    import asyncio

    from dask.distributed import Client

    def refused(why: str) -> InputError:
        return InputError([Problem("--scheduler", None, "", f"cannot reach a Dask scheduler at '{address}' within "
                                                          f"{SCHEDULER_TIMEOUT} s: {why}")])

    async def probe() -> None:
        client = None
        try:
            client = Client(address, asynchronous=True, timeout=SCHEDULER_TIMEOUT)
            await client
            await client.wait_for_workers(1, timeout=SCHEDULER_TIMEOUT)
        finally:
            if client is not None:  # closed here, in its loop, whatever happened
                await asyncio.wait_for(client.close(), 2)

    try:
        asyncio.run(asyncio.wait_for(probe(), SCHEDULER_TIMEOUT))
    except (asyncio.TimeoutError, TimeoutError):
        raise refused("no answer as a Dask scheduler with workers") from None
    except MemoryError:  # another server's bytes read as a frame's length
        raise refused("what answered is not a Dask scheduler") from None
    except Exception as exc:  # noqa: BLE001 - not a scheduler: a refused port, another protocol, bad bytes
        raise refused(f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__) from None
    return Client(address, timeout=SCHEDULER_TIMEOUT)


# metric → (its name on an axis, unit, factor from the table's SI value, log scale); None: an
# angle, in the unit its magnitude reads best in
METRIC_AXES = {"max_error": ("max |e| of the worst joint", None, None, True),
               "rms_error": ("RMS e of the worst joint", None, None, True),
               "peak_torque": ("peak |τ| of the strongest joint", "N m", 1.0, False),
               "messages_lost": ("messages lost", "count", 1.0, False),
               "stable": ("runs that did not diverge", "fraction", 1.0, False)}
UNITS = ("N m s/rad", "N m/rad", "N m", "kg m²", "rad/s", "bit/s", "rad", "Hz", "kg", "m", "s")


def unit_of(description: str) -> str | None:
    """A key's unit as its description states it: the last ", unit" or a leading unit."""
    text = description.strip()
    for unit in UNITS:  # the longest first: "N m/rad" before "N m", "rad/s" before "rad"
        if re.search(rf"(?:^|, ){re.escape(unit)}(?=$|[;:,.)]| \()", text):
            return unit
    return "probability" if text.startswith("probability") else None


def key_axis(key: str, values) -> tuple[str, float]:
    """An axis of a swept key: a readable name, the unit (a time in ms or µs where it is small) and
    the key as written, and the factor from the key's SI values to the axis."""
    from orchestrator.scenario.model import Scenario

    field = field_at(Scenario, key)
    unit, factor = unit_of(field.description or "") if field is not None else None, 1.0
    largest = max((abs(v) for v in values if np.isfinite(v)), default=0.0)
    if unit == "s" and 0 < largest < 1e-3:
        unit, factor = "µs", 1e6
    elif unit == "s" and 0 < largest < 1:
        unit, factor = "ms", 1e3
    name = " ".join(key.split(".")[-2:]).replace("_", " ")
    return f"{name}{f' ({unit})' if unit else ''}\n{key}", factor


def plot_sweep(rows: list[dict], spec: PlotSpec, out: Path, name: str) -> Path:
    """The metric over one axis (each run a dot, their mean a line) or two (a map of the cells'
    means, each labelled in a colour readable on it; with a facet, a map per its value side by side);
    name: the sweep's, in the title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from orchestrator.apps.plots import angle_unit

    what, unit, scale, log = METRIC_AXES[spec.metric]
    m = np.array([_number(r.get(spec.metric)) for r in rows])
    if unit is None:
        unit, scale = angle_unit(float(np.nanmax(np.abs(m), initial=0.0)))
    x = np.array([_number(r.get(spec.x)) for r in rows])
    if spec.y is None:
        fig, ax = plt.subplots(figsize=(8.5, 4.4))
        _over_one_axis(ax, spec, x, m * scale, f"{what} ({unit})", scale, log, name)
    else:
        facets = list(dict.fromkeys(_text(r.get(spec.facet)) for r in rows)) if spec.facet else [None]
        fig, axes = plt.subplots(1, len(facets), figsize=(1.5 + 7 * len(facets), 4.4), squeeze=False)
        positive = m[np.isfinite(m) & (m > 0)] * scale
        limits = (positive.min(), positive.max()) if positive.size else None
        heading = f"{name}: mean over the runs of each cell; ×: a run diverged"
        if spec.facet:
            fig.suptitle(heading, fontsize=11)
        for ax, value in zip(axes[0], facets):
            sel = [value is None or _text(r.get(spec.facet)) == value for r in rows]
            _map(fig, ax, spec, [r for r, keep in zip(rows, sel) if keep], x[sel], m[sel] * scale,
                 f"{what} ({unit})", log, heading if value is None else f"{spec.facet} = {value}", limits)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def _number(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return np.nan


def _over_one_axis(ax, spec: PlotSpec, x, m, metric_label: str, scale: float, log: bool, name: str) -> None:
    from orchestrator.apps.plots import OUTSIDE, PRECISION

    x_label, fx = key_axis(spec.x, x)
    xs = np.unique(x[~np.isnan(x)])
    for xv in xs:
        sel = x == xv
        ax.plot(np.full(sel.sum(), xv * fx), m[sel], "o", color="C0", alpha=0.5)
    ax.plot(xs * fx, [np.nanmean(m[x == xv]) for xv in xs], "-", color="C1", label="mean of the runs")
    ax.set_xlabel(x_label)
    ax.set_ylabel(metric_label)
    if log:
        ax.set_yscale("log")
        ax.axhline(PRECISION * scale, ls="--", color="k", lw=0.8, label=f"the paper's precision, {PRECISION:g} rad")
    ax.legend(**OUTSIDE)
    ax.set_title(f"{name}: {spec.metric.replace('_', ' ')} per run and its mean", fontsize=10)


def _map(fig, ax, spec: PlotSpec, rows: list[dict], x, m, metric_label: str, log: bool, title: str,
         limits=None) -> None:
    """limits: the colour scale's (low, high), shared by the maps beside this one; default: this map's."""
    from matplotlib.colors import LogNorm

    from orchestrator.apps.plots import ink

    y = np.array([_number(r.get(spec.y)) for r in rows])
    (x_label, fx), (y_label, fy) = key_axis(spec.x, x), key_axis(spec.y, y)
    xs, ys = np.unique(x[~np.isnan(x)]), np.unique(y[~np.isnan(y)])
    grid = np.full((len(ys), len(xs)), np.nan)
    for i, yv in enumerate(ys):
        for j, xv in enumerate(xs):
            sel = (x == xv) & (y == yv)
            if sel.any():
                grid[i, j] = np.nanmean(m[sel])
    positive = grid[np.isfinite(grid) & (grid > 0)]
    limits = limits or ((positive.min(), positive.max()) if positive.size else None)
    norm = LogNorm(*limits) if log and limits else None
    im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", norm=norm)
    ax.set_xticks(range(len(xs)), [f"{v * fx:.3g}" for v in xs], rotation=45)
    ax.set_yticks(range(len(ys)), [f"{v * fy:.3g}" for v in ys])
    for i, yv in enumerate(ys):  # each cell's value; × where a run diverged
        for j, xv in enumerate(xs):
            color = ink(im.cmap(im.norm(grid[i, j]))) if np.isfinite(grid[i, j]) else "k"  # the blank cell
            if any(r.get("status") == "diverged" for r, a, b in zip(rows, x, y) if a == xv and b == yv):
                ax.text(j, i, "×", ha="center", va="center", color=color, fontsize=14)
            elif np.isfinite(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.3g}", ha="center", va="center", color=color, fontsize=8)
    fig.colorbar(im, ax=ax, label=metric_label + (", log scale" if norm is not None else ""))
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.set_title(title, fontsize=10)
