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
from mcap.reader import make_reader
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
def salvage(path: str | Path):
    """The records of an MCAP file in order, up to the first damage: what a killed writer left up
    to its last complete chunk. Yields (schemas, channels, record) with the maps built so far."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Schema
    from mcap.stream_reader import StreamReader

    schemas, channels = {}, {}
    with open(path, "rb") as f:
        try:
            for rec in StreamReader(f).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                yield schemas, channels, rec
        except (McapError, EOFError, ValueError):
            return  # the end of what was flushed


def read_topics(path: str | Path, recover: bool = False) -> dict[str, dict[str, np.ndarray]]:
    """Every numeric topic as {field: array (records, size)}; with recover, from a file without its
    summary (a killed run), up to its last complete chunk."""
    raw: dict[str, list[bytes]] = {}
    layout: dict[str, list[tuple[str, int]]] = {}

    def add(schema, channel, data):
        if channel.message_encoding == "cdr":
            layout.setdefault(channel.topic, parse_schema(schema.data.decode()))
            raw.setdefault(channel.topic, []).append(data[4:])

    if recover:
        from mcap.records import Message

        for schemas, channels, rec in salvage(path):
            if isinstance(rec, Message):
                ch = channels[rec.channel_id]
                add(schemas[ch.schema_id], ch, rec.data)
    else:
        with open(path, "rb") as f:
            for schema, channel, message in make_reader(f).iter_messages():
                add(schema, channel, message.data)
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


def messages(topics: dict) -> dict[str, np.ndarray]:
    """The /network topic as one flat table: a row per message (kind 0–3 for A–D, module 1…n)."""
    net = topics["/network"]
    per = net["kind"].shape[1]
    out = {f: net[f].ravel() for f in ("kind", "module", "t_send", "t_arrival", "fate", "bits")}
    out["period"] = np.repeat(net["period"], per)
    keep = ~np.isnan(out["kind"])
    return {k: v[keep] for k, v in out.items()}


def recover(src: str | Path, dst: str | Path) -> int:
    """Rewrite what a killed run left into a complete, indexed MCAP file; returns the messages kept."""
    from mcap.records import Attachment, Message, Metadata

    with open(dst, "wb") as out:
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="vdcsim recover")
        schema_ids, channel_ids, count = {}, {}, 0
        for schemas, channels, rec in salvage(src):
            if isinstance(rec, Message):
                ch = channels[rec.channel_id]
                if ch.schema_id not in schema_ids:
                    sc = schemas[ch.schema_id]
                    schema_ids[ch.schema_id] = w.register_schema(sc.name, sc.encoding, sc.data)
                if ch.id not in channel_ids:
                    channel_ids[ch.id] = w.register_channel(ch.topic, ch.message_encoding, schema_ids[ch.schema_id],
                                                            dict(ch.metadata))
                w.add_message(channel_ids[ch.id], rec.log_time, rec.data, rec.publish_time, rec.sequence)
                count += 1
            elif isinstance(rec, Metadata):
                w.add_metadata(rec.name, dict(rec.metadata))
            elif isinstance(rec, Attachment):
                w.add_attachment(rec.create_time, rec.log_time, rec.name, rec.media_type, rec.data)
        w.finish()
    return count


def read_metadata(path: str | Path) -> dict[str, dict[str, str]]:
    with open(path, "rb") as f:
        return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}


def scenario_of(path: str | Path) -> dict:
    return yaml.safe_load(read_metadata(path)["scenario"]["yaml"])


def summary_of(path: str | Path) -> dict:
    return json.loads(read_metadata(path)["summary"]["json"])
