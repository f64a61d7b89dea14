"""One co-simulation FMU instance (FMI 2.0 or 3.0) driven through fmpy, addressed by variable name.

Every failing call raises FMUError naming the FMU, the function, the simulated time and what the
FMU logged, so a run can stop with a message instead of running on garbage.
"""
from __future__ import annotations

import ctypes
import re
import shutil
import tempfile
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import calloc, extract, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)
from fmpy.fmi3 import FMU3Slave
from fmpy.logging import addLoggerProxy

from orchestrator.fmi.portmap import archive_problem, read_description
from orchestrator.process import activity as act


MESSAGES = 16  # an FMU's log messages kept (the last one names a failure): not all of a chatty FMU's
MESSAGE_CHARS = 2000
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")  # C0 and C1 controls but tab and newline


def _text(message) -> str:
    """An FMU's message as text that is safe on a terminal: its escape sequences (retitle, clear,
    conceal) shown as escapes, not obeyed; at most MESSAGE_CHARS."""
    text = message.decode(errors="replace") if isinstance(message, bytes) else str(message)
    return _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", text[:MESSAGE_CHARS])


# FMI 2 loggers are variadic, which ctypes cannot receive: fmpy's native proxy formats the message and
# calls one Python function, process-wide. Ours lives forever and routes by componentEnvironment.
_MESSAGES2: dict[int, deque] = {}


def _route2(env, instance_name, status, category, message):
    _MESSAGES2.setdefault(env or 0, deque(maxlen=MESSAGES)).append(_text(message))


_LOGGER2 = fmi2CallbackLoggerTYPE(_route2)
_PROXY2 = fmi2CallbackFunctions()
_PROXY2.logger = _LOGGER2
addLoggerProxy(ctypes.byref(_PROXY2))  # _PROXY2.logger is now the native proxy


def _callbacks2(messages: deque, key: int) -> fmi2CallbackFunctions:
    """An FMI 2 instance's callbacks: its messages routed (by key, its componentEnvironment) into
    messages. The structure must outlive the instance."""
    cb = fmi2CallbackFunctions()
    cb.logger = _PROXY2.logger
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = key
    _MESSAGES2[key] = messages
    return cb


@dataclass(frozen=True)
class CFunctions:
    """An FMU's own C functions for values and steps, their argument types as fmpy declared them: the
    fast path calls them on preallocated arrays, here and (compiled) in the run's native loop."""
    set: object
    get: object
    set_int: object
    get_int: object
    step: object

    @classmethod
    def of(cls, dll, fmi3: bool) -> CFunctions:
        names = (("fmi3SetFloat64", "fmi3GetFloat64", "fmi3SetInt64", "fmi3GetInt64", "fmi3DoStep") if fmi3 else
                 ("fmi2SetReal", "fmi2GetReal", "fmi2SetInteger", "fmi2GetInteger", "fmi2DoStep"))
        return cls(*(getattr(dll, name) for name in names))


class FMUError(RuntimeError):
    pass


REAL_TYPES, INTEGER_TYPES = {"Real", "Float64"}, {"Integer", "Int64"}  # what a port can carry


class Block:
    """One type's value references of a port, with preallocated C arrays."""

    __slots__ = ("vrs", "n", "vr", "buf", "view")

    def __init__(self, vrs: list[int], ctype):
        self.vrs, self.n = list(vrs), len(vrs)
        self.vr = (ctypes.c_uint32 * max(self.n, 1))(*self.vrs)
        self.buf = (ctype * max(self.n, 1))()
        self.view = np.ctypeslib.as_array(self.buf)[: self.n]


class Port:
    """A fixed list of value references with preallocated C arrays: the fast path of a co-simulation
    step reads and writes these without building ctypes objects per call. Its values travel as
    float64 in the order given; its Real (Float64) and Integer (FMI 2) / Int64 (FMI 3) variables go
    through their own FMI functions (`integer` None: a port of Reals alone)."""

    __slots__ = ("vrs", "n", "real", "integer", "real_at", "integer_at")

    def __init__(self, vrs: list[int], integer_flags=(), integer_ctype=ctypes.c_int32):
        self.vrs, self.n = list(vrs), len(vrs)
        flags = np.array(list(integer_flags) or [False] * self.n, dtype=bool)
        self.real_at, self.integer_at = np.flatnonzero(~flags), np.flatnonzero(flags)
        self.real = Block([v for v, f in zip(self.vrs, flags) if not f], ctypes.c_double)
        self.integer = Block([v for v, f in zip(self.vrs, flags) if f], integer_ctype) if flags.any() else None


def _needed_to_run(name: str) -> bool:
    """An archive's member that loading and running the FMU needs: not its sources, documentation or
    icons (unpacking the sources was a third of a run's FMU set-up)."""
    return name.split("/", 1)[0] not in ("sources", "documentation", "terminalsAndIcons")


class FMUInstance:
    """into: the folder to unpack the FMU into (its owner removes it; default: a temporary one this
    instance removes when closed). index: the FMU's place in the run (0 the master, k module k), for
    the activity record that names the call in progress (act.Activity; a private one where the run
    is not supervised)."""

    def __init__(self, path: str | Path, instance_name: str, into: Path | None = None,
                 activity: act.Activity | None = None, index: int = 0):
        self.path = Path(path)
        self.name = instance_name
        self.activity = activity if activity is not None else act.Activity()
        self._codes = [act.call_code(index, f) for f in range(len(act.FUNCTIONS))]
        self.messages: deque[str] = deque(maxlen=MESSAGES)
        self.clock = None  # (array, index) holding its time where a batch call advances it
        self.time = 0.0
        why = archive_problem(self.path)  # not a file, not a zip, too large to unpack: before a byte is written
        if why is not None:
            raise FMUError(f"FMU '{instance_name}' ({self.path}): {why}")
        try:
            self.md = read_description(self.path)
        except Exception as exc:
            raise FMUError(f"FMU '{instance_name}' ({self.path}): cannot read its modelDescription.xml: {exc}") from None
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.fmi3 = self.md.fmiVersion.startswith("3")
        if self.md.coSimulation is None:
            raise FMUError(f"FMU '{instance_name}' ({self.path.name}) is not a co-simulation FMU")
        self._own = into is None
        self.unzipdir = tempfile.mkdtemp(prefix="vdcsim-fmu-") if self._own else str(into)
        try:
            self._load()
        except BaseException:
            self._remove_unpacked()
            raise

    def _load(self) -> None:
        cls = FMU3Slave if self.fmi3 else FMU2Slave
        try:
            extract(str(self.path), unzipdir=self.unzipdir, include=_needed_to_run)
            self.activity.call = self._codes[act.LOAD]  # a library's constructors run as it loads
            self.fmu = cls(guid=self.md.guid, unzipDirectory=self.unzipdir,
                           modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=self.name)
        except Exception as exc:  # no binary for this platform, a library that does not load, missing symbols
            raise FMUError(f"FMU '{self.name}' ({self.path.name}): cannot load its binary: {exc}") from None
        finally:
            self.activity.call = 0
        if self.fmi3:
            self._call("instantiate", lambda: self.fmu.instantiate(logMessage=self._log3), act.INSTANTIATE)
        else:
            self._cb = _callbacks2(self.messages, id(self))
            self._call("instantiate", lambda: self.fmu.instantiate(callbacks=self._cb), act.INSTANTIATE)
        self.c = CFunctions.of(self.fmu.dll, self.fmi3)
        if self.fmi3:
            self._step_out = [ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()]
            self._step_refs = [ctypes.byref(x) for x in self._step_out]

    def _log3(self, env, status, category, message):
        self.messages.append(_text(message))

    def _call(self, what: str, fn, function: int):
        self.activity.call = self._codes[function]
        try:
            return fn()
        except Exception as exc:  # fmpy raises on any status above warning
            detail = self.messages[-1] if self.messages else str(exc)
            raise FMUError(f"FMU '{self.name}' ({self.path.name}): {what} failed at t = {self.time:.9g} s: {detail}") \
                from None
        finally:
            self.activity.call = 0

    @property
    def time(self) -> float:
        """Where the FMU is: the end of its last step."""
        return self._time if self.clock is None else float(self.clock[0][self.clock[1]])

    @time.setter
    def time(self, t: float) -> None:
        self._time = t
        if self.clock is not None:
            self.clock[0][self.clock[1]] = t

    def vrs(self, names) -> list[int]:
        missing = [n for n in names if n not in self.variables]
        if missing:
            raise FMUError(f"FMU '{self.name}' ({self.path.name}) has no variable {missing[0]!r}")
        return [self.variables[n].valueReference for n in names]

    def initialize(self, parameters: dict[str, float], start_time: float = 0.0) -> None:
        self.time = start_time
        if self.fmi3:
            self._call("enterInitializationMode", lambda: self.fmu.enterInitializationMode(startTime=start_time),
                       act.ENTER_INIT)
        else:
            self._call("setupExperiment", lambda: self.fmu.setupExperiment(startTime=start_time), act.SETUP)
            self._call("enterInitializationMode", self.fmu.enterInitializationMode, act.ENTER_INIT)
        if parameters:
            self.set(list(parameters), list(parameters.values()))
        self._call("exitInitializationMode", self.fmu.exitInitializationMode, act.EXIT_INIT)

    def set(self, names_or_vrs, values) -> None:
        self.write(self.port(names_or_vrs), values)

    def get(self, names_or_vrs) -> np.ndarray:
        return self.read(self.port(names_or_vrs))

    def do_step(self, t: float, h: float) -> None:
        self._call("doStep", lambda: self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h),
                   act.DO_STEP)
        self.time = t + h

    # -- the fast path: the same C calls through preallocated arrays ------------------------------
    def port(self, names_or_vrs) -> Port:
        if names_or_vrs and isinstance(names_or_vrs[0], str):
            names = list(names_or_vrs)
            vrs = self.vrs(names)
        else:  # a value reference the description lacks goes to the FMU as a Real: it answers for it
            vrs = list(names_or_vrs)
            by_vr = {v.valueReference: v.name for v in self.md.modelVariables}
            names = [by_vr.get(vr) for vr in vrs]
        kinds = [self.variables[nm].type if nm is not None else "Real" for nm in names]
        odd = [(nm, k) for nm, k in zip(names, kinds) if k not in REAL_TYPES | INTEGER_TYPES]
        if odd:
            raise FMUError(f"FMU '{self.name}' ({self.path.name}): variable '{odd[0][0]}' is of type {odd[0][1]}; "
                           "vdcsim's ports carry Real/Float64 and Integer/Int64 variables")
        return Port(vrs, [k in INTEGER_TYPES for k in kinds], ctypes.c_int64 if self.fmi3 else ctypes.c_int32)

    def non_finite(self, output: str, value: float):
        """A controller's output that cannot act on a plant: named here, not blamed on the arm."""
        raise FMUError(f"FMU '{self.name}' ({self.path.name}): its {output} is {value} at t = {self.time:.9g} s; "
                       "the plant is not given it")

    def _failed(self, what: str):
        detail = self.messages[-1] if self.messages else "the FMU returned an error"
        raise FMUError(f"FMU '{self.name}' ({self.path.name}): {what} failed at t = {self.time:.9g} s: {detail}")

    def _transfer(self, fn, block: Block, what: str) -> None:
        c, a = self.fmu.component, self.activity
        a.call = self._codes[act.SET if what.startswith("set") else act.GET]
        status = fn(c, block.vr, block.n, block.buf, block.n) if self.fmi3 else fn(c, block.vr, block.n, block.buf)
        a.call = 0
        if status > 1:
            self._failed(what)

    def write(self, port: Port, values) -> None:
        real = port.real
        if port.integer is None:  # the fast path: Reals alone, one C call
            real.view[:] = values
        else:
            values = np.asarray(values, dtype=float)
            counts = values[port.integer_at]
            if not np.array_equal(counts, np.round(counts)):
                raise FMUError(f"FMU '{self.name}' ({self.path.name}): an Integer variable given {counts} at "
                               f"t = {self.time:.9g} s")
            real.view[:], port.integer.view[:] = values[port.real_at], counts
            self._transfer(self.c.set_int, port.integer, "setInt64" if self.fmi3 else "setInteger")
        if real.n:
            self._transfer(self.c.set, real, "setFloat64" if self.fmi3 else "setReal")

    def read(self, port: Port) -> np.ndarray:
        real = port.real
        if real.n:
            self._transfer(self.c.get, real, "getFloat64" if self.fmi3 else "getReal")
        if port.integer is None:
            return real.view.copy()
        self._transfer(self.c.get_int, port.integer, "getInt64" if self.fmi3 else "getInteger")
        out = np.empty(port.n)
        out[port.real_at], out[port.integer_at] = real.view, port.integer.view
        return out

    def step(self, t: float, h: float) -> None:
        a = self.activity
        a.call = self._codes[act.DO_STEP]
        status = (self.c.step(self.fmu.component, t, h, True, *self._step_refs) if self.fmi3
                  else self.c.step(self.fmu.component, t, h, True))
        a.call = 0
        if status > 1:
            self._failed("doStep")
        self.time = t + h

    def close(self) -> None:
        a = self.activity
        a.call = self._codes[act.TERMINATE]
        try:
            self.fmu.terminate()
        except Exception:
            pass
        a.call = self._codes[act.FREE]
        self.fmu.freeInstance()
        a.call = 0
        _MESSAGES2.pop(id(self), None)
        self._remove_unpacked()

    def __enter__(self) -> "FMUInstance":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _remove_unpacked(self) -> None:
        if self._own:
            shutil.rmtree(self.unzipdir, ignore_errors=True)
