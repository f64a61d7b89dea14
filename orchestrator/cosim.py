"""The co-simulation master algorithm: the run loop over one explicit timeline per sampling period.

Each room of the run is its own module: the timeline (periods, ticks, events, the trajectory's
samples), the controller network (the FMUs and their ports), the exchange (how A–D travel: event-
driven messages, the compiled ideal cycle or Jacobi coupling, chosen once), the network model
(latencies, loss), the monitor (statistics, divergence, the summary) and the recorder (the log).
This loop only ticks them: per slave tick the events due before it and the tick itself, per period
the events up to its end, the log's flush, the progress report and the stop request.
"""
from __future__ import annotations

import time as wallclock

import numpy as np

from controllers.description.robot import Robot
from controllers.settings import module_settings
from plant_exudyn.plant import Plant

from .exchange import choose
from .fmu_cache import fmu_paths
from .monitor import Monitor, RunFailed, Summary  # noqa: F401 - RunFailed, Summary: the run's interface
from .network import NetworkModel
from .nodes import ControllerNetwork
from .recording import Recorder
from .scenario import Scenario, desired
from .timeline import Timeline

PROGRESS_INTERVAL = 0.2  # s of wall time between progress reports


class Reports:
    """progress(t, wall) a few times a second of wall time: a progress bar costs ~100 µs a call."""

    def __init__(self, progress, start: float):
        self.progress, self.start, self.next = progress, start, start

    def __call__(self, t: float, now: float, last: bool = False) -> None:
        if last or now >= self.next:
            self.progress(t, now - self.start)
            self.next = now + PROGRESS_INTERVAL


class CoSimulation:
    """compiled: use the compiled tick and ideal cycle where a C compiler is at hand (False: the
    Python tick and the event handlers throughout, the same run)."""

    def __init__(self, sc: Scenario, robot: Robot, log=None, fmu_dir=None, compiled: bool = True, stop=None):
        self.sc, self.robot = sc, robot
        self.stop = stop  # .requested: end the run after the current period
        n = self.n = robot.n
        self.T = sc.T
        trajectory = desired(sc, n)
        self.timeline = Timeline(sc.T, int(round(sc.rates.slave / sc.rates.master)), sc.duration, trajectory)
        qd0, qd_dot0, _ = trajectory(0.0)
        self.plant = Plant(robot, sc.plant, q0=qd0, qdot0=qd_dot0)
        self.chain = self.plant.chain
        self.fmu_files = fmu_paths(sc, n, fmu_dir)
        self.settings = module_settings(sc.controller, robot, sc.T)
        self.nodes = ControllerNetwork(sc, robot, self.settings, self.fmu_files, fmu_dir, compiled)
        self.net = NetworkModel(sc.network, n, np.random.default_rng(sc.seed))
        self.monitor = Monitor(robot, sc.divergence.max_error, sc.T)
        self.recorder = Recorder(log, self) if log is not None else None
        self.exchange = choose(self, compiled)

    def record_period(self, t0: float, A, desired, diag=None) -> None:
        """A period's start: its statistics, its log row (A as sent; diag: the modules' diagnostics,
        read here where not given) and the divergence check."""
        q, qdot, _, _ = self.plant.state()
        qd, qd_dot, _ = desired
        e = qd - q
        tau = self.nodes.tau
        self.monitor.period(q, e, tau)
        if self.recorder:
            if diag is None:
                diag = self.nodes.diagnostics()
            self.recorder.period(t0, q, qdot, qd, qd_dot, np.array(A), tau, diag, self.plant)
        self.monitor.check(t0, q, qdot, e)

    def run(self, progress=None) -> Summary:
        tl, tick, rec = self.timeline, self.exchange.tick, self.recorder
        per_tick = rec if rec and rec.tick_topic else None
        sensors, tau, events = self.nodes.sensors, self.nodes.tau, tl.events
        start = wallclock.perf_counter()
        stopped, report = None, Reports(progress, start) if progress else None
        try:
            for p in range(tl.periods):
                for j, t in enumerate(tl.ticks_of(p)):
                    if events:
                        tl.run_before(t)
                    tick(t, p, j)
                    if per_tick:
                        per_tick.tick(t, sensors, tau)
                end = tl.end(p)
                tl.run_through(end)  # this period's messages; one arriving exactly at its deadline too
                if rec:
                    rec.flush(end)
                if report:
                    report(end, wallclock.perf_counter())
                if self.stop is not None and self.stop.requested:
                    raise KeyboardInterrupt
            self.plant.advance(tl.periods * self.T)
            if report:
                report(tl.periods * self.T, wallclock.perf_counter(), last=True)
        except KeyboardInterrupt:
            stopped = "interrupted"
            raise
        finally:
            self.summary = self.monitor.summary(wallclock.perf_counter() - start, stopped, self.net.counts)
        return self.summary

    def close(self) -> None:
        self.nodes.close()
