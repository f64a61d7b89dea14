"""The block of periods a loop runs in C (native.PeriodBlock), kept where the process that supervises
it can read it: a loop that dies inside a block (a foreign FMU's crash, a hang the watchdog ends) has
handed over none of its periods yet, and the supervisor takes the ones it finished from here — the
log then holds every period the loop completed, as where each period is handed over on its own.

The shared memory holds the loop's Activity, then a Pending header, then the block's rows
(recording.PeriodRow, BLOCK of them at most), then each period's plant snapshot (recording.snapshot_width:
whether /plant and /tf are due at its start, and the plant's state there)."""
from __future__ import annotations

import ctypes

import numpy as np

from orchestrator.cosim.monitor import Monitor, State
from orchestrator.cosim.network import DELIVERED, FATES, KINDS
from orchestrator.cosim.recording import PeriodRow, snapshot_width
from orchestrator.fmi import ports
from orchestrator.log.runlog import CALL
from orchestrator.process.activity import Activity

# periods a block takes at most: the supervisor hears of the run (its progress, its statistics) at
# least this often (the power flows at 20 Hz and the log's flushes end some blocks sooner; longer blocks measured no faster)
BLOCK = 10


class Pending(ctypes.Structure):
    """The block as it stands: its number (from 1), its first period, the periods it has finished and
    its rows' width. Mirrored by `Pending` in native/loop.c."""

    _fields_ = [("seq", ctypes.c_int64), ("first", ctypes.c_int64), ("finished", ctypes.c_int), ("width", ctypes.c_int)]


def width_for(n: int) -> int:
    """The widest row of n modules (every diagnostic read)."""
    return (len(PeriodRow.BLOCKS) + len(ports.DIAGNOSTICS)) * n


def size(n: int) -> int:
    """Bytes of the shared memory for a run of n modules."""
    return ctypes.sizeof(Activity) + ctypes.sizeof(Pending) + 8 * BLOCK * (width_for(n) + snapshot_width(n))


def attach(buffer, n: int) -> tuple[Activity, Pending, np.ndarray, np.ndarray]:
    """The Activity, the Pending header, the rows (BLOCK × width_for(n)) and the snapshots (BLOCK ×
    snapshot_width(n)) in a writable buffer of size(n)."""
    activity = Activity.from_buffer(buffer)
    pending = Pending.from_buffer(buffer, ctypes.sizeof(Activity))
    offset = ctypes.sizeof(Activity) + ctypes.sizeof(Pending)
    rows = np.frombuffer(buffer, dtype=float, count=BLOCK * width_for(n), offset=offset).reshape(BLOCK, -1)
    snapshots = np.frombuffer(buffer, dtype=float, count=BLOCK * snapshot_width(n),
                              offset=offset + rows.nbytes).reshape(BLOCK, -1)
    return activity, pending, rows, snapshots


def own(n: int) -> tuple[Pending, np.ndarray, np.ndarray]:
    """A Pending header, rows and snapshots for a loop that nobody supervises."""
    return Pending(), np.zeros((BLOCK, width_for(n))), np.zeros((BLOCK, snapshot_width(n)))


def salvage(pending: Pending, rows: np.ndarray, snapshots: np.ndarray, state: State, monitor: Monitor, n: int,
            T: float, log) -> State:
    """After the loop died: the finished periods of a block it had not handed over (its number beyond
    state.block) into the log (log: the supervisor's RunLog, or None) and the statistics; the state
    with them."""
    if pending.seq <= state.block or pending.finished == 0:
        return state
    first, count = pending.first, pending.finished
    done = rows.reshape(-1)[:count * pending.width].reshape(count, pending.width)  # as the block wrote them
    if log is not None:
        log.apply([(CALL, "rec", "periods", ((first + np.arange(count)) * T, done.tobytes(), first, count,
                                             snapshots[:count].tobytes()))])
    monitor.stats[:] = np.frombuffer(state.stats).reshape(monitor.stats.shape)
    monitor.periods, at = state.periods, PeriodRow(n).at
    for row in done:  # the same updates, in the same order, as the loop's
        q = row[at["q"]]
        monitor.period(q, row[at["qd"]] - q, row[at["tau"]])
    table = np.frombuffer(state.counts, dtype=np.int64).reshape(len(KINDS), len(FATES)).copy()
    table[:, DELIVERED] += count * n
    return monitor.state(table, state.wall, pending.seq)
