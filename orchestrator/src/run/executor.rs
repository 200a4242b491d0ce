//! The executor: runs the coupling engine over the steps of a run and tells
//! its observers (`super::observers`) of every committed step — argmin's
//! executor with pluggable observers.

use super::checkpoint::RunCheckpoint;
use super::observers::{Observer, Outcome, RunInfo, StepRow};
use crate::coupling::{Bus, Coupler, CouplingError};
use crate::input::InputError;
use std::path::PathBuf;
use std::time::Instant;

/// The checkpoints of a run ([`super::checkpoint`]).
#[derive(Debug, Clone)]
pub struct Checkpoints {
    /// Where `checkpoint.bin` is written.
    pub dir: PathBuf,
    /// Steps between two checkpoints (k = ⌈T/Δt⌉).
    pub every_steps: u64,
    /// What every checkpoint of the run holds (the case, its nodes, T); the
    /// executor and the observers fill in the rest.
    pub template: RunCheckpoint,
}

impl Checkpoints {
    /// Commits the step just done on every node and writes the checkpoint.
    fn write(
        &self,
        coupler: &mut Coupler,
        bus: &mut dyn Bus,
        step: u64,
        observers: &mut [&mut dyn Observer],
    ) -> anyhow::Result<()> {
        let (state, snapshots) = coupler
            .checkpoint(bus)
            .map_err(|e| named(e, "--checkpoint-every-s"))?;
        let mut checkpoint = RunCheckpoint {
            step,
            coupler: state,
            snapshots,
            ..self.template.clone()
        };
        for o in observers.iter_mut() {
            o.on_checkpoint(&mut checkpoint)?;
        }
        checkpoint.write(&self.dir)?;
        tracing::debug!(step, "checkpoint written");
        Ok(())
    }
}

/// A node that cannot be checkpointed or restored is a problem with what the
/// user asked (`flag`): an input error naming the node (exit 2).
pub(crate) fn named(e: CouplingError, flag: &str) -> anyhow::Error {
    match e {
        CouplingError::Checkpoint {
            node: Some(_),
            what,
            message,
        } => anyhow::Error::new(InputError::new(
            flag,
            format!("{what} cannot be checkpointed or restored: {message}"),
        )),
        e => anyhow::Error::new(e),
    }
}

/// Figures of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopStats {
    /// Steps done.
    pub steps: u64,
    /// Coupling iterations, initialization included.
    pub iterations: u64,
    /// Wall time of the loop, s.
    pub wall_s: f64,
}

/// Initializes, runs `info.steps_planned` steps of `time_step_s`, commits
/// the last one, and tells `observers` of the start, each step and the end
/// (also when a step fails). After SIGINT or SIGTERM
/// ([`super::interrupt`]) it stops at the end of the step in progress,
/// commits it and returns [`super::interrupt::Interrupted`].
///
/// With `checkpoints`, it writes one after the initialization, every
/// `every_steps` steps and when interrupted. With `resume` (a checkpoint
/// whose states the coupler and the nodes were given back), it goes on with
/// the step after the checkpoint's.
pub fn execute(
    coupler: &mut Coupler,
    bus: &mut dyn Bus,
    time_step_s: f64,
    info: &RunInfo,
    observers: &mut [&mut dyn Observer],
    checkpoints: Option<&Checkpoints>,
    resume: Option<&RunCheckpoint>,
) -> anyhow::Result<LoopStats> {
    for o in observers.iter_mut() {
        match resume {
            Some(r) => o.on_resume(info, r)?,
            None => o.on_start(info)?,
        }
    }
    let start = Instant::now();
    let steps = info.steps_planned;
    let first = resume.map_or(0, |r| r.step + 1);
    let mut iterations = 0u64;
    let mut outcome = Ok(());
    let mut interrupted = None;
    let window = coupler.window_steps().max(1) as u64;
    let mut step = first;
    while step <= steps {
        if step > 0
            && let Some(signal) = super::interrupt::requested()
        {
            interrupted = Some((signal, step - 1));
            break;
        }
        // The initialization alone, then windows of `window` steps (the
        // last one shorter), each step starting at t_n = (n − 1) Δt.
        let k = if step == 0 {
            1
        } else {
            window.min(steps - step + 1)
        };
        let starts: Vec<f64> = (step..step + k)
            .map(|s| s.saturating_sub(1) as f64 * time_step_s)
            .collect();
        let reports = if step == 0 {
            coupler.initialize(bus, 0.0).map(|r| vec![r])
        } else {
            coupler.advance_window(bus, step, &starts)
        };
        let last = step + k - 1;
        match reports {
            Ok(reports) => {
                // Every report of a window carries the window's iterations.
                iterations += reports.first().map_or(0, |r| u64::from(r.iterations));
                for (j, r) in reports.into_iter().enumerate() {
                    let row = StepRow {
                        step: step + j as u64,
                        time_s: (step + j as u64) as f64 * time_step_s,
                        monitors: r.monitors,
                        iterations: r.iterations,
                        residual: r.residual,
                        converged: r.converged,
                        round_trips: r.round_trips,
                        window_steps: k as u32,
                        window_end: j as u64 + 1 == k,
                    };
                    for o in observers.iter_mut() {
                        o.on_step(&row)?;
                    }
                }
                // A checkpoint after the initialization and at the end of
                // the window that reaches a multiple of `every_steps`.
                if let Some(c) = checkpoints
                    && (step == 0 || last / c.every_steps > (step - 1) / c.every_steps)
                    && last < steps
                    && let Err(e) = c.write(coupler, bus, last, observers)
                {
                    outcome = Err(e.context(format!(
                        "run {}: the checkpoint of step {last}",
                        info.run_id
                    )));
                    break;
                }
            }
            Err(e) => {
                let what = if k == 1 {
                    format!("step {step} (t = {} s)", starts[0])
                } else {
                    format!("the window of steps {step}–{last} (t = {} s)", starts[0])
                };
                outcome =
                    Err(anyhow::Error::new(e).context(format!("run {}: {what}", info.run_id)));
                break;
            }
        }
        step += k;
    }
    // Interrupted after a step: a checkpoint of it, to resume from.
    if let (Some(c), Some((_, step)), Ok(())) = (checkpoints, interrupted, &outcome)
        && coupler.has_uncommitted_step()
        && let Err(e) = c.write(coupler, bus, step, observers)
    {
        outcome = Err(e.context(format!(
            "run {}: the checkpoint of step {step}",
            info.run_id
        )));
    }
    if outcome.is_ok()
        && let Err(e) = coupler.finish(bus)
    {
        outcome =
            Err(anyhow::Error::new(e)
                .context(format!("run {}: committing the last step", info.run_id)));
    }
    let end = match (&outcome, interrupted) {
        (Ok(()), None) => Outcome::Completed,
        (Ok(()), Some((signal, step))) => Outcome::Interrupted {
            signal: super::interrupt::name(signal),
            step,
        },
        (Err(e), _) => Outcome::Failed(format!("{e:#}")),
    };
    for o in observers.iter_mut() {
        o.on_finish(&end)?;
    }
    outcome?;
    if let Some((signal, step)) = interrupted {
        return Err(super::interrupt::Interrupted {
            signal,
            run_id: info.run_id.clone(),
            step,
            time_s: step as f64 * time_step_s,
            out: String::new(),
            resumable: false,
        }
        .into());
    }
    Ok(LoopStats {
        steps,
        iterations,
        wall_s: start.elapsed().as_secs_f64(),
    })
}
