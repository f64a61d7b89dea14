"""A node federate: one unit of the run — the master FMU, a module controller's FMU, or the plant
(the Exudyn arm or a plant FMU) — served to the network federate over HELICS.

The node says who it is (its process, its host, the digests of its scenario and its FMU file),
then waits for batches of calls at their instants, makes them in order on its unit and answers
with the calls' results, or the error that stopped the batch. It reads the scenario and its
FMU from its own machine: where those differ from the network federate's, the run is refused.
"""
from __future__ import annotations

import hashlib
import os
import socket
import sys
import traceback
from pathlib import Path

import numpy as np
import yaml

from orchestrator.cosim.nodes import instances
from orchestrator.cosim.plant_fmu import FMUPlant
from orchestrator.federation.helics_core import NETWORK, Federate
from orchestrator.federation.wire import pack, unpack
from orchestrator.fmi.fmu import FMUError, FMUInstance
from orchestrator.fmi.fmu_cache import fmu_paths
from orchestrator.process.activity import Activity
from orchestrator.scenario.model import desired, resolved

PLANT, MASTER = "plant", "master"
LOOK_AFTER = 2000  # steps without a message after which a node asks whether the network is still there


def node_names(n: int) -> list[str]:
    """Every node of an n-module run, as `--node` names them."""
    return [MASTER] + [f"module:{k}" for k in range(1, n + 1)] + [PLANT]


def federate_name(node: str) -> str:
    """A node's federate and endpoint name (HELICS names take no colon)."""
    return node.replace(":", "")


def index(node: str, n: int) -> int:
    """A node's FMU index in the run (0 the master, k module k, n + 1 the plant)."""
    return 0 if node == MASTER else n + 1 if node == PLANT else int(node.split(":")[1])


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


RUN_ONLY = ("name", "description", "logging", "watchdog")  # the network federate's keys alone


def scenario_digest(sc, robot) -> str:
    """The scenario as it runs (extends and --set applied, the robot's data in), less what only the
    network federate uses: every federate must agree."""
    data = {k: v for k, v in resolved(sc, robot).items() if k not in RUN_ONLY}
    return digest(yaml.safe_dump(data, sort_keys=True).encode())


class FMUNode:
    """The master or a module controller: an FMUInstance and its ports, made by the network's calls;
    activity: where its FMU calls are announced."""

    def __init__(self, name: str, path: Path, at: int, activity: Activity):
        self.name, self.path, self.at, self.activity = name, path, at, activity
        self.fmu, self.ports, self.staged = None, {}, {}

    def open(self):
        self.fmu = FMUInstance(self.path, self.name, activity=self.activity, index=self.at)

    def vrs(self, names):
        return self.fmu.vrs(names)

    def port(self, key, names_or_vrs):
        self.ports[key] = self.fmu.port(names_or_vrs)

    def stage(self, parameters):
        """Parameters for initialize, a message's worth at a time."""
        self.staged.update(parameters)

    def initialize(self):
        self.fmu.initialize(self.staged)

    def write(self, key, values):
        self.fmu.write(self.ports[key], values)

    def read(self, key):
        return self.fmu.read(self.ports[key])

    def step(self, t, h):
        self.fmu.step(t, h)

    def non_finite(self, output, value):
        self.fmu.non_finite(output, value)

    def close(self):
        if self.fmu is not None:
            self.fmu.close()
            self.fmu = None


class PlantNode:
    """The plant: the Exudyn arm, built at the node's start as a run builds it, or a plant FMU, opened
    when the network says (after the log's header)."""

    def __init__(self, sc, robot, at: int, activity: Activity):
        from plant_exudyn.plant import Plant

        self.at, self.activity = at, activity
        if sc.plant.fmu:
            self.plant = FMUPlant(robot, sc.plant)
        else:
            qd0, qd_dot0, _ = desired(sc, robot.n)(0.0)
            self.plant = Plant(robot, sc.plant, q0=qd0, qdot0=qd_dot0)

    def about(self) -> dict:
        p = self.plant
        return {"snapshot_is_state": bool(p.snapshot_is_state), "gives_accelerations": bool(p.gives_accelerations)}

    def open(self):
        if isinstance(self.plant, FMUPlant):
            self.plant.open(self.activity, self.at)

    def advance(self, t):
        self.plant.advance(t)

    def set_torque(self, tau):
        self.plant.set_torque(tau)

    def sense(self):
        """What a tick reads (the encoders) and a period's record (the state), in one answer."""
        return [np.array(x) for x in (*self.plant.read(), *self.plant.state())]

    def state(self):
        return [np.array(x) for x in self.plant.state()]

    def snapshot(self):
        s = self.plant.snapshot()
        return [s.t, *(np.array(x) for x in s[1:])]

    def link_accelerations(self):
        return np.array(self.plant.link_accelerations())

    def close(self):
        if isinstance(self.plant, FMUPlant):
            self.plant.close()


CALLS = {FMUNode: {"open", "vrs", "port", "stage", "initialize", "write", "read", "step", "non_finite", "close"},
         PlantNode: {"open", "advance", "set_torque", "sense", "state", "snapshot", "link_accelerations", "close"}}


def unit_of(sc, robot, node: str, fmu_dir=None, activity: Activity | None = None):
    """The unit node serves, and the file it is made from (None: vdcsim's Exudyn plant)."""
    n, activity = robot.n, activity if activity is not None else Activity()
    at = index(node, n)
    if node == PLANT:
        return PlantNode(sc, robot, at, activity), (Path(sc.plant.fmu.path) if sc.plant.fmu else None)
    name, path = instances(sc, n, fmu_paths(sc, n, fmu_dir))[at]
    return FMUNode(name, path, at, activity), path


def hello(sc, robot, node: str, unit, path: Path | None) -> dict:
    out = {"node": node, "pid": os.getpid(), "host": socket.gethostname(), "scenario": scenario_digest(sc, robot),
           "file": path.name if path else "Exudyn", "sha256": digest(path.read_bytes()) if path else ""}
    if isinstance(unit, PlantNode):
        out.update(unit.about())
    return out


def run_batch(unit, calls) -> dict:
    """A batch's calls in order on unit: their results, or the error that stopped it."""
    allowed, results = CALLS[type(unit)], []
    try:
        for name, args in calls:
            if name not in allowed:
                raise ValueError(f"no call {name!r} on this node")
            results.append(getattr(unit, name)(*args))
        return {"results": results}
    except FMUError as exc:
        return {"error": str(exc), "kind": "fmu"}
    except ValueError as exc:
        return {"error": str(exc), "kind": "value"}
    except Exception as exc:  # noqa: BLE001 - a bug of vdcsim's: its traceback here, a message there
        traceback.print_exc()
        return {"error": f"internal error on the node: {type(exc).__name__}: {exc}", "kind": "internal"}


def serve(sc, robot, node: str, address: str, fmu_dir=None, activity: Activity | None = None) -> int:
    """Join the federation at address as node, serve its unit until the network says bye (0), or
    the federation ends without it (1). activity: where the unit's FMU calls are announced (a
    supervisor on this machine reads it)."""
    unit, path = unit_of(sc, robot, node, fmu_dir, activity)
    fed = Federate(federate_name(node), address, [NETWORK])
    try:
        fed.start()
        fed.send(NETWORK, pack(hello(sc, robot, node, unit, path)))
        idle = 0
        while True:
            arrived = fed.wait()
            idle = 0 if arrived else idle + 1
            if idle % LOOK_AFTER == LOOK_AFTER - 1 and not fed.present(NETWORK):
                print(f"vdcsim federate {node}: the network federate left without its bye", file=sys.stderr)
                return 1
            for _, data in arrived:
                calls = unpack(data)
                if calls == "bye":
                    return 0
                fed.send(NETWORK, pack(run_batch(unit, calls)))
    finally:
        try:
            unit.close()
        finally:
            fed.leave()
