"""The railbridge wire format (schemas/WIRE.md §3-§5), written by hand.

Every message body is the postcard encoding of the pair (schema_version,
body): unsigned integers as LEB128 varints, f64 as 8 little-endian bytes,
strings and sequences as a varint length then the items, structs as their
fields in order, enums as a varint variant index then the variant's fields.

Requests (orchestrator -> node) are decoded into `Request`; replies
(node -> orchestrator) are encoded by the `reply_*` functions.

Since schema version 3 every payload on the wire carries an authentication
trailer after its body (WIRE.md §3a, `schemas/src/auth.rs`), bound to the run
by the run's secret (32 bytes the orchestrator draws and hands only to its
nodes):

- a request is  body ‖ sequence (u64 LE) ‖ instance (16 bytes) ‖ tag (32 bytes),
  tag = HMAC-SHA256(secret, "railbridge-request\0" ‖ run ‖ "\0" ‖ node ‖ "\0"
  ‖ sequence ‖ instance ‖ body); the instance is the node process's nonce,
  or 16 zero bytes before the node is bound (the handshake);
- a reply is  body ‖ instance ‖ tag,
  tag = HMAC-SHA256(secret, "railbridge-reply\0" ‖ request tag ‖ instance ‖ body).

`Guard` is a node's side of it: which requests to serve, ignore or take as a
refusal. Nothing here knows of zenoh or of the vehicle.
"""

from __future__ import annotations

import hashlib
import hmac
import math
import os
import re
import struct
from dataclasses import dataclass, field

SCHEMA_VERSION = 4

# Command variant indices (WIRE.md §4).
(HANDSHAKE, CONFIGURE, INITIALIZE, ADVANCE, COMMIT, SHUTDOWN, CHECKPOINT, RESTORE,
 ADVANCE_WINDOW) = range(9)
COMMAND_NAMES = ["Handshake", "Configure", "Initialize", "Advance", "Commit", "Shutdown",
                 "Checkpoint", "Restore", "AdvanceWindow"]

# Reply variant indices (WIRE.md §5).
R_HANDSHAKE, R_CONFIGURED, R_OUTPUTS, R_COMMITTED, R_SHUTTING_DOWN, R_FAILED = range(6)
R_WINDOW_OUTPUTS = 8

_F64 = struct.Struct("<d")


class DecodeError(Exception):
    """Bytes that are not a request of our schema version."""


class VersionMismatch(DecodeError):
    """The peer speaks another schema version."""

    def __init__(self, theirs: int):
        super().__init__(
            f"schema version mismatch on orchestrator_to_node: the peer speaks schema "
            f"version {theirs}, we speak {SCHEMA_VERSION}"
        )
        self.theirs = theirs


# ---------------------------------------------------------------- encoding


def varint(n: int) -> bytes:
    """Unsigned LEB128 (0 -> 00, 300 -> AC 02)."""
    if n < 0:
        raise ValueError(f"varint of a negative number {n}")
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def f64(x: float) -> bytes:
    return _F64.pack(x)


def string(s: str) -> bytes:
    b = s.encode("utf-8")
    return varint(len(b)) + b


def f64_vec(values) -> bytes:
    values = [float(v) for v in values]
    return varint(len(values)) + struct.pack(f"<{len(values)}d", *values)


def port(name: str, values) -> bytes:
    return string(name) + f64_vec(values)


def port_spec(name: str, length: int) -> bytes:
    return string(name) + varint(length)


def _message(variant: int, body: bytes = b"") -> bytes:
    return varint(SCHEMA_VERSION) + varint(variant) + body


def reply_handshake(node_id: str, kind: str, software: str) -> bytes:
    return _message(R_HANDSHAKE, string(node_id) + string(kind) + string(software))


def reply_configured(inputs, outputs, monitors) -> bytes:
    """inputs, outputs: [(name, len)], monitors: [name]."""
    body = varint(len(inputs)) + b"".join(port_spec(n, k) for n, k in inputs)
    body += varint(len(outputs)) + b"".join(port_spec(n, k) for n, k in outputs)
    body += varint(len(monitors)) + b"".join(string(m) for m in monitors)
    return _message(R_CONFIGURED, body)


def reply_outputs(outputs, monitors) -> bytes:
    """outputs: [(name, values)], monitors: values in the declared order."""
    body = varint(len(outputs)) + b"".join(port(n, v) for n, v in outputs)
    return _message(R_OUTPUTS, body + f64_vec(monitors))


def reply_window_outputs(steps) -> bytes:
    """steps: [(outputs, monitors)] of every step of a window, in time order (WIRE.md §5)."""
    body = varint(len(steps))
    for outputs, monitors in steps:
        body += varint(len(outputs)) + b"".join(port(n, v) for n, v in outputs)
        body += f64_vec(monitors)
    return _message(R_WINDOW_OUTPUTS, body)


def reply_committed() -> bytes:
    return _message(R_COMMITTED)


def reply_shutting_down() -> bytes:
    return _message(R_SHUTTING_DOWN)


def reply_failed(run_id: str, node_id: str, step: int, time_s: float, message: str) -> bytes:
    t = time_s if isinstance(time_s, float) and math.isfinite(time_s) else 0.0
    body = string(run_id) + string(node_id) + varint(step) + f64(t) + string(message)
    return _message(R_FAILED, body)


# ---------------------------------------------------------------- decoding


class Reader:
    """A cursor over a payload; every read checks the bounds."""

    def __init__(self, buf: bytes):
        self.buf = buf
        self.i = 0

    def _need(self, n: int, what: str):
        if self.i + n > len(self.buf):
            raise DecodeError(
                f"truncated message ({len(self.buf)} bytes): {what} at byte {self.i}"
            )

    def varint(self, what: str = "varint", bits: int = 64) -> int:
        i = self.i
        if i < len(self.buf) and self.buf[i] < 0x80:  # one byte: the common case
            self.i = i + 1
            return self.buf[i]
        n = shift = 0
        while True:
            self._need(1, what)
            b = self.buf[self.i]
            self.i += 1
            n |= (b & 0x7F) << shift
            shift += 7
            if not b & 0x80:
                break
            if shift >= bits + 7:
                raise DecodeError(f"{what}: varint longer than {bits} bits")
        if n >> bits:
            raise DecodeError(f"{what}: {n} does not fit in {bits} bits")
        return n

    def f64(self, what: str = "f64") -> float:
        self._need(8, what)
        (x,) = _F64.unpack_from(self.buf, self.i)
        self.i += 8
        return x

    def string(self, what: str = "string") -> str:
        n = self.varint(what + " length")
        self._need(n, what)
        s = self.buf[self.i : self.i + n]
        self.i += n
        try:
            return s.decode("utf-8")
        except UnicodeDecodeError as e:
            raise DecodeError(f"{what}: not UTF-8 ({e})") from None

    def f64_vec(self, what: str = "values") -> list[float]:
        n = self.varint(what + " length")
        self._need(8 * n, what)
        values = list(struct.unpack_from(f"<{n}d", self.buf, self.i))
        self.i += 8 * n
        return values

    def ports(self, what: str = "inputs") -> dict[str, list[float]]:
        n = self.varint(what + " count")
        out: dict[str, list[float]] = {}
        for k in range(n):
            name = self.string(f"{what}[{k}].name")
            out[name] = self.f64_vec(f"{what}[{k}] `{name}` values")
        return out


@dataclass
class Request:
    step: int
    iteration: int
    time_s: float
    command: int
    # Handshake
    run_id: str = ""
    node_id: str = ""
    # Configure
    time_step_s: float = 0.0
    alpha: float = 0.0
    parameters_toml: str = ""
    # Initialize, Advance
    inputs: dict[str, list[float]] = field(default_factory=dict)
    # AdvanceWindow: the inputs of every step of the window, in time order
    window: list[dict[str, list[float]]] = field(default_factory=list)

    @property
    def name(self) -> str:
        return COMMAND_NAMES[self.command]


def decode_request(buf: bytes) -> Request:
    """A request, its schema version checked first (WIRE.md §3)."""
    r = Reader(buf)
    version = r.varint("schema version", 32)
    if version != SCHEMA_VERSION:
        raise VersionMismatch(version)
    req = read_request(r)
    if r.i != len(buf):
        raise DecodeError(f"{len(buf) - r.i} trailing bytes after the {req.name} request")
    return req


def read_request(r: Reader) -> Request:
    """The body of a request (after the schema version)."""
    step = r.varint("step", 64)
    iteration = r.varint("iteration", 32)
    time_s = r.f64("time_s")
    command = r.varint("command", 32)
    req = Request(step, iteration, time_s, command)
    if command == HANDSHAKE:
        req.run_id = r.string("run_id")
        req.node_id = r.string("node_id")
    elif command == CONFIGURE:
        req.time_step_s = r.f64("time_step_s")
        req.alpha = r.f64("alpha")
        req.parameters_toml = r.string("parameters_toml")
    elif command in (INITIALIZE, ADVANCE):
        req.inputs = r.ports("inputs")
    elif command == ADVANCE_WINDOW:  # Vec<Exchange>: a count, then each step's ports
        n = r.varint("window steps", 32)
        req.window = [r.ports(f"window step {k + 1} inputs") for k in range(n)]
    elif command in (COMMIT, SHUTDOWN, CHECKPOINT):
        pass
    elif command == RESTORE:  # Snapshot: kind, then the state's bytes (WIRE.md §4)
        req.snapshot_kind = r.string("snapshot kind")
        n = r.varint("snapshot length", 64)
        if n > len(r.buf) - r.i:
            raise DecodeError(f"snapshot: {n} bytes announced, {len(r.buf) - r.i} left")
        req.snapshot_state = r.buf[r.i:r.i + n]
        r.i += n
    else:
        raise DecodeError(f"unknown command variant {command} (expected 0-8)")
    return req


# ---------------------------------------------------------------- authentication (WIRE.md §3a)

SECRET_LEN = 32
"""Length of the run secret, bytes."""
INSTANCE_LEN = 16
"""Length of a node instance nonce, bytes."""
TAG_LEN = 32
"""Length of an HMAC-SHA256 tag, bytes."""
REQUEST_TRAILER_LEN = 8 + INSTANCE_LEN + TAG_LEN
"""Bytes a request carries after its body: sequence, instance, tag (56)."""
REPLY_TRAILER_LEN = INSTANCE_LEN + TAG_LEN
"""Bytes a reply carries after its body: instance, tag (48)."""
SECRET_ENV = "RAILBRIDGE_RUN_SECRET"
"""The environment variable that carries the run secret (hex) to a node."""
UNBOUND = bytes(INSTANCE_LEN)
"""No instance: a request for whichever node answers (the handshake)."""

_REQUEST_DOMAIN = b"railbridge-request\0"
_REPLY_DOMAIN = b"railbridge-reply\0"
_U64 = struct.Struct("<Q")


class SecretError(ValueError):
    """A run secret that is not 64 hexadecimal digits."""


def parse_secret(text: str) -> bytes:
    """The 32 bytes of a run secret given as 64 hexadecimal digits (surrounding
    white space ignored, either case), as the Rust side reads it."""
    t = text.strip()
    if not re.fullmatch(r"[0-9A-Fa-f]{%d}" % (2 * SECRET_LEN), t):
        raise SecretError(f"expected {SECRET_LEN} bytes as {2 * SECRET_LEN} hexadecimal "
                          f"digits, got {len(text)} characters")
    return bytes.fromhex(t)


def fresh_instance() -> bytes:
    """A node instance nonce from the OS's random generator, never all zeros."""
    while True:
        i = os.urandom(INSTANCE_LEN)
        if i != UNBOUND:
            return i


def request_tag(secret: bytes, run_id: str, node_id: str, sequence: int, instance: bytes,
                body: bytes) -> bytes:
    """The HMAC-SHA256 tag of a request for node `node_id` of run `run_id`."""
    msg = b"".join((_REQUEST_DOMAIN, run_id.encode("utf-8"), b"\0", node_id.encode("utf-8"),
                    b"\0", _U64.pack(sequence), instance, body))
    return hmac.new(secret, msg, hashlib.sha256).digest()


def reply_tag(secret: bytes, req_tag: bytes, instance: bytes, body: bytes) -> bytes:
    """The HMAC-SHA256 tag of the reply of `instance` to the request tagged `req_tag`."""
    return hmac.new(secret, _REPLY_DOMAIN + req_tag + instance + body, hashlib.sha256).digest()


def seal_request(secret: bytes, run_id: str, node_id: str, sequence: int, instance: bytes,
                 body: bytes) -> tuple[bytes, bytes]:
    """The request payload (body and trailer) and its tag (the orchestrator's side;
    here for the tests)."""
    tag = request_tag(secret, run_id, node_id, sequence, instance, body)
    return body + _U64.pack(sequence) + instance + tag, tag


@dataclass(frozen=True)
class OpenedRequest:
    """A request whose tag holds."""

    body: bytes
    sequence: int
    instance: bytes
    tag: bytes


def open_request(secret: bytes, run_id: str, node_id: str,
                 payload: bytes) -> OpenedRequest | None:
    """The request in `payload` if its trailer was made with `secret` for node
    `node_id` of run `run_id`; None otherwise (too short, another run, another
    node, tampered with, or a stranger's)."""
    split = len(payload) - REQUEST_TRAILER_LEN
    if split < 0:
        return None
    body, trailer = payload[:split], payload[split:]
    (sequence,) = _U64.unpack_from(trailer, 0)
    instance = trailer[8:8 + INSTANCE_LEN]
    tag = trailer[8 + INSTANCE_LEN:]
    want = request_tag(secret, run_id, node_id, sequence, instance, body)
    if not hmac.compare_digest(tag, want):
        return None
    return OpenedRequest(body, sequence, instance, tag)


def seal_reply(secret: bytes, req_tag: bytes, instance: bytes, body: bytes) -> bytes:
    """The reply payload: `body` ‖ instance ‖ tag."""
    return body + instance + reply_tag(secret, req_tag, instance, body)


def open_reply(secret: bytes, req_tag: bytes, payload: bytes) -> tuple[bytes, bytes] | None:
    """(body, instance) of a reply to the request tagged `req_tag`, or None unless it
    was made with `secret` for that very request (the orchestrator's side; here for
    the tests)."""
    split = len(payload) - REPLY_TRAILER_LEN
    if split < 0:
        return None
    body, instance, tag = payload[:split], payload[split:split + INSTANCE_LEN], \
        payload[split + INSTANCE_LEN:]
    if not hmac.compare_digest(tag, reply_tag(secret, req_tag, instance, body)):
        return None
    return body, instance


@dataclass(frozen=True)
class Verdict:
    """What to do with one query: "serve" (`body`, and `tag`, which the reply
    must cover), "ignore" (no reply at all; `why` for the debug log) or
    "refused" (the request is for another instance of this node id: another
    process serves it)."""

    action: str
    body: bytes = b""
    tag: bytes = b""
    why: str = ""


class Guard:
    """What a serving node knows of its run: the run, its own id and instance,
    the run secret, and the last request sequence it accepted (as `Guard` of
    schemas/src/link.rs)."""

    def __init__(self, run_id: str, node_id: str, secret: bytes, instance: bytes | None = None):
        if len(secret) != SECRET_LEN:
            raise SecretError(f"a run secret has {SECRET_LEN} bytes, got {len(secret)}")
        self.run_id = run_id
        self.node_id = node_id
        self.secret = bytes(secret)
        self.instance = fresh_instance() if instance is None else bytes(instance)
        if len(self.instance) != INSTANCE_LEN or self.instance == UNBOUND:
            raise ValueError("an instance has 16 bytes, not all zero")
        self.last_sequence: int | None = None

    def judge(self, payload: bytes) -> Verdict:
        opened = open_request(self.secret, self.run_id, self.node_id, payload)
        if opened is None:
            return Verdict("ignore", why="its authentication tag does not hold")
        if self.last_sequence is not None and opened.sequence <= self.last_sequence:
            return Verdict("ignore", why="it is a replay (its sequence number is not new)")
        if opened.instance != UNBOUND and opened.instance != self.instance:
            return Verdict("refused")
        self.last_sequence = opened.sequence
        return Verdict("serve", opened.body, opened.tag)

    def seal(self, req_tag: bytes, body: bytes) -> bytes:
        """The reply payload of this instance to the request tagged `req_tag`."""
        return seal_reply(self.secret, req_tag, self.instance, body)

    def refused_message(self) -> str:
        return (f"refused: another node serves as `{self.node_id}` in run {self.run_id} "
                "(a second node with an existing id)")
