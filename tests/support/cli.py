"""The vdcsim command as a user starts it, in a process of its own, bounded by the machine's pace."""
import subprocess
import sys

from tests.support.pace import bound


def vdcsim(*args, timeout=None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=bound(120) if timeout is None else timeout, **kw)  # a hang guard
