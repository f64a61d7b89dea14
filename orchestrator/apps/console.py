"""What every command shares on the terminal: rich output where there is one and plain lines
elsewhere, a progress bar for what takes more than a moment, errors on stderr, argument types.
"""
from __future__ import annotations

import argparse
import functools
import os
import sys
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rich.console import Console


def discard_stdout() -> None:
    """What is left to print goes nowhere once the reader has gone, with no second error when the
    interpreter flushes stdout at exit."""
    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


@functools.cache
def _console_class() -> type:
    """rich's Console, imported by the first command that prints through it (~60 ms: `--version`
    and a piped `validate` print plain lines without it)."""
    from rich.console import Console

    class _Console(Console):
        def on_broken_pipe(self) -> None:
            """The output went into `head` or a closed pager: what was to be printed is not wanted, the
            command's outcome stands (main answers BrokenPipeError with the exit code it had)."""
            discard_stdout()
            raise BrokenPipeError

    return _Console


def console() -> Console:
    """Rich output on a terminal; elsewhere (a file, a pipe) plain text, never wrapped or cut."""
    cls = _console_class()
    return cls() if sys.stdout.isatty() else cls(width=10_000, no_color=True, soft_wrap=True, force_terminal=False)


@contextmanager
def steps(description: str, total: float | None, quiet: bool = False, con: Console | None = None):
    """A progress bar on a terminal for a command that takes more than a moment; elsewhere (or
    quiet) nothing. Yields show(**fields) (advance, completed, total, status: rich's task fields).
    It refreshes only when shown: no thread, so a run's loop can still be forked under it."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    con = con or console()
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.fields[status]}"),
                  TimeElapsedColumn(), console=con, transient=True, disable=quiet or not con.is_terminal,
                  auto_refresh=False) as bar:
        task = bar.add_task(description, total=total, status="")
        bar.refresh()
        yield lambda **fields: bar.update(task, refresh=True, **fields)


def eprint(message: str) -> None:
    """Errors go to stderr as plain lines, never wrapped: users and scripts grep them."""
    print(message, file=sys.stderr)


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
    if not 1 <= value <= 1024:
        raise argparse.ArgumentTypeError(f"{value}: expected 1 to 1024")
    return value
