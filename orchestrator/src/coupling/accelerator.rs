//! The [`Accelerator`] seam: how the next iterate of a step's coupling data is
//! formed from the current one and its residual (step 4 of the coupling
//! loop, [`super`]).
//!
//! An accelerator sees the coupling data as one flat vector (the ports in
//! the order of [`super::layout::PortLayout`]). Per step it is told
//! [`Accelerator::start_step`] once the first output x̃ of the step is
//! known, with one scale factor per value (1/‖x̃_p‖ of each port p, preCICE's
//! scaling of mixed data, so that forces in N and positions in m weigh
//! alike), then [`Accelerator::next`] at every iteration that did not
//! converge, and [`Accelerator::end_step`] when the step converged.
//!
//! Implementations: [`super::relaxation::ConstantRelaxation`] (none and
//! constant), [`super::aitken::Aitken`], [`super::iqn_ils::IqnIls`],
//! [`super::iqn_imvj::IqnImvj`], [`super::jacobian::JacobianNewton`]
//! (which also reads the other ports: [`Accelerator::bind`],
//! [`Accelerator::observe`]); each is named by one arm of
//! [`super::settings::Acceleration`].

use super::NodeInfo;
use super::layout::PortLayout;

/// Forms the next iterate of the coupling data (module docs).
pub trait Accelerator: Send {
    /// Learns where things are, once, before the first step: the layout of
    /// every port's values and the nodes (the default needs nothing). An
    /// error says why this accelerator cannot serve these nodes.
    fn bind(&mut self, layout: &PortLayout, nodes: &[NodeInfo]) -> Result<(), String> {
        let _ = (layout, nodes);
        Ok(())
    }

    /// This iteration's values of every port (the layout's whole vector:
    /// the outputs x̃ for the coupling data, the fresh values of the others),
    /// given before each [`Accelerator::next`] of a step by step run (the
    /// default ignores them).
    fn observe(&mut self, values: &[f64]) {
        let _ = values;
    }

    /// A step (or the initialization) begins: `scale` holds one factor per
    /// value of the coupling data.
    fn start_step(&mut self, scale: &[f64]);

    /// Replaces the iterate `x` by the next one, from the output
    /// `x_tilde` = H(x) and the residual `r` = x̃ − x of this iteration.
    fn next(&mut self, x: &mut [f64], x_tilde: &[f64], r: &[f64]);

    /// The step converged (and is committed).
    fn end_step(&mut self);

    /// What the accelerator carries from one step to the next, as bytes,
    /// for a checkpoint (taken between steps, after [`Accelerator::end_step`]);
    /// `None` if it cannot be saved (the default): a run that asks for
    /// checkpoints is then refused.
    fn save(&self) -> Option<Vec<u8>> {
        None
    }

    /// Takes back what [`Accelerator::save`] gave, so that the next steps go
    /// exactly as they would have.
    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        let _ = bytes;
        Err("this accelerator keeps no checkpoints".into())
    }
}

/// [`Accelerator::restore`] of an accelerator that carries nothing from one
/// step to the next (its [`Accelerator::save`] is empty).
pub(crate) fn restore_nothing(bytes: &[u8]) -> Result<(), String> {
    if bytes.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "the checkpoint holds {} bytes of another accelerator's history",
            bytes.len()
        ))
    }
}
