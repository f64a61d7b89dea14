"""What travels between the network federate and a node: a batch of calls one way, a result the
other.

No pickle: a federate on another machine sends data, never code. A message is a JSON header, a
newline and the float64 arrays the header names ({"@": offset, "s": shape}), so numbers travel
exactly (JSON's floats too: Python writes the shortest form that reads back to the same double).
"""
from __future__ import annotations

import json

import numpy as np


def pack(obj) -> bytes:
    arrays, at = [], 0

    def enc(x):
        nonlocal at
        if isinstance(x, np.ndarray):
            a = np.ascontiguousarray(x, dtype=np.float64)
            arrays.append(a)
            ref = {"@": at, "s": list(a.shape)}
            at += a.size
            return ref
        if isinstance(x, (list, tuple)):
            return [enc(v) for v in x]
        if isinstance(x, dict):
            return {str(k): enc(v) for k, v in x.items()}
        if isinstance(x, np.integer):
            return int(x)
        if isinstance(x, np.floating):
            return float(x)
        return x

    head = json.dumps(enc(obj), separators=(",", ":")).encode()
    return head + b"\n" + b"".join(a.tobytes() for a in arrays)


def unpack(data: bytes):
    cut = data.index(b"\n")
    blob = np.frombuffer(data, dtype=np.float64, offset=cut + 1) if len(data) > cut + 1 else np.empty(0)

    def dec(x):
        if isinstance(x, dict):
            if "@" in x:
                size = int(np.prod(x["s"])) if x["s"] else 1
                return blob[x["@"]:x["@"] + size].reshape(x["s"]).copy()
            return {k: dec(v) for k, v in x.items()}
        if isinstance(x, list):
            return [dec(v) for v in x]
        return x

    return dec(json.loads(data[:cut]))
