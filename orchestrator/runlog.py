"""The run's MCAP log: numbers as fixed-size ROS 2 records, the robot for Foxglove, the scenario.

Numeric topics carry flat float64 records (a ``ros2msg`` schema of ``float64``/``float64[N]``
fields, CDR little-endian); with nothing but float64 fields a record is the 4-byte CDR header and
the doubles, so one ``np.frombuffer`` reads a whole topic back. Link poses are
``foxglove.FrameTransforms`` and the link geometry a ``foxglove.SceneUpdate`` (protobuf), so the
robot moves in Foxglove's 3D panel with no other file. The writer flushes a chunk every
``flush_interval`` of simulated time; ``close()`` writes the summary and is called on every exit.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from mcap.reader import NonSeekingReader, make_reader
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import build_file_descriptor_set

CDR_HEADER = b"\x00\x01\x00\x00"  # CDR, little endian
NS = 1_000_000_000


def ns(t: float) -> int:
    return int(round(t * NS))


@dataclass
class Topic:
    channel: int
    fields: list[tuple[str, int]]
    size: int


def schema_text(fields: list[tuple[str, int]]) -> str:
    return "\n".join(f"float64 {name}" if n == 1 else f"float64[{n}] {name}" for name, n in fields)


def parse_schema(text: str) -> list[tuple[str, int]]:
    out = []
    for line in text.splitlines():
        typ, name = line.split()
        out.append((name, int(typ[8:-1]) if typ.startswith("float64[") else 1))
    return out


class RunLog:
    def __init__(self, path: str | Path, flush_interval: float):
        self.path = Path(path)
        self.file = open(self.path, "wb")
        self.writer = Writer(self.file, compression=CompressionType.ZSTD)
        self.writer.start(profile="ros2", library="vdcsim")
        self.flush_interval = flush_interval
        self.next_flush = flush_interval
        self._schemas: dict[str, int] = {}
        self._proto_channels: dict[str, int] = {}
        self.closed = False

    # -- numeric topics --------------------------------------------------------------------------
    def topic(self, name: str, fields: list[tuple[str, int]], type_name: str) -> Topic:
        sid = self.writer.register_schema(type_name, "ros2msg", schema_text(fields).encode())
        cid = self.writer.register_channel(name, "cdr", sid)
        return Topic(cid, fields, sum(n for _, n in fields))

    def write(self, topic: Topic, t: float, values) -> None:
        data = np.asarray(values, dtype="<f8")
        assert data.size == topic.size, (topic.fields, data.size)
        stamp = ns(t)
        self.writer.add_message(topic.channel, stamp, CDR_HEADER + data.tobytes(), stamp)

    # -- protobuf (Foxglove) ---------------------------------------------------------------------
    def write_proto(self, name: str, t: float, msg) -> None:
        if name not in self._proto_channels:
            full = msg.DESCRIPTOR.full_name
            if full not in self._schemas:
                self._schemas[full] = self.writer.register_schema(
                    full, "protobuf", build_file_descriptor_set(type(msg)).SerializeToString())
            self._proto_channels[name] = self.writer.register_channel(name, "protobuf", self._schemas[full])
        stamp = ns(t)
        self.writer.add_message(self._proto_channels[name], stamp, msg.SerializeToString(), stamp)

    def metadata(self, name: str, data: dict[str, str]) -> None:
        self.writer.add_metadata(name, data)

    def attach(self, name: str, media_type: str, data: bytes) -> None:
        self.writer.add_attachment(0, 0, name, media_type, data)

    def maybe_flush(self, t: float) -> None:
        if t >= self.next_flush:
            self.writer.flush()
            self.file.flush()
            self.next_flush = t + self.flush_interval

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self.writer.finish()
            self.file.close()


# -- reading ------------------------------------------------------------------------------------
def read_topics(path: str | Path, recover: bool = False) -> dict[str, dict[str, np.ndarray]]:
    """Every numeric topic as {field: array (records, size)}; with recover, a linear scan that reads
    what a killed writer left (up to its last complete chunk)."""
    raw: dict[str, list[bytes]] = {}
    layout: dict[str, list[tuple[str, int]]] = {}
    with open(path, "rb") as f:
        reader = NonSeekingReader(f) if recover else make_reader(f)
        for schema, channel, message in reader.iter_messages():
            if channel.message_encoding != "cdr":
                continue
            layout.setdefault(channel.topic, parse_schema(schema.data.decode()))
            raw.setdefault(channel.topic, []).append(message.data[4:])
    out = {}
    for topic, chunks in raw.items():
        fields = layout[topic]
        arr = np.frombuffer(b"".join(chunks), dtype="<f8").reshape(len(chunks), -1)
        cols, i = {}, 0
        for name, n in fields:
            cols[name] = arr[:, i] if n == 1 else arr[:, i:i + n]
            i += n
        out[topic] = cols
    return out


def read_metadata(path: str | Path) -> dict[str, dict[str, str]]:
    with open(path, "rb") as f:
        return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}


def scenario_of(path: str | Path) -> dict:
    return yaml.safe_load(read_metadata(path)["scenario"]["yaml"])


def summary_of(path: str | Path) -> dict:
    return json.loads(read_metadata(path)["summary"]["json"])
