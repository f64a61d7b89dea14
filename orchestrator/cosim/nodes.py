"""The controller network of a run: the master FMU and one module-controller FMU per module,
instantiated and parameterised, their ports resolved through the scenario's mappings, and what is
done to them per slave tick (sensors in, τ out) and per ideal cycle (the whole A–D exchange).

The FMUs' C functions are called through preallocated arrays (FMUInstance.port/write/read/step);
where a C compiler is at hand a tick, and an ideal network's A–D exchange, are one C call each
(native/tick.c). Which of the two is used is decided once, here.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from controllers.description.robot import Robot
from fmus.build import DEFAULT_OUT
from fmus.parameters import master_parameters, module_parameters

from orchestrator.cosim.native import BatchCycle, BatchTick, notice
from orchestrator.cosim.network import KINDS
from orchestrator.cosim.timeline import MIN_STEP
from orchestrator.fmi import ports
from orchestrator.fmi.fmu import FMUInstance
from orchestrator.fmi.portmap import port_table, resolve
from orchestrator.process.activity import Activity


def helpers_dir(fmu_dir) -> Path:
    """Where a run's compiled helpers (native) are built: beside its FMUs."""
    return Path(fmu_dir) if fmu_dir else DEFAULT_OUT


def instances(sc, n: int, paths: dict) -> list[tuple[str, Path]]:
    """Every FMU of the run by its index (0 the master, k module k, n + 1 a plant FMU): its instance
    name and file."""
    plant = [("plant", Path(sc.plant.fmu.path))] if sc.plant.fmu else []
    return [("master", Path(paths["master"]))] + [
        (f"module{k}", Path(sc.fmus.modules[k].path if k in sc.fmus.modules else paths["module"]))
        for k in range(1, n + 1)] + plant


class NodePorts:
    """A module controller's ports; a port its FMU lacks is left out (put: skipped, take: default)."""

    def __init__(self, fmu: FMUInstance, resolved: dict):
        self.fmu = fmu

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
            self.fmu.write(port, values if full else np.asarray(values, dtype=float)[idx])

    def torque(self) -> float:
        """τ_k, the controller's torque command."""
        return self.take(self.tau, 1)[0]

    def take(self, grp, size: int, default=0.0) -> np.ndarray:
        idx, port, full = grp
        if full:
            return self.fmu.read(port)
        out = np.array(np.broadcast_to(default, size), dtype=float)
        if port is not None:
            out[idx] = self.fmu.read(port)
        return out


class ControllerNetwork:
    """sensors (n × 3: angle, rate, output encoder's angle) and tau (n) are the arrays the plant's side reads and writes; times (n) the
    module controllers' own times; activity the record where every FMU call is announced."""

    def __init__(self, sc, robot: Robot, settings, paths: dict, activity: Activity, fmu_dir=None,
                 compiled: bool = True, scratch: Path | None = None, instance=FMUInstance):
        """scratch: where the FMUs are unpacked, a folder per instance (its owner removes it);
        default: each instance its own temporary folder, removed when it is closed. instance: what
        makes an FMU instance (FMUInstance's arguments; a distributed run's proxies)."""
        n = self.n = robot.n
        self.activity = activity
        cache = helpers_dir(fmu_dir)
        foreign = sc.fmus.master_spec
        name_m = (resolve(foreign.path, "master", n, foreign.mapping)[0] if foreign
                  else {port: port for port in port_table("master", n)})
        self.master, self.modules, self.ports = None, [], []
        files = instances(sc, n, paths)

        def into(name):
            return None if scratch is None else Path(scratch) / name

        try:
            self.master = instance(files[0][1], "master", into("master"), activity=activity, index=0)
            self.master.initialize(dict(foreign.parameters) if foreign else master_parameters(robot, sc.controller.lambda_))
            own = {port: port for port in port_table("module", n)}
            for k, s in enumerate(settings):
                spec = sc.fmus.modules.get(k + 1)
                fmu = instance(files[k + 1][1], files[k + 1][0], into(files[k + 1][0]), activity=activity,
                               index=k + 1)
                self.modules.append(fmu)
                if spec:  # a foreign controller: its own parameters, our ports through its mapping
                    resolved = resolve(spec.path, "module", n, spec.mapping)[0]
                    fmu.initialize(dict(spec.parameters))
                else:
                    resolved = own
                    fmu.initialize(module_parameters(s))
                self.ports.append(NodePorts(fmu, resolved))
        except Exception:
            self.close()  # free what was instantiated before the failure
            raise
        m = self.master
        self.master_vrs = {kind: [m.vrs([name_m[x] for x in ports.master_names(kind, k + 1)]) for k in range(n)]
                           for kind in KINDS}  # per module, in the order of ports.FIELDS
        self.master_A = [m.port(vrs) for vrs in self.master_vrs["A"]]
        self.master_C = [m.port(vrs) for vrs in self.master_vrs["C"]]
        every = {kind: sum(self.master_vrs[kind], []) for kind in KINDS}  # every module's, in module order
        self.master_B, self.master_D = m.port(every["B"]), m.port(every["D"])
        self.master_cycle = m.port([name_m[x] for x in ["seq", "t0"] + [
            f"traj[{k}].{y}" for y in ("qd", "qd_dot", "qd_ddot") for k in range(1, n + 1)]])
        self.sensors, self.tau, self.times = np.zeros((n, len(ports.SENSORS))), np.zeros(n), np.zeros(n)
        for k, fmu in enumerate(self.modules):
            fmu.clock = (self.times, k)  # their time is the array's, which the C tick advances too
        self.cache, self._every = cache, every  # cache: where the compiled helpers are built
        self.tick, self.compiled = self._python_tick, False  # compiled: the tick is the one C call
        # the C tick sets the first sensors of each row: each module's must be q, q̇, … in that order
        prefix = all(p.sensors[1] is not None and np.array_equal(p.sensors[0], np.arange(p.sensors[0].size)) and p.tau[2]
                     for p in self.ports)
        if compiled and prefix and len({f.fmi3 for f in self.modules}) == 1:
            try:  # one C call per tick for all modules; without a compiler the Python loop does it
                self.tick = BatchTick(self.modules, [p.sensors[1] for p in self.ports], [p.tau[1] for p in self.ports],
                                      self.sensors, self.times, self.tau, cache)
                self.compiled = True
            except OSError as exc:
                notice("the controllers' tick (tick.c)", exc)

    def compiled_cycle(self, diagnostics: bool) -> BatchCycle | None:
        """The whole A–D exchange of an ideal network at a period start as one C call (with every
        module's diagnostics read first where asked), where the tick is compiled, the master and
        the modules share an FMI version and every module has every port of A–D at the same value
        references; else None."""
        m, p0 = self.master, self.ports[0]

        def groups(p):
            return (p.A, p.B, p.C, p.D, p.tau) + ((p.diag,) if diagnostics else ())

        # the C cycle addresses every module by module 1's value references (and types): they must all
        # have them; Integer variables only where the cycle moves them (B)
        if not self.compiled or m.fmi3 != self.modules[0].fmi3 or not all(
                g[2] and g[1].vrs == g0[1].vrs and np.array_equal(g[1].integer_at, g0[1].integer_at)
                for p in self.ports for g, g0 in zip(groups(p), groups(p0))) or any(
                g[1].integer is not None for g in groups(p0) if g is not p0.B):
            return None
        return BatchCycle(m, self.modules, {**self._every, "cycle": self.master_cycle}, p0.A[1],
                          p0.diag[1] if diagnostics else None, p0.B[1], p0.C[1], p0.D[1], p0.tau[1], self.cache)

    def _python_tick(self, t: float) -> None:
        """A slave tick's module part: each controller stepped to t, its sensors in, its τ out."""
        self.activity.t = t
        for k, node in enumerate(self.ports):
            self.advance(k, t)
            node.put(node.sensors, self.sensors[k])
        self.inputs_given()
        for k, node in enumerate(self.ports):
            self.tau[k] = node.torque()
            if not math.isfinite(self.tau[k]):  # as tick.c does
                self.modules[k].non_finite("torque", self.tau[k])

    def inputs_given(self) -> None:
        """Between a tick's inputs and its outputs (a distributed network sends them here)."""

    def advance(self, k: int, t: float) -> None:
        h = t - self.times[k]
        if h > MIN_STEP:
            self.modules[k].step(self.times[k], h)
            self.times[k] = t

    def A(self, k: int) -> np.ndarray:
        """Module k's A; a controller without A outputs sends what its encoder read, and no give."""
        node = self.ports[k]
        return node.take(node.A, ports.words("A"), default=np.r_[self.sensors[k, :2], np.zeros(ports.words("A") - 2)])

    def diagnostics(self) -> np.ndarray:
        """Every module's logged diagnostics (n × len(ports.DIAGNOSTICS)); NaN where a controller lacks one."""
        return np.array([p.take(p.diag, len(ports.DIAGNOSTICS), default=np.nan) for p in self.ports])

    def set_cycle(self, p: int, t0: float, desired) -> None:
        """The master's inputs of step 2 besides A: the period number p + 1, t0 and the trajectory."""
        qd, qd_dot, qd_ddot = desired
        self.master.write(self.master_cycle, [p + 1, t0, *qd, *qd_dot, *qd_ddot])

    def close(self) -> None:
        for fmu in [self.master, *self.modules]:
            if fmu is not None:
                fmu.close()
