//! The contract between a node library and the protocol, free of I/O.
//!
//! A node library implements [`Participant`] with two associated types: its
//! [`Participant::Config`], the typed parameters that arrive (as TOML) with
//! `Configure` and are deserialized once, by the host, with [`crate::params`];
//! and its [`Participant::State`], the state of the node at one instant.
//!
//! The participant never owns a state. The [`crate::host::Host`] owns three:
//!
//! - the **committed** state, at t_n;
//! - the **trial** state, at t_{n+1}, of the last `Advance` (or `Initialize`);
//! - a **spare**, the state committed before the last commit, kept only so that
//!   the next trial reuses its allocations.
//!
//! [`Participant::advance`] takes the participant by `&self` and the committed
//! state by `&` reference, and writes the trial into a buffer: so "an
//! `Advance` is a pure function of the committed state and its inputs" is what
//! the types say, and a repeated coupling iteration is a rollback for free.
//! The host commits by moving the trial into the committed slot (after
//! [`Participant::commit`] has finished it), and checks the order of the
//! commands; every error it returns names the run, the node, the step and the
//! time.

use crate::hht::Hht;
use crate::ids::{NodeId, RunId};
use crate::node_to_orchestrator::{Interface, Outputs};
use crate::ports::Port;
use serde::de::DeserializeOwned;

/// What a node is told once, before the run, besides its parameters.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The run.
    pub run_id: RunId,
    /// This node's id.
    pub node_id: NodeId,
    /// Time step Δt, seconds (the same for every node of the run).
    pub time_step_s: f64,
    /// HHT-α parameters of the run.
    pub hht: Hht,
}

impl Setup {
    /// A setup for tests and checks: run `local`, node `node`.
    pub fn local(node: &str, time_step_s: f64, hht: Hht) -> Result<Self, crate::ids::InvalidId> {
        Ok(Self {
            run_id: RunId::new("local")?,
            node_id: NodeId::new(node)?,
            time_step_s,
            hht,
        })
    }
}

/// Which exchange a call serves: the request's step (of a window: the
/// window's first step + j for its j-th step) and coupling iteration (1 for
/// the first of a step). What a participant may compute *besides* the
/// physics, such as a derivative wanted only at the first iteration of a
/// step; the outputs remain a pure function of the committed state, the
/// inputs and this.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct At {
    /// Step (0: the initialization).
    pub step: u64,
    /// Coupling iteration within the step (1-based).
    pub iteration: u32,
}

/// An error of a participant, in its own words. The host adds run, node, step and time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ParticipantError(pub String);

impl ParticipantError {
    /// An error with this message.
    pub fn new(message: impl Into<String>) -> Self {
        Self(message.into())
    }
}

/// A node library, as the protocol sees it (module docs).
///
/// The order of calls is the host's business: `configure` once, then
/// `initialize` (repeatable) and `advance` (repeatable within a step), each
/// trial finished by `commit` before it becomes the committed state.
pub trait Participant: Sized + Send + 'static {
    /// The node kind: what the handshake reply names and the orchestrator
    /// checks exactly, e.g. `bridge`.
    const KIND: &'static str;

    /// The parameters of `Configure`, deserialized once by the host (unknown
    /// keys should be refused: `#[serde(deny_unknown_fields)]`).
    type Config: DeserializeOwned;

    /// The state of the node at one instant (committed, trial or spare).
    type State: Clone + Send;

    /// Checks a configuration without building anything expensive (no
    /// eigenproblem, contact table or static equilibrium): what a cheap
    /// `railbridge validate` runs. Default: nothing beyond deserialization.
    fn check(config: &Self::Config) -> Result<(), ParticipantError> {
        let _ = config;
        Ok(())
    }

    /// Builds the participant from its parameters; everything expensive is
    /// done here, once.
    fn configure(setup: &Setup, config: Self::Config) -> Result<Self, ParticipantError>;

    /// The ports the node reads and writes and the names of its monitors.
    fn interface(&self) -> Interface;

    /// The state at t₀ and its outputs, from the inputs at t₀. May be called
    /// again (the initial data are iterated like a step); the state it
    /// returns becomes committed on the host's commit. The first call carries
    /// all-zero inputs.
    fn initialize(&self, inputs: &[Port]) -> Result<(Self::State, Outputs), ParticipantError>;

    /// Advances from `committed` at `t_n` by Δt under `inputs` (at t_{n+1})
    /// and writes the state at t_{n+1} into `trial`; returns the outputs at
    /// t_{n+1}.
    ///
    /// `trial` is a buffer that holds an earlier state of this participant
    /// (a stale trial, or an old committed state): it is there so that no
    /// allocation is needed, and must be overwritten whole.
    fn advance(
        &self,
        committed: &Self::State,
        t_n: f64,
        inputs: &[Port],
        trial: &mut Self::State,
    ) -> Result<Outputs, ParticipantError>;

    /// [`Participant::initialize`] for the exchange `at` (the default ignores it).
    fn initialize_at(
        &self,
        at: At,
        inputs: &[Port],
    ) -> Result<(Self::State, Outputs), ParticipantError> {
        let _ = at;
        self.initialize(inputs)
    }

    /// [`Participant::advance`] for the exchange `at` (the default ignores it).
    fn advance_at(
        &self,
        at: At,
        committed: &Self::State,
        t_n: f64,
        inputs: &[Port],
        trial: &mut Self::State,
    ) -> Result<Outputs, ParticipantError> {
        let _ = at;
        self.advance(committed, t_n, inputs, trial)
    }

    /// Finishes a converged trial before it becomes the committed state, for
    /// work only a converged step needs (default: nothing). A function of the
    /// trial alone.
    fn commit(&self, trial: &mut Self::State) -> Result<(), ParticipantError> {
        let _ = trial;
        Ok(())
    }

    /// The committed state as bytes, for a checkpoint ([`crate::checkpoint`]):
    /// everything a later `advance` reads, so that [`Participant::restore`]
    /// of these bytes, in a fresh participant of the same configuration,
    /// gives the same outputs bit for bit. Default: checkpoints are not
    /// supported ([`crate::checkpoint::NOT_SUPPORTED`]).
    fn save(&self, state: &Self::State) -> Result<Vec<u8>, ParticipantError> {
        let _ = state;
        Err(ParticipantError::new(crate::checkpoint::NOT_SUPPORTED))
    }

    /// The state of the bytes of [`Participant::save`]. Default: checkpoints
    /// are not supported.
    fn restore(&self, bytes: &[u8]) -> Result<Self::State, ParticipantError> {
        let _ = bytes;
        Err(ParticipantError::new(crate::checkpoint::NOT_SUPPORTED))
    }
}
