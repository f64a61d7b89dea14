"""The co-simulation master algorithm: one explicit, event-driven timeline per sampling period.

Per period T starting at t0 (spec §4): at t0 every slave samples its sensors and sends A; the
master runs step 2 when the last A is in and broadcasts B; each slave runs step 4 on its B and
answers C; the master runs step 6 when the last C is in and broadcasts D; at D's arrival the
slave's torque τ_k = τ*_k + τ_ak changes and is held. Between these events each slave's local
loop ticks at the slave rate: it reads its sensors and updates τ*_k (29). Messages have latencies
and may be lost; one that arrives after the deadline is late; a lost or late message is handled
by the scenario's policy (hold the last value, or skip the rest of the cycle). The plant and the
slave FMUs are advanced exactly to every event; the master FMU is stateless (direct feedthrough).
"""
from __future__ import annotations

import heapq
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from controllers import kinematics as kin
from controllers.robot import Robot
from fmus.build import DEFAULT_OUT
from fmus.parameters import master_parameters, module_parameters
from plant_exudyn.plant import Plant

from . import ports
from .fmu import FMUInstance, Port
from .native import BatchCycle, BatchTick
from .fmu_cache import fmu_paths
from .network import DELIVERED, FATES, KINDS, Message, NetworkModel
from .portmap import port_table, resolve
from .recording import Recorder
from .scenario import Scenario, desired
from .setup import module_settings

PRIO_A, PRIO_B, PRIO_C, PRIO_D = range(1, 5)  # ticks run before messages of the same instant


DESIRED_BLOCK = 256  # periods of the trajectory sampled at once
PROGRESS_INTERVAL = 0.2  # s of wall time between progress reports


class RunFailed(RuntimeError):
    """The run stopped: an FMU error, a diverging state, an interruption."""


class Calls:
    """How an FMU is called: the fast path (raw C functions, preallocated arrays) or fmpy's own
    wrappers (the straightforward path, kept to check the fast one against)."""

    def __init__(self, fmu: FMUInstance, fast: bool):
        self.fmu, self.fast = fmu, fast

    def set(self, port: Port, values) -> None:
        if self.fast:
            self.fmu.write(port, values)
        else:
            self.fmu.set(port.vrs, values)

    def get(self, port: Port) -> np.ndarray:
        return self.fmu.read(port) if self.fast else self.fmu.get(port.vrs)

    def step(self, t: float, h: float) -> None:
        if self.fast:
            self.fmu.step(t, h)
        else:
            self.fmu.do_step(t, h)


class NodePorts(Calls):
    """A module controller's ports; a port its FMU lacks is left out (set: skipped, get: default)."""

    def __init__(self, fmu: FMUInstance, resolved: dict, fast: bool):
        super().__init__(fmu, fast)

        def group(names):
            present = [(i, resolved[nm]) for i, nm in enumerate(names) if resolved.get(nm)]
            port = fmu.port([v for _, v in present]) if present else None
            return np.array([i for i, _ in present], dtype=int), port, len(present) == len(names)

        self.sensors, self.tau = group(ports.SENSORS), group([ports.TORQUE])
        self.A, self.B, self.C, self.D = (group(ports.module_names(kind)) for kind in KINDS)
        self.diag = group(ports.DIAGNOSTICS)

    def put(self, grp, values) -> None:
        idx, port, full = grp
        if port is not None:
            self.set(port, values if full else np.asarray(values, dtype=float)[idx])

    def take(self, grp, size: int, default=0.0) -> np.ndarray:
        idx, port, full = grp
        if full:
            return self.get(port)
        out = np.array(np.broadcast_to(default, size), dtype=float)
        if port is not None:
            out[idx] = self.get(port)
        return out


@dataclass
class Cycle:
    """What the network has done so far in one period."""

    period: int
    t0: float
    deadline: float
    pending: int
    complete: bool = True  # no message of this cycle lost or late so far
    C_ready: list = field(default_factory=list)
    C_values: list = field(default_factory=list)
    A_values: list = field(default_factory=list)
    desired: tuple = ()  # q_d, q̇_d, q̈_d at t0


@dataclass
class Summary:
    duration: float
    wall_time: float
    max_error: np.ndarray
    rms_error: np.ndarray
    peak_torque: np.ndarray
    messages: dict  # kind -> {fate: count}
    stopped: str | None = None

    @property
    def real_time_factor(self) -> float:
        return self.duration / self.wall_time if self.wall_time > 0 else float("inf")

    def as_dict(self) -> dict:
        return {"duration": self.duration, "wall_time": self.wall_time, "real_time_factor": self.real_time_factor,
                "max_error": self.max_error.tolist(), "rms_error": self.rms_error.tolist(),
                "peak_torque": self.peak_torque.tolist(), "messages": self.messages, "stopped": self.stopped}


class CoSimulation:
    def __init__(self, sc: Scenario, robot: Robot, log=None, fmu_dir=None, fast: bool = True, stop=None):
        self.sc, self.robot, self.log = sc, robot, log
        self.stop = stop  # .requested: end the run after the current period
        n = self.n = robot.n
        self.T = sc.T
        self.ticks = int(round(sc.rates.slave / sc.rates.master))
        self.h = self.T / self.ticks
        self.desired = desired(sc, n)
        self._desired_rows = None
        self.chain = kin.Chain.from_robot(robot)
        qd0, qd_dot0, _ = self.desired(0.0)
        self.plant = Plant(robot, sc.plant, q0=qd0, qdot0=qd_dot0)
        paths = fmu_paths(sc, n, fmu_dir)
        self.fmu_files = paths
        self.settings = module_settings(sc, robot)
        self.master, self.modules, self.ports = None, [], []
        spec_m = sc.fmus.master if hasattr(sc.fmus.master, "mapping") else None
        name_m = (resolve(spec_m.path, "master", n, spec_m.mapping)[0] if spec_m
                  else {port: port for port in port_table("master", n)})
        try:
            self.master = FMUInstance(paths["master"], "master")
            self.master.initialize(dict(spec_m.parameters) if spec_m
                                   else master_parameters(robot, sc.controller.lambda_))
            own = {port: port for port in port_table("module", n)}
            for k, s in enumerate(self.settings):
                spec = sc.fmus.modules.get(k + 1)
                fmu = FMUInstance(spec.path if spec else paths["module"], f"module{k + 1}")
                self.modules.append(fmu)
                if spec:  # a foreign controller: its own parameters, our ports through its mapping
                    resolved = resolve(spec.path, "module", n, spec.mapping)[0]
                    fmu.initialize(dict(spec.parameters))
                else:
                    resolved = own
                    fmu.initialize(module_parameters(s))
                self.ports.append(NodePorts(fmu, resolved, fast))
        except Exception:
            self.close()  # free what was instantiated before the failure
            raise
        m = self.master
        self.calls_m = Calls(m, fast)
        self.vr_m = {kind: [m.vrs([name_m[x] for x in ports.master_names(kind, k + 1)]) for k in range(n)]
                     for kind in KINDS}
        self.port_m = {kind: [m.port(vrs) for vrs in self.vr_m[kind]] for kind in "AC"}
        vr_all = {kind: sum(self.vr_m[kind], []) for kind in KINDS}  # every module's, in module order
        self.port_m_B_all = m.port(vr_all["B"])
        self.port_m_D_all = m.port(vr_all["D"])
        self.port_m_cycle = m.port([name_m[x] for x in ["seq", "t0"] + [
            f"traj[{k}].{y}" for y in ("qd", "qd_dot", "qd_ddot") for k in range(1, n + 1)]])
        self.sensors = np.zeros((n, 2))
        # every module with both sensors and its torque: the tick calls the FMUs directly
        full = all(p.sensors[2] and p.tau[2] for p in self.ports)
        self._direct = [(p.fmu, p.sensors[1], p.tau[1]) for p in self.ports] if fast and full else None
        self.net = NetworkModel(sc.network, n, np.random.default_rng(sc.seed))
        self.module_time = np.zeros(n)
        self.tau = np.zeros(n)
        self._batch = None
        if self._direct and len({f.fmi3 for f, _, _ in self._direct}) == 1:
            try:  # one C call per tick for all modules; without a compiler the Python loop does it
                self._batch = BatchTick([f for f, _, _ in self._direct], [s for _, s, _ in self._direct],
                                        [t for _, _, t in self._direct], self.sensors, self.module_time, self.tau,
                                        Path(fmu_dir) if fmu_dir else DEFAULT_OUT)
            except OSError:
                self._batch = None
        # a slave tick's module part: step to t, sensors in, τ out (one C call where it can)
        self._modules_tick = self._batch or (self._direct_tick if self._direct else self._ports_tick)
        self._cycle_c = None
        same_fmi = self._batch and self.master.fmi3 == self._direct[0][0].fmi3
        instant = sc.network.ideal and sc.network.coupling == "messages"
        every = all(p.A[2] and p.B[2] and p.C[2] and p.D[2] and (log is None or p.diag[2]) for p in self.ports)
        if same_fmi and instant and every:
            p0 = self.ports[0]
            self._cycle_c = BatchCycle(self.master, [f for f, _, _ in self._direct],
                                       {**vr_all, "cycle": self.port_m_cycle}, p0.A[1],
                                       p0.diag[1] if log is not None else None, p0.B[1], p0.C[1], p0.D[1],
                                       p0.tau[1], Path(fmu_dir) if fmu_dir else DEFAULT_OUT)
        self.events: list = []
        self._counter = 0
        self.cycle: Cycle | None = None
        # running statistics: memory stays flat however long the run
        self.periods_done, self.max_error, self.sq_error, self.peak = 0, np.zeros(n), np.zeros(n), np.zeros(n)
        joints = [m.joint for m in robot.modules]
        self.q_lo = np.array([j.position_limits[0] for j in joints])
        self.q_hi = np.array([j.position_limits[1] for j in joints])
        self.qdot_max = np.array([j.velocity_limit for j in joints])
        # the same bounds on (q, q̇, e) stacked: one comparison pair per period while they hold
        e_max = np.full(n, sc.divergence.max_error)
        self._lo = np.concatenate([self.q_lo, -self.qdot_max, -e_max])
        self._hi = np.concatenate([self.q_hi, self.qdot_max, e_max])
        self.recorder = Recorder(log, self) if log is not None else None

    # -- event queue -----------------------------------------------------------------------------
    def _push(self, t: float, prio: int, fn, *args) -> None:
        self._counter += 1
        heapq.heappush(self.events, (t, prio, self._counter, fn, args))

    def _advance_module(self, k: int, t: float) -> None:
        h = t - self.module_time[k]
        if h > 1e-13:
            self.ports[k].step(self.module_time[k], h)
            self.module_time[k] = t

    def _desired_at(self, p: int):
        """q_d, q̇_d, q̈_d at period p's start, sampled a block of periods at a time (the same numbers)."""
        i = p % DESIRED_BLOCK
        if i == 0 or self._desired_rows is None:
            starts = (p - i + np.arange(DESIRED_BLOCK)) * self.T
            self._desired_rows = self.desired(starts[:, None])
        qd, qd_dot, qd_ddot = self._desired_rows
        return qd[i], qd_dot[i], qd_ddot[i]

    # -- handlers --------------------------------------------------------------------------------
    def _tick(self, t: float, period_start: bool, p: int) -> None:
        plant = self.plant
        plant.advance(t)
        self.sensors[:, 0], self.sensors[:, 1] = plant.read()
        self._modules_tick(t)
        plant.set_torque(self.tau)
        if period_start:
            self._start_cycle(p, t)

    def _direct_tick(self, t: float) -> None:
        """The modules' part of a tick on the fast path without a C compiler: the raw C calls."""
        times = self.module_time
        for k, (fmu, sens, tau) in enumerate(self._direct):
            if t - times[k] > 1e-13:
                fmu.step(times[k], t - times[k])
                times[k] = t
            fmu.write(sens, self.sensors[k])
            self.tau[k] = fmu.read(tau)[0]

    def _ports_tick(self, t: float) -> None:
        for k, node in enumerate(self.ports):
            self._advance_module(k, t)
            node.put(node.sensors, self.sensors[k])
            self.tau[k] = node.take(node.tau, 1)[0]

    def _jacobi_tick(self, t: float, period_start: bool, p: int) -> None:
        """One macro step of a fixed-step Jacobi master (libcosim's, fmpy's): the outputs every FMU
        holds after its last step are the values every connection carries into this one, and the
        plant, a unit like the others, is driven by the torques of the last step too."""
        self.plant.advance(t)
        self.sensors[:, 0], self.sensors[:, 1] = self.plant.read()
        n, m = self.n, self.calls_m
        A = [node.take(node.A, 2, default=self.sensors[k]) for k, node in enumerate(self.ports)]
        C = [node.take(node.C, ports.words("C")) for node in self.ports]
        B = m.get(self.port_m_B_all).reshape(n, -1)
        D = m.get(self.port_m_D_all)
        self.tau[:] = [node.take(node.tau, 1)[0] for node in self.ports]
        self.plant.set_torque(self.tau)
        if period_start:
            self.cycle = Cycle(p, t, t + self.T, pending=0, desired=self._desired_at(p))
            self._record_period(t, self.sensors.copy(), self.cycle.desired)
            qd, qd_dot, qd_ddot = self.cycle.desired
            m.set(self.port_m_cycle, [p + 1, t, *qd, *qd_dot, *qd_ddot])  # the trajectory, sampled like a sensor
        for k, node in enumerate(self.ports):
            m.set(self.port_m["A"][k], A[k])
            m.set(self.port_m["C"][k], C[k])
            node.put(node.sensors, self.sensors[k])
            node.put(node.B, B[k])
            node.put(node.D, D[k:k + 1])
        m.step(t, self.h)
        for node in self.ports:
            node.step(t, self.h)
        self.module_time[:] = t + self.h

    def _start_cycle(self, p: int, t0: float) -> None:
        if self._cycle_c is not None:
            self._ideal_cycle(p, t0, self._desired_at(p))
            return
        deadline = t0 + self.sc.network.deadline * self.T
        self.cycle = Cycle(p, t0, deadline, pending=self.n, desired=self._desired_at(p))
        # a controller without A outputs sends what its encoder read at the period start
        A = [p.take(p.A, 2, default=self.sensors[k]) for k, p in enumerate(self.ports)]
        self.cycle.A_values = A
        self._record_period(t0, A, self.cycle.desired)
        for msg in self.net.uplink("A", p, [t0] * self.n, deadline):
            msg.values = A[msg.k]
            self._push(min(msg.t_arrival, deadline), PRIO_A, self._on_A, msg)

    def _ideal_cycle(self, p: int, t0: float, desired) -> None:
        """The whole A–D exchange of an ideal network at t0 in one C call: the same FMI calls, in the
        same order per FMU, as the event handlers make at that instant (A and the diagnostics first)."""
        n, cc = self.n, self._cycle_c
        cc(p, t0, *desired)
        rec = self.recorder
        self._record_period(t0, cc.A, desired, cc.diag if rec else None)  # the torques before D
        for kind in KINDS:
            self.net.counts[kind][DELIVERED] += n
        if rec:
            rec.ideal_exchange(p)
            if rec.power_due(t0):  # at step 6, with the torques before D, as the events do
                self._record_power(t0, Cycle(p, t0, t0, 0, C_ready=[t0] * n, C_values=list(cc.C.copy()),
                                             A_values=list(cc.A.copy()), desired=desired))
        self.tau[:] = cc.tau
        self.plant.set_torque(self.tau)

    def _skip(self, kinds: str, t: float) -> bool:
        """Under 'skip', a cycle with a lost or late message does not go on: its remaining messages
        (kinds) are not sent."""
        c = self.cycle
        if self.sc.network.policy == "skip" and not c.complete:
            for kind in kinds:
                for k in range(self.n):
                    self._note(self.net.not_sent(kind, k, c.period, t))
            return True
        return False

    def _on_A(self, t: float, msg: Message) -> None:
        c = self._receive(msg)
        if msg.fate == DELIVERED:
            self.calls_m.set(self.port_m["A"][msg.k], msg.values)
        c.pending -= 1
        if c.pending or self._skip("BCD", t):
            return
        qd, qd_dot, qd_ddot = c.desired
        self.calls_m.set(self.port_m_cycle, [c.period + 1, c.t0, *qd, *qd_dot, *qd_ddot])  # step 2
        B = self.calls_m.get(self.port_m_B_all).reshape(self.n, -1)
        c.pending = self.n
        c.C_ready, c.C_values = [None] * self.n, [None] * self.n
        for out in self.net.downlink("B", c.period, t + self.net.compute_master(), c.deadline):
            out.values = B[out.k]
            self._push(min(out.t_arrival, c.deadline), PRIO_B, self._on_B, out)

    def _on_B(self, t: float, msg: Message) -> None:
        c = self._receive(msg)
        k, p = msg.k, self.ports[msg.k]
        if msg.fate == DELIVERED or self.sc.network.policy == "hold":
            self._advance_module(k, t)
            if msg.fate == DELIVERED:
                p.put(p.B, msg.values)  # step 4 runs on the new B
            c.C_ready[k], c.C_values[k] = t + self.net.compute_slave(), p.take(p.C, ports.words("C"))
        c.pending -= 1
        if c.pending:
            return
        c.pending = self.n
        for out in self.net.uplink("C", c.period, c.C_ready, c.deadline):
            out.values = c.C_values[out.k]
            self._push(min(out.t_arrival, c.deadline), PRIO_C, self._on_C, out)

    def _on_C(self, t: float, msg: Message) -> None:
        c = self._receive(msg)
        if msg.fate == DELIVERED:
            self.calls_m.set(self.port_m["C"][msg.k], msg.values)
        c.pending -= 1
        if c.pending or self._skip("D", t):
            return
        D = self.calls_m.get(self.port_m_D_all)  # step 6 from the tip
        if self.recorder and self.recorder.power_due(c.t0):
            self._record_power(t, c)
        for out in self.net.downlink("D", c.period, t + self.net.compute_master(), c.deadline):
            out.values = D[out.k:out.k + 1]
            self._push(min(out.t_arrival, c.deadline), PRIO_D, self._on_D, out)

    def _on_D(self, t: float, msg: Message) -> None:
        self._receive(msg)
        if msg.fate != DELIVERED:
            return  # the slave holds its τ_ak
        k = msg.k
        self.plant.advance(t)
        self._advance_module(k, t)
        p = self.ports[k]
        p.put(p.D, msg.values)
        self.tau[k] = p.take(p.tau, 1)[0]
        self.plant.set_torque(self.tau)

    def _receive(self, msg: Message) -> Cycle:
        if msg.fate != DELIVERED:
            self.cycle.complete = False
        self._note(msg)
        return self.cycle

    def _note(self, msg: Message) -> None:
        if self.recorder:
            self.recorder.message(msg)

    def _record_period(self, t0: float, A, desired, diag=None) -> None:
        """The period's statistics, its log row (A as sent; diag: the modules' diagnostics, read
        here where not given) and the divergence check."""
        q, qdot, _, _ = self.plant.state()
        qd, qd_dot, _ = desired
        e = qd - q
        self.periods_done += 1
        np.maximum(self.max_error, np.abs(e), out=self.max_error)
        self.sq_error += e * e
        np.maximum(self.peak, np.abs(self.tau), out=self.peak)
        if self.recorder:
            if diag is None:
                diag = np.array([p.take(p.diag, len(ports.DIAGNOSTICS), default=np.nan) for p in self.ports])
            self.recorder.period(t0, q, qdot, qd, qd_dot, np.array(A), self.tau, diag, self.plant)
        self._check_divergence(t0, q, qdot, e)

    def _record_power(self, t: float, c: Cycle) -> None:
        """The virtual power flows (41), (42) at step 6: the required velocities and forces of this
        cycle (from its A and C) against the plant's true velocities and interface forces now."""
        q, qdot, theta, theta_dot = self.plant.state()
        qddot = self.plant.accelerations(q, qdot, self.tau, theta, theta_dot)[: self.n]
        qd, qd_dot, _ = c.desired
        A = np.array(c.A_values)
        C = np.array([v if v is not None else np.zeros(ports.words("C")) for v in c.C_values])
        self.recorder.power_flows(t, A[:, 0], qd, qd_dot, C[:, :6], C[:, 6:], q, qdot, qddot)

    def _check_divergence(self, t: float, q, qdot, e) -> None:
        """Stop at the first declared bound a joint crosses, naming it (the log keeps the way there)."""
        x = np.concatenate((q, qdot, e))
        if ((self._lo <= x) & (x <= self._hi)).all():
            return  # every bound holds (a NaN fails every comparison)
        checks = [(~np.isfinite(q) | ~np.isfinite(qdot), "has a non-finite state"),
                  ((q < self.q_lo) | (q > self.q_hi), "left its position limits"),
                  (np.abs(qdot) > self.qdot_max, "exceeded its velocity limit"),
                  (np.abs(e) > self.sc.divergence.max_error, "exceeded divergence.max_error")]
        for bad, what in checks:
            if np.any(bad):
                k = int(np.argmax(bad))
                raise RunFailed(f"diverged: joint {k + 1} {what} at t = {t:.6g} s "
                                f"(q = {q[k]:.6g} rad, q̇ = {qdot[k]:.6g} rad/s, error = {e[k]:.6g} rad)")

    # -- the run ---------------------------------------------------------------------------------
    def run(self, progress=None) -> Summary:
        periods = int(round(self.sc.duration / self.T))
        start = wallclock.perf_counter()
        stopped, next_report = None, start
        try:
            events = self.events
            tick = self._jacobi_tick if self.sc.network.coupling == "jacobi" else self._tick
            per_tick = self.recorder if self.recorder and self.recorder.tick_topic else None
            for p in range(periods):
                t0 = p * self.T
                for j in range(self.ticks):
                    t = t0 + j * self.h
                    while events and events[0][0] < t:  # at equal times the tick goes first
                        te, _, _, fn, args = heapq.heappop(events)
                        fn(te, *args)
                    tick(t, j == 0, p)
                    if per_tick:
                        per_tick.tick(t, self.sensors, self.tau)
                end = t0 + self.T
                # this period's messages; one arriving exactly at its deadline t0 + T counts too
                while events and events[0][0] <= end + 1e-12:
                    te, _, _, fn, args = heapq.heappop(events)
                    fn(te, *args)
                if self.recorder:
                    self.recorder.flush(end)
                if progress and (now := wallclock.perf_counter()) >= next_report:
                    progress(end, now - start)  # a few times a second: a progress bar costs ~100 µs a call
                    next_report = now + PROGRESS_INTERVAL
                if self.stop is not None and self.stop.requested:
                    raise KeyboardInterrupt
            self.plant.advance(periods * self.T)
            if progress:
                progress(periods * self.T, wallclock.perf_counter() - start)
        except KeyboardInterrupt:
            stopped = "interrupted"
            raise
        finally:
            wall = wallclock.perf_counter() - start
            self.summary = self._summary(wall, stopped)
        return self.summary

    def _summary(self, wall: float, stopped) -> Summary:
        msgs = {kind: {FATES[f]: int(c) for f, c in enumerate(self.net.counts[kind])} for kind in KINDS}
        rms = np.sqrt(self.sq_error / max(self.periods_done, 1))
        return Summary(self.periods_done * self.T, wall, self.max_error.copy(), rms, self.peak.copy(), msgs, stopped)

    def close(self) -> None:
        for fmu in [self.master, *self.modules]:
            if fmu is not None:
                fmu.close()
