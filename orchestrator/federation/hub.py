"""The network federate: the run's timeline, network model, monitor and log (the CoSimulation of an
in-process run), its units reached through proxies whose calls travel to their nodes.

A proxy queues what needs no answer (a step, a written input) and sends it with the next call that
does (a read), as one batch (its calls carry their simulated times); the slave tick asks all modules
at once. What a read returned is kept until that FMU is written or stepped again, so a period's A
and diagnostics come with its first tick's torques. Every FMU sees the calls, values and step sizes of
the in-process run, in the same order; the network model draws in the same order from the same
generator: the same run.
"""
from __future__ import annotations

import os
import socket
import time as wallclock
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from orchestrator.cosim.nodes import ControllerNetwork, instances
from orchestrator.federation.helics_core import MESSAGE_LIMIT, NETWORK, Federate
from orchestrator.federation.node import PLANT, digest, federate_name, index, node_names, scenario_digest
from orchestrator.federation.wire import pack, unpack
from orchestrator.fmi.fmu import FMUError
from orchestrator.fmi.fmu_cache import fmu_paths
from orchestrator.fmi.portmap import fmi_version
from orchestrator.process import activity as act
from plant_exudyn.plant import OutputsModel, Snapshot
from plant_exudyn.variants import VARIANTS


def _batches(calls: list, limit: int = MESSAGE_LIMIT) -> list[bytes]:
    """calls packed into messages of at most limit bytes, in order (halved until each fits)."""
    data = pack(calls)
    if len(data) <= limit:
        return [data]
    if len(calls) == 1:
        raise ValueError(f"a call to a node ({calls[0][0]}) takes {len(data)} bytes, more than a HELICS message "
                         f"carries here ({limit})")
    half = len(calls) // 2
    return _batches(calls[:half], limit) + _batches(calls[half:], limit)


@dataclass
class Plan:
    """Where the federation meets and who is in it: what the network federate is told (it pickles)."""

    address: str
    nodes: list[str]
    broker_pid: int | None = None  # a broker this run started


class Link:
    """The hub's side of one node: the calls queued for its next batch and what the batch returned."""

    def __init__(self, hub: "Hub", node: str, at: int):
        self.hub, self.node, self.to, self.at = hub, node, federate_name(node), at
        self.queue, self.results, self.code = [], [], 0
        self.after = []  # (call's place, callback) for reads made ahead

    def call(self, name: str, *args, function: int = act.GET) -> int:
        """name(*args) queued; function: the FMI function it stands for, named while the node is
        awaited (a batch's step, where it has one: what can take long)."""
        if not self.queue or self.code != act.call_code(self.at, act.DO_STEP):
            self.code = act.call_code(self.at, function)
        self.queue.append([name, list(args)])
        return len(self.queue) - 1

    def ask(self, name: str, *args, function: int = act.GET):
        i = self.call(name, *args, function=function)
        self.hub.exchange([self])
        return self.results[i]


class Hub:
    """Joins the federation as the network federate and waits for every node's hello; exchange()
    sends batches and waits for their answers."""

    def __init__(self, plan: Plan, sc, robot, activity, fmu_dir=None):
        self.plan, self.activity, self.n = plan, activity, robot.n
        self.exchanges = self.batches = self.bytes = 0
        self.waited = 0.0  # wall s in HELICS time requests, waiting for answers
        self.fed = Federate(NETWORK, plan.address, [federate_name(node) for node in plan.nodes])
        self.links = {node: Link(self, node, index(node, self.n)) for node in plan.nodes}
        self.fed.start(self._joining, JOIN)
        self.about = {}
        while len(self.about) < len(plan.nodes):
            arrived = self._wait()
            for src, data in arrived:
                self.about[self._node(src)] = unpack(data)
        files = instances(sc, self.n, fmu_paths(sc, self.n, fmu_dir))
        self._check(sc, robot, {node: path for node, (_, path) in zip(node_names(self.n), files)})

    def _joining(self) -> None:
        """While the nodes start and join: the run is alive (its activity's time moves, below 0 until
        the run's first tick), JOIN bounds it."""
        self.activity.t = -wallclock.monotonic()

    def _node(self, src: str) -> str:
        name = src.split("/")[-1]
        for node, link in self.links.items():
            if link.to == name:
                return node
        raise FMUError(f"a federate {src!r} that is no node of this run joined the broker at {self.plan.address}")

    def _check(self, sc, robot, files: dict[str, Path]) -> None:
        """Every node runs this scenario and the FMU files the network federate has."""
        mine = scenario_digest(sc, robot)
        for node, about in self.about.items():
            where = f"node '{node}' (pid {about['pid']} on {about['host']})"
            if about["scenario"] != mine:
                raise ValueError(f"{where} runs another scenario than this one (its data differ: the same YAML, "
                                 "robot file, --set and FMUs are needed on every machine)")
            path = files.get(node)
            if path is not None and about["sha256"] != digest(path.read_bytes()):
                raise ValueError(f"{where} has another {about['file']} than this machine's {path}")

    def _wait(self) -> list:
        start = wallclock.perf_counter()
        arrived = self.fed.wait()
        self.waited += wallclock.perf_counter() - start
        return arrived

    def exchange(self, links: list[Link]) -> None:
        """Each link's queued calls as batches (one, where it fits in a HELICS message), each read in
        the federation's next step; back when every node has answered them all."""
        parts = {link.to: (link, _batches(link.queue)) for link in links if link.queue}
        results = {to: [] for to in parts}
        errors = []
        self.exchanges += 1
        while parts:
            waiting = {}
            for to, (link, batches) in parts.items():
                data = batches.pop(0)
                self.fed.send(to, data)
                self.bytes += len(data)
                waiting[to] = link
            self.batches += len(waiting)
            a = self.activity
            while waiting:
                a.call = next(iter(waiting.values())).code
                arrived = self._wait()
                a.call = 0
                for src, data in arrived:
                    to = src.split("/")[-1]
                    if waiting.pop(to, None) is None:
                        continue
                    reply = unpack(data)
                    if "error" in reply:
                        errors.append({"fmu": FMUError, "value": ValueError}.get(reply["kind"], RuntimeError)(
                            reply["error"]))
                        parts[to][1].clear()  # the rest of a failed batch is not sent
                    else:
                        results[to] += reply["results"]
            parts = {to: part for to, part in parts.items() if part[1]}
        for link in links:  # every answer in before one raises
            if link.to in results:
                link.queue, after, link.after = [], link.after, []
                link.results = results[link.to]
                if not errors:
                    for i, callback in after:
                        callback(link.results[i])
        if errors:
            raise errors[0]

    # -- what the CoSimulation builds its units with ---------------------------------------------
    def plant(self, robot, settings) -> "RemotePlant":
        return RemotePlant(self.links[PLANT], self.about[PLANT], robot, settings)

    def fmu(self, path, name: str, into=None, activity=None, index: int = 0) -> "RemoteFMU":
        return RemoteFMU(self.links[node_names(self.n)[index]], path, name)

    def network(self, *args, **kwargs) -> "FederatedNetwork":
        return FederatedNetwork(self, *args, **kwargs)

    def metadata(self) -> dict[str, str]:
        """Where each node ran, for the log."""
        out = {"engine": "helics", "broker": self.plan.address,
               "network": f"pid {os.getpid()} on {socket.gethostname()}"}
        if self.plan.broker_pid is not None:
            out["broker_process"] = f"helics_broker, pid {self.plan.broker_pid} on {socket.gethostname()}"
        for node, about in self.about.items():
            out[f"node.{node}"] = f"pid {about['pid']} on {about['host']}, {about['file']}"
        return out

    def timing(self) -> dict[str, str]:
        """Where a distributed run's wall time went."""
        return {"exchanges": str(self.exchanges), "batches": str(self.batches), "bytes_sent": str(self.bytes),
                "waiting_s": f"{self.waited:.6f}"}

    def close(self) -> None:
        """Tell every node the run is over, and leave."""
        try:
            for link in self.links.values():
                self.fed.send(link.to, pack("bye"))
        finally:
            self.fed.leave()


PARAMETERS_PER_CALL = 40
JOIN = 300.0  # s the nodes get to start and join (their imports, a build of vdcsim's FMUs)


class RemotePort:
    __slots__ = ("key",)

    def __init__(self, key: int):
        self.key = key


class RemoteFMU:
    """An FMUInstance on its node, with the part of FMUInstance's interface a run uses."""

    def __init__(self, link: Link, path, name: str):
        self.link, self.path, self.name = link, Path(path), name
        self.fmi3 = fmi_version(self.path).startswith("3")
        self._ports, self._read = 0, {}
        link.ask("open", function=act.INSTANTIATE)

    def vrs(self, names) -> list[int]:
        return [int(v) for v in self.link.ask("vrs", list(names))]

    def port(self, names_or_vrs) -> RemotePort:
        self._ports += 1
        self.link.call("port", self._ports, [x if isinstance(x, str) else int(x) for x in names_or_vrs])
        return RemotePort(self._ports)

    def initialize(self, parameters: dict, start_time: float = 0.0) -> None:
        self._read.clear()
        items = [(k, float(v)) for k, v in parameters.items()]
        for i in range(0, len(items), PARAMETERS_PER_CALL):  # messages of a few kB
            self.link.call("stage", dict(items[i:i + PARAMETERS_PER_CALL]), function=act.SET)
        self.link.ask("initialize", function=act.EXIT_INIT)

    def write(self, port: RemotePort, values) -> None:
        self._read.clear()
        self.link.call("write", port.key, np.array(values, dtype=float), function=act.SET)

    def step(self, t: float, h: float) -> None:
        self._read.clear()
        self.link.call("step", t, h, function=act.DO_STEP)

    def read(self, port: RemotePort) -> np.ndarray:
        if port.key not in self._read:
            self._read[port.key] = self.link.ask("read", port.key)
        return self._read[port.key].copy()

    def read_ahead(self, port: RemotePort) -> None:
        """port's values read in the next batch, for a read() after it."""
        i = self.link.call("read", port.key)
        self.link.after.append((i, lambda values: self._read.__setitem__(port.key, values)))

    def non_finite(self, output: str, value: float):
        self.link.ask("non_finite", output, value)

    def close(self) -> None:
        self.link.ask("close", function=act.FREE)


class RemotePlant:
    """The plant on its node, with the part of Plant's interface a run uses; what it reports at an
    instant is kept until it is advanced."""

    def __init__(self, link: Link, about: dict, robot, settings):
        self.link, self.t = link, 0.0
        self.gives_accelerations, self.snapshot_is_state = about["gives_accelerations"], about["snapshot_is_state"]
        self.outputs_model = OutputsModel(robot, VARIANTS[settings.variant](robot, settings.friction))
        self.chain = self.outputs_model.chain
        self._read = self._state = None

    def open(self) -> None:
        self.link.ask("open", function=act.INSTANTIATE)

    def set_torque(self, tau) -> None:
        self.link.call("set_torque", np.array(tau, dtype=float), function=act.SET)

    def advance(self, t_end: float) -> None:
        if t_end <= self.t:
            return
        self.link.call("advance", t_end, function=act.DO_STEP)
        self.t, self._read, self._state = t_end, None, None

    def read(self):
        if self._read is None:
            out = self.link.ask("sense")
            self._read, self._state = tuple(out[:3]), tuple(out[3:])
        return self._read

    def state(self):
        if self._state is None:
            self._state = tuple(self.link.ask("state"))
        return self._state

    def snapshot(self) -> Snapshot:
        return Snapshot(*self.link.ask("snapshot"))

    def link_accelerations(self) -> np.ndarray:
        return self.link.ask("link_accelerations")

    def stepping(self):
        return None  # no compiled loop across processes

    def close(self) -> None:
        self.link.ask("close", function=act.FREE)


class FederatedNetwork(ControllerNetwork):
    """The controller network on its nodes: a slave tick asks every module at once, with the A and
    diagnostics a period's start reads after it."""

    def __init__(self, hub: Hub, *args, **kwargs):
        self.hub = hub
        super().__init__(*args, instance=hub.fmu, **kwargs)

    def inputs_given(self) -> None:
        for node in self.ports:
            for port in (node.tau[1], node.A[1], node.diag[1]):
                if port is not None:
                    node.fmu.read_ahead(port)
        self.hub.exchange([fmu.link for fmu in self.modules])
