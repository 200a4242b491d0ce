//! `[coupling]` of a case: the scheme, the convergence measures, the
//! predictor and the acceleration, with preCICE's names. The case file
//! imports these types; the coupling engine never imports the case.

use super::accelerator::Accelerator;
use railbridge_schemas::params::ParamError;
use serde::{Deserialize, Serialize};

/// `[coupling]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingSection {
    /// Serial (Gauss–Seidel) or parallel (Jacobi) implicit coupling.
    #[serde(default)]
    pub scheme: Scheme,
    /// Coupling iterations allowed per step.
    pub max_iterations: u32,
    /// What to do when `max_iterations` is reached without convergence.
    #[serde(default)]
    pub on_max_iterations: OnMaxIterations,
    /// Absolute convergence measure on the fixed-point residual.
    pub absolute_tolerance: Option<f64>,
    /// Relative convergence measure on the fixed-point residual.
    pub relative_tolerance: Option<f64>,
    /// Whether all given convergence measures must hold, or any one suffices.
    #[serde(default)]
    pub convergence: Combine,
    /// Acceleration of the fixed-point iteration.
    #[serde(default)]
    pub acceleration: Acceleration,
    /// The first iterate of a step: the last converged coupling data
    /// (`constant`) or its linear extrapolation from the last two steps.
    #[serde(default)]
    pub predictor: Predictor,
    /// Waveform iteration: the steps of one time window, whose coupling data
    /// are iterated together (default 1: step by step; see
    /// [`super::Coupler::advance_window`]).
    #[serde(default = "default_window_steps")]
    pub window_steps: u32,
}

fn default_window_steps() -> u32 {
    1
}

/// Most steps of a time window (`window_steps`).
pub const MAX_WINDOW_STEPS: u32 = 1000;

/// The first iterate x⁰_{n+1} of a step's coupling data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Predictor {
    /// x⁰_{n+1} = x_n, the converged data of the last step.
    #[default]
    Constant,
    /// x⁰_{n+1} = 2 x_n − x_{n−1} (constant after the first step): exact for
    /// data that moves linearly in time, such as the contact points of a
    /// vehicle at constant speed.
    Linear,
}

/// How the convergence measures combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Combine {
    /// Every measure given must hold (preCICE's default).
    #[default]
    All,
    /// Any one measure suffices (preCICE's `suffices="true"` on every measure).
    Any,
}

/// Coupling schemes, with preCICE's names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Participants run in stages; later stages see this iteration's outputs
    /// of earlier stages. Only the data fed back to earlier stages is iterated.
    #[default]
    SerialImplicit,
    /// Every participant runs at once on the previous iterate of all data
    /// (one round trip per iteration); all exchanged data is iterated.
    ParallelImplicit,
}

impl Scheme {
    /// The name used in case files and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::SerialImplicit => "serial-implicit",
            Self::ParallelImplicit => "parallel-implicit",
        }
    }
}

/// What happens when a step does not converge in `max_iterations`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnMaxIterations {
    /// Stop the run with an error.
    #[default]
    Error,
    /// Warn, commit the step and go on.
    Warn,
}

/// Acceleration of the coupling iterations: one arm per [`Accelerator`].
///
/// A new accelerator is one file implementing [`Accelerator`] and one arm
/// here (with its arm in [`Acceleration::build`] and [`Acceleration::check`]).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(
    tag = "kind",
    rename_all = "kebab-case",
    deny_unknown_fields,
    try_from = "toml::Table"
)]
pub enum Acceleration {
    /// x_{k+1} = x̃_k (plain fixed-point iteration).
    None,
    /// x_{k+1} = x_k + ω (x̃_k − x_k) with a constant ω ∈ (0, 1].
    Constant {
        /// ω.
        relaxation: f64,
    },
    /// Aitken's dynamic under-relaxation (Küttler & Wall), ω reset to
    /// `initial_relaxation` at the first iteration of every step.
    Aitken {
        /// ω of the first iteration of a step.
        initial_relaxation: f64,
    },
    /// Interface quasi-Newton with a least-squares inverse Jacobian
    /// (IQN-ILS, preCICE's default for implicit coupling; see
    /// [`super::iqn_ils`]).
    IqnIls {
        /// ω of the first iteration when no secant information exists yet.
        initial_relaxation: f64,
        /// Converged steps whose secant columns are reused (default 8).
        #[serde(default = "default_reuse_steps")]
        reuse_steps: usize,
        /// QR filter: drop a column whose new direction is below this
        /// fraction of its norm (default 1e-2).
        #[serde(default = "default_iqn_filter")]
        filter: f64,
    },
    /// Interface quasi-Newton with a multi-vector inverse Jacobian kept from
    /// step to step (IQN-IMVJ, see [`super::iqn_imvj`]).
    IqnImvj {
        /// ω of the first iterations, before any Jacobian exists.
        initial_relaxation: f64,
        /// QR filter, as for IQN-ILS (default 1e-2).
        #[serde(default = "default_iqn_filter")]
        filter: f64,
    },
    /// Newton steps with the derivative a node returns of its coupling
    /// outputs (port `load_jacobian`) and a secant model of the rest of the
    /// loop (see [`super::jacobian`]).
    Jacobian {
        /// ω of the very first iteration, before any secant pair exists.
        initial_relaxation: f64,
        /// Converged steps whose secant pairs are kept (default 20).
        #[serde(default = "default_jacobian_reuse_steps")]
        reuse_steps: usize,
        /// QR filter, as for IQN-ILS (default 1e-2).
        #[serde(default = "default_iqn_filter")]
        filter: f64,
        /// The writer evaluates the Jacobian at the first iteration of every
        /// this many steps (default 10); the last one holds in between.
        #[serde(default = "default_jacobian_every_steps")]
        every_steps: u64,
    },
}

/// [`Acceleration`] tagged by its table's key instead of `kind`: serde reads
/// an internally tagged enum from a buffer that forgets where a value was, so
/// `{ kind = "iqn-ils", reuse_steps = -1 }` is read as `{ iqn-ils = { reuse_steps = -1 } }`
/// and its error names `reuse_steps`.
#[derive(Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
enum ByKey {
    None {},
    Constant {
        relaxation: f64,
    },
    Aitken {
        initial_relaxation: f64,
    },
    IqnIls {
        initial_relaxation: f64,
        #[serde(default = "default_reuse_steps")]
        reuse_steps: usize,
        #[serde(default = "default_iqn_filter")]
        filter: f64,
    },
    IqnImvj {
        initial_relaxation: f64,
        #[serde(default = "default_iqn_filter")]
        filter: f64,
    },
    Jacobian {
        initial_relaxation: f64,
        #[serde(default = "default_jacobian_reuse_steps")]
        reuse_steps: usize,
        #[serde(default = "default_iqn_filter")]
        filter: f64,
        #[serde(default = "default_jacobian_every_steps")]
        every_steps: u64,
    },
}

impl TryFrom<toml::Table> for Acceleration {
    type Error = ParamError;

    fn try_from(mut table: toml::Table) -> Result<Self, ParamError> {
        const KINDS: &str =
            "\"none\", \"constant\", \"aitken\", \"iqn-ils\", \"iqn-imvj\" or \"jacobian\"";
        let kind = match table.remove("kind") {
            Some(toml::Value::String(kind)) => kind,
            Some(other) => {
                return Err(ParamError::key(
                    "kind",
                    format!("expected {KINDS}, got {other}"),
                ));
            }
            None => {
                return Err(ParamError::key(
                    "kind",
                    format!("missing: expected {KINDS}"),
                ));
            }
        };
        let mut by_key = toml::Table::new();
        by_key.insert(kind.clone(), toml::Value::Table(table));
        let read = railbridge_schemas::params::from_value::<ByKey>(toml::Value::Table(by_key))
            .map_err(|e| match e.key.as_deref() {
                // Inside the kind's table: the key within the acceleration.
                Some(k) if k.starts_with(&format!("{kind}.")) => {
                    ParamError::key(&k[kind.len() + 1..], e.message)
                }
                Some(k) if k == kind => ParamError::message(e.message),
                _ => ParamError::key("kind", e.message),
            })?;
        Ok(match read {
            ByKey::None {} => Self::None,
            ByKey::Constant { relaxation } => Self::Constant { relaxation },
            ByKey::Aitken { initial_relaxation } => Self::Aitken { initial_relaxation },
            ByKey::IqnIls {
                initial_relaxation,
                reuse_steps,
                filter,
            } => Self::IqnIls {
                initial_relaxation,
                reuse_steps,
                filter,
            },
            ByKey::IqnImvj {
                initial_relaxation,
                filter,
            } => Self::IqnImvj {
                initial_relaxation,
                filter,
            },
            ByKey::Jacobian {
                initial_relaxation,
                reuse_steps,
                filter,
                every_steps,
            } => Self::Jacobian {
                initial_relaxation,
                reuse_steps,
                filter,
                every_steps,
            },
        })
    }
}

fn default_reuse_steps() -> usize {
    8
}
fn default_jacobian_reuse_steps() -> usize {
    20
}
fn default_jacobian_every_steps() -> u64 {
    10
}
fn default_iqn_filter() -> f64 {
    1e-2
}

impl Default for Acceleration {
    fn default() -> Self {
        Self::Aitken {
            initial_relaxation: 0.5,
        }
    }
}

/// Largest number of past steps whose secant columns IQN-ILS may keep.
pub const MAX_REUSE_STEPS: usize = 1000;

fn relaxation_in_unit_interval(key: &str, w: f64) -> Result<(), ParamError> {
    if w > 0.0 && w <= 1.0 {
        Ok(())
    } else {
        Err(ParamError::key(
            key,
            format!("expected ω in (0, 1], got {w}"),
        ))
    }
}

fn qr_filter_in_unit_interval(filter: f64) -> Result<(), ParamError> {
    if filter > 0.0 && filter < 1.0 {
        Ok(())
    } else {
        Err(ParamError::key(
            "filter",
            format!("expected a QR filter threshold in (0, 1), got {filter}"),
        ))
    }
}

impl Acceleration {
    /// The accelerator this arm names.
    pub fn build(&self) -> Box<dyn Accelerator> {
        match *self {
            Self::None => Box::new(super::relaxation::ConstantRelaxation::new(1.0)),
            Self::Constant { relaxation } => {
                Box::new(super::relaxation::ConstantRelaxation::new(relaxation))
            }
            Self::Aitken { initial_relaxation } => {
                Box::new(super::aitken::Aitken::new(initial_relaxation))
            }
            Self::IqnIls {
                initial_relaxation,
                reuse_steps,
                filter,
            } => Box::new(super::iqn_ils::IqnIls::new(
                initial_relaxation,
                reuse_steps,
                filter,
            )),
            Self::IqnImvj {
                initial_relaxation,
                filter,
            } => Box::new(super::iqn_imvj::IqnImvj::new(initial_relaxation, filter)),
            Self::Jacobian {
                initial_relaxation,
                reuse_steps,
                filter,
                ..
            } => Box::new(super::jacobian::JacobianNewton::new(
                initial_relaxation,
                reuse_steps,
                filter,
            )),
        }
    }

    /// Checks the values (keys relative to `acceleration`).
    pub fn check(&self) -> Result<(), ParamError> {
        match *self {
            Self::None => Ok(()),
            Self::Constant { relaxation } => relaxation_in_unit_interval("relaxation", relaxation),
            Self::Aitken { initial_relaxation } => {
                relaxation_in_unit_interval("initial_relaxation", initial_relaxation)
            }
            Self::IqnImvj {
                initial_relaxation,
                filter,
            } => {
                relaxation_in_unit_interval("initial_relaxation", initial_relaxation)?;
                qr_filter_in_unit_interval(filter)
            }
            Self::IqnIls {
                initial_relaxation,
                reuse_steps,
                filter,
            }
            | Self::Jacobian {
                initial_relaxation,
                reuse_steps,
                filter,
                ..
            } => {
                if let Self::Jacobian { every_steps: 0, .. } = self {
                    return Err(ParamError::key("every_steps", "expected at least 1 step"));
                }
                relaxation_in_unit_interval("initial_relaxation", initial_relaxation)?;
                qr_filter_in_unit_interval(filter)?;
                if reuse_steps > MAX_REUSE_STEPS {
                    return Err(ParamError::key(
                        "reuse_steps",
                        format!("expected at most {MAX_REUSE_STEPS} steps, got {reuse_steps}"),
                    ));
                }
                Ok(())
            }
        }
    }
}

impl CouplingSection {
    /// Checks the values that the types cannot (keys relative to `[coupling]`).
    pub fn check(&self) -> Result<(), ParamError> {
        if self.max_iterations == 0 {
            return Err(ParamError::key("max_iterations", "expected at least 1"));
        }
        if !(1..=MAX_WINDOW_STEPS).contains(&self.window_steps) {
            return Err(ParamError::key(
                "window_steps",
                format!(
                    "expected 1 to {MAX_WINDOW_STEPS} steps per window, got {}",
                    self.window_steps
                ),
            ));
        }
        if self.absolute_tolerance.is_none() && self.relative_tolerance.is_none() {
            return Err(ParamError::message(
                "expected at least one of `absolute_tolerance`, `relative_tolerance`",
            ));
        }
        for (key, tol) in [
            ("absolute_tolerance", self.absolute_tolerance),
            ("relative_tolerance", self.relative_tolerance),
        ] {
            if let Some(t) = tol
                && !(t.is_finite() && t > 0.0)
            {
                return Err(ParamError::key(
                    key,
                    format!("expected a positive tolerance, got {t}"),
                ));
            }
        }
        if self.window_steps > 1 && matches!(self.acceleration, Acceleration::Jacobian { .. }) {
            return Err(ParamError::key(
                "window_steps",
                format!(
                    "acceleration kind \"jacobian\" takes Newton steps step by step: expected \
                     window_steps = 1, got {}",
                    self.window_steps
                ),
            ));
        }
        self.acceleration
            .check()
            .map_err(|e| e.within("acceleration"))
    }
}
