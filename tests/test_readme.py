"""The README stands alone and its examples run: every `vdcsim` line of its code blocks, as
written, in order, from a folder laid out like the clone; every link it makes points into the clone."""
import re
import shlex
import subprocess
import sys

import pytest

from tests.support.checks import ROOT

README = ROOT / "README.md"
DOCS = [README, *sorted((ROOT / "docs").rglob("*.md")), *sorted((ROOT / "fmus").glob("*/README.md"))]


def commands(text: str) -> list[str]:
    """The `vdcsim …` lines of the fenced blocks that are not YAML, without their comments."""
    blocks = re.findall(r"^```(\w*)\n(.*?)^```", text, re.S | re.M)
    return [line.split("  #")[0].strip() for lang, body in blocks if lang in ("", "sh", "console")
            for line in body.splitlines() if line.startswith("vdcsim ")]


@pytest.mark.slow
def test_every_command_example_of_the_readme_runs_as_written(tmp_path):
    examples = commands(README.read_text())
    assert len(examples) >= 12 and {c.split()[1] for c in examples} >= {
        "run", "plot", "inspect", "validate", "schema", "sweep", "export-ssp", "recover", "build-fmus", "robot",
        "codegen", "layout", "--version"}
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")  # the clone's layout; its outputs land here
    for command in examples:
        run = subprocess.run([sys.executable, "-m", "orchestrator.cli", *shlex.split(command)[1:]], cwd=tmp_path,
                             capture_output=True, text=True, timeout=300)
        assert run.returncode == 0 and "Traceback" not in run.stderr, (command, run.stdout[-2000:], run.stderr)
    for made in ("runs/paper_3module.mcap", "runs/lossy_torques.svg", "runs/network_study_quick/results.png",
                 "runs/paper_3module.ssp", "runs/lossy.recovered.mcap", "build/my-fmus", "runs/paper_3module.urdf",
                 "runs/layout.json", "runs/lossy_arm.svg"):
        assert (tmp_path / made).exists(), made


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_docs_stand_alone_every_link_points_into_the_clone(doc):
    text = doc.read_text()
    assert "../shared" not in text and "/work/" not in text
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", text):
        if re.match(r"[a-z]+://", target):
            continue
        assert (doc.parent / target).exists(), f"{doc.name}: {target}"
