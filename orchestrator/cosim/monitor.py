"""What the run watches once per period: the tracking error's and the torques' running statistics
(memory stays flat however long the run), the bounds beyond which it is declared diverged, and the
summary that the CLI's table, the sweep's rows and the log's metadata report."""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from controllers.description.robot import Robot

from orchestrator.cosim.network import FATES, KINDS


class RunFailed(RuntimeError):
    """The run stopped: an FMU error, a diverging state, an interruption."""


@dataclass
class Summary:
    duration: float
    wall_time: float
    max_error: np.ndarray
    rms_error: np.ndarray
    peak_torque: np.ndarray  # of the commanded τ_k
    saturated: np.ndarray  # periods that started with τ_k beyond the joint's torque_limit
    messages: dict  # kind -> {fate: count}
    stopped: str | None = None

    @property
    def real_time_factor(self) -> float:
        return self.duration / self.wall_time if self.wall_time > 0 else float("inf")

    def as_dict(self) -> dict:
        return {"duration": self.duration, "wall_time": self.wall_time, "real_time_factor": self.real_time_factor,
                "max_error": self.max_error.tolist(), "rms_error": self.rms_error.tolist(),
                "peak_torque": self.peak_torque.tolist(), "saturated": self.saturated.astype(int).tolist(),
                "messages": self.messages, "stopped": self.stopped}


STATS = 4  # rows of Monitor.stats: max |e|, Σe², peak |τ|, periods saturated


class State(NamedTuple):
    """The running statistics as they stand, in bytes: what a supervisor keeps of each period to
    write the summary of a run that ended without writing one itself."""

    periods: int
    stats: bytes  # Monitor.stats
    counts: bytes  # NetworkModel.table
    wall: float  # s of wall time in the loop
    block: int = 0  # the last block of periods in C whose records are handed over with these (handover.py)


def empty_state(n: int) -> State:
    """The statistics of a run of n modules before its first period."""
    return State(0, np.zeros((STATS, n)).tobytes(), np.zeros((len(KINDS), len(FATES)), np.int64).tobytes(), 0.0)


def summary_of(state: State, T: float, stopped: str | None) -> Summary:
    max_error, sq_error, peak, saturated = np.frombuffer(state.stats).reshape(STATS, -1)
    table = np.frombuffer(state.counts, dtype=np.int64).reshape(len(KINDS), len(FATES))
    msgs = {kind: {FATES[f]: int(c) for f, c in enumerate(row)} for kind, row in zip(KINDS, table)}
    rms = np.sqrt(sq_error / max(state.periods, 1))
    return Summary(state.periods * T, state.wall, max_error.copy(), rms, peak.copy(), saturated.copy(), msgs, stopped)


class Monitor:
    def __init__(self, robot: Robot, max_error: float, T: float):
        n = robot.n
        self.T, self.max_error_bound = T, max_error
        self.periods, self.stats = 0, np.zeros((STATS, n))
        self.max_error, self.sq_error, self.peak, self.saturated = self.stats  # views: updated in place
        self.torque_limit = robot.torque_limits
        joints = [m.joint for m in robot.modules]
        self.q_lo = np.array([j.position_limits[0] for j in joints])
        self.q_hi = np.array([j.position_limits[1] for j in joints])
        self.qdot_max = np.array([j.velocity_limit for j in joints])
        # the same bounds on (q, q̇, e) stacked: one comparison pair per period while they hold
        e_max = np.full(n, max_error)
        self.lo = np.concatenate([self.q_lo, -self.qdot_max, -e_max])
        self.hi = np.concatenate([self.q_hi, self.qdot_max, e_max])

    def period(self, q, e, tau) -> None:
        """One period's start: the error e = q_d − q and the torques commanded."""
        self.periods += 1
        np.maximum(self.max_error, np.abs(e), out=self.max_error)
        self.sq_error += e * e
        magnitude = np.abs(tau)
        np.maximum(self.peak, magnitude, out=self.peak)
        self.saturated += magnitude > self.torque_limit

    def check(self, t: float, q, qdot, e) -> None:
        """Stop at the first declared bound a joint crosses, naming it (the log keeps the way there)."""
        x = np.concatenate((q, qdot, e))
        if ((self.lo <= x) & (x <= self.hi)).all():
            return  # every bound holds (a NaN fails every comparison)
        checks = [(~np.isfinite(q) | ~np.isfinite(qdot), "has a non-finite state"),
                  ((q < self.q_lo) | (q > self.q_hi), "left its position limits"),
                  (np.abs(qdot) > self.qdot_max, "exceeded its velocity limit"),
                  (np.abs(e) > self.max_error_bound, "exceeded divergence.max_error")]
        for bad, what in checks:
            if np.any(bad):
                k = int(np.argmax(bad))
                raise RunFailed(f"diverged: joint {k + 1} {what} at t = {t:.6g} s "
                                f"(q = {q[k]:.6g} rad, q̇ = {qdot[k]:.6g} rad/s, error = {e[k]:.6g} rad)")

    def state(self, table: np.ndarray, wall: float, block: int = 0) -> State:
        """table: the network model's messages, a row of counts per fate for each kind."""
        return State(self.periods, self.stats.tobytes(), table.tobytes(), wall, block)

    def summary(self, wall: float, stopped: str | None, table: np.ndarray) -> Summary:
        return summary_of(self.state(table, wall), self.T, stopped)
