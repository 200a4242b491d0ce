//! Shared set-up of the contact tests and benchmarks: the Manchester contact
//! benchmark pair (S1002 wheel on UIC60 rail, gauge 1435 mm, flange-back
//! distance 1360 mm, nominal radius 460 mm: Shackleton & Iwnicki 2008,
//! files in `cases/profiles/`), steel contact parameters, the contact node's
//! parameters for that pair, and world poses of a wheelset.
#![allow(dead_code)]

use railbridge_contact::config::{
    GridConfig, MaterialConfig, ProfileText, ProfilesConfig, Range, TableSettings,
};
use railbridge_contact::fastsim::TractionBound;
use railbridge_contact::geometry::{
    GeometryTable, ProfilePair, TableConfig, TrackGeometry, WheelsetGeometry,
};
use railbridge_contact::hertz::Material;
use railbridge_contact::node::ContactNodeConfig;
use railbridge_contact::profile::{Profile, ProfileKind};
use railbridge_contact::tangential::TangentialLawConfig;
use railbridge_contact::wheel::{ContactModel, ContactParameters, ContactPoints};
use railbridge_schemas::ports::Port;
use railbridge_schemas::railway::{self, TrackKinematics, WheelsetKinematics};

/// The S1002 wheel of the Manchester benchmark (SIMPACK `.prw`).
pub const WHEEL: &str = include_str!("../../../cases/profiles/MBench_S1002_v3.prw");
/// The UIC60 rail of the Manchester benchmark (SIMPACK `.prr`, canted 1:40 in the file).
pub const RAIL: &str = include_str!("../../../cases/profiles/MBench_UIC60_v3.prr");
/// The wheel file's name.
pub const WHEEL_FILE: &str = "MBench_S1002_v3.prw";
/// The rail file's name.
pub const RAIL_FILE: &str = "MBench_UIC60_v3.prr";
/// Nominal rolling radius of the pair, m.
pub const R0: f64 = 0.46;

/// The S1002 wheel profile.
pub fn wheel_profile() -> Profile {
    Profile::from_simpack(WHEEL, Some(ProfileKind::Wheel)).unwrap()
}

/// The UIC60 rail profile.
pub fn rail_profile() -> Profile {
    Profile::from_simpack(RAIL, Some(ProfileKind::Rail)).unwrap()
}

/// S1002 on UIC60, placed with the default track and wheelset geometry
/// (the benchmark's).
pub fn manchester_pair() -> ProfilePair {
    ProfilePair::new(
        &wheel_profile(),
        &rail_profile(),
        TrackGeometry::default(),
        WheelsetGeometry::default(),
    )
    .unwrap()
}

/// Steel (G = 82 GPa, ν = 0.28), friction μ, no contact damping, FASTSIM
/// 20 × 20 with the elliptic bound.
pub fn steel(friction: f64) -> ContactParameters {
    ContactParameters {
        material: Material::steel(),
        friction,
        damping_n_s_per_m: 0.0,
        tangential: TangentialLawConfig::default(),
    }
}

/// The contact model of `pair` with a table of options `table` and
/// [`steel`] parameters with μ = 0.3.
pub fn model(pair: &ProfilePair, table: TableConfig) -> ContactModel {
    ContactModel::new(GeometryTable::build(pair, table).unwrap(), steel(0.3)).unwrap()
}

/// A table of lateral shifts from `from_mm` to `to_mm` by `step_mm`, the
/// other options the defaults.
pub fn table_settings(from_mm: f64, to_mm: f64, step_mm: f64) -> TableSettings {
    TableSettings {
        lateral_shift_mm: Range {
            from: from_mm,
            to: to_mm,
            step: step_mm,
        },
        ..TableSettings::default()
    }
}

/// The contact node's parameters for the Manchester pair: `wheelsets`
/// wheelsets, the Jacobian if `jacobian`, the table `table`, steel with
/// μ = 0.3, FASTSIM 20 × 20 elliptic.
pub fn node_config(wheelsets: usize, jacobian: bool, table: TableSettings) -> ContactNodeConfig {
    ContactNodeConfig {
        wheelsets,
        jacobian,
        load_jacobian: false,
        load_jacobian_every_steps: 1,
        contact_damping_n_s_per_m: 0.0,
        traction_bound: TractionBound::Elliptic,
        grid: GridConfig::default(),
        tangential_law: Default::default(),
        profiles: ProfilesConfig {
            wheel: ProfileText::new(WHEEL_FILE, WHEEL),
            rail: ProfileText::new(RAIL_FILE, RAIL),
            rail_cant_rad: 0.0,
            gauge_mm: 1435.0,
            flange_back_mm: 1360.0,
            wheel_radius_mm: 460.0,
            flange_back_position_mm: -70.0,
            gauge_depth_mm: 14.0,
        },
        table,
        material: MaterialConfig {
            shear_modulus_pa: 82e9,
            poisson_ratio: 0.28,
            friction: 0.3,
        },
        contact_points: ContactPoints::Single,
        irregularities: None,
    }
}

fn qmul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// The unit quaternion q_z(ψ) q_x(φ) q_y(β): yaw, then roll, then the spin
/// angle β about the axle (body y).
pub fn quaternion(roll: f64, yaw: f64, spin_angle: f64) -> [f64; 4] {
    let qz = [(yaw / 2.0).cos(), 0.0, 0.0, (yaw / 2.0).sin()];
    let qx = [(roll / 2.0).cos(), (roll / 2.0).sin(), 0.0, 0.0];
    let qy = [(spin_angle / 2.0).cos(), 0.0, (spin_angle / 2.0).sin(), 0.0];
    qmul(qmul(qz, qx), qy)
}

/// A wheelset's world pose and motion.
#[derive(Debug, Clone, Copy, Default)]
pub struct Pose {
    /// Centre position (m).
    pub position_m: [f64; 3],
    /// Roll φ and yaw ψ (rad).
    pub roll_rad: f64,
    /// Yaw ψ (rad).
    pub yaw_rad: f64,
    /// Centre velocity (m/s); the spin is Ω = vₓ/r₀.
    pub velocity_m_s: [f64; 3],
    /// Roll rate φ̇ (rad/s).
    pub roll_rate_rad_s: f64,
    /// Yaw rate ψ̇ (rad/s).
    pub yaw_rate_rad_s: f64,
}

impl Pose {
    /// The port record: orientation q_z(ψ) q_x(φ) q_y(0.3) and angular
    /// velocity ω = Ω a + φ̇ e_x + ψ̇ e_z with a = (−sin ψ cos φ, cos ψ cos φ,
    /// sin φ) the axle and Ω = vₓ/r₀.
    pub fn kinematics(&self) -> WheelsetKinematics {
        let (roll, yaw) = (self.roll_rad, self.yaw_rad);
        let spin = self.velocity_m_s[0] / R0;
        let axle = [-yaw.sin() * roll.cos(), yaw.cos() * roll.cos(), roll.sin()];
        WheelsetKinematics {
            position_m: self.position_m,
            orientation: quaternion(roll, yaw, 0.3),
            velocity_m_s: self.velocity_m_s,
            angular_velocity_rad_s: [
                spin * axle[0] + self.roll_rate_rad_s,
                spin * axle[1],
                spin * axle[2] + self.yaw_rate_rad_s,
            ],
        }
    }
}

/// The input ports of one exchange.
pub fn ports(ws: &[WheelsetKinematics], tr: &[TrackKinematics]) -> Vec<Port> {
    vec![
        Port::new(railway::WHEELSET_KINEMATICS, railway::pack(ws)),
        Port::new(railway::TRACK_KINEMATICS, railway::pack(tr)),
    ]
}
