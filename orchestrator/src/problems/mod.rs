//! Problems: what a coupled case computes, as plug-ins of the run.
//!
//! A [`Problem`] reads its own sections of a case (every table besides
//! `[run]`, `[coupling]` and `[placement]`), resolves the files they name
//! through the [`FileReader`] it is given, and plans its nodes in one pass:
//! which nodes, of which kinds, in which stage of the serial scheme, with
//! which parameters. Planning is cheap — no node is configured, nothing
//! expensive (an eigenproblem, a contact table, a static equilibrium) is
//! computed: the nodes do that, once, when they are configured.
//!
//! | problem | file | nodes |
//! |---|---|---|
//! | `vehicle-bridge` | [`vehicle_bridge`] | `vehicle`, `bridge` (stage 0), `contact` (stage 1) |
//! | `two-mass-oscillator` | [`oscillator`] | `mass1` (stage 0), `mass2` (stage 1) |

pub mod oscillator;
pub mod vehicle_bridge;

use railbridge_schemas::files::{FileReader, SectionError};
use railbridge_schemas::hht::Hht;
use railbridge_schemas::ids::NodeId;
use railbridge_schemas::params::ParamError;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// One node of a run: who it is and what it runs.
#[derive(Debug, Clone)]
pub struct NodeSpec {
    /// The node id.
    pub id: NodeId,
    /// The participant kind (`railbridge node KIND`).
    pub kind: String,
    /// Stage in the serial-implicit scheme.
    pub stage: usize,
    /// The node's parameters (TOML text), sent with `Configure`.
    pub parameters_toml: String,
}

impl NodeSpec {
    /// Node `id` of kind `kind` in stage `stage`, with `parameters` written as TOML.
    pub fn new<C: Serialize>(
        id: &str,
        kind: &str,
        stage: usize,
        parameters: &C,
    ) -> Result<Self, SectionError> {
        Ok(Self {
            id: NodeId::new(id).map_err(|e| SectionError::key(id, e.to_string()))?,
            kind: kind.to_string(),
            stage,
            parameters_toml: railbridge_schemas::params::to_toml_string(parameters)
                .map_err(|e| SectionError::from(e).within(id))?,
        })
    }
}

/// What planning gives: the nodes, and facts of the problem for `summary.json`.
#[derive(Debug, Clone, Default)]
pub struct Plan {
    /// The nodes of the run.
    pub nodes: Vec<NodeSpec>,
    /// Facts of the problem, written at the top level of `summary.json`
    /// (e.g. `flange_contact` of a vehicle–bridge run).
    pub facts: serde_json::Map<String, serde_json::Value>,
}

/// What a problem is told besides its sections.
pub struct PlanContext<'a> {
    /// Δt of the run, s.
    pub time_step_s: f64,
    /// HHT-α of the run.
    pub hht: Hht,
    /// Reads the files the sections name.
    pub files: &'a dyn FileReader,
    /// The coupling takes Newton steps with the Jacobian port
    /// ([`crate::coupling::jacobian::JACOBIAN_PORT`], `acceleration = { kind =
    /// "jacobian" }`), evaluated every this many steps: the node that can
    /// write it is told to.
    pub load_jacobian: Option<u64>,
}

/// A coupled problem (module docs).
pub trait Problem: Send + Sync {
    /// Its name in `[run] problem`.
    fn name(&self) -> &'static str;
    /// One line for `railbridge run --help`.
    fn about(&self) -> &'static str;
    /// The sections of a case it needs.
    fn sections(&self) -> &'static [&'static str];
    /// The sections of a case it reads if they are given (default none).
    fn optional_sections(&self) -> &'static [&'static str] {
        &[]
    }
    /// The node kinds it places.
    fn kinds(&self) -> &'static [&'static str];
    /// Whether one of its nodes can write the Jacobian port of
    /// `acceleration = { kind = "jacobian" }`
    /// ([`crate::coupling::jacobian::JACOBIAN_PORT`]; default no).
    fn writes_load_jacobian(&self) -> bool {
        false
    }
    /// Plans the nodes from the case's problem sections. Keys of errors are
    /// full dotted paths (`vehicle.speed_kmh`).
    fn plan(&self, ctx: &PlanContext<'_>, sections: &toml::Table) -> Result<Plan, SectionError>;
}

/// Section `name` of `sections`, deserialized (the error names the key
/// inside the section); a missing section is an error naming it.
pub fn section<T: DeserializeOwned>(sections: &toml::Table, name: &str) -> Result<T, SectionError> {
    let value = sections
        .get(name)
        .cloned()
        .ok_or_else(|| SectionError::key(name, format!("expected a [{name}] section")))?;
    railbridge_schemas::params::from_value(value).map_err(|e: ParamError| e.within(name).into())
}

/// Refuses the sections a problem does not read, and requires those it does.
pub fn check_sections(problem: &dyn Problem, sections: &toml::Table) -> Result<(), SectionError> {
    let wanted = problem.sections();
    let optional = problem.optional_sections();
    let list = wanted
        .iter()
        .chain(optional)
        .map(|s| format!("[{s}]"))
        .collect::<Vec<_>>()
        .join(", ");
    if let Some(extra) = sections
        .keys()
        .find(|k| !wanted.contains(&k.as_str()) && !optional.contains(&k.as_str()))
    {
        return Err(SectionError::key(
            extra.as_str(),
            format!(
                "problem `{}` does not read a [{extra}] section (it reads {list})",
                problem.name()
            ),
        ));
    }
    if let Some(missing) = wanted.iter().find(|s| !sections.contains_key(**s)) {
        return Err(SectionError::key(
            *missing,
            format!("problem `{}` needs a [{missing}] section", problem.name()),
        ));
    }
    Ok(())
}
