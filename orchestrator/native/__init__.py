"""Compiled helpers of the co-simulation loop, built with the system's C compiler on first use."""
from __future__ import annotations

import ctypes
import hashlib
import shutil
import subprocess
import uuid
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def _library(cache: Path) -> ctypes.CDLL | None:
    """tick.c compiled into cache (once per source version); None without a C compiler."""
    src = HERE / "tick.c"
    lib = cache / f"vdcsim_tick_{hashlib.sha256(src.read_bytes()).hexdigest()[:12]}.so"
    if not lib.exists():
        cc = shutil.which("cc") or shutil.which("gcc")
        if not cc:
            return None
        cache.mkdir(parents=True, exist_ok=True)
        staged = cache / f".{lib.name}.{uuid.uuid4().hex}"
        res = subprocess.run([cc, "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror", "-o",
                              str(staged), str(src)], capture_output=True, text=True)
        if res.returncode != 0:
            return None
        staged.replace(lib)
    return ctypes.CDLL(str(lib))


def _function(cache: Path, name: str):
    """One entry point of tick.c, returning int (the failed call's index, or -1)."""
    lib = _library(cache)
    if lib is None:
        raise OSError(f"no C compiler to build {name}")
    fn = getattr(lib, name)
    fn.restype = ctypes.c_int
    return fn


class _Tick(ctypes.Structure):
    _P = ctypes.POINTER(ctypes.c_void_p)
    _fields_ = [("fmi", ctypes.c_int), ("n", ctypes.c_int), ("comp", _P), ("step", _P), ("set", _P), ("get", _P),
                ("times", ctypes.POINTER(ctypes.c_double)), ("vr_sensors", ctypes.POINTER(ctypes.c_uint)),
                ("sensors", ctypes.POINTER(ctypes.c_double)), ("vr_tau", ctypes.POINTER(ctypes.c_uint)),
                ("tau", ctypes.POINTER(ctypes.c_double))]


class BatchTick:
    """One C call per slave tick for every module: step to t, set sensors, read τ. It works on the
    caller's arrays in place: sensors (n×2, read), times and tau (n, written)."""

    def __init__(self, fmus, sensor_ports, tau_ports, sensors: np.ndarray, times: np.ndarray, tau: np.ndarray,
                 cache: Path):
        fn = _function(cache, "vdcsim_tick")
        fn.argtypes = [ctypes.POINTER(_Tick), ctypes.c_double]
        self.fmus, n = fmus, len(fmus)
        assert sensors.shape == (n, 2) and sensors.flags.c_contiguous and times.size == tau.size == n
        ptr = ctypes.c_void_p
        self._keep = [(ptr * n)(*[f.fmu.component for f in fmus]),
                      (ptr * n)(*[ctypes.cast(f._raw_step, ptr) for f in fmus]),
                      (ptr * n)(*[ctypes.cast(f._raw_set, ptr) for f in fmus]),
                      (ptr * n)(*[ctypes.cast(f._raw_get, ptr) for f in fmus]),
                      (ctypes.c_uint * (2 * n))(*[v for p in sensor_ports for v in p.vrs]),
                      (ctypes.c_uint * n)(*[p.vrs[0] for p in tau_ports]), sensors, times, tau]
        comp, step, set_, get, vr_sensors, vr_tau = self._keep[:6]
        d = ctypes.POINTER(ctypes.c_double)
        self._ctx = ctypes.pointer(_Tick(3 if fmus[0].fmi3 else 2, n, comp, step, set_, get, times.ctypes.data_as(d),
                                         vr_sensors, sensors.ctypes.data_as(d), vr_tau, tau.ctypes.data_as(d)))
        self.times = times
        self.fn = fn
        for k, f in enumerate(fmus):
            f.clock = (times, k)  # their time is the array's, which the C side advances

    def __call__(self, t: float) -> None:
        """Writes τ into the array given at construction."""
        failed = self.fn(self._ctx, t)
        if failed >= 0:
            k, what = divmod(failed, 3)
            self.fmus[k]._failed(("doStep", "setReal", "getReal")[what])


class BatchCycle:
    """The A–D exchange of an ideal network at a period start in one C call (vdcsim_cycle), with
    every module's A and, where ports_diag is given, its diagnostics read first."""

    def __init__(self, master, modules, m_ports: dict, ports_A, ports_diag, ports_B, ports_C, ports_D, ports_tau,
                 cache: Path):
        self.fn = _function(cache, "vdcsim_cycle")
        n = len(modules)
        self.master, self.modules, self.n = master, modules, n
        ptr = ctypes.c_void_p
        d = ctypes.POINTER(ctypes.c_double)

        def u(vrs):
            return (ctypes.c_uint * max(len(vrs), 1))(*vrs)

        nd = ports_diag.n if ports_diag is not None else 0
        self.nB, self.nC = ports_B.n, ports_C.n
        self.A, self.diag, self.B = np.zeros((n, 2)), np.zeros((n, max(nd, 1))), np.zeros((n, self.nB))
        self.C, self.D, self.tau = np.zeros((n, self.nC)), np.zeros(n), np.zeros(n)
        self.cycle = np.zeros(m_ports["cycle"].n)
        self._args = (
            ctypes.c_int(3 if master.fmi3 else 2), ctypes.c_int(n), ctypes.c_int(self.nB), ctypes.c_int(self.nC),
            ctypes.c_int(nd), ptr(master.fmu.component), ctypes.cast(master._raw_set, ptr),
            ctypes.cast(master._raw_get, ptr),
            (ptr * n)(*[m.fmu.component for m in modules]), (ptr * n)(*[ctypes.cast(m._raw_set, ptr) for m in modules]),
            (ptr * n)(*[ctypes.cast(m._raw_get, ptr) for m in modules]),
            u(m_ports["A"]), u(m_ports["cycle"].vrs), ctypes.c_int(m_ports["cycle"].n), u(m_ports["B"]),
            u(m_ports["C"]), u(m_ports["D"]), u(ports_A.vrs), u(ports_diag.vrs if nd else []), u(ports_B.vrs),
            u(ports_C.vrs), u(ports_D.vrs), u(ports_tau.vrs), self.A.ctypes.data_as(d), self.diag.ctypes.data_as(d),
            self.cycle.ctypes.data_as(d), self.B.ctypes.data_as(d), self.C.ctypes.data_as(d),
            self.D.ctypes.data_as(d), self.tau.ctypes.data_as(d))

    def __call__(self, p: int, t0: float, qd, qd_dot, qd_ddot) -> None:
        """The cycle's inputs (seq p + 1, t0, the trajectory) in; self.A, .diag, .B, .C, .D, .tau out."""
        n, cycle = self.n, self.cycle
        cycle[0], cycle[1] = p + 1, t0
        cycle[2:2 + n], cycle[2 + n:2 + 2 * n], cycle[2 + 2 * n:] = qd, qd_dot, qd_ddot
        failed = self.fn(*self._args)
        if failed >= 0:
            if failed < 5:
                self.master._failed(("setReal A", "setReal cycle", "getReal B", "setReal C", "getReal D")[failed])
            k, what = divmod(failed - 5, 6)
            self.modules[k]._failed(("getReal A", "getReal diagnostics", "setReal B", "getReal C", "setReal D",
                                     "getReal tau")[what])
