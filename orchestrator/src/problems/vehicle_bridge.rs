//! The vehicle–bridge problem (`problem = "vehicle-bridge"`): a multibody
//! vehicle (or train) crossing a flexible FE bridge, coupled through the
//! wheel–rail contact — the three nodes of the seed paper's section 3.
//!
//! ## The case file
//!
//! ```toml
//! [run]
//! problem = "vehicle-bridge"
//! time_step_s = 0.001
//! end_time_s = 2.0
//! alpha = -0.05
//!
//! [coupling]                          # see `railbridge validate --help`
//! scheme = "serial-implicit"
//! max_iterations = 30
//! relative_tolerance = 1e-7
//! absolute_tolerance = 1e-3           # N (and m for the contact points)
//! acceleration = { kind = "aitken", initial_relaxation = 0.5 }
//!
//! [vehicle]                           # the vehicle node's parameters, with a file
//! file = "vehicles/manchester.toml"   # one car; or [[vehicle.car]] tables with name, file, offset_m
//! speed_kmh = 200.0                   # or speed_m_s
//! start_x_m = -25.0                   # world x of the vehicle's origin at t = 0
//!
//! [bridge]                            # the bridge node's parameters, with a file
//! file = "bridges/six-span-viaduct.toml"
//! integration = { method = "modal", modes = 20 }
//! monitor_stations_m = [75.0]
//!
//! [contact]                           # the contact node's parameters, with profile files
//! [contact.profiles]
//! wheel = "profiles/MBench_S1002_v3.prw"
//! rail = "profiles/MBench_UIC60_v3.prr"
//! gauge_mm = 1435.0
//! flange_back_mm = 1360.0
//! wheel_radius_mm = 460.0
//! [contact.material]
//! shear_modulus_pa = 82.0e9
//! poisson_ratio = 0.28
//! friction = 0.3
//! ```
//!
//! Each of `[vehicle]`, `[bridge]` and `[contact]` is the parameter set of
//! its node (`schemas/WIRE.md` §7c) with file paths instead of file
//! contents: the orchestrator reads the files (paths relative to the case
//! file), puts their text into the parameters, counts the wheelsets n_w and
//! tells every node. Nodes are therefore self-contained and can run on
//! another machine.
//!
//! ## Nodes and stages
//!
//! `vehicle` and `bridge` form stage 0 of the serial-implicit scheme: each
//! advances from its committed state under the current iterate of
//! `wheel_loads` / `rail_loads` (steps 1 and 2 of the coupling protocol, at the
//! same time); `contact` is stage 1 and computes new loads from this
//! iteration's `wheelset_kinematics` and `track_kinematics` (step 3). The
//! fixed point is sought on the loads (step 4).
//!
//! ## Start in equilibrium
//!
//! The vehicle node solves its static equilibrium on stiff linear supports
//! and then removes them. Unless the case sets `static_wheelset_height_m`,
//! the plan places the wheelsets at the axle height h*(Q) at which the real
//! contact (Hertz on the profiles, at zero lateral shift:
//! [`ContactNodeConfig::static_axle_height_m`]) carries the mean static
//! wheel load Q. Q comes from the balance of vertical forces of the vehicle
//! files ([`VehicleNodeConfig::mean_static_wheel_load_n`]): the plan solves
//! no equilibrium and builds no contact table — the nodes do that once, when
//! they are configured. The vehicle node shifts every body by the same Δz.
//! With a `[track]` section the wheelsets are lowered further by the rails'
//! static deflection under Q ([`TrackConfig::static_rail_deflection_m`]) and
//! the bridge node's track starts deflected under the same Q
//! (`start_wheel_load_n`, unless the case sets it): the static problem of the
//! `Initialize` (Hertz springs in series with the track) is then solved at
//! its first iterate instead of by the coupling iterations, which do not
//! converge on it from zero loads.
//! For a vehicle whose static wheel loads are all equal (the symmetric
//! Manchester vehicle) the run then starts in exact equilibrium on a rigid
//! track; otherwise the residual is the spread of the static wheel loads.
//!
//! ## Facts for `summary.json`
//!
//! `flange_contact` ([`FlangeContact`]): the lateral shifts of a wheelset at
//! which each wheel reaches the flange angle of the contact table
//! ([`ContactNodeConfig::flange_onsets`]), drawn by `railbridge plot` as the
//! limits of the seed paper's Figure 9.

use super::{NodeSpec, Plan, PlanContext, Problem, section};
use railbridge_bridge::section::BridgeSection;
use railbridge_bridge::track::TrackConfig;
use railbridge_contact::error::ContactError;
use railbridge_contact::irregularity::IrregularitySamples;
use railbridge_contact::node::ContactNodeConfig;
use railbridge_contact::section::ContactSection;
use railbridge_schemas::files::SectionError;
use railbridge_schemas::participant::Participant;
use railbridge_vehicle::node::{VehicleNodeConfig, VehicleParticipant};
use railbridge_vehicle::section::VehicleSection;
use serde::{Deserialize, Serialize};

/// Where the wheels of a wheelset reach flange contact: the lateral shift of
/// the wheelset on the track (m, y left) at which the left (positive shift) and
/// the right wheel (negative shift) reach the flange angle of the contact
/// node's geometry table; `null` when the table does not reach it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FlangeContact {
    /// Shift to the left at which the left wheel touches with its flange, m.
    pub left_onset_m: Option<f64>,
    /// Shift to the right (negative) at which the right wheel touches with its flange, m.
    pub right_onset_m: Option<f64>,
}

/// The key of [`FlangeContact`] in `summary.json`.
pub const FLANGE_CONTACT: &str = "flange_contact";

/// The problem (module docs).
#[derive(Debug, Clone, Copy)]
pub struct VehicleBridge;

/// Runs a participant's cheap check on planned parameters, naming the section.
fn check_node<P: Participant>(section: &str, config: &P::Config) -> Result<(), SectionError> {
    P::check(config).map_err(|e| SectionError::key(section, e.0))
}

/// A contact configuration's error with its key in the case (`contact.` and
/// the node parameter's key, which mirrors the section's).
fn contact_error(e: ContactError) -> SectionError {
    match e {
        ContactError::Parameter {
            name,
            value,
            expected,
        } => SectionError::key(
            format!("contact.{name}"),
            format!(
                "{expected}, got {}",
                railbridge_schemas::params::number(value)
            ),
        ),
        ContactError::Config { key, detail } => SectionError::key(format!("contact.{key}"), detail),
        e => SectionError::key("contact", e.to_string()),
    }
}

impl Problem for VehicleBridge {
    fn name(&self) -> &'static str {
        "vehicle-bridge"
    }
    fn about(&self) -> &'static str {
        "a vehicle or train crossing an FE bridge through the wheel-rail contact: nodes vehicle, \
         bridge, contact; sections [vehicle], [bridge], [contact] (example: cases/viaduct-gust.toml, \
         the seed paper's application)"
    }
    fn sections(&self) -> &'static [&'static str] {
        &["vehicle", "bridge", "contact"]
    }
    fn optional_sections(&self) -> &'static [&'static str] {
        &["track"]
    }
    fn kinds(&self) -> &'static [&'static str] {
        &[
            railbridge_vehicle::node::KIND,
            railbridge_bridge::node::KIND,
            railbridge_contact::node::KIND,
        ]
    }

    /// The contact node writes it.
    fn writes_load_jacobian(&self) -> bool {
        true
    }

    fn plan(&self, ctx: &PlanContext<'_>, sections: &toml::Table) -> Result<Plan, SectionError> {
        let vehicle_section: VehicleSection = section(sections, "vehicle")?;
        let bridge_section: BridgeSection = section(sections, "bridge")?;
        let contact_section: ContactSection = section(sections, "contact")?;
        let mut vehicle: VehicleNodeConfig = vehicle_section
            .resolve(ctx.files)
            .map_err(|e| e.within("vehicle"))?;
        let n_w = vehicle.wheelsets;
        let bridge = bridge_section
            .resolve(ctx.files, n_w)
            .map_err(|e| e.within("bridge"))?;
        let mut contact: ContactNodeConfig = contact_section
            .resolve(ctx.files, n_w)
            .map_err(|e| e.within("contact"))?;
        if let Some(every) = ctx.load_jacobian {
            contact.load_jacobian = true;
            contact.load_jacobian_every_steps = every;
        }
        let mut bridge = bridge;
        let track: Option<TrackConfig> = if sections.contains_key("track") {
            Some(section(sections, "track")?)
        } else {
            None
        };
        if let Some(track) = &track {
            track
                .check()
                .map_err(|e| SectionError::from(e.within("track")))?;
            // The rails sit on the track model of the bridge node; the
            // irregularities are the contact's.
            if let Some(irregularities) = &track.irregularities {
                let r = irregularities
                    .resolve(ctx.files)
                    .map_err(|e| e.within("track.irregularities"))?
                    .realisation;
                contact.irregularities = Some(IrregularitySamples {
                    x_m: r.x_m,
                    alignment_m: r.alignment_m,
                    level_m: r.level_m,
                    cross_level_m: r.cross_level_m,
                    gauge_m: r.gauge_m,
                });
            }
        }
        check_node::<VehicleParticipant>("vehicle", &vehicle)?;
        // The contact node's cheap check (what `ContactParticipant::check`
        // runs), once: its parts answer the planning's questions below, and
        // its error keeps the key.
        let parts = contact.check().map_err(contact_error)?;
        let (left_onset_m, right_onset_m) = parts
            .flange_onsets()
            .map_err(|e| SectionError::key("contact", e.to_string()))?;
        let q0 = vehicle
            .mean_static_wheel_load_n()
            .map_err(|e| SectionError::key("vehicle", e))?;
        if let Some(track) = &track {
            // The track starts deflected under the load the wheelsets are
            // placed for (railbridge_bridge::track::coupled, "Start").
            let start = track.start_wheel_load_n.unwrap_or(q0);
            bridge.track = Some(TrackConfig {
                irregularities: None,
                start_wheel_load_n: Some(start),
                ..track.clone()
            });
        }
        if vehicle.static_wheelset_height_m.is_none() {
            let q = q0;
            let h = parts.static_axle_height_m(q).map_err(|e| {
                SectionError::key(
                    "contact",
                    format!("cannot place the wheelsets for the static wheel load {q:.1} N: {e}"),
                )
            })?;
            // On a track model the rails start at their static deflection.
            let sag = track
                .as_ref()
                .map_or(0.0, |t| t.static_rail_deflection_m(q));
            vehicle.static_wheelset_height_m = Some(h - sag);
        }
        let flange = FlangeContact {
            left_onset_m,
            right_onset_m,
        };
        let mut facts = serde_json::Map::new();
        facts.insert(
            FLANGE_CONTACT.into(),
            serde_json::to_value(flange).expect("plain data serializes"),
        );
        let safety = crate::safety::SafetyInputs {
            speed_m_s: vehicle.speed_m_s,
            start_x_m: vehicle.start_x_m,
            static_wheel_load_n: q0,
            axle_load_n: 2.0 * q0,
            friction: contact.material.friction,
            flange_angle_rad: parts
                .flange_angle_rad()
                .map_err(|e| SectionError::key("contact", e.to_string()))?,
            left_onset_m,
            right_onset_m,
            wheelset_x0_m: vehicle
                .vehicles()
                .map_err(|e| SectionError::key("vehicle", e))?
                .iter()
                .flat_map(|v| v.wheelsets.iter().map(|&b| v.bodies[b].design_cg_m.x))
                .collect(),
        };
        facts.insert(
            crate::safety::SAFETY_INPUTS.into(),
            serde_json::to_value(safety).expect("plain data serializes"),
        );
        Ok(Plan {
            nodes: vec![
                NodeSpec::new("vehicle", railbridge_vehicle::node::KIND, 0, &vehicle)?,
                NodeSpec::new("bridge", railbridge_bridge::node::KIND, 0, &bridge)?,
                NodeSpec::new("contact", railbridge_contact::node::KIND, 1, &contact)?,
            ],
            facts,
        })
    }
}
