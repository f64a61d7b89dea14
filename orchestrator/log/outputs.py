"""Where a command writes a file: under a lock, to a temporary name beside the target, renamed into
place only once the file is complete — so that a second writer is refused instead of mixing its
records in, and an existing result is replaced only by a finished one.

    with output(Path("runs/x.mcap")) as out:   # out.partial: the file to write
        ...write out.partial...
        out.commit()                            # renamed onto runs/x.mcap

A writer that fails removes its `.partial`; one that is killed leaves it (a run's log is rebuilt by
`vdcsim recover`), and the next writer to the same target refuses to start until it is recovered
or removed.
"""
from __future__ import annotations

import fcntl
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from controllers.description.yamlio import InputError, Problem


class Output:
    def __init__(self, target: Path):
        self.target, self.partial = target, target.with_name(target.name + ".partial")
        self.committed = False

    def commit(self) -> None:
        try:
            os.replace(self.partial, self.target)
        except FileNotFoundError:  # the folder went away under the writer (its file with it)
            raise OutputLost(f"{self.target}: its folder was removed while the file was written; what was written "
                             "is lost") from None
        self.committed = True


class OutputLost(OSError):
    """An output whose folder was removed while it was written (exit 1: nothing of the input's fault)."""


def _refuse(target: Path, reason: str) -> InputError:
    return InputError([Problem(str(target), None, "", reason)])


@contextmanager
def locked(target: Path) -> Iterator[None]:
    """An exclusive lock on target (its `.lock` file beside it) while the block runs."""
    target = Path(target)
    if target.is_dir():
        raise _refuse(target, "is a folder; give the name of a file to write")
    if target.exists() and not target.is_file():
        raise _refuse(target, "is not a regular file (a device, a FIFO, a socket): it is not replaced")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _refuse(target, f"cannot make its folder {target.parent}: {exc.strerror}") from None
    lock = target.with_name(target.name + ".lock")
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise _refuse(target, f"cannot write in {target.parent}: {exc.strerror}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise _refuse(target, f"another vdcsim is writing it (it holds {lock}); wait for it to end or "
                                  "choose another output") from None
        try:
            if os.stat(lock).st_ino == os.fstat(fd).st_ino:
                break  # the lock file we hold is still the one at that name (not one being removed)
        except FileNotFoundError:
            pass
        os.close(fd)
    try:
        yield
    finally:
        try:
            os.unlink(lock)  # while held: whoever opens the name next makes a new one
        except FileNotFoundError:
            pass  # its folder was removed meanwhile
        os.close(fd)


# what each kind of output starts with: an existing file at the target is replaced only by one of
# its own kind, so that no command overwrites one of its inputs (a scenario, a robot file, an FMU)
MCAP, PNG, PDF, XML, ZIP, JSON = b"\x89MCAP0\r\n", b"\x89PNG", b"%PDF", b"<?xml", b"PK\x03\x04", b"{"
CONVERTED_ROBOT = b"# vdcsim robot --from-urdf"  # a robot file converted from a URDF (a written one is an input)


def of_kind(target: Path, magic: bytes) -> bool:
    """Whether target may be replaced by a file that starts with magic: absent, empty, or of that kind."""
    if not target.is_file() or target.stat().st_size == 0:
        return True
    with open(target, "rb") as f:
        return f.read(len(magic)) == magic


@contextmanager
def output(target: Path, magic: bytes, keep: bool = False) -> Iterator[Output]:
    """The file to write (out.partial) under target's lock; out.commit() puts it in place. magic:
    how a file of the kind written starts (another file there is refused, not replaced). keep: a
    partial file not committed stays (a log that could not be finished: recover reads it)."""
    target = Path(target)
    with locked(target):
        out = Output(target)
        if not of_kind(target, magic):
            raise _refuse(target, "exists and is not a file of the kind written here (an input of this command?): it "
                                  "is not replaced; remove it or write elsewhere")
        if os.path.lexists(out.partial):  # a dangling link too: it is never followed
            raise _refuse(target, f"{out.partial} is left by a writer that was killed: rebuild it with 'vdcsim "
                                  f"recover {out.partial}' or delete it")
        try:
            yield out
        finally:
            if not out.committed and out.partial.exists() and not keep:
                out.partial.unlink()
