"""A process that ends with the one that started it."""
from __future__ import annotations

import ctypes
import signal
import sys


def die_with_parent() -> None:
    """This process gets SIGKILL when the thread that started it ends (Linux; elsewhere a loop ends
    at its next batch, which finds no reader, and a node when its federation ends)."""
    if sys.platform.startswith("linux"):
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
