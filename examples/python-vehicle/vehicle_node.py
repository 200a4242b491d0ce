#!/usr/bin/env python3
"""A railbridge vehicle node in Python: the Manchester-type vehicle (car body,
bogies, wheelsets) as a linear model about static equilibrium, served over
zenoh as node kind `vehicle` (schemas/WIRE.md).

    python vehicle_node.py --run-id RUN --node-id vehicle --connect tcp/127.0.0.1:PORT
        --run-secret HEX [--tls-ca FILE --tls-cert FILE --tls-key FILE]
        [--idle-timeout-s S] [--spin-wait-us US]

takes the place of `railbridge node vehicle ...` in a run started with
`railbridge run CASE --external vehicle` (without --run-secret the secret is
read from the environment variable RAILBRIDGE_RUN_SECRET). README.md has the
model and its use.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import re
import sys
import threading
import time
import tomllib
import traceback

import numpy as np

import wire
from model import Car, Integrator, ModelError, Support, wheelset_record
from vehicle_file import VehicleFileError, parse as parse_vehicle_file

KIND = "vehicle"
# How long the orchestrator's liveliness token may be gone before the node gives up
# (schemas::link::PRESENCE_GRACE).
PRESENCE_GRACE_S = 3.0
SOFTWARE = "railbridge python vehicle 0.1 (examples/python-vehicle)"
WHEEL_LOADS = "wheel_loads"
WHEELSET_KINEMATICS = "wheelset_kinematics"
ID_RE = re.compile(r"^[A-Za-z0-9_-]{1,64}$")
log = logging.getLogger("railbridge.python_vehicle")


class Refused(Exception):
    """A request answered with `Failed`; the message says why."""


# ----------------------------------------------------------------------------
# Parameters (WIRE.md §7c, vehicle-node/src/node_example.toml)

TOP_KEYS = {
    "wheelsets", "speed_m_s", "start_x_m", "longitudinal", "support_stiffness_n_per_m",
    "static_wheelset_height_m", "speed_controller", "car",
}
CAR_KEYS = {"name", "offset_m", "vehicle_toml"}


def _number(key, v, check, expected):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
            or not check(float(v)):
        raise Refused(f"key `{key}`: expected {expected}, got {v!r}")
    return float(v)


def read_parameters(text: str) -> dict:
    try:
        p = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise Refused(f"not valid TOML: {e}") from None
    for k in p:
        if k not in TOP_KEYS:
            raise Refused(f"key `{k}`: unknown to this node, which cannot honour it "
                          f"(known: {sorted(TOP_KEYS)})")
    for k in ("wheelsets", "speed_m_s", "start_x_m", "car"):
        if k not in p:
            raise Refused(f"key `{k}`: missing")
    n_w = p["wheelsets"]
    if isinstance(n_w, bool) or not isinstance(n_w, int) or n_w < 1:
        raise Refused(f"key `wheelsets`: expected a whole number >= 1, got {n_w!r}")
    out = {
        "wheelsets": n_w,
        "speed_m_s": _number("speed_m_s", p["speed_m_s"], lambda v: v > 0, "a forward speed > 0 m/s"),
        "start_x_m": _number("start_x_m", p["start_x_m"], lambda v: True, "a finite x in m"),
        "support_stiffness_n_per_m": _number(
            "support_stiffness_n_per_m", p.get("support_stiffness_n_per_m", 1.0e9),
            lambda v: v > 0, "a stiffness > 0 N/m"),
        "static_wheelset_height_m": None,
    }
    if "static_wheelset_height_m" in p:
        out["static_wheelset_height_m"] = _number(
            "static_wheelset_height_m", p["static_wheelset_height_m"], lambda v: v > 0,
            "a height > 0 m above the rail top")
    longitudinal = p.get("longitudinal", "prescribed")
    if longitudinal == "speed_controller":
        raise Refused('key `longitudinal`: "speed_controller" is not supported by the Python '
                      'vehicle (its wheelsets move at the constant speed V: "prescribed")')
    if longitudinal != "prescribed":
        raise Refused(f'key `longitudinal`: expected "prescribed", got {longitudinal!r}')
    if "speed_controller" in p:
        raise Refused("key `speed_controller`: not supported by the Python vehicle "
                      '(longitudinal motion is "prescribed")')
    cars = p["car"]
    if not isinstance(cars, list) or not cars or not all(isinstance(c, dict) for c in cars):
        raise Refused("key `car`: expected at least one [[car]] table (name, vehicle_toml)")
    out["cars"] = []
    for i, c in enumerate(cars):
        for k in c:
            if k not in CAR_KEYS:
                raise Refused(f"key `car[{i}].{k}`: unknown (expected one of {sorted(CAR_KEYS)})")
        name = c.get("name")
        if not isinstance(name, str) or not name.strip():
            raise Refused(f"key `car[{i}].name`: expected a non-empty name")
        if any(o["name"] == name for o in out["cars"]):
            raise Refused(f"key `car[{i}].name`: duplicate car name `{name}`")
        offset = _number(f"car[{i}].offset_m", c.get("offset_m", 0.0), lambda v: True,
                         "a finite offset in m")
        text = c.get("vehicle_toml")
        if not isinstance(text, str):
            raise Refused(f"key `car[{i}].vehicle_toml`: expected the vehicle file's text")
        try:
            vf = parse_vehicle_file(text)
        except VehicleFileError as e:
            raise Refused(f"car `{name}` (car[{i}]): key `vehicle_toml`: {e}") from None
        out["cars"].append({"name": name, "offset_m": offset, "file": vf})
    total = sum(len(c["file"].wheelsets) for c in out["cars"])
    if total != n_w:
        per = ", ".join(f"`{c['name']}`: {len(c['file'].wheelsets)}" for c in out["cars"])
        raise Refused(f"key `wheelsets`: {n_w} wheelsets given, but the vehicle files have "
                      f"{total} ({per})")
    return out


# ----------------------------------------------------------------------------
# The train: cars, each its own linear model and integrator


class Train:
    def __init__(self, params: dict, dt: float, alpha: float):
        self.dt = dt
        self.cars: list[tuple[str, Car, Integrator]] = []
        for i, c in enumerate(params["cars"]):
            try:
                k = params["support_stiffness_n_per_m"]
                car = Car(c["file"], params["start_x_m"] + c["offset_m"], params["speed_m_s"],
                          Support(k, k, 0.0), params["static_wheelset_height_m"])
            except ModelError as e:
                raise Refused(f"car `{c['name']}` (car[{i}]): {e}") from None
            self.cars.append((c["name"], car, Integrator(car, dt, alpha)))
        self.n_w = params["wheelsets"]
        several = len(self.cars) > 1
        self.monitors = []
        for name, car, _ in self.cars:
            if car.carbody is not None:
                pre = f"{name}_" if several else ""
                self.monitors += [f"{pre}carbody_ay_m_s2", f"{pre}carbody_az_m_s2",
                                  f"{pre}carbody_y_m"]
        self.monitors += [f"ws{i + 1}_y_m" for i in range(self.n_w)]
        self.monitors.append("newton_iterations")

    def loads(self, inputs: dict) -> list[np.ndarray]:
        """Per car, the generalized forces of its wheelsets' wheel loads."""
        if WHEEL_LOADS not in inputs:
            raise Refused(f"input port `{WHEEL_LOADS}`: missing (got {sorted(inputs)})")
        v = inputs[WHEEL_LOADS]
        if len(v) != 12 * self.n_w:
            raise Refused(f"input port `{WHEEL_LOADS}`: expected {12 * self.n_w} values "
                          f"(2 wheels x 6 per wheelset, {self.n_w} wheelsets), got {len(v)}")
        arr = np.array(v, dtype=float)
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise Refused(f"input port `{WHEEL_LOADS}`: value {bad[0]} is {arr[bad[0]]}, "
                          "expected a finite number")
        per_wheelset = arr.reshape(self.n_w, 2, 6).sum(axis=1)
        out, k = [], 0
        for _, car, _ in self.cars:
            nw = len(car.wheelsets)
            out.append(car.load_vector(per_wheelset[k:k + nw]))
            k += nw
        return out

    def initial(self, inputs):
        return [integ.initial(load) for (_, _, integ), load in zip(self.cars, self.loads(inputs))]

    def advance(self, committed, t_n, inputs):
        t_c = committed[0].t
        if not math.isfinite(t_n) or abs(t_n - t_c) > 0.5 * self.dt:
            raise Refused(f"advance from t = {t_n} s, but the vehicle's committed time is "
                          f"{t_c} s (time step {self.dt} s)")
        loads = self.loads(inputs)
        out = []
        for (name, _, integ), s, load in zip(self.cars, committed, loads):
            try:
                out.append(integ.advance(s, load))
            except ModelError as e:
                raise Refused(f"car `{name}`: {e}") from None
        return out

    def outputs(self, states):
        kin, mon, ws_y = [], [], []
        for (_, car, _), s in zip(self.cars, states):
            q, v, a = s.q.tolist(), s.v.tolist(), s.a.tolist()
            if car.carbody is not None:
                d = car.dof_lists[car.carbody]
                mon += [a[d[1]], a[d[2]], car.eq_lists[car.carbody][1] + q[d[1]]]
            for w in car.wheelsets:
                rec = wheelset_record(car, s.t, q, v, w)
                kin += rec
                ws_y.append(rec[1])
        mon += ws_y
        mon.append(float(max(s.iterations for s in states)))
        return [(WHEELSET_KINEMATICS, kin)], mon


# ----------------------------------------------------------------------------
# The protocol: phases and the commit/rollback contract (WIRE.md §6)


class Host:
    """Answers requests one by one; owns the committed and the trial state."""

    def __init__(self, run_id: str, node_id: str):
        self.run_id = run_id
        self.node_id = node_id
        self.phase = "new"  # new, introduced, configured, trial, committed, shutdown
        self.phase_step = 0
        self.train: Train | None = None
        self.committed = None
        self.trial = None
        self.trial_first = 0  # the first step of the trial's window

    def handle(self, payload: bytes) -> tuple[bytes, bool]:
        """The reply to one request payload, and whether the node has shut down."""
        step, t = 0, 0.0
        try:
            req = wire.decode_request(payload)
            step, t = req.step, req.time_s
            reply = self._handle(req)
        except (Refused, wire.DecodeError) as e:
            reply = self._failed(step, t, str(e))
        except Exception as e:  # never crash: a bug becomes a Failed reply
            traceback.print_exc(file=sys.stderr)
            reply = self._failed(step, t, f"internal error of the Python vehicle: "
                                          f"{type(e).__name__}: {e}")
        return reply, self.phase == "shutdown"

    def _failed(self, step, t, message):
        return wire.reply_failed(self.run_id, self.node_id, step, t, message)

    def _handle(self, req: wire.Request) -> bytes:
        c, phase = req.command, self.phase
        if phase == "shutdown":
            raise Refused("the node has shut down")
        if c == wire.HANDSHAKE:
            if req.node_id != self.node_id:
                raise Refused(f"the orchestrator expects node `{req.node_id}`, this is node "
                              f"`{self.node_id}`")
            # As our Rust nodes: the run id of the handshake names the run in
            # failures from now on (the key expression already binds the run).
            self.run_id = req.run_id
            if phase == "new":
                self.phase = "introduced"
            return wire.reply_handshake(self.node_id, KIND, SOFTWARE)
        if c == wire.SHUTDOWN:
            self.phase = "shutdown"
            return wire.reply_shutting_down()
        if phase == "new":
            raise Refused("expected a handshake first")
        if c == wire.CONFIGURE:
            if phase != "introduced":
                raise Refused("configured twice")
            return self._configure(req)
        if phase == "introduced":
            raise Refused("expected a configuration first")
        if c == wire.INITIALIZE:
            if not (phase == "configured" or (phase == "trial" and self.phase_step == 0)):
                raise Refused("initialize after the run started")
            if req.step != 0:
                raise Refused(f"initialize must be at step 0, got step {req.step}")
            self.trial = self.train.initial(req.inputs)
            self.trial_first = 0
            self.phase, self.phase_step = "trial", 0
            return self._outputs(self.trial)
        if c == wire.ADVANCE:
            return self._outputs(self._advance(req, [req.inputs])[0])
        if c == wire.ADVANCE_WINDOW:
            if not req.window:
                raise Refused("a window of no steps")
            return wire.reply_window_outputs(
                [self.train.outputs(s) for s in self._advance(req, req.window)])
        if c == wire.COMMIT:
            if phase == "trial" and self.phase_step == req.step:
                self.committed, self.trial = self.trial, None
                self.phase = "committed"
                return wire.reply_committed()
            if phase == "committed" and self.phase_step == req.step:
                return wire.reply_committed()  # a commit sent again (WIRE.md §6)
            raise Refused(f"commit of step {req.step} without a trial of that step "
                          f"(node state: {self._state()})")
        if c in (wire.CHECKPOINT, wire.RESTORE):
            # WIRE.md §6: a node that keeps no checkpoints says so; the
            # orchestrator names it before the first step.
            raise Refused("this node does not support checkpoints (Checkpoint/Restore)")
        raise Refused(f"unexpected command {c}")

    def _state(self):
        return f"{self.phase} {self.phase_step}" if self.phase in ("trial", "committed") \
            else self.phase

    def _configure(self, req):
        a, dt = req.alpha, req.time_step_s
        if not (math.isfinite(a) and -1.0 / 3.0 - 1e-12 <= a <= 0.0):
            raise Refused(f"alpha = {a}: HHT-alpha needs alpha in [-1/3, 0]")
        if not (math.isfinite(dt) and dt > 0.0):
            raise Refused(f"time step time_step_s = {dt} must be positive")
        prefix = f"parameters of node `{self.node_id}`"
        try:
            params = read_parameters(req.parameters_toml)
            train = Train(params, dt, a)
        except Refused as e:
            raise Refused(f"{prefix}: {e}") from None
        except (ModelError, np.linalg.LinAlgError) as e:
            raise Refused(f"{prefix}: {e}") from None
        self.train = train
        self.phase = "configured"
        n_w = train.n_w
        return wire.reply_configured([(WHEEL_LOADS, 12 * n_w)],
                                     [(WHEELSET_KINEMATICS, 13 * n_w)], train.monitors)

    def _advance(self, req, window):
        """Advance (one step) or AdvanceWindow (WIRE.md §6, "Time windows"):
        from the committed state through the steps of `window` (each step's
        inputs), step n+j from the state step n+j-1 reached; returns the
        states at every step, the last one the trial."""
        step, phase, ps = req.step, self.phase, self.phase_step
        if phase == "committed":
            ok, commit_first = step == ps + 1, False
        elif phase == "trial" and step == self.trial_first:
            ok, commit_first = self.trial_first > 0, False  # another iteration: redo
        elif phase == "trial":
            ok, commit_first = step == ps + 1, True  # the next step commits this one
        else:
            ok, commit_first = False, False
        if not ok:
            what = "advance" if len(window) == 1 else "window"
            raise Refused(f"{what} of step {step} out of sequence (node state: {self._state()})")
        if commit_first:
            self.committed, self.trial = self.trial, None
            self.phase, self.phase_step = "committed", step - 1
        states, state = [], self.committed
        try:
            for j, inputs in enumerate(window):
                t_n = req.time_s if j == 0 else (step - 1 + j) * self.train.dt
                state = self.train.advance(state, t_n, inputs)
                states.append(state)
        except Exception:
            # The step has no trial: the next Advance of it starts again.
            self.trial = None
            self.phase, self.phase_step = "committed", step - 1
            raise
        self.trial = state
        self.trial_first = step
        self.phase, self.phase_step = "trial", step + len(window) - 1
        return states

    def _outputs(self, states):
        outputs, monitors = self.train.outputs(states)
        return wire.reply_outputs(outputs, monitors)


# ----------------------------------------------------------------------------
# Authentication (WIRE.md §3a): which queries are served, and how replies are sealed


class GuardedHost:
    """A `Host` behind a `wire.Guard`: answers the payload of each query on the
    node's key with the sealed reply payload, or with None (no reply at all)
    when the query is not from this run's orchestrator (forged, too short, a
    replay) or when another process serves this node id (`refused` is then
    set, and every later query is left unanswered too). As `answer` of
    schemas/src/link.rs."""

    IGNORED, SERVED, SHUT_DOWN, REFUSED = "ignored", "served", "shut down", "refused"

    def __init__(self, run_id: str, node_id: str, secret: bytes, instance: bytes | None = None):
        self.guard = wire.Guard(run_id, node_id, secret, instance)
        self.host = Host(run_id, node_id)
        self.refused = False

    @property
    def instance(self) -> bytes:
        return self.guard.instance

    def answer(self, payload: bytes) -> tuple[bytes | None, str]:
        """The reply payload (None: send nothing) and what happened."""
        if self.refused:
            return None, self.REFUSED
        verdict = self.guard.judge(payload)
        if verdict.action == "ignore":
            log.debug("node `%s` of run %s ignored a query of %d bytes that is not from this "
                      "run's orchestrator: %s", self.guard.node_id, self.guard.run_id,
                      len(payload), verdict.why)
            return None, self.IGNORED
        if verdict.action == "refused":
            self.refused = True
            return None, self.REFUSED
        body, shut = self.host.handle(verdict.body)
        return self.guard.seal(verdict.tag, body), self.SHUT_DOWN if shut else self.SERVED


# ----------------------------------------------------------------------------
# zenoh (WIRE.md §1-§2)


def rpc_key(run_id: str, node_id: str) -> str:
    """The node's queryable (keys::node_rpc)."""
    return f"railbridge/{run_id}/node/{node_id}/rpc"


def alive_key(run_id: str, node_id: str, instance: bytes) -> str:
    """The liveliness token of this node process: its instance as 32 lower-case
    hexadecimal digits at the end (keys::node_alive)."""
    return f"railbridge/{run_id}/alive/node/{node_id}/{instance.hex()}"


def orchestrator_alive_key(run_id: str) -> str:
    """The liveliness token of the run's orchestrator (keys::orchestrator_alive)."""
    return f"railbridge/{run_id}/alive/orchestrator"


def zenoh_config_json5(connect, tls=None) -> str:
    """The session's configuration, as `open_session` of schemas/src/link.rs
    makes a node's: a client with explicit endpoints, no multicast or gossip
    scouting; with `tls` = (ca, cert, key) zenoh's TLS transport with mutual
    authentication."""
    import json

    parts = [
        'mode: "client"',
        "listen: { endpoints: [] }",
        f"connect: {{ endpoints: {json.dumps(list(connect))}, timeout_ms: 10000, "
        "exit_on_failure: true }",
        "scouting: { multicast: { enabled: false }, gossip: { enabled: false } }",
    ]
    if tls is not None:
        ca, cert, key = (json.dumps(str(p)) for p in tls)
        parts.append(
            f"transport: {{ link: {{ tls: {{ root_ca_certificate: {ca}, "
            f"listen_certificate: {cert}, listen_private_key: {key}, "
            f"connect_certificate: {cert}, connect_private_key: {key}, "
            "enable_mtls: true } } }")
    return "{ " + ", ".join(parts) + " }"


def serve(args) -> int:
    import zenoh

    run, node = args.run_id, args.node_id
    tls = (args.tls_ca, args.tls_cert, args.tls_key) if args.tls_ca else None
    if tls is not None:
        for what, path in zip(("CA certificate", "certificate", "private key"), tls):
            if not os.path.isfile(path):
                print(f"python vehicle `{node}`: cannot connect to {args.connect}: TLS {what} "
                      f"{path} is not a readable file", file=sys.stderr)
                return 1
    try:
        conf = zenoh.Config.from_json5(zenoh_config_json5(args.connect, tls))
        session = zenoh.open(conf)
    except Exception as e:
        print(f"python vehicle `{node}`: cannot connect to {args.connect}: {e}", file=sys.stderr)
        return 1
    served = GuardedHost(run, node, args.run_secret)
    done = threading.Event()
    lock = threading.Lock()
    last = [time.monotonic()]
    # When the orchestrator's token went (None: it is there). A link that breaks and
    # comes back redeclares it within about a second: give up only after
    # PRESENCE_GRACE_S (WIRE.md §1).
    orchestrator = {"seen": False, "gone": None}

    def on_query(query):
        with lock:
            payload = query.payload
            data = payload.to_bytes() if payload is not None else b""
            reply, what = served.answer(bytes(data))
            if what == GuardedHost.REFUSED:
                done.set()
            if reply is None:
                return  # no reply at all: the query ends unanswered by this node
            last[0] = time.monotonic()
            try:
                query.reply(query.key_expr, reply)
            except Exception as e:
                print(f"python vehicle `{node}`: cannot reply: {e}", file=sys.stderr)
            if what == GuardedHost.SHUT_DOWN:
                done.set()

    def on_orchestrator(sample):
        if sample.kind == zenoh.SampleKind.PUT:
            orchestrator["seen"], orchestrator["gone"] = True, None
        else:
            orchestrator["gone"] = time.monotonic()

    # The queryable first, then the token: its appearance means the node is ready.
    queryable = session.declare_queryable(rpc_key(run, node), on_query)
    watch = session.liveliness().declare_subscriber(orchestrator_alive_key(run),
                                                    on_orchestrator, history=True)
    token = session.liveliness().declare_token(alive_key(run, node, served.instance))
    code = 0
    try:
        while not done.wait(0.1):
            gone = orchestrator["gone"]
            if orchestrator["seen"] and gone is not None \
                    and time.monotonic() - gone > PRESENCE_GRACE_S:
                print(f"python vehicle `{node}`: the orchestrator of run `{run}` is gone",
                      file=sys.stderr)
                code = 1
                break
            if time.monotonic() - last[0] > args.idle_timeout_s:
                print(f"python vehicle `{node}`: no request for {args.idle_timeout_s} s: giving up",
                      file=sys.stderr)
                code = 1
                break
        if served.refused:
            print(f"python vehicle `{node}` of run {run}: {served.guard.refused_message()}",
                  file=sys.stderr)
            code = 1
    except KeyboardInterrupt:
        code = 130
    token.undeclare()
    watch.undeclare()
    queryable.undeclare()
    session.close()
    return code


def _log_level() -> int:
    """The level of `RAILBRIDGE_LOG` when it is a plain level name (as the Rust
    side's filter, e.g. `debug`), else warnings only."""
    text = os.environ.get("RAILBRIDGE_LOG", "").strip().lower()
    names = {"trace": logging.DEBUG, "debug": logging.DEBUG, "info": logging.INFO,
             "warn": logging.WARNING, "warning": logging.WARNING, "error": logging.ERROR}
    return names.get(text, logging.WARNING)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run-id", required=True)
    ap.add_argument("--node-id", required=True)
    ap.add_argument("--connect", action="append", required=True,
                    help="zenoh endpoint(s), e.g. tcp/192.0.2.10:7447 or tls/192.0.2.10:7447")
    ap.add_argument("--run-secret", metavar="HEX",
                    help=f"the run's secret, 64 hex digits (the orchestrator prints it); "
                         f"default: the environment variable {wire.SECRET_ENV}. Requests not "
                         "sealed with it are ignored (WIRE.md §3a)")
    ap.add_argument("--tls-ca", metavar="FILE",
                    help="TLS: the CA certificate (PEM) of the run, for tls/ endpoints "
                         "(with --tls-cert and --tls-key)")
    ap.add_argument("--tls-cert", metavar="FILE",
                    help="TLS: this node's certificate (PEM), signed by the run's CA")
    ap.add_argument("--tls-key", metavar="FILE", help="TLS: this node's private key (PEM)")
    ap.add_argument("--idle-timeout-s", type=float, default=120.0,
                    help="give up when no request comes for this long (default 120)")
    ap.add_argument("--spin-wait-us", type=int, default=300,
                    help="accepted for the same command line as the Rust nodes; this node "
                         "answers inside zenoh's delivery callback, so it has no effect")
    args = ap.parse_args(argv)
    for key, v in (("--run-id", args.run_id), ("--node-id", args.node_id)):
        if not ID_RE.match(v):
            ap.error(f"{key} {v!r}: expected 1-64 characters of A-Z a-z 0-9 _ -")
    if not (math.isfinite(args.idle_timeout_s) and args.idle_timeout_s > 0):
        ap.error(f"--idle-timeout-s {args.idle_timeout_s}: expected a time > 0 s")
    tls_given = [f for f, v in (("--tls-ca", args.tls_ca), ("--tls-cert", args.tls_cert),
                                ("--tls-key", args.tls_key)) if v is not None]
    if tls_given and len(tls_given) != 3:
        ap.error(f"{', '.join(tls_given)}: give all three of --tls-ca, --tls-cert and "
                 "--tls-key, or none")
    if args.run_secret is not None:
        source, text = "--run-secret", args.run_secret
    else:
        source, text = wire.SECRET_ENV, os.environ.get(wire.SECRET_ENV, "")
        if not text.strip():
            ap.error(f"the run secret is missing: give --run-secret HEX or set {wire.SECRET_ENV} "
                     "(64 hexadecimal digits; the orchestrator prints it)")
    try:
        args.run_secret = wire.parse_secret(text)
    except wire.SecretError as e:
        ap.error(f"{source}: the run secret: {e}")
    logging.basicConfig(level=_log_level(), stream=sys.stderr,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    return serve(args)


if __name__ == "__main__":
    sys.exit(main())
