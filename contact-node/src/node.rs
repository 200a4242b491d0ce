//! The contact node: the protocol adapter of the contact library
//! (`schemas/WIRE.md` §6, §7b, §7c), free of I/O.
//!
//! [`ContactParticipant`] implements [`Participant`]: in every coupling
//! iteration (stage 1 of the serial-implicit scheme) it reads the kinematics
//! of every wheelset (from the vehicle) and of the track under it (from the
//! bridge) and returns the wheel–rail contact loads of section 3.3 of the seed
//! paper — geometry table → Hertz → creepages eq. (8) → tangential law
//! (FASTSIM) → resultants eqs. (9)–(10) — by [`ContactModel::evaluate`].
//!
//! # Ports (n_w = `wheelsets`)
//!
//! | direction | port | values |
//! |---|---|---|
//! | reads | `wheelset_kinematics` | n_w × 13 ([`WheelsetKinematics`]) |
//! | reads | `track_kinematics` | n_w × 12 ([`TrackKinematics`]) |
//! | writes | `wheel_loads` | n_w × 2 × 6 ([`WheelLoad`]: left, right) |
//! | writes | `rail_loads` | n_w × 2 × 9 ([`RailLoad`]: left, right) |
//! | writes, if `jacobian = true` | `wheel_load_jacobian` | n_w × 2 × 18 ([`LoadJacobian`]) |
//! | writes, if `load_jacobian = true` | `load_jacobian` | n_w × 30 × 25 ([`ContactParticipant::load_jacobian`]) |
//!
//! * `wheel_loads`: the force on the wheel and the moment on the wheelset
//!   about its centre (moment of the contact force plus the spin moment M_z
//!   about the contact normal, eq. (10)), world axes.
//! * `rail_loads`: the contact point (x = the wheelset's x plus the library's
//!   contact-point x, the lead x_c of a yawed wheel, see [`crate::geometry`],
//!   "Yaw"), the force on the rail (= − force on the wheel) and the moment on
//!   the rail about the contact point (= − spin moment). A wheel with two
//!   loaded points (`contact_points = "two_point"`) gives one record: the
//!   normal-force-weighted point c = Σ N_i c_i / Σ N_i, the force −Σ f_i and
//!   the moment about c, Σ [(c_i − c) × (−f_i) − M_z,i e_z,i], statically
//!   equivalent to both points' loads ([`crate::wheel`], "Two-point
//!   contact").
//! * `wheel_load_jacobian`: [`ContactModel::evaluate_with_jacobian`] —
//!   ∂[force; moment on the wheelset]/∂[lateral, vertical, roll] of the
//!   wheelset relative to the track (central differences, 1e-7 m / 1e-7 rad),
//!   rows fx, fy, fz, mx, my, mz, row-major.
//! * `load_jacobian`: per wheelset, the derivative of its 30 load values (its
//!   two `wheel_loads` records, then its two `rail_loads` records) with
//!   respect to its 25 kinematic values (its `wheelset_kinematics` record,
//!   then its `track_kinematics` record), row-major, by forward differences
//!   ([`ContactParticipant::load_jacobian`]): what the coupling's Jacobian
//!   scheme (`acceleration = { kind = "jacobian" }`) takes Newton steps with.
//!   It is evaluated at the first coupling iteration of the initialization
//!   and of every `load_jacobian_every_steps`-th step (19 more evaluations
//!   of each wheelset); at every other exchange the port is all zeros, which
//!   means "not evaluated: the last one holds". The outputs stay a pure
//!   function of the inputs and of the exchange's step and iteration.
//!
//! # Axes
//!
//! World axes (WIRE.md §7b) and the library's track axes coincide: x along
//! the track in the direction of travel, y left, z up, z = 0 at the nominal
//! rail-top level. Each wheelset record becomes the library's
//! [`WheelsetState`] by [`WheelsetState::from_world`] (lateral = y, vertical =
//! z of the centre, V = vₓ, which must exceed 0.001 m/s; roll, yaw, spin and
//! their rates from the quaternion and the world angular velocity), each
//! track record its [`TrackSectionState`] by [`TrackSectionState::from_world`]
//! (lateral and vertical displacement, roll θ_x and their rates); the
//! derivation and what is neglected (the track's longitudinal motion, the
//! section's pitch and yaw) are in [`crate::wheel`], "From a world pose". The
//! geometry table is computed at zero yaw; the wheelset's yaw moves the
//! contact point (lead x_c), the touching height and the contact angle by a
//! local search on the profiles and enters the creepages (see
//! [`crate::geometry`], "Yaw").
//!
//! # Parameters ([`ContactNodeConfig`], `Configure.parameters_toml`)
//!
//! Self-contained: the profiles travel as text. The keys of `[profiles]`,
//! `[table]` and `[material]` are those of the `railbridge contact` case files
//! ([`crate::config`]). Δt and α come from the setup and are not used (the
//! node is stateless).
//!
//! ```toml
//! wheelsets = 4                     # n_w: records per port (the vehicle's wheelsets)
//! jacobian = false                  # optional: also write `wheel_load_jacobian`
//! load_jacobian = false             # optional: also write `load_jacobian`
//! load_jacobian_every_steps = 1     # optional: evaluate it at the first iteration of every this many steps
//! contact_damping_n_s_per_m = 0.0   # optional: c of N = C δ^{3/2} + c δ̇, N s/m
//! traction_bound = "elliptic"       # optional: FASTSIM traction bound, "elliptic" or "parabolic"
//! grid = { strips = 20, elements = 20 }  # optional: FASTSIM grid (1–2000 each)
//! tangential_law = "fastsim"        # optional: "fastsim" (default), "polach" or "exact" (crate::tangential)
//! contact_points = "single"         # optional: "single" (default) or "two_point" (crate::wheel, "Two-point contact")
//!
//! [irregularities]                  # optional: track irregularities at the contact (crate::irregularity)
//! x_m = [0.0, 0.5, 1.0]             # track positions (world x), m, strictly increasing
//! alignment_m = [0.0, 1.0e-3, 0.0]  # optional each (absent: zero), one sample per position:
//! level_m = [0.0, -2.0e-3, 0.0]     #   centre-line lateral (left +) and vertical (up +) displacement,
//! cross_level_m = [0.0, 0.5e-3, 0.0] #  left rail top minus right rail top,
//! gauge_m = [0.0, 1.0e-3, 0.0]      #   gauge minus the nominal gauge; zero outside x_m
//!
//! [profiles]
//! rail_cant_rad = 0.0               # rail inclination, rad (0.025 = 1:40; 0: file already canted)
//! gauge_mm = 1435.0                 # track gauge, mm, measured gauge_depth_mm below the rail top
//! flange_back_mm = 1360.0           # flange-back distance, mm
//! wheel_radius_mm = 460.0           # nominal rolling radius at the wheel-profile origin, mm
//! flange_back_position_mm = -70.0   # optional: flange back in wheel-profile coordinates, mm
//! gauge_depth_mm = 14.0             # optional, mm
//!
//! [profiles.wheel]                  # the wheel profile file, as text
//! name = "MBench_S1002_v3.prw"      # the file's name (for messages)
//! format = "simpack"                # "simpack" (.prw/.prr) or "csv" (y_mm,z_mm, canonical form)
//! text = """
//! ...the whole text of the file...
//! """
//!
//! [profiles.rail]                   # the rail profile file, as text
//! name = "MBench_UIC60_v3.prr"
//! format = "simpack"
//! text = """
//! ...the whole text of the file...
//! """
//!
//! [table]                           # optional: the geometry lookup table (these are the defaults)
//! lateral_shift_mm = { from = -12.0, to = 12.0, step = 0.1 }  # rows; outside = derailment error
//! roll = "free"                     # "free": both wheels touch; "zero": axle held level
//! two_point_gap_mm = 0.1            # a second gap minimum below this is two-point contact, mm
//! jump_mm = 2.0                     # a contact-point move larger than this is a tread→flange jump, mm
//! flange_angle_rad = 0.35           # contact angle from which a wheel counts as in flange contact
//!
//! [material]
//! shear_modulus_pa = 82.0e9         # G of wheel and rail, Pa
//! poisson_ratio = 0.28              # ν
//! friction = 0.3                    # Coulomb friction coefficient μ
//! ```
//!
//! # Checks and configuration
//!
//! [`Participant::check`] (what `railbridge validate` runs, in milliseconds)
//! reads both profiles and places them on the track, checks the material,
//! friction, damping, FASTSIM grid and table options, the irregularity
//! samples ([`IrregularitySamples::check`]) and `wheelsets` ≥ 1, and builds
//! no table ([`ContactNodeConfig::check`]). `configure` builds the
//! geometry table and the Hertz shapes once ([`ContactNodeConfig::build_model`]).
//! The facts a run plans with come from the same parameters without the
//! table: [`ContactNodeConfig::static_axle_height_m`] and
//! [`ContactNodeConfig::flange_onsets`].
//!
//! # State
//!
//! None (`State = ()`): the loads are a pure function of the inputs of the
//! exchange; the host keeps the order of the commands. `initialize` evaluates
//! the loads of the kinematics at t₀ like any iteration.
//!
//! # Monitors (in this order)
//!
//! Per wheelset i (1-based) and wheel (left, right): `ws{i}_{left|right}_q_n`
//! — the vertical force Q on the wheel (world z, N) — and
//! `ws{i}_{left|right}_y_n` — the lateral force Y on the wheel (world y,
//! left positive, N); then `max_y_over_q` — the largest |Y|/Q over the wheels
//! with Q > 0 (0 if none) —, `flange_contact_wheels` — the number of wheels
//! with a loaded contact point whose contact angle is ≥
//! `table.flange_angle_rad` — and `two_point_wheels` — with one point per
//! wheel, the number of wheels in contact at a table position flagged as
//! two-point contact; with `contact_points = "two_point"`, the number of
//! wheels evaluated with two loaded points. The names are those of
//! [`Monitor`].
//!
//! # Irregularities
//!
//! With `irregularities`, each exchange reads the samples at each wheelset's
//! world x (port `wheelset_kinematics`) and evaluates each wheel against its
//! rail moved by them ([`ContactModel::evaluate_on_rails`]; conventions and
//! limits in [`crate::irregularity`]). The orchestrator fills the table from
//! the irregularities it generates; the node only applies them (a pure
//! function of x: the node stays stateless).
//!
//! # Errors
//!
//! A bad parameter names its key; a port of the wrong length or with a NaN
//! names the port and the value; a derailed wheelset (outside the table),
//! V ≤ 0 or an axle turned along the track names the wheelset (1-based) and
//! the value.

use crate::config::{GridConfig, MaterialConfig, ProfileText, ProfilesConfig, TableSettings};
use crate::error::ContactError;
use crate::fastsim::TractionBound;
use crate::geometry::{GeometryTable, ProfilePair, Side, TableConfig};
use crate::irregularity::{IrregularitySamples, TrackIrregularities};
use crate::tangential::TangentialLawName;
use crate::wheel::{
    ContactModel, ContactParameters, ContactPoints, TrackSectionState, WheelLoads, WheelsetState,
};
use railbridge_schemas::node_to_orchestrator::{Interface, Outputs};
use railbridge_schemas::participant::{At, Participant, ParticipantError, Setup};
use railbridge_schemas::ports::{Port, PortSpec};
use railbridge_schemas::railway::monitor::{Monitor, Wheel};
use railbridge_schemas::railway::{
    self, LoadJacobian, RailLoad, Record, TrackKinematics, WheelLoad, WheelsetKinematics,
};
use serde::{Deserialize, Serialize};

/// The node kind.
pub const KIND: &str = "contact";

fn one() -> u64 {
    1
}

/// The contact node's parameters (see the module docs for a TOML example).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactNodeConfig {
    /// Number of wheelsets n_w (≥ 1): records per port.
    pub wheelsets: usize,
    /// Also write `wheel_load_jacobian` (default false).
    #[serde(default)]
    pub jacobian: bool,
    /// Also write `load_jacobian`, ∂(loads)/∂(kinematics) of every
    /// wheelset (default false; see [`ContactParticipant::load_jacobian`]).
    #[serde(default)]
    pub load_jacobian: bool,
    /// Evaluate `load_jacobian` at the first coupling iteration of every
    /// this many steps (and of the initialization); at every other exchange
    /// the port is all zeros: "not evaluated, the last one holds" (default 1).
    #[serde(default = "one")]
    pub load_jacobian_every_steps: u64,
    /// Contact damping c of N = C δ^{3/2} + c δ̇, N s/m (default 0).
    #[serde(default)]
    pub contact_damping_n_s_per_m: f64,
    /// FASTSIM traction bound (default elliptic).
    #[serde(default)]
    pub traction_bound: TractionBound,
    /// FASTSIM grid (default 20 × 20).
    #[serde(default)]
    pub grid: GridConfig,
    /// The tangential law (default FASTSIM, [`crate::tangential`]).
    #[serde(default)]
    pub tangential_law: TangentialLawName,
    /// Profiles (as text) and their placement on the track.
    pub profiles: ProfilesConfig<ProfileText>,
    /// The geometry lookup table (defaults: −12 to 12 mm by 0.1 mm, free roll).
    #[serde(default)]
    pub table: TableSettings,
    /// Material and friction.
    pub material: MaterialConfig,
    /// Contact points per wheel: `"single"` (default) or `"two_point"`
    /// ([`crate::wheel`], "Two-point contact").
    #[serde(default)]
    pub contact_points: ContactPoints,
    /// Track irregularities applied at the contact, sampled along the track
    /// ([`crate::irregularity`]; default none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub irregularities: Option<IrregularitySamples>,
}

/// What a contact model is built from, checked: everything but the
/// geometry table ([`ContactNodeConfig::check`]).
#[derive(Debug, Clone)]
pub struct ModelParts {
    /// The profiles, read and placed on the track.
    pub pair: ProfilePair,
    /// The options of the geometry table.
    pub table: TableConfig,
    /// Material, friction, damping and tangential law.
    pub parameters: ContactParameters,
    /// Contact points per wheel.
    pub contact_points: ContactPoints,
    /// The track irregularities, checked (`None`: none).
    pub irregularities: Option<TrackIrregularities>,
}

/// A problem of the table's rows (building or solving them), under the key `table`.
/// The shift step of [`ContactNodeConfig::flange_angle_rad`]'s scan, m.
pub const FLANGE_ANGLE_SCAN_STEP_M: f64 = 0.5e-3;

fn table_error(e: ContactError) -> ContactError {
    ContactError::config("table", e.to_string())
}

impl ContactNodeConfig {
    /// The cheap checks (module docs, "Checks and configuration"): reads both
    /// profiles and places them on the track, checks every number; builds no
    /// table; returns what the model is built from. Errors name the key
    /// (`material.friction`, `profiles.gauge_mm`, …).
    pub fn check(&self) -> Result<ModelParts, ContactError> {
        if self.wheelsets == 0 {
            return Err(ContactError::config(
                "wheelsets",
                "expected at least 1 wheelset",
            ));
        }
        if self.load_jacobian_every_steps == 0 {
            return Err(ContactError::config(
                "load_jacobian_every_steps",
                "expected at least 1 step",
            ));
        }
        let mut parameters = self.material.parameters(
            self.contact_damping_n_s_per_m,
            self.grid,
            self.traction_bound,
        )?;
        parameters.tangential = self
            .tangential_law
            .config(self.grid.fastsim(self.traction_bound));
        let table = self.table.table_config()?;
        let pair = self.profiles.pair()?;
        let irregularities = self
            .irregularities
            .as_ref()
            .map(IrregularitySamples::check)
            .transpose()?;
        Ok(ModelParts {
            pair,
            table,
            parameters,
            contact_points: self.contact_points,
            irregularities,
        })
    }

    /// Builds the contact model: [`ContactNodeConfig::check`], then the
    /// geometry table and the Hertz shapes of its rows.
    pub fn build_model(&self) -> Result<ContactModel, ContactError> {
        let parts = self.check()?;
        let table = GeometryTable::build(&parts.pair, parts.table).map_err(table_error)?;
        Ok(ContactModel::new(table, parts.parameters)?.with_contact_points(parts.contact_points))
    }

    /// The axle height h*(Q), m, at which a centred, level wheelset at rest
    /// carries the vertical load `q_n` (N) on each wheel: the value of
    /// [`ContactModel::static_axle_height_m`] of [`ContactNodeConfig::build_model`],
    /// bit for bit, from the table rows around zero shift only
    /// ([`crate::wheel::static_axle_height_m`]).
    pub fn static_axle_height_m(&self, q_n: f64) -> Result<f64, ContactError> {
        self.check()?.static_axle_height_m(q_n)
    }

    /// The steepest contact angle either wheel reaches over the table's range
    /// of lateral shifts, rad: the flange angle γ of the profile pair that
    /// Nadal's limit of Y/Q is taken for (`railbridge_contact::limits`). A scan
    /// every [`FLANGE_ANGLE_SCAN_STEP_M`] (a few dozen geometry rows, no table).
    pub fn flange_angle_rad(&self) -> Result<f64, ContactError> {
        self.check()?.flange_angle_rad()
    }

    /// The lateral shifts (m; left positive, right negative) at which the
    /// left and the right wheel reach `table.flange_angle_rad`, `None` where
    /// the table's range does not reach it: a search on the shift
    /// ([`ProfilePair::flange_onset`], a few dozen geometry rows), within one
    /// table step of [`GeometryTable::flange_onset`] of the node's table.
    pub fn flange_onsets(&self) -> Result<(Option<f64>, Option<f64>), ContactError> {
        self.check()?.flange_onsets()
    }
}

/// What the planning asks of a checked configuration: each of these reads
/// no file and builds no table, so a plan checks the configuration once
/// ([`ContactNodeConfig::check`]) and asks them all of its parts.
impl ModelParts {
    /// [`ContactNodeConfig::static_axle_height_m`].
    pub fn static_axle_height_m(&self, q_n: f64) -> Result<f64, ContactError> {
        crate::wheel::static_axle_height_m(
            &self.pair,
            &self.table,
            &self.parameters.material,
            q_n,
            self.contact_points,
        )
    }

    /// [`ContactNodeConfig::flange_angle_rad`].
    pub fn flange_angle_rad(&self) -> Result<f64, ContactError> {
        let rows = self.table.row_count().map_err(table_error)?;
        let (first, last) = (self.table.shift(0), self.table.shift(rows - 1));
        let steps = ((last - first) / FLANGE_ANGLE_SCAN_STEP_M).ceil().max(1.0) as usize;
        let mut steepest: f64 = 0.0;
        for i in 0..=steps {
            let shift = (first + i as f64 * FLANGE_ANGLE_SCAN_STEP_M).min(last);
            let row = self.pair.row(shift, &self.table).map_err(table_error)?;
            for side in [Side::Left, Side::Right] {
                steepest = steepest.max(row.wheel(side).contact_angle_rad.abs());
            }
        }
        Ok(steepest)
    }

    /// [`ContactNodeConfig::flange_onsets`].
    pub fn flange_onsets(&self) -> Result<(Option<f64>, Option<f64>), ContactError> {
        let onset = |side| {
            self.pair
                .flange_onset(side, &self.table)
                .map_err(table_error)
        };
        Ok((onset(Side::Left)?, onset(Side::Right)?))
    }
}

/// The port records of one wheel's loads: (wheel load, rail load), with the
/// wheelset centre's world x `x_m`.
pub fn port_records(loads: &WheelLoads, x_m: f64) -> (WheelLoad, RailLoad) {
    let c = loads.contact_point_m;
    (
        WheelLoad {
            force_n: loads.force_on_wheel_n,
            moment_n_m: loads.moment_on_wheelset_n_m,
        },
        RailLoad {
            point_m: [x_m + c[0], c[1], c[2]],
            force_n: loads.force_on_rail_n,
            moment_n_m: loads.moment_on_rail_n_m,
        },
    )
}

/// The monitors for `wheelsets` wheelsets, in output order (module docs).
pub fn monitors(wheelsets: usize) -> Vec<Monitor> {
    let mut out = Vec::with_capacity(4 * wheelsets + 3);
    for wheelset in 1..=wheelsets {
        for wheel in Wheel::BOTH {
            out.push(Monitor::WheelVerticalForce { wheelset, wheel });
            out.push(Monitor::WheelLateralForce { wheelset, wheel });
        }
    }
    out.extend([
        Monitor::MaxYOverQ,
        Monitor::FlangeContactWheels,
        Monitor::TwoPointWheels,
    ]);
    out
}

/// The contact node's participant (stateless; see the module docs).
#[derive(Debug, Clone)]
pub struct ContactParticipant {
    model: ContactModel,
    wheelsets: usize,
    jacobian: bool,
    load_jacobian: bool,
    load_jacobian_every_steps: u64,
    irregularities: Option<TrackIrregularities>,
}

/// The columns of a wheelset's `load_jacobian` block the loads depend on:
/// every value of the wheelset's kinematics and, of the track's, the lateral
/// and vertical displacement, the roll and their rates (the contact neglects
/// the rest of the section's motion: [`TrackSectionState::from_world`]).
/// The other columns are zero.
const LOAD_JACOBIAN_INPUTS: [usize; 19] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, // wheelset: x, q, v, ω
    14, 15, 16, 20, 21, 22, // track: u_y, u_z, θ_x, v_y, v_z, ω_x
];

impl ContactParticipant {
    /// The contact model.
    pub fn model(&self) -> &ContactModel {
        &self.model
    }

    /// Whether the exchange `at` evaluates `load_jacobian` (module docs).
    fn evaluates_load_jacobian(&self, at: At) -> bool {
        at.iteration <= 1 && at.step.is_multiple_of(self.load_jacobian_every_steps)
    }

    /// The loads (and monitors) of one exchange; `load_jacobian` evaluated
    /// if `derivative` (else all zeros).
    fn outputs(&self, inputs: &[Port], derivative: bool) -> Result<Outputs, ParticipantError> {
        let n = self.wheelsets;
        let layout = |e: railway::LayoutError| ParticipantError::new(e.to_string());
        let ws = railway::read::<WheelsetKinematics>(inputs, railway::WHEELSET_KINEMATICS, n)
            .map_err(layout)?;
        let tr = railway::read::<TrackKinematics>(inputs, railway::TRACK_KINEMATICS, n)
            .map_err(layout)?;
        let table = self.model.table().config();
        let mut wheel = Vec::with_capacity(2 * n);
        let mut rail = Vec::with_capacity(2 * n);
        let mut jac = Vec::with_capacity(if self.jacobian { 2 * n } else { 0 });
        let mut monitors = Vec::with_capacity(4 * n + 3);
        let (mut max_yq, mut flange, mut two_point) = (0.0f64, 0usize, 0usize);
        for (i, (wk, tk)) in ws.iter().zip(&tr).enumerate() {
            let name = |e: ContactError| {
                ParticipantError::new(format!("wheelset {} (of {n}): {e}", i + 1))
            };
            let state = WheelsetState::from_world(wk).map_err(name)?;
            let track = TrackSectionState::from_world(tk);
            // The rails under the wheelset, moved by the irregularities at its x.
            let rails = self.rails_at(wk);
            let loads = if self.jacobian {
                let (l, j) = match &rails {
                    Some(r) => self
                        .model
                        .evaluate_with_jacobian_on_rails(&state, &track, r),
                    None => self.model.evaluate_with_jacobian(&state, &track),
                }
                .map_err(name)?;
                jac.extend(j.map(|rows| LoadJacobian { rows }));
                l
            } else {
                match &rails {
                    Some(r) => self.model.evaluate_on_rails(&state, &track, r),
                    None => self.model.evaluate(&state, &track),
                }
                .map_err(name)?
            };
            for l in &loads {
                let (w, r) = port_records(l, wk.position_m[0]);
                let (q, y) = (w.force_n[2], w.force_n[1]);
                monitors.push(q);
                monitors.push(y);
                if q > 0.0 {
                    max_yq = max_yq.max(y.abs() / q);
                }
                if l.loaded_points()
                    .any(|p| table.is_flange(p.contact_angle_rad))
                {
                    flange += 1;
                }
                if l.in_contact && l.two_point {
                    two_point += 1;
                }
                wheel.push(w);
                rail.push(r);
            }
        }
        monitors.extend([max_yq, flange as f64, two_point as f64]);
        let mut outputs = vec![
            Port::new(railway::WHEEL_LOADS, railway::pack(&wheel)),
            Port::new(railway::RAIL_LOADS, railway::pack(&rail)),
        ];
        if self.jacobian {
            outputs.push(Port::new(railway::WHEEL_LOAD_JACOBIAN, railway::pack(&jac)));
        }
        if self.load_jacobian {
            let len = n * railway::LOAD_JACOBIAN_ROWS * railway::LOAD_JACOBIAN_COLUMNS;
            let mut values = Vec::with_capacity(len);
            for (i, (wk, tk)) in ws.iter().zip(&tr).enumerate().filter(|_| derivative) {
                self.load_jacobian(wk, tk, &mut values).map_err(|e| {
                    ParticipantError::new(format!(
                        "wheelset {} (of {n}), load_jacobian: {e}",
                        i + 1
                    ))
                })?;
            }
            values.resize(len, 0.0);
            outputs.push(Port::new(railway::LOAD_JACOBIAN, values));
        }
        Ok(Outputs { outputs, monitors })
    }

    /// The rails under a wheelset, moved by the irregularities at its x.
    fn rails_at(&self, wk: &WheelsetKinematics) -> Option<crate::irregularity::RailOffsets> {
        self.irregularities
            .as_ref()
            .map(|irr| irr.at(wk.position_m[0]))
    }

    /// One wheelset's block of the output ports, in the rows of
    /// `load_jacobian`: its two wheel loads, then its two rail loads.
    fn block(
        &self,
        wk: &WheelsetKinematics,
        tk: &TrackKinematics,
        out: &mut Vec<f64>,
    ) -> Result<(), ContactError> {
        let state = WheelsetState::from_world(wk)?;
        let track = TrackSectionState::from_world(tk);
        let loads = match &self.rails_at(wk) {
            Some(r) => self.model.evaluate_on_rails(&state, &track, r),
            None => self.model.evaluate(&state, &track),
        }?;
        let records = loads.map(|l| port_records(&l, wk.position_m[0]));
        records.iter().for_each(|(w, _)| w.write(out));
        records.iter().for_each(|(_, r)| r.write(out));
        Ok(())
    }

    /// Appends one wheelset's block of `load_jacobian`: ∂(its wheel and rail
    /// loads, [`railway::LOAD_JACOBIAN_ROWS`])/∂(its wheelset and track
    /// kinematics, [`railway::LOAD_JACOBIAN_COLUMNS`]), row-major, by
    /// forward differences of the loads on each input value the loads depend
    /// on ([`LOAD_JACOBIAN_INPUTS`]; the others' columns are zero), with a
    /// step of 1e-7 × max(1, |value|) (backward where the forward point is
    /// outside the model, e.g. off the geometry table). The quaternion's
    /// columns are those of its raw components (the node normalizes it).
    pub fn load_jacobian(
        &self,
        wk: &WheelsetKinematics,
        tk: &TrackKinematics,
        out: &mut Vec<f64>,
    ) -> Result<(), ContactError> {
        const ROWS: usize = railway::LOAD_JACOBIAN_ROWS;
        const COLUMNS: usize = railway::LOAD_JACOBIAN_COLUMNS;
        let mut input = Vec::with_capacity(COLUMNS);
        wk.write(&mut input);
        tk.write(&mut input);
        let evaluate = |v: &[f64], out: &mut Vec<f64>| {
            let (w, t) = v.split_at(WheelsetKinematics::LEN);
            self.block(&WheelsetKinematics::read(w), &TrackKinematics::read(t), out)
        };
        let mut base = Vec::with_capacity(ROWS);
        evaluate(&input, &mut base)?;
        let start = out.len();
        out.resize(start + ROWS * COLUMNS, 0.0);
        let mut moved = Vec::with_capacity(ROWS);
        for &j in &LOAD_JACOBIAN_INPUTS {
            let h = 1e-7 * input[j].abs().max(1.0);
            let value = input[j];
            let mut step = h;
            input[j] = value + h;
            moved.clear();
            if evaluate(&input, &mut moved).is_err() {
                step = -h;
                input[j] = value - h;
                moved.clear();
                evaluate(&input, &mut moved)?;
            }
            input[j] = value;
            for (i, (m, b)) in moved.iter().zip(&base).enumerate() {
                out[start + i * COLUMNS + j] = (m - b) / step;
            }
        }
        Ok(())
    }
}

fn participant_error(e: ContactError) -> ParticipantError {
    ParticipantError::new(e.to_string())
}

impl Participant for ContactParticipant {
    const KIND: &'static str = KIND;
    type Config = ContactNodeConfig;
    type State = ();

    /// The contact keeps no state between steps: its snapshot is empty.
    fn save(&self, _: &()) -> Result<Vec<u8>, ParticipantError> {
        Ok(Vec::new())
    }

    fn restore(&self, bytes: &[u8]) -> Result<(), ParticipantError> {
        if bytes.is_empty() {
            Ok(())
        } else {
            Err(ParticipantError::new(
                "the checkpoint holds a state, but a contact node keeps none",
            ))
        }
    }

    fn check(config: &ContactNodeConfig) -> Result<(), ParticipantError> {
        config.check().map(|_| ()).map_err(participant_error)
    }

    fn configure(_: &Setup, config: ContactNodeConfig) -> Result<Self, ParticipantError> {
        let irregularities = config.check().map_err(participant_error)?.irregularities;
        Ok(Self {
            model: config.build_model().map_err(participant_error)?,
            wheelsets: config.wheelsets,
            jacobian: config.jacobian,
            load_jacobian: config.load_jacobian,
            load_jacobian_every_steps: config.load_jacobian_every_steps,
            irregularities,
        })
    }

    fn interface(&self) -> Interface {
        let n = self.wheelsets;
        let mut outputs = vec![
            railway::spec::<WheelLoad>(railway::WHEEL_LOADS, 2 * n),
            railway::spec::<RailLoad>(railway::RAIL_LOADS, 2 * n),
        ];
        if self.jacobian {
            outputs.push(railway::spec::<LoadJacobian>(
                railway::WHEEL_LOAD_JACOBIAN,
                2 * n,
            ));
        }
        if self.load_jacobian {
            outputs.push(PortSpec {
                name: railway::LOAD_JACOBIAN.into(),
                len: u32::try_from(
                    n * railway::LOAD_JACOBIAN_ROWS * railway::LOAD_JACOBIAN_COLUMNS,
                )
                .expect("port length fits in u32"),
            });
        }
        Interface {
            inputs: vec![
                railway::spec::<WheelsetKinematics>(railway::WHEELSET_KINEMATICS, n),
                railway::spec::<TrackKinematics>(railway::TRACK_KINEMATICS, n),
            ],
            outputs,
            monitors: monitors(n).iter().map(Monitor::to_string).collect(),
        }
    }

    /// The loads of the kinematics at t₀ (`load_jacobian` evaluated).
    fn initialize(&self, inputs: &[Port]) -> Result<((), Outputs), ParticipantError> {
        Ok(((), self.outputs(inputs, true)?))
    }

    /// The loads of the kinematics at t_{n+1} (`load_jacobian` evaluated).
    fn advance(
        &self,
        _committed: &(),
        _t_n: f64,
        inputs: &[Port],
        _trial: &mut (),
    ) -> Result<Outputs, ParticipantError> {
        self.outputs(inputs, true)
    }

    /// As [`Participant::initialize`], `load_jacobian` evaluated at the
    /// first iteration only.
    fn initialize_at(&self, at: At, inputs: &[Port]) -> Result<((), Outputs), ParticipantError> {
        Ok(((), self.outputs(inputs, self.evaluates_load_jacobian(at))?))
    }

    /// As [`Participant::advance`], `load_jacobian` evaluated at the first
    /// iteration of every `load_jacobian_every_steps` steps only.
    fn advance_at(
        &self,
        at: At,
        _committed: &(),
        _t_n: f64,
        inputs: &[Port],
        _trial: &mut (),
    ) -> Result<Outputs, ParticipantError> {
        self.outputs(inputs, self.evaluates_load_jacobian(at))
    }
}
