//! IQN-ILS: the interface quasi-Newton method with an inverse Jacobian from a
//! least-squares model (Degroote, Bathe & Vierendeels 2009; preCICE's
//! `IQN-ILS` acceleration), for the fixed point x = H(x) of the coupling data.
//!
//! With the iterate x_k, the coupled subsystems' output x̃_k = H(x_k) and the
//! residual r_k = x̃_k − x_k, every iteration k ≥ 1 adds the columns
//! ΔR = r_k − r_{k−1} and ΔX̃ = x̃_k − x̃_{k−1} to the matrices V and W. The
//! next iterate is
//!
//! ```text
//! α = argmin ‖V α + r_k‖₂,      x_{k+1} = x̃_k + W α,
//! ```
//!
//! the solution of the secant model whose inverse Jacobian of the residual maps
//! the observed ΔR onto the observed ΔX̃. Without columns (the first
//! iteration, nothing reused) it falls back to constant under-relaxation
//! x_{k+1} = x_k + ω r_k. For a linear H in n unknowns it converges in at most
//! n + 1 iterations.
//!
//! - **Scaling.** The least-squares problem is solved on data scaled port by
//!   port by 1/‖x̃_p‖ of the first iteration of the step (preCICE's scaling of
//!   mixed data), so forces in N and positions in m weigh alike.
//! - **Reuse.** The columns of the last `reuse_steps` converged steps are kept
//!   behind this step's (preCICE's `time-windows-reused`): a nonlinear but
//!   smooth problem then often converges in 2–3 iterations from the start of
//!   a step.
//! - **Filter.** Columns are orthogonalized newest first (modified
//!   Gram–Schmidt); a column whose component orthogonal to the newer ones is
//!   below `filter` × its own norm is dropped with its W column (preCICE's
//!   QR2 filter), which keeps the least-squares problem well conditioned.

use super::accelerator::Accelerator;
use super::secant::{Column, SecantColumns};
use std::collections::VecDeque;

/// The IQN-ILS state of a coupling (see the module docs).
#[derive(Debug, Clone)]
pub struct IqnIls {
    initial_relaxation: f64,
    reuse_steps: usize,
    filter: f64,
    /// The (ΔR, ΔX̃) columns of this step and the reused ones.
    columns: SecantColumns,
    /// (r_{k−1}, x̃_{k−1}) of this step.
    previous: Option<(Vec<f64>, Vec<f64>)>,
}

impl IqnIls {
    /// A fresh state: ω of the fallback relaxation, number of past steps whose
    /// columns are reused, and the QR filter threshold.
    pub fn new(initial_relaxation: f64, reuse_steps: usize, filter: f64) -> Self {
        Self {
            initial_relaxation,
            reuse_steps,
            filter,
            columns: SecantColumns::new(reuse_steps),
            previous: None,
        }
    }

    /// The next iterate from the iterate `x`, the output `x_tilde` and the
    /// residual `r` = `x_tilde` − `x` of this iteration.
    fn iterate(&mut self, x: &[f64], x_tilde: &[f64], r: &[f64]) -> Vec<f64> {
        if let Some((r_prev, xt_prev)) = self.previous.take() {
            let dr: Vec<f64> = r.iter().zip(&r_prev).map(|(a, b)| a - b).collect();
            let dx: Vec<f64> = x_tilde.iter().zip(&xt_prev).map(|(a, b)| a - b).collect();
            self.columns.push((dr, dx));
        }
        self.previous = Some((r.to_vec(), x_tilde.to_vec()));
        // The model's columns, newest first: this step's, then the past steps'.
        let factor = self.columns.factor(self.filter);
        if factor.is_empty() {
            return x
                .iter()
                .zip(r)
                .map(|(xi, ri)| xi + self.initial_relaxation * ri)
                .collect();
        }
        // α = −R⁻¹ Qᵀ S r, x_{k+1} = x̃ + W α.
        let z = self
            .columns
            .gram()
            .solve_scaled(&factor, &self.columns.scaled(r));
        let mut next = x_tilde.to_vec();
        for (z, &c) in z.iter().zip(factor.kept()) {
            for (n, d) in next.iter_mut().zip(&self.columns.column(c).1) {
                *n -= z * d;
            }
        }
        next
    }
}

impl Accelerator for IqnIls {
    /// Starts a step (or the initialization). `scale` holds one factor per
    /// value of the coupling data (1/‖x̃_p‖ of the port's first output).
    fn start_step(&mut self, scale: &[f64]) {
        self.previous = None;
        self.columns.start_step(scale);
    }

    fn next(&mut self, x: &mut [f64], x_tilde: &[f64], r: &[f64]) {
        let next = self.iterate(x, x_tilde, r);
        x.copy_from_slice(&next);
    }

    /// Ends a converged step: its columns join the reused ones.
    fn end_step(&mut self) {
        self.columns.end_step();
        self.previous = None;
    }

    /// The secant columns of the last `reuse_steps` steps (this step's are
    /// folded into them by [`Accelerator::end_step`]).
    fn save(&self) -> Option<Vec<u8>> {
        railbridge_schemas::checkpoint::to_bytes(self.columns.past()).ok()
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        let past: VecDeque<Vec<Column>> =
            railbridge_schemas::checkpoint::from_bytes(bytes).map_err(|e| e.0)?;
        self.columns.restore_past(past).map_err(|steps| {
            format!(
                "the checkpoint holds the columns of {steps} steps, this IQN-ILS reuses {}",
                self.reuse_steps
            )
        })?;
        self.previous = None;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupling::qr::GramCache;
    use crate::coupling::vector::norm;

    /// H(x) = A x + b with a contraction-free A (spectral radius > 1, so the
    /// plain iteration diverges). Reference: IQN-ILS is a secant method; on a
    /// linear map in n unknowns it reaches the fixed point (I − A)⁻¹ b after at
    /// most n + 1 iterations (Degroote et al. 2009), here to 1e-10.
    #[test]
    fn solves_a_linear_fixed_point_in_n_plus_one_iterations() {
        let a = [[0.3, -1.2, 0.0], [0.4, -1.1, 0.2], [0.0, 0.5, 0.6]];
        let b = [1.0, -2.0, 0.5];
        let h = |x: &[f64]| -> Vec<f64> {
            (0..3)
                .map(|i| (0..3).map(|j| a[i][j] * x[j]).sum::<f64>() + b[i])
                .collect()
        };
        let mut iqn = IqnIls::new(0.5, 0, 1e-12);
        iqn.start_step(&[1.0; 3]);
        let mut x = vec![0.0; 3];
        let mut residual = f64::INFINITY;
        let mut iterations = 0;
        for k in 1..=5 {
            let xt = h(&x);
            let r: Vec<f64> = xt.iter().zip(&x).map(|(p, q)| p - q).collect();
            residual = norm(&r);
            iterations = k;
            if residual < 1e-10 {
                break;
            }
            iqn.next(&mut x, &xt, &r);
        }
        assert!(residual < 1e-10, "residual {residual:e}");
        assert!(iterations <= 5, "{iterations} iterations for n = 3");
    }

    /// Reference: with reused columns of a previous step of the same linear
    /// map, the secant model is already exact, so the second step converges in
    /// two iterations (one update).
    #[test]
    fn reused_columns_make_the_next_step_converge_at_once() {
        let h = |x: &[f64]| vec![-0.9 * x[0] + 0.2 * x[1] + 1.0, 0.3 * x[0] - 1.5 * x[1]];
        let mut iqn = IqnIls::new(0.5, 4, 1e-12);
        let run = |iqn: &mut IqnIls, start: Vec<f64>| -> usize {
            iqn.start_step(&[1.0; 2]);
            let mut x = start;
            for k in 1..=20 {
                let xt = h(&x);
                let r: Vec<f64> = xt.iter().zip(&x).map(|(p, q)| p - q).collect();
                if norm(&r) < 1e-10 {
                    iqn.end_step();
                    return k;
                }
                iqn.next(&mut x, &xt, &r);
            }
            panic!("no convergence");
        };
        run(&mut iqn, vec![0.0, 0.0]);
        assert_eq!(run(&mut iqn, vec![5.0, -3.0]), 2);
    }

    /// Reference: a column parallel to a newer one carries no information; the
    /// filter drops it instead of dividing by a vanishing pivot, and the
    /// weight of the kept one is the least-squares solution.
    #[test]
    fn the_filter_drops_dependent_columns() {
        let mut gram = GramCache::default();
        gram.push(vec![1.0, 1.0]);
        gram.push(vec![2.0, 2.0 + 1e-9]);
        let f = gram.factor(&[1, 0], 1e-2);
        assert_eq!(f.kept(), &[1]);
        let z = gram.solve_scaled(&f, &[1.0, 1.0]);
        assert!((z[0] - 0.5).abs() < 1e-6, "z = {}", z[0]);
    }
}
