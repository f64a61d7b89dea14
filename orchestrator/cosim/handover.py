"""The block of periods a loop runs in C (native.PeriodBlock), kept where the process that supervises
it can read it: a loop that dies inside a block (a foreign FMU's crash, a hang the watchdog ends) has
handed over none of its periods yet, and the supervisor takes the ones it finished from here — the
log then holds every period the loop completed, as where each period is handed over on its own.

The shared memory holds the loop's Activity, then a Pending header, then the block's rows
(recording.PeriodRow, BLOCK of them at most), then each period's plant snapshot (recording.snapshot_width:
whether /plant and /tf are due at its start, and the plant's state there), then, on a network, each
period's messages (network.RECORD × 4n)."""
from __future__ import annotations

import ctypes

import numpy as np

from orchestrator.cosim.monitor import Monitor, State
from orchestrator.cosim.network import DELIVERED, FATES, KINDS, RECORD
from orchestrator.cosim.recording import PeriodRow, snapshot_width
from orchestrator.fmi import ports
from orchestrator.log.runlog import CALL
from orchestrator.process.activity import Activity

# periods a block takes at most: the supervisor hears of the run (its progress, its statistics) at
# least this often (the power flows at 20 Hz and the log's flushes end some blocks sooner); a block's
# Python around its C call is what a C plant's logged loop spends most in: 50 periods a block ran it
# in half the time of 10 (bench/plant_fmu.py), the Exudyn arm's no slower
BLOCK = 50


class Pending(ctypes.Structure):
    """The block as it stands: its number (from 1), its first period, the periods it has finished,
    its rows' width and whether its periods' messages are in the messages (a network's, each period's
    own; else an ideal network's cycles). Mirrored by `Pending` in native/loop.h."""

    _fields_ = [("seq", ctypes.c_int64), ("first", ctypes.c_int64), ("finished", ctypes.c_int), ("width", ctypes.c_int),
                ("messages", ctypes.c_int)]


def width_for(n: int) -> int:
    """The widest row of n modules (every diagnostic read)."""
    return (len(PeriodRow.BLOCKS) + len(ports.DIAGNOSTICS)) * n


def messages_width(n: int) -> int:
    """A period's messages: network.RECORD's fields of its 4n messages."""
    return len(RECORD) * 4 * n


def size(n: int) -> int:
    """Bytes of the shared memory for a run of n modules."""
    return (ctypes.sizeof(Activity) + ctypes.sizeof(Pending)
            + 8 * BLOCK * (width_for(n) + snapshot_width(n) + messages_width(n)))


def attach(buffer, n: int) -> tuple[Activity, Pending, np.ndarray, np.ndarray, np.ndarray]:
    """The Activity, the Pending header, the rows (BLOCK × width_for(n)), the snapshots (BLOCK ×
    snapshot_width(n)) and the messages (BLOCK × messages_width(n)) in a writable buffer of size(n)."""
    activity = Activity.from_buffer(buffer)
    pending = Pending.from_buffer(buffer, ctypes.sizeof(Activity))
    offset = ctypes.sizeof(Activity) + ctypes.sizeof(Pending)
    arrays = []
    for width in (width_for(n), snapshot_width(n), messages_width(n)):
        arrays.append(np.frombuffer(buffer, dtype=float, count=BLOCK * width, offset=offset).reshape(BLOCK, -1))
        offset += arrays[-1].nbytes
    return activity, pending, *arrays


def own(n: int) -> tuple[Pending, np.ndarray, np.ndarray, np.ndarray]:
    """A Pending header, rows, snapshots and messages for a loop that nobody supervises."""
    return Pending(), *(np.zeros((BLOCK, w)) for w in (width_for(n), snapshot_width(n), messages_width(n)))


def salvage(pending: Pending, rows: np.ndarray, snapshots: np.ndarray, messages: np.ndarray, state: State,
            monitor: Monitor, n: int, T: float, log) -> State:
    """After the loop died: the finished periods of a block it had not handed over (its number beyond
    state.block) into the log (log: the supervisor's RunLog, or None) and the statistics; the state
    with them."""
    if pending.seq <= state.block or pending.finished == 0:
        return state
    first, count = pending.first, pending.finished
    done = rows.reshape(-1)[:count * pending.width].reshape(count, pending.width)  # as the block wrote them
    sent = messages[:count] if pending.messages else None
    if log is not None:
        log.apply([(CALL, "rec", "periods", ((first + np.arange(count)) * T, done.tobytes(), first, count,
                                             snapshots[:count].tobytes(), b"" if sent is None else sent.tobytes()))])
    monitor.stats[:] = np.frombuffer(state.stats).reshape(monitor.stats.shape)
    monitor.periods, at = state.periods, PeriodRow(n).at
    for row in done:  # the same updates, in the same order, as the loop's
        q = row[at["q"]]
        monitor.period(q, row[at["qd"]] - q, row[at["tau"]])
    table = np.frombuffer(state.counts, dtype=np.int64).reshape(len(KINDS), len(FATES)).copy()
    if sent is None:
        table[:, DELIVERED] += count * n
    else:  # each message by its kind and fate (RECORD's first and fifth fields)
        fields = sent.reshape(count, len(RECORD), -1)
        np.add.at(table, (fields[:, 0].astype(int), fields[:, RECORD.index("fate")].astype(int)), 1)
    return monitor.state(table, state.wall, pending.seq)
