//! Checkpoint and restart: `railbridge run CASE --out DIR --checkpoint-every-s T`
//! writes `DIR/checkpoint.bin` at step boundaries; `railbridge run --resume DIR`
//! goes on from it, in any placement, and gives the `timeseries.csv` of the
//! uninterrupted run byte for byte.
//!
//! A checkpoint of step n holds everything the steps after n read:
//!
//! - every node's committed state at t_n, as the node's own bytes
//!   ([`railbridge_schemas::checkpoint::Snapshot`], the protocol's
//!   `Checkpoint` / `Restore` exchange, WIRE.md §6);
//! - the coupling engine's state ([`CouplerCheckpoint`]): the converged
//!   coupling data, the predictor's memory x_{n−1} and the accelerator's
//!   history (IQN-ILS: the secant columns of the reused steps);
//! - the results so far: the length of `timeseries.csv` up to row n (rows
//!   written after the checkpoint are cut off on resume) and the counters of
//!   `summary.json`;
//! - what the run was: the case file's text and every node's parameters, so
//!   that a resume with a changed case (or a changed file it names) is refused.
//!
//! Checkpoints are taken at step 0 (right after the initialization, so that
//! a node that keeps none is named before the first step), then every
//! k = ⌈T/Δt⌉ steps, and when SIGINT or SIGTERM stops the run. Each
//! replaces the last one atomically (written to `checkpoint.bin.tmp`,
//! synced, renamed): killed at any instant, the directory holds a whole
//! checkpoint. A completed run removes it.

use super::observers::StepRow;
use crate::coupling::CouplerCheckpoint;
use crate::input::InputError;
use railbridge_schemas::checkpoint::{Snapshot, from_bytes, to_bytes};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The checkpoint's file name in the output directory.
pub const FILE: &str = "checkpoint.bin";

/// The first bytes of a checkpoint file.
const MAGIC: &[u8] = b"railbridge checkpoint\n";

/// The layout version of the file (after [`MAGIC`]); bump on any change of
/// [`RunCheckpoint`].
const FORMAT: u32 = 2;

/// Longest interval accepted by `--checkpoint-every-s`, s.
pub const MAX_EVERY_S: f64 = 1e6;

/// What a run needs to go on from a step (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunCheckpoint {
    /// The program that wrote it.
    pub software: String,
    /// The case file (absolute).
    pub case_path: PathBuf,
    /// Its text.
    pub case_text: String,
    /// Every node's id, kind and parameters (what its files said, too).
    pub nodes: Vec<NodeRecord>,
    /// `--checkpoint-every-s` of the run, s.
    pub every_s: f64,
    /// The step of the checkpoint (0: the initial state).
    pub step: u64,
    /// The coupling engine's state.
    pub coupler: CouplerCheckpoint,
    /// Every node's snapshot, in the order of `nodes`.
    pub snapshots: Vec<Snapshot>,
    /// Bytes of `timeseries.csv` up to and including the row of `step`.
    pub timeseries_bytes: u64,
    /// The counters of `summary.json` at `step`.
    pub counters: Counters,
    /// Steps a run was resumed from before, oldest first.
    pub resumed_at_steps: Vec<u64>,
    /// Steps of the whole run.
    pub steps_planned: u64,
    /// The run's `--set` overrides, `KEY=VALUE` (a resume applies them again).
    pub set: Vec<String>,
}

/// A node of the checkpointed run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NodeRecord {
    /// Its id.
    pub id: String,
    /// Its kind.
    pub kind: String,
    /// Its parameters, as sent with `Configure`.
    pub parameters_toml: String,
}

/// The counters of `summary.json`, which a resumed run carries on.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Counters {
    /// Steps committed.
    pub steps_completed: u64,
    /// Time reached, s.
    pub time_reached_s: f64,
    /// Mean coupling iterations per step.
    pub iterations_mean: f64,
    /// Most coupling iterations of a step.
    pub iterations_max: u32,
    /// Coupling iterations, initialization included.
    pub iterations_total: u64,
    /// Steps committed unconverged.
    pub steps_not_converged: u64,
    /// Round trips to the nodes.
    pub round_trips: u64,
}

impl Counters {
    /// Adds a committed step (step 0, the initial state, adds only its
    /// iterations and round trips).
    ///
    /// A time window of k steps iterates its steps together: its iterations
    /// count once (on its last row), and each of its steps adds 1/k of them
    /// to the mean per step; the maximum is that of a window.
    pub fn add(&mut self, row: &StepRow) {
        if row.window_end {
            self.iterations_total += u64::from(row.iterations);
        }
        self.round_trips += u64::from(row.round_trips);
        if row.step > 0 {
            if !row.converged {
                self.steps_not_converged += 1;
            }
            self.steps_completed = row.step;
            self.iterations_max = self.iterations_max.max(row.iterations);
            let n = self.steps_completed as f64;
            let per_step = f64::from(row.iterations) / f64::from(row.window_steps.max(1));
            self.iterations_mean += (per_step - self.iterations_mean) / n;
        }
        self.time_reached_s = row.time_s;
    }
}

/// Checks `--checkpoint-every-s` (clap's value parser): a finite number of
/// seconds of simulated time in (0, [`MAX_EVERY_S`]].
pub fn every_seconds(text: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("expected a number of seconds, got `{text}`"))?;
    if v.is_finite() && v > 0.0 && v <= MAX_EVERY_S {
        Ok(v)
    } else {
        Err(format!(
            "expected seconds of simulated time in (0, {MAX_EVERY_S:e}], got {text}"
        ))
    }
}

/// The steps between checkpoints for an interval of `every_s` and a time step
/// of `time_step_s`: k = ⌈T/Δt⌉ (at least 1; a T within 10⁻⁹ of a whole
/// number of steps is that number).
pub fn every_steps(every_s: f64, time_step_s: f64) -> u64 {
    let k = every_s / time_step_s;
    let rounded = k.round();
    let k = if (k - rounded).abs() <= 1e-9 * rounded.max(1.0) {
        rounded
    } else {
        k.ceil()
    };
    (k as u64).max(1)
}

impl RunCheckpoint {
    /// The run's overrides, parsed back.
    pub fn overrides(&self) -> Result<Vec<crate::run::case::Override>, String> {
        self.set
            .iter()
            .map(|s| s.parse().map_err(|e| format!("override `{s}`: {e}")))
            .collect()
    }

    /// Writes `dir/checkpoint.bin` atomically (module docs).
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        let path = dir.join(FILE);
        let tmp = dir.join(format!("{FILE}.tmp"));
        let body = to_bytes(&(FORMAT, self))
            .map_err(|e| anyhow::anyhow!("cannot encode the checkpoint: {e}"))?;
        let write = || -> std::io::Result<()> {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(MAGIC)?;
            f.write_all(&body)?;
            f.sync_all()?;
            std::fs::rename(&tmp, &path)
        };
        write().map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))
    }

    /// Reads the checkpoint of `dir`; a missing, foreign or damaged file is
    /// an input error naming it.
    pub fn read(dir: &Path) -> Result<Self, InputError> {
        let path = dir.join(FILE);
        let bytes = std::fs::read(&path).map_err(|e| {
            let why = if e.kind() == std::io::ErrorKind::NotFound {
                "no checkpoint: the run was not started with --checkpoint-every-s, or it \
                 completed (a completed run removes its checkpoint)"
                    .to_string()
            } else {
                format!("cannot read the checkpoint: {e}")
            };
            InputError::new(&path, why)
        })?;
        let Some(body) = bytes.strip_prefix(MAGIC) else {
            return Err(InputError::new(&path, "not a railbridge checkpoint"));
        };
        let format = body.first().copied().map(u32::from);
        if format != Some(FORMAT) {
            return Err(InputError::new(
                &path,
                format!(
                    "a checkpoint of layout {}, this railbridge reads layout {FORMAT}",
                    format.map_or("?".into(), |f| f.to_string())
                ),
            ));
        }
        let (_, cp): (u32, Self) = from_bytes(body)
            .map_err(|e| InputError::new(&path, format!("a damaged checkpoint: {e}")))?;
        Ok(cp)
    }

    /// Removes the checkpoint of `dir` (a completed run), if there is one.
    pub fn remove(dir: &Path) -> anyhow::Result<()> {
        match std::fs::remove_file(dir.join(FILE)) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(anyhow::anyhow!(
                "cannot remove {}: {e}",
                dir.join(FILE).display()
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> RunCheckpoint {
        RunCheckpoint {
            software: "railbridge test".into(),
            case_path: "/c.toml".into(),
            case_text: "[run]\n".into(),
            nodes: vec![NodeRecord {
                id: "a".into(),
                kind: "k".into(),
                parameters_toml: "x = 1\n".into(),
            }],
            every_s: 0.5,
            step: 7,
            coupler: CouplerCheckpoint {
                values: vec![0.1, -0.0],
                predictor: Some(vec![1.0]),
                accelerator: vec![1, 2],
                unconverged: 1,
            },
            snapshots: vec![Snapshot {
                kind: "k".into(),
                state: vec![9; 5],
            }],
            timeseries_bytes: 123,
            counters: Counters {
                iterations_total: 40,
                ..Counters::default()
            },
            resumed_at_steps: vec![3],
            steps_planned: 10,
            set: vec!["vehicle.speed_kmh=250.0".into()],
        }
    }

    #[test]
    fn a_checkpoint_reads_back_as_written() {
        let dir = tempfile::tempdir().unwrap();
        let cp = sample();
        cp.write(dir.path()).unwrap();
        assert!(!dir.path().join("checkpoint.bin.tmp").exists());
        assert_eq!(RunCheckpoint::read(dir.path()).unwrap(), cp);
        RunCheckpoint::remove(dir.path()).unwrap();
        RunCheckpoint::remove(dir.path()).unwrap();
    }

    /// A missing, foreign, truncated or newer file is refused, naming the file.
    #[test]
    fn a_bad_checkpoint_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let e = RunCheckpoint::read(dir.path()).unwrap_err().to_string();
        assert!(
            e.contains("checkpoint.bin") && e.contains("--checkpoint-every-s"),
            "{e}"
        );
        let path = dir.path().join(FILE);
        std::fs::write(&path, b"hello").unwrap();
        let e = RunCheckpoint::read(dir.path()).unwrap_err().to_string();
        assert!(e.contains("not a railbridge checkpoint"), "{e}");
        sample().write(dir.path()).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        let e = RunCheckpoint::read(dir.path()).unwrap_err().to_string();
        assert!(e.contains("damaged"), "{e}");
        let mut newer = bytes.clone();
        newer[MAGIC.len()] = FORMAT as u8 + 1;
        std::fs::write(&path, &newer).unwrap();
        let e = RunCheckpoint::read(dir.path()).unwrap_err().to_string();
        assert!(e.contains(&format!("layout {}", FORMAT + 1)), "{e}");
    }

    /// k = ⌈T/Δt⌉, with T a whole number of steps read as such despite
    /// rounding (0.3 / 0.001 = 299.99999999999994).
    #[test]
    fn the_checkpoint_interval_in_steps() {
        assert_eq!(every_steps(0.3, 0.001), 300);
        assert_eq!(every_steps(0.0105, 0.001), 11);
        assert_eq!(every_steps(1e-6, 0.001), 1);
        assert_eq!(every_seconds("0.05"), Ok(0.05));
        for bad in ["0", "-1", "nan", "inf", "1e7", "x"] {
            assert!(every_seconds(bad).is_err(), "{bad}");
        }
    }
}
