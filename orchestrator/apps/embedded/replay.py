"""One module controller replayed on the inputs a run recorded (logging.sensors: /sensors has every
slave tick's readings, /deliveries every B and D as the module got them), with the same model calls
the run made: the host FMU through fmpy, or the cross-built controller on an emulated part.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from mcap.reader import make_reader

from orchestrator.cosim.network import KINDS
from orchestrator.cosim.timeline import MIN_STEP
from orchestrator.fmi import ports

from fmus import variables

TABLE = variables.module()
NAMES = {s.name: s.vr for s in TABLE.scalars}
OUTPUTS = [s.name for s in TABLE.scalars if s.causality == "output"]
INTEGERS = {s.name for s in TABLE.scalars if s.integer}
_FIELDS = {kind: ports.module_names(kind) for kind in "BD"}


@dataclass
class Recording:
    """Module k's inputs as the run gave them, in order: (t, what, values by name); what is 'tick'
    for the sensors (then the outputs are compared), 'B' or 'D' for a delivery (a B without values:
    one that did not come, the controller stepped to its instant all the same)."""

    events: list = field(default_factory=list)
    tau: np.ndarray = None  # the torque the run's controller commanded at each tick


def _logged(log: Path):
    """/sensors and /deliveries records in the order the run wrote them (the file's order)."""
    with open(log, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=["/sensors", "/deliveries"],
                                                                log_time_order=False):
            yield channel.topic, np.frombuffer(message.data[4:], dtype="<f8")  # after CDR's 4-byte header


def has_inputs(log: Path) -> bool:
    """Whether a run's log has the controllers' inputs (its channels, from the file's summary)."""
    with open(log, "rb") as f:
        summary = make_reader(f).get_summary()
    return summary is not None and {"/sensors", "/deliveries"} <= {c.topic for c in summary.channels.values()}


def recorded(log: Path) -> list[Recording]:
    """Every module's recording from a run's log (one pass), module 1 first; the run must have had
    logging.sensors.

    The order is the run's own: a /sensors record is written when its tick is over, so the
    deliveries written before it came before the tick (an event between ticks, or one the period's
    end handled, a last bit after the tick's time), except those at the tick's own instant, which
    its cycle made after the readings went in."""
    if not has_inputs(log):
        raise ValueError(f"{log}: no /sensors and /deliveries (the run needs logging.sensors: true)")
    out, pending = [], []  # pending: (module, delivery) written since the last tick
    for topic, rec in _logged(log):
        if topic == "/deliveries":
            name = KINDS[int(rec[2])]
            given = {f: v for f, v in zip(_FIELDS[name], rec[3:]) if not np.isnan(v)}  # none: a held B
            pending.append((int(rec[1]) - 1, (rec[0], name, given)))
            continue
        t, n = rec[0], (len(rec) - 1) // 4  # t, q, q̇, q_link, τ of every module
        out = out or [Recording([], []) for _ in range(n)]
        for k, r in enumerate(out):
            mine = [e for j, e in pending if j == k]
            r.events += [e for e in mine if e[0] != t]
            r.events.append((t, "tick", {"q": rec[1 + k], "qdot": rec[1 + n + k], "q_link": rec[1 + 2 * n + k]}))
            r.events += [e for e in mine if e[0] == t]
            r.tau.append(rec[1 + 3 * n + k])
        pending = []
    for r in out:
        r.tau = np.array(r.tau)
    return out


def run_parameters(sc, robot) -> list[dict[str, float]]:
    """Each module controller's FMU parameters, as the run of sc sets them (its settings at the
    trajectory's start)."""
    from controllers.settings import module_settings
    from fmus.parameters import module_parameters
    from orchestrator.scenario.model import desired
    qd0 = desired(sc, robot.n)(0.0)[0]
    return [module_parameters(s) for s in module_settings(sc.controller, robot, sc.T, q0=qd0)]


class HostController:
    """The module FMU (FMI 2.0) through fmpy, by the same small API as the emulated one."""

    def __init__(self, fmu: Path):
        md = read_model_description(str(fmu))
        self._dir = extract(str(fmu))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._dir, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName="replay")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()

    def set(self, values: dict[str, float]) -> None:
        ints = [(NAMES[n], int(v)) for n, v in values.items() if n in INTEGERS]
        reals = [(NAMES[n], v) for n, v in values.items() if n not in INTEGERS]
        if ints:
            self.fmu.setInteger(*map(list, zip(*ints)))
        if reals:
            self.fmu.setReal(*map(list, zip(*reals)))

    def get(self, names, label: str = "") -> np.ndarray:
        return np.array(self.fmu.getReal([NAMES[n] for n in names]))

    def initialize(self) -> None:
        self.fmu.exitInitializationMode()

    def step(self, t: float, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def host_replay(fmu: Path, parameters: dict[str, float], rec: Recording, outputs=OUTPUTS) -> np.ndarray:
    """replay() on the module FMU through fmpy."""
    host = HostController(fmu)
    try:
        return replay(host, parameters, rec, outputs)
    finally:
        host.close()


def replay(controller, parameters: dict[str, float], rec: Recording, outputs=OUTPUTS) -> np.ndarray:
    """Every output at every tick (ticks × outputs) as it stood when the tick's instant was over
    (a period start's after its B and D, as /sensors has τ), the controller driven as the run drove
    it: stepped to each input's time (a step shorter than MIN_STEP is none, as in the run), the input
    set, the outputs computed."""
    controller.set(parameters)
    controller.initialize()
    time, tick, rows = 0.0, None, []
    for t, what, values in rec.events:
        h = t - time
        if h > MIN_STEP:
            controller.step(time, h)
            time = t
        controller.set(values)
        y = controller.get(outputs, label=what)
        if what == "tick":
            tick = t
            rows.append(y)
        elif t == tick:
            rows[-1] = y
    return np.array(rows)
