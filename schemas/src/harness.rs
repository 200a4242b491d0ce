//! [`NodeHarness`]: drives one node through the protocol without a network —
//! handshake and configure, initialize, advance, commit, shutdown — and
//! replays a recorded exchange within a tolerance.
//!
//! It talks to any [`Endpoint`]: a [`Host`] of a participant in the same
//! process (every node crate's tests), or a node behind a transport (a
//! conformance check of an external node). Requests carry the step and t_n
//! the orchestrator would send: step n of a run with time step Δt starts at
//! t_n = (n − 1) Δt, and step 0 is the initialization at t₀ = 0.
//!
//! A [`Recording`] is the list of (request, reply) pairs one node saw in a run
//! (`railbridge run --record DIR` writes one per node); it is encoded with the
//! protocol's own codec (`codec::encode`), schema version first.

use crate::checkpoint::Snapshot;
use crate::host::{Endpoint, Host};
use crate::ids::{NodeId, RunId};
use crate::node_to_orchestrator::{Failure, Interface, Outputs, Reply};
use crate::orchestrator_to_node::{Command, Configure, Exchange, Handshake, Request, Window};
use crate::participant::Participant;
use crate::ports::Port;
use serde::{Deserialize, Serialize};

/// One request a node received and the reply it gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recorded {
    /// The request.
    pub request: Request,
    /// The node's reply.
    pub reply: Reply,
}

/// Every exchange of one node in one run, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recording {
    /// The node.
    pub node_id: NodeId,
    /// Its kind.
    pub kind: String,
    /// The exchanges, in the order they happened.
    pub exchanges: Vec<Recorded>,
}

/// How close a replayed value must be to the recorded one:
/// |a − b| ≤ `absolute` + `relative` · |b|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// Absolute part.
    pub absolute: f64,
    /// Relative part.
    pub relative: f64,
}

impl Tolerance {
    /// Bit for bit.
    pub const EXACT: Tolerance = Tolerance {
        absolute: 0.0,
        relative: 0.0,
    };

    fn holds(&self, a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a - b).abs() <= self.absolute + self.relative * b.abs()
    }
}

/// Where a replay departed from the recording.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("exchange {index} (step {step}, {command}): {what}")]
pub struct ReplayMismatch {
    /// Index of the exchange in the recording.
    pub index: usize,
    /// Its step.
    pub step: u64,
    /// The command, by name.
    pub command: &'static str,
    /// What differs.
    pub what: String,
}

/// The name of a command, for messages.
pub fn command_name(command: &Command) -> &'static str {
    match command {
        Command::Handshake(_) => "handshake",
        Command::Configure(_) => "configure",
        Command::Initialize(_) => "initialize",
        Command::Advance(_) => "advance",
        Command::Commit => "commit",
        Command::Shutdown => "shutdown",
        Command::Checkpoint => "checkpoint",
        Command::Restore(_) => "restore",
        Command::AdvanceWindow(_) => "window",
    }
}

/// Drives one node (module docs).
pub struct NodeHarness<E: Endpoint> {
    endpoint: E,
    node_id: NodeId,
    run_id: RunId,
    time_step_s: f64,
    iteration: u32,
    last_step: u64,
    recording: Option<Vec<Recorded>>,
}

impl<P: Participant> NodeHarness<Host<P>> {
    /// A harness around a fresh [`Host`] of `P` that answers as node `node`.
    ///
    /// # Panics
    /// If `node` is not a valid node id (a test's own typo).
    pub fn host(node: &str) -> Self {
        let id = NodeId::new(node).expect("a valid node id");
        Self::over(Host::new(id.clone()), id)
    }

    /// The participant, once configured.
    pub fn participant(&self) -> Option<&P> {
        self.endpoint.participant()
    }
}

impl<E: Endpoint> NodeHarness<E> {
    /// A harness around `endpoint`, which answers as node `node_id`.
    pub fn over(endpoint: E, node_id: NodeId) -> Self {
        Self {
            endpoint,
            node_id,
            run_id: RunId::new("harness").expect("a valid id"),
            time_step_s: 1.0,
            iteration: 0,
            last_step: 0,
            recording: None,
        }
    }

    /// The endpoint.
    pub fn endpoint(&self) -> &E {
        &self.endpoint
    }

    /// The endpoint, for a caller that goes on without the harness (e.g. a
    /// configured node handed to a coupling loop).
    pub fn into_endpoint(self) -> E {
        self.endpoint
    }

    /// Keeps every exchange from now on, for [`NodeHarness::take_recording`].
    pub fn record(&mut self) {
        self.recording = Some(Vec::new());
    }

    /// The exchanges kept since [`NodeHarness::record`].
    pub fn take_recording(&mut self) -> Recording {
        Recording {
            node_id: self.node_id.clone(),
            kind: self.endpoint.kind().to_string(),
            exchanges: self.recording.take().unwrap_or_default(),
        }
    }

    /// Sets Δt, from which the requests' t_n is computed (what
    /// [`NodeHarness::configure`] does; for a caller that sends its own
    /// `Configure`).
    pub fn set_time_step(&mut self, time_step_s: f64) {
        self.time_step_s = time_step_s;
    }

    /// Sends `command` as the orchestrator would at step `step` (t_n from
    /// the configured Δt) and returns the raw reply.
    pub fn request(&mut self, step: u64, command: Command) -> Reply {
        let iterative = matches!(
            command,
            Command::Initialize(_) | Command::Advance(_) | Command::AdvanceWindow(_)
        );
        if iterative {
            self.iteration = if step == self.last_step {
                self.iteration + 1
            } else {
                1
            };
            self.last_step = step;
        }
        let request = Request {
            step,
            iteration: if iterative { self.iteration } else { 0 },
            time_s: self.t_n(step),
            command,
        };
        self.send(&request)
    }

    /// t_n of step `step`: (step − 1) Δt, and 0 for the initialization.
    pub fn t_n(&self, step: u64) -> f64 {
        step.saturating_sub(1) as f64 * self.time_step_s
    }

    fn send(&mut self, request: &Request) -> Reply {
        let reply = self.endpoint.handle(request);
        if let Some(r) = self.recording.as_mut() {
            r.push(Recorded {
                request: request.clone(),
                reply: reply.clone(),
            });
        }
        reply
    }

    fn unexpected(&self, step: u64, what: &str, reply: Reply) -> Failure {
        match reply {
            Reply::Failed(f) => f,
            other => Failure {
                run_id: self.run_id.clone(),
                node_id: self.node_id.clone(),
                step,
                time_s: self.t_n(step),
                message: format!("answered {other:?} where {what} was expected"),
            },
        }
    }

    /// Handshake and `Configure` with Δt, α and the parameters as TOML text;
    /// the node's interface.
    pub fn configure(
        &mut self,
        time_step_s: f64,
        alpha: f64,
        parameters_toml: &str,
    ) -> Result<Interface, Failure> {
        self.time_step_s = time_step_s;
        let hs = Command::Handshake(Handshake {
            run_id: self.run_id.clone(),
            node_id: self.node_id.clone(),
        });
        match self.request(0, hs) {
            Reply::Handshake(_) => {}
            other => return Err(self.unexpected(0, "a handshake", other)),
        }
        let c = Command::Configure(Configure {
            time_step_s,
            alpha,
            parameters_toml: parameters_toml.to_string(),
        });
        match self.request(0, c) {
            Reply::Configured(i) => Ok(i),
            other => Err(self.unexpected(0, "an interface", other)),
        }
    }

    /// [`NodeHarness::configure`] with parameters given as a value (written as TOML).
    pub fn configure_with<C: Serialize>(
        &mut self,
        time_step_s: f64,
        alpha: f64,
        parameters: &C,
    ) -> Result<Interface, Failure> {
        let text = crate::params::to_toml_string(parameters).map_err(|e| Failure {
            run_id: self.run_id.clone(),
            node_id: self.node_id.clone(),
            step: 0,
            time_s: 0.0,
            message: format!("cannot write the parameters as TOML: {e}"),
        })?;
        self.configure(time_step_s, alpha, &text)
    }

    fn outputs(&mut self, step: u64, command: Command) -> Result<Outputs, Failure> {
        match self.request(step, command) {
            Reply::Outputs(o) => Ok(o),
            other => Err(self.unexpected(step, "outputs", other)),
        }
    }

    /// `Initialize` with these inputs at t₀ (repeatable).
    pub fn initialize(&mut self, inputs: &[Port]) -> Result<Outputs, Failure> {
        let ex = Exchange {
            inputs: inputs.to_vec(),
        };
        self.outputs(0, Command::Initialize(ex))
    }

    /// `Advance` of step `step` (≥ 1) with these inputs at t_{n+1}: repeated
    /// for the same step, a coupling iteration; the first of the next step
    /// commits the last one.
    pub fn advance(&mut self, step: u64, inputs: &[Port]) -> Result<Outputs, Failure> {
        let ex = Exchange {
            inputs: inputs.to_vec(),
        };
        self.outputs(step, Command::Advance(ex))
    }

    /// `AdvanceWindow` of the steps `first` … `first` + k − 1 with the
    /// inputs of each (k = `inputs.len()`): the outputs of every step.
    pub fn advance_window(
        &mut self,
        first: u64,
        inputs: &[Vec<Port>],
    ) -> Result<Vec<Outputs>, Failure> {
        let window = Window {
            steps: inputs
                .iter()
                .map(|i| Exchange { inputs: i.clone() })
                .collect(),
        };
        match self.request(first, Command::AdvanceWindow(window)) {
            Reply::WindowOutputs(o) if o.len() == inputs.len() => Ok(o),
            other => Err(self.unexpected(first, "the outputs of a window", other)),
        }
    }

    /// `Commit` of step `step`.
    pub fn commit(&mut self, step: u64) -> Result<(), Failure> {
        match self.request(step, Command::Commit) {
            Reply::Committed => Ok(()),
            other => Err(self.unexpected(step, "a commit", other)),
        }
    }

    /// `Checkpoint` of the committed step `step`: the node's snapshot.
    pub fn checkpoint(&mut self, step: u64) -> Result<Snapshot, Failure> {
        match self.request(step, Command::Checkpoint) {
            Reply::Checkpoint(s) => Ok(s),
            other => Err(self.unexpected(step, "a snapshot", other)),
        }
    }

    /// `Restore` of a snapshot of step `step` (right after `Configure`).
    pub fn restore(&mut self, step: u64, snapshot: Snapshot) -> Result<(), Failure> {
        match self.request(step, Command::Restore(snapshot)) {
            Reply::Restored => Ok(()),
            other => Err(self.unexpected(step, "a restore", other)),
        }
    }

    /// `Shutdown`.
    pub fn shutdown(&mut self) -> Result<(), Failure> {
        match self.request(0, Command::Shutdown) {
            Reply::ShuttingDown => Ok(()),
            other => Err(self.unexpected(0, "a shutdown", other)),
        }
    }

    /// Sends every recorded request and compares each reply with the recorded
    /// one: the same variant and shape, every number within `tolerance`, the
    /// same failure messages. Returns the number of exchanges replayed.
    pub fn replay(
        &mut self,
        recording: &Recording,
        tolerance: Tolerance,
    ) -> Result<usize, ReplayMismatch> {
        for (index, rec) in recording.exchanges.iter().enumerate() {
            let reply = self.send(&rec.request);
            if let Err(what) = compare(&reply, &rec.reply, tolerance) {
                return Err(ReplayMismatch {
                    index,
                    step: rec.request.step,
                    command: command_name(&rec.request.command),
                    what,
                });
            }
        }
        Ok(recording.exchanges.len())
    }
}

fn compare_values(what: &str, got: &[f64], want: &[f64], tol: Tolerance) -> Result<(), String> {
    if got.len() != want.len() {
        return Err(format!(
            "{what}: {} values, recorded {}",
            got.len(),
            want.len()
        ));
    }
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        if !tol.holds(*a, *b) {
            return Err(format!("{what}[{i}] = {a:e}, recorded {b:e}"));
        }
    }
    Ok(())
}

/// Compares a reply with a recorded one (see [`NodeHarness::replay`]).
pub fn compare(got: &Reply, want: &Reply, tol: Tolerance) -> Result<(), String> {
    match (got, want) {
        (Reply::Handshake(a), Reply::Handshake(b)) => {
            if (&a.node_id, &a.kind) == (&b.node_id, &b.kind) {
                Ok(())
            } else {
                Err(format!(
                    "handshake of a `{}` node `{}`, recorded a `{}` node `{}`",
                    a.kind, a.node_id, b.kind, b.node_id
                ))
            }
        }
        (Reply::Configured(a), Reply::Configured(b)) => {
            if a == b {
                Ok(())
            } else {
                Err(format!("interface {a:?}, recorded {b:?}"))
            }
        }
        (Reply::Outputs(a), Reply::Outputs(b)) => {
            if a.outputs.len() != b.outputs.len() {
                return Err(format!(
                    "{} output ports, recorded {}",
                    a.outputs.len(),
                    b.outputs.len()
                ));
            }
            for (pa, pb) in a.outputs.iter().zip(&b.outputs) {
                if pa.name != pb.name {
                    return Err(format!("port `{}`, recorded `{}`", pa.name, pb.name));
                }
                compare_values(&format!("port `{}`", pa.name), &pa.values, &pb.values, tol)?;
            }
            compare_values("monitors", &a.monitors, &b.monitors, tol)
        }
        (Reply::Committed, Reply::Committed) | (Reply::ShuttingDown, Reply::ShuttingDown) => Ok(()),
        (Reply::Failed(a), Reply::Failed(b)) => {
            if a.message == b.message {
                Ok(())
            } else {
                Err(format!(
                    "failed with `{}`, recorded `{}`",
                    a.message, b.message
                ))
            }
        }
        (a, b) => Err(format!("answered {a:?}, recorded {b:?}")),
    }
}
