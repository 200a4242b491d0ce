//! `railbridge conformance KIND --case CASE`: puts a node that someone else
//! starts (an external model, in any language) through the node contract of
//! `schemas/WIRE.md`, and prints one line per check.
//!
//! The node gets the parameters that node of kind `KIND` has in `CASE`, and
//! realistic inputs: the ones our own node of that kind receives in the first
//! steps of the case, recorded from a short in-process run of the whole case
//! before the node under test is asked anything. Checks, in order:
//!
//! 1. `handshake` — it answers in our schema version, as the node id it was
//!    given and of kind `KIND` exactly;
//! 2. `configure` — it accepts the case's parameters;
//! 3. `ports` — it reads and writes the ports of WIRE.md §7 (names and
//!    lengths as our node of that kind declares them for these parameters),
//!    with unique monitor names;
//! 4. `initialize` — it answers the first `Initialize` of the run (whose
//!    coupling data are all zero) and the converged one, with every declared
//!    output, finite;
//! 5. `advance` — steps 1 and 2, with outputs as declared;
//! 6. `rollback` — an `Advance` repeated with other inputs and then with the
//!    first ones again is answered byte-identically to the first;
//! 7. `commit` — an explicit `Commit` of the step is acknowledged;
//! 8. `checkpoint` — a `Checkpoint` of the committed step 1 answers a
//!    snapshot of kind `KIND`, and after step 2 is committed, a `Restore` of
//!    it and step 2 again answer the same bytes; or the node says it keeps no
//!    checkpoints (optional: `railbridge run --checkpoint-every-s` then names
//!    it);
//! 9. `bad inputs` — a port of the wrong length, a NaN, a missing port and an
//!    `Advance` out of sequence are each answered with `Failed`, and leave the
//!    committed state as it was (the next good `Advance` answers as before);
//! 10. `window` — an `AdvanceWindow` of steps 2 and 3 (WIRE.md §6, "Time
//!     windows") is answered with the outputs of both steps, byte-identical
//!     to an `Advance` of step 2 and, once step 2 is committed, of step 3
//!     with the same inputs; or the node says it does not serve windows
//!     (optional: a run with `window_steps` > 1 then names it);
//! 11. `strangers` — it answers nothing that is not sealed for it (WIRE.md
//!     §3a): garbage bytes, a `Shutdown` sealed with another secret, and a
//!     `Shutdown` sealed with the run's secret but an old sequence number (a
//!     replay) each get no reply within 0.3 s;
//! 12. `shutdown` — it acknowledges the shutdown (so it obeyed none of those).
//!
//! Exit code 0 only if every check holds; 1 otherwise (2 for a bad case).

use crate::coupling::{Coupler, DirectBus};
use crate::input::InputError;
use crate::registry::Registry;
use crate::run::case::Case;
use crate::run::record::RecordingBus;
use crate::run::session;
use anyhow::Context;
use railbridge_schemas::codec::CodecError;
use railbridge_schemas::harness::{NodeHarness, Recorded, Tolerance, compare};
use railbridge_schemas::host::Endpoint;
use railbridge_schemas::ids::{NodeId, RunId};
use railbridge_schemas::link::{self, LinkConfig, LinkError, Orchestra};
use railbridge_schemas::node_to_orchestrator::{Interface, Outputs, Reply};
use railbridge_schemas::orchestrator_to_node::{Command as Cmd, Request};
use railbridge_schemas::ports::Port;
use std::path::PathBuf;
use std::time::Duration;

/// Arguments of `railbridge conformance`.
#[derive(Debug, clap::Args)]
#[command(
    about = "Check that a node someone else starts (any language) keeps the node contract of WIRE.md",
    long_about = "Puts an external node through the node contract of schemas/WIRE.md: handshake and \
schema version, configuration with the parameters its kind has in CASE, the ports of WIRE.md §7, \
initialization (first with all-zero inputs), steps, rollback (a repeated Advance answered \
byte-identically), commit, checkpoint (a snapshot restored gives the same step again; optional), \
bad inputs refused with Failed, no reply to what is not sealed with the \
run secret (garbage, another secret, a replay), shutdown. One line per check; exit code 0 \
only if all hold.\n\nThe command prints, on stdout, one line starting with `railbridge node ` whose \
arguments start the node (as `railbridge run --external` does) and waits for it. Example:\n  \
railbridge conformance vehicle --case cases/viaduct-gust.toml\n  \
python3 examples/python-vehicle/vehicle_node.py --run-id … --node-id vehicle --connect …"
)]
pub struct Args {
    /// The node kind the node claims to be (`vehicle`, `bridge`, `contact`, an oscillator kind).
    pub kind: String,
    /// A coupled case with a node of that kind: its parameters and inputs are used.
    #[arg(long)]
    pub case: PathBuf,
    /// The node of that kind in the case (default: the only one).
    #[arg(long)]
    pub node_id: Option<NodeId>,
    /// Zenoh endpoint to listen on (repeatable; default the case's placement.listen).
    #[arg(long)]
    pub listen: Vec<String>,
    /// Run id (default: a fresh one).
    #[arg(long)]
    pub run_id: Option<RunId>,
    /// How long to wait for the node to appear, and for each reply, s.
    #[arg(long, default_value_t = 30.0, value_parser = railbridge_schemas::link::timeout_seconds)]
    pub timeout_s: f64,
}

/// Check 9: what is not sealed for the node gets no reply.
fn strangers(orchestra: &Orchestra, node: &NodeId) -> Result<String, String> {
    let shutdown = Request {
        step: 0,
        iteration: 0,
        time_s: 0.0,
        command: Cmd::Shutdown,
    };
    let mut forged = railbridge_schemas::codec::encode(&shutdown);
    railbridge_schemas::auth::seal_request(
        &railbridge_schemas::auth::RunSecret::fresh(),
        orchestra.run(),
        node,
        u64::MAX,
        &railbridge_schemas::auth::Instance::UNBOUND,
        &mut forged,
    );
    let probes = [
        ("garbage bytes", b"\x00\xffnot a request".to_vec()),
        ("a Shutdown sealed with another secret", forged),
        (
            "a replayed Shutdown (sequence 1)",
            orchestra.sealed_with_sequence(node, &shutdown, 1),
        ),
    ];
    for (what, payload) in probes {
        match orchestra.probe(node, payload, Duration::from_millis(300)) {
            Ok(0) => {}
            Ok(n) => {
                return Err(format!(
                    "{what}: answered ({n} replies); it must be ignored"
                ));
            }
            Err(e) => return Err(format!("{what}: {e}")),
        }
    }
    Ok("no reply to garbage, another secret or a replay".into())
}

/// A node behind the orchestrator's link, as an [`Endpoint`]: each request
/// is one query; a transport failure becomes a `Failed` reply that says so.
struct RemoteNode<'a> {
    orchestra: &'a Orchestra,
    node: NodeId,
    kind: String,
    timeout: Duration,
}

/// The prefix of the message of a `Failed` reply made up for a transport failure.
const TRANSPORT: &str = "transport: ";

impl Endpoint for RemoteNode<'_> {
    fn kind(&self) -> &str {
        &self.kind
    }
    fn node_id(&self) -> &NodeId {
        &self.node
    }
    fn run_id(&self) -> Option<&RunId> {
        Some(self.orchestra.run())
    }
    fn handle(&mut self, request: &Request) -> Reply {
        let result = self
            .orchestra
            .send(&self.node, request)
            .and_then(|p| self.orchestra.receive(p, self.timeout, &mut || Ok(())));
        match result {
            Ok(reply) => reply,
            Err(e) => {
                let message = match &e {
                    LinkError::Codec {
                        source: CodecError::VersionMismatch { ours, theirs, .. },
                        ..
                    } => format!(
                        "{TRANSPORT}the node speaks schema version {theirs}, this orchestrator {ours}"
                    ),
                    other => format!("{TRANSPORT}{other}"),
                };
                railbridge_schemas::host::failure(
                    Some(self.orchestra.run()),
                    &self.node,
                    request.step,
                    request.time_s,
                    message,
                )
            }
        }
    }
    fn is_shut_down(&self) -> bool {
        false
    }
}

/// One check's outcome.
struct Check {
    name: &'static str,
    result: Result<String, String>,
}

/// What the reference run recorded for the node under test.
struct Reference {
    interface: Interface,
    /// Inputs of the first and of the converged initialization, of step 1
    /// (its first and a later iteration) and of step 2.
    initial_first: Vec<Port>,
    initial: Vec<Port>,
    step1: Vec<Port>,
    step1_other: Vec<Port>,
    step2: Vec<Port>,
}

fn inputs_of(r: &Recorded) -> Option<&[Port]> {
    match &r.request.command {
        Cmd::Initialize(ex) | Cmd::Advance(ex) => Some(&ex.inputs),
        _ => None,
    }
}

/// Runs the case in this process for two steps with our nodes, recording the
/// exchanges of node `target`.
fn reference(
    registry: &Registry,
    case: &Case,
    plan: &crate::problems::Plan,
    target: usize,
) -> anyhow::Result<Reference> {
    let endpoints = plan
        .nodes
        .iter()
        .map(|n| {
            registry
                .kind(&n.kind)
                .expect("planned kinds are known")
                .make(n.id.clone())
        })
        .collect();
    let mut direct = DirectBus(endpoints);
    let mut bus = RecordingBus::new(&mut direct, &plan.nodes);
    let run = RunId::new("conformance-reference")?;
    session::handshake(&mut bus, &plan.nodes, &run)?;
    let infos = session::configure(&mut bus, &plan.nodes, case.run.time_step_s, case.run.alpha)?;
    let interface = infos[target].interface.clone();
    let stages: Vec<usize> = plan.nodes.iter().map(|n| n.stage).collect();
    let mut coupler = Coupler::new(infos, &stages, &case.coupling)?;
    coupler.initialize(&mut bus, 0.0)?;
    for step in 1..=2u64 {
        coupler.advance(&mut bus, step, (step - 1) as f64 * case.run.time_step_s)?;
    }
    let rec = bus.into_recordings().swap_remove(target);
    let pick = |step: u64, last: bool| -> anyhow::Result<Vec<Port>> {
        let mut of_step = rec
            .exchanges
            .iter()
            .filter(|r| r.request.step == step)
            .filter_map(inputs_of);
        let first = of_step.next();
        let chosen = if last {
            of_step.next_back().or(first)
        } else {
            first
        };
        chosen
            .map(<[Port]>::to_vec)
            .with_context(|| format!("the reference run has no inputs of step {step}"))
    };
    let step1 = pick(1, false)?;
    let mut step1_other = pick(1, true)?;
    if step1_other == step1 {
        // One iteration only: other inputs by a small change of every value.
        for p in &mut step1_other {
            for v in &mut p.values {
                *v = *v * (1.0 + 1e-3) + 1e-6;
            }
        }
    }
    Ok(Reference {
        interface,
        initial_first: pick(0, false)?,
        initial: pick(0, true)?,
        step1,
        step1_other,
        step2: pick(2, false)?,
    })
}

/// Outputs as the interface declares them: every port, its length, finite values, the monitors.
fn check_outputs(interface: &Interface, out: &Outputs) -> Result<(), String> {
    for spec in &interface.outputs {
        let p = out
            .outputs
            .iter()
            .find(|p| p.name == spec.name)
            .ok_or_else(|| format!("no value for output port `{}`", spec.name))?;
        if p.values.len() != spec.len as usize {
            return Err(format!(
                "port `{}`: {} values, declared {}",
                spec.name,
                p.values.len(),
                spec.len
            ));
        }
        if let Some(i) = p.values.iter().position(|v| !v.is_finite()) {
            return Err(format!("port `{}`: value {i} is not finite", spec.name));
        }
    }
    if out.monitors.len() != interface.monitors.len() {
        return Err(format!(
            "{} monitored values, {} declared",
            out.monitors.len(),
            interface.monitors.len()
        ));
    }
    Ok(())
}

fn same_reply(a: &Result<Outputs, String>, b: &Result<Outputs, String>) -> Result<(), String> {
    match (a, b) {
        (Ok(a), Ok(b)) => compare(
            &Reply::Outputs(a.clone()),
            &Reply::Outputs(b.clone()),
            Tolerance::EXACT,
        ),
        _ => Err("a reply was a failure".into()),
    }
}

/// Runs `railbridge conformance`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let registry = Registry::builtin();
    let case = Case::load(&args.case)?;
    let plan = crate::run::plan(&registry, &case, &args.case)?;
    let candidates: Vec<usize> = plan
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.kind == args.kind)
        .filter(|(_, n)| args.node_id.as_ref().is_none_or(|id| &n.id == id))
        .map(|(i, _)| i)
        .collect();
    let target = match candidates.as_slice() {
        [i] => *i,
        [] => {
            return Err(InputError::new(
                &args.case,
                format!(
                    "no node of kind `{}`{} in this case; its nodes are {}",
                    args.kind,
                    args.node_id
                        .as_ref()
                        .map(|id| format!(" with id `{id}`"))
                        .unwrap_or_default(),
                    plan.nodes
                        .iter()
                        .map(|n| format!("`{}` ({})", n.id, n.kind))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
            .into());
        }
        _ => {
            return Err(InputError::new(
                "--node-id",
                format!("several nodes of kind `{}`: name one", args.kind),
            )
            .into());
        }
    };
    let spec = plan.nodes[target].clone();
    eprintln!(
        "railbridge conformance: recording the inputs of `{}` in a short run of {} …",
        spec.id,
        args.case.display()
    );
    let reference = reference(&registry, &case, &plan, target)
        .context("the reference run with our own nodes failed")?;

    let run_id = args.run_id.clone().unwrap_or_else(RunId::fresh);
    let listen = if args.listen.is_empty() {
        case.placement.listen.clone()
    } else {
        args.listen.clone()
    };
    let session = link::open_session(&LinkConfig {
        listen,
        ..LinkConfig::default()
    })
    .context("cannot open the zenoh session")?;
    let endpoints = link::listening_endpoints(&session);
    let secret = railbridge_schemas::auth::RunSecret::fresh();
    let orchestra = Orchestra::new(session, run_id.clone(), secret.clone())?;
    crate::run::placement::print_external_commands(
        &[&spec],
        &crate::run::placement::NodeLink {
            run: &run_id,
            endpoints: &endpoints,
            secret: &secret,
            tls: None,
            shared_session: None,
            spin_wait: railbridge_schemas::link::DEFAULT_SPIN_WAIT,
        },
    );
    let timeout = Duration::from_secs_f64(args.timeout_s);
    orchestra
        .wait_for_nodes(std::slice::from_ref(&spec.id), timeout, &mut || Ok(()))
        .map_err(|e| anyhow::anyhow!("node `{}` did not come: {e}", spec.id))?;

    let remote = RemoteNode {
        orchestra: &orchestra,
        node: spec.id.clone(),
        kind: spec.kind.clone(),
        timeout,
    };
    let mut h = NodeHarness::over(remote, spec.id.clone());
    let mut strangers = || strangers(&orchestra, &spec.id);
    let checks = conduct(&mut h, &args.kind, &case, &spec, &reference, &mut strangers);
    let mut failed = 0;
    for c in &checks {
        match &c.result {
            Ok(detail) => println!("ok    {:<12} {detail}", c.name),
            Err(detail) => {
                failed += 1;
                println!("FAIL  {:<12} {detail}", c.name);
            }
        }
    }
    if failed > 0 {
        anyhow::bail!(
            "node `{}` failed {failed} of {} conformance checks",
            spec.id,
            checks.len()
        );
    }
    println!("node `{}`: all {} checks hold", spec.id, checks.len());
    Ok(())
}

/// The checks of the module docs, in order; after a failed handshake or
/// configuration the rest are not tried.
fn conduct<E: Endpoint>(
    h: &mut NodeHarness<E>,
    kind: &str,
    case: &Case,
    spec: &crate::problems::NodeSpec,
    reference: &Reference,
    strangers: &mut dyn FnMut() -> Result<String, String>,
) -> Vec<Check> {
    let mut checks = Vec::new();
    let mut check = |name, result: Result<String, String>| {
        let ok = result.is_ok();
        checks.push(Check { name, result });
        ok
    };
    let id = spec.id.clone();
    // 1–2. Handshake and configuration (the harness does both).
    let hs = h.request(
        0,
        Cmd::Handshake(railbridge_schemas::orchestrator_to_node::Handshake {
            run_id: RunId::new("conformance").expect("a valid id"),
            node_id: id.clone(),
        }),
    );
    let handshake = match hs {
        Reply::Handshake(r) if r.kind == kind && r.node_id == id => Ok(format!(
            "schema version {}, kind `{kind}`, node `{id}`, software `{}`",
            railbridge_schemas::SCHEMA_VERSION,
            r.software
        )),
        Reply::Handshake(r) => Err(format!(
            "answered as a `{}` node `{}`, expected a `{kind}` node `{id}` (the kind is compared exactly)",
            r.kind, r.node_id
        )),
        Reply::Failed(f) => Err(f.message),
        other => Err(format!("answered {other:?}")),
    };
    if !check("handshake", handshake) {
        return checks;
    }
    h.set_time_step(case.run.time_step_s);
    let configured = match h.request(
        0,
        Cmd::Configure(railbridge_schemas::orchestrator_to_node::Configure {
            time_step_s: case.run.time_step_s,
            alpha: case.run.alpha,
            parameters_toml: spec.parameters_toml.clone(),
        }),
    ) {
        Reply::Configured(i) => Ok(i),
        Reply::Failed(f) => Err(f.message),
        other => Err(format!("answered {other:?}")),
    };
    let interface = match configured {
        Ok(i) => {
            check(
                "configure",
                Ok(format!(
                    "accepted the parameters of `{id}` in the case (Δt = {} s, α = {})",
                    case.run.time_step_s, case.run.alpha
                )),
            );
            i
        }
        Err(e) => {
            check("configure", Err(e));
            return checks;
        }
    };
    // 3. Ports.
    let want = &reference.interface;
    let ports = if interface.inputs != want.inputs {
        Err(format!(
            "reads {:?}, WIRE.md says {:?}",
            interface.inputs, want.inputs
        ))
    } else if interface.outputs != want.outputs {
        Err(format!(
            "writes {:?}, WIRE.md says {:?}",
            interface.outputs, want.outputs
        ))
    } else {
        let mut names = interface.monitors.clone();
        names.sort();
        names.dedup();
        if names.len() != interface.monitors.len() {
            Err("a monitor name is declared twice".into())
        } else {
            Ok(format!(
                "reads {}, writes {}; {} monitors",
                interface
                    .inputs
                    .iter()
                    .map(|p| format!("{}[{}]", p.name, p.len))
                    .collect::<Vec<_>>()
                    .join(", "),
                interface
                    .outputs
                    .iter()
                    .map(|p| format!("{}[{}]", p.name, p.len))
                    .collect::<Vec<_>>()
                    .join(", "),
                interface.monitors.len()
            ))
        }
    };
    check("ports", ports);
    let declared = |r: Result<Outputs, railbridge_schemas::node_to_orchestrator::Failure>| {
        r.map_err(|f| f.message)
            .and_then(|o| check_outputs(&interface, &o).map(|()| o))
    };
    // 4. Initialization: the run's first inputs (coupling data all zero),
    // then the converged ones.
    let first_init = declared(h.initialize(&reference.initial_first));
    let init = first_init.and_then(|_| declared(h.initialize(&reference.initial)));
    let init_ok = check(
        "initialize",
        init.map(|_| {
            "the run's first inputs (coupling data all zero), then the converged ones".to_string()
        }),
    );
    let committed0 = h.commit(0).map_err(|f| f.message);
    // 5. Steps 1 and 2 (step 1 also checks rollback, 6).
    let first = declared(h.advance(1, &reference.step1));
    let other = declared(h.advance(1, &reference.step1_other));
    let again = declared(h.advance(1, &reference.step1));
    let commit1 = h.commit(1).map_err(|f| f.message);
    let snapshot = h.checkpoint(1);
    let step2 = declared(h.advance(2, &reference.step2));
    let advanced = match (&first, &other, &step2) {
        (Ok(_), Ok(_), Ok(_)) => Ok("steps 1 and 2, outputs as declared".to_string()),
        (Err(e), _, _) | (_, Err(e), _) | (_, _, Err(e)) => Err(e.clone()),
    };
    if init_ok {
        check("advance", advanced);
    }
    check(
        "rollback",
        same_reply(&first, &again).map(|()| {
            "step 1 repeated with other inputs, then with the first ones: the same bytes".into()
        }),
    );
    check(
        "commit",
        committed0
            .and(commit1)
            .map(|()| "steps 0 and 1 committed".to_string()),
    );
    // 8. Checkpoint: step 2 again from the restored snapshot of step 1.
    let checkpoint = match snapshot {
        Err(f) if f.message.starts_with(TRANSPORT) => Err(f.message),
        Err(f) => Ok(format!(
            "keeps no checkpoints (optional; `railbridge run --checkpoint-every-s` names it): {}",
            f.message
        )),
        Ok(s) if s.kind != kind => Err(format!(
            "a snapshot of kind `{}`, expected `{kind}`",
            s.kind
        )),
        Ok(s) => {
            let bytes = s.state.len();
            h.commit(2)
                .and_then(|()| h.restore(1, s))
                .map_err(|f| f.message)
                .and_then(|()| {
                    let again = declared(h.advance(2, &reference.step2));
                    same_reply(&step2, &again)
                })
                .map(|()| {
                    format!(
                        "a snapshot of step 1 ({bytes} bytes), restored after step 2: step 2 \
                         answered with the same bytes"
                    )
                })
        }
    };
    check("checkpoint", checkpoint);
    // 9. Bad inputs, then the good step again.
    let mut bad = Vec::new();
    let good = &reference.step2;
    if let Some(p) = good.first() {
        let mut short = good.to_vec();
        short[0].values.pop();
        bad.push((format!("port `{}` one value short", p.name), 2, short));
        let mut nan = good.to_vec();
        if let Some(v) = nan[0].values.first_mut() {
            *v = f64::NAN;
            bad.push((format!("a NaN on port `{}`", p.name), 2, nan));
        }
        bad.push((format!("port `{}` missing", p.name), 2, good[1..].to_vec()));
    }
    bad.push((
        "an Advance of step 5 (out of sequence)".into(),
        5,
        good.to_vec(),
    ));
    let mut refused = Ok(Vec::new());
    for (what, step, inputs) in bad {
        match h.advance(step, &inputs) {
            Err(f) if !f.message.starts_with(TRANSPORT) => {
                if let Ok(v) = refused.as_mut() {
                    v.push(what);
                }
            }
            Err(f) => {
                refused = Err(format!("{what}: {}", f.message));
                break;
            }
            Ok(_) => {
                refused = Err(format!("{what}: answered with outputs, not `Failed`"));
                break;
            }
        }
    }
    let after = declared(h.advance(2, good));
    let bad_inputs = refused.and_then(|v| {
        same_reply(&step2, &after)
            .map_err(|e| format!("after the refusals step 2 answers otherwise: {e}"))
            .map(|()| format!("refused: {}; the committed state stayed", v.join(", ")))
    });
    check("bad inputs", bad_inputs);
    // 10. A time window of steps 2 and 3 from the committed step 1: its
    // steps answer as an Advance of step 2 and, after step 2 is committed,
    // an Advance of step 3 do (with the same inputs).
    let window = match h.advance_window(2, &[good.to_vec(), good.to_vec()]) {
        Err(f) if f.message.starts_with(TRANSPORT) => Err(f.message),
        Err(f) => Ok(format!(
            "does not serve AdvanceWindow (optional; a run with `window_steps` > 1 names it): {}",
            f.message
        )),
        Ok(w) => {
            let mut w = w.into_iter();
            let (w2, w3) = (w.next(), w.next());
            let w2 = w2
                .ok_or_else(|| "no outputs".to_string())
                .and_then(|o| check_outputs(&interface, &o).map(|()| o));
            let w3 = w3
                .ok_or_else(|| "no outputs".to_string())
                .and_then(|o| check_outputs(&interface, &o).map(|()| o));
            let step3 = declared(h.advance(2, good))
                .and_then(|_| h.commit(2).map_err(|f| f.message))
                .and_then(|()| declared(h.advance(3, good)));
            same_reply(&step2, &w2)
                .map_err(|e| format!("its step 2: {e}"))
                .and_then(|()| same_reply(&step3, &w3).map_err(|e| format!("its step 3: {e}")))
                .map(|()| {
                    "a window of steps 2 and 3 answered as steps 2 and 3 one by one".to_string()
                })
        }
    };
    check("window", window);
    check("strangers", strangers());
    check(
        "shutdown",
        h.shutdown()
            .map(|()| "acknowledged".to_string())
            .map_err(|f| f.message),
    );
    checks
}
