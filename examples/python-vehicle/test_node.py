"""Checks of the Python vehicle node without a network: the wire format
against the byte examples of schemas/WIRE.md §8, the authentication trailers
of §3a (schemas/src/auth.rs), the commit/rollback contract of §6, the
refusals of §7b-§7c, and the start-up of the vehicle node's docs.

    python -m unittest test_node        (in examples/python-vehicle)
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import pathlib
import re
import struct
import unittest
from unittest import mock

import numpy as np

import vehicle_node
import wire
from vehicle_node import GuardedHost, Host

ROOT = pathlib.Path(__file__).resolve().parents[2]
MANCHESTER = (ROOT / "cases/vehicles/manchester.toml").read_text()
DT, ALPHA, V, H = 1e-3, -0.05, 100 / 3.6, 0.4597


def request(step, iteration, t, command, body=b"", version=wire.SCHEMA_VERSION):
    return (wire.varint(version) + wire.varint(step) + wire.varint(iteration) + wire.f64(t)
            + wire.varint(command) + body)


def handshake(run="r", node="vehicle"):
    return request(0, 0, 0.0, wire.HANDSHAKE, wire.string(run) + wire.string(node))


def configure(text, dt=DT, alpha=ALPHA):
    return request(0, 0, 0.0, wire.CONFIGURE, wire.f64(dt) + wire.f64(alpha) + wire.string(text))


def exchange(command, step, iteration, values, name="wheel_loads"):
    t = max(step - 1, 0) * DT
    ports = wire.varint(1) + wire.port(name, values) if name else wire.varint(0)
    return request(step, iteration, t, command, ports)


def parameters(vehicle=MANCHESTER, extra="", wheelsets=4):
    return (f"wheelsets = {wheelsets}\nspeed_m_s = {V!r}\nstart_x_m = -20.0\n"
            f"static_wheelset_height_m = {H!r}\n{extra}\n[[car]]\nname = \"m\"\n"
            f"vehicle_toml = '''\n{vehicle}\n'''\n")


def decode_reply(b):
    r = wire.Reader(b)
    assert r.varint() == wire.SCHEMA_VERSION
    v = r.varint()
    if v == wire.R_OUTPUTS:
        ports = r.ports("outputs")
        return "outputs", ports, r.f64_vec()
    if v == wire.R_FAILED:
        return "failed", r.string(), r.string(), r.varint(), r.f64(), r.string()
    if v == wire.R_CONFIGURED:
        ins = [(r.string(), r.varint()) for _ in range(r.varint())]
        outs = [(r.string(), r.varint()) for _ in range(r.varint())]
        return "configured", ins, outs, [r.string() for _ in range(r.varint())]
    return {wire.R_HANDSHAKE: "handshake", wire.R_COMMITTED: "committed",
            wire.R_SHUTTING_DOWN: "shutting down"}[v], r


class WireFormat(unittest.TestCase):
    # Reference: the byte examples of schemas/WIRE.md §8, literally.
    def test_handshake_request_of_wire_md(self):
        b = bytes.fromhex("04 00 00 0000000000000000 00 0172 016E".replace(" ", ""))
        req = wire.decode_request(b)
        self.assertEqual((req.step, req.iteration, req.time_s, req.command, req.run_id,
                          req.node_id), (0, 0, 0.0, wire.HANDSHAKE, "r", "n"))

    def test_outputs_reply_of_wire_md(self):
        want = bytes.fromhex("04 02 01 0178 01 000000000000F03F 01 0000000000000040"
                             .replace(" ", ""))
        self.assertEqual(wire.reply_outputs([("x", [1.0])], [2.0]), want)

    # Reference: the Checkpoint and Restore examples of WIRE.md §8: this node
    # decodes both (and answers that it keeps no checkpoints).
    def test_checkpoint_and_restore_requests_of_wire_md(self):
        b = bytes.fromhex("04 AC02 00 333333333333D33F 06".replace(" ", ""))
        req = wire.decode_request(b)
        self.assertEqual((req.step, req.time_s, req.command), (300, 0.3, wire.CHECKPOINT))
        b = bytes.fromhex("04 AC02 00 333333333333D33F 07 06627269646765 03010203"
                          .replace(" ", ""))
        req = wire.decode_request(b)
        self.assertEqual((req.command, req.snapshot_kind, req.snapshot_state),
                         (wire.RESTORE, "bridge", b"\x01\x02\x03"))

    # Reference: LEB128 as WIRE.md §3 states it (0 -> 00, 300 -> AC 02).
    def test_varints(self):
        self.assertEqual(wire.varint(0), b"\x00")
        self.assertEqual(wire.varint(300), b"\xac\x02")
        r = wire.Reader(wire.varint(2**64 - 1))
        self.assertEqual(r.varint(), 2**64 - 1)

    # Reference: WIRE.md §3, "version first": refuse, saying both numbers.
    def test_other_schema_version_is_refused_naming_both(self):
        h = Host("r", "vehicle")
        reply, _ = h.handle(request(0, 0, 0.0, wire.HANDSHAKE, wire.string("r") +
                                    wire.string("vehicle"), version=1))
        kind, run, node, step, t, msg = decode_reply(reply)
        self.assertEqual(kind, "failed")
        self.assertIn("version 1", msg)
        self.assertIn("we speak 4", msg)


class Node(unittest.TestCase):
    def configured(self, text=None):
        h = Host("r", "vehicle")
        self.assertEqual(decode_reply(h.handle(handshake())[0])[0], "handshake")
        reply = decode_reply(h.handle(configure(text or parameters()))[0])
        return h, reply

    def failed(self, h, payload, *needles):
        kind, *rest = decode_reply(h.handle(payload)[0])
        self.assertEqual(kind, "failed", rest)
        msg = rest[-1]
        for n in needles:
            self.assertIn(n, msg)
        return msg

    def static_loads(self, h):
        # The static wheel loads of the start-up, in the layout of wheel_loads.
        car = h.train.cars[0][1]
        return list(np.concatenate(car.static_wheel_loads))

    # Reference: WIRE.md §7b-§7c and monitor.rs: the ports and monitor names.
    def test_interface(self):
        _, (kind, ins, outs, monitors) = self.configured()
        self.assertEqual(kind, "configured")
        self.assertEqual(ins, [("wheel_loads", 48)])
        self.assertEqual(outs, [("wheelset_kinematics", 52)])
        self.assertEqual(monitors, ["carbody_ay_m_s2", "carbody_az_m_s2", "carbody_y_m",
                                    "ws1_y_m", "ws2_y_m", "ws3_y_m", "ws4_y_m",
                                    "newton_iterations"])

    # Reference: vehicle-node/src/node.rs (trains): wheelsets numbered car by
    # car, each car at start_x_m + offset_m, car-body monitors prefixed with
    # the car's name when there are several cars.
    def test_a_train_of_two_cars(self):
        second = '\n[[car]]\nname = "second"\noffset_m = -26.0\nvehicle_toml = """\n'
        two = parameters(wheelsets=8) + second + MANCHESTER + '\n"""\n'
        h, (kind, ins, outs, monitors) = self.configured(two)
        self.assertEqual((ins, outs), ([("wheel_loads", 96)], [("wheelset_kinematics", 104)]))
        self.assertEqual(monitors[:6], ["m_carbody_ay_m_s2", "m_carbody_az_m_s2", "m_carbody_y_m",
                                        "second_carbody_ay_m_s2", "second_carbody_az_m_s2",
                                        "second_carbody_y_m"])
        self.assertEqual(monitors[6:], [f"ws{i}_y_m" for i in range(1, 9)] + ["newton_iterations"])
        _, ports, _ = decode_reply(h.handle(exchange(wire.INITIALIZE, 0, 1, [0.0] * 96))[0])
        xs = [ports["wheelset_kinematics"][13 * i] for i in range(8)]
        design = (10.78, 8.22, -8.22, -10.78)
        self.assertEqual(xs, [-20.0 + x for x in design] + [-46.0 + x for x in design])

    # Reference: the start-up of vehicle-node/src/node.rs: wheelsets at
    # start_x_m + their design x, mean height = static_wheelset_height_m,
    # forward speed V, spin V/r0 about the axle (unit quaternion, axle along y).
    def test_start_up(self):
        h, _ = self.configured()
        kind, ports, _ = decode_reply(h.handle(exchange(wire.INITIALIZE, 0, 1, [0.0] * 48))[0])
        k = ports["wheelset_kinematics"]
        xs = [k[13 * i] for i in range(4)]
        self.assertEqual(xs, [-20.0 + x for x in (10.78, 8.22, -8.22, -10.78)])
        self.assertAlmostEqual(sum(k[13 * i + 2] for i in range(4)) / 4, H, delta=1e-15)
        for i in range(4):
            q = k[13 * i + 3:13 * i + 7]
            self.assertAlmostEqual(sum(x * x for x in q), 1.0, delta=1e-15)
            self.assertEqual(k[13 * i + 7:13 * i + 10], [V, 0.0, 0.0])
            self.assertAlmostEqual(k[13 * i + 11], V / 0.46, delta=1e-12)

    # Reference: statics by hand — the symmetric vehicle's eight wheels carry
    # m g / 8 each (Manchester: 44 482 kg); under those loads the vehicle stays
    # in equilibrium. Tolerances: the static solve stops at a residual of
    # 1e-9 of the weight, an acceleration of at most 1e-8 m/s^2, which moves a
    # body by 2e-10 m in 0.2 s: wheelset heights within 1e-9 m after 200 steps,
    # car-body acceleration below 1e-7 m/s^2.
    def test_static_loads_hold_the_vehicle_at_rest(self):
        h, _ = self.configured()
        loads = self.static_loads(h)
        mg8 = (32000 + 2 * 2615 + 4 * 1813) * 9.81 / 8
        for w in range(8):
            self.assertAlmostEqual(loads[6 * w + 2], mg8, delta=1e-6 * mg8)
        decode_reply(h.handle(exchange(wire.INITIALIZE, 0, 1, loads))[0])
        for step in range(1, 201):
            kind, ports, mon = decode_reply(h.handle(exchange(wire.ADVANCE, step, 1, loads))[0])
            self.assertEqual(kind, "outputs")
        k = ports["wheelset_kinematics"]
        for i in range(4):
            self.assertAlmostEqual(k[13 * i + 2], H, delta=1e-9)
            self.assertAlmostEqual(k[13 * i], -20.0 + (10.78, 8.22, -8.22, -10.78)[i] + 200 * DT * V,
                                   delta=1e-9)
        self.assertLess(abs(mon[1]), 1e-7)

    # Reference: rigid-body gyroscopics of an axisymmetric rotor (Euler's
    # equations, H = I (phi' e_x + psi' e_z) + Iy Omega a). A free wheelset
    # (no suspension; wheel loads = its weight) spinning at Omega = V/r0 under
    # a constant yaw moment m0 from t0: I psi'' + Iy Omega phi' = m0,
    # I phi'' - Iy Omega psi' = 0, so with nu = Iy Omega / I
    # phi' = m0 / (I nu) (1 - cos nu t), psi' = m0 / (I nu) sin nu t.
    # Rates read from the port as the contact node reads them (Omega = w_y/a_y,
    # phi' = w_x - Omega a_x, psi' = w_z - Omega a_z). Tolerance: 1e-4 of
    # m0 / (I nu) over 0.5 s (HHT-alpha at nu dt = 0.006: phase and amplitude
    # errors of order 1e-5).
    def test_spinning_wheelset_precesses_as_a_gyroscope(self):
        one = ('[vehicle]\nname = "one"\n[[body]]\nname = "ws"\nkind = "wheelset"\n'
               'mass_kg = 1813.0\ncg_m = [0.0, 0.0, 0.46]\ninertia_kg_m2 = [1120.0, 112.0, 1120.0]\n'
               'wheel_radius_m = 0.46\ncontact_half_distance_m = 0.75\n')
        h, reply = self.configured(parameters(one, wheelsets=1))
        self.assertEqual(reply[0], "configured", reply)
        m0, inertia, iy = 1000.0, 1120.0, 112.0
        nu = iy * V / 0.46 / inertia
        loads = self.static_loads(h)
        loads[5] += m0 / 2
        loads[11] += m0 / 2
        h.handle(exchange(wire.INITIALIZE, 0, 1, loads))
        scale = m0 / (inertia * nu)
        worst = 0.0
        for step in range(1, 501):
            _, ports, _ = decode_reply(h.handle(exchange(wire.ADVANCE, step, 1, loads))[0])
            k = ports["wheelset_kinematics"]
            qw, qx, qy, qz = k[3:7]
            a = (2 * (qx * qy - qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz + qw * qx))
            spin = k[11] / a[1]
            roll_rate, yaw_rate = k[10] - spin * a[0], k[12] - spin * a[2]
            t = step * DT
            worst = max(worst, abs(roll_rate - scale * (1 - math.cos(nu * t))),
                        abs(yaw_rate - scale * math.sin(nu * t)))
        self.assertLess(worst, 1e-4 * scale)

    # Reference: WIRE.md §6 — an Advance is a pure function of the committed
    # state: repeated with other inputs and then the first ones again, it
    # answers byte-identically; the next step commits the converged trial.
    def test_rollback_is_exact(self):
        h, _ = self.configured()
        loads = self.static_loads(h)
        other = [x * 1.01 + 10.0 for x in loads]
        h.handle(exchange(wire.INITIALIZE, 0, 1, loads))
        first = h.handle(exchange(wire.ADVANCE, 1, 1, loads))[0]
        second = h.handle(exchange(wire.ADVANCE, 1, 2, other))[0]
        again = h.handle(exchange(wire.ADVANCE, 1, 3, loads))[0]
        self.assertNotEqual(first, second)
        self.assertEqual(first, again)
        self.assertEqual(decode_reply(h.handle(exchange(wire.ADVANCE, 2, 1, loads))[0])[0],
                         "outputs")
        self.assertEqual(decode_reply(h.handle(request(2, 0, DT, wire.COMMIT))[0])[0],
                         "committed")

    # Reference: WIRE.md §6, "Time windows" — an AdvanceWindow of steps 1-3
    # answers as steps 1, 2, 3 one by one with the same inputs, repeated it
    # rolls back to step 0, and the next window's first request commits it.
    def test_a_window_is_its_steps_one_by_one(self):
        h, _ = self.configured()
        loads = self.static_loads(h)
        other = [x * 1.01 + 10.0 for x in loads]
        h.handle(exchange(wire.INITIALIZE, 0, 1, loads))
        steps = [loads, other, loads]
        one_by_one = [h.handle(exchange(wire.ADVANCE, k + 1, 1, v))[0] for k, v in
                      enumerate(steps)]
        h2, _ = self.configured()
        h2.handle(exchange(wire.INITIALIZE, 0, 1, loads))
        body = wire.varint(3) + b"".join(wire.varint(1) + wire.port("wheel_loads", v)
                                         for v in steps)
        window = request(1, 1, 0.0, wire.ADVANCE_WINDOW, body)
        for _ in range(2):  # the second time: a rollback to step 0
            r = wire.Reader(h2.handle(window)[0])
            self.assertEqual((r.varint(), r.varint(), r.varint()),
                             (wire.SCHEMA_VERSION, wire.R_WINDOW_OUTPUTS, 3))
            for want in one_by_one:
                self.assertEqual(wire.varint(wire.SCHEMA_VERSION) + wire.varint(wire.R_OUTPUTS)
                                 + r.buf[r.i:r.i + len(want) - 2], want)
                r.i += len(want) - 2
            self.assertEqual(r.i, len(r.buf))
        nxt = h2.handle(exchange(wire.ADVANCE, 4, 1, loads))[0]
        self.assertEqual(decode_reply(nxt)[0], "outputs")
        self.assertEqual(decode_reply(h2.handle(exchange(wire.ADVANCE, 2, 1, loads))[0])[0],
                         "failed")

    # Reference: WIRE.md §6 and §7b — out-of-sequence requests and bad ports
    # are answered with Failed naming the port (and the value's index), and
    # leave the committed state untouched.
    def test_bad_requests_are_refused_and_change_nothing(self):
        h = Host("r", "vehicle")
        self.failed(h, exchange(wire.ADVANCE, 1, 1, [0.0] * 48), "handshake first")
        h, _ = self.configured()
        self.failed(h, configure(parameters()), "configured twice")
        loads = self.static_loads(h)
        h.handle(exchange(wire.INITIALIZE, 0, 1, loads))
        good = h.handle(exchange(wire.ADVANCE, 1, 1, loads))[0]
        nan = list(loads)
        nan[7] = math.nan
        self.failed(h, exchange(wire.ADVANCE, 1, 2, loads[:-1]), "`wheel_loads`", "48")
        self.failed(h, exchange(wire.ADVANCE, 1, 2, nan), "`wheel_loads`", "value 7")
        self.failed(h, exchange(wire.ADVANCE, 1, 2, loads, name=None), "`wheel_loads`",
                    "missing")
        self.failed(h, exchange(wire.ADVANCE, 3, 1, loads), "out of sequence")
        self.failed(h, request(5, 0, 0.0, wire.COMMIT), "commit of step 5")
        self.failed(h, request(1, 1, 0.5, wire.ADVANCE, wire.varint(1) +
                               wire.port("wheel_loads", loads)), "committed time")
        self.failed(h, b"\x04\x00", "truncated")
        # WIRE.md §6: this node keeps no checkpoints, and says so.
        self.failed(h, request(1, 0, DT, wire.CHECKPOINT), "does not support checkpoints")
        self.failed(h, request(1, 0, DT, wire.RESTORE, wire.string("vehicle") + wire.varint(1)
                               + b"\x00"), "does not support checkpoints")
        self.assertEqual(h.handle(exchange(wire.ADVANCE, 1, 2, loads))[0], good)

    # Reference: WIRE.md §7c — parameters the node cannot honour are refused,
    # naming the key.
    def test_parameters_it_cannot_honour_are_refused_by_key(self):
        cases = [
            (parameters(extra='longitudinal = "speed_controller"'), ["`longitudinal`"]),
            (parameters(extra="speed_controller = { time_constant_s = 0.5 }"),
             ["`speed_controller`"]),
            (parameters(extra="unknown_key = 1"), ["`unknown_key`"]),
            (parameters(wheelsets=5), ["`wheelsets`", "5 wheelsets given", "4"]),
            (parameters(extra="speed_m_s = -3.0").replace(f"speed_m_s = {V!r}\n", ""),
             ["`speed_m_s`"]),
            (parameters(MANCHESTER + '\n[[rotational_spring]]\nname = "r"\nbody_a = "bogie1"\n'
                        'body_b = "carbody"\nstiffness_n_m_per_rad = [1.0, 0.0, 0.0]\n'),
             ["`rotational_spring`", "not supported"]),
            (parameters(MANCHESTER.replace("mass_kg = 32000.0", "mass_kg = -1.0")),
             ["`carbody`", "`mass_kg`"]),
            (parameters(MANCHESTER.replace('body_a = "bogie2"\nbody_b = "ws4"',
                                           'body_a = "ws4"\nbody_b = "bogie2"', 1)),
             ["`body_a`", "wheelset"]),
            (parameters(MANCHESTER.replace("point_m = [-10.78, 1.0, 0.46]",
                                           "point_m = [-10.78, 1.0, 0.5]")),
             ["`primary-ws4-L`", "axle"]),
        ]
        for text, needles in cases:
            with self.subTest(needles=needles):
                h = Host("r", "vehicle")
                h.handle(handshake())
                msg = self.failed(h, configure(text), *needles)
                self.assertIn("parameters of node `vehicle`", msg)
        h = Host("r", "vehicle")
        h.handle(handshake())
        self.failed(h, configure(parameters(), alpha=-0.5), "alpha")


# The run secret of WIRE.md §3a's byte example: the 32 bytes 0x01 ... 0x20.
SECRET = bytes(range(1, 33))
INSTANCE = bytes(range(0xA0, 0xB0))


class Trailers(unittest.TestCase):
    """Reference: schemas/src/auth.rs (its module docs and tests) and WIRE.md §3a."""

    # Reference: the byte example of WIRE.md §3a / auth.rs `the_trailer_of_wire_md`
    # (the handshake request of §8 for node "n" of run "r", sequence 1, unbound).
    def test_the_trailer_of_wire_md(self):
        body = bytes([4, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, ord("r"), 1, ord("n")])
        payload, tag = wire.seal_request(SECRET, "r", "n", 1, wire.UNBOUND, body)
        self.assertEqual(payload[:len(body)], body)
        self.assertEqual(payload[len(body):len(body) + 8], bytes([1, 0, 0, 0, 0, 0, 0, 0]))
        self.assertEqual(payload[len(body) + 8:len(body) + 24], bytes(16))
        self.assertEqual(payload[len(body) + 24:], tag)
        self.assertEqual(tag.hex(),
                         "6e46eaa49fe8d9306a42eb62d05350953310823aa5f2353effbb10f9b07cd2c8")
        self.assertEqual(len(payload), len(body) + wire.REQUEST_TRAILER_LEN)
        req = wire.decode_request(wire.open_request(SECRET, "r", "n", payload).body)
        self.assertEqual((req.command, req.run_id, req.node_id), (wire.HANDSHAKE, "r", "n"))

    # Reference: auth.rs `a_sealed_request_opens_only_with_its_secret_run_and_node`.
    def test_a_request_opens_only_with_its_secret_run_and_node(self):
        payload, tag = wire.seal_request(SECRET, "r", "n", 7, INSTANCE, b"body")
        o = wire.open_request(SECRET, "r", "n", payload)
        self.assertEqual((o.body, o.sequence, o.instance, o.tag), (b"body", 7, INSTANCE, tag))
        self.assertIsNone(wire.open_request(bytes(32), "r", "n", payload))
        self.assertIsNone(wire.open_request(SECRET, "r2", "n", payload))
        self.assertIsNone(wire.open_request(SECRET, "r", "m", payload))
        # The separators: run "r" node "nx" is not run "rn" node "x".
        self.assertIsNone(wire.open_request(
            SECRET, "rn", "x", wire.seal_request(SECRET, "r", "nx", 7, INSTANCE, b"")[0]))
        for i in range(len(payload)):  # any byte flipped: body, sequence, instance or tag
            bad = bytearray(payload)
            bad[i] ^= 1
            self.assertIsNone(wire.open_request(SECRET, "r", "n", bytes(bad)), i)
        self.assertIsNone(wire.open_request(SECRET, "r", "n", payload[:10]), "too short")
        self.assertIsNone(wire.open_request(SECRET, "r", "n", b""))

    # Reference: auth.rs `a_reply_opens_only_for_the_request_it_answers`, and
    # the reply tag of its module docs recomputed here from its definition.
    def test_a_reply_covers_its_request_and_names_the_instance(self):
        _, tag = wire.seal_request(SECRET, "r", "n", 1, wire.UNBOUND, b"q")
        _, other = wire.seal_request(SECRET, "r", "n", 2, wire.UNBOUND, b"q")
        rep = wire.seal_reply(SECRET, tag, INSTANCE, b"answer")
        import hashlib
        import hmac
        want = hmac.new(SECRET, b"railbridge-reply\0" + tag + INSTANCE + b"answer",
                        hashlib.sha256).digest()
        self.assertEqual(rep, b"answer" + INSTANCE + want)
        self.assertEqual(wire.open_reply(SECRET, tag, rep), (b"answer", INSTANCE))
        self.assertIsNone(wire.open_reply(SECRET, other, rep))
        self.assertIsNone(wire.open_reply(bytes(32), tag, rep))

    # Reference: auth.rs `secrets_read_back_from_hex_and_bad_hex_is_named`.
    def test_secrets_read_from_hex_and_bad_hex_is_named(self):
        self.assertEqual(wire.parse_secret(SECRET.hex()), SECRET)
        self.assertEqual(wire.parse_secret(" " + SECRET.hex().upper() + "\n"), SECRET)
        with self.assertRaisesRegex(wire.SecretError, "64 hexadecimal digits, got 3"):
            wire.parse_secret("abc")
        for bad in ("g" * 64, SECRET.hex()[:-1], SECRET.hex() + "0", "01 " * 32, ""):
            with self.subTest(bad=bad), self.assertRaises(wire.SecretError):
                wire.parse_secret(bad)

    def test_instances_are_fresh_and_never_unbound(self):
        seen = {wire.fresh_instance() for _ in range(100)}
        self.assertEqual(len(seen), 100)
        self.assertTrue(all(len(i) == 16 and i != wire.UNBOUND for i in seen))
        with self.assertRaises(ValueError):
            wire.Guard("r", "n", SECRET, wire.UNBOUND)

    # Reference: keys::node_alive — the instance as 32 lower-case hex digits.
    def test_the_liveliness_key_names_the_instance(self):
        self.assertEqual(vehicle_node.alive_key("r", "vehicle", INSTANCE),
                         "railbridge/r/alive/node/vehicle/a0a1a2a3a4a5a6a7a8a9aaabacadaeaf")
        key = vehicle_node.alive_key("r", "vehicle", GuardedHost("r", "vehicle", SECRET).instance)
        self.assertRegex(key, r"^railbridge/r/alive/node/vehicle/[0-9a-f]{32}$")
        self.assertNotEqual(key.rsplit("/", 1)[1], "0" * 32)
        self.assertEqual(vehicle_node.rpc_key("r", "vehicle"), "railbridge/r/node/vehicle/rpc")


class Authenticated(unittest.TestCase):
    """Reference: `Guard::judge` and `answer` of schemas/src/link.rs: only requests
    sealed with the run secret for this node and run, with a new sequence and for
    this instance (or for any, before the node is bound), are answered; anything
    else gets no reply at all; a request for another instance means that another
    process serves this node id: the node is refused."""

    def setUp(self):
        self.node = GuardedHost("r", "vehicle", SECRET, INSTANCE)
        self.sequence = 0

    def seal(self, body, instance=None, sequence=None, secret=SECRET, run="r", node="vehicle"):
        if sequence is None:
            self.sequence += 1
            sequence = self.sequence
        return wire.seal_request(secret, run, node, sequence,
                                 INSTANCE if instance is None else instance, body)

    def served(self, payload, tag):
        reply, what = self.node.answer(payload)
        self.assertIsNotNone(reply, what)
        body, instance = wire.open_reply(SECRET, tag, reply)
        self.assertEqual(instance, INSTANCE, "the reply names our instance")
        return decode_reply(body)[0], what

    def test_the_handshake_unbound_then_requests_for_our_instance(self):
        self.assertEqual(self.served(*self.seal(handshake(), wire.UNBOUND)),
                         ("handshake", GuardedHost.SERVED))
        self.assertEqual(self.served(*self.seal(configure(parameters())))[0], "configured")
        self.assertEqual(self.served(*self.seal(request(0, 0, 0.0, wire.SHUTDOWN))),
                         ("shutting down", GuardedHost.SHUT_DOWN))

    def test_a_reply_does_not_open_for_another_request(self):
        payload, _ = self.seal(handshake(), wire.UNBOUND)
        _, other = self.seal(handshake(), wire.UNBOUND)
        reply, _ = self.node.answer(payload)
        self.assertIsNone(wire.open_reply(SECRET, other, reply))

    def test_forged_short_and_foreign_requests_get_no_reply(self):
        body = handshake()
        payload, _ = self.seal(body, wire.UNBOUND)
        forged = bytearray(payload)
        forged[-1] ^= 0x80
        cases = {
            "forged tag": bytes(forged),
            "tampered body": bytes([payload[0]]) + b"\x01" + payload[2:],
            "no trailer": body,
            "short": payload[-wire.REQUEST_TRAILER_LEN + 1:],
            "empty": b"",
            "another secret": self.seal(body, wire.UNBOUND, secret=bytes(32))[0],
            "another run": self.seal(body, wire.UNBOUND, run="r2")[0],
            "another node": self.seal(body, wire.UNBOUND, node="bridge")[0],
        }
        for what, p in cases.items():
            with self.subTest(what):
                self.assertEqual(self.node.answer(p), (None, GuardedHost.IGNORED))
        # Nothing of it reached the host, nor moved the sequence: the real one is served.
        self.assertEqual(self.node.host.phase, "new")
        self.assertEqual(self.served(payload, self.seal(body, wire.UNBOUND, sequence=1)[1])[0],
                         "handshake")

    def test_a_replay_gets_no_reply(self):
        first, tag = self.seal(handshake(), wire.UNBOUND)
        self.assertEqual(self.served(first, tag)[0], "handshake")
        self.assertEqual(self.node.answer(first), (None, GuardedHost.IGNORED), "the same request")
        later, tag = self.seal(configure(parameters()))
        self.assertEqual(self.served(later, tag)[0], "configured")
        older, _ = self.seal(request(0, 0, 0.0, wire.SHUTDOWN), sequence=1)
        self.assertEqual(self.node.answer(older), (None, GuardedHost.IGNORED), "an older sequence")
        same, _ = self.seal(request(0, 0, 0.0, wire.SHUTDOWN), sequence=self.sequence)
        self.assertEqual(self.node.answer(same), (None, GuardedHost.IGNORED), "the same sequence")
        self.assertEqual(self.node.host.phase, "configured", "no replay reached the host")

    def test_a_request_for_another_instance_refuses_the_node(self):
        self.assertEqual(self.served(*self.seal(handshake(), wire.UNBOUND))[0], "handshake")
        other = bytes(range(16))
        payload, _ = self.seal(configure(parameters()), other)
        self.assertEqual(self.node.answer(payload), (None, GuardedHost.REFUSED))
        self.assertTrue(self.node.refused)
        self.assertEqual(self.node.host.phase, "introduced")
        # From then on the node serves nothing, not even requests for its own instance.
        self.assertEqual(self.node.answer(self.seal(configure(parameters()))[0]),
                         (None, GuardedHost.REFUSED))
        self.assertEqual(self.node.guard.refused_message(),
                         "refused: another node serves as `vehicle` in run r "
                         "(a second node with an existing id)")

    def test_a_forged_request_for_another_instance_refuses_nothing(self):
        payload, _ = self.seal(handshake(), bytes(range(16)), secret=bytes(32))
        self.assertEqual(self.node.answer(payload), (None, GuardedHost.IGNORED))
        self.assertFalse(self.node.refused)

    def test_an_undecodable_body_is_answered_with_failed(self):
        reply = self.served(*self.seal(b"\x04\x00", wire.UNBOUND))
        self.assertEqual(reply, ("failed", GuardedHost.SERVED))


class CommandLine(unittest.TestCase):
    """Reference: `NodeArgs` of schemas/src/link.rs: `--run-secret HEX`, else the
    environment variable RAILBRIDGE_RUN_SECRET; `--tls-*` all three or none;
    bad arguments exit 2."""

    BASE = ["--run-id", "r", "--node-id", "vehicle", "--connect", "tcp/127.0.0.1:7447"]

    def parsed(self, argv, env=None):
        """The arguments `serve` gets, or the exit code and stderr."""
        got = []
        environ = {k: v for k, v in os.environ.items() if k != wire.SECRET_ENV}
        environ.update(env or {})
        err = io.StringIO()
        with mock.patch.dict(os.environ, environ, clear=True), \
                mock.patch.object(vehicle_node, "serve", lambda a: got.append(a) or 0), \
                contextlib.redirect_stderr(err):
            try:
                vehicle_node.main(self.BASE + argv)
            except SystemExit as e:
                return e.code, err.getvalue()
        return got[0]

    def test_the_secret_from_the_flag_or_the_environment(self):
        self.assertEqual(self.parsed(["--run-secret", SECRET.hex()]).run_secret, SECRET)
        self.assertEqual(self.parsed([], {wire.SECRET_ENV: SECRET.hex()}).run_secret, SECRET)
        flag = self.parsed(["--run-secret", SECRET.hex()], {wire.SECRET_ENV: "00" * 32})
        self.assertEqual(flag.run_secret, SECRET, "the flag first")

    def test_a_missing_or_bad_secret_exits_2_naming_it(self):
        code, err = self.parsed([])
        self.assertEqual(code, 2)
        self.assertIn("--run-secret", err)
        self.assertIn(wire.SECRET_ENV, err)
        code, err = self.parsed([], {wire.SECRET_ENV: "  "})
        self.assertEqual(code, 2)
        self.assertIn("missing", err)
        code, err = self.parsed(["--run-secret", "abc"])
        self.assertEqual(code, 2)
        self.assertIn("64 hexadecimal digits", err)
        code, err = self.parsed([], {wire.SECRET_ENV: "x" * 64})
        self.assertEqual(code, 2)
        self.assertIn(wire.SECRET_ENV, err)
        self.assertNotIn("x" * 64, err, "the secret is not echoed")

    def test_tls_takes_all_three_files_or_none(self):
        a = self.parsed(["--run-secret", SECRET.hex()])
        self.assertEqual((a.tls_ca, a.tls_cert, a.tls_key), (None, None, None))
        tls = ["--tls-ca", "ca.pem", "--tls-cert", "node.pem", "--tls-key", "node.key"]
        a = self.parsed(["--run-secret", SECRET.hex()] + tls)
        self.assertEqual((a.tls_ca, a.tls_cert, a.tls_key), ("ca.pem", "node.pem", "node.key"))
        code, err = self.parsed(["--run-secret", SECRET.hex()] + tls[:4])
        self.assertEqual(code, 2)
        self.assertIn("all three", err)

    # Reference: `open_session` of schemas/src/link.rs (transport.link.tls).
    def test_the_zenoh_configuration(self):
        try:
            import zenoh
        except ImportError:
            self.skipTest("eclipse-zenoh is not installed")
        import json
        plain = zenoh.Config.from_json5(vehicle_node.zenoh_config_json5(["tcp/127.0.0.1:7447"]))
        self.assertEqual(json.loads(plain.get_json("mode")), "client")
        self.assertEqual(json.loads(plain.get_json("connect/endpoints")),
                         ["tcp/127.0.0.1:7447"])
        self.assertFalse(json.loads(plain.get_json("scouting/multicast/enabled")))
        self.assertFalse(json.loads(plain.get_json("scouting/gossip/enabled")))
        conf = zenoh.Config.from_json5(vehicle_node.zenoh_config_json5(
            ["tls/192.0.2.10:7447"], ("/ca dir/ca.pem", 'c"ert.pem', "key.pem")))
        tls = json.loads(conf.get_json("transport/link/tls"))
        self.assertEqual(
            {k: tls[k] for k in ("root_ca_certificate", "connect_certificate",
                                 "connect_private_key", "listen_certificate",
                                 "listen_private_key", "enable_mtls")},
            {"root_ca_certificate": "/ca dir/ca.pem", "connect_certificate": 'c"ert.pem',
             "connect_private_key": "key.pem", "listen_certificate": 'c"ert.pem',
             "listen_private_key": "key.pem", "enable_mtls": True})


if __name__ == "__main__":
    unittest.main()
