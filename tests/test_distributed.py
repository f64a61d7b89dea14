"""Distributed runs (--engine helics): the master, every module and the plant as HELICS federates in
processes of their own, the network federate holding the run's timeline, network model and log.

The oracle is the in-process run of the same scenario: the logs must be equal, record for record,
for an ideal network, a constant latency and random latencies with loss (the same draws). Faults
of a node — killed, crashed in its FMU, hung — end the run with exit 1 naming the node, the log
finished, and no broker or node process left behind."""
import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator.federation.helics_core import free_port
from orchestrator.federation.launch import broker_command
from orchestrator.log.runlog import read_metadata, read_topics, summary_of
from tests.support.checks import ROOT, assert_same_logs
from tests.support.cli import vdcsim
from tests.support.foreign import faulty_pd_scenarios
from tests.support.pace import bound
from tests.support.waiting import left_in_session, until

pytestmark = pytest.mark.slow  # several processes per run

PAPER = ROOT / "scenarios" / "paper_3module.yaml"
SHORT = ["--set", "duration=0.03"]
NETWORKS = {"ideal": [],
            "constant latency": ["--set", "network.latency={type: fixed, value: 2.0e-4}"],
            "random latency and loss": ["--set", "network.latency={type: uniform, low: 5.0e-5, high: 1.5e-4}",
                                        "--set", "network.loss=0.05"]}
STEP = "fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean ns) {"
FAULTS = {"segv": (STEP, "if (t > 0.05) { volatile int *p = 0; *p = 1; }"),
          "hang": (STEP, "if (t > 0.05) { volatile int spin = 1; while (spin) { } }")}


def run(args, out):
    """vdcsim run in a session of its own, started."""
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", *map(str, args), "-o", str(out), "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    return proc


def finish(proc):
    """Its stderr, once it has ended."""
    _, err = proc.communicate(timeout=bound(180))
    return err


def in_session(leader: int, name: str) -> list[int]:
    """The processes of leader's session whose command line names `name`."""
    out = []
    for pid in (int(p) for p in os.listdir("/proc") if p.isdigit()):
        try:
            if os.getsid(pid) == leader and name in Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace"):
                out.append(pid)
        except OSError:
            pass
    return out


def end(*procs) -> None:
    """Processes a test started, with what they started (helics_broker's program under its wrapper)."""
    for p in procs:
        try:
            os.killpg(p.pid, signal.SIGKILL) if os.getpgid(p.pid) == p.pid else p.kill()
        except ProcessLookupError:
            pass
        p.wait()


@pytest.fixture(scope="module")
def faulty(tmp_path_factory):
    return faulty_pd_scenarios(tmp_path_factory.mktemp("faulty"), FAULTS, 0.3)


@pytest.mark.parametrize("network", list(NETWORKS))
def test_the_distributed_log_equals_the_in_process_log(network, tmp_path):
    args = [PAPER, *SHORT, *NETWORKS[network]]
    local, distributed = tmp_path / "local.mcap", tmp_path / "distributed.mcap"
    assert vdcsim("run", *args, "-o", local, "-q").returncode == 0
    proc = run([*args, "--engine", "helics"], distributed)
    err = finish(proc)
    assert proc.returncode == 0, err
    a, b = read_topics(distributed), read_topics(local)
    assert_same_logs(a, b)
    assert summary_of(distributed)["messages"] == summary_of(local)["messages"]
    if network == "random latency and loss":  # the draws did lose and delay messages
        assert summary_of(local)["messages"]["B"]["lost"] > 0
    assert left_in_session(proc.pid) == []


def test_every_node_ran_in_its_own_process_beside_a_helics_broker(tmp_path):
    out = tmp_path / "pids.mcap"
    proc = run([PAPER, *SHORT, "--engine", "helics"], out)
    brokers = {}  # pid → the program it runs, read while it lives

    def seen():
        for pid in in_session(proc.pid, "helics_broker"):
            try:
                brokers[pid] = os.path.basename(os.readlink(f"/proc/{pid}/exe"))
            except OSError:
                pass
        return "helics_broker" in brokers.values()

    until(seen, proc, "the broker started")
    err = finish(proc)
    assert proc.returncode == 0, err
    fed = read_metadata(out)["federation"]
    pids = {key: int(value.split()[1].rstrip(",")) for key, value in fed.items() if key.startswith("node.")}
    network = int(fed["network"].split()[1])
    assert sorted(pids) == ["node.master", "node.module:1", "node.module:2", "node.module:3", "node.plant"]
    assert len(set(pids.values()) | {network, proc.pid}) == 7  # seven processes, none the command's own
    assert int(fed["broker_process"].split()[2].rstrip(",")) in brokers
    shown = vdcsim("inspect", out).stdout  # where each node ran, for the user too
    assert "federation:" in shown and all(f"  {key}: {value}" in shown for key, value in fed.items())
    assert json.loads(vdcsim("inspect", out, "--json").stdout)["federation"]["node.plant"] == fed["node.plant"]
    assert left_in_session(proc.pid) == []


def test_federates_started_by_hand_join_through_the_brokers_tcp_address(tmp_path):
    """The two-machine recipe on one machine: a broker and two nodes started by hand, the run joining."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    broker = subprocess.Popen(broker_command(port, 6), start_new_session=True)
    nodes = [subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "federate", str(PAPER), *SHORT, "--node", node,
                               "--broker", address], start_new_session=True) for node in ("module:2", "plant")]
    try:
        local, joined = tmp_path / "local.mcap", tmp_path / "joined.mcap"
        assert vdcsim("run", PAPER, *SHORT, "-o", local, "-q").returncode == 0
        r = vdcsim("run", PAPER, *SHORT, "-o", joined, "-q", "--engine", "helics", "--broker", address,
                   "--remote", "module:2,plant")
        assert r.returncode == 0, r.stderr
        assert_same_logs(read_topics(joined), read_topics(local))
        fed = read_metadata(joined)["federation"]
        assert fed["node.module:2"].startswith(f"pid {nodes[0].pid} ") and fed["node.plant"].startswith(
            f"pid {nodes[1].pid} ")
        assert [node.wait(timeout=bound(30)) for node in nodes] == [0, 0]  # told bye, they left
    finally:
        end(broker, *nodes)


def test_a_node_that_runs_another_scenario_is_refused(tmp_path):
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    broker = subprocess.Popen(broker_command(port, 6), start_new_session=True)
    node = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "federate", str(PAPER), *SHORT, "--set",
                             "controller.lambda=40", "--node", "master", "--broker", address], start_new_session=True)
    try:
        r = vdcsim("run", PAPER, *SHORT, "-o", tmp_path / "x.mcap", "-q", "--engine", "helics", "--broker", address,
                   "--remote", "master")
        assert r.returncode == 1
        assert r.stderr.splitlines()[0].startswith(f"run failed: node 'master' (pid {node.pid} on "), r.stderr
        assert "runs another scenario than this one" in r.stderr
    finally:
        end(broker, node)


def test_a_killed_node_ends_the_run_naming_it_with_the_log_finished(tmp_path):
    out = tmp_path / "killed.mcap"
    proc = run([PAPER, "--set", "duration=1.0", "--set", "logging.flush_interval=0.01", "--engine", "helics"], out)
    partial = out.with_name(out.name + ".partial")
    until(lambda: partial.exists() and partial.stat().st_size >= 40_000, proc, "periods were logged")
    victim = [pid for pid in in_session(proc.pid, "module:2") if "federate" in
              Path(f"/proc/{pid}/cmdline").read_bytes().decode()]
    assert len(victim) == 1
    os.kill(victim[0], signal.SIGKILL)
    err = finish(proc)
    first = err.splitlines()[0]
    assert proc.returncode == 1 and first.startswith(
        f"run failed: node 'module:2' (pid {victim[0]}) was killed by SIGKILL; it was "), err
    t = read_topics(out)["/joints"]["t"]
    assert 0 < len(t) < 1000 and summary_of(out)["stopped"] == first[len("run failed: "):]
    assert left_in_session(proc.pid) == []


def test_an_fmu_that_crashes_on_its_node_ends_the_run_naming_node_and_call(faulty, tmp_path):
    out = tmp_path / "segv.mcap"
    proc = run([faulty["segv"], "--engine", "helics"], out)
    err = finish(proc)
    first = err.splitlines()[0]
    assert proc.returncode == 1, err
    assert re.fullmatch(r"run failed: node 'module:3' \(pid (\d+)\) was killed by SIGSEGV; it was in FMU 'module3' "
                        r"\(segv\.fmu\), fmi2DoStep on node 'module:3' \(pid \1\), at t = 0\.0502 s", first), err
    assert np.array_equal(read_topics(out)["/joints"]["t"], np.arange(50) * 1e-3)  # periods 0–49, as in process
    assert left_in_session(proc.pid) == []


def test_an_fmu_that_hangs_on_its_node_is_ended_by_the_watchdog(faulty, tmp_path):
    out = tmp_path / "hang.mcap"
    timeout = round(bound(3.0), 1)
    proc = run([faulty["hang"], "--engine", "helics", "--timeout", timeout], out)
    err = finish(proc)
    first = err.splitlines()[0]
    assert proc.returncode == 1, err
    assert first.startswith(f"run failed: no progress for {timeout:g} s (watchdog.timeout): the loop was ended; it "
                            "was in FMU 'module3' (hang.fmu), fmi2DoStep on node 'module:3' (pid "), err
    assert summary_of(out)["stopped"] == first[len("run failed: "):]
    assert left_in_session(proc.pid) == []


def test_a_broker_that_does_not_answer_is_bad_input_named_by_its_address(tmp_path):
    address = f"tcp://127.0.0.1:{free_port()}"
    # bounded: the check gives up after seconds (HELICS's own would retry for tens); a hang is the guard's
    r = vdcsim("run", PAPER, "-o", tmp_path / "x.mcap", "--engine", "helics", "--broker", address, timeout=bound(60))
    assert r.returncode == 2 and r.stderr.startswith(f"error: --broker: no HELICS broker answers at {address}: ")
    r = vdcsim("federate", PAPER, "--node", "module:1", "--broker", address, timeout=bound(60))
    assert r.returncode == 2 and f"no HELICS broker answers at {address}" in r.stderr
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.parametrize("args, expected", [
    (["--engine", "helics", "--remote", "module:9", "--broker", "tcp://127.0.0.1:1"], "'module:9': expected nodes"),
    (["--engine", "helics", "--remote", "plant"], "give its address with --broker"),
    (["--broker", "tcp://127.0.0.1:1"], "only with --engine helics"),
    (["--engine", "helics", "--broker", "udp://h:1"], "expected a broker's TCP address, tcp://HOST:PORT")])
def test_engine_options_that_cannot_be_meant_are_bad_input(args, expected, tmp_path):
    r = vdcsim("run", PAPER, "-o", tmp_path / "x.mcap", *args)
    assert r.returncode == 2 and expected in r.stderr and "Traceback" not in r.stderr, r.stderr
