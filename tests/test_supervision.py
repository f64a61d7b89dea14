"""Supervised runs: a foreign FMU that segfaults, aborts, calls exit() or never returns costs no log
and no stuck terminal, alone or in a sweep; settings that imply endless work are refused first.

The faulty FMUs are the mixed-toolchain example's PD controller (module 3) with a fault compiled in
after t > 0.05 s: the loop dies or hangs in period 50, so the log must hold periods 0–49 exactly."""
import csv
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader

from controllers.description.robot import load_robot
from fmus.parameters import module_parameters
from orchestrator.fmi.fmu import FMUError, FMUInstance
from orchestrator.fmi.fmu_cache import default_fmu
from orchestrator.log.runlog import read_metadata, read_topics, summary_of
from tests.support.cli import vdcsim
from tests.support.pace import bound
from tests.support.waiting import until
from tests.support.checks import PAPER_ROBOT, ROOT
from tests.support.modules import random_settings
from tests.support.foreign import faulty_pd_scenarios, pd_builder

pytestmark = pytest.mark.slow  # closed-loop runs and subprocesses: pytest -m 'not slow' skips them

STEP = "fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean ns) {"
INSTANTIATE = "    PD *pd;\n    (void)res; (void)vis; (void)log;\n"
FAULTS = {"segv": (STEP, "if (t > 0.05) { volatile int *p = 0; *p = 1; }"),
          "abort": (STEP, "if (t > 0.05) abort();"),
          "exit": (STEP, "if (t > 0.05) exit(0);"),
          "hang": (STEP, "if (t > 0.05) { volatile int spin = 1; while (spin) { } }"),
          "segv_at_instantiate": (INSTANTIATE, "{ volatile int *p = 0; *p = 1; }")}


@pytest.fixture(scope="module")
def faulty(tmp_path_factory):
    """fault → a scenario whose module 3 is the PD FMU with that fault (0.3 s, flushed every 0.01 s)."""
    return faulty_pd_scenarios(tmp_path_factory.mktemp("faulty"), FAULTS, 0.3)


def assert_finished_up_to_period_49(out: Path, stopped: str) -> None:
    """The log: indexed, its header, every record of periods 0–49 and a summary that says why."""
    with open(out, "rb") as f:
        assert make_reader(f).get_summary() is not None
    meta = read_metadata(out)
    assert {"scenario", "versions"} <= set(meta) and "fmu.module3" in meta["versions"]
    summary = summary_of(out)
    assert summary["stopped"] == stopped and summary["duration"] == pytest.approx(0.05)
    d = read_topics(out)
    assert np.array_equal(d["/joints"]["t"], np.arange(50) * 1e-3)
    assert np.array_equal(d["/network"]["period"], np.arange(50)) and not np.isnan(d["/network"]["kind"]).any()
    assert np.array_equal(np.abs(d["/joints"]["error"]).max(axis=0), summary["max_error"])
    assert sum(summary["messages"]["D"].values()) == 50 * 3


@pytest.mark.parametrize("fault, death", [("segv", "was killed by SIGSEGV (Segmentation fault)"),
                                          ("abort", "was killed by SIGABRT (Aborted)"),
                                          ("exit", "exited with status 0 before its end (an exit() call?)")])
def test_an_fmu_that_crashes_or_exits_ends_the_run_with_exit_1_one_line_and_the_log_finished(faulty, tmp_path,
                                                                                             fault, death):
    out = tmp_path / f"{fault}.mcap"
    run = vdcsim("run", faulty[fault], "-o", out, "-q")
    line = (f"the run's loop {death}, in FMU 'module3' ({fault}.fmu), fmi2DoStep, at t = 0.0502 s")
    assert run.returncode == 1 and "Traceback" not in run.stderr, run.stderr
    assert run.stderr.splitlines()[0] == f"run failed: {line}", run.stderr
    assert_finished_up_to_period_49(out, line)


def test_a_crash_in_a_call_made_from_python_is_named_too(faulty, tmp_path):
    """A fixed-step Jacobi master steps every FMU from Python (FMUInstance.step), not from tick.c."""
    out = tmp_path / "jacobi.mcap"
    run = vdcsim("run", faulty["segv"], "-o", out, "-q", "--set", "network.coupling=jacobi")
    line = ("the run's loop was killed by SIGSEGV (Segmentation fault), in FMU 'module3' (segv.fmu), fmi2DoStep, "
            "at t = 0.0501 s")
    assert run.returncode == 1 and run.stderr.splitlines()[0] == f"run failed: {line}", run.stderr
    assert summary_of(out)["stopped"] == line
    assert np.array_equal(read_topics(out)["/joints"]["t"], np.arange(50) * 1e-3)


def test_an_fmu_that_never_returns_is_ended_by_the_watchdog_naming_the_call(faulty, tmp_path):
    """A watchdog of 1.5 s on a quiet machine, longer on a busy one (a live loop's set-up must not
    look stuck); the run must end well within a generous multiple of it (it would hang for ever)."""
    out = tmp_path / "hang.mcap"
    timeout = round(bound(1.5), 1)
    run = vdcsim("run", faulty["hang"], "-o", out, "-q", "--timeout", str(timeout), timeout=bound(30))
    line = (f"no progress for {timeout:g} s (watchdog.timeout): the loop was ended; it was in FMU 'module3' "
            "(hang.fmu), fmi2DoStep, at t = 0.0502 s")
    assert run.returncode == 1 and run.stderr.splitlines()[0] == f"run failed: {line}", run.stderr
    assert_finished_up_to_period_49(out, line)
    assert yaml.safe_load(read_metadata(out)["scenario"]["yaml"])["watchdog"]["timeout"] == timeout


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_and_ctrl_c_end_a_run_stuck_in_an_fmu_within_a_second(faulty, tmp_path, sig):
    out = tmp_path / "stuck.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", str(faulty["hang"]), "-o", str(out),
                             "-q"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    partial = out.with_name(out.name + ".partial")  # written to until the log is finished
    until(lambda: partial.exists() and partial.stat().st_size >= 30_000, proc, "periods were flushed")  # every
    time.sleep(1.0)  # 0.01 s, until the FMU hangs in period 50
    assert proc.poll() is None
    proc.send_signal(sig)  # the loop is given 0.5 s, then the log is finished: a second, on a quiet machine
    _, err = proc.communicate(timeout=bound(1.0))
    line = ("interrupted: the loop did not stop within 0.5 s and was ended; it was in FMU 'module3' (hang.fmu), "
            "fmi2DoStep, at t = 0.0502 s")
    assert proc.returncode == 1 and err.splitlines()[0] == f"run failed: {line}", err
    assert_finished_up_to_period_49(out, line)


def test_the_header_is_in_the_log_before_any_fmu_runs(faulty, tmp_path):
    """A crash in the first FMU call leaves a self-describing log: scenario, versions, channels."""
    out = tmp_path / "early.mcap"
    run = vdcsim("run", faulty["segv_at_instantiate"], "-o", out, "-q")
    line = ("the run's loop was killed by SIGSEGV (Segmentation fault), in FMU 'module3' (segv_at_instantiate.fmu), "
            "fmi2Instantiate, at t = 0 s")
    assert run.returncode == 1 and run.stderr.splitlines()[0] == f"run failed: {line}", run.stderr
    with open(out, "rb") as f:
        topics = {ch.topic for ch in make_reader(f).get_summary().channels.values()}
    assert {"/joints", "/torques", "/network", "/robot"} <= topics
    assert {"scenario", "versions"} <= set(read_metadata(out))
    summary = summary_of(out)
    assert summary["stopped"] == line and summary["duration"] == 0.0


def test_a_sweep_records_crashed_and_hung_runs_as_failed_and_finishes_the_others(faulty, tmp_path):
    paths = [faulty["segv"].with_suffix(".fmu"), faulty["hang"].with_suffix(".fmu"),
             ROOT / "examples" / "pd_controller" / "pd_controller.fmu"]
    if not paths[2].exists():
        pd_builder()(paths[2])
    timeout = round(bound(2.0), 1)  # the live run's set-up in a busy worker must not look stuck
    sweep = {"name": "faulty", "base": str(faulty["segv"]), "output": str(tmp_path / "out"),
             "set": {"watchdog.timeout": timeout, "duration": 0.1},
             "axes": [{"key": "fmus.modules.3.path", "values": [str(p) for p in paths]}]}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep))
    run = vdcsim("sweep", path, "--workers", "2", timeout=bound(300))
    assert run.returncode == 1 and "Traceback" not in run.stderr, run.stderr
    assert "2 of 3 runs failed" in run.stderr
    with open(tmp_path / "out" / "results.csv") as f:
        rows = {Path(r["fmus.modules.3.path"]).stem: r for r in csv.DictReader(f)}
    assert rows["pd_controller"]["status"] == "ok" and float(rows["pd_controller"]["simulated"]) == pytest.approx(0.1)
    assert rows["segv"]["status"] == "failed" and "killed by SIGSEGV" in rows["segv"]["error"]
    assert rows["hang"]["status"] == "failed" and f"no progress for {timeout:g} s" in rows["hang"]["error"]
    assert float(rows["segv"]["simulated"]) == pytest.approx(0.05)  # its summary up to the crash


@pytest.mark.parametrize("key, value, unit", [("plant.step", "1e-300", "plant steps"),
                                              ("controller.adaptation.step", "1e-20", "adaptation sub-steps")])
def test_settings_that_imply_endless_work_are_refused_before_anything_runs(key, value, unit):
    run = vdcsim("validate", ROOT / "scenarios" / "paper_3module.yaml", "--set", f"{key}={value}")
    assert run.returncode == 2 and "Traceback" not in run.stderr, run.stderr
    assert f"{key}: {value} s means" in run.stderr and unit in run.stderr and "at most 1e+07" in run.stderr


def test_the_module_fmu_refuses_a_sub_step_count_a_long_cannot_hold(tmp_path):
    robot = load_robot(PAPER_ROBOT)
    settings = random_settings(np.random.default_rng(5))
    fmu = FMUInstance(default_fmu("module", robot.n, 2, tmp_path), "module1")
    try:
        fmu.initialize({**module_parameters(settings), "adaptation_step": 1e-300})
        with pytest.raises(FMUError, match=r"doStep failed at t = 0 s: .*needs 1e\+297 sub-steps: more than a long"):
            fmu.do_step(0.0, 1e-3)
    finally:
        fmu.close()


PIPE = 4096  # bytes the test's pipe holds (the smallest a pipe can be set to: one page)


def _pipe():
    """A pipe of PIPE bytes: its reading end as the supervisor's Downlink, its writing end as the
    loop's Uplink, which raises BlockingIOError where a loop would wait (the pipe full)."""
    import fcntl
    import os

    from orchestrator.supervision.supervise import Downlink, Uplink

    r, w = os.pipe()
    fcntl.fcntl(w, fcntl.F_SETPIPE_SZ, PIPE)
    os.set_blocking(w, False)
    return Downlink(r), Uplink(w), r, w


def test_the_supervisor_takes_the_loops_batches_off_the_pipe_ahead_of_its_writer(monkeypatch):
    """A loop faster than the log's writer does not wait on it once the pipe is full: each poll takes
    what the pipe holds (up to BACKLOG bytes ahead), the messages then come in their order."""
    import os

    from orchestrator.supervision import supervise

    messages = [bytes([i]) * 1000 for i in range(40)]  # ten times the pipe, sent 3 at a time
    batches = [messages[i:i + 3] for i in range(0, len(messages), 3)]
    down, up, r, w = _pipe()
    for batch in batches:  # the writer takes nothing meanwhile: a pipe read only when empty fills
        for m in batch:
            up.send_bytes(m)  # raises BlockingIOError where the loop would wait
        assert down.poll(0)
    os.close(w)
    assert down.poll(0) and down.eof and list(down.ready) == messages
    assert [down.recv_bytes() for _ in messages] == messages and down.backlog == 0
    with pytest.raises(EOFError):
        down.recv_bytes()
    os.close(r)

    monkeypatch.setattr(supervise, "BACKLOG", 2500)  # bounded: the pipe holds back the rest
    down, up, r, w = _pipe()
    for batch in batches[:2]:
        for m in batch:
            up.send_bytes(m)
        down.poll(0)
    assert list(down.ready) == batches[0] and down.backlog == 3000  # the second batch left in the pipe
    assert [down.recv_bytes() for _ in batches[0]] == batches[0]
    assert down.poll(0) and list(down.ready) == batches[1]
    os.close(w)
    os.close(r)
