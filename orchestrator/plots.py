"""Figures of a run, like the paper's Figs. 4–6, plus the network's latency histograms."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from controllers.description.yamlio import InputError, Problem  # noqa: E402

from .network import DELIVERED, KINDS  # noqa: E402
from .outputs import output  # noqa: E402
from .runlog import messages, read_regular_mcap, read_topics  # noqa: E402


def _per_joint(ax_list, t, series, ylabel):
    for k, ax in enumerate(ax_list):
        for y, label, style in series(k):
            ax.plot(t, y, style, label=label, lw=1.2)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    ax_list[-1].set_xlabel("time (s)")


def plot_run(path: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    path = Path(path)
    out_dir = Path(out_dir) if out_dir else path.parent
    read_regular_mcap(path)
    d = read_topics(path)
    if "/joints" not in d or len(d["/joints"]["t"]) == 0 or "/torques" not in d:
        raise InputError([Problem(str(path), None, "", "the log has no period to plot (no /joints, /torques "
                                                      "records): the run ended before its first period")])
    j, tq = d["/joints"], d["/torques"]
    t, n = j["t"], j["q"].shape[1]
    files = []

    def save(fig, name):
        f = out_dir / f"{path.stem}_{name}.png"
        fig.tight_layout()
        with output(f) as target:
            fig.savefig(target.partial, dpi=120, format="png")
            target.commit()
        plt.close(fig)
        files.append(f)

    fig, axes = plt.subplots(n, 1, figsize=(7, 2.2 * n), sharex=True, squeeze=False)
    _per_joint(axes[:, 0], t, lambda k: [(j["qd"][:, k], f"joint {k + 1} desired", "--"),
                                         (j["q"][:, k], f"joint {k + 1} measured", "-")], "(rad)")
    axes[0, 0].set_title("Position tracking")
    save(fig, "positions")

    fig, axes = plt.subplots(n, 1, figsize=(7, 2.2 * n), sharex=True, squeeze=False)
    _per_joint(axes[:, 0], t, lambda k: [(j["error"][:, k] * 1e6, f"joint {k + 1}", "-")], "error (µrad)")
    axes[0, 0].set_title("Position tracking errors q_d − q")
    save(fig, "errors")

    fig, axes = plt.subplots(n, 1, figsize=(7, 2.2 * n), sharex=True, squeeze=False)
    _per_joint(axes[:, 0], tq["t"], lambda k: [(tq["tau"][:, k], f"τ_{k + 1}", "-"),
                                               (tq["tau_a"][:, k], f"τ_a{k + 1}", ":")], "(N m)")
    axes[0, 0].set_title("Joint control torques")
    save(fig, "torques")

    if "/network" in d:
        net = messages(d)
        fig, axes = plt.subplots(1, 4, figsize=(12, 3), squeeze=False)
        ok = net["fate"] == DELIVERED
        for i, kind in enumerate(KINDS):
            ax = axes[0, i]
            sel = ok & (net["kind"] == i)
            lat = (net["t_arrival"][sel] - net["t_send"][sel]) * 1e6
            ax.hist(lat, bins=40, color="C0")
            lost = int(((net["kind"] == i) & ~ok).sum())
            ax.set_title(f"{kind}: latency (µs), {lost} lost/late")
            ax.set_xlabel("µs")
        save(fig, "latency")
    return files
