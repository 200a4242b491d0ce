//! The [`Host`]: serves one [`Participant`] request by request, owning its
//! states, and the [`Endpoint`] every transport (zenoh, a test harness, the
//! orchestrator's in-process placement) talks to.
//!
//! The host enforces the protocol's order of commands (`schemas/WIRE.md` §6):
//! handshake, configure, initialize (repeatable), advance (repeatable within a
//! step; the first advance of step n+1 commits the trial of step n), commit,
//! shutdown. Anything out of order is answered with a `Failed` reply naming
//! the run, the node, the step and the time, and leaves the committed state
//! untouched.

use crate::checkpoint::Snapshot;
use crate::hht::Hht;
use crate::ids::{NodeId, RunId};
use crate::node_to_orchestrator::{self as n2o, Failure, Outputs, Reply};
use crate::orchestrator_to_node::{Command, Exchange, Request};
use crate::participant::{At, Participant, Setup};

/// Anything that answers protocol requests: a [`Host`], or a remote node
/// behind a transport. Object safe, so one table of node kinds can make any
/// of them.
pub trait Endpoint: Send {
    /// The node kind served.
    fn kind(&self) -> &str;
    /// The node id it answers as.
    fn node_id(&self) -> &NodeId;
    /// The run, once a handshake named it.
    fn run_id(&self) -> Option<&RunId>;
    /// Answers one request.
    fn handle(&mut self, request: &Request) -> Reply;
    /// Whether a `Shutdown` has been served.
    fn is_shut_down(&self) -> bool;
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    New,
    Introduced,
    Configured,
    /// A trial exists for step `step` (0 = initialization).
    Trial {
        step: u64,
    },
    /// Step `step` is committed.
    Committed {
        step: u64,
    },
    Shutdown,
}

/// Serves one [`Participant`]: turns requests into replies, owns the
/// committed, trial and spare states. Knows nothing of the transport.
pub struct Host<P: Participant> {
    participant: Option<P>,
    node_id: NodeId,
    run_id: Option<RunId>,
    phase: Phase,
    committed: Option<P::State>,
    trial: Option<P::State>,
    spare: Option<P::State>,
    /// The first step of the trial's window (its step for a single step).
    trial_first: u64,
    /// The states inside a window, kept as buffers from request to request.
    window: Vec<P::State>,
    /// Δt, from `Configure`.
    time_step_s: f64,
    software: String,
}

impl<P: Participant> Host<P> {
    /// A host that will answer as node `node_id` and build its participant at `Configure`.
    pub fn new(node_id: NodeId) -> Self {
        Self {
            participant: None,
            node_id,
            run_id: None,
            phase: Phase::New,
            committed: None,
            trial: None,
            spare: None,
            trial_first: 0,
            window: Vec::new(),
            time_step_s: 0.0,
            software: format!("railbridge {}", env!("CARGO_PKG_VERSION")),
        }
    }

    /// The participant, once configured (for tests and in-process inspection).
    pub fn participant(&self) -> Option<&P> {
        self.participant.as_ref()
    }

    /// The committed state (at t_n), once an initialization was committed.
    pub fn committed(&self) -> Option<&P::State> {
        self.committed.as_ref()
    }

    /// The state of the last `Initialize` or `Advance`, until it is committed.
    pub fn trial(&self) -> Option<&P::State> {
        self.trial.as_ref()
    }

    /// A failure reply (also used by transports for requests they cannot decode).
    pub fn failure(&self, step: u64, time_s: f64, message: impl Into<String>) -> Reply {
        failure(
            self.run_id.as_ref(),
            &self.node_id,
            step,
            time_s,
            message.into(),
        )
    }

    fn participant_ref(&self) -> Result<&P, String> {
        self.participant
            .as_ref()
            .ok_or_else(|| "the node is not configured".to_string())
    }

    /// Moves the trial into the committed slot, after the participant's own commit.
    fn commit_trial(&mut self) -> Result<(), String> {
        let mut trial = self
            .trial
            .take()
            .ok_or_else(|| "nothing to commit".to_string())?;
        let result = self.participant_ref()?.commit(&mut trial);
        if let Err(e) = result {
            self.trial = Some(trial);
            return Err(e.0);
        }
        self.spare = self.committed.replace(trial);
        Ok(())
    }

    /// `Advance` (one step) or `AdvanceWindow` (`steps.len()` steps) from the
    /// committed state: the outputs of every step; the state at the last
    /// step becomes the trial. The states inside a window are finished as
    /// converged steps are (`Participant::commit`), in buffers kept from
    /// request to request.
    fn advance(
        &mut self,
        request: &Request,
        steps: &[Exchange],
        phase: Phase,
    ) -> Result<Vec<Outputs>, String> {
        let step = request.step;
        let k = steps.len() as u64;
        let (in_sequence, commit_first) = match phase {
            // The first iteration of the next step (window).
            Phase::Committed { step: done } => (step == done + 1, false),
            // Another iteration of the same step (window): roll back and redo.
            Phase::Trial { .. } if step == self.trial_first => (self.trial_first > 0, false),
            // The first iteration of the next step commits the trial of
            // this one (saves a round trip per step).
            Phase::Trial { step: trial } => (step == trial + 1, true),
            _ => (false, false),
        };
        if !in_sequence {
            let what = if k == 1 { "advance" } else { "window" };
            return Err(format!(
                "{what} of step {step} out of sequence (node state: {phase:?})"
            ));
        }
        if commit_first {
            self.commit_trial()?;
            self.phase = Phase::Committed { step: step - 1 };
        }
        let Self {
            participant,
            committed,
            trial,
            spare,
            window,
            time_step_s,
            ..
        } = self;
        let participant = participant.as_ref().expect("configured");
        let committed = committed
            .as_ref()
            .expect("a committed state exists once a step is committed");
        // The trial is written into a buffer (the last trial, a spare, or a
        // copy of the committed state): no allocation per coupling iteration
        // once the run is going.
        let mut buffer = trial
            .take()
            .or_else(|| spare.take())
            .unwrap_or_else(|| committed.clone());
        while window.len() + 1 < steps.len() {
            window.push(committed.clone());
        }
        let mut outputs = Vec::with_capacity(steps.len());
        let mut failed = None;
        for (j, ex) in steps.iter().enumerate() {
            let t = if j == 0 {
                request.time_s
            } else {
                (step - 1 + j as u64) as f64 * *time_step_s
            };
            let split = j.min(window.len());
            let (before, after) = window.split_at_mut(split);
            let from = if j == 0 { committed } else { &before[j - 1] };
            let last = j + 1 == steps.len();
            let to = if last { &mut buffer } else { &mut after[0] };
            let at = At {
                step: step + j as u64,
                iteration: request.iteration,
            };
            let result = participant
                .advance_at(at, from, t, &ex.inputs, to)
                .and_then(|out| {
                    if !last {
                        participant.commit(to)?;
                    }
                    Ok(out)
                });
            match result {
                Ok(out) => outputs.push(out),
                Err(e) => {
                    failed = Some(if k == 1 {
                        e.0
                    } else {
                        format!(
                            "at step {} of the window of steps {step}–{}: {}",
                            step + j as u64,
                            step + k - 1,
                            e.0
                        )
                    });
                    break;
                }
            }
        }
        match failed {
            None => {
                self.trial = Some(buffer);
                self.trial_first = step;
                self.phase = Phase::Trial { step: step + k - 1 };
                Ok(outputs)
            }
            Some(message) => {
                // The buffer holds nothing valid: keep it as the spare, and
                // the step has no trial.
                self.spare = Some(buffer);
                self.phase = Phase::Committed { step: step - 1 };
                Err(message)
            }
        }
    }

    fn try_handle(&mut self, request: &Request) -> Result<Reply, String> {
        let step = request.step;
        match (&request.command, self.phase) {
            (_, Phase::Shutdown) => Err("the node has shut down".into()),
            (Command::Handshake(h), _) => {
                if h.node_id != self.node_id {
                    return Err(format!(
                        "the orchestrator expects node `{}`, this is node `{}`",
                        h.node_id, self.node_id
                    ));
                }
                self.run_id = Some(h.run_id.clone());
                if self.phase == Phase::New {
                    self.phase = Phase::Introduced;
                }
                Ok(Reply::Handshake(n2o::Handshake {
                    node_id: self.node_id.clone(),
                    kind: P::KIND.to_string(),
                    software: self.software.clone(),
                }))
            }
            (Command::Shutdown, _) => {
                self.phase = Phase::Shutdown;
                Ok(Reply::ShuttingDown)
            }
            (_, Phase::New) => Err("expected a handshake first".into()),
            (Command::Configure(c), Phase::Introduced) => {
                let hht = Hht::new(c.alpha).map_err(|e| e.to_string())?;
                if !(c.time_step_s.is_finite() && c.time_step_s > 0.0) {
                    return Err(format!(
                        "time step time_step_s = {} must be positive",
                        c.time_step_s
                    ));
                }
                self.time_step_s = c.time_step_s;
                let setup = Setup {
                    run_id: self.run_id.clone().expect("the handshake sets the run id"),
                    node_id: self.node_id.clone(),
                    time_step_s: c.time_step_s,
                    hht,
                };
                let prefix = format!("parameters of node `{}`", self.node_id);
                let config = crate::params::from_toml_str::<P::Config>(&c.parameters_toml)
                    .map_err(|e| format!("{prefix}: {e}"))?;
                P::check(&config).map_err(|e| format!("{prefix}: {e}"))?;
                let participant =
                    P::configure(&setup, config).map_err(|e| format!("{prefix}: {e}"))?;
                let interface = participant.interface();
                self.participant = Some(participant);
                self.phase = Phase::Configured;
                Ok(Reply::Configured(interface))
            }
            (Command::Configure(_), _) => Err("configured twice".into()),
            (_, Phase::Introduced) => Err("expected a configuration first".into()),
            (Command::Initialize(ex), Phase::Configured | Phase::Trial { step: 0 }) => {
                if step != 0 {
                    return Err(format!("initialize must be at step 0, got step {step}"));
                }
                let (state, out) = self
                    .participant_ref()?
                    .initialize_at(
                        At {
                            step: 0,
                            iteration: request.iteration,
                        },
                        &ex.inputs,
                    )
                    .map_err(|e| e.0)?;
                self.trial = Some(state);
                self.trial_first = 0;
                self.phase = Phase::Trial { step: 0 };
                Ok(Reply::Outputs(out))
            }
            (Command::Initialize(_), _) => Err("initialize after the run started".into()),
            (Command::Advance(ex), phase) => {
                let mut out = self.advance(request, std::slice::from_ref(ex), phase)?;
                Ok(Reply::Outputs(out.pop().expect("one output per step")))
            }
            (Command::AdvanceWindow(w), phase) => {
                if w.steps.is_empty() {
                    return Err("a window of no steps".into());
                }
                Ok(Reply::WindowOutputs(
                    self.advance(request, &w.steps, phase)?,
                ))
            }
            (Command::Commit, Phase::Trial { step: trial }) if trial == step => {
                self.commit_trial()?;
                self.phase = Phase::Committed { step };
                Ok(Reply::Committed)
            }
            // A commit sent again (its first reply was lost on the way):
            // the step is committed, nothing changes.
            (Command::Commit, Phase::Committed { step: done }) if done == step => {
                Ok(Reply::Committed)
            }
            (Command::Commit, phase) => Err(format!(
                "commit of step {step} without a trial of that step (node state: {phase:?})"
            )),
            (Command::Checkpoint, Phase::Committed { step: done }) if done == step => {
                let committed = self
                    .committed
                    .as_ref()
                    .expect("a committed state exists once a step is committed");
                let state = self.participant_ref()?.save(committed).map_err(|e| e.0)?;
                Ok(Reply::Checkpoint(Snapshot {
                    kind: P::KIND.to_string(),
                    state,
                }))
            }
            (Command::Checkpoint, phase) => Err(format!(
                "checkpoint of step {step}, which is not the committed step (node state: {phase:?})"
            )),
            // Right after the configuration (or again, if the first reply was
            // lost), before any step.
            (Command::Restore(snapshot), Phase::Configured | Phase::Committed { .. }) => {
                if snapshot.kind != P::KIND {
                    return Err(format!(
                        "a snapshot of a `{}` node cannot be restored into a `{}` node",
                        snapshot.kind,
                        P::KIND
                    ));
                }
                let state = self
                    .participant_ref()?
                    .restore(&snapshot.state)
                    .map_err(|e| e.0)?;
                self.committed = Some(state);
                self.trial = None;
                self.spare = None;
                self.phase = Phase::Committed { step };
                Ok(Reply::Restored)
            }
            (Command::Restore(_), phase) => Err(format!(
                "restore into a node that is not freshly configured (node state: {phase:?})"
            )),
        }
    }
}

impl<P: Participant> Endpoint for Host<P> {
    fn kind(&self) -> &str {
        P::KIND
    }

    fn node_id(&self) -> &NodeId {
        &self.node_id
    }

    fn run_id(&self) -> Option<&RunId> {
        self.run_id.as_ref()
    }

    fn handle(&mut self, request: &Request) -> Reply {
        match self.try_handle(request) {
            Ok(reply) => reply,
            Err(message) => self.failure(request.step, request.time_s, message),
        }
    }

    fn is_shut_down(&self) -> bool {
        self.phase == Phase::Shutdown
    }
}

impl Endpoint for Box<dyn Endpoint> {
    fn kind(&self) -> &str {
        (**self).kind()
    }
    fn node_id(&self) -> &NodeId {
        (**self).node_id()
    }
    fn run_id(&self) -> Option<&RunId> {
        (**self).run_id()
    }
    fn handle(&mut self, request: &Request) -> Reply {
        (**self).handle(request)
    }
    fn is_shut_down(&self) -> bool {
        (**self).is_shut_down()
    }
}

/// A `Failed` reply of node `node` (run `unknown` before the handshake).
pub fn failure(
    run: Option<&RunId>,
    node: &NodeId,
    step: u64,
    time_s: f64,
    message: String,
) -> Reply {
    Reply::Failed(Failure {
        run_id: run
            .cloned()
            .unwrap_or_else(|| RunId::new("unknown").expect("a valid id")),
        node_id: node.clone(),
        step,
        time_s,
        message,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::NodeHarness;
    use crate::node_to_orchestrator::{Interface, Outputs};
    use crate::orchestrator_to_node::{Exchange, Handshake};
    use crate::participant::ParticipantError;
    use crate::ports::{Port, PortSpec};

    /// x_{n+1} = x_n + input: enough to see commit and rollback.
    struct Accumulator;

    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct NoConfig {}

    impl Participant for Accumulator {
        const KIND: &'static str = "accumulator";
        type Config = NoConfig;
        type State = f64;
        fn configure(_: &Setup, _: NoConfig) -> Result<Self, ParticipantError> {
            Ok(Self)
        }
        fn interface(&self) -> Interface {
            Interface {
                inputs: vec![PortSpec {
                    name: "u".into(),
                    len: 1,
                }],
                outputs: vec![PortSpec {
                    name: "x".into(),
                    len: 1,
                }],
                monitors: vec![],
            }
        }
        fn initialize(&self, _: &[Port]) -> Result<(f64, Outputs), ParticipantError> {
            Ok((0.0, out(0.0)))
        }
        fn save(&self, state: &f64) -> Result<Vec<u8>, ParticipantError> {
            crate::checkpoint::to_bytes(state)
        }
        fn restore(&self, bytes: &[u8]) -> Result<f64, ParticipantError> {
            crate::checkpoint::from_bytes(bytes)
        }
        fn advance(
            &self,
            committed: &f64,
            _: f64,
            inputs: &[Port],
            trial: &mut f64,
        ) -> Result<Outputs, ParticipantError> {
            let u = inputs[0].values[0];
            if u.is_nan() {
                return Err(ParticipantError::new("u is NaN"));
            }
            *trial = committed + u;
            Ok(out(*trial))
        }
    }

    fn out(x: f64) -> Outputs {
        Outputs {
            outputs: vec![Port::new("x", vec![x])],
            monitors: vec![],
        }
    }

    fn x(reply: Result<Outputs, Failure>) -> f64 {
        reply.expect("outputs").outputs[0].values[0]
    }

    fn u(v: f64) -> Vec<Port> {
        vec![Port::new("u", vec![v])]
    }

    fn ready() -> NodeHarness<Host<Accumulator>> {
        let mut h = NodeHarness::<Host<Accumulator>>::host("acc");
        h.configure(0.1, 0.0, "").expect("configured");
        assert_eq!(x(h.initialize(&u(0.0))), 0.0);
        h.commit(0).expect("committed");
        h
    }

    #[test]
    fn repeated_advances_start_from_the_committed_state() {
        let mut h = ready();
        assert_eq!(x(h.advance(1, &u(1.0))), 1.0);
        assert_eq!(x(h.advance(1, &u(5.0))), 5.0, "iteration 2 rolls back");
        h.commit(1).unwrap();
        assert_eq!(x(h.advance(2, &u(1.0))), 6.0);
    }

    fn xs(reply: Result<Vec<Outputs>, Failure>) -> Vec<f64> {
        reply
            .expect("outputs")
            .iter()
            .map(|o| o.outputs[0].values[0])
            .collect()
    }

    /// A window of k steps is k advances chained, each from the state the
    /// one before reached: the same outputs as step by step; a window
    /// repeated rolls back to its start; the next window (or a `Commit` of
    /// its last step) commits it.
    #[test]
    fn a_window_is_its_steps_chained_and_rolls_back_as_a_whole() {
        let mut h = ready();
        let w = |a: f64, b: f64, c: f64| vec![u(a), u(b), u(c)];
        assert_eq!(xs(h.advance_window(1, &w(1.0, 2.0, 3.0))), [1.0, 3.0, 6.0]);
        assert_eq!(
            xs(h.advance_window(1, &w(1.0, 1.0, 1.0))),
            [1.0, 2.0, 3.0],
            "iteration 2 of the window rolls back to step 0"
        );
        assert!(
            h.advance_window(2, &w(1.0, 1.0, 1.0)).is_err(),
            "inside the window"
        );
        assert_eq!(
            xs(h.advance_window(4, &w(1.0, 0.0, 0.0))),
            [4.0, 4.0, 4.0],
            "the next window commits steps 1–3"
        );
        h.commit(6).expect("the window's last step");
        assert_eq!(x(h.advance(7, &u(1.0))), 5.0);
        // Step by step, the same numbers.
        let mut s = ready();
        let steps: Vec<f64> = [1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0]
            .iter()
            .enumerate()
            .map(|(i, v)| x(s.advance(i as u64 + 1, &u(*v))))
            .collect();
        assert_eq!(steps, [1.0, 2.0, 3.0, 4.0, 4.0, 4.0, 5.0]);
    }

    /// A step of a window that fails names its step, and leaves the
    /// committed state: the window can be redone.
    #[test]
    fn a_failed_window_names_its_step_and_keeps_the_committed_state() {
        let mut h = ready();
        let e = h
            .advance_window(1, &[u(1.0), u(f64::NAN), u(1.0)])
            .expect_err("a NaN input");
        assert!(
            e.message.contains("at step 2 of the window of steps 1–3") && e.message.contains("NaN"),
            "{}",
            e.message
        );
        assert!(h.commit(3).is_err(), "no trial");
        assert_eq!(xs(h.advance_window(1, &[u(2.0), u(2.0)])), [2.0, 4.0]);
        assert!(h.advance_window(3, &[]).is_err(), "a window of no steps");
    }

    #[test]
    fn the_next_steps_advance_commits_the_pending_trial() {
        let mut h = ready();
        assert_eq!(x(h.advance(1, &u(2.0))), 2.0);
        assert_eq!(x(h.advance(2, &u(1.0))), 3.0, "step 1 was committed");
        assert_eq!(
            x(h.advance(2, &u(4.0))),
            6.0,
            "iteration 2 of step 2 rolls back to step 1"
        );
        assert!(h.advance(4, &u(1.0)).is_err(), "no skipping steps");
    }

    /// A commit sent again (its reply was lost with a broken link) is
    /// acknowledged and changes nothing; a commit of another step is refused.
    #[test]
    fn a_commit_sent_again_is_acknowledged_and_changes_nothing() {
        let mut h = ready();
        assert_eq!(x(h.advance(1, &u(2.0))), 2.0);
        h.commit(1).unwrap();
        h.commit(1).expect("the same commit again");
        assert!(h.commit(2).is_err(), "no trial of step 2");
        assert_eq!(
            x(h.advance(2, &u(1.0))),
            3.0,
            "from the state committed once"
        );
    }

    #[test]
    fn a_failed_advance_leaves_the_committed_state_and_the_step_can_be_redone() {
        let mut h = ready();
        assert_eq!(x(h.advance(1, &u(2.0))), 2.0);
        h.commit(1).unwrap();
        let f = h.advance(2, &u(f64::NAN)).unwrap_err();
        assert!(f.message.contains("NaN"), "{}", f.message);
        assert!(h.commit(2).is_err(), "no trial to commit after a failure");
        assert_eq!(x(h.advance(2, &u(1.0))), 3.0);
    }

    #[test]
    fn out_of_order_commands_fail_with_node_step_and_time() {
        let mut h = ready();
        let f = h.advance(3, &u(1.0)).unwrap_err();
        assert_eq!((f.node_id.as_str(), f.step), ("acc", 3));
        assert_eq!(f.time_s, 0.2, "t_n of step 3 with Δt = 0.1");
        assert!(h.commit(1).is_err());
        let mut fresh = Host::<Accumulator>::new(NodeId::new("acc").unwrap());
        let reply = fresh.handle(&Request {
            step: 1,
            iteration: 1,
            time_s: 0.0,
            command: Command::Advance(Exchange { inputs: u(1.0) }),
        });
        assert!(matches!(reply, Reply::Failed(_)));
    }

    /// Reference: the run without a checkpoint. A snapshot of step 2,
    /// restored into a fresh node, goes on exactly as the node that wrote it;
    /// a checkpoint of an uncommitted step, a restore into a running node and
    /// a snapshot of another kind are refused.
    #[test]
    fn a_restored_snapshot_goes_on_as_the_node_that_wrote_it() {
        let mut h = ready();
        assert_eq!(x(h.advance(1, &u(2.0))), 2.0);
        assert_eq!(x(h.advance(2, &u(3.0))), 5.0);
        assert!(h.checkpoint(2).is_err(), "step 2 is not committed yet");
        h.commit(2).unwrap();
        let snapshot = h.checkpoint(2).expect("a snapshot");
        assert_eq!(snapshot.kind, "accumulator");
        assert!(h.checkpoint(1).is_err(), "only the committed step");
        let want = x(h.advance(3, &u(1.0)));
        let mut fresh = NodeHarness::<Host<Accumulator>>::host("acc");
        fresh.configure(0.1, 0.0, "").unwrap();
        fresh.restore(2, snapshot.clone()).expect("restored");
        fresh
            .restore(2, snapshot.clone())
            .expect("a restore sent again");
        assert_eq!(x(fresh.advance(3, &u(1.0))), want);
        assert!(
            fresh.restore(2, snapshot.clone()).is_err(),
            "not into a running node"
        );
        let mut other = NodeHarness::<Host<Accumulator>>::host("acc");
        other.configure(0.1, 0.0, "").unwrap();
        let foreign = Snapshot {
            kind: "bridge".into(),
            ..snapshot
        };
        let f = other.restore(2, foreign).unwrap_err();
        assert!(f.message.contains("`bridge`"), "{}", f.message);
    }

    /// A participant without `save`/`restore` says so, and stays usable.
    #[test]
    fn a_node_without_checkpoints_says_so() {
        struct Plain;
        impl Participant for Plain {
            const KIND: &'static str = "plain";
            type Config = NoConfig;
            type State = f64;
            fn configure(_: &Setup, _: NoConfig) -> Result<Self, ParticipantError> {
                Ok(Self)
            }
            fn interface(&self) -> Interface {
                Accumulator.interface()
            }
            fn initialize(&self, i: &[Port]) -> Result<(f64, Outputs), ParticipantError> {
                Accumulator.initialize(i)
            }
            fn advance(
                &self,
                c: &f64,
                t: f64,
                i: &[Port],
                trial: &mut f64,
            ) -> Result<Outputs, ParticipantError> {
                Accumulator.advance(c, t, i, trial)
            }
        }
        let mut h = NodeHarness::<Host<Plain>>::host("p");
        h.configure(0.1, 0.0, "").unwrap();
        h.initialize(&u(0.0)).unwrap();
        h.commit(0).unwrap();
        let f = h.checkpoint(0).unwrap_err();
        assert!(
            f.message.contains(crate::checkpoint::NOT_SUPPORTED),
            "{}",
            f.message
        );
        assert_eq!(x(h.advance(1, &u(1.0))), 1.0);
    }

    #[test]
    fn parameters_are_parsed_once_and_a_bad_key_is_named() {
        let mut h = NodeHarness::<Host<Accumulator>>::host("acc");
        let f = h.configure(0.1, 0.0, "colour = 3").unwrap_err();
        assert!(
            f.message.contains("parameters of node `acc`") && f.message.contains("colour"),
            "{}",
            f.message
        );
    }

    #[test]
    fn handshake_to_the_wrong_node_is_refused() {
        let mut host = Host::<Accumulator>::new(NodeId::new("a").unwrap());
        let hs = Command::Handshake(Handshake {
            run_id: RunId::new("r").unwrap(),
            node_id: NodeId::new("b").unwrap(),
        });
        let Reply::Failed(f) = host.handle(&Request {
            step: 0,
            iteration: 0,
            time_s: 0.0,
            command: hs,
        }) else {
            panic!()
        };
        assert!(
            f.message.contains("`b`") && f.message.contains("`a`"),
            "{}",
            f.message
        );
    }
}
