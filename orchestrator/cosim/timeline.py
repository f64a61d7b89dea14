"""The run's time: periods of T = 1/master, each cut into the slaves' ticks of h = T/ticks, and the
queue of message events that fall between ticks.

A time is named by its period p and tick j: t = p·T + j·h, computed in one place so that every
part of the run meets at the same floating-point instants. Two instants closer than SAME_INSTANT
are one (a message at its deadline, a record that is due); a controller is stepped only across
more than MIN_STEP.
"""
from __future__ import annotations

import heapq

import numpy as np

SAME_INSTANT = 1e-12  # s
MIN_STEP = 1e-13  # s
DESIRED_BLOCK = 256  # periods of the trajectory sampled at once

# events of one instant run in this order, after the tick of that instant
PRIO_A, PRIO_B, PRIO_C, PRIO_D = range(1, 5)


class Timeline:
    def __init__(self, T: float, ticks: int, duration: float, desired):
        self.T, self.ticks, self.h = T, ticks, T / ticks
        self.periods = int(round(duration / T))
        self.events: list = []  # the queue (a heap): empty when no message is under way
        self._counter = 0
        self._desired, self._rows, self._block = desired, None, None  # the block sampled: its first period

    def time(self, p: int, j: int) -> float:
        """Tick j of period p."""
        return p * self.T + j * self.h

    def ticks_of(self, p: int) -> list[float]:
        """The times of period p's ticks, time(p, j) for every j."""
        t0, h = p * self.T, self.h
        return [t0 + j * h for j in range(self.ticks)]

    def end(self, p: int) -> float:
        """The end of period p (its deadline at network.deadline = 1)."""
        return p * self.T + self.T

    # -- events ----------------------------------------------------------------------------------
    def push(self, t: float, prio: int, fn, *args) -> None:
        self._counter += 1
        heapq.heappush(self.events, (t, prio, self._counter, fn, args))

    def run_before(self, t: float) -> None:
        """Every event before t: at equal times the tick goes first."""
        events = self.events
        while events and events[0][0] < t:
            te, _, _, fn, args = heapq.heappop(events)
            fn(te, *args)

    def run_through(self, t: float) -> None:
        """Every event up to t, one arriving at t itself too."""
        events = self.events
        while events and events[0][0] <= t + SAME_INSTANT:
            te, _, _, fn, args = heapq.heappop(events)
            fn(te, *args)

    # -- the desired trajectory ------------------------------------------------------------------
    def desired_at(self, p: int):
        """q_d, q̇_d, q̈_d at period p's start, sampled a block of periods at a time (the same numbers)."""
        i = p % DESIRED_BLOCK
        if self._block != p - i:
            self._block = p - i
            self._rows = self._desired(((p - i + np.arange(DESIRED_BLOCK)) * self.T)[:, None])
        qd, qd_dot, qd_ddot = self._rows
        return qd[i], qd_dot[i], qd_ddot[i]
