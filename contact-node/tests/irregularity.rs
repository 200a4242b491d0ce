//! Track irregularities applied at the contact (crate::irregularity):
//! equivalences with moved wheelsets, the velocity term against finite
//! differences, the creepage of a wheelset running straight over a yawed
//! alignment, gauge widening, the samples' checks, and the node.

use railbridge_contact::geometry::{RollMode, Side, TableConfig};
use railbridge_contact::irregularity::{IrregularitySamples, RailOffsets, TrackIrregularities};
use railbridge_contact::node::{ContactNodeConfig, ContactParticipant, port_records};
use railbridge_contact::wheel::{
    ContactModel, ContactParameters, ContactPoints, TrackSectionState, WheelLoads, WheelsetState,
};
use railbridge_schemas::harness::NodeHarness;
use railbridge_schemas::host::Host;
use railbridge_schemas::participant::Participant;
use railbridge_schemas::ports;
use railbridge_schemas::railway::{self, TrackKinematics};
use std::sync::OnceLock;

mod common;

/// One-point and two-point models of S1002/UIC60, −8 to 8 mm by 0.1 mm, μ = 0.3.
fn models() -> &'static [ContactModel; 2] {
    static M: OnceLock<[ContactModel; 2]> = OnceLock::new();
    M.get_or_init(|| {
        let cfg = TableConfig {
            shift_min_m: -0.008,
            shift_max_m: 0.008,
            step_m: 1e-4,
            ..TableConfig::default()
        };
        let one = common::model(&common::manchester_pair(), cfg);
        let two = one.clone().with_contact_points(ContactPoints::TwoPoint);
        [one, two]
    })
}

/// Samples at x = 0 and 100 m (and more if given), checked.
fn irregularities(samples: IrregularitySamples) -> TrackIrregularities {
    samples.check().unwrap()
}

/// A constant irregularity over x ∈ [0, 100] m: alignment, level, cross
/// level, gauge.
fn constant(a: f64, z: f64, c: f64, g: f64) -> TrackIrregularities {
    irregularities(IrregularitySamples {
        x_m: vec![0.0, 100.0],
        alignment_m: vec![a, a],
        level_m: vec![z, z],
        cross_level_m: vec![c, c],
        gauge_m: vec![g, g],
    })
}

/// The wheelset at lateral `y`, height `z`, rolling at `v` m/s with spin
/// V/r₀, no other motion.
fn state(y: f64, z: f64, v: f64) -> WheelsetState {
    WheelsetState {
        lateral_m: y,
        vertical_m: z,
        forward_speed_m_s: v,
        spin_rad_s: v / common::R0,
        ..WheelsetState::default()
    }
}

fn on_rails(m: &ContactModel, s: &WheelsetState, r: &RailOffsets) -> [WheelLoads; 2] {
    m.evaluate_on_rails(s, &TrackSectionState::default(), r)
        .unwrap()
}

fn plain(m: &ContactModel, s: &WheelsetState) -> [WheelLoads; 2] {
    m.evaluate(s, &TrackSectionState::default()).unwrap()
}

/// The loads on the wheelset and the force on the rail of both wheels, as
/// bits (the rail's moment, about a contact point that moves with the
/// irregularity, is compared apart).
fn bits(l: &[WheelLoads; 2]) -> Vec<u64> {
    l.iter()
        .flat_map(|w| {
            w.force_on_wheel_n
                .iter()
                .chain(&w.moment_on_wheelset_n_m)
                .chain(&w.force_on_rail_n)
                .chain(&[w.normal_force_n, w.penetration_m, w.creepages.lateral])
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        })
        .collect()
}

// Reference: the definition of the level (crate::irregularity: both rails
// moved up by r): the relative kinematics of step 1 of crate::wheel see
// z_w − (z_t + r), which is the nominal track under a wheelset at z_w − r.
// A constant level offset r (no slope) therefore gives, bit for bit, the
// loads of the wheelset lowered by r on the nominal track, for one and two
// points, at shifts in one- and two-point zones; the contact points are r
// higher (1e-15 m) and the rail's moment about them is the same (1e-12
// relative: with two points, the arms c_i − c of the resultant point are
// differences of coordinates moved by r).
#[test]
fn a_level_offset_equals_the_wheelset_lowered() {
    for m in models() {
        let h = m.static_axle_height_m(70e3).unwrap();
        for (y, r) in [(0.0, 1e-5), (0.2e-3, -2e-5), (2.0e-3, 3e-3)] {
            let rails = constant(0.0, r, 0.0, 0.0).at(50.0);
            let a = on_rails(m, &state(y, h, 30.0), &rails);
            let b = plain(m, &state(y, h - r, 30.0));
            assert_eq!(bits(&a), bits(&b), "y = {y}, r = {r}");
            for (la, lb) in a.iter().zip(&b) {
                assert!((la.contact_point_m[2] - lb.contact_point_m[2] - r).abs() < 1e-15);
                let scale = la
                    .moment_on_rail_n_m
                    .iter()
                    .fold(1.0f64, |m, v| m.max(v.abs()));
                for k in 0..3 {
                    let d = la.moment_on_rail_n_m[k] - lb.moment_on_rail_n_m[k];
                    assert!(d.abs() <= 1e-12 * scale, "{la:?}\n{lb:?}");
                }
            }
        }
    }
}

// Reference: the definition of the alignment (both rails moved left by a):
// a constant alignment a gives, bit for bit, the loads of the wheelset
// shifted by −a on the nominal track. A sloped alignment a(x) (slope a′)
// moves the rails by a(x), gives them the velocity V a′ and yaws them by
// a′: it equals the wheelset shifted by −a, yawed by −a′ and moving
// laterally at −V a′ (1e-10 relative: the velocities are subtracted in
// another order).
#[test]
fn an_alignment_equals_the_opposite_lateral_shift() {
    for m in models() {
        let h = m.static_axle_height_m(70e3).unwrap();
        for (y, a) in [(0.0, 0.15e-3), (0.3e-3, -0.5e-3), (3.0e-3, 2.0e-3)] {
            let rails = constant(a, 0.0, 0.0, 0.0).at(50.0);
            let on = on_rails(m, &state(y, h, 30.0), &rails);
            let shifted = plain(m, &state(y - a, h, 30.0));
            assert_eq!(bits(&on), bits(&shifted), "y = {y}, a = {a}");
        }
        let slope = 2e-4;
        let sloped = irregularities(IrregularitySamples {
            x_m: vec![0.0, 10.0],
            alignment_m: vec![0.0, 10.0 * slope],
            ..IrregularitySamples::default()
        });
        let rails = sloped.at(3.0);
        let r = rails.left;
        assert_eq!(rails.left, rails.right);
        assert!((r.lateral_slope - slope).abs() < 1e-15);
        let v = 30.0;
        let on = on_rails(m, &state(0.1e-3, h, v), &rails);
        let moved = plain(
            m,
            &WheelsetState {
                yaw_rad: -r.lateral_slope,
                lateral_velocity_m_s: -v * r.lateral_slope,
                ..state(0.1e-3 - r.lateral_m, h, v)
            },
        );
        for (a, b) in on.iter().zip(&moved) {
            for k in 0..3 {
                assert!(
                    (a.force_on_wheel_n[k] - b.force_on_wheel_n[k]).abs()
                        <= 1e-10 * a.normal_force_n,
                    "{a:?}\n{b:?}"
                );
            }
            assert!((a.creepages.lateral - b.creepages.lateral).abs() < 1e-14);
        }
    }
}

/// The penetration rate of each wheel's (single) point from its damping
/// force: δ̇ = (N(c) − N(0)) / c.
fn penetration_rates(
    undamped: &ContactModel,
    damped: &ContactModel,
    c: f64,
    s: &WheelsetState,
    rails: &RailOffsets,
) -> [f64; 2] {
    let a = on_rails(undamped, s, rails);
    let b = on_rails(damped, s, rails);
    [0, 1].map(|k| (b[k].normal_force_n - a[k].normal_force_n) / c)
}

// Reference: finite differences. A wheelset at rest relative to the
// world but for its forward speed V = 30 m/s, over irregularities that vary
// linearly in x: the rails' velocity V dr/dx is the rate at which the
// contact sees them pass, so the penetration rate of each wheel (read from
// its damping force, c = 1e5 N s/m) equals the central difference of its
// penetration between the evaluations at x ∓ V Δt (Δt = 1e-5 s, within one
// sample interval). The level (the penetration is linear in it): 1e-8
// relative. Lateral irregularities (alignment and gauge), on a table with
// the axle held level (RollMode::Zero, so the roll terms vanish): the
// penetration follows the table's interpolation, whose contact angle also
// changes with the shift, a term (−sin γ γ′ times the vertical gap) that
// the rate of step 3 of crate::wheel leaves out: 5e-3 relative (measured
// 2.5e-5 and 3.4e-3; level 3.2e-11, 2.8e-11). Cross level rolls the track
// about the track point, so the wheelset's relative shift moves at h θ̇
// (the frame's rotation in the rate of step 1) and the same term enters:
// 5e-3 (measured 1.3e-3 and 5.3e-4, with the level; without the frame's
// rotation in the rate, 6.7e-3).
#[test]
fn the_velocity_term_matches_a_finite_difference() {
    let c = 1e5;
    let level = common::model(
        &common::manchester_pair(),
        TableConfig {
            shift_min_m: -0.004,
            shift_max_m: 0.004,
            step_m: 1e-4,
            roll: RollMode::Zero,
            ..TableConfig::default()
        },
    );
    let one = &level;
    let damped = ContactModel::new(
        one.table().clone(),
        ContactParameters {
            damping_n_s_per_m: c,
            ..*one.parameters()
        },
    )
    .unwrap();
    let h = one.static_axle_height_m(70e3).unwrap();
    let v = 30.0;
    let dt = 1e-5;
    let x = 4.0;
    let cases = [
        (
            "level",
            IrregularitySamples {
                x_m: vec![0.0, 10.0],
                level_m: vec![0.0, 1e-2],
                ..IrregularitySamples::default()
            },
            1e-8,
        ),
        (
            "cross level",
            IrregularitySamples {
                x_m: vec![0.0, 10.0],
                level_m: vec![0.0, 1e-2],
                cross_level_m: vec![0.0, 4e-3],
                ..IrregularitySamples::default()
            },
            5e-3,
        ),
        (
            "lateral",
            IrregularitySamples {
                x_m: vec![0.0, 10.0],
                alignment_m: vec![0.0, 5e-3],
                gauge_m: vec![0.0, 2e-3],
                ..IrregularitySamples::default()
            },
            5e-3,
        ),
    ];
    for (name, samples, tol) in cases {
        let irr = irregularities(samples);
        // Away from table rows: relative shifts near ±1.0 mm + 0.05 mm.
        let s = state(
            3.05e-3 - irr.at(x).left.lateral_m,
            h - irr.at(x).left.vertical_m,
            v,
        );
        let s = WheelsetState {
            lateral_m: s.lateral_m - 2.0e-3,
            ..s
        };
        let rate = penetration_rates(one, &damped, c, &s, &irr.at(x));
        let ahead = on_rails(one, &s, &irr.at(x + v * dt));
        let behind = on_rails(one, &s, &irr.at(x - v * dt));
        for k in 0..2 {
            let fd = (ahead[k].penetration_m - behind[k].penetration_m) / (2.0 * dt);
            assert!(
                (rate[k] - fd).abs() <= tol * fd.abs(),
                "{name}, wheel {k}: rate {} vs finite difference {fd}",
                rate[k]
            );
            assert!(
                fd.abs() > 1e-4,
                "{name}: the irregularity moves the wheel: {fd}"
            );
        }
    }
}

// Reference: rigid-body kinematics of the rail's material, which is at
// rest (eq. (8): the creepages are the wheel's material velocity at the
// contact against the rail's). A wheelset running straight (ψ = 0, ẏ = 0,
// spin V/r at its contact) over an alignment yawed by α = 2 mrad has, in
// the frame of its rail, the relative yaw −α and the relative lateral
// velocity −V α; with the contact point's lead x_c ≈ −σ R tan γ (−α) the
// wheel's material moves towards the rail at V α σ tan γ along the normal's
// lateral component, so ξ_y = α sin²γ / cos γ to first order (8.5e-3 α at
// the 3 mm shift, γ = 0.092): within 1 % of α (measured: 4.5e-4 α). The
// rail velocity without the relative yaw would give −α cos γ.
#[test]
fn a_straight_wheelset_over_a_yawed_alignment_has_no_yaw_creepage() {
    let [one, two] = models();
    let alpha = 2e-3;
    let irr = irregularities(IrregularitySamples {
        x_m: vec![0.0, 10.0],
        alignment_m: vec![0.0, 10.0 * alpha],
        ..IrregularitySamples::default()
    });
    let x = 5.0;
    let rails = irr.at(x);
    for m in [one, two] {
        let h = m.static_axle_height_m(70e3).unwrap();
        let y = 3.0e-3 + rails.left.lateral_m;
        let v = 30.0;
        let base = on_rails(m, &state(y, h, v), &rails);
        let r = base[0].rolling_radius_m;
        let s = WheelsetState {
            spin_rad_s: v / r,
            ..state(y, h, v)
        };
        let l = on_rails(m, &s, &rails)[0];
        let g = l.contact_angle_rad;
        let expect = alpha * g.sin().powi(2) / g.cos();
        assert!(
            (l.creepages.lateral - expect).abs() < 0.01 * alpha,
            "ξ_y = {} vs {expect} (−α cos γ = {})",
            l.creepages.lateral,
            -alpha * g.cos()
        );
    }
}

// Reference: the definition of the gauge deviation (left rail +g/2, right
// rail −g/2, each wheel read at its own effective shift): each wheel's
// loads are, bit for bit, those of that wheel alone on the nominal track
// with the wheelset shifted by ∓g/2 (ContactModel::evaluate_wheel). On a
// centred wheelset widening by 2 mm moves each rail outwards under its
// wheel, so each contact moves towards the field side of its wheel (larger
// wheel-profile coordinate, here by 3.3 mm); the wheelset stays where it is,
// so the contact points move apart in the world by more than g, with one
// point per wheel by the sum of those moves (within 0.05 mm: the wheel
// point's height and the roll shift it a little; with two points the
// centred wheel's resultant lies between its two minima).
#[test]
fn gauge_widening_moves_the_contacts_apart() {
    for m in models() {
        let h = m.static_axle_height_m(70e3).unwrap();
        let g = 2e-3;
        let s = state(0.0, h, 30.0);
        let wide = on_rails(m, &s, &constant(0.0, 0.0, 0.0, g).at(1.0));
        let nominal = plain(m, &s);
        for (k, side) in [Side::Left, Side::Right].into_iter().enumerate() {
            let alone = m
                .evaluate_wheel(
                    side,
                    &state(-side.sign() * g / 2.0, h, 30.0),
                    &TrackSectionState::default(),
                )
                .unwrap();
            assert_eq!(wide[k].force_on_wheel_n, alone.force_on_wheel_n);
            assert_eq!(wide[k].moment_on_wheelset_n_m, alone.moment_on_wheelset_n_m);
            assert!(
                wide[k].wheel_lateral_m > nominal[k].wheel_lateral_m,
                "{side:?}: {} vs {}",
                wide[k].wheel_lateral_m,
                nominal[k].wheel_lateral_m
            );
        }
        let apart = (wide[0].contact_point_m[1] - wide[1].contact_point_m[1])
            - (nominal[0].contact_point_m[1] - nominal[1].contact_point_m[1]);
        let on_wheels = (wide[0].wheel_lateral_m - nominal[0].wheel_lateral_m)
            + (wide[1].wheel_lateral_m - nominal[1].wheel_lateral_m);
        assert!(apart > g, "{apart}");
        if m.contact_points() == ContactPoints::Single {
            assert!((apart - on_wheels).abs() < 5e-5, "{apart} vs {on_wheels}");
        }
    }
}

// Reference: the interpolation of crate::irregularity, by hand: linear
// between samples (values and slopes), the last sample closing the last
// interval, zero outside [x₀, x_last]; left rail a + g/2, z + c/2, right
// a − g/2, z − c/2. Tolerance 1e-18 m (rounding of the interpolation).
#[test]
fn rail_offsets_interpolate_the_samples() {
    let irr = irregularities(IrregularitySamples {
        x_m: vec![1.0, 2.0, 4.0],
        alignment_m: vec![0.0, 1e-3, -1e-3],
        level_m: vec![2e-3, 0.0, 0.0],
        cross_level_m: vec![0.0, 0.0, 4e-4],
        gauge_m: vec![1e-3, 1e-3, 3e-3],
    });
    let r = irr.at(3.0);
    // Half-way through [2, 4]: a = 0, z = 0, c = 2e-4, g = 2e-3.
    assert!((r.left.lateral_m - 1e-3).abs() < 1e-18);
    assert!((r.right.lateral_m + 1e-3).abs() < 1e-18);
    assert!((r.left.vertical_m - 1e-4).abs() < 1e-18);
    assert!((r.right.vertical_m + 1e-4).abs() < 1e-18);
    assert!((r.left.lateral_slope - (-1e-3 + 0.5e-3)).abs() < 1e-18);
    assert!((r.right.lateral_slope - (-1e-3 - 0.5e-3)).abs() < 1e-18);
    assert!((r.left.vertical_slope - 1e-4).abs() < 1e-18);
    let r = irr.at(1.0);
    assert!(
        (r.left.vertical_m - 2e-3).abs() < 1e-18 && (r.left.vertical_slope + 2e-3).abs() < 1e-18
    );
    let r = irr.at(4.0);
    assert!((r.left.lateral_m - (-1e-3 + 1.5e-3)).abs() < 1e-18);
    for x in [0.999, 4.001, -1e9, 1e9] {
        assert_eq!(irr.at(x), RailOffsets::default(), "x = {x}");
    }
    // Outside the samples the loads are those of the nominal track.
    let m = &models()[0];
    let h = m.static_axle_height_m(70e3).unwrap();
    let s = state(0.5e-3, h, 30.0);
    assert_eq!(bits(&on_rails(m, &s, &irr.at(10.0))), bits(&plain(m, &s)));
}

/// The contact node's parameters with `irregularities` written in TOML.
fn config_with(irregularities: &str) -> Result<ContactNodeConfig, String> {
    let base = common::node_config(1, false, common::table_settings(-6.0, 6.0, 0.2));
    let text = railbridge_schemas::params::to_toml_string(&base).unwrap() + irregularities;
    railbridge_schemas::params::from_toml_str::<ContactNodeConfig>(&text).map_err(|e| e.to_string())
}

/// The node's cheap check (`railbridge validate`), its message.
fn check(cfg: &ContactNodeConfig) -> Result<(), String> {
    <ContactParticipant as Participant>::check(cfg).map_err(|e| e.to_string())
}

// Reference: the checks of IrregularitySamples::check, through the node's
// parameter parser and cheap check (what `railbridge validate` runs): the
// error names the key.
#[test]
fn bad_samples_are_refused_naming_the_key() {
    let cases = [
        (
            "[irregularities]\nx_m = [0.0, 1.0, 2.0]\nlevel_m = [0.0, 1e-3]\n",
            "irregularities.level_m",
        ),
        (
            "[irregularities]\nx_m = [0.0, 2.0, 1.0]\nalignment_m = [0.0, 1e-3, 0.0]\n",
            "irregularities.x_m",
        ),
        (
            "[irregularities]\nx_m = [0.0, 1.0]\ngauge_m = [0.0, nan]\n",
            "irregularities.gauge_m",
        ),
        ("[irregularities]\nx_m = [0.0, inf]\n", "irregularities.x_m"),
        ("[irregularities]\nx_m = [3.0]\n", "irregularities.x_m"),
        (
            "[irregularities]\nx_m = [0.0, 1.0]\ntwist_m = [0.0, 1.0]\n",
            "twist_m",
        ),
    ];
    for (text, key) in cases {
        let e = match config_with(text) {
            Err(e) => e,
            Ok(cfg) => check(&cfg).expect_err(text),
        };
        assert!(e.contains(key), "{text}: {e}");
    }
    let ok =
        config_with("[irregularities]\nx_m = [0.0, 1.0]\ncross_level_m = [0.0, 1e-3]\n").unwrap();
    assert_eq!(check(&ok), Ok(()));
}

// Reference: the library through the node (schemas' NodeHarness): with
// irregularities in the parameters, each wheelset's loads are those of
// ContactModel::evaluate_on_rails at the irregularities of its world x, bit
// for bit (here a level of 20 µm over x ∈ [0, 50] m: equal to the nominal
// track with the wheelset 20 µm lower, and nothing at x = 80 m, outside the
// samples); the parameters travel as TOML and back.
#[test]
fn the_node_applies_the_irregularities_at_each_wheelset() {
    let cfg = config_with("[irregularities]\nx_m = [0.0, 50.0]\nlevel_m = [2e-5, 2e-5]\n").unwrap();
    let nominal = common::node_config(1, false, common::table_settings(-6.0, 6.0, 0.2));
    let h = cfg.static_axle_height_m(70e3).unwrap();
    let pose = |x: f64, z: f64| {
        common::Pose {
            position_m: [x, 0.4e-3, z],
            velocity_m_s: [30.0, 0.0, 0.0],
            ..common::Pose::default()
        }
        .kinematics()
    };
    let run = |cfg: &ContactNodeConfig, ws: &[railbridge_schemas::railway::WheelsetKinematics]| {
        let tr = vec![TrackKinematics::default(); ws.len()];
        let inputs = common::ports(ws, &tr);
        let mut node = NodeHarness::<Host<ContactParticipant>>::host("contact");
        let cfg = ContactNodeConfig {
            wheelsets: ws.len(),
            ..cfg.clone()
        };
        node.configure_with(1e-3, 0.0, &cfg).unwrap();
        node.initialize(&inputs).unwrap();
        node.commit(0).unwrap();
        let o = node.advance(1, &inputs).unwrap();
        ports::find(&o.outputs, railway::WHEEL_LOADS)
            .unwrap()
            .values
            .clone()
    };
    let with = run(&cfg, &[pose(10.0, h), pose(80.0, h)]);
    let lowered = run(&nominal, &[pose(10.0, h - 2e-5), pose(80.0, h)]);
    assert_eq!(with, lowered);
    // The library at the wheelset's x.
    let model = cfg.build_model().unwrap();
    let irr = cfg.check().unwrap().irregularities.unwrap();
    let k = pose(10.0, h);
    let l = model
        .evaluate_on_rails(
            &WheelsetState::from_world(&k).unwrap(),
            &TrackSectionState::default(),
            &irr.at(10.0),
        )
        .unwrap();
    let records: Vec<_> = l.iter().map(|w| port_records(w, 10.0).0).collect();
    assert_eq!(&with[..12], &railway::pack(&records)[..]);
}

/// The nominal track rolled by `theta` (rate `theta_dot`) about the track
/// point, and the wheelset that sits on it as the centred wheelset at
/// height `h` sits on the nominal track: rolled with it, its centre at
/// Rx(θ)(0, h), moving with the rolled track.
fn rolled_pose(h: f64, v: f64, theta: f64, theta_dot: f64) -> WheelsetState {
    let (s, c) = theta.sin_cos();
    WheelsetState {
        lateral_m: -h * s,
        vertical_m: h * c,
        roll_rad: theta,
        roll_rate_rad_s: theta_dot,
        lateral_velocity_m_s: -h * c * theta_dot,
        vertical_velocity_m_s: -h * s * theta_dot,
        ..state(0.0, h, v)
    }
}

fn rolled_track(theta: f64, theta_dot: f64) -> TrackSectionState {
    TrackSectionState {
        roll_rad: theta,
        roll_rate_rad_s: theta_dot,
        ..TrackSectionState::default()
    }
}

/// Half the lateral distance between the two rails' contact points of the
/// centred wheelset on the nominal track.
fn half_contact_base(nominal: &[WheelLoads; 2]) -> f64 {
    0.5 * (nominal[0].contact_point_m[1] - nominal[1].contact_point_m[1])
}

// Reference: a constant cross level c on a straight track is, for the
// contact, the nominal track rolled by θ about the track point: the rail
// heads tilt with the sleepers and their contact points (b = 0.7533 m on
// S1002/UIC60 for one point, 0.7524 m for two) rise by ±b θ. The node takes
// θ = c / 1.5 m (the measuring base of EN 13848-1; the contact points' own
// half distance b would make a 0.4 % larger roll, which the stiff Hertz
// contact turns into ±13 % of load between the wheels, so the pose here
// is rolled by the node's θ). A wheelset rolled by θ with its centre at
// Rx(θ)(0, h) (no shift relative to the rolled track) is the centred
// wheelset of the nominal track seen in the rolled frame, so it must get
// the nominal normal forces and creepages, and in world axes lateral
// forces that differ from the nominal ones by the lateral component of the
// rolled vertical forces, −Q θ per wheel (here θ = 2 mrad, c = 3 mm; Q θ =
// 140 N). With tilted heads the equivalence is exact: 1e-9 relative to Q
// (rounding of θ = c / 1.5 and of the rotations). The first check is the
// rolled track itself (the deck-roll path of the evaluation): the nominal
// loads rotated by θ.
//
// What it guards: rails rolled about the track point. Rails translated by
// ±c/2 with their heads untilted would give this pose normal forces of 48.7
// and 11.6 kN instead of 70.0 kN, longitudinal creepages −3.0e-3 and +2.3e-3 instead
// of 2.0e-4 (the axle rolled by θ against the contact points of the row at
// the centre's shift, −h θ = −0.9 mm: an effective rolling radius off by
// σ b θ), lateral forces −557 and 464 N instead of −442 and 162 N.
#[test]
fn a_constant_cross_level_equals_the_rolled_track() {
    for m in models() {
        let h = m.static_axle_height_m(70e3).unwrap();
        let v = 30.0;
        let nominal = plain(m, &state(0.0, h, v));
        let b = half_contact_base(&nominal);
        assert!((b - 0.753).abs() < 1e-3, "b = {b}");
        let theta = 2e-3;
        let c = 1.5 * theta;
        let pose = rolled_pose(h, v, theta, 0.0);
        let rolled = m.evaluate(&pose, &rolled_track(theta, 0.0)).unwrap();
        let on = on_rails(m, &pose, &constant(0.0, 0.0, c, 0.0).at(50.0));
        let (s, ct) = theta.sin_cos();
        for k in 0..2 {
            let (n, r, o) = (&nominal[k], &rolled[k], &on[k]);
            let q = n.force_on_wheel_n[2];
            let f = n.force_on_wheel_n;
            let expect = [f[0], ct * f[1] - s * f[2], s * f[1] + ct * f[2]];
            for l in [r, o] {
                let tol = 1e-9 * q;
                assert!(
                    (l.normal_force_n - n.normal_force_n).abs() < tol,
                    "wheel {k}: N {} vs {}",
                    l.normal_force_n,
                    n.normal_force_n
                );
                for j in 0..3 {
                    assert!(
                        (l.force_on_wheel_n[j] - expect[j]).abs() < tol,
                        "wheel {k}: force {:?} vs {expect:?}",
                        l.force_on_wheel_n
                    );
                }
                let d = [
                    l.creepages.longitudinal - n.creepages.longitudinal,
                    l.creepages.lateral - n.creepages.lateral,
                    l.creepages.spin_per_m - n.creepages.spin_per_m,
                ];
                assert!(d.iter().all(|d| d.abs() < 1e-12), "wheel {k}: {d:?}");
                assert_eq!(l.contact_angle_rad, n.contact_angle_rad);
            }
            // The gravity component that rolled heads give and untilted
            // ones miss: −Q θ (to θ²).
            let dy = o.force_on_wheel_n[1] - f[1];
            assert!((dy + q * theta).abs() < 1e-3 * q * theta, "{dy}");
            // The rail's contact point rises by σ b θ.
            let rise = o.contact_point_m[2] - n.contact_point_m[2];
            let sigma = [1.0, -1.0][k];
            assert!((rise - sigma * b * theta).abs() < 1e-6, "{rise}");
        }
    }
}

// Reference: the rates of the rolled track. A wheelset running along a
// cross level ramp (c′ = 4e-4, c = 2 mm where it is evaluated) rolls with
// the track at θ̇ = V c′ / 1.5 m and moves with it (centre at Rx(θ)(0, h),
// lateral velocity −h θ̇): in the rolled frame it rolls steadily on the
// nominal track, so its creepages are those of the centred wheelset on
// the nominal track, to first order. The roll rate moves the wheel's
// contact point laterally at about r θ̇ (r θ̇ / V = 1.2e-4), which the
// centre's −h θ̇ cancels, and the rails' contact points vertically at
// ±b θ̇, the rail material's velocity; what remains of the lateral
// creepage is the difference of h and the contact's depth below the
// centre: within 1e-3 r θ̇ / V (measured 1.7e-8 and 1.8e-8, one and two
// points), the longitudinal creepage and spin to rounding (1e-12).
//
// What it guards: rails rolled about the track point. With the rails
// translated instead, the lateral creepage would hold (4e-8), but the
// longitudinal creepages would be −1.9e-3 and +1.3e-3 instead of 2.0e-4 and
// the spin −3.8e-2 and 0.15 instead of ∓5.3e-2 per m.
#[test]
fn a_cross_level_ramp_followed_by_the_wheelset_has_the_nominal_creepages() {
    let slope = 4e-4;
    let ramp = irregularities(IrregularitySamples {
        x_m: vec![0.0, 10.0],
        cross_level_m: vec![0.0, 10.0 * slope],
        ..IrregularitySamples::default()
    });
    let x = 5.0;
    for m in models() {
        let h = m.static_axle_height_m(70e3).unwrap();
        let v = 30.0;
        let nominal = plain(m, &state(0.0, h, v));
        let theta = x * slope / 1.5;
        let theta_dot = v * slope / 1.5;
        let pose = rolled_pose(h, v, theta, theta_dot);
        let on = on_rails(m, &pose, &ramp.at(x));
        let rolled = m.evaluate(&pose, &rolled_track(theta, theta_dot)).unwrap();
        let scale = common::R0 * theta_dot / v;
        for k in 0..2 {
            let n = &nominal[k];
            for l in [&rolled[k], &on[k]] {
                let d = [
                    l.creepages.longitudinal - n.creepages.longitudinal,
                    l.creepages.lateral - n.creepages.lateral,
                    l.creepages.spin_per_m - n.creepages.spin_per_m,
                ];
                assert!(
                    d[0].abs() < 1e-12 && d[1].abs() < 1e-3 * scale && d[2].abs() < 1e-12,
                    "wheel {k}: {d:?} (r θ̇ / V = {scale})"
                );
            }
        }
    }
}
