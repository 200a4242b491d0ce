//! The first iterate x⁰_{n+1} of a step's coupling data (step 0 of the
//! coupling loop): the converged data of the last step (`constant`, the
//! default), or its linear extrapolation x⁰_{n+1} = 2 x_n − x_{n−1}
//! (`linear`; constant for the first step), which removes the step-to-step
//! drift of data that moves steadily — the contact points of a running
//! vehicle move V Δt per step. Either way the converged data is the fixed
//! point; only the iterations needed to reach it change.

use super::settings::Predictor;

/// The predictor's memory of the converged data.
#[derive(Debug, Clone)]
pub struct PredictorState {
    kind: Predictor,
    before_last: Option<Vec<f64>>,
}

impl PredictorState {
    /// A predictor of kind `kind` with no history.
    pub fn new(kind: Predictor) -> Self {
        Self {
            kind,
            before_last: None,
        }
    }

    /// x_{n−1}, the memory a checkpoint keeps (none for `constant`, or
    /// before the second step).
    pub fn history(&self) -> Option<&[f64]> {
        self.before_last.as_deref()
    }

    /// Puts back the memory of [`PredictorState::history`].
    pub fn set_history(&mut self, before_last: Option<Vec<f64>>) {
        self.before_last = before_last;
    }

    /// Turns `x` (the converged coupling data of the last step) into the
    /// first iterate of the next step, and remembers x_n.
    pub fn predict(&mut self, x: &mut [f64]) {
        if self.kind == Predictor::Constant {
            return;
        }
        match self.before_last.as_mut() {
            Some(before) => {
                for (xi, b) in x.iter_mut().zip(before.iter_mut()) {
                    let last = *xi;
                    *xi = 2.0 * last - *b;
                    *b = last;
                }
            }
            None => self.before_last = Some(x.to_vec()),
        }
    }

    /// The first iterate of a time window of `steps` steps: `window` holds
    /// the steps one after the other, `stride` values each, and the first
    /// `n` values of every step (its coupling data) all hold x_n; step j
    /// (from 1) becomes x_n + j (x_n − x_{n−1}) (`linear`), which for one step
    /// is [`PredictorState::predict`]. Remembers x_n.
    pub fn predict_window(&mut self, window: &mut [f64], stride: usize, n: usize, steps: usize) {
        if self.kind == Predictor::Constant {
            return;
        }
        // x_{n−1}, for the later steps of the window (a copy only for them:
        // `predict` overwrites it with x_n).
        let before = match &self.before_last {
            Some(b) if steps > 1 => Some(b.clone()),
            _ => None,
        };
        self.predict(&mut window[..n]);
        let Some(before) = before else {
            return;
        };
        for j in 1..steps {
            let factor = (j + 1) as f64;
            for i in 0..n {
                let last = window[j * stride + i];
                window[j * stride + i] = last + factor * (last - before[i]);
            }
        }
    }

    /// After a window of several steps: x_{n−1} is the converged data of
    /// its second-to-last step (`linear` only).
    pub fn set_before_last(&mut self, x: &[f64]) {
        if self.kind == Predictor::Linear {
            self.before_last = Some(x.to_vec());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: the definition, on data moving linearly (x_n = 1 + 2n).
    #[test]
    fn linear_extrapolation_of_linear_data_is_exact() {
        let mut p = PredictorState::new(Predictor::Linear);
        let mut x = vec![1.0];
        p.predict(&mut x);
        assert_eq!(x, [1.0], "the first step has no history");
        let mut x = vec![3.0];
        p.predict(&mut x);
        assert_eq!(x, [5.0]);
        let mut c = PredictorState::new(Predictor::Constant);
        c.predict(&mut x);
        assert_eq!(x, [5.0]);
    }

    /// Reference: the definition, over a window of three steps (stride 2,
    /// one coupling value per step): x_n = 3, x_{n−1} = 1 → 5, 7, 9; the
    /// value after the coupling data is left alone.
    #[test]
    fn a_window_is_extrapolated_step_by_step() {
        let mut p = PredictorState::new(Predictor::Linear);
        p.set_before_last(&[1.0]);
        let mut w = vec![3.0, -1.0, 3.0, -1.0, 3.0, -1.0];
        p.predict_window(&mut w, 2, 1, 3);
        assert_eq!(w, [5.0, -1.0, 7.0, -1.0, 9.0, -1.0]);
        assert_eq!(p.history(), Some(&[3.0][..]));
    }
}
