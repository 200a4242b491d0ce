//! Messages on the edge node → orchestrator (the reply payloads).

use crate::checkpoint::Snapshot;
use crate::ids::{NodeId, RunId};
use crate::ports::{Port, PortSpec};
use serde::{Deserialize, Serialize};

/// One reply of a node to one [`crate::orchestrator_to_node::Request`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Reply {
    /// The node's identity, answering a handshake.
    Handshake(Handshake),
    /// The node's interface, answering a configuration.
    Configured(Interface),
    /// Outputs of an `Initialize` or `Advance`.
    Outputs(Outputs),
    /// The last trial state is now committed.
    Committed,
    /// The node is shutting down.
    ShuttingDown,
    /// The request failed; the node keeps its committed state.
    Failed(Failure),
    /// The committed state, answering a `Checkpoint`.
    Checkpoint(Snapshot),
    /// The snapshot of a `Restore` is now the committed state.
    Restored,
    /// Outputs at every step of an `AdvanceWindow`, in time order.
    WindowOutputs(Vec<Outputs>),
}

/// The node's identity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Handshake {
    /// The node's id.
    pub node_id: NodeId,
    /// What kind of participant this is (e.g. `bridge`, `example-oscillator-mass1`).
    pub kind: String,
    /// Free text: program name and version.
    pub software: String,
}

/// The ports a node reads and writes, and the names of its monitored values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Interface {
    /// Ports the node reads, in every exchange.
    pub inputs: Vec<PortSpec>,
    /// Ports the node writes, in every exchange.
    pub outputs: Vec<PortSpec>,
    /// Names of the scalar values the node reports for the result files.
    pub monitors: Vec<String>,
}

/// Outputs of one exchange.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Values of the node's output ports.
    pub outputs: Vec<Port>,
    /// Monitored values, in the order of [`Interface::monitors`].
    pub monitors: Vec<f64>,
}

/// A failure inside a node: it names the run, the node, the step and the time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failure {
    /// The run.
    pub run_id: RunId,
    /// The node that failed.
    pub node_id: NodeId,
    /// Step index of the request.
    pub step: u64,
    /// Time t_n of the request, seconds.
    pub time_s: f64,
    /// What went wrong.
    pub message: String,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "node `{}` failed at step {} (t = {} s) of run {}: {}",
            self.node_id, self.step, self.time_s, self.run_id, self.message
        )
    }
}
