"""`vdcsim recover` on whatever a crash, a full disk or a crafted file leaves: every record whole
before the damage comes back, in a complete, indexed file; nothing ends in an internal error; the
cost is the file's data, not its apparent size. The oracle is mcap's own reader on the intact
log: which chunks lie wholly before a cut, and the messages each of them holds."""
import io
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader

from controllers.description.yamlio import InputError
from orchestrator.log.runlog import recover
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute
from tests.support.scenarios import scenario, write

HEALTH = [HealthCheck.function_scoped_fixture, HealthCheck.too_slow]


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    """A real log of a lossy run (a chunk a 10 ms flush, ~90 kB), its bytes and, per chunk, where it
    ends in the file and the messages in it (mcap's reader on the intact file)."""
    folder = tmp_path_factory.mktemp("recover")
    sc, robot = load_scenario(write(folder, scenario(duration=0.08, network={"loss": 0.05},
                                                       logging={"flush_interval": 0.01})))
    path = folder / "run.mcap"
    execute(sc, robot, path)
    data = path.read_bytes()
    with open(path, "rb") as f:
        index = make_reader(f).get_summary().chunk_indexes
    chunks = []
    for ci in sorted(index, key=lambda c: c.chunk_start_offset):
        body = data[ci.chunk_start_offset:ci.chunk_start_offset + ci.chunk_length]
        inner = 0
        try:  # the one chunk's records, to the end of its bytes
            for rec in StreamReader(io.BytesIO(body), skip_magic=True).records:
                inner += isinstance(rec, Message)
        except EndOfFile:
            pass
        chunks.append((ci.chunk_start_offset + ci.chunk_length, inner))
    assert len(chunks) >= 5 and sum(n for _, n in chunks) > 500
    return data, chunks


def whole_before(chunks, at: int) -> int:
    """The messages of the chunks that end at or before byte `at`."""
    return sum(n for end, n in chunks if end <= at)


def recovered(tmp_path, data: bytes) -> int:
    src, dst = tmp_path / "damaged.mcap", tmp_path / "out.mcap"
    for p in (src, dst):
        if p.exists():
            p.unlink()
    src.write_bytes(data)
    try:
        count = recover(src, dst)
    except InputError:  # not an MCAP file at all (a cut inside the magic): refused, exit 2
        return -1
    with open(dst, "rb") as f:  # complete and indexed: a seeking reader reads every message back
        assert sum(1 for _ in make_reader(f).iter_messages()) == count
    return count


@settings(max_examples=60, deadline=None, suppress_health_check=HEALTH)
@given(st.floats(0.0, 1.0))
def test_every_cut_keeps_every_chunk_before_it(log, tmp_path, where):
    data, chunks = log
    at = int(where * len(data))
    count = recovered(tmp_path, data[:at])
    assert count == -1 and at < 8 or count == whole_before(chunks, at)


@settings(max_examples=60, deadline=None, suppress_health_check=HEALTH)
@given(st.floats(0.0, 1.0), st.integers(1, 255))
def test_a_corrupted_byte_loses_nothing_before_it(log, tmp_path, where, flip):
    data, chunks = log
    at = min(int(where * len(data)), len(data) - 1)
    damaged = bytearray(data)
    damaged[at] ^= flip
    count = recovered(tmp_path, bytes(damaged))
    if at >= 8:  # past the magic: the file is an MCAP file whatever follows
        assert whole_before(chunks, at) <= count <= whole_before(chunks, len(data))


@pytest.mark.parametrize("crafted", ["huge record", "huge chunk", "unknown channel", "zeros"])
def test_crafted_records_end_the_recovery_without_an_error(log, tmp_path, crafted):
    """Lengths that claim more than the file (or memory) holds, a message of a channel never
    declared, a zeroed tail: the salvage stops there, keeping what came before."""
    data, chunks = log
    first = chunks[1][0]  # the end of the second chunk
    tail = {"huge record": b"\x05" + (2 ** 62).to_bytes(8, "little"),
            "huge chunk": _chunk_claiming(2 ** 62),
            "unknown channel": _message_record(channel=999),
            "zeros": bytes(1 << 16)}[crafted]
    assert recovered(tmp_path, data[:first] + tail) == whole_before(chunks, first)


def _message_record(channel: int) -> bytes:
    body = channel.to_bytes(2, "little") + (0).to_bytes(4, "little") + (0).to_bytes(8, "little") * 2 + b"payload"
    return b"\x05" + len(body).to_bytes(8, "little") + body


def _chunk_claiming(uncompressed: int) -> bytes:
    """A chunk record whose header says it inflates to `uncompressed` bytes (a zstd bomb's claim)."""
    compression, records = b"zstd", b"\x28\xb5\x2f\xfd" + bytes(16)
    body = ((0).to_bytes(8, "little") * 2 + uncompressed.to_bytes(8, "little") + (0).to_bytes(4, "little")
            + len(compression).to_bytes(4, "little") + compression + len(records).to_bytes(8, "little") + records)
    return b"\x06" + len(body).to_bytes(8, "little") + body


def test_a_sparse_tail_costs_nothing(log, tmp_path):
    """What a full disk or `ulimit -f` leaves: the data, then a long hole. Reading it costs the data."""
    data, chunks = log
    path = tmp_path / "sparse.mcap"
    path.write_bytes(data[:len(data) // 2])
    os.truncate(path, 1 << 30)  # 1 GiB apparent, ~45 kB of data
    before = _bytes_read()
    assert recover(path, tmp_path / "out.mcap") == whole_before(chunks, len(data) // 2)
    assert _bytes_read() - before < 4 * len(data)  # the data and its recovery; a scan of the apparent size: 1 GiB


def _bytes_read() -> int:
    """What this process has read from files so far (Linux's /proc/self/io, rchar)."""
    for line in open("/proc/self/io"):
        if line.startswith("rchar:"):
            return int(line.split()[1])
    raise AssertionError("no rchar in /proc/self/io")
