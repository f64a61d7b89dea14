"""The co-simulation master algorithm: the run loop over one explicit timeline per sampling period.

Each room of the run is its own module: the timeline (periods, ticks, events, the trajectory's
samples), the controller network (the FMUs and their ports), the exchange (how A–D travel: event-
driven messages, the compiled ideal cycle or Jacobi coupling, chosen once), the network model
(latencies, loss), the monitor (statistics, divergence, the summary) and the recorder (the log).
This loop only ticks them: per slave tick the events due before it and the tick itself, per period
the events up to its end, the log's end of period and the stop request. A supervised run (run.py)
has it in a process of its own (supervise.py), watched through its activity and its log's batches.
"""
from __future__ import annotations

import gc
import time as wallclock
from pathlib import Path

import numpy as np
from numpy.random import default_rng  # with this module (numpy's is lazy): a forked loop inherits it

from controllers.description.robot import Robot
from controllers.settings import module_settings
from plant_exudyn.plant import Plant

from orchestrator.cosim import handover
from orchestrator.cosim.exchange import InstantCycle, Messages, choose
from orchestrator.cosim.monitor import Monitor, RunFailed, State, Summary  # noqa: F401 - RunFailed, Summary: its API
from orchestrator.cosim.native import BlockTicks, PeriodBlock, notice
from orchestrator.cosim.network import NetworkModel
from orchestrator.cosim.nodes import ControllerNetwork
from orchestrator.cosim.plant_fmu import FMUPlant
from orchestrator.cosim.recording import Recorder
from orchestrator.cosim.timeline import Timeline
from orchestrator.fmi.fmu_cache import fmu_paths
from orchestrator.process.activity import Activity
from orchestrator.scenario.model import Scenario, desired


class CoSimulation:
    """compiled: use the compiled tick and ideal cycle where a C compiler is at hand (False: the
    Python tick and the event handlers throughout, the same run). activity: where the loop
    announces its FMU calls and finds a stop request (shared with a supervisor; else its own);
    scratch: where the FMUs are unpacked (ControllerNetwork). record: write the records (False: a
    supervised run without a file, whose log hands over the statistics alone). shared: where a
    block of periods in C keeps its rows (handover.attach: shared with a supervisor; else its own).
    federation: the units on nodes of a distributed run (federation.hub.Hub: proxies of the plant and
    the FMUs; the Python tick and event handlers, the same run)."""

    def __init__(self, sc: Scenario, robot: Robot, log=None, fmu_dir=None, compiled: bool = True,
                 activity: Activity | None = None, scratch=None, record: bool = True, shared=None, federation=None):
        self.sc, self.robot, self.federation = sc, robot, federation
        compiled = compiled and federation is None
        self.activity = activity if activity is not None else Activity()
        self._start = None  # the loop's start on the wall clock
        n = self.n = robot.n
        self.T = sc.T
        trajectory = desired(sc, n)
        self.timeline = Timeline(sc.T, int(round(sc.rates.slave / sc.rates.master)), sc.duration, trajectory)
        qd0, qd_dot0, _ = trajectory(0.0)
        self.plant = (federation.plant(robot, sc.plant) if federation else FMUPlant(robot, sc.plant) if sc.plant.fmu
                      else Plant(robot, sc.plant, q0=qd0, qdot0=qd_dot0))
        try:  # a plant FMU is freed where what follows fails
            self.chain = self.plant.chain
            self.fmu_files = fmu_paths(sc, n, fmu_dir)
            self.settings = module_settings(sc.controller, robot, sc.T, q0=qd0)
            self.net = NetworkModel(sc.network, n, default_rng(sc.seed), give=sc.controller.compliance.damping is not None)
            self.monitor = Monitor(robot, sc.divergence.max_error, sc.T)
            self.log, self.periods = log, None  # periods: the PeriodBlock, once built
            if log is not None:
                log.state = self.state
            # the log's header, before the FMUs; record=False: the log carries the statistics alone
            self.recorder = Recorder(log, self) if log is not None and record else None
            if federation:
                self.plant.open()
            elif isinstance(self.plant, FMUPlant):
                self.plant.open(self.activity, n + 1, scratch and Path(scratch) / "plant")
            network = federation.network if federation else ControllerNetwork
            self.nodes = network(sc, robot, self.settings, self.fmu_files, self.activity, fmu_dir, compiled, scratch)
        except BaseException:
            self._close_plant()
            raise
        self.exchange = choose(self, compiled)
        self.block = self._block() if compiled else None
        self.periods = self._periods(shared or handover.own(n))

    def _block(self) -> BlockTicks | None:
        """A period's ticks as one C call where nothing needs Python between them: the ticks after
        the first on the ideal cycle, or those after the period's last message on a network (the
        event-driven exchange), on the compiled tick, without a per-tick log, with encoders without a
        history; else None (and where the C loop cannot be built, the Python one, the same run)."""
        compiled = isinstance(self.exchange, (InstantCycle, Messages)) and self.nodes.compiled
        stepping = self.plant.stepping() if compiled and not (self.recorder and self.recorder.tick_topic) else None
        if stepping is None:
            return None
        try:
            return BlockTicks(self.nodes.tick, self.plant, stepping, self.nodes.sensors, self.nodes.tau,
                              self.nodes.cache)
        except OSError as exc:
            notice("the period's ticks in one call (loop.c)", exc)
            return None

    def _periods(self, shared) -> PeriodBlock | None:
        """Whole periods as one C call where the period block runs: on the ideal cycle, or on a network's
        messages where the cycle's FMI calls can be made from C (compiled_cycle); else None."""
        if self.block is None:
            return None
        if isinstance(self.exchange, InstantCycle):
            cycle, network = self.exchange.cycle, None
        else:
            cycle, network = self.nodes.compiled_cycle(diagnostics=self.recorder is not None), self.net
            if cycle is None:
                return None
        m = self.monitor
        try:
            return PeriodBlock(self.block, cycle, self.T, self.timeline.ticks, m.stats, m.lo, m.hi, *shared,
                               self.nodes.cache, network)
        except OSError as exc:
            notice("whole periods in one call (loop.c, network.c)", exc)
            return None

    def _ordinary(self, p: int) -> int:
        """How many periods from p a PeriodBlock may take: none with a record due at its start that
        needs the plant (Recorder.due), the last one the period whose end the log's next flush falls
        in; at most handover.BLOCK."""
        tl, rec, log = self.timeline, self.recorder, self.log
        last = min(tl.periods, p + handover.BLOCK)
        for q in range(p, last):
            if rec and rec.due(tl.time(q, 0)):
                return q - p
            if log is not None and tl.end(q) >= log.next_flush:
                return q - p + 1
        return last - p

    def state(self) -> State:
        """The run's statistics as they stand (for a supervisor's summary of a run that dies)."""
        wall = 0.0 if self._start is None else wallclock.perf_counter() - self._start
        return self.monitor.state(self.net.table, wall, self.periods.pending.seq if self.periods else 0)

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

    def run(self) -> Summary:
        tl, tick, rec, activity, log = self.timeline, self.exchange.tick, self.recorder, self.activity, self.log
        block = self.block
        per_tick = rec if rec and rec.tick_topic else None
        sensors, tau, events = self.nodes.sensors, self.nodes.tau, tl.events
        start = self._start = wallclock.perf_counter()
        stopped = None
        p = 0
        gc.freeze()  # the collector's full passes skip what the set-up made: they would cost ~4 % of the loop
        try:
            while p < tl.periods:
                if self.periods is not None and (count := self._ordinary(p)):
                    p += self.exchange.periods(p, count)
                else:
                    ticks = tl.ticks_of(p)
                    for j, t in enumerate(ticks):
                        if events:
                            tl.run_before(t)
                        if j and block is not None and (not events or events[0][0] >= ticks[-1]):
                            block(np.array(ticks[j:]))  # no message due before the period's last tick: in C
                            break
                        tick(t, p, j)
                        if per_tick:
                            per_tick.tick(t, sensors, tau)
                    p += 1
                end = tl.end(p - 1)
                tl.run_through(end)  # these periods' messages; one arriving exactly at its deadline too
                if rec:
                    rec.flush(end)
                elif log is not None:
                    log.end_period(end)
                if activity.requested:
                    raise KeyboardInterrupt
            self.plant.advance(tl.periods * self.T)
        except KeyboardInterrupt:
            stopped = "interrupted"
            raise
        finally:
            gc.unfreeze()
            self.summary = self.monitor.summary(wallclock.perf_counter() - start, stopped, self.net.table)
        return self.summary

    def close(self) -> None:
        try:
            self.nodes.close()
        finally:
            self._close_plant()

    def _close_plant(self) -> None:
        if isinstance(self.plant, FMUPlant) or self.federation:
            self.plant.close()
