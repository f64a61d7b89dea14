"""Supervised runs: the loop in a process of its own, watched by the process the user started.

The supervisor writes the log. The loop hands it each period's records as one batch (with the
run's statistics so far), or a block's where periods run in C, whose rows in flight the supervisor
reads from shared memory (handover.py); so whatever happens to the loop — a signal such as SIGSEGV
or SIGABRT inside a foreign FMU, an exit() there, the out-of-memory killer, a call that never
returns — the supervisor finishes the file with every period the loop completed and a summary saying
why it stopped, naming the FMU call in progress (activity.py) and the simulated time.

- A watchdog ends a loop that makes no progress for `watchdog.timeout` s of wall time: hands over
  nothing, starts no slave tick and no FMU call (the activity record, written by the loop).
- SIGINT, SIGTERM, SIGHUP and SIGQUIT ask the loop to stop after its period; a loop that cannot (stuck in C) is
  ended after GRACE s, and a second signal ends it at once. The loop ignores them: a
  terminal's Ctrl-C reaches the whole process group, and the supervisor decides.
- The loop dies with the supervisor (Linux: PR_SET_PDEATHSIG), so a killed run leaves no orphan,
  and is the first process the out-of-memory killer takes (oom_score_adj 1000).
"""
from __future__ import annotations

import fcntl
import json
import mmap
import os
import pickle
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from collections import deque
from pathlib import Path

import numpy as np

from orchestrator.cosim import handover, native
from orchestrator.cosim.monitor import Monitor, RunFailed, Summary, empty_state, summary_of
from orchestrator.cosim.nodes import helpers_dir, instances
from orchestrator.log.runlog import LogWriterFailed, RunLog
from orchestrator.process import interrupts
from orchestrator.process.activity import Activity, describe
from orchestrator.process.lifetime import die_with_parent

GRACE = 0.5  # s a stop request gives the loop to finish its period
EXIT_GRACE = 2.0  # s from the pipe's end to the loop's exit before it counts as alive without its pipe
POLL = 0.05  # s between looks at the loop while it hands over nothing
DRAIN = 0.002  # s between looks at the pipe (its buffer holds far more than the loop writes meanwhile)
PIPE_SIZE = 1 << 20  # bytes of the pipe's buffer, where the system lets it be set (Linux)
# bytes of the loop's batches the supervisor takes off the pipe ahead of the writer: a C plant's 2 s
# paper run hands over 2.5 MB; what a killed supervisor loses of them stays near a second of writing
BACKLOG = 16 << 20
PROGRESS_INTERVAL = 0.2  # s of wall time between progress reports
END = "end"  # the loop's last message: (END, outcome, message, summary)
DONE, FAILED, INTERRUPTED = "done", "failed", "interrupted"


class Reports:
    """progress(t, wall) a few times a second of wall time (now), wall being the loop's own time (as
    its summary counts it): a progress bar costs ~100 µs a call."""

    def __init__(self, progress):
        self.progress, self.next = progress, -np.inf

    def __call__(self, t: float, wall: float, now: float, last: bool = False) -> None:
        if last or now >= self.next:
            self.progress(t, wall)
            self.next = now + PROGRESS_INTERVAL


def _first_for_the_oom_killer() -> None:
    """The loop is the process the system's out-of-memory killer takes first (Linux), so that an
    FMU that eats the memory ends its loop, not the supervisor that must finish the log."""
    try:
        with open("/proc/self/oom_score_adj", "w") as f:
            f.write("1000")
    except OSError:
        pass


class Uplink:
    """The loop's end of the pipe: one length-prefixed message per send."""

    def __init__(self, fd: int):
        self.fd = fd

    def send_bytes(self, data: bytes) -> None:
        head = len(data).to_bytes(8, "little")
        sent = os.writev(self.fd, [head, data])
        if sent < len(head) + len(data):  # a pipe takes a large write in parts
            rest = memoryview(head + data)[sent:]
            while rest:
                rest = rest[os.write(self.fd, rest):]


class Downlink:
    """The supervisor's end: poll(timeout) until a message is at hand, recv_bytes() (EOFError once
    the loop's end is closed). It looks at the pipe every DRAIN s and takes all it holds, rather
    than waiting on it: a write that wakes a waiting reader costs the loop ~7 µs, every period. It
    takes the pipe's batches at every poll, up to BACKLOG bytes ahead of the writer, so that a loop
    faster than the writer (a C plant's) does not wait on it once the pipe's buffer is full."""

    def __init__(self, fd: int):
        self.fd, self.ready, self.tail, self.eof, self.backlog = fd, deque(), b"", False, 0
        os.set_blocking(fd, False)

    def _drain(self) -> None:
        chunks = [self.tail]
        while self.backlog + sum(map(len, chunks)) < BACKLOG:
            try:
                chunk = os.read(self.fd, 1 << 20)
            except BlockingIOError:
                break
            if not chunk:
                self.eof = True
                break
            chunks.append(chunk)
        data, at = b"".join(chunks), 0
        while len(data) - at >= 8 and len(data) - at - 8 >= (n := int.from_bytes(data[at:at + 8], "little")):
            self.ready.append(data[at + 8:at + 8 + n])
            self.backlog += n
            at += 8 + n
        self.tail = data[at:]

    def poll(self, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while True:
            self._drain()
            left = deadline - time.monotonic()
            if self.ready or self.eof or left <= 0:
                break
            time.sleep(min(DRAIN, left))
        return bool(self.ready) or self.eof

    def recv_bytes(self) -> bytes:
        if self.ready:
            self.backlog -= len(self.ready[0])
            return self.ready.popleft()
        raise EOFError


def _loop(sc, robot, fmu_dir, out: Path, scratch: str, plan, uplink: Uplink, activity: Activity, shared) -> None:
    """The child process: the co-simulation, its log handed over batch by batch, then its outcome.
    plan: where a distributed run's federation meets (federation.hub.Plan; this process is its
    network federate), or None."""
    from orchestrator.cosim.loop import CoSimulation
    from orchestrator.fmi.fmu import FMUError

    for sig in interrupts.SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    die_with_parent()
    _first_for_the_oom_killer()
    log = RunLog(out, sc.logging.flush_interval, uplink=uplink)
    sim, hub, outcome, message = None, None, FAILED, ""
    try:
        if plan is not None:
            from orchestrator.federation.hub import Hub

            hub = Hub(plan, sc, robot, activity, fmu_dir)
            log.metadata("federation", hub.metadata())
        sim = CoSimulation(sc, robot, log=log, fmu_dir=fmu_dir, activity=activity, scratch=scratch,
                           record=out is not None, shared=shared, federation=hub)
        sim.run()
        outcome = DONE
    except KeyboardInterrupt:  # the supervisor's stop request, at the end of a period
        outcome = INTERRUPTED
    except (FMUError, RunFailed, ValueError, ConnectionError) as exc:
        message = str(exc)
    except LogWriterFailed:
        return  # the supervisor is gone: nobody to tell
    except MemoryError:
        message = f"out of memory at t = {activity.t:.6g} s"
    except Exception as exc:  # noqa: BLE001 - a bug of vdcsim's: its traceback, then the same clean end
        traceback.print_exc()
        message = f"internal error: {type(exc).__name__}: {exc} (its traceback is above)"
    summary = getattr(sim, "summary", None)
    if sim is not None:
        sim.close()  # the FMUs' terminate and free: foreign code too, still watched
    if hub is not None:
        log.metadata("federation_timing", hub.timing())
        hub.close()
    log.close()
    uplink.send_bytes(pickle.dumps((END, outcome, message, summary), protocol=pickle.HIGHEST_PROTOCOL))


class _Forked:
    """A forked loop, with the part of subprocess.Popen's interface the supervisor uses."""

    def __init__(self, pid: int):
        self.pid, self.returncode = pid, None

    def poll(self) -> int | None:
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self) -> int:
        if self.returncode is None:
            self.returncode = os.waitstatus_to_exitcode(os.waitpid(self.pid, 0)[1])
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            os.kill(self.pid, signal.SIGKILL)
        _end_group(self.pid)


def _end_group(pid: int) -> None:
    """Every process left in a loop's process group (what its FMUs started) ends with the run, also
    one that ignores SIGTERM and holds the run's output open. One that made a session of its own
    has left the group, as it would leave any."""
    try:
        os.killpg(pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass  # none left


def _fork_loop(args: tuple, uplink: int, shared: int, close: tuple = ()) -> int:
    """The loop in a forked child of this (single-threaded) process, which closes the descriptors
    close first; its pid."""
    pid = os.fork()
    if pid == 0:
        os.setpgid(0, 0)  # a group of its own: what its FMUs start is ended with it (_end_group)
        for fd in close:
            os.close(fd)
        code = 0
        try:
            _child(args, uplink, shared)
        except BaseException:  # noqa: BLE001 - never back into the parent's code
            traceback.print_exc()
            code = 1
        os._exit(code)
    return pid


def _start(args: tuple, uplink: int, shared: int):
    """The loop's process: forked where this process has one thread (the CLI: it starts at once,
    with everything imported); else (a Dask worker's thread, where a fork is not safe) forked by
    this process's loop server."""
    if threading.active_count() == 1:
        return _Forked(_fork_loop(args, uplink, shared))
    return _LoopServer.start(args, uplink, shared)


def _exactly(sock: socket.socket, n: int) -> bytes:
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise EOFError
        data += chunk
    return data


class _Served:
    """A loop forked by the loop server, with the part of subprocess.Popen's interface the
    supervisor uses: its reaper sends its pid, then its exit status (8 bytes each)."""

    def __init__(self, reply: socket.socket):
        self.reply, self.returncode = reply, None
        reply.settimeout(60)  # a reaper forks at once: a server that cannot is an error, not a hang
        self.pid = int.from_bytes(_exactly(reply, 8), "little", signed=True)

    def _status(self, block: bool) -> None:
        self.reply.setblocking(block)
        try:
            self.returncode = int.from_bytes(_exactly(self.reply, 8), "little", signed=True)
            self.reply.close()
        except BlockingIOError:
            pass

    def poll(self) -> int | None:
        if self.returncode is None:
            self._status(block=False)
        return self.returncode

    def wait(self) -> int:
        if self.returncode is None:
            self._status(block=True)
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


class _LoopServer:
    """A fresh interpreter, started once per process that has threads, which forks the loops from
    its one thread with everything imported (a fresh interpreter per run would cost ~0.6 s). A
    request is the loop's arguments and three descriptors: the pipe's writing end, the activity
    record's file and a socket for the replies. For each, a reaper is forked, which forks the loop,
    sends its pid, waits for it and sends its exit status. The server ends when this process does
    (its end of the socket closes)."""

    lock = threading.Lock()
    proc = sock = None

    @classmethod
    def running(cls) -> socket.socket:
        """The server's socket, the server started where it is not running (call with the lock held)."""
        if cls.proc is None or cls.proc.poll() is not None:
            ours, server = socket.socketpair()
            # a process group of its own: a terminal's Ctrl-C is the supervisors' to act on, not
            # the server's (it ends with this process all the same: its socket closes)
            cls.proc = subprocess.Popen([sys.executable, "-m", __spec__.name, str(server.fileno())],
                                        pass_fds=(server.fileno(),), process_group=0)
            server.close()
            cls.sock = ours
        return cls.sock

    @classmethod
    def start(cls, args: tuple, uplink: int, shared: int) -> _Served:
        data = pickle.dumps(args, protocol=pickle.HIGHEST_PROTOCOL)
        mine, theirs = socket.socketpair()
        with cls.lock:
            socket.send_fds(cls.running(), [len(data).to_bytes(8, "little"), data], [uplink, shared, theirs.fileno()])
        theirs.close()
        return _Served(mine)


def start_loop_server() -> None:
    """Start this process's loop server now (a sweep's worker, as it starts: its imports then overlap the
    cluster's start instead of delaying the first run); runs start it themselves where it is not running."""
    with _LoopServer.lock:
        _LoopServer.running()


def _read_descriptions(sc, robot, fmu_dir) -> None:
    """The run's FMUs' model descriptions parsed here, once per file, for every loop forked from here
    to find (~30 ms an FMU in each loop otherwise). A file that cannot be read is left to the loop,
    whose set-up says so as the run's failure."""
    from orchestrator.fmi.fmu_cache import fmu_paths
    from orchestrator.fmi.portmap import read_description

    try:
        for _, path in instances(sc, robot.n, fmu_paths(sc, robot.n, fmu_dir)):
            read_description(path)
    except Exception:  # noqa: BLE001 - the loop meets the same problem and reports it
        pass


def _serve(sock: socket.socket) -> None:
    """The loop server's own loop (see _LoopServer)."""
    from orchestrator.cosim import loop as cosim  # noqa: F401 - imported once here, not in each loop

    signal.signal(signal.SIGCHLD, signal.SIG_IGN)  # the reapers are reaped by the system
    for sig in interrupts.SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    while True:
        try:
            head, fds, _, _ = socket.recv_fds(sock, 8, 3)
        except OSError:
            return
        if len(head) < 8:
            return  # the process it serves has ended
        args = pickle.loads(_exactly(sock, int.from_bytes(head, "little")))
        uplink, shared, reply = fds
        _read_descriptions(*args[:3])
        if os.fork() == 0:  # the reaper
            sock.close()
            signal.signal(signal.SIGCHLD, signal.SIG_DFL)
            die_with_parent()
            pid = _fork_loop(args, uplink, shared, close=(reply,))
            os.close(uplink)  # the loop holds the only writing end
            os.close(shared)
            out = socket.socket(fileno=reply)
            out.sendall(pid.to_bytes(8, "little", signed=True))
            os.waitid(os.P_PID, pid, os.WEXITED | os.WNOWAIT)  # ended, not yet reaped: its pid is not reused
            _end_group(pid)
            code = os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])
            out.sendall(code.to_bytes(8, "little", signed=True))
            os._exit(0)
        for fd in fds:
            os.close(fd)


def _child(args: tuple, uplink: int, shared: int) -> None:
    n = args[1].n
    activity, *block = handover.attach(mmap.mmap(shared, handover.size(n)), n)
    _loop(*args, Uplink(uplink), activity, tuple(block))


def _death(exitcode: int) -> str:
    if exitcode < 0:
        sig = signal.Signals(-exitcode)
        oom = " (as the system's out-of-memory killer does)" if sig == signal.SIGKILL else ""
        return f"was killed by {sig.name} ({signal.strsignal(sig)}){oom}"
    return f"exited with status {exitcode} before its end (an exit() call?)" if exitcode == 0 else \
        f"exited with status {exitcode} before its end (an exit() call, or the error printed above)"


SCRATCH = "vdcsim-run-"  # + the supervisor's pid: the folder its loop unpacks the FMUs into


def _remove_stale_scratch() -> None:
    """The FMU folders of runs whose supervisor was killed (kill -9 leaves no chance to clean up):
    ours, named after a process that no longer exists. A run removes its own however else it ends."""
    import shutil

    root = Path(tempfile.gettempdir())
    for folder in root.glob(f"{SCRATCH}*-*"):
        pid = folder.name[len(SCRATCH):].split("-", 1)[0]
        try:
            if not pid.isdigit() or folder.stat().st_uid != os.getuid():
                continue
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(folder, ignore_errors=True)
        except OSError:
            continue  # alive (another user's process), or gone meanwhile


class Supervisor:
    """One supervised run: run() starts the loop and watches it until it has ended, one way or
    another. fmus: (instance name, file) of every FMU by its index (nodes.instances); log: where
    the records go (None: a run without a file, whose loop hands over its statistics alone)."""

    def __init__(self, sc, robot, log: RunLog, fmus: list[tuple[str, Path]], fmu_dir=None, progress=None,
                 federation=None):
        from orchestrator.fmi.portmap import fmi_version

        self.sc, self.robot, self.log, self.fmu_dir = sc, robot, log, fmu_dir
        self.federation = federation  # a distributed run's processes here (federation.launch.Federation)
        self.progress, self.timeout = progress, sc.watchdog.timeout
        # what a failure's message names, read now: an FMU file may be gone by then
        self.named = [(name, path.name, fmi_version(path).startswith("3")) for name, path in fmus]
        self.state = empty_state(robot.n)

    def run(self) -> Summary:
        """The loop's summary; raises RunFailed (with .summary) for a loop that failed or was ended,
        KeyboardInterrupt for one that stopped at a stop request. The summary is in the log either way."""
        # the activity record and the block of periods in flight (handover.py), mapped by both
        # processes; the folder the loop unpacks its FMUs into, removed here however the loop ends
        n = self.robot.n
        _remove_stale_scratch()
        native.build(helpers_dir(self.fmu_dir))  # before the watchdog times the loop's set-up
        with tempfile.TemporaryFile() as shared, tempfile.TemporaryDirectory(prefix=f"{SCRATCH}{os.getpid()}-") as \
                scratch:
            shared.truncate(handover.size(n))
            memory = mmap.mmap(shared.fileno(), handover.size(n))
            self.activity, pending, rows, snapshots, messages = handover.attach(memory, n)
            r, w = os.pipe()
            if hasattr(fcntl, "F_SETPIPE_SZ"):
                try:
                    fcntl.fcntl(w, fcntl.F_SETPIPE_SZ, PIPE_SIZE)
                except OSError:
                    pass  # a system limit below it: the default buffer, the loop waits more often
            self.proc = None
            try:
                out = self.log.path if self.log is not None else None
                plan = self.federation.plan if self.federation else None
                self.proc = _start((self.sc, self.robot, self.fmu_dir, out, scratch, plan), w, shared.fileno())
                os.close(w)  # the loop holds the only writing end: its death is this end's EOF
                w = None
                outcome, message, summary = self._watch(Downlink(r))
                if summary is None:  # the loop died or was ended: the periods it finished in C, too,
                    self.proc.kill()  # read once it can write no more
                    self.proc.wait()
                    monitor = Monitor(self.robot, self.sc.divergence.max_error, self.sc.T)
                    self.state = handover.salvage(pending, rows, snapshots, messages, self.state, monitor, n,
                                                  self.sc.T, self.log)
            finally:
                if self.proc is not None:
                    self.proc.kill()  # the loop, if still there, and whatever it left in its group
                    self.proc.wait()
                for fd in (r, w):
                    if fd is not None:
                        os.close(fd)
                del self.activity, pending, rows, snapshots, messages
                memory.close()
        if summary is None:
            summary = summary_of(self.state, self.sc.T, None)
        summary.stopped = {DONE: None, INTERRUPTED: "interrupted"}.get(outcome, message)
        if self.log is not None:
            self.log.metadata("summary", {"json": json.dumps(summary.as_dict())})
        if outcome == DONE:
            return summary
        if outcome == INTERRUPTED:
            raise KeyboardInterrupt
        err = RunFailed(message)
        err.summary = summary
        raise err

    def _watch(self, reader) -> tuple[str, str, Summary | None]:
        """Batches into the log until the loop's outcome, its death, the watchdog or a stop (the
        signals counted since the run started: the first asks for a stop at the period's end, the
        second ends the loop now)."""
        last = time.monotonic()
        report = Reports(self.progress) if self.progress else None
        stop_by, seen = None, None
        while True:
            if interrupts.count >= 1 and stop_by is None:
                self.activity.requested = 1
                stop_by = time.monotonic() + GRACE
            if interrupts.count >= 2:
                return self._end("interrupted: a second signal ended the loop")
            if reader.poll(POLL):
                try:
                    msg = pickle.loads(reader.recv_bytes())
                except EOFError:  # the loop is gone without its outcome, or closed its pipe and lives on
                    return self._without_pipe()
                last = time.monotonic()
                if msg[0] == END:
                    if report and msg[3] is not None:
                        report(msg[3].duration, msg[3].wall_time, last, last=True)
                    return msg[1], msg[2], msg[3]
                _, t, state, ops = msg
                if self.log is not None:
                    self.log.apply(ops)
                    if t is None:
                        self.log.flush()  # the header: on disk before the loop goes on
                if t is not None:
                    self.state = state
                    if report:
                        report(t, state.wall, last)
                continue
            now = time.monotonic()
            if self.proc.poll() is not None and not reader.poll(0):
                return self._died()
            if self.federation and (why := self.federation.dead()):
                return self._end(why)
            if (mark := (self.activity.t, self.activity.call)) != seen:  # a tick or an FMU call further:
                seen, last = mark, now  # live, however long a block of periods in C takes to hand over
            if stop_by is not None and now > stop_by:
                return self._end(f"interrupted: the loop did not stop within {GRACE:g} s and was ended")
            if now - last > self.timeout:
                return self._end(f"no progress for {self.timeout:g} s (watchdog.timeout): the loop was ended")

    def _died(self) -> tuple[str, str, None]:
        return FAILED, f"the run's loop {_death(self.proc.wait())}, {self._where()}", None

    def _without_pipe(self) -> tuple[str, str, None]:
        """The pipe's end: the loop died (its exit is at hand), or something in it closed the
        descriptors it does not own (a foreign FMU) and it lives on: ended after EXIT_GRACE."""
        end = time.monotonic() + EXIT_GRACE
        while time.monotonic() < end:
            if self.proc.poll() is not None:
                return self._died()
            time.sleep(POLL / 10)
        return self._end("the loop closed its connection to the supervisor (an FMU closed descriptors it does not "
                         "own?) and did not end: it was ended")

    def _where(self) -> str:
        code = self.activity.call
        if self.federation and (busy := self.federation.busy()):  # the node stuck in its FMU, not the one awaited
            code = busy[1]
        node = self.federation.labels.get(code // 16 - 1) if self.federation and code > 0 else None
        t = max(self.activity.t, 0.0)  # below 0: a distributed run's nodes still joining, before its first tick
        return f"{describe(code, self.named)}{f' on {node}' if node else ''}, at t = {t:.6g} s"

    def _end(self, why: str) -> tuple[str, str, None]:
        where = self._where()
        self.proc.kill()
        self.proc.wait()
        return FAILED, f"{why}; it was {where}", None


if __name__ == "__main__":  # the loop server (_LoopServer), given its socket's descriptor
    _serve(socket.socket(fileno=int(sys.argv[1])))
