import os
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)  # the same examples every run
settings.load_profile("ci" if os.environ.get("CI") else "default")

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))  # test helpers (the Pinocchio oracle)

PAPER_ROBOT = ROOT / "scenarios" / "robots" / "paper_3module.yaml"


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


def rel_err(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """The four controller FMUs, built once per test session from the checked-in sources."""
    from fmus.build import build_all

    return build_all(tmp_path_factory.mktemp("fmus"), n_modules=3)


def assert_same_logs(a: dict, b: dict) -> None:
    """Two runs' numeric topics (runlog.read_topics) are bit-identical, NaN where NaN; neither is empty."""
    assert a.keys() == b.keys() and "/joints" in a
    assert len(a["/joints"]["t"]) > 0 and len(b["/joints"]["t"]) > 0
    for topic, fields in a.items():
        for name, values in fields.items():
            assert np.array_equal(values, b[topic][name], equal_nan=True), (topic, name)
