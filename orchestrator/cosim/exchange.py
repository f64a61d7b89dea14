"""How the four communications of a period travel: one implementation per coupling, chosen once
when the run is built (choose()).

- Messages: the event-driven timeline (spec §4). At t0 every slave samples its sensors and sends
  A; the master runs step 2 when the last A is in and broadcasts B; each slave runs step 4 on its B
  and answers C; the master runs step 6 when the last C is in and broadcasts D; at D's arrival the
  slave's torque τ_k = τ*_k + τ_ak changes and is held. Messages have latencies and may be lost;
  one that arrives after the deadline is late; a lost or late message is handled by the scenario's
  policy (hold the last value, or skip the rest of the cycle). Where the FMUs' calls can be made
  from C, whole periods of it run in C (native/network.c, periods()): the same run, bit for bit.
- InstantCycle: an ideal network, where all of it happens at t0, as one C call; its messages go
  to the log through the network model like the others.
- Jacobi: a fixed-step FMI master's coupling (libcosim's, fmpy's): every connection carries, into
  each tick, what its source held after the last one.

Each drives the slave ticks of its period (tick()); between ticks the timeline runs the events.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from orchestrator.cosim.native import DIVERGED
from orchestrator.cosim.network import DELIVERED, Message
from orchestrator.cosim.recording import PeriodRow
from orchestrator.cosim.timeline import PRIO_A, PRIO_B, PRIO_C, PRIO_D
from orchestrator.fmi import ports


@dataclass
class Cycle:
    """What the network has done so far in one period."""

    period: int
    t0: float
    deadline: float
    pending: int
    desired: tuple  # q_d, q̇_d, q̈_d at t0
    complete: bool = True  # no message of this cycle lost or late so far
    A_values: list = field(default_factory=list)
    C_ready: list = field(default_factory=list)
    C_values: list = field(default_factory=list)


class Exchange:
    """The sampled-data tick shared by the event-driven exchanges: the plant advanced to t, the
    sensors read, every module controller stepped and its τ applied; at a period start the cycle."""

    def __init__(self, sim):
        self.sim = sim
        self.plant, self.nodes, self.net, self.n = sim.plant, sim.nodes, sim.net, sim.n
        self.recorder = sim.recorder
        self._sensors, self._tau, self._modules_tick = sim.nodes.sensors, sim.nodes.tau, sim.nodes.tick

    def tick(self, t: float, p: int, j: int) -> None:
        plant, sensors = self.plant, self._sensors
        plant.advance(t)
        sensors[:, 0], sensors[:, 1], sensors[:, 2] = plant.read()
        self._modules_tick(t)
        plant.set_torque(self._tau)
        if j == 0:
            self.start(p, t)

    def start(self, p: int, t0: float) -> None:
        raise NotImplementedError

    def periods(self, first: int, count: int) -> int:
        """Periods from first, up to count of them, whole in one C call (native.PeriodBlock), where no
        record due in them needs Python (Recorder.due): what tick() and start() and the events do for
        each, the plant's snapshot kept where /plant or /tf is due. Returns those done (fewer on a stop
        request); a crossed bound or a failed FMU call raises, the periods before it logged."""
        sim = self.sim
        tl, rec, monitor, block = sim.timeline, self.recorder, sim.monitor, sim.periods
        outcome = None
        periods = range(first, first + count)
        due = rec.snapshots_due([tl.time(p, 0) for p in periods]) if rec else np.zeros((count, 2))
        try:
            outcome = block(first, [tl.desired_at(p) for p in periods], due)
        finally:  # what was done, also where Exudyn raised
            recorded, cycled = block.done
            monitor.periods += recorded
            self.counted(cycled)
            if rec:
                rec.periods(first, block.rows[:recorded], cycled, block.snapshots[:recorded], block.messages)
        if outcome == DIVERGED:
            row, at = block.rows[recorded - 1], PeriodRow(self.n).at
            q, qd = row[at["q"]], row[at["qd"]]
            monitor.check(tl.time(first + recorded - 1, 0), q, row[at["qdot"]], qd - q)
            raise AssertionError("the C block and the monitor disagree on a bound")  # check() raised
        block.failed(outcome)
        return cycled

    def counted(self, cycled: int) -> None:
        """The messages of cycled periods a block in C completed into the network's table (a network's
        block counts its own)."""

    def _delivered(self, t: float, k: int, kind: str, values) -> None:
        if self.recorder:
            self.recorder.delivered(t, k, kind, values)

    def power(self, t: float, q_A, desired, C) -> None:
        """The virtual power flows (41), (42) at step 6: the required velocities and forces of this
        cycle (from its A and C) against the plant's true velocities and interface forces now."""
        q, qdot, _, _ = self.plant.state()
        qd, qd_dot, _ = desired
        self.recorder.power_flows(t, q_A, qd, qd_dot, C[:, :6], C[:, 6:], q, qdot, self.plant.link_accelerations())


class Messages(Exchange):
    def __init__(self, sim):
        super().__init__(sim)
        self.timeline, self.network = sim.timeline, sim.sc.network
        self.cycle: Cycle | None = None

    def start(self, p: int, t0: float) -> None:
        deadline = t0 + self.network.deadline * self.sim.T
        c = self.cycle = Cycle(p, t0, deadline, pending=self.n, desired=self.timeline.desired_at(p))
        c.A_values = [self.nodes.A(k) for k in range(self.n)]
        self.sim.record_period(t0, c.A_values, c.desired)
        self._send(self.net.uplink("A", p, [t0] * self.n, deadline), c.A_values, PRIO_A, self._on_A)

    def _send(self, messages: list[Message], values, prio: int, handler) -> None:
        """Each message carries its module's values and is handled at its arrival, or at the deadline."""
        deadline = self.cycle.deadline
        for msg in messages:
            msg.values = values[msg.k]
            self.timeline.push(min(msg.t_arrival, deadline), prio, handler, msg)

    def _skip(self, kinds: str, t: float) -> bool:
        """Under 'skip', a cycle with a lost or late message does not go on: its remaining messages
        (kinds) are not sent."""
        c = self.cycle
        if self.network.policy == "skip" and not c.complete:
            for kind in kinds:
                for k in range(self.n):
                    self._note(self.net.not_sent(kind, k, c.period, t))
            return True
        return False

    def _at_master(self, msg: Message, inputs: list, rest: str, t: float) -> Cycle | None:
        """An A or C at the master: into its inputs where delivered; the cycle, once the last one is in
        and the cycle goes on (not skipped: the rest of it, kinds rest, is sent)."""
        c = self._receive(msg)
        if msg.fate == DELIVERED:
            self.nodes.master.write(inputs[msg.k], msg.values)
        c.pending -= 1
        return None if c.pending or self._skip(rest, t) else c

    def _on_A(self, t: float, msg: Message) -> None:
        nodes = self.nodes
        if (c := self._at_master(msg, nodes.master_A, "BCD", t)) is None:
            return
        nodes.set_cycle(c.period, c.t0, c.desired)  # step 2
        B = nodes.master.read(nodes.master_B).reshape(self.n, -1)
        c.pending = self.n
        c.C_ready, c.C_values = [None] * self.n, [None] * self.n
        self._send(self.net.downlink("B", c.period, t + self.net.compute_master(), c.deadline), B, PRIO_B, self._on_B)

    def _on_B(self, t: float, msg: Message) -> None:
        c = self._receive(msg)
        k, node = msg.k, self.nodes.ports[msg.k]
        if msg.fate == DELIVERED or self.network.policy == "hold":
            self.nodes.advance(k, t)
            if msg.fate == DELIVERED:
                node.put(node.B, msg.values)  # step 4 runs on the new B
            self._delivered(t, k, "B", msg.values if msg.fate == DELIVERED else ())  # held: stepped all the same
            c.C_ready[k], c.C_values[k] = t + self.net.compute_slave(), node.take(node.C, ports.words("C"))
        c.pending -= 1
        if c.pending:
            return
        c.pending = self.n
        self._send(self.net.uplink("C", c.period, c.C_ready, c.deadline), c.C_values, PRIO_C, self._on_C)

    def _on_C(self, t: float, msg: Message) -> None:
        nodes = self.nodes
        if (c := self._at_master(msg, nodes.master_C, "D", t)) is None:
            return
        D = nodes.master.read(nodes.master_D)  # step 6 from the tip
        if self.recorder and self.recorder.power_due(c.t0):
            C = np.array([v if v is not None else np.zeros(ports.words("C")) for v in c.C_values])
            self.power(t, np.array(c.A_values)[:, 0], c.desired, C)
        self._send(self.net.downlink("D", c.period, t + self.net.compute_master(), c.deadline), D[:, None],
                   PRIO_D, self._on_D)

    def _on_D(self, t: float, msg: Message) -> None:
        self._receive(msg)
        if msg.fate != DELIVERED:
            return  # the slave holds its τ_ak
        k, nodes = msg.k, self.nodes
        self.plant.advance(t)
        nodes.advance(k, t)
        node = nodes.ports[k]
        node.put(node.D, msg.values)
        self._delivered(t, k, "D", msg.values)
        nodes.tau[k] = node.torque()
        self.plant.set_torque(nodes.tau)

    def _receive(self, msg: Message) -> Cycle:
        if msg.fate != DELIVERED:
            self.cycle.complete = False
        self._note(msg)
        return self.cycle

    def _note(self, msg: Message) -> None:
        if self.recorder:
            self.recorder.message(msg)


class InstantCycle(Exchange):
    """The whole A–D exchange of an ideal network at t0 in one C call: the same FMI calls, in the
    same order per FMU, as the event handlers make at that instant (A and the diagnostics first)."""

    def __init__(self, sim, cycle):
        super().__init__(sim)
        self.cycle, self.timeline = cycle, sim.timeline

    def counted(self, cycled: int) -> None:
        self.net.instant_cycles(cycled)

    def start(self, p: int, t0: float) -> None:
        cc, desired = self.cycle, self.timeline.desired_at(p)
        cc(p, t0, *desired)
        rec = self.recorder
        self.sim.record_period(t0, cc.A, desired, cc.diag if rec else None)  # the torques before D
        block = self.net.instant_cycle(t0)
        if rec:
            rec.messages(p, block)
            if rec.power_due(t0):  # at step 6, with the torques before D, as the events do
                self.power(t0, cc.A[:, 0].copy(), desired, cc.C.copy())
        if rec and rec.delivery_topic is not None:  # what the cycle gave each module: the master's B and D
            B = self.nodes.master.read(self.nodes.master_B).reshape(self.n, -1)
            for kind, values in (("B", B), ("D", cc.D[:, None])):
                for k in range(self.n):
                    rec.delivered(t0, k, kind, values[k])
        self.nodes.tau[:] = cc.tau
        self.plant.set_torque(self.nodes.tau)


class Jacobi(Exchange):
    """One macro step of a fixed-step Jacobi master: the outputs every FMU holds after its last step
    are the values every connection carries into this one, and the plant, a unit like the others,
    is driven by the torques of the last step too. No messages: /network and /power stay empty."""

    def __init__(self, sim):
        super().__init__(sim)
        self.timeline, self.h = sim.timeline, sim.timeline.h

    def tick(self, t: float, p: int, j: int) -> None:
        plant, nodes, n = self.plant, self.nodes, self.n
        m, sensors = nodes.master, nodes.sensors
        nodes.activity.t = t
        plant.advance(t)
        sensors[:, 0], sensors[:, 1], sensors[:, 2] = plant.read()
        A = [nodes.A(k) for k in range(n)]
        C = [node.take(node.C, ports.words("C")) for node in nodes.ports]
        B = m.read(nodes.master_B).reshape(n, -1)
        D = m.read(nodes.master_D)
        nodes.tau[:] = [node.torque() for node in nodes.ports]
        plant.set_torque(nodes.tau)
        if j == 0:
            desired = self.timeline.desired_at(p)
            self.sim.record_period(t, sensors[:, :2].copy(), desired)
            nodes.set_cycle(p, t, desired)  # the trajectory, sampled like a sensor
        for k, node in enumerate(nodes.ports):
            m.write(nodes.master_A[k], A[k])
            m.write(nodes.master_C[k], C[k])
            node.put(node.sensors, sensors[k])
            node.put(node.B, B[k])
            node.put(node.D, D[k:k + 1])
        m.step(t, self.h)
        for fmu in nodes.modules:
            fmu.step(t, self.h)
        nodes.times[:] = t + self.h


def choose(sim, compiled: bool) -> Exchange:
    """The exchange of the scenario's coupling; on an ideal network the compiled cycle where it can
    be had (compiled helpers allowed, every port present), else the event handlers."""
    net = sim.sc.network
    if net.coupling == "jacobi":
        return Jacobi(sim)
    if net.ideal and compiled:
        cycle = sim.nodes.compiled_cycle(diagnostics=sim.recorder is not None)
        if cycle is not None:
            return InstantCycle(sim, cycle)
    return Messages(sim)
