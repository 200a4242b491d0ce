//! # The bridge node: the FE bridge as a participant of a coupled run
//!
//! This module adapts the finite-element bridge ([`crate::fe`]) to the node
//! contract of `railbridge-schemas` ([`Participant`]); the lead's thin binary and
//! the orchestrator's in-process mode serve it. It does no I/O: the bridge file
//! arrives as text inside the parameters.
//!
//! ## Ports
//!
//! - reads `rail_loads`: n_w × 2 × [`RailLoad`] (per wheelset, left wheel then
//!   right wheel): the contact point in world axes, the force on the rail and
//!   the moment on the rail about the contact point;
//! - writes `track_kinematics`: n_w × [`TrackKinematics`]: the motion of the
//!   track point of eq. (7) under each wheelset.
//!
//! ## Axes
//!
//! The ports use world axes (`schemas/WIRE.md` §7b): x along the track in the
//! direction of travel, y left, z up, origin on the track centre line at the
//! nominal rail-top level. The deck must run along +x (`deck.direction`
//! parallel to [1, 0, 0], the default), so the deck frame of the FE model and
//! the world axes have the same orientation (Λ₀ = I) and every vector passes
//! through unchanged. Positions map as follows:
//!
//! - the deck station of a point is s = x − x₀, with x₀ = `deck.origin_m[0]`;
//! - the world frame is tied to the track: the track centre line (y = z = 0 of
//!   the world) is the bridge's track centre, at ρ̃_t = (0, `track.lateral_offset_m`,
//!   `track.vertical_offset_m`) from the deck axis (eq. (7)). A contact point
//!   p = (x, y, z) is therefore at the offset ρ = ρ̃_t + (0, y, z) from the deck
//!   axis, in the section frame. (`deck.origin_m[1..3]` place the deck in the
//!   bridge file's own drawing frame and do not enter the ports.)
//!
//! ## Loads
//!
//! Each wheel's [`RailLoad`] becomes a [`PointLoad`] at s = p.x − x₀ with the
//! offset ρ above, the force f and the moment m about p as given. The FE model
//! turns it into work-equivalent nodal loads F_e = Nᵀ [f; m + ρ × f] through the
//! element's own shape functions ([`crate::fe::kinematics`]). A wheel whose
//! station is off the deck (s < 0 or s > L) loads nothing: the track there is
//! rigid ground.
//!
//! ## Outputs
//!
//! Wheelset i is at the station s_i = (x_left + x_right)/2 − x₀ of its two
//! contact points. On the deck (0 ≤ s_i ≤ L) its record is, from the deck
//! section at s_i (cubic Hermite bending, linear axial and torsion shape
//! functions):
//!
//! - displacement of the track point r_t = r_b + Λ_b ρ̃_t (eq. (7), Λ_t = Λ_b)
//!   from its undeformed position: u_b + (Λ_b − Λ₀) ρ̃_t (m);
//! - the section's small rotation vector θ_b (rad; x is the roll);
//! - the track point's velocity ṙ_b + ω_b × (Λ_b ρ̃_t) (m/s);
//! - the section's angular velocity ω_b = θ̇_b (rad/s).
//!
//! Off the deck the record is all zeros.
//!
//! With `rigid_track = true` every wheel counts as off the deck: the track is
//! rigid ground everywhere (the seed paper's "perfectly rigid track, i.e. no
//! structure", its Figure 9), the deck carries nothing and stays at rest.
//!
//! ## Time integration and initial state
//!
//! Δt and α come from the run (`Setup::dt_s`, `Setup::hht`); the HHT-α scheme
//! is the library's ([`crate::fe::hht`]): direct on the full FE model (sparse
//! effective matrix factored once at configuration; Rayleigh damping, or modal
//! damping on the `damping.damped_modes` lowest modes by a low-rank Woodbury
//! correction), or on the lowest N modal equations (eq. (6)). Loads enter the
//! discrete equations as (1+α) F_{n+1} − α F_n. The bridge starts at rest and
//! undeformed at t₀. If the
//! loads at t₀ are not zero (a vehicle standing on the deck), it starts with the
//! accelerations that equilibrate them dynamically, M a₀ = F₀ − K u₀ − C v₀ = F₀
//! (modal: q̈₀ = φᵀF₀), so the HHT-α start is consistent; the bridge then
//! oscillates about its static deflection unless the vehicle's own initial
//! state already includes it.
//!
//! `advance` is a pure function of the committed state and the loads: a
//! repeated coupling iteration starts again from the committed state.
//!
//! ## Monitors
//!
//! For each station s of `monitor_stations_m` (deck stations, m), four
//! columns of the track point at s: `deck_uz_m@s` and `deck_uy_m@s` (vertical
//! and lateral displacement, m) and `deck_az_m_s2@s` and `deck_ay_m_s2@s`
//! (vertical and lateral acceleration, m/s²: ü_b + θ̈_b × r + ω_b × (ω_b × r),
//! r = Λ_b ρ̃_t), e.g. `deck_uz_m@150` for s = 150 m. Then one more column,
//! `bridge_loaded_wheels`: the number of wheels on the deck.
//!
//! ## Parameters (`Setup::parameters_toml`, [`BridgeNodeConfig`])
//!
//! ```toml
//! # Number of wheelsets n_w of the vehicle (or train): the ports carry
//! # 2 n_w rail loads and n_w track records.
//! wheelsets = 4
//! # Name of the bridge model in error messages (the orchestrator puts the
//! # bridge file's path here). Optional, default "bridge".
//! model_name = "cases/bridges/six-span-viaduct.toml"
//! # Deck stations s (m, 0 ≤ s ≤ deck length) whose track-point displacement and
//! # acceleration are reported as monitors. Optional, default none.
//! monitor_stations_m = [25.0, 150.0]
//! # The bridge file itself, as text (format of cases/bridges/six-span-viaduct.toml;
//! # see crate::fe::model). The deck must run along +x.
//! model_toml = """
//! [deck]
//! spans_m = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0]
//! section = "deck"
//! [sections.deck]
//! youngs_modulus_pa = 3.6e10
//! shear_modulus_pa = 1.5e10
//! area_m2 = 8.0
//! iy_m4 = 6.6878
//! iz_m4 = 6.6878
//! torsion_constant_m4 = 10.164
//! mass_kg_per_m = 2.0e4
//! polar_mass_moment_kg_m2_per_m = 3.5e5
//! [[supports]]
//! at_m = [0.0, 300.0]
//! fixed = ["uy", "uz", "rx"]
//! [[supports]]
//! at_m = [50.0, 100.0, 150.0, 200.0, 250.0]
//! fixed = ["uy", "uz"]
//! [[supports]]
//! at_m = [0.0]
//! fixed = ["ux"]
//! [track]
//! vertical_offset_m = 2.2
//! [damping]
//! # EN 1991-2: ζ = 1 %. Direct integration damps the `damped_modes` lowest modes
//! # (default 20 with one `ratio`) by C = Σ 2ζᵢωᵢ (Mφᵢ)(Mφᵢ)ᵀ; modal
//! # superposition damps every mode it keeps. Or kind = "rayleigh".
//! kind = "modal"
//! ratio = 0.01
//! """
//! # Time integration (Δt and α come from the run):
//! #   { method = "direct" }              HHT-α on the full FE model, or
//! #   { method = "modal", modes = 30 }   HHT-α on the lowest 30 modes (all kinds).
//! [integration]
//! method = "direct"
//! # Optional, default false: a rigid track instead of the bridge (the deck
//! # carries nothing; every track record is zero).
//! rigid_track = false
//! ```

#![deny(missing_docs)]

use crate::fe::{BridgeModel, BridgeSolver, BridgeState, FeError, Integration, PointLoad};
use nalgebra::Vector3;
use railbridge_schemas::node_to_orchestrator::{Interface, Outputs};
use railbridge_schemas::participant::{Participant, ParticipantError, Setup};
use railbridge_schemas::ports::{self, Port};
use railbridge_schemas::railway::{self, RAIL_LOADS, RailLoad, TRACK_KINEMATICS, TrackKinematics};
use serde::{Deserialize, Serialize};

/// The kind of this participant.
pub const KIND: &str = "bridge";

/// Largest accepted number of wheelsets (a port must fit the protocol's u32 lengths).
pub const MAX_WHEELSETS: usize = 100_000;

fn default_model_name() -> String {
    "bridge".to_string()
}

/// The bridge node's parameters: what arrives as `Setup::parameters_toml`.
/// Self-contained: the bridge file travels as text. See the module docs for a
/// commented example.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeNodeConfig {
    /// Number of wheelsets n_w (dimensionless): `rail_loads` carries 2 n_w
    /// records, `track_kinematics` n_w.
    pub wheelsets: usize,
    /// Name of the model in error messages (the orchestrator puts the bridge
    /// file's path). Default `"bridge"`.
    #[serde(default = "default_model_name")]
    pub model_name: String,
    /// Deck stations s (m) whose track-point displacement (m) and acceleration
    /// (m/s²) are monitors. Default none.
    #[serde(default)]
    pub monitor_stations_m: Vec<f64>,
    /// The text of a bridge file (TOML, format of [`crate::fe::model`]).
    pub model_toml: String,
    /// Time integration method (Δt and α come from the run).
    pub integration: NodeIntegration,
    /// A perfectly rigid track, no structure (the seed paper's comparison of
    /// its Figure 9): every wheel is treated as off the deck, so nothing loads
    /// the deck, every `track_kinematics` record is zero and the deck monitors
    /// stay at 0. The model is still read and checked. Default `false`.
    #[serde(default)]
    pub rigid_track: bool,
}

/// The time integration of the bridge node (Δt and α are the run's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case", deny_unknown_fields)]
pub enum NodeIntegration {
    /// HHT-α on the full FE model (sparse, factored once).
    Direct,
    /// HHT-α on the lowest `modes` modal equations (all kinds of modes).
    Modal {
        /// Number of modes kept (≥ 1).
        modes: usize,
    },
}

/// A configured bridge.
#[derive(Debug)]
struct Configured {
    config: BridgeNodeConfig,
    solver: BridgeSolver,
    /// x of the deck origin (world), m.
    x0: f64,
    /// Deck length, m.
    length_m: f64,
}

/// The bridge as a [`Participant`]. `Default` is unconfigured; everything
/// happens in [`Participant::configure`].
#[derive(Debug, Default)]
pub struct BridgeParticipant {
    node: Option<Configured>,
    committed: Option<BridgeState>,
    trial: Option<BridgeState>,
    /// A buffer for the next trial (the state committed before the last commit).
    spare: Option<BridgeState>,
    ws: Option<crate::fe::solver::SolverWorkspace>,
}

fn err(message: impl Into<String>) -> ParticipantError {
    ParticipantError::new(message)
}

/// Parses and checks the parameters; errors name the key.
pub fn parse_config(node_id: &str, text: &str) -> Result<BridgeNodeConfig, ParticipantError> {
    let prefix = format!("parameters of node `{node_id}`");
    let de = toml::Deserializer::parse(text).map_err(|e| {
        err(format!(
            "{prefix}: not valid TOML: {}",
            e.to_string().trim_end()
        ))
    })?;
    let cfg: BridgeNodeConfig = serde_path_to_error::deserialize(de).map_err(|e| {
        let key = e.path().to_string();
        let inner = e.into_inner().to_string();
        if key == "." || key.is_empty() {
            err(format!("{prefix}: {}", inner.trim_end()))
        } else {
            err(format!("{prefix}: key `{key}`: {}", inner.trim_end()))
        }
    })?;
    if cfg.wheelsets > MAX_WHEELSETS {
        return Err(err(format!(
            "{prefix}: key `wheelsets`: expected at most {MAX_WHEELSETS} wheelsets, found {}",
            cfg.wheelsets
        )));
    }
    if let NodeIntegration::Modal { modes: 0 } = cfg.integration {
        return Err(err(format!(
            "{prefix}: key `integration.modes`: expected at least one mode, found 0"
        )));
    }
    Ok(cfg)
}

impl Configured {
    fn new(setup: &Setup) -> Result<Self, ParticipantError> {
        let node_id = setup.node_id.as_str();
        let config = parse_config(node_id, &setup.parameters_toml)?;
        let prefix = format!(
            "parameters of node `{node_id}`: key `model_toml`: bridge model `{}`",
            config.model_name
        );
        let model = BridgeModel::from_toml_str(&config.model_toml)
            .map_err(|e| err(format!("{prefix}: {e}")))?;
        let axis = model.frame.row(0);
        if (axis[0] - 1.0).abs() > 1e-12 || axis[1].abs() > 1e-12 || axis[2].abs() > 1e-12 {
            return Err(err(format!(
                "{prefix}: key `deck.direction`: the node's ports use world axes with x along the track in the direction of travel, so the deck must run along +x; found the direction [{}, {}, {}] (leave `direction` out or set it to [1.0, 0.0, 0.0])",
                axis[0], axis[1], axis[2]
            )));
        }
        let length_m = model.deck_length_m();
        for (i, &s) in config.monitor_stations_m.iter().enumerate() {
            if !(s.is_finite() && (0.0..=length_m).contains(&s)) {
                return Err(err(format!(
                    "parameters of node `{node_id}`: key `monitor_stations_m[{i}]`: station {s} m is off the deck; expected 0 ≤ s ≤ {length_m} m (deck stations, from the deck origin)"
                )));
            }
        }
        let (alpha, time_step_s) = (setup.hht.alpha(), setup.dt_s);
        let integration = match config.integration {
            NodeIntegration::Direct => Integration::Direct { alpha, time_step_s },
            NodeIntegration::Modal { modes } => Integration::Modal {
                modes,
                alpha,
                time_step_s,
            },
        };
        let x0 = model.origin_m.x;
        let solver = BridgeSolver::new(model, &integration).map_err(|e| {
            err(match e {
                FeError::Invalid { .. } | FeError::Parse { .. } | FeError::Mechanism { .. } => {
                    format!("{prefix}: {e}")
                }
                other => format!(
                    "parameters of node `{node_id}`: bridge model `{}`: {other}",
                    config.model_name
                ),
            })
        })?;
        Ok(Self {
            config,
            solver,
            x0,
            length_m,
        })
    }

    fn interface(&self) -> Interface {
        let n_w = self.config.wheelsets;
        let mut monitors = Vec::with_capacity(4 * self.config.monitor_stations_m.len() + 1);
        for s in &self.config.monitor_stations_m {
            monitors.push(format!("deck_uz_m@{s}"));
            monitors.push(format!("deck_uy_m@{s}"));
            monitors.push(format!("deck_az_m_s2@{s}"));
            monitors.push(format!("deck_ay_m_s2@{s}"));
        }
        monitors.push("bridge_loaded_wheels".to_string());
        Interface {
            inputs: vec![railway::spec::<RailLoad>(RAIL_LOADS, 2 * n_w)],
            outputs: vec![railway::spec::<TrackKinematics>(TRACK_KINEMATICS, n_w)],
            monitors,
        }
    }

    /// Whether station s is on the deck (never, on a rigid track).
    fn on_deck(&self, s: f64) -> bool {
        !self.config.rigid_track && (0.0..=self.length_m).contains(&s)
    }

    /// Reads the rail loads: the point loads on the deck and the station of
    /// each wheelset.
    fn loads(&self, inputs: &[Port]) -> Result<(Vec<PointLoad>, Vec<f64>), ParticipantError> {
        let n_w = self.config.wheelsets;
        let port = ports::find(inputs, RAIL_LOADS)
            .ok_or_else(|| err(format!("missing input port `{RAIL_LOADS}`")))?;
        let rail: Vec<RailLoad> =
            railway::unpack(RAIL_LOADS, &port.values, 2 * n_w).map_err(|e| err(e.to_string()))?;
        let rho_t = self.solver.model().track.offset_m;
        let mut loads = Vec::with_capacity(rail.len());
        for r in &rail {
            let s = r.point_m[0] - self.x0;
            if self.on_deck(s) {
                loads.push(PointLoad {
                    s_m: s,
                    offset_m: [0.0, rho_t.y + r.point_m[1], rho_t.z + r.point_m[2]],
                    force_n: r.force_n,
                    moment_n_m: r.moment_n_m,
                });
            }
        }
        let stations = rail
            .chunks_exact(2)
            .map(|w| 0.5 * (w[0].point_m[0] + w[1].point_m[0]) - self.x0)
            .collect();
        Ok((loads, stations))
    }

    /// Outputs of `state` for wheelsets at `stations` with `loaded` wheels on the deck.
    fn outputs(
        &self,
        state: &BridgeState,
        stations: &[f64],
        loaded: usize,
    ) -> Result<Outputs, FeError> {
        let model = self.solver.model();
        let rho_t = model.track.offset_m;
        let on: Vec<f64> = stations
            .iter()
            .copied()
            .filter(|&s| self.on_deck(s))
            .collect();
        let sections = self.solver.sections(state, &on)?;
        let mut records = Vec::with_capacity(stations.len());
        let mut next = sections.iter();
        for &s in stations {
            if !self.on_deck(s) {
                records.push(TrackKinematics::default());
                continue;
            }
            let k = next.next().expect("one section per on-deck station");
            records.push(track_record(model, k, rho_t));
        }
        let mon = &self.config.monitor_stations_m;
        let mut monitors = Vec::with_capacity(4 * mon.len() + 1);
        if !mon.is_empty() {
            let sections = self.solver.sections(state, mon)?;
            let acc = self.solver.section_accelerations(state, mon)?;
            for (k, a) in sections.iter().zip(&acc) {
                let rec = track_record(model, k, rho_t);
                let at = track_acceleration(k, a, rho_t);
                monitors.push(rec.displacement_m[2]);
                monitors.push(rec.displacement_m[1]);
                monitors.push(at[2]);
                monitors.push(at[1]);
            }
        }
        monitors.push(loaded as f64);
        Ok(Outputs {
            outputs: vec![Port::new(TRACK_KINEMATICS, railway::pack(&records))],
            monitors,
        })
    }
}

/// The track record of eq. (7) from a section's kinematics (world = inertial axes).
fn track_record(
    model: &BridgeModel,
    k: &crate::fe::SectionKinematics,
    rho_t: Vector3<f64>,
) -> TrackKinematics {
    let lam = nalgebra::Matrix3::from_row_slice(&k.rotation.concat());
    let lam0 = model.frame.transpose();
    let d = Vector3::from(k.displacement_m) + (lam - lam0) * rho_t;
    let tp = model.track_point(k);
    TrackKinematics {
        displacement_m: [d.x, d.y, d.z],
        rotation_rad: k.rotation_vector_rad,
        velocity_m_s: tp.velocity_m_s,
        angular_velocity_rad_s: k.angular_velocity_rad_s,
    }
}

/// Acceleration of the track point: ü_b + θ̈_b × r + ω_b × (ω_b × r), r = Λ_b ρ̃_t.
fn track_acceleration(
    k: &crate::fe::SectionKinematics,
    a: &crate::fe::kinematics::SectionField,
    rho_t: Vector3<f64>,
) -> [f64; 3] {
    let lam = nalgebra::Matrix3::from_row_slice(&k.rotation.concat());
    let r = lam * rho_t;
    let w = Vector3::from(k.angular_velocity_rad_s);
    let acc = Vector3::from(a.0) + Vector3::from(a.1).cross(&r) + w.cross(&w.cross(&r));
    [acc.x, acc.y, acc.z]
}

impl BridgeParticipant {
    fn configured(&self) -> Result<&Configured, ParticipantError> {
        self.node
            .as_ref()
            .ok_or_else(|| err("the bridge node is not configured"))
    }

    /// The last trial state (after `initialize` or `advance`), for inspection.
    pub fn trial_state(&self) -> Option<&BridgeState> {
        self.trial.as_ref()
    }

    /// The committed state, for inspection.
    pub fn committed_state(&self) -> Option<&BridgeState> {
        self.committed.as_ref()
    }

    /// The solver (after configuration), for inspection and tests.
    pub fn solver(&self) -> Option<&BridgeSolver> {
        self.node.as_ref().map(|n| &n.solver)
    }
}

impl Participant for BridgeParticipant {
    fn kind(&self) -> &str {
        KIND
    }

    fn configure(&mut self, setup: &Setup) -> Result<Interface, ParticipantError> {
        let node = Configured::new(setup)?;
        let interface = node.interface();
        self.ws = Some(node.solver.workspace());
        self.node = Some(node);
        self.committed = None;
        self.trial = None;
        self.spare = None;
        Ok(interface)
    }

    fn initialize(&mut self, inputs: &[Port]) -> Result<Outputs, ParticipantError> {
        let node = self.configured()?;
        let (loads, stations) = node.loads(inputs)?;
        let state = node
            .solver
            .initial_state_under(&loads)
            .map_err(|e| err(format!("initial state of the bridge: {e}")))?;
        let out = node
            .outputs(&state, &stations, loads.len())
            .map_err(|e| err(e.to_string()))?;
        self.trial = Some(state);
        Ok(out)
    }

    fn advance(&mut self, _t_n: f64, inputs: &[Port]) -> Result<Outputs, ParticipantError> {
        let node = self
            .node
            .as_ref()
            .ok_or_else(|| err("the bridge node is not configured"))?;
        let committed = self
            .committed
            .as_ref()
            .ok_or_else(|| err("advance before the initial state was committed"))?;
        let (loads, stations) = node.loads(inputs)?;
        // The trial is written into a buffer (the last trial or a spare state):
        // no allocation per coupling iteration. It depends only on the committed
        // state and the loads.
        let mut state = self
            .trial
            .take()
            .or_else(|| self.spare.take())
            .unwrap_or_else(|| committed.clone());
        let ws = self.ws.get_or_insert_with(|| node.solver.workspace());
        node.solver
            .advance_into(committed, &loads, ws, &mut state)
            .map_err(|e| err(e.to_string()))?;
        let out = node
            .outputs(&state, &stations, loads.len())
            .map_err(|e| err(e.to_string()))?;
        self.trial = Some(state);
        Ok(out)
    }

    fn commit(&mut self) -> Result<(), ParticipantError> {
        // The trial moves into the committed state (no copy); the old committed
        // state becomes the buffer of the next trial.
        let trial = self.trial.take().ok_or_else(|| {
            err("nothing to commit: no initialize or advance since the last commit")
        })?;
        self.spare = self.committed.replace(trial);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::{DynamicState, SectionKinematics};
    use railbridge_schemas::ids::{NodeId, RunId};
    use railbridge_schemas::node_to_orchestrator::Reply;
    use railbridge_schemas::orchestrator_to_node::{
        Command, Configure, Exchange, Handshake, Request,
    };
    use railbridge_schemas::participant::Host;
    use std::f64::consts::PI;

    // A simply supported 20 m beam (the beam of tests/fe_dynamics.rs), track 1.5 m
    // above the deck axis.
    const L: f64 = 20.0;
    const E: f64 = 3.5e10;
    const IY: f64 = 3.0;
    const M: f64 = 15_000.0;
    const GAUGE: f64 = 1.435;
    const H_TRACK: f64 = 1.5;

    fn beam_toml(damping: &str) -> String {
        format!(
            r#"
[deck]
spans_m = [{L}]
section = "s"
origin_m = [0.0, 0.0, -{H_TRACK}]
[sections.s]
youngs_modulus_pa = {E}
shear_modulus_pa = 1.5e10
area_m2 = 5.0
iy_m4 = {IY}
iz_m4 = 12.0
torsion_constant_m4 = 4.0
mass_kg_per_m = {M}
polar_mass_moment_kg_m2_per_m = 1.2e5
[[supports]]
at_m = [0.0, {L}]
fixed = ["uy", "uz", "rx"]
[[supports]]
at_m = [0.0]
fixed = ["ux"]
[track]
vertical_offset_m = {H_TRACK}
gauge_m = {GAUGE}
{damping}
"#
        )
    }

    fn f1_hz() -> f64 {
        PI / (2.0 * L * L) * (E * IY / M).sqrt()
    }

    fn rayleigh(f_a: f64, f_b: f64, zeta: f64) -> String {
        format!(
            "[damping]\nkind = \"rayleigh\"\nfrequencies_hz = [{f_a}, {f_b}]\nratios = [{zeta}, {zeta}]"
        )
    }

    fn config(wheelsets: usize, integration: NodeIntegration, damping: &str) -> BridgeNodeConfig {
        BridgeNodeConfig {
            wheelsets,
            model_name: "test beam".into(),
            monitor_stations_m: vec![L / 2.0, 7.25],
            model_toml: beam_toml(damping),
            integration,
            rigid_track: false,
        }
    }

    fn req(step: u64, time_s: f64, command: Command) -> Request {
        Request {
            step,
            iteration: 1,
            time_s,
            command,
        }
    }

    fn configure_text(text: &str, dt: f64, alpha: f64) -> (Host<BridgeParticipant>, Reply) {
        let node = NodeId::new("deck").unwrap();
        let mut host = Host::new(node.clone(), BridgeParticipant::default());
        let hs = Command::Handshake(Handshake {
            run_id: RunId::new("r").unwrap(),
            node_id: node,
        });
        assert!(matches!(host.handle(&req(0, 0.0, hs)), Reply::Handshake(_)));
        let c = Command::Configure(Configure {
            dt_s: dt,
            alpha,
            parameters_toml: text.to_string(),
        });
        let reply = host.handle(&req(0, 0.0, c));
        (host, reply)
    }

    fn host(cfg: &BridgeNodeConfig, dt: f64, alpha: f64) -> Host<BridgeParticipant> {
        let (host, reply) = configure_text(&toml::to_string(cfg).unwrap(), dt, alpha);
        match reply {
            Reply::Configured(i) => {
                assert_eq!(i.inputs[0].name, RAIL_LOADS);
                assert_eq!(i.inputs[0].len as usize, 2 * cfg.wheelsets * 9);
                assert_eq!(i.outputs[0].name, TRACK_KINEMATICS);
                assert_eq!(i.outputs[0].len as usize, cfg.wheelsets * 12);
            }
            other => panic!("configure failed: {other:?}"),
        }
        host
    }

    fn failure(reply: Reply) -> String {
        match reply {
            Reply::Failed(f) => f.message,
            other => panic!("expected a failure, got {other:?}"),
        }
    }

    fn outputs(reply: Reply) -> Outputs {
        match reply {
            Reply::Outputs(o) => o,
            other => panic!("expected outputs, got {other:?}"),
        }
    }

    /// Rail loads of wheelsets at world x = `xs`: each wheel presses down with
    /// `fz` (N) plus a lateral force `fy` and a spin moment ±`mz` on the rail.
    fn rail_loads(xs: &[f64], fz: f64, fy: f64, mz: f64) -> Vec<RailLoad> {
        let mut out = Vec::new();
        for &x in xs {
            for side in [1.0, -1.0] {
                out.push(RailLoad {
                    point_m: [x, side * 0.5 * GAUGE, -0.001 * side],
                    force_n: [0.0, fy, -fz],
                    moment_n_m: [0.0, 0.0, mz * side],
                });
            }
        }
        out
    }

    fn exchange(loads: &[RailLoad]) -> Exchange {
        Exchange {
            inputs: vec![Port::new(RAIL_LOADS, railway::pack(loads))],
        }
    }

    fn init(host: &mut Host<BridgeParticipant>, loads: &[RailLoad]) -> Outputs {
        let o = outputs(host.handle(&req(0, 0.0, Command::Initialize(exchange(loads)))));
        assert_eq!(host.handle(&req(0, 0.0, Command::Commit)), Reply::Committed);
        o
    }

    fn advance(
        host: &mut Host<BridgeParticipant>,
        step: u64,
        dt: f64,
        loads: &[RailLoad],
    ) -> Outputs {
        let t_n = (step - 1) as f64 * dt;
        outputs(host.handle(&req(step, t_n, Command::Advance(exchange(loads)))))
    }

    fn bits(o: &Outputs) -> Vec<u64> {
        o.outputs
            .iter()
            .flat_map(|p| p.values.iter())
            .chain(&o.monitors)
            .map(|v| v.to_bits())
            .collect()
    }

    fn track(o: &Outputs) -> Vec<TrackKinematics> {
        let p = ports::find(&o.outputs, TRACK_KINEMATICS).unwrap();
        railway::unpack(TRACK_KINEMATICS, &p.values, p.values.len() / 12).unwrap()
    }

    fn record_bits(r: &TrackKinematics) -> Vec<u64> {
        railway::pack(&[*r]).iter().map(|v| v.to_bits()).collect()
    }

    /// The same mapping written from the library's primitives alone.
    fn expected_record(model: &BridgeModel, k: &SectionKinematics) -> TrackKinematics {
        let rho = model.track.offset_m;
        let lam = nalgebra::Matrix3::from_row_slice(&k.rotation.concat());
        let d = Vector3::from(k.displacement_m) + (lam - nalgebra::Matrix3::identity()) * rho;
        TrackKinematics {
            displacement_m: [d.x, d.y, d.z],
            rotation_rad: k.rotation_vector_rad,
            velocity_m_s: model.track_point(k).velocity_m_s,
            angular_velocity_rad_s: k.angular_velocity_rad_s,
        }
    }

    /// Point loads of [`rail_loads`] as the library takes them (s = x, deck origin at x = 0).
    fn point_loads(xs: &[f64], fz: f64, fy: f64, mz: f64) -> Vec<PointLoad> {
        let mut v = Vec::new();
        for &x in xs {
            for side in [1.0, -1.0] {
                if (0.0..=L).contains(&x) {
                    v.push(PointLoad {
                        s_m: x,
                        offset_m: [0.0, side * 0.5 * GAUGE, H_TRACK - 0.001 * side],
                        force_n: [0.0, fy, -fz],
                        moment_n_m: [0.0, 0.0, mz * side],
                    });
                }
            }
        }
        v
    }

    // Reference: the library itself (BridgeSolver with the same model, Δt, α and
    // point loads written by hand from the rail loads). Tolerance: bit for bit —
    // the node adds nothing and loses nothing.
    #[test]
    fn outputs_equal_the_library_bit_for_bit() {
        let dt = 1.0 / f1_hz() / 50.0;
        let alpha = -0.1;
        for integration in [
            NodeIntegration::Direct,
            NodeIntegration::Modal { modes: 12 },
        ] {
            let cfg = config(2, integration, &rayleigh(5.0, 60.0, 0.02));
            let mut h = host(&cfg, dt, alpha);
            let model = BridgeModel::from_toml_str(&cfg.model_toml).unwrap();
            let lib = match integration {
                NodeIntegration::Direct => Integration::Direct {
                    alpha,
                    time_step_s: dt,
                },
                NodeIntegration::Modal { modes } => Integration::Modal {
                    modes,
                    alpha,
                    time_step_s: dt,
                },
            };
            let solver = BridgeSolver::new(model.clone(), &lib).unwrap();
            // Wheelset 0 on the deck at t0, wheelset 1 behind the abutment (enters later).
            let mut xs = [3.0, -1.0];
            let (fz, fy, mz) = (8.0e4, 3.0e3, 150.0);
            let o = init(&mut h, &rail_loads(&xs, fz, fy, mz));
            let mut state = solver
                .initial_state_under(&point_loads(&xs, fz, fy, mz))
                .unwrap();
            let k = solver.sections(&state, &[xs[0]]).unwrap();
            assert_eq!(
                record_bits(&track(&o)[0]),
                record_bits(&expected_record(&model, &k[0]))
            );
            assert_eq!(track(&o)[1], TrackKinematics::default());
            let v = 40.0;
            let mut entered = false;
            for step in 1..=30u64 {
                for x in xs.iter_mut() {
                    *x += v * dt;
                }
                let fz_n = fz * (1.0 + 0.1 * (step as f64).sin());
                let o = advance(&mut h, step, dt, &rail_loads(&xs, fz_n, fy, mz));
                let (next, k) = solver
                    .advance(&state, &point_loads(&xs, fz_n, fy, mz), &[xs[0]])
                    .unwrap();
                state = next;
                let rec = track(&o);
                assert_eq!(
                    record_bits(&rec[0]),
                    record_bits(&expected_record(&model, &k[0])),
                    "step {step}"
                );
                if (0.0..=L).contains(&xs[1]) {
                    entered = true;
                    let k1 = solver.sections(&state, &[xs[1]]).unwrap();
                    assert_eq!(
                        record_bits(&rec[1]),
                        record_bits(&expected_record(&model, &k1[0]))
                    );
                } else {
                    assert_eq!(rec[1], TrackKinematics::default());
                }
                // Monitors: the track point at midspan, then the loaded wheels.
                let km = solver.sections(&state, &[L / 2.0]).unwrap();
                let em = expected_record(&model, &km[0]);
                assert_eq!(o.monitors[0].to_bits(), em.displacement_m[2].to_bits());
                assert_eq!(o.monitors[1].to_bits(), em.displacement_m[1].to_bits());
                let loaded = if xs[1] >= 0.0 { 4 } else { 2 };
                assert_eq!(*o.monitors.last().unwrap(), loaded as f64);
            }
            assert!(entered, "the second wheelset entered the deck");
            assert_eq!(h.participant().trial_state(), Some(&state));
        }
    }

    // Reference: the commit/rollback contract of WIRE.md §6. Advance(1, A) then
    // Advance(1, B) must equal a fresh host's Advance(1, B); the implicit commit of
    // Advance(2) must equal an explicit Commit. Tolerance: bit for bit.
    #[test]
    fn rollback_and_implicit_commit_are_exact() {
        let dt = 1.0 / f1_hz() / 40.0;
        for integration in [NodeIntegration::Direct, NodeIntegration::Modal { modes: 8 }] {
            let cfg = config(1, integration, &rayleigh(5.0, 60.0, 0.02));
            let a = rail_loads(&[6.0], 1.0e5, 2.0e3, 0.0);
            let b = rail_loads(&[6.3], 0.7e5, -1.0e3, 50.0);
            let c = rail_loads(&[6.6], 0.9e5, 0.0, 0.0);
            let mut h1 = host(&cfg, dt, -0.05);
            init(&mut h1, &a);
            let _ = advance(&mut h1, 1, dt, &a);
            let o1 = advance(&mut h1, 1, dt, &b);
            let mut h2 = host(&cfg, dt, -0.05);
            init(&mut h2, &a);
            let o2 = advance(&mut h2, 1, dt, &b);
            assert_eq!(bits(&o1), bits(&o2), "a repeated iteration rolls back");
            // h1: implicit commit; h2: explicit commit.
            let p1 = advance(&mut h1, 2, dt, &c);
            assert_eq!(h2.handle(&req(1, 0.0, Command::Commit)), Reply::Committed);
            let p2 = advance(&mut h2, 2, dt, &c);
            assert_eq!(bits(&p1), bits(&p2), "implicit commit = explicit commit");
            assert_eq!(
                h1.participant().trial_state(),
                h2.participant().trial_state()
            );
            assert_ne!(bits(&o1), bits(&p1));
        }
    }

    // Reference: the static midspan deflection of a simply supported beam,
    // P L³/(48 EI) (Euler–Bernoulli; the Hermite FE is exact at the nodes). A constant
    // pair of wheel loads (total P) at midspan from t0, 5 % damping at f1 and 3 f1:
    // after 20 periods the free oscillation is e^{-2π·0.05·20} ≈ 0.2 % of the static
    // value. Tolerance: 1 % of the static deflection, direct and modal.
    #[test]
    fn a_standing_load_settles_at_the_static_deflection() {
        let f1 = f1_hz();
        let dt = 1.0 / f1 / 40.0;
        let p = 2.0e5;
        let ust = p * L.powi(3) / (48.0 * E * IY);
        // 30 modes of all kinds hold the symmetric vertical modes 1, 3 and 5: the
        // static truncation error is then below 0.1 % (one mode alone: 1.5 %).
        for integration in [
            NodeIntegration::Direct,
            NodeIntegration::Modal { modes: 30 },
        ] {
            let cfg = config(1, integration, &rayleigh(f1, 3.0 * f1, 0.05));
            let mut h = host(&cfg, dt, -0.05);
            let loads = rail_loads(&[L / 2.0], p / 2.0, 0.0, 0.0);
            let o0 = init(&mut h, &loads);
            assert_eq!(track(&o0)[0].displacement_m[2], 0.0, "undeformed at t0");
            let mut last = o0;
            for step in 1..=800 {
                last = advance(&mut h, step, dt, &loads);
            }
            let uz = track(&last)[0].displacement_m[2];
            println!("{integration:?}: track point {uz:.6e} m, P L³/48EI = {ust:.6e} m");
            assert!((uz + ust).abs() < 0.01 * ust, "{uz} vs −{ust}");
            assert_eq!(last.monitors[0], uz, "midspan monitor = track point");
            // Settled: the midspan acceleration is small against ω₁² u_st.
            assert!(last.monitors[2].abs() < 0.01 * ust * (2.0 * PI * f1).powi(2));
        }
    }

    // Reference: beam theory for a lateral force F at rail top (h above the deck
    // axis) at midspan of the simply supported beam, torsion restrained at both
    // ends: lateral bending u_y = F L³/(48 E I_z); the moment of the force about
    // the axis, T_x = (ρ × f)_x = −h F, twists the midspan by θ_x = T_x L/(4 G J)
    // (two half-bars in parallel); the track point moves by u_y − θ_x h. The
    // Hermite/linear elements are exact at the nodes. Checks the sign conventions
    // of the port mapping (offsets, moments, rotation vector). Settled by 5 %
    // damping over 20 periods of f₁: tolerance 1 %.
    #[test]
    fn a_lateral_load_at_rail_top_bends_and_twists_the_deck() {
        let f1 = f1_hz();
        let dt = 1.0 / f1 / 40.0;
        let (f, iz, g, j) = (4.0e4, 12.0, 1.5e10, 4.0);
        let cfg = config(1, NodeIntegration::Direct, &rayleigh(f1, 3.0 * f1, 0.05));
        let mut h = host(&cfg, dt, -0.05);
        let mut loads = rail_loads(&[L / 2.0], 0.0, f / 2.0, 0.0);
        for l in &mut loads {
            l.point_m[2] = 0.0;
        }
        init(&mut h, &loads);
        let mut last = None;
        for step in 1..=800 {
            last = Some(advance(&mut h, step, dt, &loads));
        }
        let rec = track(&last.unwrap())[0];
        let uy = f * L.powi(3) / (48.0 * E * iz);
        let theta_x = -H_TRACK * f * L / (4.0 * g * j);
        let expected = uy - theta_x * H_TRACK;
        println!(
            "lateral load: track point uy {:.6e} m (beam theory {expected:.6e}), θx {:.6e} rad ({theta_x:.6e})",
            rec.displacement_m[1], rec.rotation_rad[0]
        );
        assert!((rec.displacement_m[1] - expected).abs() < 0.01 * expected.abs());
        assert!((rec.rotation_rad[0] - theta_x).abs() < 0.01 * theta_x.abs());
        assert!(rec.displacement_m[2].abs() < 1e-3 * expected.abs());
    }

    // Reference: definition of the consistent start, M a₀ = F₀ (u₀ = v₀ = 0),
    // checked with the assembled mass matrix. Tolerance 1e-10 of max |F₀|.
    #[test]
    fn a_load_at_t0_starts_with_consistent_accelerations() {
        let cfg = config(1, NodeIntegration::Direct, "");
        let mut h = host(&cfg, 1e-3, 0.0);
        let loads = rail_loads(&[7.3], 1.0e5, 5.0e3, 0.0);
        let _ = outputs(h.handle(&req(0, 0.0, Command::Initialize(exchange(&loads)))));
        let Some(BridgeState::Direct(DynamicState {
            acceleration, load, ..
        })) = h.participant().trial_state()
        else {
            panic!("direct state")
        };
        let asm = h.participant().solver().unwrap().model().assemble();
        let mut ma = vec![0.0; load.len()];
        asm.m_mul(acceleration, &mut ma);
        let fmax = load.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        assert!(fmax > 1e4);
        for (x, f) in ma.iter().zip(load) {
            assert!((x - f).abs() < 1e-10 * fmax, "{x} vs {f}");
        }
    }

    // Reference: rigid ground off the deck (WIRE.md §7b): a wheelset before the
    // first abutment and one beyond the last get all-zero records and load nothing.
    // Tolerance: exactly zero.
    #[test]
    fn wheelsets_off_the_deck_see_rigid_ground() {
        let cfg = config(2, NodeIntegration::Direct, &rayleigh(5.0, 60.0, 0.02));
        let dt = 1e-3;
        let mut h = host(&cfg, dt, -0.05);
        let loads = rail_loads(&[-0.5, L + 0.01], 1.0e5, 1.0e4, 10.0);
        let o = init(&mut h, &loads);
        assert!(o.outputs[0].values.iter().all(|&v| v == 0.0));
        for step in 1..=5 {
            let o = advance(&mut h, step, dt, &loads);
            assert!(o.outputs[0].values.iter().all(|&v| v == 0.0));
            assert!(o.monitors.iter().all(|&v| v == 0.0), "{:?}", o.monitors);
        }
    }

    // Reference: the definition of a rigid track (the seed paper's Figure 9
    // comparison, "no structure"): wheels on the deck load nothing, every track
    // record and every deck monitor is zero, and no wheel counts as loaded.
    // The same loads on the flexible deck do move it (the check bites).
    // Tolerance: exactly zero.
    #[test]
    fn a_rigid_track_carries_nothing_and_never_moves() {
        let mut cfg = config(
            2,
            NodeIntegration::Modal { modes: 6 },
            &rayleigh(5.0, 60.0, 0.02),
        );
        cfg.rigid_track = true;
        let dt = 1e-3;
        let mut rigid = host(&cfg, dt, -0.05);
        cfg.rigid_track = false;
        let mut flexible = host(&cfg, dt, -0.05);
        let loads = rail_loads(&[L / 2.0, L / 2.0 + 2.5], 1.0e5, 1.0e4, 10.0);
        let o = init(&mut rigid, &loads);
        assert!(o.outputs[0].values.iter().all(|&v| v == 0.0));
        init(&mut flexible, &loads);
        for step in 1..=5 {
            let o = advance(&mut rigid, step, dt, &loads);
            assert!(o.outputs[0].values.iter().all(|&v| v == 0.0));
            assert!(o.monitors.iter().all(|&v| v == 0.0), "{:?}", o.monitors);
            assert_eq!(
                rigid.handle(&req(step, 0.0, Command::Commit)),
                Reply::Committed
            );
            let f = advance(&mut flexible, step, dt, &loads);
            assert!(f.outputs[0].values.iter().any(|&v| v != 0.0));
            assert_eq!(f.monitors.last(), Some(&4.0), "four wheels on the deck");
            assert_eq!(
                flexible.handle(&req(step, 0.0, Command::Commit)),
                Reply::Committed
            );
        }
    }

    // Independent methods: direct HHT-α on the full FE model vs HHT-α on the 30
    // lowest modes, through the node, for two wheelsets 2.5 m apart crossing at
    // 0.3 × 2 f₁ L, with Rayleigh damping (diagonal in the modal basis) and with
    // modal damping ζ = 2 % on the same 30 modes (direct: Woodbury correction).
    // Tolerance (issue 6): 1 % of the peak, on the track displacement under the
    // first wheelset and at the midspan monitor.
    #[test]
    fn direct_and_modal_nodes_agree_for_a_moving_pair() {
        let f1 = f1_hz();
        let v = 0.3 * 2.0 * f1 * L;
        let dt = 1.0 / f1 / 200.0;
        for damping in [
            rayleigh(5.0, 60.0, 0.02),
            "[damping]\nkind = \"modal\"\nratio = 0.02\ndamped_modes = 30".to_string(),
        ] {
            let run = |integration| {
                let mut h = host(&config(2, integration, &damping), dt, -0.05);
                let at = |t: f64| [v * t, v * t - 2.5];
                let mut out = Vec::new();
                init(&mut h, &rail_loads(&at(0.0), 1.0e5, 0.0, 0.0));
                let n = ((L + 2.5) / v / dt).floor() as u64;
                for step in 1..=n {
                    let loads = rail_loads(&at(step as f64 * dt), 1.0e5, 0.0, 0.0);
                    let o = advance(&mut h, step, dt, &loads);
                    out.push((track(&o)[0].displacement_m[2], o.monitors[0]));
                }
                out
            };
            let d = run(NodeIntegration::Direct);
            let m = run(NodeIntegration::Modal { modes: 30 });
            let peak = d.iter().map(|x| x.1.abs()).fold(0.0, f64::max);
            let diff = d
                .iter()
                .zip(&m)
                .map(|(a, b)| (a.0 - b.0).abs().max((a.1 - b.1).abs()))
                .fold(0.0, f64::max);
            let kind = damping.lines().nth(1).unwrap_or("");
            println!(
                "{kind}: direct vs modal (30 modes) through the node: peak {peak:.4e} m, max difference {:.3} %",
                100.0 * diff / peak
            );
            assert!(
                peak > 1e-4 && diff < 0.01 * peak,
                "{kind}: {diff} vs {peak}"
            );
        }
    }

    // Reference: the configuration must survive the orchestrator's path
    // (Rust → toml::to_string → parameters_toml → parse). Tolerance: equality.
    #[test]
    fn config_round_trips_through_toml() {
        for integration in [NodeIntegration::Direct, NodeIntegration::Modal { modes: 7 }] {
            let cfg = config(3, integration, &rayleigh(5.0, 60.0, 0.02));
            let text = toml::to_string(&cfg).unwrap();
            assert_eq!(parse_config("n", &text).unwrap(), cfg, "{text}");
        }
        let minimal = format!(
            "wheelsets = 1\nmodel_toml = \"\"\"{}\"\"\"\nintegration = {{ method = \"direct\" }}\n",
            beam_toml("")
        );
        let cfg = parse_config("n", &minimal).unwrap();
        assert_eq!(cfg.model_name, "bridge");
        assert!(cfg.monitor_stations_m.is_empty());
    }

    // The commented example of the module docs is a valid configuration of the
    // six-span viaduct (it is what WIRE.md §7c shows).
    #[test]
    fn the_documented_example_configures() {
        let src = include_str!("node.rs");
        let mut text = String::new();
        let mut inside = false;
        for line in src.lines() {
            let Some(l) = line.strip_prefix("//!") else {
                continue;
            };
            let l = l.strip_prefix(' ').unwrap_or(l);
            if l.starts_with("```toml") {
                inside = true;
            } else if inside && l.starts_with("```") {
                break;
            } else if inside {
                text.push_str(l);
                text.push('\n');
            }
        }
        let cfg = parse_config("n", &text).unwrap();
        assert_eq!(cfg.wheelsets, 4);
        let (_, reply) = configure_text(&text, 0.002, -0.05);
        let Reply::Configured(i) = reply else {
            panic!("{reply:?}")
        };
        assert_eq!(i.monitors[0], "deck_uz_m@25");
        assert_eq!(i.monitors.len(), 9);
    }

    // Bad parameters and inputs give errors naming the key or the port.
    #[test]
    fn bad_parameters_and_ports_are_named() {
        let good = toml::to_string(&config(1, NodeIntegration::Direct, "")).unwrap();
        let bad = |text: &str| failure(configure_text(text, 1e-3, 0.0).1);
        let e = bad(&good.replace("wheelsets =", "wheelset ="));
        assert!(
            e.contains("wheelset") && e.contains("parameters of node `deck`"),
            "{e}"
        );
        let e = bad("wheelsets = 1\nintegration = { method = \"direct\" }\n");
        assert!(e.contains("model_toml"), "{e}");
        let e = bad(&good.replace("wheelsets = 1", "wheelsets = -1"));
        assert!(e.contains("key `wheelsets`"), "{e}");
        let e = bad(&good.replace("wheelsets = 1", "wheelsets = 1000000"));
        assert!(e.contains("key `wheelsets`"), "{e}");
        let e = bad(&good.replace("\"direct\"", "\"implicit\""));
        assert!(e.contains("integration"), "{e}");
        let modal = toml::to_string(&config(1, NodeIntegration::Modal { modes: 0 }, "")).unwrap();
        let e = bad(&modal);
        assert!(e.contains("integration.modes"), "{e}");
        let e = bad(&good.replace("iy_m4 = 3", "iy_m4 = -3"));
        assert!(
            e.contains("key `model_toml`")
                && e.contains("sections.s.iy_m4")
                && e.contains("test beam"),
            "{e}"
        );
        let e = bad(&good.replace("origin_m = [", "direction = [0.0, 1.0, 0.0]\norigin_m = ["));
        assert!(e.contains("deck.direction") && e.contains("+x"), "{e}");
        let e = bad(&good.replace("7.25", "20.5"));
        assert!(e.contains("monitor_stations_m[1]"), "{e}");
        let e = bad(&good.replace("7.25", "nan"));
        assert!(e.contains("monitor_stations_m[1]"), "{e}");

        let mut h = host(&config(2, NodeIntegration::Direct, ""), 1e-3, 0.0);
        let short = Exchange {
            inputs: vec![Port::new(RAIL_LOADS, vec![0.0; 35])],
        };
        let e = failure(h.handle(&req(0, 0.0, Command::Initialize(short))));
        assert!(e.contains("rail_loads") && e.contains("expected 36"), "{e}");
        let mut v = railway::pack(&rail_loads(&[1.0, 2.0], 1.0, 0.0, 0.0));
        v[20] = f64::NAN;
        let nan = Exchange {
            inputs: vec![Port::new(RAIL_LOADS, v)],
        };
        let e = failure(h.handle(&req(0, 0.0, Command::Initialize(nan))));
        assert!(e.contains("rail_loads") && e.contains("not finite"), "{e}");
        let none = Exchange { inputs: vec![] };
        let e = failure(h.handle(&req(0, 0.0, Command::Initialize(none))));
        assert!(e.contains("rail_loads"), "{e}");
    }
}
