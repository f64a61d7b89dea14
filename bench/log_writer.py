"""Per-record cost of writing the log's numeric records: the `mcap` package's Writer (what the log
uses) against foxglove-sdk's Rust-backed MCAP writer, the same records side by side in one run.

    .venv/bin/pip install -e '.[layout]'    # foxglove-sdk (make test installs it): it makes the layout, not the log
    .venv/bin/python bench/log_writer.py [--records 200000]

Records like a period's: seven channels of float64 records (4-byte CDR header + 40 doubles), ZSTD
chunks, single-threaded compression (a supervisor forks its loop: it must not run threads). Prints
µs per record, the ratio, each file's size, and that the `mcap` reader reads every record back.
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from orchestrator.process import interrupts

SCHEMA = "\n".join(f"float64 f{i}" for i in range(40)).encode()
CHANNELS = 7


def payloads() -> list[bytes]:
    return [b"\x00\x01\x00\x00" + np.random.default_rng(k).random(40).tobytes() for k in range(CHANNELS)]


def with_mcap(path: Path, n: int) -> float:
    data = payloads()
    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(profile="", library="bench")
        schema = w.register_schema("vdcsim/msg/Bench", "ros2msg", SCHEMA)
        channels = [w.register_channel(f"/t{k}", "cdr", schema) for k in range(CHANNELS)]
        start = time.perf_counter()
        for i in range(n):
            w.add_message(channels[i % CHANNELS], i * 1000, data[i % CHANNELS], i * 1000)
        w.finish()
    return (time.perf_counter() - start) / n


def with_foxglove_sdk(path: Path, n: int) -> float:
    import foxglove
    from foxglove.mcap import MCAPCompression, MCAPWriteOptions

    data, context = payloads(), foxglove.Context()
    writer = foxglove.open_mcap(path, allow_overwrite=True, context=context, writer_options=MCAPWriteOptions(
        compression=MCAPCompression.Zstd, compression_threads=0, profile=""))
    schema = foxglove.Schema(name="vdcsim/msg/Bench", encoding="ros2msg", data=SCHEMA)
    channels = [foxglove.Channel(f"/t{k}", message_encoding="cdr", schema=schema, context=context)
                for k in range(CHANNELS)]
    start = time.perf_counter()
    for i in range(n):
        channels[i % CHANNELS].log(data[i % CHANNELS], log_time=i * 1000)
    writer.close()
    return (time.perf_counter() - start) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--records", type=int, default=200_000)
    args = ap.parse_args()
    try:
        import foxglove  # noqa: F401
    except ImportError:
        raise SystemExit("foxglove-sdk is not installed: .venv/bin/pip install -e '.[layout]'") from None
    with tempfile.TemporaryDirectory() as tmp:
        files = {"mcap": Path(tmp) / "mcap.mcap", "foxglove-sdk": Path(tmp) / "sdk.mcap"}
        cost = {"mcap": with_mcap(files["mcap"], args.records),
                "foxglove-sdk": with_foxglove_sdk(files["foxglove-sdk"], args.records)}
        for name, path in files.items():
            with open(path, "rb") as f:
                back = sum(1 for _ in make_reader(f).iter_messages())
            print(f"{name:<13} {cost[name] * 1e6:5.2f} µs per record, {os.path.getsize(path):>9} bytes, "
                  f"{back} of {args.records} records read back by the mcap reader")
    print(f"ratio mcap / foxglove-sdk: {cost['mcap'] / cost['foxglove-sdk']:.1f}")


if __name__ == "__main__":
    interrupts.script(main)
