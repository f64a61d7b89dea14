"""Reliability: faulty FMUs, interrupted and killed runs, reproducible builds and runs."""
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from mcap.exceptions import McapError
from mcap.reader import make_reader
from tests.support.pace import bound
from tests.support.checks import assert_same_logs
from tests.support.scenarios import scenario, write

from fmus import variables
from fmus.build import HERE, build_all, build_fmu
from orchestrator.cosim.loop import RunFailed
from orchestrator.fmi.fmu_cache import default_fmu
from orchestrator.cosim.network import FATES
from orchestrator.log.runlog import read_metadata, read_topics, recover, summary_of
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute

pytestmark = pytest.mark.slow  # closed-loop runs and subprocesses: pytest -m 'not slow' skips them

MODEL_C = HERE / "module" / "model.c"


def faulty_module(tmp_path, name, anchor, injected) -> Path:
    """vdcsim's module FMU with a fault injected after `anchor` in its model.c."""
    source = MODEL_C.read_text()
    assert anchor in source
    model_c = tmp_path / name / "model.c"
    model_c.parent.mkdir(parents=True)
    model_c.write_text(source.replace(anchor, anchor + "\n    " + injected, 1))
    return build_fmu(variables.module(), 2, tmp_path / name, model_c=model_c)


def rewrite_fmu(src: Path, dst: Path, edit) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            name, data = edit(item.filename, zin.read(item.filename))
            if name:
                zout.writestr(name, data)
    return dst


def run_with_module(tmp_path, fmu, duration=0.05):
    sc, robot = load_scenario(write(tmp_path, scenario(duration=duration, fmus={"module": str(fmu)})))
    out = tmp_path / "run.mcap"
    with pytest.raises(RunFailed) as info:
        execute(sc, robot, out)
    with open(out, "rb") as f:  # finished: indexed and complete up to the failure
        assert make_reader(f).get_summary() is not None
    return str(info.value), out


def test_fmu_returning_an_error_stops_the_run_naming_fmu_function_and_time(tmp_path):
    fmu = faulty_module(tmp_path, "error", "int model_step(ModelData *m, double h, char *msg, size_t len) {",
                        'if (m->time >= 0.02) { snprintf(msg, len, "injected failure"); return 1; }')
    msg, out = run_with_module(tmp_path, fmu)
    assert "FMU 'module1' (vdc_module.fmu): doStep failed at t = 0.02 s: fmi2DoStep at t = 0.02: " in msg and "injected failure" in msg
    assert read_topics(out)["/joints"]["t"][-1] == pytest.approx(0.02)
    assert "injected failure" in summary_of(out)["stopped"]


def test_fmu_producing_nan_is_stopped_naming_the_variable(tmp_path):
    fmu = faulty_module(tmp_path, "nan", "    m->nu_m = m->nu_A + m->nu_C + m->nu_joint; /* (36) */",
                        "if (m->time >= 0.03) m->tau = NAN;")
    msg, _ = run_with_module(tmp_path, fmu)
    assert "getReal failed at t = 0.03" in msg and "'tau' is not finite" in msg


@pytest.mark.parametrize("fault, expected", [
    ("missing binary", "cannot load its binary"),
    ("wrong platform", "cannot load its binary"),
    ("wrong token", "wrong instantiation token"),
])
def test_fmu_that_fails_to_load_is_reported(tmp_path, fault, expected):
    good = build_fmu(variables.module(), 2, tmp_path / "good")

    def edit(name, data):
        if fault == "missing binary" and name.startswith("binaries/"):
            return None, None
        if fault == "wrong platform" and name.startswith("binaries/linux64"):
            return name.replace("linux64", "darwin64").replace(".so", ".dylib"), data
        if fault == "wrong token" and name == "modelDescription.xml":
            text = data.decode()
            guid = text.split('guid="')[1].split('"')[0]
            return name, text.replace(guid, "{00000000-1111-2222-3333-444444444444}").encode()
        return name, data

    bad = rewrite_fmu(good, tmp_path / "bad.fmu", edit)
    msg, _ = run_with_module(tmp_path, bad)
    assert "FMU 'module1'" in msg and expected in msg, msg


def _start(tmp_path, duration, **changes):
    path = write(tmp_path, scenario(**{"duration": duration, "logging": {"flush_interval": 0.05}, **changes}))
    out = tmp_path / "sig.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", str(path), "-o", str(out), "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    partial, deadline = out.with_name(out.name + ".partial"), time.time() + bound(120)
    while time.time() < deadline and proc.poll() is None and (not partial.exists() or partial.stat().st_size < 200_000):
        time.sleep(0.1)  # until the run has flushed a few chunks (or has died: then say why at once); the
        # log is written to its .partial until it is finished
    assert proc.poll() is None, proc.communicate()
    return proc, out


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_and_ctrl_c_finish_the_log_and_exit_1(tmp_path, sig):
    # messages with a latency: a period's /network record is written at its end; every tick logged
    proc, out = _start(tmp_path, duration=20.0, network={"latency": {"type": "fixed", "value": 1e-6}},
                       logging={"flush_interval": 0.05, "sensors": True})
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=bound(60))
    assert proc.returncode == 1 and "interrupted" in err and "Traceback" not in err
    summary = summary_of(out)
    assert summary["stopped"] == "interrupted" and 0 < summary["duration"] < 20
    d = read_topics(out)
    periods = round(summary["duration"] * 1000)
    assert len(d["/joints"]["t"]) == periods
    # stopped at the end of a period: its messages and its ticks are in too (a stop at once loses the
    # last period's /network record, written at the period's end, and the rest of its ticks)
    assert len(d["/network"]["t"]) == periods and np.array_equal(d["/network"]["period"], np.arange(periods))
    assert not np.isnan(d["/network"]["kind"]).any() and np.all(d["/network"]["fate"] == 0)
    assert len(d["/sensors"]["t"]) == periods * 10


def loop_of(proc) -> int:
    """The pid of a `vdcsim run`'s loop: its one child process."""
    deadline = time.time() + bound(30)
    while time.time() < deadline:
        children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
        if children:
            return int(children[0])
        time.sleep(0.05)
    raise AssertionError("the run started no loop process")


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="finds the loop's pid in Linux's /proc")
def test_a_loop_killed_with_sigkill_is_reported_and_its_log_finished_up_to_its_last_period(tmp_path, capsys):
    proc, out = _start(tmp_path, duration=20.0)
    loop = loop_of(proc)
    assert Path(f"/proc/{loop}/oom_score_adj").read_text().strip() == "1000"  # the OOM killer's first choice
    os.kill(loop, signal.SIGKILL)  # as the out-of-memory killer would
    _, err = proc.communicate(timeout=bound(60))
    assert proc.returncode == 1 and "Traceback" not in err, err
    assert "the run's loop was killed by SIGKILL" in err and "at t = " in err, err
    summary = summary_of(out)  # indexed and complete: no recover needed
    assert summary["stopped"].startswith("the run's loop was killed by SIGKILL")
    d = read_topics(out)
    periods = round(summary["duration"] * 1000)
    assert periods >= 50 and len(d["/joints"]["t"]) == periods and len(d["/network"]["t"]) == periods
    assert np.array_equal(d["/joints"]["t"], np.arange(periods) * 1e-3)
    assert np.abs(d["/joints"]["error"]).max(axis=0) == pytest.approx(summary["max_error"], rel=0, abs=0)


def test_after_sigkill_of_the_whole_run_the_log_is_readable_up_to_the_last_flush_and_recover_indexes_it(tmp_path):
    proc, out = _start(tmp_path, duration=20.0)
    os.killpg(proc.pid, signal.SIGKILL)  # the run's process group: supervisor (the writer) and loop
    proc.communicate(timeout=bound(60))
    assert not out.exists()  # what the killed run wrote stays at its .partial, and blocks the name
    out = out.with_name(out.name + ".partial")
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(write(tmp_path, scenario())), "-o",
                          str(tmp_path / "sig.mcap"), "-q"], capture_output=True, text=True, timeout=bound(120))
    assert run.returncode == 2 and f"{out} is left by a writer that was killed" in run.stderr, run.stderr
    with pytest.raises(McapError):
        with open(out, "rb") as f:
            make_reader(f).get_summary()  # no summary: an indexed reader refuses the file
    from orchestrator import cli

    assert cli.main(["inspect", str(out)]) == 2  # a clear message pointing to recover, no traceback
    assert cli.main(["inspect", str(tmp_path / "missing.mcap")]) == 2
    partial = read_topics(out, recover=True)["/joints"]["t"]
    assert len(partial) >= 50 and np.all(np.diff(partial) > 0)
    fixed = tmp_path / "fixed.mcap"
    assert recover(out, fixed) > 0
    with open(fixed, "rb") as f:
        assert make_reader(f).get_summary().statistics.message_count > 0
    assert np.array_equal(read_topics(fixed)["/joints"]["t"], partial)
    assert "scenario" in read_metadata(fixed)


def test_builds_are_bit_identical_and_runs_reproduce_after_a_rebuild(tmp_path):
    a, b = build_all(tmp_path / "a"), build_all(tmp_path / "b")
    for key in a:
        assert a[key].read_bytes() == b[key].read_bytes(), key
    results = []
    for cache in ("a", "b"):
        sc, robot = load_scenario(write(tmp_path, scenario(duration=0.05, seed=4,
                                                           network={"latency": {"type": "uniform", "low": 0.0,
                                                                                "high": 1e-4}})))
        out = tmp_path / f"{cache}.mcap"
        execute(sc, robot, out, fmu_dir=tmp_path / f"cache-{cache}")
        results.append(read_topics(out))
        versions = read_metadata(out)["versions"]
        assert {"vdcsim", "fmpy", "exudyn", "casadi", "fmu.master", "fmu.module"} <= set(versions)
    assert_same_logs(results[0], results[1])


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs Linux's /dev/full (every write: disk full)")
def test_a_log_that_cannot_be_written_stops_the_run_with_a_message_naming_the_file(tmp_path):
    """The disk full, as a file-size limit makes it (writes fail with EFBIG); the partial log stays."""
    import resource

    def small_files():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails instead of killing
        resource.setrlimit(resource.RLIMIT_FSIZE, (300_000, 300_000))

    path, out = write(tmp_path, scenario(duration=2.0)), tmp_path / "full.mcap"
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(path), "-o", str(out), "-q"],
                         capture_output=True, text=True, timeout=bound(120), preexec_fn=small_files)
    assert run.returncode == 1 and "Traceback" not in run.stderr, run.stderr
    assert f"error: {out}: writing the log failed: cannot write {out}.partial: File too large" in run.stderr
    assert not out.exists() and read_topics(f"{out}.partial", recover=True)["/joints"]["t"].size > 0


def test_a_device_or_a_fifo_as_output_is_refused_not_replaced(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for target in ("/dev/null", str(fifo)):
        run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(write(tmp_path, scenario())),
                              "-o", target, "-q"], capture_output=True, text=True, timeout=bound(120))
        assert run.returncode == 2 and f"error: {target}: is not a regular file" in run.stderr, run.stderr
    assert Path("/dev/null").is_char_device() and fifo.is_fifo()


def test_a_requested_stop_ends_the_run_after_the_current_period(tmp_path):
    """Asked during period 37 (from a tick), the run finishes that period — all its ticks, its
    messages — and stops; the log holds exactly periods 0–37."""
    from orchestrator.cosim.loop import CoSimulation
    from orchestrator.log.runlog import RunLog

    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.1, logging={"sensors": True},
                                                       network={"latency": {"type": "fixed", "value": 1e-6}})))
    log = RunLog(tmp_path / "stop.mcap", 0.01)
    sim = CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus")
    tick = sim.exchange.tick

    def ticking(t, p, j):
        tick(t, p, j)
        if (p, j) == (37, 4):
            sim.activity.requested = 1  # as the supervisor asks at a signal

    sim.exchange.tick = ticking
    with pytest.raises(KeyboardInterrupt):
        sim.run()
    sim.close()
    log.close()
    d = read_topics(tmp_path / "stop.mcap")
    assert sim.summary.duration == pytest.approx(0.038)
    assert np.array_equal(d["/network"]["period"], np.arange(38)) and len(d["/joints"]["t"]) == 38
    assert len(d["/sensors"]["t"]) == 380


LOSSY = {"latency": {"type": "uniform", "low": 5e-5, "high": 1.5e-4}, "loss": 0.05}


@pytest.mark.parametrize("fault, at, periods, network", [("segv", 0.0455, 45, {}), ("hang", 0.0455, 45, {}),
                                                         ("segv", 0.0505, 50, {}), ("segv", 0.0455, 45, LOSSY)])
def test_a_module_that_crashes_or_hangs_inside_a_block_of_periods_in_c_costs_the_log_none_it_finished(
        tmp_path, fault, at, periods, network):
    """vdcsim's own module FMU, faulted from t = at: its periods run as blocks in C (handover.py).
    In period 45 the block of periods 1–49 is in flight, and the supervisor takes periods 1–44 from
    the shared memory; period 50 starts in Python (a derived record is due), the block before it
    handed over, and nothing is taken twice. The log holds every period before the fault's exactly,
    and the summary their statistics; on a lossy network their messages too, each counted by its
    fate as the log has it."""
    injected = {"segv": "if (m->time >= AT) { volatile int *p = 0; *p = 1; }",
                "hang": "if (m->time >= AT) { volatile int spin = 1; while (spin) { } }"}[fault].replace("AT", str(at))
    fmu = faulty_module(tmp_path, fault, "int model_step(ModelData *m, double h, char *msg, size_t len) {", injected)
    timeout = round(bound(1.0), 1)  # a live loop's set-up on a busy machine must not look stuck
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.2, fmus={"module": str(fmu)},
                                                       watchdog={"timeout": timeout}, network=network)))
    out = tmp_path / "run.mcap"
    with pytest.raises(RunFailed) as info:
        execute(sc, robot, out)
    assert ("SIGSEGV" if fault == "segv" else f"no progress for {timeout:g} s") in str(info.value)
    d, summary = read_topics(out), summary_of(out)
    assert np.array_equal(d["/joints"]["t"], np.arange(periods) * 1e-3)
    assert np.array_equal(d["/network"]["period"], np.arange(periods))
    assert summary["duration"] == pytest.approx(periods * 1e-3)
    assert np.array_equal(np.abs(d["/joints"]["error"]).max(axis=0), summary["max_error"])
    assert np.array_equal(np.abs(d["/torques"]["tau"]).max(axis=0), summary["peak_torque"])
    assert np.allclose(np.sqrt((d["/joints"]["error"] ** 2).sum(axis=0) / periods), summary["rms_error"], rtol=1e-14)
    fates = {kind: {fate: int(((d["/network"]["kind"] == i) & (d["/network"]["fate"] == f)).sum())
                    for f, fate in FATES.items()} for i, kind in enumerate("ABCD")}
    assert summary["messages"] == fates
    assert sum(summary["messages"]["D"].values()) == periods * 3
    assert (summary["messages"]["D"]["delivered"] == periods * 3) == (not network)


def test_a_first_runs_compiling_of_the_loops_helpers_is_not_timed_by_the_watchdog(tmp_path, monkeypatch):
    """The loop's compiled helpers (orchestrator/cosim/native) are built on a run's first use, into the
    run's FMU folder: the supervisor builds them before it starts the loop, so a slow compiler — here
    one that waits three watchdog timeouts before it compiles — does not look like a stuck loop."""
    timeout = round(bound(1.0), 1)
    fmus = {"master": str(default_fmu("master", 3, 2)), "module": str(default_fmu("module", 3, 2))}  # built first
    slow = tmp_path / "bin" / "cc"
    slow.parent.mkdir()
    slow.write_text(f"#!/bin/sh\nsleep {3 * timeout:g}\nexec {shutil.which('cc') or shutil.which('gcc')} \"$@\"\n")
    slow.chmod(0o755)
    monkeypatch.setenv("PATH", f"{slow.parent}{os.pathsep}{os.environ['PATH']}")
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.05, fmus=fmus, watchdog={"timeout": timeout})))
    summary = execute(sc, robot, tmp_path / "run.mcap", fmu_dir=tmp_path / "helpers")
    assert summary.stopped is None and summary.duration == pytest.approx(0.05)
    assert len(list((tmp_path / "helpers").glob("vdcsim_loop_*.so"))) == 1  # compiled by this run, slowly
