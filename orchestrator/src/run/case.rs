//! Coupled-run case files (`railbridge run CASE.toml`).
//!
//! ```toml
//! [run]
//! problem = "two-mass-oscillator"   # which problem (crate::problems)
//! time_step_s = 0.01
//! end_time_s = 10.0
//! alpha = 0.0                       # HHT-α, in [-1/3, 0]
//!
//! [coupling]                        # crate::coupling::settings
//! scheme = "serial-implicit"        # or "parallel-implicit" (with iqn-ils)
//! max_iterations = 50
//! on_max_iterations = "error"       # or "warn": commit the step anyway and say so
//! absolute_tolerance = 1e-12        # ‖x̃ − x‖₂ ≤ this (omit to disable)
//! relative_tolerance = 1e-12        # ‖x̃ − x‖₂ ≤ this × ‖x̃‖₂ (omit to disable)
//! convergence = "any"               # "all" (default): every measure must hold; "any": one suffices
//! acceleration = { kind = "aitken", initial_relaxation = 0.5 }
//!
//! [placement]                       # crate::run::placement::PlacementSection
//! mode = "spawned"                  # "in-process" or "external"
//! listen = ["tcp/127.0.0.1:0"]      # where the orchestrator listens (port 0: the OS picks)
//! node_timeout_s = 30.0
//!
//! [oscillator]                      # the problem's own sections
//! ...
//! ```
//!
//! `[run]`, `[coupling]` and `[placement]` are the run's; every other table
//! belongs to the problem, which reads it with the types of the node crates.

use crate::coupling::settings::CouplingSection;
use crate::input::InputError;
use crate::run::placement::PlacementSection;
use railbridge_schemas::params::ParamError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A coupled-run case.
#[derive(Debug, Clone)]
pub struct Case {
    /// Time stepping and the problem.
    pub run: RunSection,
    /// The coupling scheme.
    pub coupling: CouplingSection,
    /// Where the nodes run.
    pub placement: PlacementSection,
    /// The problem's own sections (`[vehicle]`, `[oscillator]`, …).
    pub sections: toml::Table,
}

/// Most time steps a run may plan: ten million (12.8 h of wall time at the
/// viaduct's 4.6 ms a step; a few minutes for the oscillator).
pub const MAX_STEPS: u64 = 10_000_000;

/// How far `end_time_s / time_step_s` may be from a whole number, relative:
/// decimal step sizes such as 0.001 are not exact in binary.
const STEP_COUNT_SLACK: f64 = 1e-9;

/// `[run]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// The problem: which participants take part (`crate::problems`).
    pub problem: String,
    /// Δt, seconds.
    pub time_step_s: f64,
    /// End time, seconds: a whole number of time steps, at most [`MAX_STEPS`].
    pub end_time_s: f64,
    /// HHT-α parameter, in [−1/3, 0].
    #[serde(default)]
    pub alpha: f64,
}

impl RunSection {
    /// Checks the values (keys relative to `[run]`).
    pub fn check(&self) -> Result<(), ParamError> {
        if !(self.time_step_s.is_finite() && self.time_step_s > 0.0) {
            return Err(ParamError::key(
                "time_step_s",
                format!(
                    "expected a positive time step in seconds, got {}",
                    self.time_step_s
                ),
            ));
        }
        if !(self.end_time_s.is_finite() && self.end_time_s >= self.time_step_s) {
            return Err(ParamError::key(
                "end_time_s",
                format!(
                    "expected an end time of at least one time step ({} s), got {}",
                    self.time_step_s, self.end_time_s
                ),
            ));
        }
        let steps = self.end_time_s / self.time_step_s;
        if steps > MAX_STEPS as f64 {
            return Err(ParamError::key(
                "end_time_s",
                format!(
                    "expected at most {MAX_STEPS} time steps of {} s (an end time up to {} s), got {steps:.3e} steps",
                    self.time_step_s,
                    MAX_STEPS as f64 * self.time_step_s
                ),
            ));
        }
        if (steps - steps.round()).abs() > STEP_COUNT_SLACK * steps.max(1.0) {
            return Err(ParamError::key(
                "end_time_s",
                format!(
                    "expected a whole number of time steps of {} s, got {} s = {steps:.4} steps \
                     (the run would end at {} s); use end_time_s = {} or {}",
                    self.time_step_s,
                    self.end_time_s,
                    steps.round() * self.time_step_s,
                    steps.floor() * self.time_step_s,
                    steps.ceil() * self.time_step_s,
                ),
            ));
        }
        if railbridge_schemas::hht::Hht::new(self.alpha).is_err() {
            return Err(ParamError::key(
                "alpha",
                format!("expected HHT-α in [-1/3, 0], got {}", self.alpha),
            ));
        }
        Ok(())
    }
}

/// Removes table `name` from the case and deserializes it (the error names
/// the key within it).
fn take<T: serde::de::DeserializeOwned>(
    sections: &mut toml::Table,
    name: &'static str,
    path: &Path,
) -> Result<T, InputError> {
    let value = sections
        .remove(name)
        .ok_or_else(|| InputError::key(path, name, format!("expected a [{name}] section")))?;
    railbridge_schemas::params::from_value(value)
        .map_err(|e| InputError::param(path, e.within(name)))
}

impl Case {
    /// Reads and checks a case file (its own sections; the problem's are
    /// checked when it is planned).
    pub fn load(path: &Path) -> Result<Self, InputError> {
        let mut sections: toml::Table = crate::input::load_toml(path)?;
        let named =
            |section: &'static str| move |e: ParamError| InputError::param(path, e.within(section));
        let run: RunSection = take(&mut sections, "run", path)?;
        run.check().map_err(named("run"))?;
        let coupling: CouplingSection = take(&mut sections, "coupling", path)?;
        coupling.check().map_err(named("coupling"))?;
        let placement: PlacementSection = if sections.contains_key("placement") {
            take(&mut sections, "placement", path)?
        } else {
            PlacementSection::default()
        };
        placement.check().map_err(named("placement"))?;
        let mut placement = placement;
        if let Some(t) = &mut placement.tls {
            // Relative to the case file, and there, so `validate` says so too.
            let base = path.parent().unwrap_or(Path::new("."));
            for (key, file) in [
                ("ca_file", &mut t.ca_file),
                ("cert_file", &mut t.cert_file),
                ("key_file", &mut t.key_file),
            ] {
                if file.is_relative() {
                    *file = base.join(&*file);
                }
                if !file.is_file() {
                    return Err(InputError::key(
                        path,
                        &format!("placement.tls.{key}"),
                        format!(
                            "expected a readable PEM file, {} is not one",
                            file.display()
                        ),
                    ));
                }
            }
        }
        Ok(Self {
            run,
            coupling,
            placement,
            sections,
        })
    }

    /// Number of steps of the run.
    pub fn steps(&self) -> u64 {
        (self.run.end_time_s / self.run.time_step_s).round() as u64
    }
}
