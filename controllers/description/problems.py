"""What a user's input can be wrong by: a Problem names the file, the line, the key and the reason;
an InputError carries every problem found at once. Light on purpose: the CLI catches it before it
has imported anything heavy.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Problem:
    file: str
    line: int | None
    key: str
    reason: str

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" if self.line else self.file
        return f"{where}: {self.key}: {self.reason}" if self.key else f"{where}: {self.reason}"


class InputError(Exception):
    """A user error in an input file; the CLI prints it without a traceback and exits with 2."""

    def __init__(self, problems: list[Problem]):
        self.problems = problems
        super().__init__("\n".join(str(p) for p in problems))
