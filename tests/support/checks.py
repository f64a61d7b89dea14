"""Checks the tests share: relative errors, two runs' logs compared bit for bit (their numbers, or
every record as the file holds it), an FMU state restored."""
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


def assert_same_records(a: Path, b: Path) -> None:
    """Two MCAP logs hold the same records in the same order: topic, log and publish time, bytes."""
    from mcap.reader import make_reader

    def records(path):
        with open(path, "rb") as f:
            return [(channel.topic, m.log_time, m.publish_time, m.data)
                    for _, channel, m in make_reader(f).iter_messages(log_time_order=False)]

    ra, rb = records(a), records(b)
    assert len(ra) == len(rb) and len(ra) > 0, (len(ra), len(rb))
    for i, (x, y) in enumerate(zip(ra, rb)):
        assert x == y, (i, x[:3], y[:3])


def assert_state_restores(fmu, go_on) -> None:
    """An FMU's state (FMUInstance fmu, mid-run), taken, then restored and serialized and read back:
    each time go_on() (the next step's inputs, the step, the outputs) gives the same outputs."""
    raw, t = fmu.fmu, fmu.time
    get, set_, ser, des = (("getFMUState", "setFMUState", "serializeFMUState", "deserializeFMUState") if fmu.fmi3
                           else ("getFMUstate", "setFMUstate", "serializeFMUstate", "deSerializeFMUstate"))
    state = getattr(raw, get)()
    blob = getattr(raw, ser)(state)
    first = go_on()
    for restored in (state, getattr(raw, des)(blob)):
        getattr(raw, set_)(restored)
        fmu.time = t
        assert np.array_equal(go_on(), first)
