//! The railway ports: the coupling data of a vehicle–bridge run, and their
//! layouts as flat `f64` vectors (`WIRE.md` §7b).
//!
//! A coupled run has `n_w` wheelsets, numbered in the vehicle's file order
//! (car by car for a train). Every vector is in **world axes**: x along the
//! track in the direction of travel, y to the left, z up, SI units. The
//! origin is on the track centre line at the nominal rail-top level; the deck
//! station s of a point is its x minus the x of the deck's origin.
//!
//! | port | writer → reader | per wheelset | record |
//! |---|---|---|---|
//! | [`WHEELSET_KINEMATICS`] | vehicle → contact | 1 × 13 | [`WheelsetKinematics`] |
//! | [`TRACK_KINEMATICS`] | bridge → contact | 1 × 12 | [`TrackKinematics`] |
//! | [`WHEEL_LOADS`] | contact → vehicle | 2 × 6 (left, right) | [`WheelLoad`] |
//! | [`RAIL_LOADS`] | contact → bridge | 2 × 9 (left, right) | [`RailLoad`] |
//! | [`WHEEL_LOAD_JACOBIAN`] | contact → (accelerators) | 2 × 18 | [`LoadJacobian`] |
//! | [`LOAD_JACOBIAN`] | contact → (the coupling's Jacobian scheme) | 30 × 25 | ∂(loads)/∂(kinematics), row-major |
//!
//! The port values of one exchange are the records of wheelset 0, then 1, …,
//! each record's fields in the order of its struct (for the two-wheel ports:
//! left wheel, then right wheel). This module only defines layouts; it has no
//! numerics.

use crate::ports::{Port, PortSpec};

pub mod monitor;

/// Wheelset kinematics at t_{n+1}, written by the vehicle.
pub const WHEELSET_KINEMATICS: &str = "wheelset_kinematics";
/// Track kinematics under each wheelset at t_{n+1}, written by the bridge.
pub const TRACK_KINEMATICS: &str = "track_kinematics";
/// Contact loads on each wheel, written by the contact node for the vehicle.
pub const WHEEL_LOADS: &str = "wheel_loads";
/// Contact loads on each rail with their application points, written by the
/// contact node for the bridge.
pub const RAIL_LOADS: &str = "rail_loads";
/// Derivatives of each wheel's load with respect to the relative displacement
/// (optional output of the contact node).
pub const WHEEL_LOAD_JACOBIAN: &str = "wheel_load_jacobian";
/// Derivatives of each wheelset's loads (its records of [`WHEEL_LOADS`] and
/// [`RAIL_LOADS`]) with respect to its kinematics (its records of
/// [`WHEELSET_KINEMATICS`] and [`TRACK_KINEMATICS`]) — an optional output of
/// the contact node, for the Jacobian-informed coupling: per wheelset a
/// [`LOAD_JACOBIAN_ROWS`] × [`LOAD_JACOBIAN_COLUMNS`] block, row-major.
pub const LOAD_JACOBIAN: &str = "load_jacobian";
/// Rows of a wheelset's block of [`LOAD_JACOBIAN`]: its two [`WheelLoad`]s
/// (left, right), then its two [`RailLoad`]s.
pub const LOAD_JACOBIAN_ROWS: usize = 2 * WheelLoad::LEN + 2 * RailLoad::LEN;
/// Columns of a wheelset's block of [`LOAD_JACOBIAN`]: its
/// [`WheelsetKinematics`], then its [`TrackKinematics`].
pub const LOAD_JACOBIAN_COLUMNS: usize = WheelsetKinematics::LEN + TrackKinematics::LEN;

/// A record of a railway port: a fixed number of `f64` in a fixed order.
pub trait Record: Sized {
    /// Number of values of one record.
    const LEN: usize;
    /// Appends the record's values to `out`, in layout order.
    fn write(&self, out: &mut Vec<f64>);
    /// Reads a record from exactly [`Record::LEN`] values.
    fn read(values: &[f64]) -> Self;
}

/// A port's values do not have the layout its readers expect.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LayoutError {
    /// The inputs of an exchange lack the port.
    #[error("missing input port `{port}` ({records} records of {len} values)")]
    Missing {
        /// The port.
        port: String,
        /// Records expected.
        records: usize,
        /// Values per record.
        len: usize,
    },
    /// The port carries a number of values that is not `records × LEN`.
    #[error("port `{port}` carries {got} values, expected {expected} ({records} records of {len})")]
    Length {
        /// The port.
        port: String,
        /// Values received.
        got: usize,
        /// Values expected.
        expected: usize,
        /// Records expected.
        records: usize,
        /// Values per record.
        len: usize,
    },
    /// A value is NaN or infinite.
    #[error("port `{port}`: value {index} (record {record}) is not finite: {value}")]
    NotFinite {
        /// The port.
        port: String,
        /// Index of the value in the port.
        index: usize,
        /// Index of the record.
        record: usize,
        /// The value.
        value: f64,
    },
}

/// The declaration of port `name` holding `records` records of `R`.
pub fn spec<R: Record>(name: &str, records: usize) -> PortSpec {
    PortSpec {
        name: name.to_string(),
        len: u32::try_from(records * R::LEN).expect("port length fits in u32"),
    }
}

/// The values of `records`, in layout order.
pub fn pack<R: Record>(records: &[R]) -> Vec<f64> {
    let mut out = Vec::with_capacity(records.len() * R::LEN);
    for r in records {
        r.write(&mut out);
    }
    out
}

/// Reads `records` records of `R` from the values of port `port`, checking the
/// length and that every value is finite.
pub fn unpack<R: Record>(
    port: &str,
    values: &[f64],
    records: usize,
) -> Result<Vec<R>, LayoutError> {
    let expected = records * R::LEN;
    if values.len() != expected {
        return Err(LayoutError::Length {
            port: port.to_string(),
            got: values.len(),
            expected,
            records,
            len: R::LEN,
        });
    }
    if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(LayoutError::NotFinite {
            port: port.to_string(),
            index,
            record: index / R::LEN,
            value,
        });
    }
    Ok(values.chunks_exact(R::LEN).map(R::read).collect())
}

/// Reads `records` records of `R` from port `name` of an exchange's inputs
/// (see [`unpack`]).
pub fn read<R: Record>(inputs: &[Port], name: &str, records: usize) -> Result<Vec<R>, LayoutError> {
    let port = crate::ports::find(inputs, name).ok_or_else(|| LayoutError::Missing {
        port: name.to_string(),
        records,
        len: R::LEN,
    })?;
    unpack(name, &port.values, records)
}

fn put(out: &mut Vec<f64>, v: &[f64]) {
    out.extend_from_slice(v);
}

fn v3(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

/// Kinematics of one wheelset (13 values).
///
/// The wheelset's body frame has its y axis along the axle, to the left, so a
/// wheelset rolling forward spins with ω ≈ (0, V/r₀, 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelsetKinematics {
    /// Position of the wheelset centre (m): values 0–2.
    pub position_m: [f64; 3],
    /// Unit quaternion body → world, (w, x, y, z): values 3–6.
    pub orientation: [f64; 4],
    /// Velocity of the centre (m/s): values 7–9.
    pub velocity_m_s: [f64; 3],
    /// Angular velocity, world components (rad/s): values 10–12.
    pub angular_velocity_rad_s: [f64; 3],
}

impl Record for WheelsetKinematics {
    const LEN: usize = 13;
    fn write(&self, out: &mut Vec<f64>) {
        put(out, &self.position_m);
        put(out, &self.orientation);
        put(out, &self.velocity_m_s);
        put(out, &self.angular_velocity_rad_s);
    }
    fn read(v: &[f64]) -> Self {
        Self {
            position_m: v3(&v[0..3]),
            orientation: [v[3], v[4], v[5], v[6]],
            velocity_m_s: v3(&v[7..10]),
            angular_velocity_rad_s: v3(&v[10..13]),
        }
    }
}

/// Kinematics of the track under one wheelset (12 values): the track point of
/// eq. (7) (mid-way between the rail tops) of the deck section at the
/// wheelset's station, relative to its undeformed position. All zero where the
/// track is rigid ground (off the deck).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackKinematics {
    /// Displacement of the track point (m): values 0–2.
    pub displacement_m: [f64; 3],
    /// Small rotation vector of the section (rad): values 3–5 (x: roll).
    pub rotation_rad: [f64; 3],
    /// Velocity of the track point (m/s): values 6–8.
    pub velocity_m_s: [f64; 3],
    /// Angular velocity of the section (rad/s): values 9–11.
    pub angular_velocity_rad_s: [f64; 3],
}

impl Record for TrackKinematics {
    const LEN: usize = 12;
    fn write(&self, out: &mut Vec<f64>) {
        put(out, &self.displacement_m);
        put(out, &self.rotation_rad);
        put(out, &self.velocity_m_s);
        put(out, &self.angular_velocity_rad_s);
    }
    fn read(v: &[f64]) -> Self {
        Self {
            displacement_m: v3(&v[0..3]),
            rotation_rad: v3(&v[3..6]),
            velocity_m_s: v3(&v[6..9]),
            angular_velocity_rad_s: v3(&v[9..12]),
        }
    }
}

/// The contact load on one wheel, as the vehicle applies it (6 values).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelLoad {
    /// Force on the wheel (N): values 0–2.
    pub force_n: [f64; 3],
    /// Moment on the wheelset about its centre (N m): values 3–5 (includes
    /// the moment of the force and the spin moment M_z).
    pub moment_n_m: [f64; 3],
}

impl Record for WheelLoad {
    const LEN: usize = 6;
    fn write(&self, out: &mut Vec<f64>) {
        put(out, &self.force_n);
        put(out, &self.moment_n_m);
    }
    fn read(v: &[f64]) -> Self {
        Self {
            force_n: v3(&v[0..3]),
            moment_n_m: v3(&v[3..6]),
        }
    }
}

/// The contact load on one rail, as the bridge applies it (9 values).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RailLoad {
    /// Contact point, world position (m): values 0–2. Its x is the wheelset's
    /// x; the bridge takes the deck station of the wheelset from it.
    pub point_m: [f64; 3],
    /// Force on the rail (N): values 3–5 (minus the force on the wheel).
    pub force_n: [f64; 3],
    /// Moment on the rail about `point_m` (N m): values 6–8 (minus the spin moment).
    pub moment_n_m: [f64; 3],
}

impl Record for RailLoad {
    const LEN: usize = 9;
    fn write(&self, out: &mut Vec<f64>) {
        put(out, &self.point_m);
        put(out, &self.force_n);
        put(out, &self.moment_n_m);
    }
    fn read(v: &[f64]) -> Self {
        Self {
            point_m: v3(&v[0..3]),
            force_n: v3(&v[3..6]),
            moment_n_m: v3(&v[6..9]),
        }
    }
}

/// Derivatives of one wheel's [`WheelLoad`] with respect to the wheelset's
/// displacement relative to the track: 6 rows (fx, fy, fz, mx, my, mz) × 3
/// columns (lateral m, vertical m, roll rad), row-major (18 values).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadJacobian {
    /// ∂[f; m]/∂[y, z, φ].
    pub rows: [[f64; 3]; 6],
}

impl Record for LoadJacobian {
    const LEN: usize = 18;
    fn write(&self, out: &mut Vec<f64>) {
        for r in &self.rows {
            put(out, r);
        }
    }
    fn read(v: &[f64]) -> Self {
        let mut rows = [[0.0; 3]; 6];
        for (i, r) in rows.iter_mut().enumerate() {
            *r = v3(&v[3 * i..3 * i + 3]);
        }
        Self { rows }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 + 0.5).collect()
    }

    fn round_trip<R: Record + PartialEq + std::fmt::Debug>() {
        let values = ramp(3 * R::LEN);
        let records: Vec<R> = unpack("p", &values, 3).unwrap();
        assert_eq!(pack(&records), values, "pack ∘ unpack is the identity");
        assert_eq!(spec::<R>("p", 3).len as usize, 3 * R::LEN);
    }

    #[test]
    fn every_layout_round_trips() {
        round_trip::<WheelsetKinematics>();
        round_trip::<TrackKinematics>();
        round_trip::<WheelLoad>();
        round_trip::<RailLoad>();
        round_trip::<LoadJacobian>();
    }

    #[test]
    fn field_positions_are_as_documented() {
        let w = WheelsetKinematics::read(&ramp(13));
        assert_eq!(w.orientation[0], 3.5, "quaternion w is value 3");
        assert_eq!(w.angular_velocity_rad_s[2], 12.5);
        let r = RailLoad::read(&ramp(9));
        assert_eq!(r.force_n[0], 3.5, "force starts at value 3");
    }

    #[test]
    fn bad_lengths_and_values_are_named() {
        let e = unpack::<WheelLoad>("wheel_loads", &[0.0; 7], 1).unwrap_err();
        assert!(e.to_string().contains("wheel_loads") && e.to_string().contains("expected 6"));
        let mut v = vec![0.0; 12];
        v[8] = f64::NAN;
        let e = unpack::<WheelLoad>("wheel_loads", &v, 2).unwrap_err();
        assert!(matches!(
            e,
            LayoutError::NotFinite {
                index: 8,
                record: 1,
                ..
            }
        ));
        assert!(e.to_string().contains("value 8 (record 1)"));
        let e = read::<WheelLoad>(&[], "wheel_loads", 2).unwrap_err();
        assert_eq!(
            e.to_string(),
            "missing input port `wheel_loads` (2 records of 6 values)"
        );
    }
}
