"""The faults a tried-and-true tool survives, each with the FMU or file built here: foreign code
that closes the run's descriptors and hangs, forks a child that ignores SIGTERM, returns a NaN
torque, or names a library outside itself; a slow but live loop; a closed terminal (SIGHUP) and
Ctrl-\\ (SIGQUIT); outputs aimed at the run's own inputs; a dangling .partial link; a YAML merge
bomb; an FMU of a million variables; a scheduler address that answers nothing. Each ends with the
documented exit code, one line naming the thing at fault, a finished log, in bounded time, and no
process or temporary folder left."""
import os
import signal
import socket
import subprocess
import sys
import threading
import zipfile
from pathlib import Path

import pytest
import yaml

from orchestrator.cli import main
from orchestrator.fmi.fmu import _text
from orchestrator.log.runlog import read_topics, summary_of
from tests.support.checks import ROOT
from tests.support.foreign import faulty_pd_scenarios, pd_builder
from tests.support.pace import bound
from tests.support.waiting import left_in_session, until

pytestmark = pytest.mark.slow  # subprocesses and closed-loop runs

HEADERS = "#include <fcntl.h>\n#include <signal.h>\n#include <math.h>\n#include <unistd.h>\n"
STEP = "fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean ns) {"
GET = "value[i] = ((PD *)c)->v[vr[i]]; }\n"
FAULTS = {  # name: (anchor in pd_controller.c, the code put after it)
    "closes_fds": (STEP, "if (t > 0.05) { int fd; for (fd = 3; fd < 1024; fd++) close(fd); "
                         "open(\"/dev/null\", O_RDONLY); for (;;) pause(); }"),
    "forks": ("    PD *pd;\n    (void)res; (void)vis; (void)log;\n",
              "if (fork() == 0) { signal(SIGTERM, SIG_IGN); for (;;) pause(); }"),
    "hangs": (STEP, "if (t > 0.1) for (;;) pause();"),
    "nan": (GET, "    for (i = 0; i < n; i++) if (vr[i] == TORQUE && ((PD *)c)->time > 0.05) value[i] = NAN;"),
}


@pytest.fixture(scope="module")
def faulty(tmp_path_factory):
    """fault → a scenario (0.2 s) whose module 3 is the PD FMU with that fault."""
    return faulty_pd_scenarios(tmp_path_factory.mktemp("faults"), FAULTS, 0.2, HEADERS)


def cli(*args, tmp=None, **popen):
    """`vdcsim ARGS` in a session of its own, its temporary files under tmp; (returncode, stdout, stderr)."""
    env = {**os.environ, **({"TMPDIR": str(tmp)} if tmp else {})}
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, start_new_session=True, **popen)
    return proc


def finished(out: Path) -> dict:
    summary = summary_of(out)  # indexed and complete, with the summary
    assert summary["duration"] > 0
    return summary


def test_an_fmu_that_closes_the_runs_descriptors_and_hangs_is_ended(faulty, tmp_path):
    out = tmp_path / "fds.mcap"
    proc = cli("run", faulty["closes_fds"], "-o", out, "-q", "--timeout", "60")
    _, err = proc.communicate(timeout=bound(60))  # the watchdog's 60 s is not what ends it
    assert proc.returncode == 1 and err.count("\n") <= 2 and "Traceback" not in err, err
    assert "closed its connection to the supervisor" in err and "module3" in err, err
    assert finished(out)["stopped"].startswith("the loop closed its connection")


def test_a_child_an_fmu_forks_ends_with_the_run_and_releases_its_output(faulty, tmp_path):
    """`vdcsim run … | cat` ends: the FMU's child held the run's stdout, and ignored SIGTERM."""
    out = tmp_path / "forks.mcap"
    proc = cli("run", faulty["forks"], "-o", out, "-q")
    stdout, err = proc.communicate(timeout=bound(120))  # EOF on stdout: no process holds it any more
    assert proc.returncode == 0, err
    assert left_in_session(proc.pid) == []


def test_a_nan_torque_is_named_at_its_fmu_before_the_plant_gets_it(faulty, tmp_path):
    out = tmp_path / "nan.mcap"
    proc = cli("run", faulty["nan"], "-o", out, "-q")
    _, err = proc.communicate(timeout=bound(120))
    assert proc.returncode == 1, err
    first = err.splitlines()[0]
    assert "FMU 'module3' (nan.fmu): its torque is nan at t = 0.05" in first, err
    assert "diverged" not in first


@pytest.mark.parametrize("sig", [signal.SIGHUP, signal.SIGQUIT])
def test_a_closed_terminal_or_ctrl_backslash_ends_the_run_in_order(tmp_path, sig):
    out, tmp = tmp_path / "sig.mcap", tmp_path / "tmp"
    tmp.mkdir()
    proc = cli("run", ROOT / "scenarios" / "paper_3module.yaml", "-o", out, "-q", "--set", "duration=30", tmp=tmp)
    partial = out.with_name(out.name + ".partial")
    until(lambda: partial.exists() and partial.stat().st_size >= 50_000, proc, "its log had periods")
    os.killpg(proc.pid, sig)  # a terminal signals its whole foreground group
    _, err = proc.communicate(timeout=bound(60))
    assert proc.returncode == 1 and err.strip().startswith("interrupted") and "Traceback" not in err, err
    assert finished(out)["stopped"] == "interrupted" and not partial.exists()
    assert list(tmp.iterdir()) == []  # the FMUs' temporary folder removed
    again = cli("run", ROOT / "scenarios" / "paper_3module.yaml", "-o", out, "-q", "--set", "duration=0.01")
    assert again.wait(timeout=bound(60)) == 0  # the name is free for the next run


def test_after_kill_9_recover_completes_the_log_the_next_run_cleans_up_and_goes(tmp_path):
    """vdcsim itself killed: its loop dies with it, its .partial and FMU folder stay; `recover`
    makes the log the run was to become and frees the name, the next run removes the folder."""
    out, tmp = tmp_path / "k.mcap", tmp_path / "tmp"
    tmp.mkdir()
    paper = ROOT / "scenarios" / "paper_3module.yaml"
    proc = cli("run", paper, "-o", out, "-q", "--set", "duration=30", tmp=tmp)
    partial = out.with_name(out.name + ".partial")
    until(lambda: partial.exists() and partial.stat().st_size >= 50_000, proc, "its log had periods")
    os.kill(proc.pid, signal.SIGKILL)  # the supervisor alone, as the OOM killer or a user would
    proc.wait()
    assert [p.name.startswith("vdcsim-run-") for p in tmp.iterdir()] == [True]
    refused = cli("run", paper, "-o", out, "-q", tmp=tmp)
    assert refused.wait(timeout=bound(60)) == 2 and "vdcsim recover" in refused.stderr.read()
    assert main(["recover", str(partial)]) == 0
    assert not partial.exists() and read_topics(out)["/joints"]["t"].size > 0  # indexed, read as any log
    again = cli("run", paper, "-o", out, "-q", "--set", "duration=0.01", tmp=tmp)
    assert again.wait(timeout=bound(60)) == 0
    assert list(tmp.iterdir()) == []


def test_no_output_replaces_an_input_of_its_command(tmp_path, capsys):
    scenario = tmp_path / "s.yaml"
    data = yaml.safe_load((ROOT / "scenarios" / "paper_3module.yaml").read_text())
    robot = tmp_path / "robot.yaml"
    robot.write_bytes((ROOT / "scenarios" / "robots" / "paper_3module.yaml").read_bytes())
    fmu = pd_builder()(tmp_path / "pd.fmu")
    data.update(robot=str(robot), duration=0.01)
    scenario.write_text(yaml.safe_dump(data))
    for target in (scenario, robot, fmu):
        before = target.read_bytes()
        assert main(["run", str(scenario), "-o", str(target), "-q"]) == 2
        assert "is not replaced" in capsys.readouterr().err and target.read_bytes() == before
    before = robot.read_bytes()
    assert main(["robot", str(robot), "--urdf", str(robot)]) == 2 and robot.read_bytes() == before


def test_a_dangling_partial_link_is_refused_not_followed(tmp_path, capsys):
    out, elsewhere = tmp_path / "x.mcap", tmp_path / "elsewhere.mcap"
    out.with_name("x.mcap.partial").symlink_to(elsewhere)
    assert main(["run", str(ROOT / "scenarios" / "paper_3module.yaml"), "-o", str(out), "-q", "--set",
                 "duration=0.01"]) == 2
    assert "x.mcap.partial is left by a writer" in capsys.readouterr().err and not elsewhere.exists()


def _fmu_with(tmp_path, name, description: bytes) -> Path:
    fmu = tmp_path / name
    with zipfile.ZipFile(pd_builder()(tmp_path / "pd.fmu")) as src, zipfile.ZipFile(fmu, "w",
                                                                                     zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            dst.writestr(item.filename, description if item.filename == "modelDescription.xml" else src.read(item))
    return fmu


def _with_module3(tmp_path, fmu: Path) -> Path:
    data = yaml.safe_load((ROOT / "scenarios" / "mixed_toolchain.yaml").read_text())
    data.update(extends=str(ROOT / "scenarios" / "paper_3module.yaml"))
    data["fmus"]["modules"][3]["path"] = str(fmu)
    path = tmp_path / f"{fmu.stem}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_library_named_outside_the_fmu_is_refused(tmp_path, capsys):
    text = (ROOT / "examples" / "pd_controller" / "modelDescription.xml").read_bytes()
    evil = _fmu_with(tmp_path, "evil.fmu", text.replace(b'modelIdentifier="pd_controller"',
                                                        b'modelIdentifier="../../../tmp/evil"'))
    assert main(["validate", str(_with_module3(tmp_path, evil))]) == 2
    assert "modelIdentifier '../../../tmp/evil' is not a plain file name" in capsys.readouterr().err


def test_an_fmu_of_a_million_variables_is_refused_before_it_is_parsed(tmp_path, capsys):
    text = (ROOT / "examples" / "pd_controller" / "modelDescription.xml").read_bytes()
    many = b"".join(b'<ScalarVariable name="v%d" valueReference="%d"><Real/></ScalarVariable>' % (i, i + 100)
                    for i in range(1_000_000))
    big = _fmu_with(tmp_path, "big.fmu", text.replace(b"<ModelVariables>", b"<ModelVariables>" + many))
    assert main(["validate", str(_with_module3(tmp_path, big))]) == 2
    assert "its modelDescription.xml has" in capsys.readouterr().err  # the bound checked before any parse


def test_a_yaml_merge_bomb_is_refused_before_it_is_expanded(tmp_path, capsys):
    lines = ["a0: &a0 {x: 1, y: 2}"] + [f"a{i}: &a{i} {{<<: [*a{i - 1}], b: {{<<: *a{i - 1}}}, c: [*a{i - 1}, *a{i - 1}]}}"
                                         for i in range(1, 40)]
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text("\n".join(lines) + "\n")
    assert len(bomb.read_bytes()) < 3000
    assert main(["validate", str(bomb)]) == 2
    assert "aliases and merge keys expanded" in capsys.readouterr().err  # counted before expanding (2^39 nodes)


def test_fmu_text_reaches_the_terminal_without_its_escape_sequences():
    shown = _text(b"retitled \x1b]0;pwned\x07, cleared \x1b[2J, hidden \x1b[8m" + b"x" * 5000)
    assert "\x1b" not in shown and "\x07" not in shown and "\\x1b]0;pwned\\x07" in shown and len(shown) <= 2100


class Listener:
    """A TCP server on the loopback that answers each connection with `answer` (nothing: None),
    in a thread that ends with the block."""

    def __init__(self, answer: bytes | None):
        self.answer, self.held, self.stop = answer, [], threading.Event()
        self.server = socket.socket()
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(8)
        self.server.settimeout(0.1)  # so that the thread sees the stop
        self.address = f"tcp://127.0.0.1:{self.server.getsockname()[1]}"
        self.thread = threading.Thread(target=self._serve, daemon=True)

    def _serve(self):
        while not self.stop.is_set():
            try:
                conn = self.server.accept()[0]
            except OSError:  # the timeout: look at the stop again
                continue
            self.held.append(conn)
            if self.answer is not None:
                conn.sendall(self.answer * 4)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join()
        for conn in self.held:
            conn.close()
        self.server.close()


def test_a_scheduler_that_answers_nothing_is_refused_in_bounded_time(tmp_path):
    """A listener that accepts and says nothing: the whole handshake is bounded, not only the
    connect. (In a process of its own: a Dask client leaves threads in the process it ran in.)"""
    quick = ROOT / "scenarios" / "network_study_quick.yaml"
    with Listener(None) as silent:
        proc = cli("sweep", quick, "--scheduler", silent.address, cwd=tmp_path)
        _, err = proc.communicate(timeout=bound(60))  # without the bound handshake: no answer, ever
        assert proc.returncode == 2 and "cannot reach a Dask scheduler" in err and "Traceback" not in err, err
        assert silent.held  # it connected, and was answered nothing
    proc = cli("sweep", quick, "--workers", "1000", cwd=tmp_path)
    _, err = proc.communicate(timeout=bound(60))
    assert proc.returncode == 2 and "at most" in err, err


def test_a_run_into_head_or_with_stdout_closed_keeps_its_exit_code(tmp_path):
    run = " ".join([sys.executable, "-m", "orchestrator.cli", "run", str(ROOT / "scenarios" / "paper_3module.yaml"),
                    "--set", "duration=0.02"])
    piped = subprocess.run(f"set -o pipefail; {run} -o {tmp_path / 'a.mcap'} | head -c 10", shell=True,
                           executable="/bin/bash", capture_output=True, text=True, timeout=bound(120))
    assert piped.returncode == 0 and "Traceback" not in piped.stderr, piped.stderr  # its output cut short, no more
    closed = subprocess.run(f"{run} -o {tmp_path / 'b.mcap'} >&-; echo $?", shell=True, executable="/bin/bash",
                            capture_output=True, text=True, timeout=bound(120))
    assert closed.stdout.strip() == "0" and summary_of(tmp_path / "b.mcap")["duration"] > 0, closed.stderr


def test_inspect_reads_valid_mcap_files_of_other_tools(tmp_path, capsys):
    from mcap.writer import Writer

    for name, options in (("nostats", {"use_statistics": False}),
                          ("nosummary", {"use_statistics": False, "use_summary_offsets": False, "use_chunking": False,
                                         "repeat_channels": False, "repeat_schemas": False})):
        path = tmp_path / f"{name}.mcap"
        with open(path, "wb") as f:
            w = Writer(f, **options)
            w.start()
            channel = w.register_channel("/a", "json", w.register_schema("x", "jsonschema", b"{}"))
            for t in (1, 2, 3):
                w.add_message(channel, t * 10**9, b"{}", t * 10**9)
            w.finish()
        assert main(["inspect", str(path)]) == 0
        out = capsys.readouterr().out
        assert "3 messages on 1 topics over 2.000 s" in out and "/a" in out, out


def test_a_slow_but_live_module_is_not_ended_by_the_watchdog(tmp_path):
    """vdcsim's own module FMU, 10 ms a step: its periods run as a block in C (periods 1–19, 190
    ticks of 3 modules, ~6 s), far longer than the watchdog's 1 s; every tick is progress, so the run
    finishes."""
    from fmus import variables
    from fmus.build import HERE, build_fmu
    from orchestrator.scenario.load import load_scenario
    from orchestrator.supervision.run import execute
    from tests.support.scenarios import scenario, write

    anchor = "int model_step(ModelData *m, double h, char *msg, size_t len) {"
    source = (HERE / "module" / "model.c").read_text()
    assert source.count(anchor) == 1
    model_c = tmp_path / "slow" / "model.c"
    model_c.parent.mkdir()
    model_c.write_text("#define _POSIX_C_SOURCE 200809L\n#include <time.h>\n" + source.replace(
        anchor, anchor + "\n    { struct timespec ts = {0, 10000000}; nanosleep(&ts, 0); }"))
    fmu = build_fmu(variables.module(), 2, tmp_path / "slow", model_c=model_c)
    timeout = round(bound(1.0), 1)
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.02, fmus={"module": str(fmu)},
                                                       watchdog={"timeout": timeout})))
    summary = execute(sc, robot, tmp_path / "slow.mcap")
    assert summary.stopped is None and summary.duration == pytest.approx(0.02)  # to its end, not "no progress"


def test_an_fmu_file_removed_during_the_run_does_not_cost_the_failures_message(faulty, tmp_path):
    data = yaml.safe_load(faulty["hangs"].read_text())
    fmu = tmp_path / "gone.fmu"
    fmu.write_bytes(Path(data["fmus"]["modules"][3]["path"]).read_bytes())
    data["fmus"]["modules"][3]["path"] = str(fmu)
    path = tmp_path / "gone.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "gone.mcap"
    proc = cli("run", path, "-o", out, "-q", "--timeout", str(round(bound(1.5), 1)))
    partial = out.with_name(out.name + ".partial")
    until(lambda: partial.exists() and len(read_topics(partial, recover=True).get("/joints", {}).get("t", ())) >= 20,
          proc, "20 periods were flushed")  # the loop has its FMUs unpacked and running
    fmu.unlink()  # the run goes on without the file
    _, err = proc.communicate(timeout=bound(60))
    assert proc.returncode == 1 and "in FMU 'module3' (gone.fmu), fmi2DoStep" in err, err
    assert "no progress" in finished(out)["stopped"]


def test_a_log_whose_folder_is_removed_during_the_run_says_so(tmp_path):
    folder = tmp_path / "logs"
    folder.mkdir()
    out = folder / "x.mcap"
    proc = cli("run", ROOT / "scenarios" / "paper_3module.yaml", "-o", out, "-q", "--set", "duration=30")
    partial = out.with_name(out.name + ".partial")
    until(partial.exists, proc, "its log was started")
    for item in folder.iterdir():
        item.unlink()
    folder.rmdir()
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=bound(60))
    assert proc.returncode == 1 and "its folder was removed while the file was written" in err, err
    assert "Traceback" not in err and err.count("\n") <= 2


def test_a_sweep_survives_fmus_that_close_its_descriptors_or_leave_children(faulty, tmp_path):
    """The same faults in a sweep's runs (forked by a Dask worker's loop server): each ends, the
    sweep finishes with their rows, and nothing of them is left in the sweep's session."""
    paths = [yaml.safe_load(faulty[name].read_text())["fmus"]["modules"][3]["path"] for name in ("closes_fds", "forks")]
    sweep = {"name": "faulty", "base": str(faulty["forks"]), "output": str(tmp_path / "out"),
             "set": {"duration": 0.1, "watchdog.timeout": round(bound(5.0), 1)},
             "axes": [{"key": "fmus.modules.3.path", "values": paths}]}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep))
    proc = cli("sweep", path, "--workers", "2")
    _, err = proc.communicate(timeout=bound(300))
    assert proc.returncode == 1 and "1 of 2 runs failed" in err and "Traceback" not in err, err
    rows = (tmp_path / "out" / "results.csv").read_text()
    assert "closed its connection to the supervisor" in rows and ",ok," in rows
    alive = left_in_session(proc.pid)  # the cluster's workers end as it closes
    assert not alive, [Path(f"/proc/{pid}/cmdline").read_bytes()[:200] for pid in alive]


@pytest.mark.parametrize("answer", [b"HTTP/1.1 200 OK\r\nContent-Length: 0\r\n\r\n", b"\xff" * 64])
def test_a_scheduler_address_of_another_server_is_refused(tmp_path, answer):
    """Another server's bytes (read as a frame length they ask for exabytes): exit 2, the address."""
    with Listener(answer) as other:
        proc = cli("sweep", ROOT / "scenarios" / "network_study_quick.yaml", "--scheduler", other.address,
                   cwd=tmp_path)  # its table would go to runs/ there
        _, err = proc.communicate(timeout=bound(60))
    assert proc.returncode == 2 and "cannot reach a Dask scheduler" in err and "Traceback" not in err, err
    assert "out of memory" not in err


def test_a_merge_bomb_on_the_command_line_is_refused_too(capsys):
    value = "{a0: &a0 {x: 1}, " + ", ".join(f"a{i}: &a{i} {{<<: [*a{i - 1}], b: [*a{i - 1}, *a{i - 1}]}}"
                                            for i in range(1, 40)) + "}"
    assert main(["validate", str(ROOT / "scenarios" / "paper_3module.yaml"), "--set", f"description={value}"]) == 2
    assert "aliases and merge keys expanded" in capsys.readouterr().err


def test_a_chatty_fmu_costs_a_bounded_memory():
    from orchestrator.fmi.fmu import MESSAGES, _MESSAGES2, _route2

    for i in range(10_000):  # what an FMU that logs at every step sends
        _route2(12345, b"fmu", 0, b"log", b"step %d: " % i + b"x" * 4000)
    kept = _MESSAGES2.pop(12345)
    assert len(kept) == MESSAGES and kept[-1].startswith("step 9999: ")
