"""Waiting in a test for what a command does: its condition polled while the command runs, not
against a clock — the command ends by itself (a run's simulated duration), so a busy machine only
makes the test wait longer, and a condition that never comes fails the test when the command ends."""
import os
import time

from tests.support.pace import bound


def until(condition, proc, what: str) -> None:
    """Poll condition() until it holds; fail if proc ends first (with what it said)."""
    while not condition():
        if proc.poll() is not None:
            _, err = proc.communicate()
            raise AssertionError(f"the command ended before {what} (exit {proc.returncode}): {(err or '')[-2000:]}")
        time.sleep(0.02)


def left_in_session(leader: int) -> list[int]:
    """The processes still in the session that leader started (its own pid: start_new_session),
    once they have had the grace a process needs to end after its parent closed it (stretched by
    the machine's pace): what outlived the command."""
    def alive():
        out = []
        for pid in (int(p) for p in os.listdir("/proc") if p.isdigit()):
            try:
                if os.getsid(pid) == leader:
                    out.append(pid)
            except OSError:
                pass  # gone meanwhile
        return out

    end = time.monotonic() + bound(10)
    while (found := alive()) and time.monotonic() < end:
        time.sleep(0.1)
    return found
