"""The shipped Foxglove layout is current and every topic, field and frame it names is in a run's log."""
import json
import re

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoder
from tests.support.checks import ROOT
from tests.support.scenarios import scenario, write

from orchestrator.apps.layout import layout
from orchestrator.log.runlog import parse_schema
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute

SHIPPED = ROOT / "docs" / "foxglove" / "vdcsim_3module.json"


def walk(node, key):
    """Every value of `key` anywhere in a JSON tree."""
    if isinstance(node, dict):
        for k, v in node.items():
            if k == key:
                yield v
            yield from walk(v, key)
    elif isinstance(node, list):
        for v in node:
            yield from walk(v, key)


def test_the_shipped_layout_is_current():
    assert SHIPPED.read_text() == layout(3), "vdcsim layout --modules 3 -o docs/foxglove/vdcsim_3module.json"


def test_every_topic_field_and_frame_the_layout_names_is_in_the_log(tmp_path):
    sc, robot = load_scenario(write(tmp_path, scenario(duration=0.05, robot=str(ROOT / "scenarios" / "robots" /
                                                                                "paper_3module.yaml"))))
    out = tmp_path / "run.mcap"
    execute(sc, robot, out)
    with open(out, "rb") as f:
        reader = make_reader(f, decoder_factories=[ProtobufDecoder()])
        summary = reader.get_summary()
        frames = {tf.parent_frame_id for _, _, _, m in reader.iter_decoded_messages(topics=["/tf"])
                  for tf in m.transforms}
    channels = {ch.topic: summary.schemas[ch.schema_id] for ch in summary.channels.values()}
    doc = json.loads(layout(3))
    paths = list(walk(doc, "value"))
    assert len(paths) == 3 + 9 + 1
    for path in paths:
        topic, field, index = re.fullmatch(r"(/[\w/]+)\.(\w+)(?:\[(\d+)\])?", path).groups()
        fields = dict(parse_schema(channels[topic].data.decode()))
        assert field in fields and (index is None or int(index) < fields[field]), path
    assert [t for t in walk(doc, "topicPath")] == ["/network"] and "/network" in channels
    (urdf_topic,) = walk(doc, "topic")
    assert channels[urdf_topic].name == "std_msgs/msg/String"
    assert set(walk(doc, "followTf")) == set(walk(doc, "fixedFrame")) == {"world"} and "world" in frames
    (shown,) = walk(doc, "topics")  # the 3D panel's topic settings: /robot hidden (the URDF draws the arm)
    assert list(shown) == ["/robot"] and "/robot" in channels
