"""The README and the docs stand alone and their examples run: every `vdcsim` line of their command
blocks, as written, in order, from a folder laid out like the clone — the ones said to need only
`make run` without any of the test packages or extras importable; every link points into the clone;
no history of the work (commit hashes, issue numbers) in what users read."""
import os
import re
import shlex
import subprocess
import sys
import textwrap

import pytest
import yaml

from tests.support.checks import ROOT

README = ROOT / "README.md"
REFERENCE = ROOT / "docs" / "reference.md"
DOCS = [README, *sorted((ROOT / "docs").rglob("*.md")), *sorted((ROOT / "fmus").glob("*/README.md"))]
# what `make test` adds to `make run`'s install: a command said to need only `make run` imports none
TEST_ONLY = ("pinocchio", "libcosimpy", "hypothesis", "pytest", "pythonfmu", "foxglove", "mcap_ros2", "xdist")
BLOCKER = textwrap.dedent(f"""
    import importlib.abc, sys
    class Absent(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in {TEST_ONLY!r}:
                raise ModuleNotFoundError(f"No module named '{{name}}' (not installed by make run)", name=name)
    sys.meta_path.insert(0, Absent())
""")


def blocks(text: str) -> list[tuple[str, list[str]]]:
    """Each command block (not YAML): the paragraph before it and its `vdcsim …` lines, without
    their comments."""
    out = []
    for m in re.finditer(r"^```(\w*)\n(.*?)^```", text, re.S | re.M):
        if m.group(1) in ("", "sh", "console"):
            lines = [line.split("  #")[0].strip() for line in m.group(2).splitlines() if line.startswith("vdcsim ")]
            if lines:
                out.append((text[:m.start()].rstrip().rsplit("\n\n", 1)[-1], lines))
    return out


def vdcsim(command: str, cwd, blocked: bool):
    env = dict(os.environ)
    if blocked:  # the packages of the test install made unimportable, as after `make run` alone
        (cwd / "blocker").mkdir(exist_ok=True)
        (cwd / "blocker" / "sitecustomize.py").write_text(BLOCKER)
        env["PYTHONPATH"] = str(cwd / "blocker")
    return subprocess.run([sys.executable, "-m", "orchestrator.cli", *shlex.split(command)[1:]], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)  # generous: the sweep on a busy machine


@pytest.mark.slow
@pytest.mark.parametrize("doc", [README, REFERENCE], ids=["README", "reference"])
def test_every_command_example_runs_as_written_with_what_it_says_it_needs(tmp_path, doc):
    found = blocks(doc.read_text())
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")  # the clone's layout; its outputs land here
    run_only = 0
    for before, commands in found:
        blocked = "make run" in before and "make test" not in before or doc == README
        run_only += blocked * len(commands)
        for command in commands:
            run = vdcsim(command, tmp_path, blocked)
            assert run.returncode == 0 and "Traceback" not in run.stderr, (command, run.stdout[-2000:], run.stderr)
    assert run_only >= 7
    if doc == REFERENCE:
        assert {c.split()[1] for _, cs in found for c in cs} >= {
            "run", "plot", "inspect", "validate", "schema", "sweep", "export-ssp", "export-plant", "recover", "build-fmus",
            "robot",
            "codegen", "layout", "--version", "embedded"}
        for made in ("runs/paper_3module.mcap", "runs/lossy_torques.svg", "runs/network_study_quick/results.png",
                     "runs/paper_3module.ssp", "runs/lossy.recovered.mcap", "build/my-fmus", "runs/paper_3module.urdf",
                     "runs/layout.json", "runs/lossy_arm.svg", "runs/arm_5module.mcap", "runs/arm.fmu",
                     "runs/closed_loop.ssp"):
            assert (tmp_path / made).exists(), made


def test_the_blocker_really_hides_the_test_packages(tmp_path):
    """Else the test above would prove nothing: the layout needs foxglove-sdk, an extra."""
    run = vdcsim("vdcsim layout --modules 3", tmp_path, blocked=True)
    assert run.returncode == 2 and "foxglove-sdk" in run.stderr and "Traceback" not in run.stderr, run.stderr


@pytest.mark.slow
def test_the_documented_sweep_file_runs_and_fills_its_table(tmp_path):
    text = REFERENCE.read_text()
    sweep = next(body for lang, body in re.findall(r"^```(\w*)\n(.*?)^```", text, re.S | re.M)
                 if lang == "yaml" and body.startswith("name: latency_study"))
    (tmp_path / "paper_3module.yaml").symlink_to(ROOT / "scenarios" / "paper_3module.yaml")
    (tmp_path / "sweep.yaml").write_text(sweep)
    run = subprocess.run([sys.executable, "-m", "orchestrator.cli", "sweep", "sweep.yaml", "--workers", "2"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    rows = (tmp_path / "runs" / "latency_study" / "results.csv").read_text().splitlines()
    points = len(yaml.safe_load(sweep)["axes"][0]["values"]) * 2 * 2
    assert len(rows) == 1 + points and (tmp_path / "runs" / "latency_study" / "results.png").exists()


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_docs_stand_alone_every_link_points_into_the_clone(doc):
    text = doc.read_text()
    assert "../shared" not in text and "/work/" not in text
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if re.match(r"[a-z]+://", target):
            continue
        assert (doc.parent / target).exists(), f"{doc.name}: {target}"


def test_no_history_of_the_work_in_the_project():
    """Users read the docs, the code's comments and the scenarios: what the project is, not how it
    came to be (no commit hashes, no issue numbers)."""
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    found = []
    for name in tracked:
        if not name.endswith((".md", ".py", ".yaml", ".c", ".h", ".txt", ".toml")) or name.startswith("fmus/generated"):
            continue
        for i, line in enumerate((ROOT / name).read_text(errors="replace").splitlines(), start=1):
            if re.search(r"\bissue #?\d+\b|\bissues #\d+|\bthe issue's\b|\b(commit|against|rev(ision)?) [0-9a-f]{7,40}\b"
                         r"|\([0-9a-f]{7}\)", line, re.I):
                found.append(f"{name}:{i}: {line.strip()}")
    assert not found, "\n".join(found)


def test_the_readme_is_short_and_says_what_vdcsim_is_first():
    lines = README.read_text().splitlines()
    assert len(lines) <= 150
    assert "Virtual Decomposition Control" in " ".join(lines[:6]) and "make run" in "\n".join(lines[:15])


@pytest.mark.parametrize("example", ["python_controller", "pinocchio_plant"])
def test_the_python_examples_say_what_they_need_where_pythonfmu_is_missing(tmp_path, example):
    (tmp_path / "sitecustomize.py").write_text(BLOCKER)
    run = subprocess.run([sys.executable, str(ROOT / "examples" / example / "build.py")],
                         env={**os.environ, "PYTHONPATH": str(tmp_path)}, capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and "is not installed" in run.stderr and "Traceback" not in run.stderr, run.stderr
    assert re.search(r"pythonfmu|pinocchio", run.stderr)
