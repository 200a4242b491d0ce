//! The coupling engine: fixed-point iterations inside each HHT-α step.
//!
//! ## Data flow
//!
//! Every node declares the ports it reads and writes. The scheme arranges the
//! nodes in *stages*: in the serial-implicit scheme each stage runs after the
//! previous one and sees this iteration's outputs of earlier stages; in the
//! parallel-implicit scheme there is one stage and everybody sees the previous
//! iterate. A port read by a node of the same or an earlier stage than its
//! writer closes a loop: it is **coupling data**, and the fixed point is sought
//! on it (for vehicle–bridge runs, the contact loads in the serial scheme).
//! All port values live in one flat vector ([`layout::PortLayout`]), the
//! coupling data first.
//!
//! ## Step n → n+1
//!
//! 0. the first iterate x⁰ is the last converged coupling data, or its linear
//!    extrapolation ([`predictor`]); initialization starts from zeros;
//!
//! then, at iteration k:
//!
//! 1. each stage in order: its nodes get `Advance` (or `Initialize`) with
//!    their inputs — coupling data from the iterate x_k, other data fresh
//!    from earlier stages — and return their outputs at t_{n+1}; the nodes
//!    of one stage at the same time (for vehicle–bridge runs: the vehicle
//!    and the bridge advance under the loads, then the contact evaluates the
//!    loads from both kinematics);
//! 2. the coupling data they produced is x̃_k = H(x_k);
//! 3. the residual r_k = x̃_k − x_k is tested against the convergence
//!    measures ([`measures`]);
//! 4. converged: the step is done, and every node commits (implicitly, with
//!    the first request of the next step, or by [`Coupler::finish`] after the
//!    last step); otherwise an [`accelerator::Accelerator`] forms x_{k+1}
//!    (constant relaxation, Aitken, IQN-ILS, IQN-IMVJ, the Jacobian scheme:
//!    [`settings::Acceleration`]; the last also reads the other ports of the
//!    iteration, [`accelerator::Accelerator::observe`]) and
//!    the nodes roll back by simply advancing again from their committed
//!    states.
//!
//! ## Time windows (waveform iteration)
//!
//! With `window_steps = k` > 1 the loop above runs on windows of k steps
//! (preCICE v3's waveform iteration, with the inputs of every step
//! exchanged instead of an interpolant): each node gets one
//! `AdvanceWindow` per iteration with its inputs at t_{n+1} … t_{n+k},
//! advances through the k HHT-α steps in order (step n+j from the state
//! step n+j−1 reached, under the inputs at t_{n+j}: the same instants as k
//! single steps) and returns its outputs at every step. The iterate x is the
//! coupling data of all k steps one after the other, predicted step by step
//! (x⁰_{n+j} = x_n + j (x_n − x_{n−1})), accelerated as one vector, and
//! converged when the measures hold at every step. A window costs one round
//! trip per stage and iteration instead of k; at the fixed point each step
//! satisfies the same equations as step by step, so the results agree
//! within the coupling tolerance (the test
//! `a_time_window_converges_to_the_step_by_step_results`). The last window
//! of a run may be shorter; checkpoints are taken at windows' ends.
//!
//! Because every node's `Advance` is a pure function of its committed state
//! and its inputs, the engine gives the same numbers whatever the placement
//! of the nodes and whatever else runs beside them.

pub mod accelerator;
pub mod aitken;
pub mod iqn_ils;
pub mod iqn_imvj;
pub mod jacobian;
pub mod layout;
pub mod measures;
pub mod predictor;
pub mod qr;
pub mod relaxation;
pub mod secant;
pub mod settings;
pub mod vector;

use accelerator::Accelerator;
use layout::PortLayout;
use measures::Measures;
use predictor::PredictorState;
use railbridge_schemas::checkpoint::Snapshot;
use railbridge_schemas::ids::NodeId;
use railbridge_schemas::node_to_orchestrator::{Interface, Outputs, Reply};
use railbridge_schemas::orchestrator_to_node::{Command, Exchange, Request, Window};
use railbridge_schemas::ports::Port;
use settings::{Acceleration, CouplingSection, OnMaxIterations, Scheme};
use std::collections::BTreeMap;

/// Errors of the coupling loop.
#[derive(Debug, thiserror::Error)]
pub enum CouplingError {
    /// The transport failed (a node is gone, a timeout, a version mismatch…).
    #[error(transparent)]
    Bus(#[from] anyhow::Error),
    /// A node answered with a failure.
    #[error("{0}")]
    Node(railbridge_schemas::node_to_orchestrator::Failure),
    /// A node answered with something that does not fit the protocol.
    #[error("node `{node}` answered {what}")]
    Protocol {
        /// The node.
        node: NodeId,
        /// What it answered, and what was expected.
        what: String,
    },
    /// The interfaces of the nodes do not fit together.
    #[error("the nodes' interfaces do not fit: {0}")]
    Interface(String),
    /// A node (or the accelerator) cannot be checkpointed or restored.
    #[error("{what}: {message}")]
    Checkpoint {
        /// The node, if a node failed.
        node: Option<NodeId>,
        /// Who, in words (`node `x``, `the accelerator`).
        what: String,
        /// Why.
        message: String,
    },
    /// A step did not converge.
    #[error(
        "the step did not converge in {iterations} coupling iterations: residual {residual:.3e}{hint}"
    )]
    NotConverged {
        /// Step index (the run's error names it with the time).
        step: u64,
        /// t_n.
        time_s: f64,
        /// Iterations made.
        iterations: u32,
        /// Last residual ‖r‖₂.
        residual: f64,
        /// What to try, when the settings are known to converge badly (empty
        /// or starting with "; ").
        hint: &'static str,
    },
}

/// How requests reach nodes: sends each request to its node (the requests of
/// one call concurrently) and returns the replies in the same order.
pub trait Bus {
    /// Exchange one request with each listed node (by index).
    fn exchange(&mut self, calls: &[(usize, Request)]) -> anyhow::Result<Vec<Reply>>;
}

/// A node as the coupler knows it.
#[derive(Debug, Clone)]
pub struct NodeInfo {
    /// Its id.
    pub id: NodeId,
    /// Its declared interface.
    pub interface: Interface,
}

/// Result of one converged (or accepted) step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// Coupling iterations used.
    pub iterations: u32,
    /// ‖r‖₂ over all coupling data at the last iteration.
    pub residual: f64,
    /// Whether the convergence measures held (false only with `on_max_iterations = "warn"`).
    pub converged: bool,
    /// Monitored values of every node, in node order.
    pub monitors: Vec<f64>,
    /// Round trips of the step: exchanges with the nodes, each a set of
    /// requests in flight together (one per stage and iteration).
    pub round_trips: u32,
}

/// Where a node's input comes from.
#[derive(Debug, Clone)]
struct InputSlot {
    name: String,
    slot: usize,
}

/// The fixed-point coupling of a set of nodes (module docs).
pub struct Coupler {
    nodes: Vec<NodeInfo>,
    stages: Vec<Vec<usize>>,
    /// Each node's inputs, as slots of the layout.
    inputs: Vec<Vec<InputSlot>>,
    layout: PortLayout,
    /// The converged coupling data and the last values of the other ports
    /// (of the last step of the last window).
    values: Vec<f64>,
    /// The window's iterate: the coupling data and the last values of the
    /// other ports, step after step (`layout.len()` values each).
    wv: Vec<f64>,
    /// This iteration's outputs of every step of the window (x̃ for the coupling data).
    wf: Vec<f64>,
    /// The window's coupling data, one step after the other: the iterate and
    /// the outputs, for the accelerator (windows of more than one step).
    xw: Vec<f64>,
    xtw: Vec<f64>,
    /// One step's residual and scale factors.
    step_residual: Vec<f64>,
    step_scale: Vec<f64>,
    /// Whether each slot was written in this iteration.
    produced: Vec<bool>,
    residual: Vec<f64>,
    scale: Vec<f64>,
    /// Monitored values of every node at every step of the window.
    wmonitors: Vec<Vec<Vec<f64>>>,
    max_iterations: u32,
    on_max_iterations: OnMaxIterations,
    measures: Measures,
    predictor: PredictorState,
    accelerator: Box<dyn Accelerator>,
    /// Appended to a step that does not converge ([`CouplingError::NotConverged`]).
    hint: &'static str,
    /// Steps committed unconverged (`on_max_iterations = "warn"`).
    unconverged: u64,
    /// The converged step whose commit is still implicit.
    uncommitted: Option<(u64, f64)>,
    /// Exchanges with the nodes since the last accepted step.
    round_trips: u32,
    /// Steps of a time window (`window_steps` of the settings).
    window_steps: usize,
}

/// Unconverged steps logged one by one with `on_max_iterations = "warn"`;
/// the rest are only counted (a stalled run would otherwise log every step).
const WARN_UNCONVERGED: u64 = 10;

/// What to try when a step of `settings` does not converge, if the settings
/// are known to converge badly.
fn not_converged_hint(settings: &CouplingSection) -> &'static str {
    match (settings.scheme, settings.acceleration) {
        // The Jacobi iteration of the parallel scheme has its eigenvalues in ±
        // pairs (each node sees the other's previous iterate); Aitken's one
        // relaxation factor cannot damp both signs, and stalls.
        (Scheme::ParallelImplicit, Acceleration::Aitken { .. }) => {
            "; Aitken's relaxation stalls on the parallel-implicit scheme: \
             use acceleration = { kind = \"iqn-ils\", initial_relaxation = 0.5 }"
        }
        _ => "",
    }
}

impl Coupler {
    /// Arranges `nodes` for `settings.scheme`, with the accelerator the
    /// settings name. `stage_of[i]` is the stage of node i in the serial
    /// scheme (ignored by the parallel scheme).
    pub fn new(
        nodes: Vec<NodeInfo>,
        stage_of: &[usize],
        settings: &CouplingSection,
    ) -> Result<Self, CouplingError> {
        Self::with_accelerator(nodes, stage_of, settings, settings.acceleration.build())
    }

    /// As [`Coupler::new`], with any accelerator (the settings' acceleration is ignored).
    pub fn with_accelerator(
        nodes: Vec<NodeInfo>,
        stage_of: &[usize],
        settings: &CouplingSection,
        accelerator: Box<dyn Accelerator>,
    ) -> Result<Self, CouplingError> {
        check_monitors(&nodes)?;
        let mut writer: BTreeMap<&str, (usize, u32)> = BTreeMap::new();
        for (i, n) in nodes.iter().enumerate() {
            for p in &n.interface.outputs {
                if writer.insert(&p.name, (i, p.len)).is_some() {
                    return Err(CouplingError::Interface(format!(
                        "port `{}` has two writers",
                        p.name
                    )));
                }
            }
        }
        let stage = |i: usize| match settings.scheme {
            Scheme::SerialImplicit => stage_of[i],
            Scheme::ParallelImplicit => 0,
        };
        let n_stages = (0..nodes.len()).map(stage).max().map_or(0, |m| m + 1);
        let mut stages = vec![Vec::new(); n_stages];
        for i in 0..nodes.len() {
            stages[stage(i)].push(i);
        }
        let mut coupling = std::collections::BTreeSet::new();
        for (i, n) in nodes.iter().enumerate() {
            for p in &n.interface.inputs {
                let Some(&(w, len)) = writer.get(p.name.as_str()) else {
                    return Err(CouplingError::Interface(format!(
                        "node `{}` reads port `{}`, which nobody writes",
                        n.id, p.name
                    )));
                };
                if len != p.len {
                    return Err(CouplingError::Interface(format!(
                        "node `{}` reads port `{}` as {} values, its writer `{}` writes {len}",
                        n.id, p.name, p.len, nodes[w].id
                    )));
                }
                if stage(i) <= stage(w) {
                    coupling.insert(p.name.clone());
                }
            }
        }
        let layout = PortLayout::new(
            writer
                .iter()
                .map(|(name, &(w, len))| {
                    (name.to_string(), w, len as usize, coupling.contains(*name))
                })
                .collect(),
        );
        let inputs = nodes
            .iter()
            .map(|n| {
                n.interface
                    .inputs
                    .iter()
                    .map(|p| InputSlot {
                        name: p.name.clone(),
                        slot: layout.slot(&p.name).expect("every read port has a writer"),
                    })
                    .collect()
            })
            .collect();
        let mut accelerator = accelerator;
        accelerator
            .bind(&layout, &nodes)
            .map_err(CouplingError::Interface)?;
        let n = layout.len();
        Ok(Self {
            wmonitors: vec![vec![Vec::new(); nodes.len()]],
            nodes,
            stages,
            inputs,
            values: vec![0.0; n],
            wv: vec![0.0; n],
            wf: vec![0.0; n],
            xw: Vec::new(),
            xtw: Vec::new(),
            step_residual: Vec::with_capacity(layout.coupling_len()),
            step_scale: Vec::with_capacity(layout.coupling_len()),
            produced: vec![false; layout.slots().len()],
            residual: Vec::with_capacity(layout.coupling_len()),
            scale: Vec::with_capacity(layout.coupling_len()),
            layout,
            max_iterations: settings.max_iterations,
            on_max_iterations: settings.on_max_iterations,
            measures: Measures {
                absolute: settings.absolute_tolerance,
                relative: settings.relative_tolerance,
                combine: settings.convergence,
            },
            predictor: PredictorState::new(settings.predictor),
            accelerator,
            hint: not_converged_hint(settings),
            unconverged: 0,
            uncommitted: None,
            round_trips: 0,
            window_steps: settings.window_steps as usize,
        })
    }

    /// The coupling ports (those the fixed point is sought on), in the order
    /// of the coupling data.
    pub fn coupling_ports(&self) -> Vec<&str> {
        self.layout
            .coupling_slots()
            .map(|s| s.name.as_str())
            .collect()
    }

    /// Steps of a time window of the waveform iteration (1: step by step).
    pub fn window_steps(&self) -> usize {
        self.window_steps
    }

    /// The nodes.
    pub fn nodes(&self) -> &[NodeInfo] {
        &self.nodes
    }

    /// The names of every node's monitors, in node order: the columns of the results.
    pub fn monitor_names(&self) -> Vec<String> {
        self.nodes
            .iter()
            .flat_map(|n| n.interface.monitors.iter().cloned())
            .collect()
    }

    /// Initial data at t_0: iterates `Initialize` until the coupling data converge.
    pub fn initialize(&mut self, bus: &mut dyn Bus, t0: f64) -> Result<StepReport, CouplingError> {
        let mut reports = self.window(bus, 0, &[t0], true)?;
        Ok(reports.pop().expect("one report per step"))
    }

    /// Step `step` (≥ 1) from t_n: iterates `Advance` until convergence.
    pub fn advance(
        &mut self,
        bus: &mut dyn Bus,
        step: u64,
        t_n: f64,
    ) -> Result<StepReport, CouplingError> {
        let mut reports = self.window(bus, step, &[t_n], false)?;
        Ok(reports.pop().expect("one report per step"))
    }

    /// Waveform iteration over the time window of steps `first` …
    /// `first` + k − 1 (≥ 1), k = `starts.len()`, `starts[j]` the time at the
    /// start of step `first` + j. Every node advances through the whole
    /// window in one request (`AdvanceWindow`; `Advance` for k = 1) under
    /// the iterate's inputs at every step of it, and the fixed point (with
    /// its accelerator and its measures) is sought on the coupling data of
    /// all k steps at once: the residual of the window is every step's,
    /// converged when the measures hold at every step. One report per step;
    /// each carries the window's iterations, the last also its round trips.
    pub fn advance_window(
        &mut self,
        bus: &mut dyn Bus,
        first: u64,
        starts: &[f64],
    ) -> Result<Vec<StepReport>, CouplingError> {
        self.window(bus, first, starts, false)
    }

    /// The four numbered steps of the module docs, on a window of
    /// `starts.len()` steps (one for the initialization).
    fn window(
        &mut self,
        bus: &mut dyn Bus,
        first: u64,
        starts: &[f64],
        init: bool,
    ) -> Result<Vec<StepReport>, CouplingError> {
        let k = starts.len();
        assert!(k >= 1, "a window has at least one step");
        let (l, n) = (self.layout.len(), self.layout.coupling_len());
        // The first request of this window commits the previous one implicitly.
        self.uncommitted = None;
        // 0. The first iterate: every step starts from the last converged
        // data, its coupling data extrapolated.
        self.wv.resize(k * l, 0.0);
        self.wf.resize(k * l, 0.0);
        for step in self.wv.chunks_exact_mut(l.max(1)) {
            step.copy_from_slice(&self.values);
        }
        if !init {
            self.predictor.predict_window(&mut self.wv, l, n, k);
        }
        self.wmonitors.resize(k, vec![Vec::new(); self.nodes.len()]);
        for iteration in 1..=self.max_iterations {
            // 1. Every stage advances under the current iterate.
            self.run_stages(bus, first, iteration, starts[0], k, init)?;
            // 2.–3. x̃ is in `wf`: the residual and the measures, step by step.
            self.residual.clear();
            let mut converged = true;
            for j in 0..k {
                let (held, _) = self.measures.check(
                    &self.layout,
                    &self.wv[j * l..(j + 1) * l],
                    &self.wf[j * l..(j + 1) * l],
                    &mut self.step_residual,
                    first + j as u64,
                    iteration,
                );
                converged &= held;
                self.residual.extend_from_slice(&self.step_residual);
            }
            let residual = vector::norm(&self.residual);
            if iteration == 1 {
                self.scale.clear();
                for j in 0..k {
                    self.layout
                        .port_scale(&self.wf[j * l..(j + 1) * l], &mut self.step_scale);
                    self.scale.extend_from_slice(&self.step_scale);
                }
                self.accelerator.start_step(&self.scale);
            }
            // 4. Done, or the next iterate.
            if converged || iteration == self.max_iterations {
                return self.accept(first, starts, iteration, converged, residual);
            }
            if k == 1 {
                self.accelerator.observe(&self.wf[..l]);
                self.accelerator
                    .next(&mut self.wv[..n], &self.wf[..n], &self.residual);
            } else {
                self.gather();
                self.accelerator
                    .next(&mut self.xw, &self.xtw, &self.residual);
                for j in 0..k {
                    self.wv[j * l..j * l + n].copy_from_slice(&self.xw[j * n..(j + 1) * n]);
                }
            }
        }
        unreachable!("the loop returns at its last iteration (max_iterations ≥ 1)")
    }

    /// The coupling data of every step of the window, one after the other:
    /// the iterate into `xw`, this iteration's outputs into `xtw`.
    fn gather(&mut self) {
        let (l, n) = (self.layout.len(), self.layout.coupling_len());
        self.xw.clear();
        self.xtw.clear();
        for (v, f) in self.wv.chunks_exact(l).zip(self.wf.chunks_exact(l)) {
            self.xw.extend_from_slice(&v[..n]);
            self.xtw.extend_from_slice(&f[..n]);
        }
    }

    /// Step 1: each stage's nodes get their inputs and return their outputs
    /// (of every step of the window) into `wf`.
    fn run_stages(
        &mut self,
        bus: &mut dyn Bus,
        first: u64,
        iteration: u32,
        t_n: f64,
        k: usize,
        init: bool,
    ) -> Result<(), CouplingError> {
        self.produced.iter_mut().for_each(|p| *p = false);
        for s in 0..self.stages.len() {
            let calls: Vec<(usize, Request)> = self.stages[s]
                .iter()
                .map(|&i| {
                    let command = if init {
                        Command::Initialize(self.exchange_of(i, 0))
                    } else if k == 1 {
                        Command::Advance(self.exchange_of(i, 0))
                    } else {
                        Command::AdvanceWindow(Window {
                            steps: (0..k).map(|j| self.exchange_of(i, j)).collect(),
                        })
                    };
                    let request = Request {
                        step: first,
                        iteration,
                        time_s: t_n,
                        command,
                    };
                    (i, request)
                })
                .collect();
            let replies = bus.exchange(&calls)?;
            self.round_trips += 1;
            for (&(i, _), reply) in calls.iter().zip(replies) {
                let outputs = self.expect_outputs(i, reply, k)?;
                for (j, out) in outputs.into_iter().enumerate() {
                    self.store(i, j, out);
                }
                for p in &self.nodes[i].interface.outputs {
                    let slot = self
                        .layout
                        .slot(&p.name)
                        .expect("checked outputs are declared");
                    self.produced[slot] = true;
                }
            }
        }
        Ok(())
    }

    /// The inputs of node `node` at step j of the window: coupling data from
    /// the iterate, other data fresh where this iteration produced it.
    fn exchange_of(&self, node: usize, j: usize) -> Exchange {
        let l = self.layout.len();
        let inputs = self.inputs[node]
            .iter()
            .map(|p| {
                let slot = &self.layout.slots()[p.slot];
                let source = if slot.coupling || !self.produced[p.slot] {
                    &self.wv[j * l..(j + 1) * l]
                } else {
                    &self.wf[j * l..(j + 1) * l]
                };
                Port::new(p.name.clone(), source[slot.range()].to_vec())
            })
            .collect();
        Exchange { inputs }
    }

    /// Keeps a node's outputs (checked) of step j of the window in `wf`, and its monitors.
    fn store(&mut self, node: usize, j: usize, out: Outputs) {
        let l = self.layout.len();
        for p in out.outputs {
            let slot = self
                .layout
                .slot(&p.name)
                .expect("checked outputs are declared");
            let range = self.layout.slots()[slot].range();
            self.wf[j * l + range.start..j * l + range.end].copy_from_slice(&p.values);
        }
        self.wmonitors[j][node] = out.monitors;
    }

    /// Step 4, converged (or accepted with `on_max_iterations = "warn"`).
    fn accept(
        &mut self,
        first: u64,
        starts: &[f64],
        iteration: u32,
        converged: bool,
        residual: f64,
    ) -> Result<Vec<StepReport>, CouplingError> {
        let k = starts.len();
        if !converged {
            match self.on_max_iterations {
                OnMaxIterations::Error => {
                    return Err(CouplingError::NotConverged {
                        step: first,
                        time_s: starts[0],
                        iterations: iteration,
                        residual,
                        hint: self.hint,
                    });
                }
                OnMaxIterations::Warn => {
                    self.unconverged += k as u64;
                    if self.unconverged <= WARN_UNCONVERGED {
                        tracing::warn!(
                            step = first,
                            t_n = starts[0],
                            iterations = iteration,
                            residual,
                            "step did not converge; committing it anyway{}",
                            if self.unconverged == WARN_UNCONVERGED {
                                " (further ones are counted in summary.json, not logged)"
                            } else {
                                ""
                            }
                        );
                    }
                }
            }
        }
        // Keep, as the first iterate of the next step, the data the committed
        // states were computed with: the iterate for the coupling data, the
        // fresh values for the rest.
        let (l, n) = (self.layout.len(), self.layout.coupling_len());
        for j in 0..k {
            for s in self.layout.slots().iter().filter(|s| !s.coupling) {
                let r = s.range();
                self.wv[j * l + r.start..j * l + r.end]
                    .copy_from_slice(&self.wf[j * l + r.start..j * l + r.end]);
            }
        }
        self.values.copy_from_slice(&self.wv[(k - 1) * l..k * l]);
        if k >= 2 {
            self.predictor
                .set_before_last(&self.wv[(k - 2) * l..(k - 2) * l + n]);
        }
        let last = first + k as u64 - 1;
        self.uncommitted = Some((last, starts[k - 1]));
        self.accelerator.end_step();
        let round_trips = std::mem::take(&mut self.round_trips);
        Ok((0..k)
            .map(|j| StepReport {
                iterations: iteration,
                residual,
                converged,
                monitors: self.wmonitors[j].concat(),
                round_trips: if j + 1 == k { round_trips } else { 0 },
            })
            .collect())
    }

    fn check_outputs(&self, node: usize, out: &Outputs) -> Result<(), CouplingError> {
        let n = &self.nodes[node];
        let bad = |what: String| {
            Err(CouplingError::Protocol {
                node: n.id.clone(),
                what,
            })
        };
        if out.monitors.len() != n.interface.monitors.len() {
            return bad(format!(
                "{} monitored values, its interface declares {}",
                out.monitors.len(),
                n.interface.monitors.len()
            ));
        }
        for spec in &n.interface.outputs {
            match out.outputs.iter().find(|p| p.name == spec.name) {
                None => return bad(format!("no value for its output port `{}`", spec.name)),
                Some(p) if p.values.len() != spec.len as usize => {
                    return bad(format!(
                        "{} values on port `{}`, declared {}",
                        p.values.len(),
                        spec.name,
                        spec.len
                    ));
                }
                Some(p) if p.values.iter().any(|v| !v.is_finite()) => {
                    return bad(format!("a non-finite value on port `{}`", spec.name));
                }
                Some(_) => {}
            }
        }
        if let Some(p) = out
            .outputs
            .iter()
            .find(|p| !n.interface.outputs.iter().any(|s| s.name == p.name))
        {
            return bad(format!(
                "a value for port `{}`, which it does not write",
                p.name
            ));
        }
        Ok(())
    }

    /// The outputs of the `k` steps a node was asked for, checked.
    fn expect_outputs(
        &self,
        node: usize,
        reply: Reply,
        k: usize,
    ) -> Result<Vec<Outputs>, CouplingError> {
        let outputs = match reply {
            Reply::Outputs(o) if k == 1 => vec![o],
            Reply::WindowOutputs(w) if k > 1 && w.len() == k => w,
            Reply::WindowOutputs(w) if k > 1 => {
                return Err(CouplingError::Protocol {
                    node: self.nodes[node].id.clone(),
                    what: format!("the outputs of {} steps to a window of {k}", w.len()),
                });
            }
            Reply::Failed(f) => return Err(CouplingError::Node(f)),
            other => {
                return Err(CouplingError::Protocol {
                    node: self.nodes[node].id.clone(),
                    what: format!("{other:?} where outputs were expected"),
                });
            }
        };
        for o in &outputs {
            self.check_outputs(node, o)?;
        }
        Ok(outputs)
    }

    /// Whether a converged step waits for its (implicit) commit.
    pub fn has_uncommitted_step(&self) -> bool {
        self.uncommitted.is_some()
    }

    /// Commits the last converged step explicitly (after the last step of a run).
    pub fn finish(&mut self, bus: &mut dyn Bus) -> Result<(), CouplingError> {
        let Some((step, t_n)) = self.uncommitted.take() else {
            return Ok(());
        };
        let calls = self.to_all(step, t_n, || Command::Commit);
        for (i, reply) in bus.exchange(&calls)?.into_iter().enumerate() {
            match reply {
                Reply::Committed => {}
                Reply::Failed(f) => return Err(CouplingError::Node(f)),
                other => {
                    return Err(CouplingError::Protocol {
                        node: self.nodes[i].id.clone(),
                        what: format!("{other:?} to a commit"),
                    });
                }
            }
        }
        Ok(())
    }
}

/// The coupling engine's part of a checkpoint: what goes from one step to
/// the next besides the nodes' states.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CouplerCheckpoint {
    /// The converged coupling data and the last values of the other ports
    /// (the first iterate of the next step, before the predictor).
    pub values: Vec<f64>,
    /// The predictor's memory x_{n−1}.
    pub predictor: Option<Vec<f64>>,
    /// The accelerator's history ([`Accelerator::save`]).
    pub accelerator: Vec<u8>,
    /// Steps committed unconverged so far.
    pub unconverged: u64,
}

impl Coupler {
    /// At the end of step `step` (0: the initial state): commits it on every
    /// node, asks every node for its snapshot, and returns them (in node
    /// order) with the engine's own state. A node that keeps no checkpoints
    /// is named.
    pub fn checkpoint(
        &mut self,
        bus: &mut dyn Bus,
    ) -> Result<(CouplerCheckpoint, Vec<Snapshot>), CouplingError> {
        let Some((step, t_n)) = self.uncommitted else {
            return Err(CouplingError::Checkpoint {
                node: None,
                what: "the run".into(),
                message: "a checkpoint is taken only after a converged step".into(),
            });
        };
        let accelerator = self
            .accelerator
            .save()
            .ok_or_else(|| CouplingError::Checkpoint {
                node: None,
                what: "the accelerator".into(),
                message: "it keeps no checkpoints".into(),
            })?;
        self.finish(bus)?;
        let replies = bus.exchange(&self.to_all(step, t_n, || Command::Checkpoint))?;
        let mut snapshots = Vec::with_capacity(replies.len());
        for (i, reply) in replies.into_iter().enumerate() {
            match reply {
                Reply::Checkpoint(s) => snapshots.push(s),
                other => return Err(self.checkpoint_error(i, other, "a snapshot")),
            }
        }
        // The nodes are committed at `step`: the next request is the Advance
        // of step + 1, as after a restore.
        let state = CouplerCheckpoint {
            values: self.values.clone(),
            predictor: self.predictor.history().map(<[f64]>::to_vec),
            accelerator,
            unconverged: self.unconverged,
        };
        Ok((state, snapshots))
    }

    /// Right after the configuration: makes every node's snapshot (in node
    /// order) its committed state of step `step`, and the engine's state that
    /// of the checkpoint, so that the next step, `step` + 1, goes exactly as
    /// it went in the run that wrote the checkpoint.
    pub fn restore(
        &mut self,
        bus: &mut dyn Bus,
        step: u64,
        t_n: f64,
        state: &CouplerCheckpoint,
        snapshots: &[Snapshot],
    ) -> Result<(), CouplingError> {
        let engine = |message: String| CouplingError::Checkpoint {
            node: None,
            what: "the checkpoint".into(),
            message,
        };
        if state.values.len() != self.values.len() || snapshots.len() != self.nodes.len() {
            return Err(engine(format!(
                "it holds {} coupling values of {} nodes, this run has {} of {}",
                state.values.len(),
                snapshots.len(),
                self.values.len(),
                self.nodes.len()
            )));
        }
        let n = self.layout.coupling_len();
        if state.predictor.as_ref().is_some_and(|p| p.len() != n) {
            return Err(engine(
                "its predictor's memory does not fit this run".into(),
            ));
        }
        self.accelerator
            .restore(&state.accelerator)
            .map_err(|message| CouplingError::Checkpoint {
                node: None,
                what: "the accelerator".into(),
                message,
            })?;
        let mut next = snapshots.iter();
        let calls = self.to_all(step, t_n, || {
            Command::Restore(next.next().expect("one snapshot per node").clone())
        });
        for (i, reply) in bus.exchange(&calls)?.into_iter().enumerate() {
            match reply {
                Reply::Restored => {}
                other => return Err(self.checkpoint_error(i, other, "a restore")),
            }
        }
        self.values.copy_from_slice(&state.values);
        self.predictor.set_history(state.predictor.clone());
        self.unconverged = state.unconverged;
        self.uncommitted = None;
        Ok(())
    }

    /// One request of `command` to every node, for step `step` at t_n.
    fn to_all(
        &self,
        step: u64,
        t_n: f64,
        mut command: impl FnMut() -> Command,
    ) -> Vec<(usize, Request)> {
        (0..self.nodes.len())
            .map(|i| {
                let request = Request {
                    step,
                    iteration: 0,
                    time_s: t_n,
                    command: command(),
                };
                (i, request)
            })
            .collect()
    }

    fn checkpoint_error(&self, node: usize, reply: Reply, expected: &str) -> CouplingError {
        let id = &self.nodes[node].id;
        match reply {
            Reply::Failed(f) => CouplingError::Checkpoint {
                node: Some(id.clone()),
                what: format!("node `{id}`"),
                message: f.message,
            },
            other => CouplingError::Protocol {
                node: id.clone(),
                what: format!("{other:?} where {expected} was expected"),
            },
        }
    }
}

/// Refuses a monitor name that two nodes (or one node twice) declare: the
/// columns of the results are the names, as declared.
fn check_monitors(nodes: &[NodeInfo]) -> Result<(), CouplingError> {
    let mut seen: BTreeMap<&str, &NodeId> = BTreeMap::new();
    for n in nodes {
        for m in &n.interface.monitors {
            if let Some(other) = seen.insert(m, &n.id) {
                return Err(CouplingError::Interface(if other == &n.id {
                    format!("node `{}` declares the monitor `{m}` twice", n.id)
                } else {
                    format!(
                        "nodes `{other}` and `{}` both declare the monitor `{m}` (a column of the results must have one writer)",
                        n.id
                    )
                }));
            }
        }
    }
    Ok(())
}

/// A bus that hands every request to an endpoint in this thread (no network):
/// for testing the loop alone, and for checking nodes in-process.
pub struct DirectBus(pub Vec<Box<dyn railbridge_schemas::host::Endpoint>>);

impl Bus for DirectBus {
    fn exchange(&mut self, calls: &[(usize, Request)]) -> anyhow::Result<Vec<Reply>> {
        Ok(calls.iter().map(|(i, r)| self.0[*i].handle(r)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railbridge_schemas::harness::NodeHarness;
    use railbridge_schemas::host::{Endpoint, Host};
    use railbridge_schemas::participant::{Participant, ParticipantError, Setup};
    use railbridge_schemas::ports::PortSpec;
    use settings::{Combine, Predictor};

    /// Writes y = a·u + b + rate·t from input `u` at time t (a linear map: the
    /// fixed point of u = g(f(u)) is known in closed form and moves linearly in t).
    #[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
    struct Affine {
        a: f64,
        b: f64,
        rate: f64,
        input: String,
        output: String,
    }
    impl Participant for Affine {
        const KIND: &'static str = "affine";
        type Config = Affine;
        type State = f64;
        fn configure(_: &Setup, config: Affine) -> Result<Self, ParticipantError> {
            Ok(config)
        }
        fn interface(&self) -> Interface {
            Interface {
                inputs: vec![PortSpec {
                    name: self.input.clone(),
                    len: 1,
                }],
                outputs: vec![PortSpec {
                    name: self.output.clone(),
                    len: 1,
                }],
                monitors: vec![self.output.clone()],
            }
        }
        fn initialize(&self, inputs: &[Port]) -> Result<(f64, Outputs), ParticipantError> {
            let mut y = 0.0;
            let out = self.advance(&0.0, 0.0, inputs, &mut y)?;
            Ok((y, out))
        }
        fn advance(
            &self,
            _: &f64,
            t: f64,
            inputs: &[Port],
            trial: &mut f64,
        ) -> Result<Outputs, ParticipantError> {
            *trial = self.a * inputs[0].values[0] + self.b + self.rate * t;
            Ok(Outputs {
                outputs: vec![Port::new(self.output.clone(), vec![*trial])],
                monitors: vec![*trial],
            })
        }
    }

    fn settings(acceleration: Acceleration, scheme: Scheme) -> CouplingSection {
        CouplingSection {
            scheme,
            max_iterations: 60,
            on_max_iterations: OnMaxIterations::Error,
            absolute_tolerance: Some(1e-13),
            relative_tolerance: None,
            convergence: Combine::All,
            acceleration,
            predictor: Predictor::Constant,
            window_steps: 1,
        }
    }

    /// x = 2y + 1 and y = −0.9x + 3: fixed point x = 7/2.8 = 2.5, y = 0.75.
    /// Plain iteration contracts by 1.8 (diverges); Aitken on a linear scalar
    /// map is the secant method and lands on the fixed point at its 3rd iteration.
    fn setup(acceleration: Acceleration, scheme: Scheme) -> (Coupler, DirectBus) {
        setup_drifting(acceleration, scheme, 0.0, Predictor::Constant)
    }

    /// [`setup`] with y = −0.9x + 3 + rate·t: the fixed point moves linearly in time.
    fn setup_drifting(
        acceleration: Acceleration,
        scheme: Scheme,
        rate: f64,
        predictor: Predictor,
    ) -> (Coupler, DirectBus) {
        let affine = |a, b, rate, input: &str, output: &str| Affine {
            a,
            b,
            rate,
            input: input.into(),
            output: output.into(),
        };
        let nodes = [
            affine(2.0, 1.0, 0.0, "y", "x"),
            affine(-0.9, 3.0, rate, "x", "y"),
        ];
        let mut infos = Vec::new();
        let mut endpoints: Vec<Box<dyn Endpoint>> = Vec::new();
        for (i, n) in nodes.iter().enumerate() {
            let mut h = NodeHarness::<Host<Affine>>::host(&format!("n{i}"));
            let interface = h.configure_with(0.1, 0.0, n).expect("configured");
            infos.push(NodeInfo {
                id: h.endpoint().node_id().clone(),
                interface,
            });
            endpoints.push(Box::new(h.into_endpoint()));
        }
        let mut settings = settings(acceleration, scheme);
        settings.predictor = predictor;
        (
            Coupler::new(infos, &[0, 1], &settings).unwrap(),
            DirectBus(endpoints),
        )
    }

    /// Reference: the closed-form fixed point of x = 2y + 1, y = −0.9x + 3 + r t,
    /// y* = (3 + r t − 0.9)/2.8, which moves linearly in t. The linear predictor
    /// 2 x_n − x_{n−1} is then exact from the third step on (up to the converged
    /// steps' own error: one or two iterations), the constant one starts 0.025
    /// off (about 15 iterations at the relaxed map's contraction 0.16); both converge to y* to
    /// 1e-12 (tolerance: the absolute measure 1e-13 times the map's gain).
    #[test]
    fn the_linear_predictor_is_exact_for_data_moving_linearly_in_time() {
        let rate = 0.7;
        let mut iterations = Vec::new();
        for predictor in [Predictor::Constant, Predictor::Linear] {
            let (mut c, mut bus) = setup_drifting(
                Acceleration::Constant { relaxation: 0.3 },
                Scheme::SerialImplicit,
                rate,
                predictor,
            );
            c.initialize(&mut bus, 0.0).unwrap();
            let mut its = Vec::new();
            for step in 1..=6u64 {
                let t = 0.1 * (step - 1) as f64;
                let r = c.advance(&mut bus, step, t).unwrap();
                let y_star = (3.0 + rate * t - 0.9) / 2.8;
                assert!(
                    (r.monitors[1] - y_star).abs() < 1e-12,
                    "{predictor:?}, step {step}: y = {} against {y_star}",
                    r.monitors[1]
                );
                its.push(r.iterations);
            }
            iterations.push(its);
        }
        assert!(
            iterations[1][2..].iter().all(|&i| i <= 2),
            "linear: {:?}",
            iterations[1]
        );
        assert!(
            iterations[0][2..].iter().all(|&i| i >= 10),
            "constant: {:?}",
            iterations[0]
        );
    }

    /// Reference: the closed form y* = (3 + r t − 0.9)/2.8 of the drifting
    /// map (t the start of the node's step) at every step of a window (the
    /// fixed point is reached at every step, to 1e-12 as step by step); one round trip per stage and
    /// iteration for the whole window; the linear predictor extrapolates
    /// each step of the window, so a window converges in few iterations;
    /// the last window of the run is shorter.
    #[test]
    fn a_window_reaches_the_fixed_point_at_every_step() {
        let rate = 0.7;
        let (mut c, mut bus) = setup_drifting(
            Acceleration::IqnIls {
                initial_relaxation: 0.3,
                reuse_steps: 4,
                filter: 1e-2,
            },
            Scheme::SerialImplicit,
            rate,
            Predictor::Linear,
        );
        c.initialize(&mut bus, 0.0).unwrap();
        let mut first = 1u64;
        for k in [3usize, 3, 3, 2] {
            let starts: Vec<f64> = (0..k)
                .map(|j| 0.1 * (first - 1 + j as u64) as f64)
                .collect();
            let reports = c.advance_window(&mut bus, first, &starts).unwrap();
            assert_eq!(reports.len(), k);
            for (j, r) in reports.iter().enumerate() {
                // The drifting node reads t_n, the start of its step.
                let y_star = (3.0 + rate * starts[j] - 0.9) / 2.8;
                assert!(
                    r.converged && (r.monitors[1] - y_star).abs() < 1e-12,
                    "window at {first}, step {j}: y = {} against {y_star}",
                    r.monitors[1]
                );
                let trips = if j + 1 == k { 2 * r.iterations } else { 0 };
                assert_eq!(r.round_trips, trips, "two stages, once per iteration");
            }
            if first > 4 {
                assert!(
                    reports[0].iterations <= 6,
                    "{} iterations",
                    reports[0].iterations
                );
            }
            first += k as u64;
        }
        c.finish(&mut bus).unwrap();
    }

    #[test]
    fn aitken_solves_a_linear_scalar_fixed_point_in_three_iterations() {
        let (mut c, mut bus) = setup(
            Acceleration::Aitken {
                initial_relaxation: 0.5,
            },
            Scheme::SerialImplicit,
        );
        assert_eq!(c.coupling_ports(), ["y"]);
        let r = c.initialize(&mut bus, 0.0).unwrap();
        assert!(r.converged);
        assert!(r.iterations <= 4, "{} iterations", r.iterations);
        assert!(
            (r.monitors[0] - 2.5).abs() < 1e-12 && (r.monitors[1] - 0.75).abs() < 1e-12,
            "{:?}",
            r.monitors
        );
        let r = c.advance(&mut bus, 1, 0.0).unwrap();
        assert!(
            r.iterations <= 2,
            "the converged value is the first iterate of the next step: {}",
            r.iterations
        );
        c.finish(&mut bus).unwrap();
    }

    #[test]
    fn constant_relaxation_converges_where_plain_iteration_diverges() {
        // The fixed-point map y ↦ −0.9(2y + 1) + 3 has slope −1.8; relaxation ω
        // makes it 1 − 2.8ω: ω = 0.3 gives 0.16, a contraction.
        let (mut c, mut bus) = setup(
            Acceleration::Constant { relaxation: 0.3 },
            Scheme::SerialImplicit,
        );
        let r = c.initialize(&mut bus, 0.0).unwrap();
        assert!(r.converged && (r.monitors[1] - 0.75).abs() < 1e-12);
        let (mut c, mut bus) = setup(Acceleration::None, Scheme::SerialImplicit);
        let err = c.initialize(&mut bus, 0.0).unwrap_err();
        assert!(
            matches!(err, CouplingError::NotConverged { iterations: 60, .. }),
            "{err}"
        );
    }

    #[test]
    fn parallel_scheme_iterates_on_every_exchanged_port() {
        let (mut c, mut bus) = setup(
            Acceleration::Constant { relaxation: 0.3 },
            Scheme::ParallelImplicit,
        );
        assert_eq!(c.coupling_ports(), ["x", "y"]);
        // Jacobi's iteration matrix has eigenvalues ±1.342i; relaxed by ω = 0.3
        // their modulus is 0.81, so it takes ~150 iterations to reach 1e-13.
        c.max_iterations = 200;
        let r = c.initialize(&mut bus, 0.0).unwrap();
        assert!(
            r.converged
                && (r.monitors[0] - 2.5).abs() < 1e-12
                && (r.monitors[1] - 0.75).abs() < 1e-12,
            "{r:?}"
        );
    }

    #[test]
    fn warn_commits_an_unconverged_step() {
        let (mut c, mut bus) = setup(Acceleration::None, Scheme::SerialImplicit);
        c.on_max_iterations = OnMaxIterations::Warn;
        c.max_iterations = 3;
        let r = c.initialize(&mut bus, 0.0).unwrap();
        assert!(!r.converged && r.iterations == 3);
    }

    #[test]
    fn interfaces_that_do_not_fit_are_refused() {
        let spec = |n: &str| PortSpec {
            name: n.into(),
            len: 1,
        };
        let node = |id: &str, i: Vec<PortSpec>, o: Vec<PortSpec>| NodeInfo {
            id: NodeId::new(id).unwrap(),
            interface: Interface {
                inputs: i,
                outputs: o,
                monitors: vec![],
            },
        };
        let s = settings(Acceleration::None, Scheme::SerialImplicit);
        let e = Coupler::new(vec![node("a", vec![spec("nobody")], vec![])], &[0], &s)
            .err()
            .unwrap();
        assert!(e.to_string().contains("nobody writes"), "{e}");
        let e = Coupler::new(
            vec![
                node("a", vec![], vec![spec("p")]),
                node("b", vec![], vec![spec("p")]),
            ],
            &[0, 1],
            &s,
        )
        .err()
        .unwrap();
        assert!(e.to_string().contains("two writers"), "{e}");
        let long = PortSpec {
            name: "p".into(),
            len: 2,
        };
        let e = Coupler::new(
            vec![
                node("a", vec![], vec![spec("p")]),
                node("b", vec![long], vec![]),
            ],
            &[0, 1],
            &s,
        )
        .err()
        .unwrap();
        assert!(e.to_string().contains("2 values"), "{e}");
        let mut a = node("a", vec![], vec![spec("p")]);
        let mut b = node("b", vec![spec("p")], vec![]);
        a.interface.monitors = vec!["x".into()];
        b.interface.monitors = vec!["x".into()];
        let e = Coupler::new(vec![a, b], &[0, 1], &s).err().unwrap();
        assert!(
            e.to_string()
                .contains("nodes `a` and `b` both declare the monitor `x`"),
            "{e}"
        );
    }
}
