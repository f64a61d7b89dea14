"""Ctrl-C, SIGTERM, SIGHUP and SIGQUIT from the moment the CLI starts: counted from before its heavy imports
(install()), then, once a command runs (arm()), the first one stops it where it is
(KeyboardInterrupt: the CLI says "interrupted" and exits 1) and later ones are only counted, so
that a burst of them cannot break its clean-up into tracebacks. A command imports what it needs
when it runs, under deferred(): a signal then stops it once its imports are done, never inside one. A run counts them instead
(counting()): its supervisor decides what they mean (supervise.py), and no signal can cut the
finishing of its log short.
"""
from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

# Ctrl-C, kill, a closed terminal or dropped ssh (SIGHUP), Ctrl-\ (SIGQUIT): each ends a command in
# order, its log finished
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT)
count = 0  # signals received since install()
_raised = False
_installed = False


def _stop(signum, frame) -> None:
    global count, _raised
    count += 1
    if not _raised:
        _raised = True
        raise KeyboardInterrupt


def _count(signum, frame) -> None:
    global count
    count += 1


def install() -> None:
    """Once per process: a second import of the CLI (as `python -m orchestrator.cli` is both
    __main__ and orchestrator.cli) must not turn an armed command back to counting."""
    global _installed
    if threading.current_thread() is threading.main_thread() and not _installed:
        _installed = True
        for sig in SIGNALS:
            signal.signal(sig, _count)


def arm() -> bool:
    """From now on a signal stops the command; False: one has come already (stop before starting)."""
    if threading.current_thread() is threading.main_thread():
        for sig in SIGNALS:
            signal.signal(sig, _stop)
    return count == 0


@contextmanager
def _only_counted():
    """Signals only counted while the block runs (in the main thread; no other gets any); yields
    the handlers it put back after."""
    if threading.current_thread() is not threading.main_thread():
        yield {}
        return
    previous = {sig: signal.signal(sig, _count) for sig in SIGNALS}
    try:
        yield previous
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextmanager
def deferred():
    """A command's imports: signals only counted while they run (a C extension whose import was cut
    in half cannot be imported again), and one that came stops the command once they are done."""
    global _raised
    before = count
    with _only_counted() as previous:
        yield
    if count != before and previous.get(signal.SIGINT) is _stop and not _raised:
        _raised = True
        raise KeyboardInterrupt


@contextmanager
def counting():
    """Signals only counted, from 0, while the block runs."""
    global count
    if threading.current_thread() is threading.main_thread():
        count = 0
    with _only_counted():
        yield


def script(main) -> None:
    """A script's entry point (bench/, examples/): main() with Ctrl-C and SIGTERM ending it as they
    end a vdcsim command, one line ("interrupted") and exit 1; main's return value is the exit code."""
    import sys

    arm()
    try:
        code = main()
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        code = 1
    sys.exit(code or 0)
