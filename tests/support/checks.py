"""Checks the tests share: relative errors, two runs' logs compared bit for bit."""
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent.parent
PAPER_ROBOT = ROOT / "scenarios" / "robots" / "paper_3module.yaml"


def rel_err(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def assert_same_logs(a: dict, b: dict) -> None:
    """Two runs' numeric topics (runlog.read_topics) are bit-identical, NaN where NaN; neither is empty."""
    assert a.keys() == b.keys() and "/joints" in a
    assert len(a["/joints"]["t"]) > 0 and len(b["/joints"]["t"]) > 0
    for topic, fields in a.items():
        for name, values in fields.items():
            assert np.array_equal(values, b[topic][name], equal_nan=True), (topic, name)
