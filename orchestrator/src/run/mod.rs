//! `railbridge run`: one coupled run, from case file to result files.
//!
//! | file | role |
//! |---|---|
//! | [`case`] | the case file: `[run]`, `[coupling]`, `[placement]` and the problem's sections |
//! | [`placement`] | where nodes run: spawned processes, in-process threads, external |
//! | [`session`] | the session lifecycle: link, placed nodes, handshake, configuration, shutdown |
//! | [`executor`] | the step loop over the coupling engine ([`crate::coupling`]), with observers |
//! | [`observers`] | `timeseries.csv`, `summary.json`, the progress bar, tracing |
//! | [`record`] | `--record DIR`: every exchange of every node, for replay |
//! | [`interrupt`] | SIGINT/SIGTERM: stop after the step in progress, record `interrupted` |
//! | [`checkpoint`] | `--checkpoint-every-s`, `--resume`: the run's state at a step, to go on from |
//!
//! A run is: read the case → plan the problem (cheap: `crate::problems`) →
//! place the nodes and wait for them → handshake → configure → the steps →
//! shut every node down.

pub mod case;
pub mod checkpoint;
pub mod executor;
pub mod interrupt;
pub mod observers;
pub mod placement;
pub mod record;
pub mod session;

use crate::coupling::settings::Acceleration;
use crate::coupling::{Bus, Coupler};
use crate::input::{CaseFiles, InputError};
use crate::problems::{Plan, PlanContext, check_sections};
use crate::registry::Registry;
use anyhow::Context;
use case::{Case, Override};
use checkpoint::RunCheckpoint;
use observers::{Observer, Progress, RunInfo, SummaryJson, TimeseriesCsv, Tracing};
use placement::PlacementMode;
use railbridge_schemas::harness::NodeHarness;
use railbridge_schemas::hht::Hht;
use railbridge_schemas::ids::RunId;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `railbridge run` was asked to do.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The case file.
    pub case_path: PathBuf,
    /// Output directory.
    pub out_dir: PathBuf,
    /// Placement that overrides the case's.
    pub placement: Option<PlacementMode>,
    /// Run id (default: a fresh one).
    pub run_id: Option<RunId>,
    /// Endpoints to listen on, overriding the case's.
    pub listen: Option<Vec<String>>,
    /// Endpoints of a router to connect to, overriding the case's (without
    /// `listen`, the orchestrator then listens nowhere).
    pub connect: Option<Vec<String>>,
    /// TLS files, overriding the case's `[placement.tls]`.
    pub tls: Option<railbridge_schemas::link::TlsFiles>,
    /// Show a progress bar (on a terminal only).
    pub progress: bool,
    /// Write every node's exchanges into this directory.
    pub record: Option<PathBuf>,
    /// Nodes (by id) to make external, besides the case's `placement.external`.
    pub external: Vec<String>,
    /// Replace the results of an earlier run in `out_dir` (once the new run
    /// has completed; until then they stay as they are).
    pub force: bool,
    /// Write a checkpoint every this many seconds of simulated time
    /// ([`checkpoint`]); a resumed run keeps its checkpoint's interval
    /// unless this is given.
    pub checkpoint_every_s: Option<f64>,
    /// Go on from the checkpoint in this directory (which is then `out_dir`
    /// too); `case_path` must be the case it was written with.
    pub resume: Option<PathBuf>,
    /// `--set KEY=VALUE` overrides of the case ([`case::Override`]); a
    /// resumed run takes its checkpoint's instead.
    pub set: Vec<Override>,
}

impl RunOptions {
    /// Run `case` into `out` with the case's placement and a fresh run id.
    pub fn new(case: impl Into<PathBuf>, out: impl Into<PathBuf>) -> Self {
        Self {
            case_path: case.into(),
            out_dir: out.into(),
            placement: None,
            run_id: None,
            listen: None,
            connect: None,
            tls: None,
            progress: false,
            record: None,
            external: Vec::new(),
            force: false,
            checkpoint_every_s: None,
            resume: None,
            set: Vec::new(),
        }
    }
}

/// Figures of a finished run.
#[derive(Debug, Clone)]
pub struct RunStats {
    /// The run id.
    pub run_id: RunId,
    /// Steps done.
    pub steps: u64,
    /// Coupling iterations, initialization included.
    pub iterations: u64,
    /// Wall time of the coupling loop alone (initialization and steps), s.
    pub loop_wall_s: f64,
    /// Wall time of the whole run (placement, handshakes, loop, shutdown), s.
    pub total_wall_s: f64,
}

/// Plans a case: finds its problem, checks its sections, lets the problem plan
/// its nodes (`case_path` locates the files the case names) and runs each
/// node kind's cheap check on its parameters.
pub fn plan(registry: &Registry, case: &Case, case_path: &Path) -> Result<Plan, InputError> {
    let name = &case.run.problem;
    let problem = registry.problem(name).ok_or_else(|| {
        let known: Vec<&str> = registry.problems().iter().map(|p| p.name()).collect();
        InputError::key(
            case_path,
            "run.problem",
            format!(
                "unknown problem `{name}`: expected one of {}",
                known.join(", ")
            ),
        )
    })?;
    let in_case = |e| InputError::section(case_path, e);
    check_sections(problem, &case.sections).map_err(|e| case.explain(in_case(e)))?;
    // The Jacobian scheme's derivative every this many steps, if it is the acceleration.
    let load_jacobian = match case.coupling.acceleration {
        Acceleration::Jacobian { every_steps, .. } => Some(every_steps),
        _ => None,
    };
    if load_jacobian.is_some() && !problem.writes_load_jacobian() {
        return Err(case.explain(InputError::key(
            case_path,
            "coupling.acceleration.kind",
            format!(
                "\"jacobian\" takes Newton steps with the derivative a node returns of its \
                 loads, and no node of problem `{name}` does: expected another kind, such as \
                 \"iqn-ils\""
            ),
        )));
    }
    let files = CaseFiles::new(case_path);
    let hht = Hht::new(case.run.alpha)
        .map_err(|e| InputError::key(case_path, "run.alpha", e.to_string()))?;
    if load_jacobian.is_some()
        && case.coupling.predictor == crate::coupling::settings::Predictor::Constant
    {
        tracing::warn!(
            case = %case_path.display(),
            "acceleration kind \"jacobian\" learns the vehicle and the bridge from the loads' \
             changes, and with predictor = \"constant\" the contact points jump a step's travel \
             at the first iteration: it takes about as many iterations as IQN-ILS; \
             predictor = \"linear\" moves them with the vehicle"
        );
    }
    let ctx = PlanContext {
        time_step_s: case.run.time_step_s,
        hht,
        files: &files,
        load_jacobian,
    };
    let plan = problem
        .plan(&ctx, &case.sections)
        .map_err(|e| case.explain(in_case(e)))?;
    for node in &plan.nodes {
        let kind = registry.kind(&node.kind).ok_or_else(|| {
            InputError::new(
                case_path,
                format!("node `{}`: unknown node kind `{}`", node.id, node.kind),
            )
        })?;
        kind.check(&node.parameters_toml).map_err(|e| {
            case.explain(InputError::new(
                case_path,
                format!("parameters of node `{}`: {e}", node.id),
            ))
        })?;
    }
    Ok(plan)
}

/// Reads, plans and checks a coupled case without running it. With `deep`,
/// also configures every node in this process (what the nodes would refuse
/// at the start of the run, at the cost of their full set-up: eigenproblems,
/// contact tables, static equilibria).
pub fn validate(
    registry: &Registry,
    path: &Path,
    deep: bool,
    set: &[Override],
) -> anyhow::Result<Case> {
    let case = Case::load_with(path, set)?;
    let plan = plan(registry, &case, path)?;
    external_nodes(&case, &RunOptions::new(path, "."), &plan)?;
    if deep {
        for node in &plan.nodes {
            let kind = registry.kind(&node.kind).expect("planned kinds are known");
            let mut harness = NodeHarness::over(kind.make(node.id.clone()), node.id.clone());
            harness
                .configure(case.run.time_step_s, case.run.alpha, &node.parameters_toml)
                .map_err(|f| InputError::new(path, f.message))?;
        }
    }
    Ok(case)
}

/// Runs a case with the built-in node kinds and problems.
pub fn run(opts: &RunOptions) -> anyhow::Result<RunStats> {
    run_with(&Registry::builtin(), opts)
}

/// The external nodes of a run: the case's `placement.external` and the
/// command line's, each of which must be a node of the plan.
fn external_nodes(
    case: &Case,
    opts: &RunOptions,
    plan: &Plan,
) -> Result<Vec<railbridge_schemas::ids::NodeId>, InputError> {
    let known: Vec<&str> = plan.nodes.iter().map(|n| n.id.as_str()).collect();
    let mut out = Vec::new();
    for (key, name) in case
        .placement
        .external
        .iter()
        .map(|n| ("placement.external", n))
        .chain(opts.external.iter().map(|n| ("--external", n)))
    {
        let node = plan
            .nodes
            .iter()
            .find(|n| n.id.as_str() == name)
            .ok_or_else(|| {
                let what = format!(
                    "no node `{name}` in this run; its nodes are {}",
                    known.join(", ")
                );
                if key == "--external" {
                    InputError::new("--external", what)
                } else {
                    InputError::key(&opts.case_path, key, what)
                }
            })?;
        if !out.contains(&node.id) {
            out.push(node.id.clone());
        }
    }
    Ok(out)
}

/// The case's `[placement]` with the command line's endpoints and TLS files
/// in place of the case's, the TLS files checked.
fn placement_of(case: &Case, opts: &RunOptions) -> Result<placement::PlacementSection, InputError> {
    let mut p = case.placement.clone();
    if let Some(connect) = &opts.connect {
        p.connect = connect.clone();
        p.listen = Vec::new();
    }
    if let Some(listen) = &opts.listen {
        p.listen = listen.clone();
    }
    // The case's own TLS files were found and checked by `Case::load`; the
    // command line's are checked here.
    if let Some(t) = &opts.tls {
        p.tls = Some(t.clone());
        for (flag, path) in [
            ("--tls-ca", &t.ca_file),
            ("--tls-cert", &t.cert_file),
            ("--tls-key", &t.key_file),
        ] {
            if !path.is_file() {
                return Err(InputError::new(
                    flag,
                    format!(
                        "expected a readable PEM file, {} is not one",
                        path.display()
                    ),
                ));
            }
        }
    }
    if p.listen.is_empty() && p.connect.is_empty() {
        return Err(InputError::key(
            &opts.case_path,
            "placement.listen",
            "expected an endpoint to listen on, or a router in placement.connect / --connect",
        ));
    }
    Ok(p)
}

/// The placement of a run in words, for `summary.json`.
fn placement_name(mode: PlacementMode, external: &[railbridge_schemas::ids::NodeId]) -> String {
    if external.is_empty() || mode == PlacementMode::External {
        mode.name().into()
    } else {
        let ids: Vec<&str> = external.iter().map(|n| n.as_str()).collect();
        format!("{} (external: {})", mode.name(), ids.join(", "))
    }
}

/// Runs a case with the node kinds and problems of `registry`.
///
/// From the moment the case is planned, `summary.json` records the run:
/// a failure before the first step (a node that never comes, a kind or port
/// mismatch, a node refusing its configuration) leaves it `failed` with the
/// error and no steps.
pub fn run_with(registry: &Registry, opts: &RunOptions) -> anyhow::Result<RunStats> {
    let started = Instant::now();
    let resume = opts
        .resume
        .as_deref()
        .map(RunCheckpoint::read)
        .transpose()?;
    // A resumed run is the run of its checkpoint, with its overrides.
    let set = match &resume {
        Some(cp) => cp.overrides().map_err(|e| {
            InputError::new(
                opts.resume
                    .as_deref()
                    .unwrap_or(Path::new("."))
                    .join(checkpoint::FILE),
                e,
            )
        })?,
        None => opts.set.clone(),
    };
    let case = Case::load_with(&opts.case_path, &set)?;
    let mode = opts.placement.unwrap_or(case.placement.mode);
    let plan = plan(registry, &case, &opts.case_path)?;
    let template = checkpoint_template(opts, &case, &plan)?;
    if let (Some(cp), Some(dir)) = (&resume, &opts.resume) {
        check_resume(cp, &template, dir, &opts.case_path)?;
    }
    let external = external_nodes(&case, opts, &plan)?;
    let placement = placement_of(&case, opts)?;
    let secret = railbridge_schemas::auth::RunSecret::from_env_or_fresh().map_err(|e| {
        InputError::new(
            railbridge_schemas::auth::SECRET_ENV,
            format!("the run secret in the environment: {e}"),
        )
    })?;
    let run_id = opts.run_id.clone().unwrap_or_else(RunId::fresh);
    let work = match &opts.resume {
        Some(dir) => dir.clone(),
        None => work_dir(opts, &run_id)?,
    };
    std::fs::create_dir_all(&work)
        .with_context(|| format!("cannot create the output directory {}", work.display()))?;
    let info = RunInfo {
        run_id: run_id.to_string(),
        case: opts.case_path.display().to_string(),
        placement: placement_name(mode, &external),
        scheme: case.coupling.scheme.name().into(),
        steps_planned: case.steps(),
        set: case.overrides.iter().map(Override::to_string).collect(),
        columns: Vec::new(),
        facts: plan.facts.clone(),
    };
    let mut summary = SummaryJson::new(&work.join("summary.json"));
    if let Some(cp) = &resume {
        summary.resume_from(cp);
    }
    summary.on_start(&info)?;
    let every_s = opts
        .checkpoint_every_s
        .or(resume.as_ref().map(|c| c.every_s));
    let checkpoints = every_s.map(|every_s| executor::Checkpoints {
        dir: work.clone(),
        every_steps: checkpoint::every_steps(every_s, case.run.time_step_s),
        template: RunCheckpoint {
            every_s,
            ..template
        },
    });
    let planned = Planned {
        case: &case,
        opts,
        plan: &plan,
        run_id: &run_id,
        out: &work,
        info,
        checkpoints: checkpoints.as_ref(),
        resume: resume.as_ref(),
    };
    let result = session::Session::open(
        registry,
        &run_id,
        secret,
        &plan.nodes,
        mode,
        &external,
        &placement,
    )
    .and_then(|mut session| {
        let result = planned.drive(&mut session.bus(), &mut summary);
        let interrupted = result
            .as_ref()
            .is_err_and(|e| e.downcast_ref::<interrupt::Interrupted>().is_some());
        // An interrupted run stopped cleanly: its nodes are shut down and waited for.
        let closed = session.close(result.is_ok() || interrupted);
        let stats = result?;
        closed?;
        Ok(stats)
    });
    let stats = match result {
        Ok(stats) => stats,
        Err(mut e) => {
            let resumable = checkpoints.is_some() && work.join(checkpoint::FILE).exists();
            if let Some(i) = e.downcast_mut::<interrupt::Interrupted>() {
                i.out = work.display().to_string();
                i.resumable = resumable;
            } else if resumable {
                e = e.context(format!(
                    "the last checkpoint is in {}: go on from it with `railbridge run --resume {}`",
                    work.join(checkpoint::FILE).display(),
                    work.display()
                ));
            }
            if !summary.finished() {
                summary.on_finish(&observers::Outcome::Failed(format!("{e:#}")))?;
            }
            if work != opts.out_dir {
                return Err(e.context(format!(
                    "the earlier results in {} are untouched; this run's are in {}",
                    opts.out_dir.display(),
                    work.display()
                )));
            }
            return Err(e);
        }
    };
    RunCheckpoint::remove(&work)?;
    if work != opts.out_dir && opts.resume.is_none() {
        replace_dir(&work, &opts.out_dir)?;
    }
    Ok(RunStats {
        run_id,
        steps: stats.steps,
        iterations: stats.iterations,
        loop_wall_s: stats.wall_s,
        total_wall_s: started.elapsed().as_secs_f64(),
    })
}

/// What every checkpoint of a run of `case` holds: the case file's text
/// and every node's parameters (the interval is filled in by the caller).
fn checkpoint_template(
    opts: &RunOptions,
    case: &Case,
    plan: &Plan,
) -> Result<RunCheckpoint, InputError> {
    let path = &opts.case_path;
    let read = |e: std::io::Error| InputError::new(path, format!("cannot read the case: {e}"));
    Ok(RunCheckpoint {
        software: format!("railbridge {}", env!("CARGO_PKG_VERSION")),
        case_path: std::fs::canonicalize(path).map_err(read)?,
        case_text: std::fs::read_to_string(path).map_err(read)?,
        nodes: plan
            .nodes
            .iter()
            .map(|n| checkpoint::NodeRecord {
                id: n.id.to_string(),
                kind: n.kind.clone(),
                parameters_toml: n.parameters_toml.clone(),
            })
            .collect(),
        every_s: 0.0,
        step: 0,
        coupler: crate::coupling::CouplerCheckpoint {
            values: Vec::new(),
            predictor: None,
            accelerator: Vec::new(),
            unconverged: 0,
        },
        snapshots: Vec::new(),
        timeseries_bytes: 0,
        counters: checkpoint::Counters::default(),
        resumed_at_steps: Vec::new(),
        steps_planned: case.steps(),
        set: case.overrides.iter().map(Override::to_string).collect(),
    })
}

/// A resume must be the run that wrote the checkpoint: the same case text
/// and the same nodes with the same parameters (and so the same files).
fn check_resume(
    cp: &RunCheckpoint,
    now: &RunCheckpoint,
    dir: &Path,
    case_path: &Path,
) -> Result<(), InputError> {
    let differs = |what: String| {
        InputError::new(
            case_path,
            format!(
                "{what} differs from the run whose checkpoint (step {}) is in {}; a resumed \
                 run must be the same run (change the placement with --placement, not the case)",
                cp.step,
                dir.display()
            ),
        )
    };
    if cp.case_text != now.case_text {
        return Err(differs("the case file".into()));
    }
    let ids = |r: &RunCheckpoint| r.nodes.iter().map(|n| n.id.clone()).collect::<Vec<_>>();
    if ids(cp) != ids(now) {
        return Err(differs(format!(
            "its nodes ({}, the checkpoint's {})",
            ids(now).join(", "),
            ids(cp).join(", ")
        )));
    }
    if let Some(n) = cp.nodes.iter().zip(&now.nodes).find(|(a, b)| a != b) {
        return Err(differs(format!(
            "the parameters of node `{}` (or a file they name)",
            n.1.id
        )));
    }
    if cp.steps_planned != now.steps_planned || cp.step > now.steps_planned {
        return Err(differs("the number of steps".into()));
    }
    Ok(())
}

/// Where a run writes: `--out` itself, unless it holds the results of an
/// earlier run — then that is refused (exit 2) without `--force`, and with it
/// the run writes beside it, into `<out>.partial-<run id>`, which replaces
/// `--out` only once the run has completed (so nothing is lost whatever
/// happens to the new run).
fn work_dir(opts: &RunOptions, run_id: &RunId) -> Result<PathBuf, InputError> {
    let out = &opts.out_dir;
    let holds_a_run = ["summary.json", "timeseries.csv"]
        .iter()
        .any(|f| out.join(f).exists());
    if !holds_a_run {
        return Ok(out.clone());
    }
    if !opts.force {
        return Err(InputError::new(
            out,
            "holds the results of an earlier run (summary.json, timeseries.csv): choose another \
             --out, or add --force to replace them once the new run has completed",
        ));
    }
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    Ok(out.with_file_name(format!("{name}.partial-{run_id}")))
}

/// Puts the completed run in `work` in the place of the earlier one in
/// `out`: the earlier one is moved aside first, then removed.
fn replace_dir(work: &Path, out: &Path) -> anyhow::Result<()> {
    let aside = work.with_extension("replaced");
    std::fs::rename(out, &aside)
        .with_context(|| format!("cannot move the earlier results {} aside", out.display()))?;
    std::fs::rename(work, out).with_context(|| {
        format!(
            "cannot move the new results {} to {} (the earlier ones are in {})",
            work.display(),
            out.display(),
            aside.display()
        )
    })?;
    std::fs::remove_dir_all(&aside)
        .with_context(|| format!("cannot remove the earlier results {}", aside.display()))
}

/// A run, planned and placed: what the steps need besides the bus.
struct Planned<'a> {
    case: &'a Case,
    opts: &'a RunOptions,
    plan: &'a Plan,
    run_id: &'a RunId,
    /// Where the results are written.
    out: &'a Path,
    /// What the observers are told (the columns are filled in once the nodes
    /// have declared their monitors).
    info: RunInfo,
    /// Checkpoints to write.
    checkpoints: Option<&'a executor::Checkpoints>,
    /// The checkpoint to go on from.
    resume: Option<&'a RunCheckpoint>,
}

impl Planned<'_> {
    /// The steps, with the recording of every exchange if asked for.
    fn drive(
        &self,
        bus: &mut dyn Bus,
        summary: &mut SummaryJson,
    ) -> anyhow::Result<executor::LoopStats> {
        match &self.opts.record {
            Some(dir) => {
                let mut recorder = record::RecordingBus::new(bus, &self.plan.nodes);
                let result = self.steps(&mut recorder, summary);
                let written = recorder.write(dir);
                let stats = result?;
                written?;
                Ok(stats)
            }
            None => self.steps(bus, summary),
        }
    }

    /// Handshake, configuration and the steps, with the observers.
    fn steps(
        &self,
        bus: &mut dyn Bus,
        summary: &mut SummaryJson,
    ) -> anyhow::Result<executor::LoopStats> {
        let (case, plan) = (self.case, self.plan);
        session::handshake(bus, &plan.nodes, self.run_id)?;
        let infos = session::configure(bus, &plan.nodes, case.run.time_step_s, case.run.alpha)?;
        let stages: Vec<usize> = plan.nodes.iter().map(|n| n.stage).collect();
        let mut coupler = Coupler::new(infos, &stages, &case.coupling)?;
        if let Some(cp) = self.resume {
            let t_n = cp.step.saturating_sub(1) as f64 * case.run.time_step_s;
            coupler
                .restore(bus, cp.step, t_n, &cp.coupler, &cp.snapshots)
                .map_err(|e| executor::named(e, "--resume"))?;
        }
        let info = RunInfo {
            columns: coupler.monitor_names(),
            ..self.info.clone()
        };
        let out = self.out;
        let mut csv = TimeseriesCsv::new(&out.join("timeseries.csv"));
        let mut progress = Progress::new(self.opts.progress);
        let mut tracing = Tracing::default();
        let mut observers: [&mut dyn Observer; 4] =
            [&mut csv, summary, &mut progress, &mut tracing];
        executor::execute(
            &mut coupler,
            bus,
            case.run.time_step_s,
            &info,
            &mut observers,
            self.checkpoints,
            self.resume,
        )
    }
}
