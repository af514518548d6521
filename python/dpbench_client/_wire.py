"""The bytes of dpbench's external-controller protocol (docs/controller-protocol.md): lines and binary
frames in, replies out on the real stdout (``print`` goes to stderr, so a stray print cannot corrupt
the protocol)."""

from __future__ import annotations

import json
import os
import re
import struct
import sys
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

try:  # numpy is optional: used for batches when present (DPBENCH_CLIENT_NUMPY=0 turns it off)
    if os.environ.get("DPBENCH_CLIENT_NUMPY", "1") == "0":
        raise ImportError
    import numpy as np
except ImportError:
    np = None

MAGIC = b"DPB2"
KIND_STEP = 1
KIND_TORQUES = 2

# A protocol-1 step exactly as dpbench writes it; anything else goes through json.loads.
STEP1 = re.compile(rb'\{"type":"step","t":([^,]+),"x":\[([^,]+),([^,]+),([^,]+),([^\]]+)\]\}\n?')


def pad8(n: int) -> int:
    return (n + 7) // 8 * 8


def finite(v: float) -> bool:
    return v - v == 0.0


def log(text: str) -> None:
    sys.stderr.write("dpbench_client: %s\n" % text)
    sys.stderr.flush()


class Wire:
    """stdin and the real stdout (a file descriptor written with os.write: nothing to flush)."""

    def __init__(self) -> None:
        self.inp = sys.stdin.buffer
        self.fd = sys.stdout.fileno()
        sys.stdout = sys.stderr

    def peek(self) -> bytes:
        """The next byte without consuming it; b'' at the end of input."""
        return self.inp.peek(1)[:1]

    def readline(self) -> bytes:
        return self.inp.readline()

    def read_frame(self) -> Tuple[float, Any, Any, Any]:
        """A binary step frame: (t, ids, after_reset, X), numpy arrays when numpy is present."""
        head = self.inp.read(24)
        if len(head) < 24:
            raise EOFError("input ended inside a binary step")
        magic, kind, n, _, t = struct.unpack("<4sIIId", head)
        if magic != MAGIC or kind != KIND_STEP:
            raise ValueError("not a binary step frame: %r" % head[:16])
        a, b = pad8(4 * n), pad8(n)
        body = self.inp.read(a + b + 32 * n)
        if len(body) < a + b + 32 * n:
            raise EOFError("input ended inside a binary step")
        if np is not None:
            ids = np.frombuffer(body, "<u4", n, 0)
            after = np.frombuffer(body, "u1", n, a).astype(bool)
            X = np.frombuffer(body, "<f8", 4 * n, a + b).reshape(n, 4).copy()
        else:
            ids = list(struct.unpack_from("<%dI" % n, body, 0))
            after = [bool(v) for v in body[a : a + n]]
            flat = struct.unpack_from("<%dd" % (4 * n), body, a + b)
            X = [list(flat[4 * i : 4 * i + 4]) for i in range(n)]
        return t, ids, after, X

    def write(self, data: bytes) -> None:
        n = os.write(self.fd, data)
        while n < len(data):  # a short write (rare on a pipe): write the rest
            data = data[n:]
            n = os.write(self.fd, data)


def ready(protocol: int, framing: Optional[str] = None) -> bytes:
    msg: Dict[str, Any] = {"type": "ready", "protocol": protocol}
    if framing:
        msg["framing"] = framing
    return (json.dumps(msg) + "\n").encode()


def error(why: str) -> bytes:
    return (json.dumps({"error": why}) + "\n").encode()


def torque1(u0: float, u1: float) -> bytes:
    """A protocol-1 reply: floats in shortest round-trip form (non-finite ones as JSON cannot hold them)."""
    if finite(u0) and finite(u1):
        return b'{"u":[%r,%r]}\n' % (u0, u1)
    return (json.dumps({"u": [u0, u1]}) + "\n").encode()


def torques2(ids: Sequence[int], U: Any, errors: Mapping[int, str], binary: bool) -> bytes:
    """A protocol-2 reply for `ids` with torques `U` (n x 2) and per-run `errors` {id: why}."""
    if binary and not errors:
        n = len(ids)
        if np is not None:
            body = np.asarray(ids, "<u4").tobytes() + b"\0" * (pad8(4 * n) - 4 * n)
            body += np.ascontiguousarray(U, "<f8").tobytes()
        else:
            body = struct.pack("<%dI" % n, *ids) + b"\0" * (pad8(4 * n) - 4 * n)
            body += struct.pack("<%dd" % (2 * n), *[float(v) for pair in U for v in pair])
        return struct.pack("<4sIII", MAGIC, KIND_TORQUES, n, 0) + body
    if np is not None and isinstance(U, np.ndarray):
        U = U.tolist()
    msg: Dict[str, Any] = {"ids": [int(i) for i in ids], "u": [[float(a), float(b)] for a, b in U]}
    if errors:
        msg["errors"] = {str(int(k)): v for k, v in errors.items()}
    return (json.dumps(msg) + "\n").encode()


def last_line(e: BaseException) -> str:
    """The last line of an exception's traceback: `ZeroDivisionError: division by zero`."""
    import traceback

    return traceback.format_exception_only(type(e), e)[-1].strip()


__all__ = ["Wire", "np", "STEP1"]
