"""Every kind of bad input gets exit 2 and a message naming its source (file:line:key, --set, the
sweep's axis), no traceback, in bounded time; no command loses or corrupts a file. One test per
kind, driving the CLI as a user would (in a subprocess where a hang or a crash is what is tested)."""
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from orchestrator import cli
from orchestrator.log.runlog import read_metadata, read_topics, summary_of
from tests.support.checks import ROOT
from tests.support.cli import vdcsim as run_vdcsim
from tests.support.pace import bound
from tests.support.foreign import pd_builder
from tests.support.scenarios import scenario, write

PAPER = ROOT / "scenarios" / "paper_3module.yaml"


def vdcsim(*args, timeout=None, **kw):
    run = run_vdcsim(*args, timeout=timeout, **kw)
    assert "Traceback" not in run.stderr, run.stderr
    return run


def refused(run, *texts):
    assert run.returncode == 2, (run.returncode, run.stderr)
    for text in texts:
        assert text in run.stderr, (text, run.stderr)


@pytest.mark.parametrize("key, value, message", [
    ("duration", "1e308", "duration: Input should be less than or equal to 10000000"),
    ("rates.master", "5e-324", "rates.master: Input should be greater than or equal to 1"),
    ("rates.slave", "1e300", "rates.slave: Input should be less than or equal to 1000000"),
    ("duration", "5e6", "is 5e+09 periods; at most 1e+09"),
    ("name", "../../x", "name: '../../x' is not a plain name"),
])
def test_numbers_a_run_cannot_hold_are_refused_at_their_key(key, value, message):
    refused(vdcsim("validate", PAPER, "--set", f"{key}={value}"), f"--set {key}={value}: ", message)


def test_nesting_and_chains_too_deep_are_refused_not_a_recursion_error(tmp_path):
    deep = "[" * 3000 + "]" * 3000
    refused(vdcsim("validate", PAPER, "--set", f"description={deep}"), "the value is not YAML")
    previous = PAPER
    for i in range(40):  # an extends chain longer than MAX_EXTENDS
        path = tmp_path / f"s{i}.yaml"
        path.write_text(yaml.safe_dump({"extends": str(previous), "name": f"s{i}"}))
        previous = path
    refused(vdcsim("validate", previous), "extends: more than 16 scenarios extend one another")


@pytest.mark.parametrize("kind", ["fifo", "device", "folder", "large"])
def test_inputs_that_are_not_regular_files_or_too_large_are_refused_at_once(tmp_path, kind):
    path = tmp_path / "input.yaml"
    if kind == "fifo":
        os.mkfifo(path)  # reading it would block for ever
    elif kind == "device":
        path = Path("/dev/zero")  # reading it would never end
    elif kind == "folder":
        path.mkdir()
    else:
        path.write_text("name: big\n" + "description: " + "x" * (2 << 20) + "\n")  # 2 MiB
    # reading one would block or never end: each refusal must come in what a command's start takes
    # (a few seconds on a quiet machine), far below the bound (a timeout, stretched on a busy machine)
    limit = bound(30)
    refused(vdcsim("validate", path, timeout=limit), f"error: {path}: ")
    base = write(tmp_path, {**scenario(), "extends": str(path)}, "extends.yaml")
    refused(vdcsim("validate", base, timeout=limit), str(path))
    fmu = write(tmp_path, {**scenario(), "fmus": {"module": str(path)}}, "fmu.yaml")
    refused(vdcsim("validate", fmu, timeout=limit), "fmus.module: ")


@pytest.mark.parametrize("content, message", [
    (b"", "is not an FMU: not a zip archive"),
    (b"PK\x03\x04 not really", "is not an FMU: not a zip archive"),
    ("no_md", "is not an FMU: it has no modelDescription.xml"),
    ("bad_md", "its modelDescription.xml cannot be read"),
])
def test_files_that_are_not_fmus_are_refused_with_what_is_wrong(tmp_path, content, message):
    fmu = tmp_path / "x.fmu"
    if isinstance(content, bytes):
        fmu.write_bytes(content)
    else:
        with zipfile.ZipFile(fmu, "w") as z:
            z.writestr("modelDescription.xml" if content == "bad_md" else "readme.txt", "<fmiModelDescription")
    path = write(tmp_path, {**scenario(), "fmus": {"module": str(fmu)}})
    refused(vdcsim("validate", path), f"fmus.module: {fmu}: {message}")


def test_an_fmu_that_unpacks_to_too_much_is_refused_before_a_byte_is_written(tmp_path, monkeypatch, capsys):
    from orchestrator.fmi import portmap

    fmu = pd_builder()(tmp_path / "pd.fmu")
    monkeypatch.setattr(portmap, "MAX_UNPACKED_BYTES", 10_000)  # the example is ~30 kB unpacked
    data = yaml.safe_load((ROOT / "scenarios" / "mixed_toolchain.yaml").read_text())
    data["extends"], data["fmus"]["modules"][3]["path"] = str(PAPER), str(fmu)
    path = tmp_path / "mixed.yaml"
    path.write_text(yaml.safe_dump(data))
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "fmus.modules[3].path: " in err and "an FMU may unpack to at most 100000 files, 10000 bytes" in err, err
    from orchestrator.fmi.fmu import FMUError, FMUInstance

    with pytest.raises(FMUError, match="an FMU may unpack to at most 100000 files, 10000 bytes"):
        FMUInstance(fmu, "module3", into=tmp_path / "unpacked")
    assert not (tmp_path / "unpacked").exists()


def test_a_missing_example_fmu_is_named_with_the_command_that_builds_it(tmp_path, capsys):
    example = tmp_path / "pd_controller"
    example.mkdir()
    (example / "build.py").write_text("")  # an example shipped as source: its FMU is not built yet
    data = yaml.safe_load((ROOT / "scenarios" / "mixed_toolchain.yaml").read_text())
    data["extends"], data["fmus"]["modules"][3]["path"] = str(PAPER), str(example / "pd_controller.fmu")
    path = tmp_path / "mixed.yaml"
    path.write_text(yaml.safe_dump(data))
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"pd_controller.fmu' not found; it is built by: python {example / 'build.py'}" in err, err
    (example / "build.py").unlink()
    assert cli.main(["validate", str(path)]) == 2
    assert "pd_controller.fmu' not found\n" in capsys.readouterr().err


def test_what_validate_accepts_the_run_accepts_parameters_and_master_size(tmp_path):
    from orchestrator.fmi.fmu_cache import default_fmu

    fmu = pd_builder()(tmp_path / "pd.fmu")
    data = yaml.safe_load((ROOT / "scenarios" / "mixed_toolchain.yaml").read_text())
    data["extends"], data["fmus"]["modules"][3]["path"] = str(PAPER), str(fmu)
    data["fmus"]["modules"][3]["parameters"]["kq"] = 1.0
    path = tmp_path / "mixed.yaml"
    path.write_text(yaml.safe_dump(data))
    refused(vdcsim("validate", path), "fmus.modules[3].parameters: pd.fmu: parameter 'kq': the FMU has no such variable")
    for n in (2, 4):  # a master built for another number of modules than the robot has
        master = default_fmu("master", n, 2, tmp_path / "cache")
        refused(vdcsim("validate", PAPER, "--set", f"fmus.master={master}"),
                f"{master.name} is a master for {n} modules; the robot has 3")


def test_a_misspelled_or_invalid_set_is_blamed_on_the_set_and_integer_keys_are_reachable(tmp_path):
    refused(vdcsim("validate", PAPER, "--set", "netwrk.loss=0.1"), "error: --set netwrk.loss=0.1: netwrk: unknown key")
    refused(vdcsim("validate", PAPER, "--set", "network.loss=2"), "--set network.loss=2: network.loss: ")
    from orchestrator.scenario.load import load_scenario

    fmu = pd_builder()(tmp_path / "pd.fmu")
    data = yaml.safe_load((ROOT / "scenarios" / "mixed_toolchain.yaml").read_text())
    data["extends"], data["fmus"]["modules"][3]["path"] = str(PAPER), str(fmu)
    path = tmp_path / "mixed.yaml"
    path.write_text(yaml.safe_dump(data))
    sc, _ = load_scenario(path, ["fmus.modules.3.parameters.kp=250"])
    assert sc.fmus.modules[3].parameters["kp"] == 250.0


def test_outputs_below_a_file_or_with_a_second_writer_are_refused(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    refused(vdcsim("run", PAPER, "-o", blocker / "run.mcap", "-q"), f"{blocker / 'run.mcap'}: cannot make its folder")
    refused(vdcsim("export-ssp", PAPER, "-o", "/sys/x.ssp"), "cannot write in /sys: ")  # no file is made there, root or not
    from orchestrator.log.outputs import locked

    out = tmp_path / "busy.mcap"
    with locked(out):  # another writer holds it: a run to the same file is refused, the name is untouched
        refused(vdcsim("run", PAPER, "-o", out, "-q", "--set", "duration=0.01"), "another vdcsim is writing it")
    assert not out.exists()
    assert vdcsim("run", PAPER, "-o", out, "-q", "--set", "duration=0.01").returncode == 0
    refused(vdcsim("recover", out, "-o", out), "is the file being recovered")
    assert summary_of(out)["duration"] == pytest.approx(0.01)  # untouched
    refused(vdcsim("export-ssp", PAPER, "-o", tmp_path), "is a folder; give the name of a file to write")
    for _ in range(2):  # an existing package is replaced whole
        assert vdcsim("export-ssp", PAPER, "-o", tmp_path / "net.ssp").returncode == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["busy.mcap", "file", "net.ssp"]  # no .partial, no .lock


def test_logs_that_cannot_be_read_are_refused_with_what_they_are(tmp_path):
    refused(vdcsim("inspect", tmp_path), "is a folder, not an MCAP log")
    refused(vdcsim("recover", tmp_path), "is a folder, not an MCAP log")
    refused(vdcsim("plot", tmp_path), "is a folder, not an MCAP log")
    refused(vdcsim("inspect", ROOT / "README.md"), "README.md: not an MCAP file (expected a run's log)")
    empty = tmp_path / "empty.mcap"  # a run that failed before its first period
    from orchestrator.log.runlog import RunLog

    log = RunLog(empty, 0.1)
    log.metadata("scenario", {"yaml": "name: x"})
    log.close()
    refused(vdcsim("plot", empty), "the log has no period to plot")
    cut = tmp_path / "cut.mcap"  # a log cut short: it is one, and recover can rebuild it
    cut.write_bytes(empty.read_bytes()[:-100])
    refused(vdcsim("inspect", cut), "not a complete MCAP file", "vdcsim recover")


@pytest.mark.parametrize("duration", ["1e9", "nan", "-1", "0"])
def test_robot_command_refuses_durations_it_cannot_evaluate(duration):
    refused(vdcsim("robot", ROOT / "scenarios" / "robots" / "paper_3module.yaml", "--duration", duration, timeout=bound(30)),
            "--duration: ")


def test_sweeps_too_large_or_misconfigured_are_refused_before_anything_runs(tmp_path):
    base = write(tmp_path, scenario(duration=0.02), "base.yaml")
    sweep = {"name": "big", "base": base.name, "output": "out",
             "axes": [{"key": "seed", "range": {"start": 0, "stop": 1, "num": 10_000}},
                      {"key": "network.loss", "values": [0.0, 0.1]}]}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep))
    refused(vdcsim("sweep", path, timeout=bound(60)), "axes: the axes make 20000 runs (10000 × 2); a sweep has at most 10000")
    sweep["axes"] = [{"key": "seed", "range": {"start": 0, "stop": 1, "num": 100_000_000}}]
    path.write_text(yaml.safe_dump(sweep))
    refused(vdcsim("sweep", path, timeout=bound(60)), "axes[0].range.num: Input should be less than or equal to 10000")
    sweep["axes"] = [{"key": "seed", "values": [1]}]
    path.write_text(yaml.safe_dump(sweep))
    for workers in ("0", "-1", "x"):
        refused(vdcsim("sweep", path, "--workers", workers, timeout=bound(60)), "--workers")
    refused(vdcsim("sweep", path, "--scheduler", "not an address", timeout=bound(60)), "--scheduler: cannot reach")
    assert not (tmp_path / "out" / "results.csv").exists()


@pytest.mark.slow
def test_a_run_leaves_no_unpacked_fmus_behind_also_when_it_fails(tmp_path):
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    env = {**os.environ, "TMPDIR": str(scratch)}
    assert vdcsim("run", PAPER, "-o", tmp_path / "ok.mcap", "-q", "--set", "duration=0.02", env=env).returncode == 0
    failing = vdcsim("run", PAPER, "-o", tmp_path / "bad.mcap", "-q", "--set", "duration=0.2", "--set",
                     "divergence.max_error=1e-7", env=env)
    assert failing.returncode == 1 and "diverged" in failing.stderr
    assert list(scratch.iterdir()) == []


@pytest.mark.slow
def test_a_burst_of_signals_leaves_a_finished_log_and_one_line(tmp_path):
    out = tmp_path / "burst.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", str(PAPER), "-o", str(out), "-q",
                             "--set", "duration=30"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    partial, deadline = out.with_name(out.name + ".partial"), time.monotonic() + bound(60)
    while time.monotonic() < deadline and (not partial.exists() or partial.stat().st_size < 100_000):
        time.sleep(0.05)
    for _ in range(20):
        proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=bound(30))
    assert proc.returncode == 1 and "Traceback" not in err and err.count("\n") <= 3, err
    assert summary_of(out)["stopped"].startswith("interrupted") and "scenario" in read_metadata(out)
    assert len(read_topics(out)["/joints"]["t"]) > 0


def test_a_signal_before_the_run_starts_is_an_orderly_interrupt(tmp_path):
    out = tmp_path / "early.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", str(PAPER), "-q", "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(0.3)  # the CLI is importing its modules (its handlers are installed before them)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=bound(60))
    assert proc.returncode == 1 and "interrupted" in err and "Traceback" not in err, err
    assert not out.exists() or summary_of(out)["stopped"] == "interrupted"


def test_a_signal_during_a_commands_imports_stops_it_once_they_are_done():
    """An import cut by KeyboardInterrupt leaves a C extension that cannot be imported again: a command
    imports under interrupts.deferred(), which holds the signal until the block ends."""
    code = ("import os, signal\nfrom orchestrator.process import interrupts\ninterrupts.install()\ninterrupts.arm()\n"
            "try:\n    with interrupts.deferred():\n        os.kill(os.getpid(), signal.SIGTERM)\n"
            "        print('the imports went on', flush=True)\nexcept KeyboardInterrupt:\n    print('then it stopped')\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=bound(60))
    assert run.stdout.splitlines() == ["the imports went on", "then it stopped"], run.stdout + run.stderr


def test_a_long_flush_interval_still_writes_to_the_disk_as_the_run_goes(tmp_path):
    """The log's chunks reach the disk as they fill, whatever logging.flush_interval says."""
    out = tmp_path / "long.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "run", str(PAPER), "-o", str(out), "-q",
                             "--set", "duration=20", "--set", "logging.flush_interval=1000"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    partial, deadline = out.with_name(out.name + ".partial"), time.monotonic() + bound(60)
    while time.monotonic() < deadline and (not partial.exists() or partial.stat().st_size < 2_000_000):
        time.sleep(0.05)
    written = partial.stat().st_size
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=bound(30))
    assert written >= 2_000_000 and proc.returncode == 1


TINY = Path(tempfile.mkdtemp(prefix="vdcsim-cli-fuzz-"))
write(TINY, scenario(duration=0.002), "tiny.yaml")
(TINY / "sweep.yaml").write_text(yaml.safe_dump({"name": "tiny", "base": "tiny.yaml", "output": str(TINY / "sw"),
                                                 "axes": [{"key": "seed", "values": [1, 2]}]}))
WORDS = ["run", "validate", "sweep", "plot", "inspect", "recover", "export-ssp", "robot", "build-fmus", "schema",
         "codegen", "-o", "--set", "--timeout", "--duration", "--workers", "--scheduler", "-q", "--check",
         "--modules", "--out", "--help", str(TINY / "tiny.yaml"), str(TINY / "sweep.yaml"),
         str(ROOT / "scenarios" / "robots" / "paper_3module.yaml"), str(ROOT / "README.md"), "/dev/null", "/", "",
         "duration=0.002", "duration=1e308", "network.loss=nan", "x=1", "=", "nan", "-1", "0", "1e9", "3", "\x00",
         "é", "--", "-"]


COMMANDS = ["run", "validate", "sweep", "plot", "inspect", "recover", "export-ssp", "robot", "schema"]
ARG = st.sampled_from(WORDS) | st.text(max_size=8)
# mostly a command and what follows it (so that commands' own checks are reached), else anything
ARGV = st.builds(lambda command, rest: [command, *rest], st.sampled_from(COMMANDS), st.lists(ARG, max_size=5)) | \
    st.lists(ARG, max_size=6)


@settings(max_examples=int(os.environ.get("VDCSIM_CLI_EXAMPLES", 60)), deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(argv=ARGV)
def test_random_command_lines_end_with_an_exit_code_never_a_traceback(argv, tmp_path_factory, capsys):
    """Any argument vector: 0, 1 or 2 (argparse's usage errors are 2 too), never an escaping exception.
    Outputs go to a scratch folder (the working directory), so nothing is written into the tree."""
    if "codegen" in argv or "build-fmus" in argv:  # developer tools that rewrite the tree's sources
        argv = [a for a in argv if a not in ("codegen", "build-fmus")]
    os.chdir(tmp_path_factory.mktemp("cli"))
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse: --help (0) and usage errors (2)
        code = exc.code
    finally:
        os.chdir(ROOT)
    assert code in (0, 1, 2), (argv, code)
    assert "Traceback" not in capsys.readouterr().err


def test_unexpected_errors_are_one_line_and_the_traceback_on_request(tmp_path):
    """A bug (here: one injected into the plot command at start-up) is one line, and VDCSIM_TRACEBACK=1
    shows where."""
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{ROOT}"}
    (tmp_path / "sitecustomize.py").write_text(
        "import orchestrator.apps.plots as p\ndef boom(*a, **k):\n    raise TypeError('injected')\np.plot_run = boom\n")
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "plot", str(PAPER)], capture_output=True, text=True,
                         env=env, timeout=bound(60))
    assert run.returncode == 1 and run.stderr.strip() == ("error: internal error: TypeError: injected (a bug in vdcsim; "
                                                          "VDCSIM_TRACEBACK=1 shows where, for a report)"), run.stderr
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "plot", str(PAPER)], capture_output=True, text=True,
                         env={**env, "VDCSIM_TRACEBACK": "1"}, timeout=bound(60))
    assert run.returncode == 1 and "Traceback" in run.stderr and "injected" in run.stderr


def test_key_paths_are_the_users_keys_not_pydantics_member_names():
    run = vdcsim("validate", PAPER, "--set", "network.latency={type: normal, mean: -1, std: 0}")
    refused(run, "network.latency.mean: Input should be greater than or equal to 0")
    assert ".normal." not in run.stderr
    run = vdcsim("validate", PAPER, "--set", "trajectory={type: quintic, end: x, duration: 1}")
    refused(run, "trajectory.end: Input should be a valid number (got 'x'); or: Input should be a valid list")
    assert len(run.stderr.splitlines()) == 1  # one value tried as each member of a union: one problem


def test_version_quiet_and_plain_output_where_it_is_not_a_terminal(tmp_path):
    run = vdcsim("--version")
    assert run.returncode == 0 and run.stdout.startswith("vdcsim ") and run.stdout.split()[1][0].isdigit()
    run = vdcsim("run", PAPER, "-q", "-o", tmp_path / "q.mcap", "--set", "duration=0.01")
    assert run.returncode == 0 and run.stdout == "" and run.stderr == ""  # -q: nothing but errors
    run = vdcsim("robot", ROOT / "scenarios" / "robots" / "paper_3module.yaml")  # stdout is a pipe here
    assert "1.3e+04/1.8e+04/2.3e+04" in run.stdout and "\x1b[" not in run.stdout  # not cut, no colour codes
    run = vdcsim("run", PAPER, "-o", tmp_path / "t.mcap", "--set", "duration=0.01")
    lines = run.stdout.splitlines()
    assert any(line.startswith("0.01 s simulated in ") and line.endswith(" real time)") for line in lines)
    assert "messages: 0 late, 0 lost, 0 not sent (skipped cycles)" in lines  # one line, not wrapped


def test_messages_name_the_value_given_suggest_the_key_or_choice_meant_and_hint_at_units(tmp_path):
    refused(vdcsim("validate", PAPER, "--set", "netwrk.loss=0.1"), "netwrk: unknown key (did you mean 'network'?)")
    refused(vdcsim("validate", PAPER, "--set", "network.latency={type: normal, mean: 1, stdd: 0}"),
            "network.latency.stdd: unknown key (did you mean 'std'?)")
    refused(vdcsim("validate", PAPER, "--set", "plant.variant=complient"),
            "(got 'complient'; did you mean 'compliant'?)")
    refused(vdcsim("validate", PAPER, "--set", "rates.master=10 kHz"),
            "rates.master: Input should be a valid number (got '10 kHz'); numbers are plain SI values without a unit")
    data = scenario()
    data["plant"]["stepp"] = 1e-4  # line 7
    data["duration"] = -1  # line 3
    run = vdcsim("validate", write(tmp_path, data))
    lines = [line for line in run.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 2 and ":3: duration" in lines[0] and "plant.stepp: unknown key (did you mean 'step'?)" in \
        lines[1], run.stderr  # sorted by line


def test_inspect_prints_readable_text_and_json_for_scripts(tmp_path):
    import json

    out = tmp_path / "i.mcap"
    assert vdcsim("run", PAPER, "-q", "-o", out, "--set", "duration=0.01").returncode == 0
    text = vdcsim("inspect", out).stdout
    assert "summary: 0.01 s simulated in " in text and "stopped: no, it ran to its end" in text
    assert "  joint 2: max |e| " in text and "\\u" not in text and "{" not in text  # no raw JSON
    data = json.loads(vdcsim("inspect", out, "--json").stdout)
    assert data["summary"] == summary_of(out) and {t["topic"] for t in data["topics"]} >= {"/joints", "/tf"}
    assert data["versions"]["fmu.module"].startswith("vdc_module.fmu sha256:")


UNIT = re.compile(r"(\b(s|Hz|rad|deg|m|kg|N|J|bit|bits)\b|/s|kg m|N m|m/s|rad/s|probability|fraction|dimensionless|"
                  r"scale|ratio|× |multiple|factor|count|the unit the FMU declares)")


def test_the_schema_names_every_key_with_its_meaning_and_every_quantity_with_its_unit():
    import json

    from orchestrator.scenario.model import Scenario
    from orchestrator.scenario.reference import all_models

    missing, unitless = [], []
    for model in all_models(Scenario):
        for name, field in model.model_fields.items():
            where = f"{model.__name__}.{field.alias or name}"
            if not field.description:
                missing.append(where)
            elif "float" in str(field.annotation) and not UNIT.search(field.description):
                unitless.append(f"{where}: {field.description}")
    assert missing == [] and unitless == [], (missing, unitless)
    run = vdcsim("schema")
    schema = json.loads(run.stdout)
    assert schema["$schema"].startswith("https://json-schema.org/")
    assert "\\\\u" not in run.stdout and "θ" in run.stdout  # UTF-8, not escapes
    page = vdcsim("schema", "--markdown").stdout
    assert page == (ROOT / "docs" / "scenario-reference.md").read_text().rstrip("\n") + "\n", \
        "docs/scenario-reference.md is stale: vdcsim schema --markdown > docs/scenario-reference.md"


def test_a_trajectory_that_does_not_start_at_rest_is_valid_but_warned_about(tmp_path):
    """A sinusoid at phase 0 puts the arm in motion at t = 0 (the torque transient a real start
    would not have): validate and run say so on stderr, -q does not; at phase π/2 it starts at rest."""
    moving = "trajectory={type: sinusoid, amplitude: 0.01, frequency: 1.0}"
    at_rest = "trajectory={type: sinusoid, amplitude: 0.01, frequency: 1.0, phase: 1.5707963267948966}"
    warned = vdcsim("validate", PAPER, "--set", moving)
    assert warned.returncode == 0
    assert re.search(r"^warning: .*paper_3module.yaml: trajectory: the desired velocity at t = 0 is not zero "
                     r"\(joint 1: 0.06283 rad/s, joint 2: 0.06283 rad/s, joint 3: 0.06283 rad/s\)", warned.stderr,
                     re.M), warned.stderr
    assert vdcsim("validate", PAPER, "--set", at_rest).stderr == ""
    quiet = vdcsim("run", PAPER, "-q", "--set", moving, "--set", "duration=0.01", "-o", tmp_path / "q.mcap")
    assert (quiet.returncode, quiet.stdout, quiet.stderr) == (0, "", "")
    loud = vdcsim("run", PAPER, "--set", moving, "--set", "duration=0.01", "-o", tmp_path / "l.mcap")
    assert loud.returncode == 0 and "warning:" in loud.stderr


def test_a_scenario_given_where_a_robot_is_asked_for_is_named_as_one_with_its_robot():
    run = vdcsim("robot", PAPER)
    refused(run, "paper_3module.yaml: this is a scenario (keys ", "not a robot description; its robot is ",
            "scenarios/robots/paper_3module.yaml")
    assert len(run.stderr.splitlines()) == 1 and "unknown key" not in run.stderr
    refused(vdcsim("robot", ROOT / "scenarios" / "paper_3module_compliant.yaml"), "this is a scenario (keys ")


def test_a_link_angle_estimate_without_the_drive_it_estimates_is_refused_naming_the_keys():
    compliant = ROOT / "scenarios" / "paper_3module_compliant_dual.yaml"
    refused(vdcsim("validate", compliant, "--set", "plant.encoder.side=link"),
            "controller.compliance.mode: 'dual' reads the motor encoder: it needs plant.encoder.side: motor")
    run = vdcsim("validate", compliant, "--set", "plant.variant=rigid")
    refused(run, "'dual' estimates a harmonic drive's wind-up: it needs plant.variant: compliant")
    assert "paper_3module_compliant_dual.yaml:10:" in run.stderr  # where the key is written
    refused(vdcsim("validate", compliant, "--set", "controller.compliance.mode=duall"),
            "did you mean 'dual'?")
