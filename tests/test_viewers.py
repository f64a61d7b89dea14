"""What other tools and readers expect of the artefacts: records in log-time order on every kind
of network (`mcap doctor --strict-message-order`, streaming players), a translation in every
/tf transform (Rerun refuses one without), figures that say which run they show and the paper's
bound, in units that fit, with labels readable on their cells."""
import re

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory
from tests.support.checks import ROOT
from tests.support.scenarios import scenario, write

from orchestrator.apps.plots import angle_unit, ink, plot_run
from orchestrator.log.runlog import read_topics, scenario_of
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute

NETWORKS = {
    "ideal": {},
    "lossy": {"latency": {"type": "uniform", "low": 5e-5, "high": 1.5e-4}, "loss": 0.05},
    "bus": {"latency": {"type": "bus"}, "compute_slave": {"type": "fixed", "value": 2e-5}},
    "late": {"latency": {"type": "normal", "mean": 2e-4, "std": 1e-4}, "policy": "skip"},
}


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """A short run on each kind of network, with every topic on (sensors, deliveries, power flows)."""
    out = {}
    for name, network in NETWORKS.items():
        folder = tmp_path_factory.mktemp(name)
        sc, robot = load_scenario(write(folder, scenario(name=name, duration=0.06, network=network,
                                                           logging={"sensors": True, "power_flow_rate": 200.0})))
        execute(sc, robot, folder / f"{name}.mcap")
        out[name] = folder / f"{name}.mcap"
    return out


def records(path):
    with open(path, "rb") as f:
        return [r for r in StreamReader(f, skip_magic=False).records if isinstance(r, Message)]


@pytest.mark.parametrize("network", NETWORKS)
def test_records_are_written_in_log_time_order(logs, network):
    messages = records(logs[network])
    times = np.array([m.log_time for m in messages], dtype=np.int64)
    later = np.flatnonzero(np.diff(times) < 0)
    assert len(messages) > 300 and later.size == 0, f"record {later[:1] + 1} goes back in time"


def test_every_frame_transform_has_a_translation(logs):
    with open(logs["ideal"], "rb") as f:
        transforms = [tf for _, _, _, msg in make_reader(f, decoder_factories=[DecoderFactory()])
                      .iter_decoded_messages(topics=["/tf"]) for tf in msg.transforms]
    assert transforms and all(tf.HasField("translation") for tf in transforms)
    assert {tf.child_frame_id for tf in transforms} >= {"A1", "A2", "A3"}  # decoded from the file's bytes


def test_figures_name_their_run_and_draw_the_papers_bound(logs, tmp_path):
    files = {f.stem.rsplit("_", 1)[1]: f.read_text() for f in plot_run(logs["bus"], tmp_path, "svg")}
    assert set(files) == {"positions", "errors", "torques", "arm", "latency"}
    for figure, svg in files.items():
        assert "<!-- bus: " in svg, figure  # matplotlib's SVG keeps each text as a comment beside its glyphs
    assert "the paper's bound" in files["errors"] and "(µrad)" in files["errors"]


@pytest.mark.parametrize("largest, unit", [(3.8e-5, "µrad"), (9.99e-4, "µrad"), (0.166, "mrad"), (2.5, "rad")])
def test_errors_are_shown_in_a_unit_that_fits_their_size(largest, unit):
    shown, factor = angle_unit(largest)
    assert shown == unit and 0.1 <= largest * factor < 1000


@pytest.mark.parametrize("color, text", [((0.993, 0.906, 0.144), "k"), ((0.267, 0.005, 0.329), "w"),
                                         ((1.0, 1.0, 1.0), "k"), ((0.0, 0.0, 0.0), "w")])
def test_cell_labels_are_dark_on_bright_cells_and_light_on_dark_ones(color, text):
    assert ink(color) == text  # viridis' yellow and purple ends, white, black


def test_the_documented_topic_table_is_the_logs(logs):
    """docs/reference.md's table of topics names every channel a run writes (sensors and power
    flows on), each as often as it says: once, a period, a slave tick, or its logging rate."""
    text = (ROOT / "docs" / "reference.md").read_text()
    rows = dict(re.findall(r"^\| `(/[^`]+)` \|.*\| ([^|]+) \|$", text, re.M))
    with open(logs["lossy"], "rb") as f:
        summary = make_reader(f).get_summary()
    counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
    documented = {t.replace("/moduleK/", f"/module{k}/") for t in rows for k in (1, 2, 3)}
    assert set(counts) == documented, set(counts) ^ documented
    logging = scenario_of(logs["lossy"])["logging"]
    periods = len(read_topics(logs["lossy"])["/joints"]["t"])
    rate = {key: logging[key] / 1000.0 for key in ("plant_rate", "display_rate", "power_flow_rate")}  # a period
    for topic, per in rows.items():
        per = per.strip()
        key = next((k for k in rate if f"`logging.{k}`" in per), None)
        expected = {"once": 1, "period": periods, "slave tick": 10 * periods}.get(per) if key is None else \
            periods * rate[key]
        if per != "delivery":  # as many as came: the run's own count
            assert abs(counts[topic.replace("/moduleK/", "/module1/")] - expected) <= 1, (topic, per, counts)
