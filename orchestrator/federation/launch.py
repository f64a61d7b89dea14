"""The processes of a distributed run on this machine: a `helics_broker` (unless the run joins one
given by its address) and a node federate for every node not started elsewhere, each in a process
group of its own (a terminal's Ctrl-C is the supervisor's to act on), ended with the run whatever
happens, so that none is left behind.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

import yaml

from orchestrator.federation.helics_core import free_port, reachable
from orchestrator.federation.hub import Plan
from orchestrator.federation.node import federate_name, index, node_names
from orchestrator.process.activity import shared
from orchestrator.process.lifetime import die_with_parent
from orchestrator.scenario.model import resolved

END_GRACE = 5.0  # s the processes get to end by themselves after a run that finished
BROKER_START = 20.0  # s a broker started here gets to listen


def broker_command(port: int, federates: int) -> list[str]:
    """HELICS's own broker program (installed with the helics package), on this machine's loopback."""
    program = shutil.which("helics_broker", path=sysconfig.get_path("scripts")) or shutil.which("helics_broker")
    if program is None:
        raise FileNotFoundError("helics_broker")
    return [program, "-t", "tcp", "-f", str(federates), f"--localport={port}", "--loglevel=no_print"]


class Federation:
    """Starts what the run needs here; plan is what the network federate is told; dead() says which
    started process ended badly; close() ends them all."""

    def __init__(self, sc, robot, broker: str | None = None, remote: tuple[str, ...] = (), fmu_dir=None):
        n = robot.n
        nodes = node_names(n)
        self.procs: dict[str, subprocess.Popen] = {}
        self.folder = Path(tempfile.mkdtemp(prefix="vdcsim-federation-"))
        try:
            scenario = self.folder / "scenario.yaml"  # the scenario as it runs: extends and --set applied
            data = resolved(sc, robot)
            data["fmus"]["modules"] = {int(k): v for k, v in data["fmus"]["modules"].items()}  # JSON's keys: text
            scenario.write_text(yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
            broker_pid = None
            if broker is None:
                port = free_port()
                broker = f"tcp://127.0.0.1:{port}"
                self._start("broker", broker_command(port, len(nodes) + 1))
                broker_pid = self.procs["broker"].pid
                self._listening(broker)
            self.activities = {}  # node → (its activity record, the mapping), of the nodes started here
            for node in nodes:
                if node not in remote:
                    record = self.folder / f"{federate_name(node)}.activity"
                    self.activities[node] = shared(record)
                    cmd = [sys.executable, "-m", "orchestrator.cli", "federate", str(scenario), "--node", node,
                           "--broker", broker, "--activity", str(record)]
                    self._start(node, cmd + (["--fmu-dir", str(fmu_dir)] if fmu_dir else []))
            self.plan = Plan(broker, nodes, broker_pid)
            self.labels = {index(node, n): f"node '{node}'" + (f" (pid {self.procs[node].pid})" if node in self.procs
                                                                 else " (started elsewhere)") for node in nodes}
        except BaseException:
            self.close(at_once=True)
            raise

    def _listening(self, address: str) -> None:
        """Back once the broker takes connections: a federate that finds none retries on HELICS's timer."""
        end = time.monotonic() + BROKER_START
        while reachable(address, timeout=1.0) is not None:
            if self.procs["broker"].poll() is not None or time.monotonic() > end:
                raise ConnectionError(f"the HELICS broker this run started ({' '.join(self.procs['broker'].args)}) "
                                      f"did not listen at {address} within {BROKER_START:g} s")
            time.sleep(0.01)

    def _start(self, name: str, cmd: list[str]) -> None:
        self.procs[name] = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, process_group=0,
                                            preexec_fn=die_with_parent)

    def busy(self) -> tuple[str, int] | None:
        """A node started here that is inside an FMU call, and the call's code (activity.py), if any:
        where a federation that makes no progress is stuck (one node stuck holds every other's time)."""
        for node, (record, _) in self.activities.items():
            if record.call:
                return node, record.call
        return None

    def dead(self) -> str | None:
        """What ended a started process before the run's end (None: all live, or ended cleanly)."""
        for name, proc in self.procs.items():
            code = proc.poll()
            if code is not None and code != 0:
                what = f"node '{name}'" if name != "broker" else "the HELICS broker"
                how = f"was killed by {signal.Signals(-code).name}" if code < 0 else f"exited with status {code}"
                return f"{what} (pid {proc.pid}) {how}"
        return None

    def close(self, at_once: bool = False) -> None:
        """Every started process ended (after END_GRACE s for a run that finished, at once otherwise),
        with whatever it started."""
        end = time.monotonic() + (0.0 if at_once else END_GRACE)
        for proc in self.procs.values():
            while proc.poll() is None and time.monotonic() < end:
                time.sleep(0.02)
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            proc.wait()
        shutil.rmtree(self.folder, ignore_errors=True)

    def __enter__(self) -> "Federation":
        return self

    def __exit__(self, kind, *exc) -> None:
        self.close(at_once=kind is not None)
