"""The run's MCAP log: numbers as fixed-size ROS 2 records, the robot for Foxglove, the scenario.

Numeric topics carry flat float64 records (a ``ros2msg`` schema of ``float64``/``float64[N]``
fields, CDR little-endian); with nothing but float64 fields a record is the 4-byte CDR header and
the doubles, so one ``np.frombuffer`` reads a whole topic back. Link poses are
``foxglove.FrameTransforms`` and the link geometry a ``foxglove.SceneUpdate`` (protobuf), so the
robot moves in Foxglove's 3D panel with no other file. The writer flushes a chunk every
``flush_interval`` of simulated time; ``close()`` writes the summary and is called on every exit.
"""
from __future__ import annotations

import io
import json
import os
import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import build_file_descriptor_set

CDR_HEADER = b"\x00\x01\x00\x00"  # CDR, little endian
NUMERIC = "vdcsim/msg/"  # the schemas of the numeric topics: float64 fields only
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


# what the run hands the writer: (WRITE, channel, stamp, payload) and the rest, applied in order
WRITE, CHANNEL, METADATA, ATTACH, FLUSH, HELPER, CALL = range(7)
BATCH = "batch"  # a supervised loop's message: (BATCH, t, state, operations)


class LogWriterFailed(OSError):
    """The log could not be written; the file keeps what was written before."""


class Sink:
    """The MCAP file itself: applies the run's operations in order, in the process that writes it."""

    def __init__(self, path: Path):
        self.file = open(path, "wb")
        self.writer = Writer(self.file, compression=CompressionType.ZSTD)
        self.writer.start(profile="", library="vdcsim")  # "ros2" would promise CDR on every channel
        self.schemas: dict[tuple, int] = {}
        self.channels: dict[int, int] = {}  # the run's channel handles → the file's ids
        self.helpers: dict[str, object] = {}
        self.log = None  # the RunLog that helpers write through (set by the owner)

    def apply(self, ops) -> None:
        try:
            self._apply(ops)
        except OSError as exc:  # the disk, not the run: one error type for both sides of the pipe
            raise self._failed(exc) from None

    def message(self, handle: int, stamp: int, data: bytes) -> None:
        try:
            self.writer.add_message(self.channels[handle], stamp, data, stamp)
        except OSError as exc:
            raise self._failed(exc) from None

    def _failed(self, exc: OSError) -> LogWriterFailed:
        return LogWriterFailed(f"cannot write {self.file.name}: {exc.strerror or exc}")

    def _apply(self, ops) -> None:
        add, channels = self.writer.add_message, self.channels
        for op in ops:
            if op[0] == WRITE:
                add(channels[op[1]], op[2], op[3], op[2])
            elif op[0] == CHANNEL:
                _, handle, topic, schema_name, schema_encoding, schema_data, encoding = op
                key = (schema_name, schema_encoding, schema_data)
                if key not in self.schemas:
                    self.schemas[key] = self.writer.register_schema(schema_name, schema_encoding, schema_data)
                channels[handle] = self.writer.register_channel(topic, encoding, self.schemas[key])
            elif op[0] == METADATA:
                self.writer.add_metadata(op[1], op[2])
            elif op[0] == ATTACH:
                self.writer.add_attachment(0, 0, op[1], op[2], op[3])
            elif op[0] == FLUSH:
                self.writer.flush()
                self.file.flush()
            elif op[0] == HELPER:
                self.helpers[op[1]] = op[2]
            else:  # CALL: derived records (poses, energies, power flows) computed here, off the run's path
                getattr(self.helpers[op[1]], op[2])(self.log, *op[3])

    def finish(self) -> None:
        try:
            self.writer.finish()
            self.file.close()
        except OSError as exc:
            raise self._failed(exc) from None


class RunLog:
    """The run's side of the log. Where the file is written its operations are applied at once;
    in a supervised run's loop (uplink: a connection to the supervisor, supervise.py) they go to
    the supervisor in one batch per period, with the run's statistics (state()), and it writes them."""

    def __init__(self, path: str | Path | None, flush_interval: float, uplink=None):
        self.path = Path(path) if path is not None else None  # None: an uplink whose run writes no file
        self.flush_interval = flush_interval
        self.next_flush = flush_interval
        self.closed = False
        self._handles = 0 if uplink is not None else 10**9  # the writer's own channels (of helpers) apart
        self._protos: dict[str, Topic] = {}
        self._uplink = uplink
        self.state = None  # uplink: () -> the run's monitor.State, sent with each batch
        self._batch: list | None = [] if uplink is not None else None
        if uplink is None:
            self._sink = Sink(self.path)
            self._sink.log = self

    def _emit(self, op) -> None:
        if self._batch is None:
            self._sink.apply((op,))
        else:
            self._batch.append(op)

    def commit(self, t: float | None = None) -> None:
        """Hand what was emitted so far to the supervisor (t: the simulated time reached)."""
        if self._batch is None:
            return
        batch, self._batch = self._batch, []
        data = pickle.dumps((BATCH, t, self.state() if self.state else None, batch), protocol=pickle.HIGHEST_PROTOCOL)
        try:
            self._uplink.send_bytes(data)
        except OSError:  # the supervisor is gone: nothing can be logged any more
            raise LogWriterFailed(f"the process writing {self.path} stopped") from None

    # -- numeric topics --------------------------------------------------------------------------
    def _channel(self, topic: str, schema_name: str, schema_encoding: str, schema_data: bytes, encoding: str) -> int:
        self._handles += 1
        self._emit((CHANNEL, self._handles, topic, schema_name, schema_encoding, schema_data, encoding))
        return self._handles

    def topic(self, name: str, fields: list[tuple[str, int]], type_name: str) -> Topic:
        handle = self._channel(name, type_name, "ros2msg", schema_text(fields).encode(), "cdr")
        return Topic(handle, fields, sum(n for _, n in fields))

    def write(self, topic: Topic, t: float, values) -> None:
        data = np.asarray(values, dtype="<f8")
        assert data.size == topic.size, (topic.fields, data.size)
        stamp, payload = ns(t), CDR_HEADER + data.tobytes()
        if self._batch is None:  # the writer's records, many per period: straight in
            self._sink.message(topic.channel, stamp, payload)
        else:
            self._batch.append((WRITE, topic.channel, stamp, payload))

    @staticmethod
    def payloads(ts: np.ndarray, records: list[tuple]) -> list[tuple]:
        """Records of several instants, made at once for write_payloads: row i of each topic's values
        (rows × topic.size) at ts[i], or at the topic's own times where a record is (topic, values,
        times), for the rows it has. Per topic: (channel, the payloads, their stamps)."""
        stamps = np.rint(ts * NS).astype(np.int64).tolist()  # ns(), at once
        header = np.frombuffer(CDR_HEADER, dtype=np.uint8)
        out = []
        for topic, values, *times in records:
            assert values.shape[1] == topic.size, (topic.fields, values.shape)
            rows = np.empty((len(values), len(header) + 8 * topic.size), dtype=np.uint8)
            rows[:, :len(header)] = header
            rows[:, len(header):] = np.ascontiguousarray(values, dtype="<f8").view(np.uint8)
            own = np.rint(times[0] * NS).astype(np.int64).tolist() if times else stamps[:len(values)]
            out.append((topic.channel, [r.tobytes() for r in rows], own))
        return out

    def write_payloads(self, payloads: list[tuple], lo: int, hi: int) -> None:
        """The instants lo to hi of payloads (from payloads()), instant by instant in the order given
        (the writer's records)."""
        message = self._sink.message
        for i in range(lo, hi):
            for channel, data, stamps in payloads:
                if i < len(data):
                    message(channel, stamps[i], data[i])

    def write_text(self, name: str, t: float, text: str) -> None:
        """One std_msgs/msg/String record (ROS 2's CDR: a uint32 length with the NUL, the UTF-8
        bytes, NUL): the convention viewers read a robot_description from."""
        data = text.encode() + b"\0"
        channel = self._channel(name, "std_msgs/msg/String", "ros2msg", b"string data", "cdr")
        self._emit((WRITE, channel, ns(t), CDR_HEADER + len(data).to_bytes(4, "little") + data))

    # -- protobuf (Foxglove) ---------------------------------------------------------------------
    def write_proto(self, name: str, t: float, msg) -> None:
        if name not in self._protos:
            full = msg.DESCRIPTOR.full_name
            data = build_file_descriptor_set(type(msg)).SerializeToString()
            self._protos[name] = Topic(self._channel(name, full, "protobuf", data, "protobuf"), [], 0)
        self._emit((WRITE, self._protos[name].channel, ns(t), msg.SerializeToString()))

    def metadata(self, name: str, data: dict[str, str]) -> None:
        self._emit((METADATA, name, data))

    def attach(self, name: str, media_type: str, data: bytes) -> None:
        self._emit((ATTACH, name, media_type, data))

    # -- derived records -------------------------------------------------------------------------
    def helper(self, key: str, obj) -> None:
        """obj's methods, called by call(), make records from the run's raw numbers where the file is
        written (obj must pickle; its topics are this log's)."""
        self._emit((HELPER, key, obj))

    def call(self, key: str, method: str, *args) -> None:
        self._emit((CALL, key, method, args))

    def end_period(self, t: float) -> None:
        """At each period's end: the periodic flush of the file where due; a supervised run's batch."""
        if t >= self.next_flush:
            self.flush()
            self.next_flush = t + self.flush_interval
        self.commit(t)

    def flush(self) -> None:
        """What was written so far, to the disk."""
        self._emit((FLUSH,))

    def apply(self, ops) -> None:
        """A supervised loop's batch, into the file."""
        self._sink.apply(ops)

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        if self._batch is None:
            self._sink.finish()
        else:
            self.commit()


# -- reading ------------------------------------------------------------------------------------
MAGIC = b"\x89MCAP0\r\n"
OPCODES = range(0x01, 0x10)  # the MCAP records of the specification (0x00 is invalid; 0x80 and above private)


def _whole_records(f, end: int):
    """The top-level records of an MCAP file from after its magic up to the first damage or `end`
    (bytes), each as the records it parses into with mcap's own reader (a chunk: the records in
    it), or None where that record is damaged. A record is read only once its framing says that it
    lies inside the file's data, so no length in a cut or crafted file makes a read past its end."""
    from mcap.exceptions import EndOfFile
    from mcap.stream_reader import StreamReader

    pos = f.tell()
    while pos + 9 <= end:
        head = f.read(9)
        opcode, length = head[0], int.from_bytes(head[1:], "little")
        if (opcode not in OPCODES and opcode < 0x80) or length > end - pos - 9:
            return  # an invalid opcode (a zeroed or cut tail) or a record longer than what is left
        body = f.read(length)
        pos += 9 + length
        stream = io.BytesIO(head + body)
        records = []
        try:
            for rec in StreamReader(stream, skip_magic=True, validate_crcs=True).records:
                records.append(rec)
        except EndOfFile:
            pass
        except Exception:  # noqa: BLE001 - damage of any kind inside the record (mcap, zstd, lz4,
            yield None       # a bad string or length, an allocation a crafted size asks for)
            return
        if stream.tell() != len(head) + len(body):
            yield None  # the record's contents claim more than it holds
            return
        yield records


def salvage(path: str | Path):
    """The records of an MCAP file in order, up to the first damage: what a killed writer left up
    to its last complete chunk, or what is whole before a cut or corrupted byte. Yields (schemas,
    channels, record) with the maps built so far. Its cost is the file's data: a sparse tail (a
    disk that filled, a cut) is not read."""
    from mcap.records import Channel, Footer, Message, Schema

    schemas, channels = {}, {}
    with open(path, "rb") as f:
        fd = f.fileno()
        try:
            end = os.lseek(fd, 0, os.SEEK_HOLE)  # where the data ends (the size, where there is no hole)
        except OSError:
            end = os.fstat(fd).st_size
        f.seek(0)
        if f.read(len(MAGIC)) != MAGIC:
            return
        for records in _whole_records(f, end):
            if records is None:
                return
            for rec in records:
                if isinstance(rec, Footer):
                    return
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    if rec.schema_id and rec.schema_id not in schemas:
                        return  # a channel of a schema never written: damage
                    channels[rec.id] = rec
                elif isinstance(rec, Message) and rec.channel_id not in channels:
                    return
                yield schemas, channels, rec


def read_topics(path: str | Path, recover: bool = False) -> dict[str, dict[str, np.ndarray]]:
    """Every numeric topic as {field: array (records, size)}; with recover, from a file without its
    summary (a killed run), up to its last complete chunk."""
    raw: dict[str, list[bytes]] = {}
    layout: dict[str, list[tuple[str, int]]] = {}

    def add(schema, channel, data):
        if channel.message_encoding == "cdr" and schema.name.startswith(NUMERIC):
            layout.setdefault(channel.topic, parse_schema(schema.data.decode()))
            raw.setdefault(channel.topic, []).append(data[4:])

    if recover:
        from mcap.records import Message

        for schemas, channels, rec in salvage(path):
            if isinstance(rec, Message) and channels[rec.channel_id].schema_id in schemas:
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
    """Rewrite what a killed run left into a complete, indexed MCAP file; returns the messages kept.
    dst is written under its lock and put in place when complete; src is never dst."""
    from controllers.description.yamlio import InputError, Problem

    from orchestrator.log.outputs import MCAP, output

    src, dst = Path(src), Path(dst)
    read_regular_mcap(src)
    if dst.exists() and os.path.samefile(src, dst):
        raise InputError([Problem(str(dst), None, "", f"is the file being recovered ({src}); write elsewhere")])
    with output(dst, MCAP) as target:
        count = _rewrite(src, target.partial)
        target.commit()
    return count


def complete(partial: str | Path) -> tuple[Path, int]:
    """What a killed run left (RUN.mcap.partial) made into the log it was to become, RUN.mcap, as
    the run would have left it; the .partial is removed once the log is complete (its records are
    all in it), so that the next run to that name can start. Returns the log and its messages."""
    from controllers.description.yamlio import InputError, Problem

    from orchestrator.log.outputs import MCAP, locked, of_kind

    partial = Path(partial)
    target = partial.with_name(partial.name.removesuffix(".partial"))
    staged = target.with_name(target.name + ".recovered")
    with locked(target):  # no run writes to it meanwhile
        if not of_kind(target, MCAP):
            raise InputError([Problem(str(target), None, "", "exists and is not an MCAP log: it is not replaced")])
        count = recover(partial, staged)
        if count:
            os.replace(staged, target)
            partial.unlink()
    return target, count


def _rewrite(src: Path, dst: Path) -> int:
    from mcap.records import Attachment, Message, Metadata

    with open(dst, "wb") as out:
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start(profile="", library="vdcsim recover")
        schema_ids, channel_ids, count = {}, {}, 0
        for schemas, channels, rec in salvage(src):
            if isinstance(rec, Message):
                ch = channels[rec.channel_id]
                if ch.schema_id not in schema_ids:  # 0: a channel without a schema
                    sc = schemas.get(ch.schema_id)
                    schema_ids[ch.schema_id] = w.register_schema(sc.name, sc.encoding, sc.data) if sc else 0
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


def read_regular_mcap(path: str | Path) -> None:
    """A log to read must be a regular file (not a folder, a FIFO or a device)."""
    from controllers.description.yamlio import InputError, Problem, file_problem

    if (why := file_problem(path, "an MCAP log")) is not None:
        raise InputError([Problem(str(path), None, "", why)])


def read_metadata(path: str | Path) -> dict[str, dict[str, str]]:
    with open(path, "rb") as f:
        return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}


def scenario_of(path: str | Path) -> dict:
    return yaml.safe_load(read_metadata(path)["scenario"]["yaml"])


def summary_of(path: str | Path) -> dict:
    return json.loads(read_metadata(path)["summary"]["json"])
