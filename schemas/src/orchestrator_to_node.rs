//! Messages on the edge orchestrator → node (the query payloads).

use crate::checkpoint::Snapshot;
use crate::ids::{NodeId, RunId};
use crate::ports::Port;
use serde::{Deserialize, Serialize};

/// One request from the orchestrator to a node. Exactly one per edge per
/// coupling iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Request {
    /// Step index n of the step being computed (0 during initialization).
    pub step: u64,
    /// Coupling iteration k within the step, from 1 (0 for non-iterative commands).
    pub iteration: u32,
    /// Time t_n at the start of the step, in seconds.
    pub time_s: f64,
    /// What to do.
    pub command: Command,
}

/// What the orchestrator asks of a node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Command {
    /// First contact: the orchestrator's identity. The node replies with its own.
    Handshake(Handshake),
    /// The node's configuration for the run.
    Configure(Configure),
    /// Outputs at the initial time t_0 from the initial state and these inputs
    /// (inputs at t_0). May be repeated until the initial data converge;
    /// nothing is committed until [`Command::Commit`].
    Initialize(Exchange),
    /// Advance from the committed state at t_n by Δt with these inputs at
    /// t_{n+1}, and return the outputs at t_{n+1}. A pure function of the
    /// committed state and the inputs: repeating it gives the same outputs.
    /// The first `Advance` of step n+1 commits the pending trial of step n.
    Advance(Exchange),
    /// Make the state of the last `Initialize`/`Advance` the committed state.
    Commit,
    /// The run is over (or aborted): release resources and stop serving.
    Shutdown,
    /// The committed state of step `step` as a [`Snapshot`] (the step must
    /// be committed: explicitly, by a `Commit` first). Changes nothing.
    Checkpoint,
    /// Right after `Configure`: make this snapshot of step `step` the
    /// committed state, as if the node had run up to it. The next request is
    /// the `Advance` of step `step` + 1.
    Restore(Snapshot),
    /// Waveform iteration over a time window of k = `steps.len()` steps
    /// (`[coupling] window_steps`): advance from the committed state at t_n
    /// (`Request::time_s`) through steps n+1 … n+k (`Request::step` is n+1),
    /// step n+j under the inputs `steps[j−1]` (at t_{n+j}), and return the
    /// outputs at every t_{n+j}. Each step of the window is an ordinary
    /// HHT-α step from the state the previous one reached (and finished as a
    /// converged step is); the state at t_{n+k} is the window's trial. A pure
    /// function of the committed state and the inputs, like `Advance`; the
    /// first request of the next window (or step) commits the trial, and a
    /// `Commit` names the window's last step.
    AdvanceWindow(Window),
}

/// The inputs of a time window ([`Command::AdvanceWindow`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// The inputs of each step of the window, in time order.
    pub steps: Vec<Exchange>,
}

/// The orchestrator's identity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Handshake {
    /// The run.
    pub run_id: RunId,
    /// The node id the orchestrator expects to be talking to.
    pub node_id: NodeId,
}

/// Configuration of a node for one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Configure {
    /// Time step Δt in seconds (the same for every node of the run).
    pub time_step_s: f64,
    /// HHT-α parameter α ∈ [−1/3, 0] (the same for every node of the run).
    pub alpha: f64,
    /// The node's own parameters: the TOML text of its section of the case.
    pub parameters_toml: String,
}

/// Input data of one exchange.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Exchange {
    /// Values of the node's input ports.
    pub inputs: Vec<Port>,
}
