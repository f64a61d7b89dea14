"""Property: any mutation of a valid scenario either validates or exits with code 2 and messages
that name the file (and the line and key where there is one) — never a Python traceback; and a
mutation that makes the scenario invalid by construction (an unknown key, a non-finite or unit-
carrying number, no mapping at all) is refused."""
import contextlib
import copy
import io
import math
import tempfile
from collections import Counter
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tests.support.scenarios import scenario

from orchestrator import cli

pytestmark = pytest.mark.slow  # closed-loop runs and subprocesses: pytest -m 'not slow' skips them

BASE = scenario(network={"latency": {"type": "normal", "mean": 1e-5, "std": 1e-6}, "loss": 0.01},
                controller={"lambda": 40.0, "K_A": [200, 200, 200, 2, 2, 2], "adaptation": {"rho_link": 100.0}})


def paths(node, prefix=()):
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += paths(v, prefix + (i,))
    return out


KEY_PATHS = paths(BASE)
WEIRD = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12), st.text(max_size=12),
                  st.lists(st.integers(), max_size=3), st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
                  st.sampled_from(["3 ms", "0.5 kg", "90 deg", "1e4 N.m/rad", "fast"]))
NUMBERS = st.sampled_from([-1.0, 0.0, -1e-300, 1e300, 1e-300, -1e6, 2.5, 10**20])
NONFINITE = st.sampled_from([math.nan, math.inf, -math.inf])


def at(data, path):
    for p in path[:-1]:
        data = data[p]
    return data, path[-1]


def anchored(text: str) -> str:
    """The same scenario with an anchor in a merge key (YAML's own means of reuse)."""
    rates = "rates:\n  master: 1000\n  slave: 10000"
    assert rates in text
    return text.replace(rates, "rates: {<<: &d {master: 1000}, slave: 10000}")


@st.composite
def mutants(draw):
    """(kind, invalid: True where the mutation cannot give a valid scenario, the file's bytes)."""
    kind = draw(st.sampled_from(["delete", "rename", "retype", "number", "nonfinite", "unit", "empty", "binary",
                                 "anchors", "huge", "text"]))
    data = copy.deepcopy(BASE)
    if kind in ("delete", "rename", "retype", "number", "nonfinite", "unit"):
        path = draw(st.sampled_from(KEY_PATHS))
        parent, key = at(data, path)
        invalid = False
        if kind == "delete":
            del parent[key]
        elif kind == "rename" and isinstance(parent, dict):
            parent[str(key) + draw(st.sampled_from(["_", "s", "X"]))] = parent.pop(key)
            invalid = True  # an unknown key
        elif kind == "retype":
            parent[key] = draw(WEIRD)
        elif kind == "number":
            parent[key] = draw(NUMBERS)
        elif kind == "nonfinite":
            parent[key] = draw(NONFINITE)
            invalid = True  # no key takes a NaN or an infinity
        elif kind == "unit":
            parent[key] = f"{draw(st.floats(0, 10, allow_nan=False)):g} {draw(st.sampled_from(['ms', 'kg', 'deg', 'Hz']))}"
            invalid = path != ("name",)  # numbers carry no units; only the name is free text
        return kind, invalid, yaml.safe_dump(data).encode()
    if kind == "empty":
        return kind, True, draw(st.sampled_from([b"", b"\n", b"# nothing\n", b"---\n"]))
    if kind == "binary":
        return kind, True, draw(st.binary(min_size=1, max_size=200))
    if kind == "anchors":
        text = yaml.safe_dump(data)
        return kind, False, anchored(text).encode()
    if kind == "huge":
        n = draw(st.sampled_from([10, 30]))
        lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"] + [
            f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
        return kind, True, ("\n".join(lines) + f"\nname: huge\nduration: *a{min(8, n)}\n").encode()
    return kind, True, draw(st.text(max_size=300)).encode()  # no text of 300 characters holds a whole scenario


def validate(content: bytes) -> tuple[int, str, Path]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mutant.yaml"
        path.write_bytes(content)
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = cli.main(["validate", str(path)])
        return code, err.getvalue(), path


def test_every_mutant_validates_or_exits_2_without_traceback():
    tried, refused = Counter(), Counter()

    @settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
    @given(mutants())
    def property_(mutant):
        kind, invalid, content = mutant
        tried[kind] += 1
        code, text, path = validate(content)
        assert code in (0, 2), text
        assert "Traceback" not in text
        if invalid:
            assert code == 2, f"{kind} mutant accepted:\n{content[:400]!r}"
        if code == 2:
            refused[kind] += 1
            lines = [ln for ln in text.splitlines() if ln.startswith("error:")]
            assert lines and all(str(path) in ln for ln in lines), text

    property_()
    total = sum(tried.values())
    print(f"\n{total} scenario mutants tried (refused): " + ", ".join(
        f"{k} {v} ({refused[k]})" for k, v in sorted(tried.items())))
    assert total == 400 and len(tried) == 11  # every kind drawn


def test_the_base_scenario_and_its_harmless_mutations_validate():
    assert validate(yaml.safe_dump(BASE).encode())[0] == 0
    assert validate(anchored(yaml.safe_dump(BASE)).encode())[0] == 0
