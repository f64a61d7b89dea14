"""The network between master and slaves: when each message arrives, and whether it is lost.

Every random draw comes from the one generator seeded by the scenario, in a fixed order, so the
same scenario and seed give the same run.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orchestrator.cosim.timeline import SAME_INSTANT
from orchestrator.fmi import ports
from orchestrator.scenario.model import Bus, Fixed, Network, Normal, Uniform

DELIVERED, LATE, LOST, NOT_SENT = 0, 1, 2, 3
FATES = {DELIVERED: "delivered", LATE: "late", LOST: "lost", NOT_SENT: "not sent"}
KINDS = "ABCD"
RECORD = ("kind", "module", "t_send", "t_arrival", "fate", "bits")  # a message as the log keeps it


def draw(delay, rng: np.random.Generator) -> float:
    if isinstance(delay, Fixed):
        return delay.value
    if isinstance(delay, Uniform):
        return float(rng.uniform(delay.low, delay.high))
    if isinstance(delay, Normal):
        return max(0.0, float(rng.normal(delay.mean, delay.std)))
    raise TypeError(delay)


@dataclass
class Message:
    kind: str  # A, B, C or D
    k: int  # module, 0-based
    period: int
    t_send: float
    t_arrival: float
    fate: int
    bits: int
    values: np.ndarray | None = None

    def record(self) -> tuple:
        """The message's fields of RECORD (kind 0–3 for A–D, module 1…n)."""
        return KINDS.index(self.kind), self.k + 1, self.t_send, self.t_arrival, self.fate, self.bits


class NetworkModel:
    """Arrival times for uplink messages (A, C: one frame per module) and downlink broadcasts (B, D)."""

    def __init__(self, net: Network, n: int, rng: np.random.Generator, give: bool = False):
        self.net, self.n, self.rng, self.give = net, n, rng, give  # give: A carries the drive damping's
        self.bus = net.latency if isinstance(net.latency, Bus) else None
        self.bus_free = 0.0
        self.table = np.zeros((len(KINDS), len(FATES)), dtype=np.int64)  # messages by kind and fate
        self.counts = dict(zip(KINDS, self.table))  # kind → its row (a view)
        # a cycle of an ideal network: every message delivered at the period start, in the order the
        # events would bring them (A, B, C, D; module by module); its times the last instant_cycle's
        m = 4 * n
        bits = np.array([self.bits(kind, 1) for kind in KINDS], dtype=float)
        self.instant = np.stack([np.repeat(np.arange(4.0), n), np.tile(np.arange(1.0, n + 1), 4), np.zeros(m),
                                  np.zeros(m), np.full(m, float(DELIVERED)), np.repeat(bits, n)])

    def bits(self, kind: str, modules: int) -> int:
        word = self.bus.word_bits if self.bus else 64
        header = self.bus.header_bits if self.bus else 0
        return header + modules * ports.words(kind, self.give) * word

    def _lost(self) -> bool:
        return self.net.loss > 0 and self.rng.random() < self.net.loss

    def uplink(self, kind: str, period: int, ready: list, deadline: float) -> list[Message]:
        """A or C: module k sends at ready[k] (None: it sends nothing); on a bus the master polls the
        modules in turn."""
        out = []
        for k in range(self.n):
            if ready[k] is None:
                out.append(self.not_sent(kind, k, period, deadline))
                continue
            bits = self.bits(kind, 1)
            if self.bus:
                start = max(ready[k], self.bus_free)
                arrival = start + bits / self.bus.bit_rate + (k + 1) * self.bus.hop_delay + draw(self.bus.jitter, self.rng)
                self.bus_free = arrival  # the next module is polled once this reply is in
            else:
                start, arrival = ready[k], ready[k] + draw(self.net.latency, self.rng)
            out.append(self._message(kind, k, period, start, arrival, bits, deadline))
        return out

    def downlink(self, kind: str, period: int, ready: float, deadline: float) -> list[Message]:
        """B or D: one broadcast frame with every module's part; far modules receive it later."""
        if self.bus:
            bits = self.bits(kind, self.n)
            start = max(ready, self.bus_free)
            end = start + bits / self.bus.bit_rate + draw(self.bus.jitter, self.rng)
            self.bus_free = end
            arrivals = [end + (k + 1) * self.bus.hop_delay for k in range(self.n)]
        else:
            bits, start = self.bits(kind, 1), ready
            arrivals = [ready + draw(self.net.latency, self.rng) for _ in range(self.n)]
        return [self._message(kind, k, period, start, arrivals[k], bits, deadline) for k in range(self.n)]

    def _message(self, kind, k, period, start, arrival, bits, deadline) -> Message:
        fate = LOST if self._lost() else (LATE if arrival > deadline + SAME_INSTANT else DELIVERED)
        self.counts[kind][fate] += 1
        return Message(kind, k, period, start, arrival, fate, bits)

    def not_sent(self, kind: str, k: int, period: int, t: float) -> Message:
        self.counts[kind][NOT_SENT] += 1
        return Message(kind, k, period, t, t, NOT_SENT, 0)

    def instant_cycle(self, t0: float) -> np.ndarray:
        """The 4n messages of a period on an ideal network, all delivered at t0 and counted, as the
        columns of a RECORD block (6 × 4n, valid until the next call): the log takes them like
        messages that travelled."""
        self.instant_cycles(1)
        self.instant[2:4] = t0
        return self.instant

    def instant_cycles(self, count: int) -> None:
        """count periods' messages of an ideal network counted (their records: instant_cycle's, at each t0)."""
        self.table[:, DELIVERED] += count * self.n

    def compute_master(self) -> float:
        return draw(self.net.compute_master, self.rng)

    def compute_slave(self) -> float:
        return draw(self.net.compute_slave, self.rng)
