//! IQN-IMVJ: the interface quasi-Newton method with an inverse Jacobian of
//! multiple vectors (Lindner, Mehl, Scheufele & Uekermann 2015; preCICE's
//! `IQN-IMVJ`), for the fixed point x = H(x) of the coupling data.
//!
//! Where IQN-ILS ([`super::iqn_ils`]) rebuilds its secant model from the
//! columns of the last few steps, IQN-IMVJ keeps the model itself: a dense
//! approximation J of the inverse Jacobian, mapping a residual r = x̃ − x to
//! the change of the output x̃ that cancels it, carried from step to step.
//! With this step's secant columns V (ΔR = r_k − r_{k−1}) and W
//! (ΔX̃ = x̃_k − x̃_{k−1}), the model of the step is the least change of the
//! previous one J₀ that maps the observed ΔR onto the observed ΔX̃:
//!
//! ```text
//! J = J₀ + (W − J₀ V) (VᵀSᵀS V)⁻¹ VᵀSᵀ S,      x_{k+1} = x̃_k − J r_k,
//! ```
//!
//! with S the step's scaling (one factor per value, [`super::accelerator`])
//! and the least-squares solve by the filtered QR of S V ([`super::qr`]). At
//! the end of a converged step J becomes J₀ of the next. So the first iterate
//! after the predictor's is already a quasi-Newton update with the Jacobian
//! of the last step: on a smooth problem a step converges in two iterations,
//! where IQN-ILS's first update is a least-squares fit over a few old columns.
//! Before any step has been seen, J₀ = (1 − ω) I: the first iteration is the
//! constant under-relaxation x_{k+1} = x_k + ω r_k.
//!
//! Cost: J is n × n for n coupling values (120 for the four wheelsets of a
//! car: 115 kB); an iteration costs one product J₀ r and one J₀ ΔR, a step's
//! end n² × (its columns). Checkpoints carry J.

use super::accelerator::Accelerator;
use super::qr::FilteredQr;

/// One secant column of this step: ΔR, ΔX̃ and J₀ ΔR.
type Column = [Vec<f64>; 3];

/// The IQN-IMVJ state of a coupling (see the module docs).
#[derive(Debug, Clone)]
pub struct IqnImvj {
    initial_relaxation: f64,
    filter: f64,
    /// J₀, n × n row-major; empty until the first fold ((1 − ω) I).
    jacobian: Vec<f64>,
    /// This step's columns, oldest first.
    columns: Vec<Column>,
    /// (r_{k−1}, x̃_{k−1}) of this step.
    previous: Option<(Vec<f64>, Vec<f64>)>,
    /// Per-value scale factors of this step.
    scale: Vec<f64>,
}

impl IqnImvj {
    /// A fresh state: ω of the first iterations (before any Jacobian) and
    /// the QR filter threshold.
    pub fn new(initial_relaxation: f64, filter: f64) -> Self {
        Self {
            initial_relaxation,
            filter,
            jacobian: Vec::new(),
            columns: Vec::new(),
            previous: None,
            scale: Vec::new(),
        }
    }

    /// J₀ v.
    fn apply(&self, v: &[f64]) -> Vec<f64> {
        apply(&self.jacobian, self.initial_relaxation, v)
    }

    /// This step's columns, newest first.
    fn model(&self) -> Vec<&Column> {
        self.columns
            .iter()
            .rev()
            .filter(|c| c[0].len() == self.scale.len())
            .collect()
    }

    /// The current inverse Jacobian J₀, n × n row-major (for tests and inspection).
    pub fn jacobian(&self) -> &[f64] {
        &self.jacobian
    }

    /// J₀ ← J₀ + (W − J₀ V) R⁻¹ Qᵀ S over `columns` (whose J₀ ΔR are current).
    fn fold(&mut self, columns: &[Column]) {
        let n = self.scale.len();
        if self.jacobian.len() != n * n {
            let c = 1.0 - self.initial_relaxation;
            self.jacobian = vec![0.0; n * n];
            for i in 0..n {
                self.jacobian[i * n + i] = c;
            }
        }
        let usable: Vec<&Column> = columns.iter().rev().filter(|c| c[0].len() == n).collect();
        let qr = FilteredQr::new(
            usable.iter().map(|c| c[0].as_slice()),
            &self.scale,
            self.filter,
        );
        for (row, &i) in qr.pseudo_inverse_rows().iter().zip(qr.kept()) {
            let [_, w, jv] = usable[i];
            let scaled: Vec<f64> = row.iter().zip(&self.scale).map(|(a, k)| a * k).collect();
            for (a, (wa, jva)) in w.iter().zip(jv).enumerate() {
                let d = wa - jva;
                if d != 0.0 {
                    for (jab, sb) in self.jacobian[a * n..(a + 1) * n].iter_mut().zip(&scaled) {
                        *jab += d * sb;
                    }
                }
            }
        }
    }
}

/// J v, with J = (1 − ω) I while `jacobian` is empty.
fn apply(jacobian: &[f64], omega: f64, v: &[f64]) -> Vec<f64> {
    let n = v.len();
    if jacobian.len() != n * n {
        return v.iter().map(|x| (1.0 - omega) * x).collect();
    }
    jacobian
        .chunks_exact(n)
        .map(|row| super::vector::dot(row, v))
        .collect()
}

impl Accelerator for IqnImvj {
    fn start_step(&mut self, scale: &[f64]) {
        self.previous = None;
        self.columns.clear();
        self.scale.clear();
        self.scale.extend_from_slice(scale);
    }

    fn next(&mut self, x: &mut [f64], x_tilde: &[f64], r: &[f64]) {
        if let Some((r_prev, xt_prev)) = self.previous.take() {
            let dr: Vec<f64> = r.iter().zip(&r_prev).map(|(a, b)| a - b).collect();
            let dx: Vec<f64> = x_tilde.iter().zip(&xt_prev).map(|(a, b)| a - b).collect();
            if dr.iter().any(|v| *v != 0.0) {
                let jdr = self.apply(&dr);
                self.columns.push([dr, dx, jdr]);
            }
        }
        self.previous = Some((r.to_vec(), x_tilde.to_vec()));
        // x_{k+1} = x̃ − J₀ r − (W − J₀ V) z, z = R⁻¹ Qᵀ S r.
        let jr = self.apply(r);
        for ((xi, xt), j) in x.iter_mut().zip(x_tilde).zip(&jr) {
            *xi = xt - j;
        }
        let model = self.model();
        let qr = FilteredQr::new(
            model.iter().map(|c| c[0].as_slice()),
            &self.scale,
            self.filter,
        );
        if qr.is_empty() {
            return;
        }
        let rs: Vec<f64> = r.iter().zip(&self.scale).map(|(a, k)| a * k).collect();
        for (z, &i) in qr.solve_scaled(&rs).into_iter().zip(qr.kept()) {
            let [_, w, jv] = model[i];
            for ((xi, wi), jvi) in x.iter_mut().zip(w).zip(jv) {
                *xi -= z * (wi - jvi);
            }
        }
    }

    /// Folds this step's columns into J: J₀ ← J₀ + (W − J₀ V) R⁻¹ Qᵀ S.
    fn end_step(&mut self) {
        self.previous = None;
        let columns = std::mem::take(&mut self.columns);
        if !columns.is_empty() {
            self.fold(&columns);
        }
    }

    /// J₀ (empty before the first step).
    fn save(&self) -> Option<Vec<u8>> {
        railbridge_schemas::checkpoint::to_bytes(&self.jacobian).ok()
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        let jacobian: Vec<f64> =
            railbridge_schemas::checkpoint::from_bytes(bytes).map_err(|e| e.0)?;
        let n = (jacobian.len() as f64).sqrt().round() as usize;
        if n * n != jacobian.len() {
            return Err(format!(
                "the checkpoint's IQN-IMVJ Jacobian has {} values, not a square",
                jacobian.len()
            ));
        }
        self.jacobian = jacobian;
        self.columns.clear();
        self.previous = None;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupling::vector::norm;

    /// Runs one step of the fixed point x = h(x) from `start`; the iterations used.
    fn run(acc: &mut dyn Accelerator, h: &dyn Fn(&[f64]) -> Vec<f64>, start: Vec<f64>) -> usize {
        acc.start_step(&vec![1.0; start.len()]);
        let mut x = start;
        for k in 1..=30 {
            let xt = h(&x);
            let r: Vec<f64> = xt.iter().zip(&x).map(|(p, q)| p - q).collect();
            if norm(&r) < 1e-10 {
                acc.end_step();
                return k;
            }
            acc.next(&mut x, &xt, &r);
        }
        panic!("no convergence in 30 iterations");
    }

    /// H(x) = A x + b, spectral radius > 1 (the plain iteration diverges).
    /// Reference: a secant method on a linear map in n unknowns reaches the
    /// fixed point after at most n + 1 iterations (Lindner et al. 2015, as
    /// for IQN-ILS); here to 1e-10.
    fn linear(x: &[f64]) -> Vec<f64> {
        let a = [[0.3, -1.2, 0.0], [0.4, -1.1, 0.2], [0.0, 0.5, 0.6]];
        let b = [1.0, -2.0, 0.5];
        (0..3)
            .map(|i| (0..3).map(|j| a[i][j] * x[j]).sum::<f64>() + b[i])
            .collect()
    }

    #[test]
    fn solves_a_linear_fixed_point_in_n_plus_one_iterations() {
        let mut acc = IqnImvj::new(0.5, 1e-12);
        let k = run(&mut acc, &linear, vec![0.0; 3]);
        assert!(k <= 5, "{k} iterations for n = 3");
    }

    /// Reference: once the columns of earlier steps span the space, the kept
    /// J is the exact inverse Jacobian of the residual map, (I − A)⁻¹ − I
    /// mapped onto x̃ — its first update lands on the fixed point, so a new
    /// step from anywhere converges in two iterations (one update).
    #[test]
    fn the_kept_jacobian_makes_later_steps_converge_at_once() {
        let mut acc = IqnImvj::new(0.5, 1e-12);
        run(&mut acc, &linear, vec![0.0; 3]);
        run(&mut acc, &linear, vec![3.0, 1.0, -2.0]);
        for start in [vec![5.0, -3.0, 1.0], vec![-7.0, 2.0, 0.5]] {
            assert_eq!(run(&mut acc, &linear, start), 2);
        }
    }

    /// Reference: before any Jacobian, the first update is the constant
    /// under-relaxation x + ω r.
    #[test]
    fn the_first_update_is_the_relaxation() {
        let mut acc = IqnImvj::new(0.25, 1e-2);
        acc.start_step(&[1.0; 2]);
        let mut x = vec![1.0, 2.0];
        acc.next(&mut x, &[3.0, -2.0], &[2.0, -4.0]);
        assert_eq!(x, vec![1.5, 1.0]);
    }

    /// Reference: a checkpoint restores J bit for bit, and the next step then
    /// goes exactly as without the checkpoint.
    #[test]
    fn a_restored_jacobian_gives_the_same_next_step() {
        let mut a = IqnImvj::new(0.5, 1e-12);
        run(&mut a, &linear, vec![0.0; 3]);
        let bytes = a.save().expect("saves");
        let mut b = IqnImvj::new(0.5, 1e-12);
        b.restore(&bytes).expect("restores");
        assert_eq!(a.jacobian(), b.jacobian());
        let start = vec![2.0, 2.0, 2.0];
        let next = |acc: &mut IqnImvj| {
            acc.start_step(&[1.0; 3]);
            let mut x = start.clone();
            let xt = linear(&x);
            let r: Vec<f64> = xt.iter().zip(&x).map(|(p, q)| p - q).collect();
            acc.next(&mut x, &xt, &r);
            x
        };
        assert_eq!(next(&mut a), next(&mut b));
        assert!(IqnImvj::new(0.5, 1e-2).restore(&[3, 0, 0, 0]).is_err());
    }
}
