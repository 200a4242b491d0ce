//! The contact node through the protocol (schemas' `NodeHarness` over a
//! `Host`): ports, monitors, parameters, commit and rollback, replay.

use railbridge_contact::config::{ProfileFormat, TableSettings};
use railbridge_contact::fastsim::TractionBound;
use railbridge_contact::node::{ContactNodeConfig, ContactParticipant, port_records};
use railbridge_contact::wheel::{ContactModel, TrackSectionState, WheelsetState};
use railbridge_schemas::harness::{NodeHarness, Tolerance};
use railbridge_schemas::host::Host;
use railbridge_schemas::node_to_orchestrator::Outputs;
use railbridge_schemas::params;
use railbridge_schemas::participant::Participant;
use railbridge_schemas::ports::{self, Port};
use railbridge_schemas::railway::{
    self, LoadJacobian, RailLoad, TrackKinematics, WheelLoad, WheelsetKinematics,
};

mod common;
use common::{Pose, ports};

const DT: f64 = 1e-3;
const ALPHA: f64 = -0.05;

type Harness = NodeHarness<Host<ContactParticipant>>;

/// S1002 on UIC60 with a short table (±6 mm by 0.2 mm) to keep the tests fast.
fn config(wheelsets: usize, jacobian: bool) -> ContactNodeConfig {
    common::node_config(wheelsets, jacobian, common::table_settings(-6.0, 6.0, 0.2))
}

/// A node configured with `cfg`, initialized with `init` and committed.
fn started(cfg: &ContactNodeConfig, init: &[Port]) -> Harness {
    let mut h = Harness::host("contact");
    h.configure_with(DT, ALPHA, cfg).unwrap();
    h.initialize(init).unwrap();
    h.commit(0).unwrap();
    h
}

fn model(h: &Harness) -> &ContactModel {
    h.participant().unwrap().model()
}

fn port<'a>(o: &'a Outputs, name: &str) -> &'a [f64] {
    &ports::find(&o.outputs, name).unwrap().values
}

fn wheelset(position_m: [f64; 3], velocity_m_s: [f64; 3]) -> Pose {
    Pose {
        position_m,
        velocity_m_s,
        ..Pose::default()
    }
}

/// Two wheelsets in general positions (rolled, yawed, moving) over a moving
/// deck section, at axle height `h` − 2 mm + `dz` over a track 2 mm down.
fn general_inputs(h: f64, dz: f64) -> (Vec<WheelsetKinematics>, Vec<TrackKinematics>) {
    let ws = vec![
        Pose {
            position_m: [12.0, 1.3e-3, h - 2e-3 + dz],
            roll_rad: 1e-4,
            yaw_rad: 2e-3,
            velocity_m_s: [55.0, 0.02, -0.01],
            roll_rate_rad_s: 0.03,
            yaw_rate_rad_s: -0.02,
        }
        .kinematics(),
        Pose {
            position_m: [9.5, -0.4e-3, h - 2e-3 + dz],
            roll_rad: -2e-4,
            yaw_rad: -1e-3,
            velocity_m_s: [55.0, -0.01, 0.0],
            roll_rate_rad_s: 0.0,
            yaw_rate_rad_s: 0.01,
        }
        .kinematics(),
    ];
    let tr = vec![
        TrackKinematics {
            displacement_m: [1e-5, 0.1e-3, -2e-3],
            rotation_rad: [5e-5, 1e-4, 0.0],
            velocity_m_s: [0.0, 0.001, -0.02],
            angular_velocity_rad_s: [0.002, 0.0, 0.0],
        },
        TrackKinematics {
            displacement_m: [0.0, 0.0, -2e-3],
            ..TrackKinematics::default()
        },
    ];
    (ws, tr)
}

/// The inputs of [`general_inputs`] at the static height of 80 kN.
fn general_ports(cfg: &ContactNodeConfig, dz: f64) -> Vec<Port> {
    let h = cfg.static_axle_height_m(80e3).unwrap();
    let (ws, tr) = general_inputs(h, dz);
    ports(&ws, &tr)
}

// Reference: the monitor names of the railway nodes (schemas'
// railway::monitor, the columns of timeseries.csv), exactly.
#[test]
fn interface_declares_the_ports_and_the_monitor_names() {
    let mut h = Harness::host("contact");
    let i = h.configure_with(DT, ALPHA, &config(2, true)).unwrap();
    assert_eq!(
        i.monitors,
        [
            "ws1_left_q_n",
            "ws1_left_y_n",
            "ws1_right_q_n",
            "ws1_right_y_n",
            "ws2_left_q_n",
            "ws2_left_y_n",
            "ws2_right_q_n",
            "ws2_right_y_n",
            "max_y_over_q",
            "flange_contact_wheels",
            "two_point_wheels",
        ]
    );
    let names = |p: &[railbridge_schemas::ports::PortSpec]| {
        p.iter()
            .map(|s| (s.name.clone(), s.len))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        names(&i.inputs),
        [
            ("wheelset_kinematics".to_string(), 26),
            ("track_kinematics".to_string(), 24)
        ]
    );
    assert_eq!(
        names(&i.outputs),
        [
            ("wheel_loads".to_string(), 24),
            ("rail_loads".to_string(), 36),
            ("wheel_load_jacobian".to_string(), 72)
        ]
    );
}

// Reference: the library called directly with the mapped states
// (WheelsetState::from_world, ContactModel::evaluate_with_jacobian); bit for
// bit.
#[test]
fn adapter_outputs_equal_the_library_bit_for_bit() {
    let cfg = config(2, false);
    let inputs = general_ports(&cfg, 0.0);
    let ws: Vec<WheelsetKinematics> =
        railway::read(&inputs, railway::WHEELSET_KINEMATICS, 2).unwrap();
    let tr: Vec<TrackKinematics> = railway::read(&inputs, railway::TRACK_KINEMATICS, 2).unwrap();
    for jacobian in [false, true] {
        let mut h = started(&config(2, jacobian), &inputs);
        let o = h.advance(1, &inputs).unwrap();
        let (mut wheel, mut rail, mut jac, mut mon) = (vec![], vec![], vec![], vec![]);
        for (w, t) in ws.iter().zip(&tr) {
            let (loads, j) = model(&h)
                .evaluate_with_jacobian(
                    &WheelsetState::from_world(w).unwrap(),
                    &TrackSectionState::from_world(t),
                )
                .unwrap();
            for (l, j) in loads.iter().zip(j) {
                let (wl, rl) = port_records(l, w.position_m[0]);
                wheel.push(wl);
                rail.push(rl);
                jac.push(LoadJacobian { rows: j });
                mon.extend([l.force_on_wheel_n[2], l.force_on_wheel_n[1]]);
            }
        }
        assert_eq!(port(&o, railway::WHEEL_LOADS), railway::pack(&wheel));
        assert_eq!(port(&o, railway::RAIL_LOADS), railway::pack(&rail));
        assert_eq!(&o.monitors[..8], &mon[..]);
        if jacobian {
            assert_eq!(port(&o, railway::WHEEL_LOAD_JACOBIAN), railway::pack(&jac));
        } else {
            assert!(ports::find(&o.outputs, railway::WHEEL_LOAD_JACOBIAN).is_none());
        }
    }
}

// Reference: the commit/rollback contract (WIRE.md §6): a repeated advance
// equals a fresh one, an implicit commit equals an explicit one; bit for bit.
#[test]
fn rollback_and_implicit_commit() {
    let cfg = config(2, false);
    let a = general_ports(&cfg, 0.0);
    let b = general_ports(&cfg, -10e-6);
    let mut h1 = started(&cfg, &a);
    let mut h2 = started(&cfg, &a);
    let oa = h1.advance(1, &a).unwrap();
    let ob1 = h1.advance(1, &b).unwrap();
    let ob2 = h2.advance(1, &b).unwrap();
    assert_eq!(ob1, ob2);
    assert_ne!(oa, ob1, "the inputs matter");
    // Step 2: implicit commit (h1) vs explicit commit (h2).
    h2.commit(1).unwrap();
    let o1 = h1.advance(2, &a).unwrap();
    let o2 = h2.advance(2, &a).unwrap();
    assert_eq!(o1, o2);
    assert_eq!(o1, oa, "stateless: the same inputs give the same loads");
    // The host's sequence checks hold.
    let e = h1.advance(4, &a).unwrap_err();
    assert!(e.message.contains("out of sequence"), "{}", e.message);
    assert!(h2.commit(1).is_err());
}

// Reference: determinism. A recorded exchange (configure, initialize,
// iterations, commits, a failure) replays bit for bit on a fresh node.
#[test]
fn a_recorded_run_replays_exactly() {
    let cfg = config(2, true);
    let a = general_ports(&cfg, 0.0);
    let b = general_ports(&cfg, 5e-6);
    let mut h = Harness::host("contact");
    h.record();
    h.configure_with(DT, ALPHA, &cfg).unwrap();
    h.initialize(&a).unwrap();
    h.initialize(&b).unwrap();
    h.commit(0).unwrap();
    h.advance(1, &a).unwrap();
    h.advance(1, &b).unwrap();
    assert!(h.advance(2, &a[..1]).is_err(), "a missing port fails");
    h.advance(2, &a).unwrap();
    h.commit(2).unwrap();
    h.shutdown().unwrap();
    let recording = h.take_recording();
    assert_eq!(recording.exchanges.len(), 11);
    let mut fresh = Harness::host("contact");
    assert_eq!(fresh.replay(&recording, Tolerance::EXACT), Ok(11));
}

// Reference: static equilibrium and Newton's third law. At h*(Q) at rest
// each wheel carries Q exactly (tested to 1e-9 in tests/wheel.rs); rolling
// at V with Ω = V/r₀ adds the lateral force of the spin creepage
// φ = −σ sin γ / r, whose vertical component σ T_y sin γ is 4.9e-4 Q for
// this pair (γ = 0.024 rad; |T_y| < μN bounds it by 7e-3 Q): tolerance
// 1e-3 Q. By the symmetry of the pair the lateral forces cancel (1e-6 Q),
// and rail_loads carry exactly minus the wheel forces.
#[test]
fn centred_wheelset_at_static_height_carries_q() {
    let q = 80e3;
    let cfg = config(1, false);
    let h = cfg.static_axle_height_m(q).unwrap();
    let inputs = ports(
        &[wheelset([7.0, 0.0, h], [30.0, 0.0, 0.0]).kinematics()],
        &[TrackKinematics::default()],
    );
    let o = started(&cfg, &inputs).advance(1, &inputs).unwrap();
    let wl: Vec<WheelLoad> =
        railway::unpack(railway::WHEEL_LOADS, port(&o, railway::WHEEL_LOADS), 2).unwrap();
    let rl: Vec<RailLoad> =
        railway::unpack(railway::RAIL_LOADS, port(&o, railway::RAIL_LOADS), 2).unwrap();
    for (w, r) in wl.iter().zip(&rl) {
        assert!((w.force_n[2] - q).abs() < 1e-3 * q, "{w:?}");
        for k in 0..3 {
            assert_eq!(r.force_n[k], -w.force_n[k]);
        }
        assert_eq!(r.point_m[0], 7.0);
        assert!(
            r.point_m[2].abs() < 1e-3,
            "contact near the rail top: {r:?}"
        );
    }
    assert!(
        (wl[0].force_n[1] + wl[1].force_n[1]).abs() < 1e-6 * q,
        "{wl:?}"
    );
    assert!(rl[0].point_m[1] > 0.7 && rl[1].point_m[1] < -0.7, "{rl:?}");
    // Monitors: Q, Y per wheel; max |Y|/Q; no flange contact; the table
    // flags the centred S1002/UIC60 position as two-point contact on both
    // wheels (secondary gap 8 µm < 0.1 mm: the tread contact jumps at ±0.25 mm).
    assert_eq!(o.monitors[0], wl[0].force_n[2]);
    assert_eq!(o.monitors[3], wl[1].force_n[1]);
    let yq = (wl[0].force_n[1] / wl[0].force_n[2])
        .abs()
        .max((wl[1].force_n[1] / wl[1].force_n[2]).abs());
    assert_eq!(o.monitors[4], yq);
    assert_eq!(&o.monitors[5..], &[0.0, 2.0]);
}

// Reference: the contact depends on the relative kinematics only (eq. (8)
// and the relative position of step 1 of crate::wheel): a track displaced by
// (0, d_y, d_z) under a wheelset displaced by the same amount gives the same
// loads as neither displaced, and contact points moved by (0, d_y, d_z).
// Tolerance 1e-8 relative (rounding of y + d − d on a penetration of
// ~0.1 mm) and 1e-12 m.
#[test]
fn a_common_displacement_of_wheelset_and_track_changes_nothing() {
    let cfg = config(1, false);
    let h = cfg.static_axle_height_m(70e3).unwrap();
    let (dy, dz) = (2e-3, -3e-3);
    let pose = |y: f64, z: f64| Pose {
        position_m: [0.0, y, z],
        yaw_rad: 1e-3,
        velocity_m_s: [40.0, 0.0, 0.0],
        ..Pose::default()
    };
    let p0 = ports(&[pose(1e-3, h).kinematics()], &[TrackKinematics::default()]);
    let p1 = ports(
        &[pose(1e-3 + dy, h + dz).kinematics()],
        &[TrackKinematics {
            displacement_m: [0.0, dy, dz],
            ..TrackKinematics::default()
        }],
    );
    let o0 = started(&cfg, &p0).advance(1, &p0).unwrap();
    let o1 = started(&cfg, &p1).advance(1, &p1).unwrap();
    let scale = 70e3;
    let (w0, w1) = (
        port(&o0, railway::WHEEL_LOADS),
        port(&o1, railway::WHEEL_LOADS),
    );
    for (a, b) in w0.iter().zip(w1) {
        assert!((a - b).abs() <= 1e-8 * scale, "{w0:?}\n{w1:?}");
    }
    let (r0, r1) = (
        port(&o0, railway::RAIL_LOADS),
        port(&o1, railway::RAIL_LOADS),
    );
    for wheel in 0..2 {
        let (a, b) = (&r0[9 * wheel..9 * wheel + 9], &r1[9 * wheel..9 * wheel + 9]);
        assert_eq!(a[0], b[0]);
        assert!((b[1] - a[1] - dy).abs() < 1e-12 && (b[2] - a[2] - dz).abs() < 1e-12);
        for k in 3..9 {
            assert!((a[k] - b[k]).abs() <= 1e-8 * scale, "{a:?}\n{b:?}");
        }
    }
}

/// The TOML example of the node's module docs, as written there.
fn documented_example() -> String {
    let source = include_str!("../src/node.rs");
    let mut lines = source
        .lines()
        .map(|l| {
            l.strip_prefix("//!")
                .map(|l| l.strip_prefix(' ').unwrap_or(l))
        })
        .take_while(Option::is_some)
        .flatten()
        .skip_while(|l| *l != "```toml")
        .skip(1);
    let block: Vec<&str> = lines.by_ref().take_while(|l| *l != "```").collect();
    assert!(!block.is_empty(), "the module docs have a TOML example");
    block.join("\n")
}

// Reference: the TOML text the orchestrator sends (params::to_toml_string)
// reads back to the same config; the documented example (module docs)
// parses, with the documented defaults.
#[test]
fn config_round_trips_through_toml() {
    let mut cfg = config(3, true);
    cfg.profiles.wheel.format = ProfileFormat::Csv;
    cfg.traction_bound = TractionBound::Parabolic;
    let text = params::to_toml_string(&cfg).unwrap();
    assert_eq!(
        params::from_toml_str::<ContactNodeConfig>(&text).unwrap(),
        cfg
    );
    let d: ContactNodeConfig = params::from_toml_str(&documented_example()).unwrap();
    assert_eq!(d.table, TableSettings::default());
    assert_eq!(d.wheelsets, 4);
    assert_eq!(d.profiles.rail.name, "MBench_UIC60_v3.prr");
}

fn configure_error(text: &str) -> String {
    Harness::host("contact")
        .configure(DT, ALPHA, text)
        .unwrap_err()
        .message
}

#[test]
fn bad_parameters_name_the_key() {
    let good = params::to_toml_string(&config(1, false)).unwrap();
    let e = configure_error(&format!("spam = 1\n{good}"));
    assert!(e.contains("spam") && e.contains("node `contact`"), "{e}");
    let e = configure_error(&good.replace("wheelsets = 1\n", ""));
    assert!(e.contains("wheelsets"), "{e}");
    let e = configure_error(&good.replace("wheelsets = 1", "wheelsets = \"two\""));
    assert!(e.contains("key `wheelsets`"), "{e}");
    let e = configure_error(&good.replace("wheelsets = 1", "wheelsets = 0"));
    assert!(e.contains("key `wheelsets`"), "{e}");
    let e = configure_error(&good.replace("friction = 0.3", "friction = -0.3"));
    assert!(e.contains("key `material.friction`"), "{e}");
    let e = configure_error(&good.replace("gauge_mm = 1435.0", "gauge_mm = 1200.0"));
    assert!(e.contains("profiles.gauge_mm"), "{e}");
    let e = configure_error(&good.replacen("format = \"simpack\"", "format = \"dxf\"", 1));
    assert!(
        e.contains("key `profiles.") && e.contains(".format`"),
        "{e}"
    );
    let mut cfg = config(1, false);
    cfg.profiles.rail.text = "not a profile".into();
    let e = configure_error(&params::to_toml_string(&cfg).unwrap());
    assert!(e.contains("MBench_UIC60_v3.prr"), "{e}");
}

// Reference: the cheap check (what `railbridge validate` runs) refuses what
// configure refuses, with the same message, for every key it checks; and
// takes no table (a table of 10⁵ rows, which configure would take seconds
// to build, is checked by its options alone).
#[test]
fn the_cheap_check_refuses_what_configure_refuses() {
    let good = config(1, false);
    assert_eq!(ContactParticipant::check(&good), Ok(()));
    let mut huge = good.clone();
    huge.table = common::table_settings(-50.0, 50.0, 0.001);
    assert_eq!(ContactParticipant::check(&huge), Ok(()));
    let mut bad = Vec::new();
    let mut c = good.clone();
    c.wheelsets = 0;
    bad.push(c);
    let mut c = good.clone();
    c.material.friction = -0.3;
    bad.push(c);
    let mut c = good.clone();
    c.material.poisson_ratio = 0.6;
    bad.push(c);
    let mut c = good.clone();
    c.grid.strips = 0;
    bad.push(c);
    let mut c = good.clone();
    c.contact_damping_n_s_per_m = f64::NAN;
    bad.push(c);
    let mut c = good.clone();
    c.table.jump_mm = -1.0;
    bad.push(c);
    let mut c = good.clone();
    c.table.lateral_shift_mm.step = 0.0;
    bad.push(c);
    let mut c = good.clone();
    c.profiles.gauge_mm = 1200.0;
    bad.push(c);
    let mut c = good.clone();
    c.profiles.wheel.text = "y_mm,z_mm\n0,0\n".into();
    bad.push(c);
    for c in bad {
        let checked = ContactParticipant::check(&c).unwrap_err().0;
        let configured = Harness::host("contact")
            .configure_with(DT, ALPHA, &c)
            .unwrap_err()
            .message;
        assert_eq!(
            configured,
            format!("parameters of node `contact`: {checked}"),
            "{c:?}"
        );
    }
}

#[test]
fn bad_ports_derailment_and_standstill_are_named() {
    let cfg = config(2, false);
    let h = cfg.static_axle_height_m(80e3).unwrap();
    let ok = wheelset([0.0, 0.0, h], [30.0, 0.0, 0.0]).kinematics();
    let tr = [TrackKinematics::default(); 2];
    let good = ports(&[ok, ok], &tr);
    let mut node = started(&cfg, &good);
    let mut fails = |inputs: &[Port]| node.advance(1, inputs).unwrap_err().message;
    // Wrong length.
    let mut short = good.clone();
    short[0].values.pop();
    let e = fails(&short);
    assert!(
        e.contains("wheelset_kinematics") && e.contains("expected 26"),
        "{e}"
    );
    // NaN.
    let mut nan = good.clone();
    nan[1].values[13] = f64::NAN;
    let e = fails(&nan);
    assert!(
        e.contains("track_kinematics") && e.contains("value 13"),
        "{e}"
    );
    // Missing port.
    let e = fails(&good[..1]);
    assert!(e.contains("missing input port `track_kinematics`"), "{e}");
    // Derailment of wheelset 2 (20 mm: outside the ±6 mm table).
    let off = wheelset([0.0, 0.020, h], [30.0, 0.0, 0.0]).kinematics();
    let e = fails(&ports(&[ok, off], &tr));
    assert!(
        e.contains("wheelset 2") && e.contains("20") && e.contains("derail"),
        "{e}"
    );
    // Both derailed: the first is named.
    let e = fails(&ports(&[off, off], &tr));
    assert!(e.contains("wheelset 1 (of 2)"), "{e}");
    // Standstill of wheelset 1.
    let stop = wheelset([0.0, 0.0, h], [0.0, 0.0, 0.0]).kinematics();
    let e = fails(&ports(&[stop, ok], &tr));
    assert!(
        e.contains("wheelset 1") && e.contains("v_x") && e.contains("= 0:"),
        "{e}"
    );
    // Not a unit quaternion.
    let mut bad_q = ok;
    bad_q.orientation = [2.0, 0.0, 0.0, 0.0];
    let e = fails(&ports(&[ok, bad_q], &tr));
    assert!(e.contains("wheelset 2") && e.contains("quaternion"), "{e}");
    // After all these failures the node still answers.
    node.advance(1, &good).unwrap();
}

// Reference: differences of the node's own `wheel_loads` and `rail_loads`
// through the protocol (a node without the derivative). The same forward
// differences (step 1e-7 × max(1, |value|)) give every entry of
// `load_jacobian` to 1e-9 of the largest entry of its column; central
// differences with twice the step, the derivative itself, to 1e-3 of it
// (off the geometry table's rows: the table is interpolated linearly between
// rows, so the derivative jumps at a row). The columns of the track values
// the contact neglects are zero.
// The port is evaluated at the first iteration of every
// `load_jacobian_every_steps`-th step only (zeros otherwise), and the loads
// do not depend on whether it is.
#[test]
fn the_load_jacobian_is_the_derivative_of_the_loads_and_comes_when_asked() {
    const ROWS: usize = railway::LOAD_JACOBIAN_ROWS;
    const COLUMNS: usize = railway::LOAD_JACOBIAN_COLUMNS;
    let plain = config(2, false);
    let mut cfg = plain.clone();
    cfg.load_jacobian = true;
    cfg.load_jacobian_every_steps = 2;
    let mut inputs = general_ports(&cfg, 0.0);
    // Off the table's rows (the test poses sit on some, where the derivative
    // jumps): 37 µm to the left.
    let poses = inputs
        .iter_mut()
        .find(|p| p.name == railway::WHEELSET_KINEMATICS)
        .unwrap();
    poses.values[1] += 37e-6;
    poses.values[13 + 1] += 37e-6;
    let mut h = started(&cfg, &inputs);
    let zeros = |o: &Outputs| port(o, railway::LOAD_JACOBIAN).iter().all(|v| *v == 0.0);
    let step1 = h.advance(1, &inputs).unwrap();
    assert!(zeros(&step1), "step 1 is no multiple of 2");
    let step2 = h.advance(2, &inputs).unwrap();
    assert_eq!(
        port(&step2, railway::LOAD_JACOBIAN).len(),
        2 * ROWS * COLUMNS
    );
    assert!(!zeros(&step2), "step 2, iteration 1: evaluated");
    let again = h.advance(2, &inputs).unwrap();
    assert!(zeros(&again), "step 2, iteration 2: not evaluated");
    for o in [&step1, &again] {
        assert_eq!(
            port(o, railway::WHEEL_LOADS),
            port(&step2, railway::WHEEL_LOADS)
        );
        assert_eq!(
            port(o, railway::RAIL_LOADS),
            port(&step2, railway::RAIL_LOADS)
        );
    }
    let jacobian = port(&step2, railway::LOAD_JACOBIAN).to_vec();
    let mut reference = started(&plain, &inputs);
    let mut loads = |values: &[Port]| {
        let o = reference.advance(1, values).unwrap();
        (
            port(&o, railway::WHEEL_LOADS).to_vec(),
            port(&o, railway::RAIL_LOADS).to_vec(),
        )
    };
    let neglected = [13, 17, 18, 19, 23, 24];
    for w in 0..2 {
        for c in 0..COLUMNS {
            let (name, index) = if c < 13 {
                (railway::WHEELSET_KINEMATICS, w * 13 + c)
            } else {
                (railway::TRACK_KINEMATICS, w * 12 + c - 13)
            };
            let moved = |delta: f64| {
                let mut v = inputs.clone();
                let p = v.iter_mut().find(|p| p.name == name).unwrap();
                p.values[index] += delta;
                v
            };
            let value = ports::find(&inputs, name).unwrap().values[index];
            let mut difference = |a: f64, b: f64| {
                let (wa, ra) = loads(&moved(a));
                let (wb, rb) = loads(&moved(b));
                wa[w * 12..(w + 1) * 12]
                    .iter()
                    .zip(&wb[w * 12..(w + 1) * 12])
                    .chain(
                        ra[w * 18..(w + 1) * 18]
                            .iter()
                            .zip(&rb[w * 18..(w + 1) * 18]),
                    )
                    .map(|(p, m)| (p - m) / (a - b))
                    .collect::<Vec<f64>>()
            };
            let h = 1e-7 * value.abs().max(1.0);
            let forward = difference(h, 0.0);
            let central = difference(2.0 * h, -2.0 * h);
            let got: Vec<f64> = (0..ROWS)
                .map(|i| jacobian[w * ROWS * COLUMNS + i * COLUMNS + c])
                .collect();
            if neglected.contains(&c) {
                assert!(got.iter().all(|v| *v == 0.0), "column {c}: {got:?}");
                continue;
            }
            let largest = central.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (i, ((g, f), r)) in got.iter().zip(&forward).zip(&central).enumerate() {
                assert!(
                    (g - f).abs() <= 1e-9 * largest + 1e-9,
                    "wheelset {w}, row {i}, column {c}: {g} against the forward difference {f}"
                );
                assert!(
                    (g - r).abs() <= 1e-3 * largest + 1e-6,
                    "wheelset {w}, row {i}, column {c}: {g} against {r} (largest {largest})"
                );
            }
        }
    }
}
