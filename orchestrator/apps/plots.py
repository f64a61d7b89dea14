"""Figures of a run, like the paper's Figs. 4–6, plus the network's latency histograms: every axis
names its quantity and unit, the time a run diverged is marked, and the first milliseconds' torque
transient does not set the torque axes (it is clipped, and the figure says so)."""
from __future__ import annotations

import json
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from controllers.description.yamlio import InputError, Problem  # noqa: E402

from orchestrator.apps.arm_view import draw, read_view, visuals  # noqa: E402
from orchestrator.cosim.network import DELIVERED, KINDS  # noqa: E402
from orchestrator.log.outputs import PDF, PNG, XML, output  # noqa: E402
from orchestrator.log.runlog import messages, read_metadata, read_regular_mcap, read_topics, scenario_of  # noqa: E402

FORMATS = ("png", "pdf", "svg")
TRANSIENT = 0.02  # s at the start left out of the torque axes' range
PRECISION = 1e-4  # rad: the paper's bound on the link error
OUTSIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0, "fontsize": 8}  # legends


def angle_unit(largest: float) -> tuple[str, float]:
    """The unit an angle of this magnitude (rad) reads best in, and the factor from rad to it."""
    if largest < 1e-3:
        return "µrad", 1e6
    return ("mrad", 1e3) if largest < 1.0 else ("rad", 1.0)


def ink(rgba) -> str:
    """Text colour readable on a fill: black on bright colours (yellow), white on dark ones."""
    red, green, blue = rgba[:3]
    return "k" if 0.299 * red + 0.587 * green + 0.114 * blue > 0.5 else "w"  # ITU-R BT.601 luma


def _per_joint(ax_list, t, series, ylabel, diverged=None, bound=None):
    """One axis a joint; bound: ±bound drawn as the paper's precision (in the axis's unit)."""
    for k, ax in enumerate(ax_list):
        for y, label, style in series(k):
            ax.plot(t, y, label=label, **style)
        ax.set_ylabel(ylabel.format(k=k + 1))
        ax.grid(alpha=0.3)
        if bound is not None:
            for sign in (1, -1):
                ax.axhline(sign * bound, color="k", lw=0.8, ls="--",
                           label="±1e-4 rad, the paper's bound" if sign > 0 else None)
        if diverged is not None:
            ax.axvline(diverged, color="red", lw=1, ls="--", label=f"diverged, t = {diverged:.4g} s")
        ax.legend(**OUTSIDE)
    ax_list[-1].set_xlabel("time t (s)")


def _diverged_at(path: Path) -> float | None:
    meta = read_metadata(path)
    stopped = json.loads(meta["summary"]["json"]).get("stopped") if "summary" in meta else None
    m = re.search(r"diverged: .* at t = ([0-9.eE+-]+) s", stopped or "")
    return float(m.group(1)) if m else None


def _without_transient(ax, t, *series) -> bool:
    """The y range of the series after the first TRANSIENT s (with a margin); True if that clips."""
    late = t > TRANSIENT
    if late.sum() < 2:
        return False
    lo = min(np.nanmin(y[late]) for y in series)
    hi = max(np.nanmax(y[late]) for y in series)
    pad = 0.1 * (hi - lo) if hi > lo else 0.1 * max(abs(hi), 1e-9)
    ax.set_ylim(lo - pad, hi + pad)
    return any(np.nanmin(y) < lo - pad or np.nanmax(y) > hi + pad for y in series)


def plot_run(path: str | Path, out_dir: str | Path | None = None, fmt: str = "png", progress=None) -> list[Path]:
    """The run's figures as files of fmt in out_dir (default: beside the log); progress(what) is
    told each step (reading the log, each figure written)."""
    path = Path(path)
    progress = progress or (lambda what: None)
    if fmt not in FORMATS:
        raise InputError([Problem("--format", None, "", f"'{fmt}': expected one of {', '.join(FORMATS)}")])
    read_regular_mcap(path)
    progress("reading the log")
    d = read_topics(path)
    if "/joints" not in d or len(d["/joints"]["t"]) == 0 or "/torques" not in d:
        raise InputError([Problem(str(path), None, "", "the log has no period to plot (no /joints, /torques "
                                                      "records): the run ended before its first period")])
    save = _Saver(path, Path(out_dir) if out_dir else path.parent, fmt, scenario_of(path).get("name", path.stem),
                  progress)
    diverged = _diverged_at(path)
    _tracking(save, d["/joints"], diverged)
    _torques(save, d["/torques"], diverged)
    _arm(save, *read_view(path))
    if "/network" in d:
        _latency(save, messages(d))
    return save.files


class _Saver:
    """Writes a run's figures: out_dir/<log>_<figure>.<fmt>, titled with the scenario's name (rigid and
    compliant figures look alike), each file complete or not there."""

    def __init__(self, path: Path, out_dir: Path, fmt: str, name: str, progress):
        self.path, self.out_dir, self.fmt, self.name, self.progress = path, out_dir, fmt, name, progress
        self.files: list[Path] = []

    def __call__(self, fig, figure: str, title: str, legend_below: bool = False) -> None:
        """legend_below: one legend for all axes under them (the first axis's entries)."""
        f = self.out_dir / f"{self.path.stem}_{figure}.{self.fmt}"
        if legend_below:
            handles, labels = fig.axes[0].get_legend_handles_labels()
            fig.legend(handles, labels, loc="lower center", ncol=max(len(labels), 1), fontsize=8)
            fig.suptitle(f"{self.name}: {title}", fontsize=10)
            fig.tight_layout(rect=(0, 0.08, 1, 1))
        else:
            fig.axes[0].set_title(f"{self.name}: {title}", fontsize=10)
            fig.tight_layout()
        with output(f, {"png": PNG, "pdf": PDF, "svg": XML}[self.fmt]) as target:
            fig.savefig(target.partial, dpi=120, format=self.fmt)
            target.commit()
        plt.close(fig)
        self.files.append(f)
        self.progress(f.name)


def _size(n: int) -> tuple:
    return 9, 2.2 * n  # the legends stand right of the axes


def _tracking(save: _Saver, j: dict, diverged) -> None:
    """Figs. 4 and 5: the desired and measured angles, and the errors with the precision bound."""
    t, n = j["t"], j["q"].shape[1]
    desired = {"color": "k", "lw": 2.2, "alpha": 0.35}
    fig, axes = plt.subplots(n, 1, figsize=_size(n), sharex=True, squeeze=False)
    _per_joint(axes[:, 0], t, lambda k: [(j["qd"][:, k], r"desired $q_{%dd}$" % (k + 1), desired),
                                         (j["q"][:, k], r"measured $q_{%d}$" % (k + 1), {"color": "C0", "lw": 1.0})],
               "joint {k} angle (rad)", diverged)
    save(fig, "positions", "position tracking")

    fig, axes = plt.subplots(n, 1, figsize=_size(n), sharex=True, squeeze=False)
    unit, scale = angle_unit(float(np.nanmax(np.abs(j["error"]), initial=0.0)))
    _per_joint(axes[:, 0], t, lambda k: [(j["error"][:, k] * scale, r"$q_{%dd} - q_{%d}$" % (k + 1, k + 1),
                                          {"color": "C0", "lw": 1.0})], "joint {k} error (%s)" % unit, diverged,
               bound=PRECISION * scale)
    save(fig, "errors", "position tracking errors")


def _torques(save: _Saver, tq: dict, diverged) -> None:
    """Fig. 6: the torque commanded, τ* of (29), τ_a from D, and what a torque limit let through."""
    tt, n = tq["t"], tq["tau"].shape[1]
    fig, axes = plt.subplots(n, 1, figsize=_size(n), sharex=True, squeeze=False)
    limited = [k for k in range(n) if "tau_applied" in tq and np.any(tq["tau_applied"][:, k] != tq["tau"][:, k])]
    _per_joint(axes[:, 0], tt, lambda k: [
        (tq["tau"][:, k], r"$\tau_{%d}$ commanded" % (k + 1), {"color": "C0", "lw": 1.2}),
        (tq["tau_star"][:, k], r"$\tau^*_{%d}$ (29)" % (k + 1), {"color": "C2", "lw": 1.0, "ls": "--"}),
        (tq["tau_a"][:, k], r"$\tau_{a%d}$ from D" % (k + 1), {"color": "C1", "lw": 1.0, "ls": ":"})] + (
        [(tq["tau_applied"][:, k], r"$\tau_{%d}$ applied (torque limit)" % (k + 1), {"color": "C3", "lw": 1.0})]
        if k in limited else []), "joint {k} torque (N m)", diverged)
    clipped = [_without_transient(ax, tt, *(tq[x][:, k] for x in ("tau", "tau_star", "tau_a")
                                            if np.isfinite(tq[x][:, k]).any()))
               for k, ax in enumerate(axes[:, 0])]
    save(fig, "torques", "joint control torques" + (f" (the first {TRANSIENT * 1e3:g} ms' transient is off the "
                                                     "axes)" if any(clipped) else ""))


def _arm(save: _Saver, description, views) -> None:
    """The arm as a viewer shows it: the URDF posed by /tf, at its start and end (where the log has them)."""
    if not (description and views):
        return
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    shapes = visuals(description)
    for (tv, poses), alpha in zip((views[0], views[-1]), (0.35, 1.0)):
        draw(ax, shapes, poses, alpha)
    ends = np.array([p for _, poses in views for _, p in poses.values()])
    centre, half = ends.mean(axis=0), max(np.ptp(ends, axis=0).max() / 2 + 0.1, 0.2)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.view_init(elev=20, azim=-60)
    save(fig, "arm", f"the arm from the log's URDF and /tf,\nt = {views[0][0]:g} s (faint) and "
                     f"t = {views[-1][0]:.3g} s")


def _latency(save: _Saver, net: dict) -> None:
    """The delivered messages' latencies by kind and module: only where there is a distribution."""
    ok = net["fate"] == DELIVERED
    lat = (net["t_arrival"] - net["t_send"]) * 1e6
    if not (ok.any() and np.ptp(lat[ok]) > 0):
        return
    fig, axes = plt.subplots(1, 4, figsize=(12, 3.6), squeeze=False)
    for i, kind in enumerate(KINDS):
        ax = axes[0, i]
        sel = ok & (net["kind"] == i)
        lo, hi = (lat[sel].min(), lat[sel].max()) if sel.any() else (0.0, 0.0)
        bins = np.linspace(lo, hi, 41) if hi > lo else np.linspace(lo - 0.5, lo + 0.5, 41)
        for m in np.unique(net["module"][sel]).astype(int):  # one bins for all: a bus's spikes show
            ax.hist(lat[sel & (net["module"] == m)], bins=bins, alpha=0.6, label=f"module {m}")
        lost = int(((net["kind"] == i) & ~ok).sum())
        ax.set_title(f"{kind}: {lost} lost or late", fontsize=10)
        ax.set_xlabel("latency (µs)")
        ax.set_ylabel("messages")
    save(fig, "latency", "latency of the delivered messages by kind", legend_below=True)  # no bar hidden
