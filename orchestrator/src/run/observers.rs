//! Observers of the run loop ([`super::executor`]), told of the start, of
//! every committed step and of the end — argmin's shape: the loop computes,
//! the observers write, draw and log.
//!
//! - [`TimeseriesCsv`] — `timeseries.csv`: one row per committed step, written
//!   in whole rows and flushed at least every 200 ms, so an aborted run leaves
//!   a valid CSV;
//! - [`SummaryJson`] — `summary.json`: rewritten atomically (write, then
//!   rename) at the start, about once a second, and at the end;
//!   `"completed": false` and `"status": "running"` / `"failed"` until the run
//!   completes;
//! - [`Progress`] — a progress bar on a terminal, nothing otherwise;
//! - [`Tracing`] — a `tracing` event per step (debug level) and at the end.

use super::checkpoint::{Counters, RunCheckpoint};
use crate::input::InputError;
use serde::Serialize;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// An observer of a run (module docs).
pub trait Observer {
    /// The run starts its steps (the nodes are configured).
    fn on_start(&mut self, info: &RunInfo) -> anyhow::Result<()>;
    /// A step was committed: its time and record.
    fn on_step(&mut self, row: &StepRow) -> anyhow::Result<()>;
    /// The run ended (successfully or not).
    fn on_finish(&mut self, outcome: &Outcome) -> anyhow::Result<()>;
    /// A checkpoint of the last step told is being written: make what is
    /// written so far durable and put into `checkpoint` what going on from
    /// it needs (default: nothing).
    fn on_checkpoint(&mut self, checkpoint: &mut RunCheckpoint) -> anyhow::Result<()> {
        let _ = checkpoint;
        Ok(())
    }
    /// The run goes on from `checkpoint` (in place of [`Observer::on_start`],
    /// which is the default).
    fn on_resume(&mut self, info: &RunInfo, checkpoint: &RunCheckpoint) -> anyhow::Result<()> {
        let _ = checkpoint;
        self.on_start(info)
    }
}

/// What an observer is told at the start of a run.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// The run id.
    pub run_id: String,
    /// The case file.
    pub case: String,
    /// Node placement.
    pub placement: String,
    /// Coupling scheme.
    pub scheme: String,
    /// Steps planned (not counting the initial state).
    pub steps_planned: u64,
    /// The case's `--set` overrides, `KEY=VALUE` as TOML.
    pub set: Vec<String>,
    /// The monitor columns, in the order of [`StepRow::monitors`].
    pub columns: Vec<String>,
    /// Facts of the problem for `summary.json`.
    pub facts: serde_json::Map<String, serde_json::Value>,
}

/// One committed step.
#[derive(Debug, Clone)]
pub struct StepRow {
    /// Step index (0 = initial state).
    pub step: u64,
    /// Time, s.
    pub time_s: f64,
    /// Monitored values, in the order of the header.
    pub monitors: Vec<f64>,
    /// Coupling iterations of the step (of its time window, which
    /// `window_steps` > 1 iterates as one).
    pub iterations: u32,
    /// Final fixed-point residual ‖r‖₂.
    pub residual: f64,
    /// Whether the convergence measures held.
    pub converged: bool,
    /// Round trips to the nodes in the step (in its window, on the row of
    /// the window's last step; 0 on the others).
    pub round_trips: u32,
    /// Steps of the step's time window (1: step by step).
    pub window_steps: u32,
    /// Whether this is the last step of its window (always, step by step).
    pub window_end: bool,
}

/// How a run ended.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// All steps done.
    Completed,
    /// Stopped by an error.
    Failed(String),
    /// Stopped by SIGINT or SIGTERM after a committed step.
    Interrupted {
        /// The signal's name.
        signal: &'static str,
        /// The last step committed.
        step: u64,
    },
}

/// Writes `timeseries.csv`: `t,<monitors…>,iterations,residual`.
pub struct TimeseriesCsv {
    path: PathBuf,
    file: Option<File>,
    buffer: String,
    last_flush: Instant,
    /// Bytes written into the file (header and flushed rows).
    written: u64,
}

impl TimeseriesCsv {
    /// A writer of `path` (created, with its header, when the run starts).
    pub fn new(path: &Path) -> Self {
        Self {
            path: path.to_path_buf(),
            file: None,
            buffer: String::new(),
            last_flush: Instant::now(),
            written: 0,
        }
    }

    fn flush_rows(&mut self) -> anyhow::Result<()> {
        if let Some(file) = self.file.as_mut()
            && !self.buffer.is_empty()
        {
            file.write_all(self.buffer.as_bytes())?;
            self.written += self.buffer.len() as u64;
            self.buffer.clear();
        }
        self.last_flush = Instant::now();
        Ok(())
    }
}

/// The header line of `timeseries.csv`.
fn header(info: &RunInfo) -> String {
    let mut header = String::from("t");
    for m in &info.columns {
        header.push(',');
        header.push_str(m);
    }
    header.push_str(",iterations,residual\n");
    header
}

impl Observer for TimeseriesCsv {
    fn on_start(&mut self, info: &RunInfo) -> anyhow::Result<()> {
        let path = &self.path;
        let mut file = File::create(path)
            .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", path.display()))?;
        let header = header(info);
        file.write_all(header.as_bytes())?;
        self.written = header.len() as u64;
        self.file = Some(file);
        Ok(())
    }

    /// The rows up to the checkpoint's step are kept (the header checked),
    /// the rows after it cut off; the run appends from there.
    fn on_resume(&mut self, info: &RunInfo, checkpoint: &RunCheckpoint) -> anyhow::Result<()> {
        use std::io::{Read as _, Seek as _};
        let path = &self.path;
        let bad = |what: String| InputError::new(path, what);
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(path)
            .map_err(|e| bad(format!("cannot open the results to resume: {e}")))?;
        let len = file.metadata()?.len();
        let keep = checkpoint.timeseries_bytes;
        if len < keep {
            return Err(bad(format!(
                "holds {len} bytes, fewer than the {keep} of the checkpoint's step {}: \
                 it was changed since",
                checkpoint.step
            ))
            .into());
        }
        let want = header(info);
        let mut head = vec![0; want.len()];
        file.read_exact(&mut head)
            .ok()
            .filter(|_| head == want.as_bytes())
            .ok_or_else(|| bad("its header is not that of this run".into()))?;
        file.set_len(keep)?;
        file.seek(std::io::SeekFrom::End(0))?;
        self.written = keep;
        self.file = Some(file);
        Ok(())
    }

    fn on_checkpoint(&mut self, checkpoint: &mut RunCheckpoint) -> anyhow::Result<()> {
        self.flush_rows()?;
        if let Some(file) = self.file.as_mut() {
            file.sync_data()?;
        }
        checkpoint.timeseries_bytes = self.written;
        Ok(())
    }

    fn on_step(&mut self, row: &StepRow) -> anyhow::Result<()> {
        use std::fmt::Write as _;
        // `{:?}` of f64 is the shortest representation that round-trips: the
        // same bits always give the same text, whatever the placement.
        write!(self.buffer, "{:?}", row.time_s)?;
        for m in &row.monitors {
            write!(self.buffer, ",{m:?}")?;
        }
        writeln!(self.buffer, ",{},{:?}", row.iterations, row.residual)?;
        if self.buffer.len() > 1 << 16 || self.last_flush.elapsed() > Duration::from_millis(200) {
            self.flush_rows()?;
        }
        Ok(())
    }
    fn on_finish(&mut self, _outcome: &Outcome) -> anyhow::Result<()> {
        self.flush_rows()?;
        if let Some(file) = self.file.as_mut() {
            file.sync_data()?;
        }
        Ok(())
    }
}

/// The headline figures of a run, as written to `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// `running`, `completed`, `failed` or `interrupted` (SIGINT or SIGTERM).
    pub status: String,
    /// Whether every planned step was done.
    pub completed: bool,
    /// Whether the files hold only part of the run.
    pub partial: bool,
    /// The run id.
    pub run_id: String,
    /// The case file.
    pub case: String,
    /// Node placement.
    pub placement: String,
    /// Coupling scheme.
    pub scheme: String,
    /// Steps planned (not counting the initial state).
    pub steps_planned: u64,
    /// The keys of the case set on the command line (`--set`), in order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
    /// What the steps so far add up to: steps, time, iterations, round trips
    /// (flattened: the keys `steps_completed` … `round_trips`).
    #[serde(flatten)]
    pub counters: Counters,
    /// Wall time so far, s.
    pub wall_time_s: f64,
    /// Wall time of the steps alone, from the committed initial state to the
    /// last step written, s (no placement, handshake or initialization).
    pub loop_wall_time_s: f64,
    /// Simulated time reached / `loop_wall_time_s`: above 1, faster than real time.
    pub real_time_factor: f64,
    /// Wall time per coupling iteration, µs.
    pub wall_time_per_iteration_us: f64,
    /// The error that stopped the run, if any.
    pub error: Option<String>,
    /// The steps this run was resumed from (`railbridge run --resume`), oldest
    /// first; the wall times are those since the last resume.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub resumed_at_steps: Vec<u64>,
    /// Facts of the problem (a vehicle–bridge run: `flange_contact`).
    #[serde(flatten)]
    pub facts: serde_json::Map<String, serde_json::Value>,
}

/// Keeps `summary.json` up to date.
pub struct SummaryJson {
    path: PathBuf,
    /// The figures.
    pub summary: Summary,
    started: Instant,
    /// When the initial state was reported (the steps start).
    loop_started: Option<Instant>,
    last_write: Instant,
    finished: bool,
}

impl SummaryJson {
    /// Whether the end of the run has been written.
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// The run goes on from `checkpoint`: its counters, and its step among
    /// the resumes (before anything is written, so that a resume that fails
    /// at once still reports the steps on disk).
    pub fn resume_from(&mut self, checkpoint: &RunCheckpoint) {
        self.summary.counters = checkpoint.counters;
        self.summary.resumed_at_steps = checkpoint.resumed_at_steps.clone();
        self.summary.resumed_at_steps.push(checkpoint.step);
    }

    /// A writer of `path`; the clock of the run's wall time starts now.
    pub fn new(path: &Path) -> Self {
        Self {
            path: path.to_path_buf(),
            summary: Summary {
                status: "running".into(),
                completed: false,
                partial: true,
                run_id: String::new(),
                case: String::new(),
                placement: String::new(),
                scheme: String::new(),
                steps_planned: 0,
                set: Vec::new(),
                counters: Counters::default(),
                wall_time_s: 0.0,
                loop_wall_time_s: 0.0,
                real_time_factor: 0.0,
                wall_time_per_iteration_us: 0.0,
                error: None,
                resumed_at_steps: Vec::new(),
                facts: Default::default(),
            },
            started: Instant::now(),
            loop_started: None,
            last_write: Instant::now(),
            finished: false,
        }
    }

    fn write(&mut self) -> anyhow::Result<()> {
        self.summary.wall_time_s = self.started.elapsed().as_secs_f64();
        if let Some(t) = self.loop_started {
            let s = &mut self.summary;
            s.loop_wall_time_s = t.elapsed().as_secs_f64();
            if s.loop_wall_time_s > 0.0 {
                s.real_time_factor = s.counters.time_reached_s / s.loop_wall_time_s;
            }
        }
        let total = self.summary.counters.iterations_total;
        if total > 0 {
            self.summary.wall_time_per_iteration_us = self.summary.wall_time_s * 1e6 / total as f64;
        }
        write_json_atomically(&self.path, &self.summary)?;
        self.last_write = Instant::now();
        Ok(())
    }
}

/// Writes `value` as pretty JSON to `path` via a temporary file and a rename,
/// so readers never see a half-written file.
pub fn write_json_atomically<T: Serialize>(path: &Path, value: &T) -> anyhow::Result<()> {
    let tmp = path.with_extension("json.tmp");
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    std::fs::write(&tmp, text)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    Ok(())
}

impl Observer for SummaryJson {
    fn on_start(&mut self, info: &RunInfo) -> anyhow::Result<()> {
        let s = &mut self.summary;
        s.run_id = info.run_id.clone();
        s.case = info.case.clone();
        s.placement = info.placement.clone();
        s.scheme = info.scheme.clone();
        s.steps_planned = info.steps_planned;
        s.set = info.set.clone();
        s.facts = info.facts.clone();
        self.write()
    }

    /// The counters were taken from the checkpoint by
    /// [`SummaryJson::resume_from`]; the loop's clock starts now.
    fn on_resume(&mut self, info: &RunInfo, _: &RunCheckpoint) -> anyhow::Result<()> {
        self.loop_started = Some(Instant::now());
        self.on_start(info)
    }

    fn on_checkpoint(&mut self, checkpoint: &mut RunCheckpoint) -> anyhow::Result<()> {
        checkpoint.counters = self.summary.counters;
        checkpoint.resumed_at_steps = self.summary.resumed_at_steps.clone();
        self.write()
    }

    fn on_step(&mut self, row: &StepRow) -> anyhow::Result<()> {
        if row.step == 0 {
            self.loop_started = Some(Instant::now());
        }
        self.summary.counters.add(row);
        if self.last_write.elapsed() > Duration::from_secs(1) {
            self.write()?;
        }
        Ok(())
    }
    fn on_finish(&mut self, outcome: &Outcome) -> anyhow::Result<()> {
        let s = &mut self.summary;
        match outcome {
            Outcome::Completed => {
                s.status = "completed".into();
                s.completed = true;
                s.partial = false;
            }
            Outcome::Interrupted { signal, step } => {
                s.status = "interrupted".into();
                s.completed = false;
                s.partial = true;
                s.error = Some(format!("interrupted by {signal} after step {step}"));
            }
            Outcome::Failed(e) => {
                s.status = "failed".into();
                s.completed = false;
                s.partial = true;
                s.error = Some(e.clone());
            }
        }
        self.assess_running_safety();
        self.finished = true;
        self.write()
    }
}

impl SummaryJson {
    /// A vehicle–bridge run (its facts hold the running-safety inputs): the
    /// assessment of its `timeseries.csv`, beside this file, as
    /// `running_safety` (what `railbridge safety DIR` writes; an error
    /// message there when the series cannot be assessed, e.g. no steps).
    fn assess_running_safety(&mut self) {
        let facts = &mut self.summary.facts;
        let Some(inputs) = facts.get(crate::safety::SAFETY_INPUTS).cloned() else {
            return;
        };
        let csv = self.path.with_file_name("timeseries.csv");
        let assessment = serde_json::from_value::<crate::safety::SafetyInputs>(inputs)
            .map_err(|e| e.to_string())
            .and_then(|inputs| crate::safety::assess_file(&csv, &inputs))
            .and_then(|a| serde_json::to_value(a).map_err(|e| e.to_string()))
            .unwrap_or_else(|e| serde_json::json!({ "error": e }));
        facts.insert(RUNNING_SAFETY.into(), assessment);
    }
}

/// The key of the running-safety assessment in `summary.json`.
pub const RUNNING_SAFETY: &str = "running_safety";

/// The progress bar of a run: drawn on a terminal, invisible otherwise.
pub struct Progress {
    bar: indicatif::ProgressBar,
    shown: bool,
}

impl Progress {
    /// A bar, drawn only if `shown` and stderr is a terminal.
    pub fn new(shown: bool) -> Self {
        Self {
            bar: indicatif::ProgressBar::hidden(),
            shown,
        }
    }
}

impl Observer for Progress {
    fn on_start(&mut self, info: &RunInfo) -> anyhow::Result<()> {
        if self.shown {
            self.bar = crate::progress::bar(info.steps_planned, "steps");
        }
        Ok(())
    }
    fn on_resume(&mut self, info: &RunInfo, checkpoint: &RunCheckpoint) -> anyhow::Result<()> {
        self.on_start(info)?;
        self.bar.set_position(checkpoint.step);
        Ok(())
    }
    fn on_step(&mut self, row: &StepRow) -> anyhow::Result<()> {
        self.bar.inc(u64::from(row.step > 0));
        Ok(())
    }
    fn on_finish(&mut self, _outcome: &Outcome) -> anyhow::Result<()> {
        self.bar.finish_and_clear();
        Ok(())
    }
}

/// `tracing` events of a run: one per step at debug level, and the end.
#[derive(Debug, Default)]
pub struct Tracing {
    run_id: String,
}

impl Observer for Tracing {
    fn on_start(&mut self, info: &RunInfo) -> anyhow::Result<()> {
        self.run_id = info.run_id.clone();
        tracing::info!(run = %info.run_id, steps = info.steps_planned, "run starts");
        Ok(())
    }
    fn on_step(&mut self, row: &StepRow) -> anyhow::Result<()> {
        tracing::debug!(
            step = row.step,
            t = row.time_s,
            iterations = row.iterations,
            residual = row.residual,
            "step committed"
        );
        // An unconverged step is logged by the coupler (the first few) and
        // counted in summary.json.
        Ok(())
    }
    fn on_finish(&mut self, outcome: &Outcome) -> anyhow::Result<()> {
        match outcome {
            Outcome::Completed => tracing::info!(run = %self.run_id, "run completed"),
            Outcome::Failed(e) => tracing::info!(run = %self.run_id, error = %e, "run failed"),
            Outcome::Interrupted { signal, step } => {
                tracing::info!(run = %self.run_id, signal, step, "run interrupted")
            }
        }
        Ok(())
    }
}
