"""What a user at a terminal sees: every command that takes more than a moment shows its progress
there, and nothing of it reaches a file or a pipe (plain text for scripts)."""
import os
import subprocess
import sys

import pytest

from tests.support.checks import ROOT
from tests.support.pace import bound

ROBOT = ROOT / "scenarios" / "robots" / "paper_3module.yaml"


def at_a_terminal(*args) -> tuple[int, str]:
    """The command with its stdout on a pseudo-terminal of 120 columns; everything it drew."""
    main, child = os.openpty()
    env = {**os.environ, "COLUMNS": "120", "TERM": "xterm"}
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", *map(str, args)], stdout=child,
                            stderr=subprocess.PIPE, env=env)
    os.close(child)
    out = b""
    while True:
        try:
            chunk = os.read(main, 65536)
        except OSError:  # the command closed its end
            break
        if not chunk:
            break
        out += chunk
    proc.wait(timeout=bound(120))
    os.close(main)
    return proc.returncode, out.decode(errors="replace")


@pytest.mark.slow
@pytest.mark.parametrize("command, shown", [
    (["robot", ROBOT], "the paper's motion's torques"),
    (["build-fmus", "--out", "{tmp}/fmus"], "building the FMUs"),
    (["validate", ROOT / "scenarios" / "paper_3module.yaml"], "checking"),
])
def test_a_slow_command_shows_its_progress_at_a_terminal_and_not_in_a_pipe(tmp_path, command, shown):
    command = [str(c).replace("{tmp}", str(tmp_path)) for c in command]
    code, drawn = at_a_terminal(*command)
    assert code == 0 and shown in drawn, drawn[-2000:]
    piped = subprocess.run([sys.executable, "-m", "orchestrator.cli", *command], capture_output=True, text=True,
                           timeout=bound(120))
    assert piped.returncode == 0 and shown not in piped.stdout and "\x1b[" not in piped.stdout


@pytest.mark.slow
def test_a_run_and_its_figures_show_their_progress(tmp_path):
    log = tmp_path / "short.mcap"
    code, drawn = at_a_terminal("run", ROOT / "scenarios" / "paper_3module.yaml", "-o", log, "--set", "duration=0.2")
    assert code == 0 and "real time" in drawn and "t = 0." in drawn, drawn[-2000:]
    code, drawn = at_a_terminal("plot", log, "-o", tmp_path)
    assert code == 0 and "reading the log" in drawn and "short_torques.png" in drawn, drawn[-2000:]
