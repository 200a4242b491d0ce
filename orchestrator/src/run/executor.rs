//! The executor: runs the coupling engine over the steps of a run and tells
//! its observers (`super::observers`) of every committed step — argmin's
//! executor with pluggable observers.

use super::observers::{Observer, Outcome, RunInfo, StepRow};
use crate::coupling::{Bus, Coupler};
use std::time::Instant;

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
pub fn execute(
    coupler: &mut Coupler,
    bus: &mut dyn Bus,
    time_step_s: f64,
    info: &RunInfo,
    observers: &mut [&mut dyn Observer],
) -> anyhow::Result<LoopStats> {
    for o in observers.iter_mut() {
        o.on_start(info)?;
    }
    let start = Instant::now();
    let steps = info.steps_planned;
    let mut iterations = 0u64;
    let mut outcome = Ok(());
    let mut interrupted = None;
    for step in 0..=steps {
        if step > 0
            && let Some(signal) = super::interrupt::requested()
        {
            interrupted = Some((signal, step - 1));
            break;
        }
        let t_n = step.saturating_sub(1) as f64 * time_step_s;
        let report = if step == 0 {
            coupler.initialize(bus, 0.0)
        } else {
            coupler.advance(bus, step, t_n)
        };
        match report {
            Ok(r) => {
                iterations += u64::from(r.iterations);
                let row = StepRow {
                    step,
                    time_s: step as f64 * time_step_s,
                    monitors: r.monitors,
                    iterations: r.iterations,
                    residual: r.residual,
                    converged: r.converged,
                    round_trips: r.round_trips,
                };
                for o in observers.iter_mut() {
                    o.on_step(&row)?;
                }
            }
            Err(e) => {
                outcome = Err(anyhow::Error::new(e)
                    .context(format!("run {}: step {step} (t = {t_n} s)", info.run_id)));
                break;
            }
        }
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
        }
        .into());
    }
    Ok(LoopStats {
        steps,
        iterations,
        wall_s: start.elapsed().as_secs_f64(),
    })
}
