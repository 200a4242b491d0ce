//! Rigid-body dynamics and the HHT-α integrator: energy, precession, Jacobian.

mod common;

use nalgebra::{Matrix3, Vector3};
use railbridge_schemas::hht::Hht;
use railbridge_vehicle::body::{BodyKind, BodyState, RigidBody};
use railbridge_vehicle::elements::{Element, Endpoint, SpringDamper};
use railbridge_vehicle::linear::stiffness_damping;
use railbridge_vehicle::rotation::skew;
use railbridge_vehicle::{HhtOptions, Vehicle, VehicleSim};

fn one_body(mass: f64, inertia: Vector3<f64>) -> Vehicle {
    Vehicle {
        name: "one".into(),
        bodies: vec![RigidBody::new(
            "b",
            BodyKind::Wheelset,
            mass,
            Matrix3::from_diagonal(&inertia),
            Vector3::zeros(),
            None,
        )],
        elements: vec![],
        contacts: vec![],
        loads: vec![],
        aerodynamics: None,
        crosswind: None,
        gravity: Vector3::zeros(),
        wheelsets: vec![],
        prescribed: vec![false; 6],
    }
}

/// Reference: analytic stiffness of a linear spring between the ground and a body
/// point ρ (at zero force): K_rr = K, K_rθ = −K[ρ]×, K_θr = [ρ]×K, K_θθ = −[ρ]×K[ρ]×
/// (differentiation of f = −K(r + Rρ − p₀), m = ρ × Rᵀf at R = I). Tolerance 1e-6
/// relative (central differences with h = 1e-6 on a linear/quadratic map).
#[test]
fn fd_jacobian_matches_analytic_spring() {
    let mut v = one_body(10.0, Vector3::new(1.0, 2.0, 3.0));
    let rho = Vector3::new(0.3, -0.2, 0.5);
    let k = Vector3::new(1.0e5, 2.0e5, 3.0e5);
    v.elements.push(Element::SpringDamper(SpringDamper {
        name: "s".into(),
        a: Endpoint {
            body: None,
            point_body_m: rho,
        },
        b: Endpoint {
            body: Some(0),
            point_body_m: rho,
        },
        stiffness_n_per_m: k,
        damping_n_s_per_m: Vector3::new(10.0, 20.0, 30.0),
        u0: Vector3::zeros(),
    }));
    let states = vec![BodyState::at_rest(Vector3::zeros())];
    let (kk, cc) = stiffness_damping(&v, &states, 0.0, &[], &[]);
    let kd = Matrix3::from_diagonal(&k);
    let s = skew(&rho);
    let blocks = [
        (0, 0, kd),
        (0, 3, -kd * s),
        (3, 0, s * kd),
        (3, 3, -s * kd * s),
    ];
    for (i0, j0, b) in blocks {
        for i in 0..3 {
            for j in 0..3 {
                let got = kk[(i0 + i, j0 + j)];
                let want = b[(i, j)];
                assert!(
                    (got - want).abs() <= 1e-6 * kd.max() + 1e-6,
                    "K[{},{}] = {got}, analytic {want}",
                    i0 + i,
                    j0 + j
                );
            }
        }
    }
    // Damping of translation: C_rr = diag(c).
    assert!((cc[(1, 1)] - 20.0).abs() < 1e-6);
}

/// Reference: conservation of energy by the trapezoidal rule (HHT-α with α = 0) for an
/// undamped system; the Manchester vehicle free-floating (no gravity, no contact,
/// dampers removed, motion inside the bump-stop gap) with small initial velocities.
/// Tolerance: 1e-6 relative over 10 s.
#[test]
fn undamped_free_motion_conserves_energy() {
    let mut v = common::manchester();
    v.gravity = Vector3::zeros();
    for e in &mut v.elements {
        if let Element::SpringDamper(s) = e {
            s.damping_n_s_per_m = Vector3::zeros();
        }
    }
    let mut bodies = v.design_state();
    for (i, b) in bodies.iter_mut().enumerate() {
        let f = i as f64 + 1.0;
        b.velocity = Vector3::new(
            0.01 * f.sin(),
            0.02 * (2.0 * f).cos(),
            0.03 * (3.0 * f).sin(),
        );
        b.angular_velocity_body = Vector3::new(
            0.01 * (5.0 * f).cos(),
            0.005 * (7.0 * f).sin(),
            0.004 * f.cos(),
        );
    }
    let st = v.make_state(0.0, bodies, &[]);
    let options = HhtOptions {
        hht: Hht::new(0.0).unwrap(),
        tolerance: 1e-13,
        ..HhtOptions::default()
    };
    let mut sim = VehicleSim::new(v, st, options, 1e-3);
    let energy = |s: &VehicleSim| {
        let b = &s.committed().bodies;
        s.vehicle.kinetic_energy(b) + s.vehicle.potential_energy(b)
    };
    let e0 = energy(&sim);
    let mut worst: f64 = 0.0;
    for _ in 0..10_000 {
        sim.step(&[]).unwrap();
        worst = worst.max((energy(&sim) - e0).abs() / e0);
    }
    eprintln!("energy: worst relative error over 10 s = {worst:e}");
    assert!(worst < 1e-6, "relative energy error {worst:e}");
}

/// Reference: torque-free axisymmetric rigid body (Euler's equations; e.g. Goldstein,
/// Classical Mechanics §5.6). With spin axis y (I_s = 112 kg m², the wheelset's
/// Iyy) and transverse I_t = 1120 kg m², Ω_y stays constant and (Ω_x, Ω_z) rotates in
/// the body frame at k = (I_t − I_s) Ω_y / I_t; in space the symmetry axis precesses
/// about the fixed angular momentum H at |H| / I_t. Tolerances: 1e-3 rad/s on the body
/// rates after 2 s (second-order scheme, kΔt = 9e-3), 1e-6 relative on |H|, 0.5 % on
/// the precession rate.
#[test]
fn spinning_wheelset_precesses_as_euler_says() {
    let (it, is) = (1120.0, 112.0);
    let v = one_body(1813.0, Vector3::new(it, is, it));
    let (wy, a) = (10.0, 0.5);
    let mut b = v.design_state();
    b[0].angular_velocity_body = Vector3::new(a, wy, 0.0);
    let st = v.make_state(0.0, b, &[]);
    let options = HhtOptions {
        tolerance: 1e-14,
        ..HhtOptions::default()
    };
    let dt = 1e-3;
    let mut sim = VehicleSim::new(v, st, options, dt);
    let j = Matrix3::from_diagonal(&Vector3::new(it, is, it));
    let h_world = |s: &BodyState| s.orientation * (j * s.angular_velocity_body);
    let h0 = h_world(&sim.committed().bodies[0]);
    let k = (it - is) * wy / it;
    let axis0 = sim.committed().bodies[0].orientation * Vector3::y();
    let hn = h0.normalize();
    // Angle of the symmetry axis about H, measured in a plane normal to H.
    let e1 = (axis0 - hn * axis0.dot(&hn)).normalize();
    let e2 = hn.cross(&e1);
    let mut phase = 0.0;
    let mut last = 0.0;
    let steps = 2000;
    for _ in 0..steps {
        sim.step(&[]).unwrap();
        let s = &sim.committed().bodies[0];
        let ax = s.orientation * Vector3::y();
        let ang = ax.dot(&e2).atan2(ax.dot(&e1));
        let mut d = ang - last;
        if d > std::f64::consts::PI {
            d -= 2.0 * std::f64::consts::PI;
        }
        if d < -std::f64::consts::PI {
            d += 2.0 * std::f64::consts::PI;
        }
        phase += d;
        last = ang;
        assert!((h_world(s).norm() - h0.norm()).abs() / h0.norm() < 1e-6);
    }
    let t = steps as f64 * dt;
    let s = &sim.committed().bodies[0];
    let w = s.angular_velocity_body;
    assert!((w.y - wy).abs() < 1e-9, "spin {}", w.y);
    assert!(
        (w.x - a * (k * t).cos()).abs() < 1e-3,
        "Ωx {} vs {}",
        w.x,
        a * (k * t).cos()
    );
    assert!(
        (w.z - a * (k * t).sin()).abs() < 1e-3,
        "Ωz {} vs {}",
        w.z,
        a * (k * t).sin()
    );
    let rate = phase / t;
    let want = h0.norm() / it;
    eprintln!(
        "precession: rate {rate:.6} vs |H|/I_t = {want:.6} rad/s; body rates error ({:.2e}, {:.2e}) rad/s",
        w.x - a * (k * t).cos(),
        w.z - a * (k * t).sin()
    );
    assert!(
        (rate - want).abs() / want < 5e-3,
        "precession {rate} vs {want}"
    );
}

/// Reference: a trial is a pure function of the committed state and its inputs — the
/// same advance twice gives bit-identical results (rollback by re-advancing).
#[test]
fn advance_is_pure() {
    let mut v = common::manchester();
    v.add_linear_contacts(&Default::default());
    v.prescribe_wheelset_longitudinal();
    let st = v.make_state(0.0, v.design_state(), &[]);
    let sim = VehicleSim::new(v, st, HhtOptions::default(), 1e-3);
    let a = sim.advance(&[]).unwrap();
    let b = sim.advance(&[]).unwrap();
    assert_eq!(a.state, b.state);
}

/// The reused iteration matrix stays valid while wheelsets spin (it is kept in
/// world axes). Reference: Newton on a nearly linear system with a valid
/// Jacobian converges in 2 iterations (one correction, one check); a matrix
/// tied to the wheelsets' body axes would make the count grow with the spin angle. Manchester at 30 m/s on linear creep, 300 steps.
#[test]
fn newton_stays_fast_while_wheelsets_spin() {
    let mut v = common::manchester();
    v.add_linear_contacts(&railbridge_vehicle::SupportOptions::linear_creep(
        1.0e7, 1.0e7,
    ));
    v.prescribe_wheelset_longitudinal();
    let mut b = v.design_state();
    v.set_forward_speed(&mut b, 30.0);
    let car = v.body_index("carbody").unwrap();
    b[car].position.y += 0.005;
    let st = v.make_state(0.0, b, &[]);
    let mut sim = VehicleSim::new(v, st, HhtOptions::default(), 1e-3);
    let mut worst = 0;
    for n in 0..300 {
        let it = sim.step(&[]).unwrap();
        if n > 5 {
            worst = worst.max(it);
        }
    }
    assert!(worst <= 3, "Newton needed {worst} iterations");
}
