"""Compiled helpers of the co-simulation loop, built with the system's C compiler on first use.

May import: orchestrator.process.
"""
from __future__ import annotations

import ctypes
import hashlib
import shutil
import subprocess
import sys
import sysconfig
import uuid
from pathlib import Path

import numpy as np

from orchestrator.process import activity as act
from orchestrator.process.activity import Activity

HERE = Path(__file__).resolve().parent


def _library(cache: Path, python: bool = False) -> ctypes.CDLL | None:
    """tick.c (with python, and loop.c and network.c, which call Python: loaded keeping the GIL)
    compiled into cache, once per source version; None without a C compiler (or Python's headers, or
    NumPy's random library, whose Generator network.c draws from)."""
    sources = [HERE / "tick.c"] + ([HERE / "loop.c", HERE / "network.c"] if python else [])
    digest = hashlib.sha256(b"".join(f.read_bytes() for f in [*sources, HERE / "tick.h", HERE / "loop.h"]))
    if python:  # the interpreter's headers and ABI, and NumPy's, are part of the build
        digest.update(f"{sysconfig.get_paths()['include']} {sys.version} {np.__version__}".encode())
    lib = cache / f"vdcsim_{'loop' if python else 'tick'}_{digest.hexdigest()[:12]}.so"
    if not lib.exists():
        cc = shutil.which("cc") or shutil.which("gcc")
        if not cc:
            return None
        # NumPy's C API for its Generator's distributions: its headers, and the static npyrandom library
        random = Path(np.__file__).parent / "random" / "lib" / "libnpyrandom.a"
        include, link = ([f"-I{sysconfig.get_paths()['include']}", f"-I{np.get_include()}"], [str(random), "-lm"]
                         ) if python else ([], [])
        cache.mkdir(parents=True, exist_ok=True)
        staged = cache / f".{lib.name}.{uuid.uuid4().hex}"
        res = subprocess.run([cc, "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror", *include,
                              "-o", str(staged), *map(str, sources), *link], capture_output=True, text=True)
        if res.returncode != 0:
            return None
        staged.replace(lib)
    return ctypes.PyDLL(str(lib)) if python else ctypes.CDLL(str(lib))


def build(cache: Path) -> None:
    """Both libraries compiled into cache where they are not yet (quietly: without a compiler the
    loop notices it): a run's supervisor calls it before it starts the loop, so that a first run's
    compiling is not the loop's set-up its watchdog times."""
    _library(cache)
    _library(cache, python=True)


def _function(cache: Path, name: str, python: bool = False):
    """One entry point of tick.c (or loop.c), returning int (the failed call's index, or -1)."""
    lib = _library(cache, python)
    if lib is None:
        raise OSError(f"no C compiler (or Python headers) to build {name}")
    fn = getattr(lib, name)
    fn.restype = ctypes.c_int
    return fn


_POINTERS, _UINTS, _DOUBLES = (ctypes.POINTER(t) for t in (ctypes.c_void_p, ctypes.c_uint, ctypes.c_double))


class _Tick(ctypes.Structure):
    _fields_ = [("fmi", ctypes.c_int), ("n", ctypes.c_int), ("ns", ctypes.c_int), ("comp", _POINTERS),
                ("step", _POINTERS), ("set", _POINTERS), ("get", _POINTERS), ("times", _DOUBLES),
                ("vr_sensors", _UINTS), ("ns_k", ctypes.POINTER(ctypes.c_int)), ("sensors", _DOUBLES), ("vr_tau", _UINTS), ("tau", _DOUBLES), ("activity", ctypes.POINTER(Activity)),
                ("codes", ctypes.POINTER(ctypes.c_int))]


_noticed: set[str] = set()


def notice(what: str, exc: OSError) -> None:
    """One line on stderr, once per process and mechanism, where a compiled helper is not to be had:
    the run goes on in Python (the same results, slower)."""
    if what not in _noticed:
        _noticed.add(what)
        print(f"vdcsim: notice: {what} not compiled ({exc}); the run takes the Python path, the same run, slower",
              file=sys.stderr)


def _codes(calls) -> ctypes.Array:
    """The activity codes of a C helper's calls, in the order it numbers them: (FMU, function)."""
    return (ctypes.c_int * len(calls))(*[fmu._codes[function] for fmu, function in calls])


class BatchTick:
    """One C call per slave tick for every module: step to t, set sensors, read τ. It works on the
    caller's arrays in place: sensors (n × ns, read; module k's port sets the first of its row),
    times and tau (n, written)."""

    def __init__(self, fmus, sensor_ports, tau_ports, sensors: np.ndarray, times: np.ndarray, tau: np.ndarray,
                 cache: Path):
        fn = _function(cache, "vdcsim_tick")
        fn.argtypes = [ctypes.POINTER(_Tick), ctypes.c_double]
        self.fmus, n, self.tau = fmus, len(fmus), tau
        ns = sensors.shape[1]
        assert sensors.shape[0] == n and sensors.flags.c_contiguous and times.size == tau.size == n
        assert all(len(p.vrs) <= ns for p in sensor_ports)
        ptr = ctypes.c_void_p
        self._keep = [(ptr * n)(*[f.fmu.component for f in fmus]),
                      (ptr * n)(*[ctypes.cast(f.c.step, ptr) for f in fmus]),
                      (ptr * n)(*[ctypes.cast(f.c.set, ptr) for f in fmus]),
                      (ptr * n)(*[ctypes.cast(f.c.get, ptr) for f in fmus]),
                      (ctypes.c_uint * (ns * n))(*[v for p in sensor_ports for v in p.vrs + [0] * (ns - len(p.vrs))]),
                      (ctypes.c_int * n)(*[len(p.vrs) for p in sensor_ports]),
                      (ctypes.c_uint * n)(*[p.vrs[0] for p in tau_ports]), sensors, times, tau,
                      _codes([(f, fn) for f in fmus for fn in (act.DO_STEP, act.SET, act.GET)])]
        comp, step, set_, get, vr_sensors, ns_k, vr_tau = self._keep[:7]
        self._ctx = ctypes.pointer(_Tick(3 if fmus[0].fmi3 else 2, n, ns, comp, step, set_, get,
                                         times.ctypes.data_as(_DOUBLES), vr_sensors, ns_k,
                                         sensors.ctypes.data_as(_DOUBLES),
                                         vr_tau, tau.ctypes.data_as(_DOUBLES), ctypes.pointer(fmus[0].activity),
                                         self._keep[-1]))
        self.fn = fn

    def __call__(self, t: float) -> None:
        """Writes τ into the array given at construction."""
        self.failed(self.fn(self._ctx, t))

    def failed(self, code: int) -> None:
        """Raise for vdcsim_tick's failed call or non-finite torque (code ≥ 0), naming the module."""
        if code >= 0:
            k, what = divmod(code, 4)
            if what == 3:
                self.fmus[k].non_finite("torque", self.tau[k])
            self.fmus[k]._failed(("doStep", "setReal", "getReal")[what])


class _Loop(ctypes.Structure):
    _fields_ = ([("tick", ctypes.POINTER(_Tick)), ("n", ctypes.c_int), ("m", ctypes.c_int)]
                + [(name, ctypes.py_object) for name in ("it", "end_time", "solve", "solve_args", "coordinates",
                                                         "rates", "set_parameter", "force_item", "force_name", "load")]
                + [(name, ctypes.POINTER(ctypes.c_long)) for name in ("angle", "rate", "link")]
                + [(name, _DOUBLES) for name in ("angle_resolution", "link_resolution", "limit", "d", "sensors",
                                                 "applied", "t_plant", "x", "v")]
                + [("fmi", ctypes.c_int)] + [(name, ctypes.c_void_p) for name in ("comp", "step", "set", "get")]
                + [(name, _UINTS) for name in ("vr_x", "vr_v", "vr_tau")]
                + [("n_sliders", ctypes.c_int), ("vr_sliders", _UINTS), ("slider_at", ctypes.POINTER(ctypes.c_long))]
                + [("codes", ctypes.POINTER(ctypes.c_int))])


class BlockTicks:
    """A period's slave ticks after its first as one C call (loop.c): per tick what
    Exchange.tick does — the plant advanced, its sensors read, every module ticked (tick's C),
    the torques set — with Exudyn's methods, or a plant FMU's FMI functions, called from C.
    stepping: the plant's stepping(); one with `fmu` (an FMUInstance, its ports x, v, tau and sliders) is
    a plant FMU's."""

    def __init__(self, tick: BatchTick, plant, stepping, sensors: np.ndarray, tau: np.ndarray, cache: Path):
        fn = _function(cache, "vdcsim_ticks", python=True)
        fn.argtypes = [ctypes.POINTER(_Loop), _DOUBLES, ctypes.c_int]
        st, n = stepping, len(tau)
        assert sensors.shape == (n, 3) and sensors.flags.c_contiguous
        self.tick, self.plant, self.fn = tick, plant, fn
        longs = [np.ascontiguousarray(a, dtype=ctypes.c_long) for a in (st.angle, st.rate, st.link)]
        doubles = [np.ascontiguousarray(a, dtype=float) for a in (st.angle_resolution, st.link_resolution, st.limit,
                                                                  st.d)]
        self._applied, self._t = np.zeros(n), np.zeros(1)
        self._x, self._v = np.zeros(st.m), np.zeros(st.m)
        fmu = self.fmu = getattr(st, "fmu", None)
        exudyn = (None,) * 8 if fmu else (st.it, "endTime", st.solve, st.solve_args, st.coordinates, st.rates,
                                          st.set_parameter, st.force_item)
        ptr = ctypes.c_void_p
        at, sliders = (np.zeros(0, dtype=ctypes.c_long), None) if fmu is None or st.sliders is None else (
            np.ascontiguousarray(st.slider_at, dtype=ctypes.c_long), st.sliders)
        plant_fmu = (0, None, None, None, None, None, None, None, 0, None, None, None) if fmu is None else (
            3 if fmu.fmi3 else 2, fmu.fmu.component, *(ctypes.cast(f, ptr).value for f in (fmu.c.step, fmu.c.set,
                                                                                         fmu.c.get)),
            st.x.real.vr, st.v.real.vr, st.tau.real.vr, at.size, sliders.real.vr if sliders is not None else None,
            at.ctypes.data_as(ctypes.POINTER(ctypes.c_long)), _codes([(fmu, f) for f in (act.DO_STEP, act.SET,
                                                                                       act.GET)]))
        self._keep = (longs, doubles, sensors, tick, plant_fmu, at)
        self._ctx = ctypes.pointer(_Loop(
            tick._ctx, n, st.m, *exudyn, None if fmu else st.force_name, [0.0] * n,
            *(a.ctypes.data_as(ctypes.POINTER(ctypes.c_long)) for a in longs),
            *(a.ctypes.data_as(_DOUBLES) for a in (*doubles, sensors, self._applied, self._t, self._x, self._v)),
            *plant_fmu))

        self._self_test(st, cache)

    def failed(self, code: int) -> None:
        """Raise for a tick's failed call, or the plant FMU's (numbered as a tick's of module n)."""
        k, what = divmod(code, 4)
        if code >= 0 and k == len(self._applied):  # the plant already resumed where the C loop left it
            if what == 3:
                raise self.plant.not_finite(np.concatenate([self._x, self._v]))
            self.fmu._failed(("doStep", "setReal", "getReal")[what])
        self.tick.failed(code)

    def _self_test(self, st, cache: Path) -> None:
        """The plant's coordinates and rates read from C as Python reads them, or OSError (the mechanism
        is not what this loop relies on: the run takes the Python loop)."""
        read = _function(cache, "vdcsim_read", python=True)
        read.argtypes = [ctypes.POINTER(_Loop)]
        try:
            self.failed(read(self._ctx))
        except TypeError as exc:  # not a buffer of m doubles
            raise OSError(f"the self-test of the C loop: {exc}") from None
        theirs = np.concatenate(st.read())
        if not np.array_equal(np.concatenate([self._x, self._v]), theirs):
            raise OSError("the self-test of the C loop read other coordinates than the plant's Python methods")

    def __call__(self, times: np.ndarray) -> None:
        """Every tick of times (increasing, after the plant's time); τ as the tick leaves it."""
        self.failed(self.stepping(lambda: self.fn(self._ctx, times.ctypes.data_as(_DOUBLES), len(times))))

    def stepping(self, call):
        """call() (a C loop that steps the plant), with the plant's time and torques handed to it and
        taken back, also where Exudyn raised: the plant as far as it got."""
        self._t[0], self._applied[:] = self.plant.t, self.plant.torque
        try:
            return call()
        finally:
            self.plant.resume(self._t[0], self._applied)


class _Cycle(ctypes.Structure):
    _fields_ = ([(name, ctypes.c_int) for name in ("fmi", "n", "nA", "nB", "nC", "nd", "n_cycle", "nBi", "n_cycle_i")]
                + [(name, ctypes.c_void_p) for name in ("m_comp", "m_set", "m_get", "m_seti", "m_geti")]
                + [(name, _POINTERS) for name in ("comp", "set", "get", "seti")]
                + [(name, _UINTS) for name in ("m_vr_A", "m_vr_cycle", "m_vr_B", "m_vr_C", "m_vr_D", "m_vr_cycle_i",
                                               "m_vr_Bi")]
                + [(name, _UINTS) for name in ("vr_A", "vr_diag", "vr_B", "vr_C", "vr_D", "vr_tau", "vr_Bi")]
                + [(name, _DOUBLES) for name in ("A", "diag")] + [("cycle", _DOUBLES)]
                + [(name, _DOUBLES) for name in ("B", "C", "D", "tau")]
                + [(name, ctypes.c_void_p) for name in ("cycle_i", "Bi")]
                + [("activity", ctypes.POINTER(Activity)), ("codes", ctypes.POINTER(ctypes.c_int))])


class BatchCycle:
    """The A–D exchange of an ideal network at a period start in one C call (vdcsim_cycle), with
    every module's A and, where ports_diag is given, its diagnostics read first. m_ports: the
    master's value references of A, B, C, D (every module's, in module order) and its cycle Port
    (seq, t0, the trajectory); B and the cycle may hold Integer variables (the period counters)."""

    def __init__(self, master, modules, m_ports: dict, ports_A, ports_diag, ports_B, ports_C, ports_D, ports_tau,
                 cache: Path):
        self.fn = _function(cache, "vdcsim_cycle")
        self.fn.argtypes = [ctypes.POINTER(_Cycle)]
        n = len(modules)
        self.master, self.modules, self.n = master, modules, n
        ptr = ctypes.c_void_p
        integer = np.int64 if master.fmi3 else np.int32  # fmi3Int64, fmi2Integer

        def u(vrs):
            return (ctypes.c_uint * max(len(vrs), 1))(*vrs)

        def ints(port):
            return port.integer.vrs if port.integer is not None else []

        m_B, self._cycle_port = master.port(m_ports["B"]), m_ports["cycle"]
        nd = self.nd = ports_diag.n if ports_diag is not None else 0
        self.nB, self.nBi, self.nC = ports_B.real.n, len(ints(ports_B)), ports_C.n
        self.nA = ports_A.n
        self.A, self.diag, self.B = np.zeros((n, self.nA)), np.zeros((n, max(nd, 1))), np.zeros((n, self.nB))
        self.C, self.D, self.tau = np.zeros((n, self.nC)), np.zeros(n), np.zeros(n)
        self.Bi = np.zeros((n, max(self.nBi, 1)), dtype=integer)
        self._inputs = np.zeros(self._cycle_port.n)  # seq, t0, the trajectory, in the port's order
        self.cycle = np.zeros(self._cycle_port.real.n)
        self.cycle_i = np.zeros(max(len(ints(self._cycle_port)), 1), dtype=integer)
        arrays = {name: getattr(self, name).ctypes.data_as(_DOUBLES) for name in ("A", "diag", "cycle", "B", "C",
                                                                                   "D", "tau")}
        vrs = {"m_vr_A": m_ports["A"], "m_vr_cycle": self._cycle_port.real.vrs, "m_vr_B": m_B.real.vrs,
               "m_vr_C": m_ports["C"], "m_vr_D": m_ports["D"], "m_vr_cycle_i": ints(self._cycle_port),
               "m_vr_Bi": ints(m_B), "vr_A": ports_A.vrs, "vr_diag": ports_diag.vrs if nd else [],
               "vr_B": ports_B.real.vrs, "vr_C": ports_C.vrs, "vr_D": ports_D.vrs, "vr_tau": ports_tau.vrs,
               "vr_Bi": ints(ports_B)}
        self._keep = {name: u(v) for name, v in vrs.items()}  # the arrays the struct points into
        self._keep.update(comp=(ptr * n)(*[m.fmu.component for m in modules]),
                          set=(ptr * n)(*[ctypes.cast(m.c.set, ptr) for m in modules]),
                          get=(ptr * n)(*[ctypes.cast(m.c.get, ptr) for m in modules]),
                          seti=(ptr * n)(*[ctypes.cast(m.c.set_int, ptr) for m in modules]),
                          codes=_codes([(master, f) for f in (act.SET, act.SET, act.GET, act.SET, act.GET)] + [
                              (m, f) for m in modules for f in (act.GET, act.GET, act.SET, act.GET, act.SET, act.GET)]))
        self._ctx = ctypes.pointer(_Cycle(
            fmi=3 if master.fmi3 else 2, n=n, nA=self.nA, nB=self.nB, nC=self.nC, nd=nd, n_cycle=self.cycle.size,
            nBi=self.nBi, n_cycle_i=len(ints(self._cycle_port)),
            m_comp=master.fmu.component, m_set=ctypes.cast(master.c.set, ptr).value,
            m_get=ctypes.cast(master.c.get, ptr).value, m_seti=ctypes.cast(master.c.set_int, ptr).value,
            m_geti=ctypes.cast(master.c.get_int, ptr).value, activity=ctypes.pointer(master.activity),
            cycle_i=self.cycle_i.ctypes.data, Bi=self.Bi.ctypes.data, **self._keep, **arrays))

    def inputs(self, p: int, t0: float, qd, qd_dot, qd_ddot, real: np.ndarray, integer: np.ndarray) -> None:
        """The cycle's inputs (seq p + 1, t0, the trajectory) into real and integer (self.cycle's and
        self.cycle_i's shapes), split as the master's port types them."""
        n, inputs, port = self.n, self._inputs, self._cycle_port
        inputs[0], inputs[1] = p + 1, t0
        inputs[2:2 + n], inputs[2 + n:2 + 2 * n], inputs[2 + 2 * n:] = qd, qd_dot, qd_ddot
        if port.integer is None:
            real[:] = inputs
        else:
            real[:], integer[:port.integer.n] = inputs[port.real_at], inputs[port.integer_at]

    def __call__(self, p: int, t0: float, qd, qd_dot, qd_ddot) -> None:
        """The cycle's inputs in; self.A, .diag, .B, .C, .D, .tau out."""
        self.inputs(p, t0, qd, qd_dot, qd_ddot, self.cycle, self.cycle_i)
        self.failed(self.fn(self._ctx))

    def failed(self, code: int) -> None:
        """Raise for vdcsim_cycle's failed call (code ≥ 0), naming the FMU and the call."""
        if code >= 0:
            if code < 5:
                self.master._failed(("set A", "set cycle", "get B", "set C", "get D")[code])
            k, what = divmod(code - 5, 6)
            self.modules[k]._failed(("get A", "get diagnostics", "set B", "get C", "set D", "get tau")[what])


class _Periods(ctypes.Structure):
    _fields_ = ([("loop", ctypes.POINTER(_Loop)), ("cycle", ctypes.POINTER(_Cycle)), ("cycle_in", _DOUBLES),
                 ("cycle_in_i", ctypes.c_void_p)] + [(name, ctypes.c_int) for name in ("first", "count", "ticks")]
                + [("T", ctypes.c_double), ("h", ctypes.c_double), ("inputs", _DOUBLES), ("inputs_i", ctypes.c_void_p)]
                + [(name, _DOUBLES) for name in ("desired", "rows", "stats", "lo", "hi")]
                + [("recorded", ctypes.c_int), ("cycled", ctypes.c_int), ("pending", ctypes.c_void_p)]
                + [("due", _DOUBLES), ("snapshots", _DOUBLES)])


DIVERGED, CYCLE = -3, 1 << 24  # (VDCSIM_CYCLE_FAILED of tick.h) vdcsim_periods' outcomes besides -1, -4 (stopped: the run loop asks) and a tick's failure


class _Delay(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("a", ctypes.c_double), ("b", ctypes.c_double)]


class _Net(ctypes.Structure):
    _fields_ = ([("rng", ctypes.c_void_p)] + [(name, _Delay) for name in ("latency", "jitter", "compute_master",
                                                                          "compute_slave")]
                + [("bus", ctypes.c_int)] + [(name, ctypes.c_double) for name in ("bit_rate", "hop_delay", "loss",
                                                                                  "deadline")]
                + [("skip", ctypes.c_int), ("bits_one", ctypes.c_int * 4), ("bits_all", ctypes.c_int * 4),
                   ("bus_free", _DOUBLES), ("table", ctypes.POINTER(ctypes.c_int64)), ("messages", _DOUBLES)])


def _delay(d) -> _Delay:
    """A scenario's delay model (scenario.model: Fixed, Uniform, Normal) as network.c draws it."""
    kind = type(d).__name__
    if kind == "Fixed":
        return _Delay(0, d.value, 0.0)
    if kind == "Uniform":
        return _Delay(1, d.low, d.high - d.low)  # as Generator.uniform hands them to its C function
    if kind == "Normal":
        return _Delay(2, d.mean, d.std)
    raise TypeError(d)


class PeriodBlock:
    """Whole periods as one C call: of an ideal network (loop.c, vdcsim_periods), per period the
    start's tick, the A–D cycle, the log's row (recording.PeriodRow) with the monitor's statistics
    (updated in place in stats) and bounds (lo, hi), the torques, the period's other ticks; or, given
    the network (a network.NetworkModel), of that network's event-driven exchange (network.c,
    vdcsim_network_periods: its draws from the model's generator, its counts into its table, each
    period's messages into messages). It ends early at a bound crossed, a failed FMU call or a stop
    request. At most rows.shape[0] periods a call; the rows, the plant's snapshots, the messages
    (handover.py) and the periods finished (pending: a handover.Pending) where a supervisor can read
    them."""

    def __init__(self, block: BlockTicks, cycle: BatchCycle, T: float, ticks: int, stats: np.ndarray,
                 lo: np.ndarray, hi: np.ndarray, pending, rows: np.ndarray, snapshots: np.ndarray,
                 messages: np.ndarray, cache: Path, network=None):
        fn = _function(cache, "vdcsim_periods" if network is None else "vdcsim_network_periods", python=True)
        fn.argtypes = [ctypes.POINTER(_Periods)] + ([] if network is None else [ctypes.POINTER(_Net)])
        n, size = cycle.n, rows.shape[0]
        assert stats.flags.c_contiguous and stats.dtype == float and lo.size == hi.size == 3 * n
        self.block, self.cycle, self.fn, self.n, self.T = block, cycle, fn, n, T
        self.inputs = np.zeros((size, cycle.cycle.size))
        self.inputs_i = np.zeros((size, cycle.cycle_i.size), dtype=cycle.cycle_i.dtype)
        self.desired = np.zeros((size, 2 * n))
        self.pending, width = pending, (7 + cycle.nd) * n
        pending.width, pending.messages = width, network is not None
        self.rows = rows.reshape(-1)[:size * width].reshape(size, width)  # C-contiguous, in rows' memory
        assert snapshots.shape == (size, 2 + 6 * n) and snapshots.flags.c_contiguous
        assert messages.shape[0] == size and messages.flags.c_contiguous
        self.snapshots, self.due = snapshots, np.zeros((size, 2))
        self.messages = messages if network is not None else None
        self._keep = (np.ascontiguousarray(lo, dtype=float), np.ascontiguousarray(hi, dtype=float), stats, rows)
        self._ctx = _Periods(block._ctx, cycle._ctx, cycle.cycle.ctypes.data_as(_DOUBLES), cycle.cycle_i.ctypes.data,
                             0, 0, ticks, T, T / ticks, self.inputs.ctypes.data_as(_DOUBLES), self.inputs_i.ctypes.data,
                             *(a.ctypes.data_as(_DOUBLES) for a in (self.desired, self.rows, stats, *self._keep[:2])),
                             0, 0, ctypes.addressof(pending), self.due.ctypes.data_as(_DOUBLES),
                             snapshots.ctypes.data_as(_DOUBLES))
        self._net = None if network is None else self._network(network, messages)

    def _network(self, model, messages: np.ndarray) -> _Net:
        net, bus = model.net, model.bus
        assert model.table.flags.c_contiguous and model.table.dtype == np.int64
        self._model, self._bus_free, none = model, np.array([model.bus_free]), _Delay(0, 0.0, 0.0)
        return _Net(model.rng.bit_generator.ctypes.bit_generator, none if bus else _delay(net.latency),
                    _delay(bus.jitter) if bus else none, _delay(net.compute_master), _delay(net.compute_slave),
                    bus is not None, bus.bit_rate if bus else 0.0, bus.hop_delay if bus else 0.0, net.loss,
                    net.deadline, net.policy == "skip", (ctypes.c_int * 4)(*[model.bits(k, 1) for k in "ABCD"]),
                    (ctypes.c_int * 4)(*[model.bits(k, self.n) for k in "ABCD"]),
                    self._bus_free.ctypes.data_as(_DOUBLES), model.table.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
                    messages.ctypes.data_as(_DOUBLES))

    def __call__(self, first: int, desired: list, due: np.ndarray) -> int:
        """The periods from first, one per desired (q_d, q̇_d, q̈_d at its start) and due (whether /plant,
        /tf are due there): the C call's outcome; the rows in self.rows, the snapshots in self.snapshots,
        a network's messages in self.messages, the rows recorded and cycles completed in self.done,
        however it ended."""
        count, cycle, T, ctx = len(desired), self.cycle, self.T, self._ctx
        self.due[:count] = due
        for i, (qd, qd_dot, qd_ddot) in enumerate(desired):
            p = first + i
            cycle.inputs(p, p * T, qd, qd_dot, qd_ddot, self.inputs[i], self.inputs_i[i])
            self.desired[i, :self.n], self.desired[i, self.n:] = qd, qd_dot
        ctx.first, ctx.count = first, count
        self.pending.first, self.pending.finished = first, 0
        self.pending.seq += 1
        if self._net is None:
            return self.block.stepping(lambda: self.fn(ctypes.byref(ctx)))
        self._bus_free[0] = self._model.bus_free  # the bus's state, handed to C and back
        try:
            return self.block.stepping(lambda: self.fn(ctypes.byref(ctx), ctypes.byref(self._net)))
        finally:
            self._model.bus_free = float(self._bus_free[0])

    @property
    def done(self) -> tuple[int, int]:
        """The rows recorded and the cycles completed by the last call, however it ended."""
        return self._ctx.recorded, self._ctx.cycled

    def failed(self, outcome: int) -> None:
        """Raise for a failed FMU call (outcome ≥ 0)."""
        if outcome >= CYCLE:
            self.cycle.failed(outcome - CYCLE)
        else:
            self.block.failed(outcome)
