"""What a run's loop is doing, kept where the process that supervises it can read it even after the
loop has crashed or while it is stuck inside an FMU: the FMU call in progress and the slave tick's
time (written by the loop, in C where the tick is compiled), and the supervisor's stop request.

A call is one int: 0 between FMU calls, else 16 × (FMU index + 1) + the FMI function's number,
the FMU index being 0 for the master and k for module k.
"""
from __future__ import annotations

import ctypes


class Activity(ctypes.Structure):
    """Mirrored by `Activity` in native/tick.c; lives in shared memory under a supervisor."""

    _fields_ = [("requested", ctypes.c_int),  # the supervisor asks the loop to stop after its period
                ("call", ctypes.c_int),  # the FMU call in progress
                ("t", ctypes.c_double)]  # the slave tick in progress, s


def shared(path) -> tuple["Activity", object]:
    """An activity record in the file at path (made the record's size), mapped: what one process
    writes another reads, even after the writer died. Returns (the record, its mapping)."""
    import mmap

    size = ctypes.sizeof(Activity)
    with open(path, "a+b") as f:
        f.truncate(size)
        memory = mmap.mmap(f.fileno(), size)
    return Activity.from_buffer(memory), memory


# the FMI functions a run calls, by the number a call's code carries (FMI 2 name, FMI 3 name)
FUNCTIONS = (("loading its binary",) * 2, ("fmi2Instantiate", "fmi3InstantiateCoSimulation"),
             ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
             ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
             ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"), ("fmi2DoStep", "fmi3DoStep"),
             ("fmi2SetReal", "fmi3SetFloat64"), ("fmi2GetReal", "fmi3GetFloat64"),
             ("fmi2Terminate", "fmi3Terminate"), ("fmi2FreeInstance", "fmi3FreeInstance"))
LOAD, INSTANTIATE, SETUP, ENTER_INIT, EXIT_INIT, DO_STEP, SET, GET, TERMINATE, FREE = range(len(FUNCTIONS))


def call_code(fmu_index: int, function: int) -> int:
    return 16 * (fmu_index + 1) + function


def describe(code: int, fmus: list[tuple[str, str, bool]]) -> str:
    """'in FMU 'module3' (pd.fmu), fmi2DoStep' for a call's code; fmus: (instance name, file name,
    FMI 3?) by FMU index."""
    if code <= 0:
        return "outside any FMU call (in the plant or vdcsim itself)"
    index, function = divmod(code, 16)
    if index > len(fmus):  # a distributed run's Exudyn plant, on its node
        return "in the plant"
    name, file, fmi3 = fmus[index - 1]
    return f"in FMU '{name}' ({file}), {FUNCTIONS[function][int(fmi3)]}"
