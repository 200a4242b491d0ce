//! The secant columns a quasi-Newton accelerator keeps: this step's and
//! those of the last `reuse_steps` converged steps, with the Gram matrix of
//! their scaled first halves ([`super::qr::GramCache`]) for the filtered
//! least-squares problems. [`super::iqn_ils`] keeps (ΔR, ΔX̃) pairs,
//! [`super::jacobian`] (ΔX, ΔY) pairs; the first half of a pair is the one
//! the least squares are solved in.
//!
//! Cache indices: the past steps' columns first (most recent step first,
//! each step's newest first, as of [`SecantColumns::start_step`]), then this
//! step's in the order they came.

use super::qr::{GramCache, GramFactor};
use std::collections::VecDeque;

/// One secant pair, unscaled: the half the least squares are solved in, and
/// the other.
pub type Column = (Vec<f64>, Vec<f64>);

/// The kept secant columns (module docs).
#[derive(Debug, Clone)]
pub struct SecantColumns {
    reuse_steps: usize,
    /// This step's columns, newest last.
    current: Vec<Column>,
    /// Past steps' columns, most recent step first.
    past: VecDeque<Vec<Column>>,
    /// (step, column) in `past` of each past cache index.
    past_index: Vec<(usize, usize)>,
    /// Per-value scale factors of this step.
    scale: Vec<f64>,
    /// The scaled first halves, by cache index.
    gram: GramCache,
}

impl SecantColumns {
    /// No columns; the ones of `reuse_steps` past steps will be kept.
    pub fn new(reuse_steps: usize) -> Self {
        Self {
            reuse_steps,
            current: Vec::new(),
            past: VecDeque::new(),
            past_index: Vec::new(),
            scale: Vec::new(),
            gram: GramCache::default(),
        }
    }

    /// `v` scaled by this step's factors.
    pub fn scaled(&self, v: &[f64]) -> Vec<f64> {
        v.iter().zip(&self.scale).map(|(a, k)| a * k).collect()
    }

    /// A step begins with these scale factors: this step's columns are
    /// dropped, the past ones (of the same length) scaled anew.
    pub fn start_step(&mut self, scale: &[f64]) {
        self.current.clear();
        self.scale.clear();
        self.scale.extend_from_slice(scale);
        self.rebuild(true);
    }

    /// The Gram cache of the past columns (if `with_past`) and this step's.
    fn rebuild(&mut self, with_past: bool) {
        self.past_index.clear();
        if with_past {
            for (s, step) in self.past.iter().enumerate() {
                for c in (0..step.len()).rev() {
                    if step[c].0.len() == self.scale.len() {
                        self.past_index.push((s, c));
                    }
                }
            }
        }
        self.gram.clear();
        for &(s, c) in &self.past_index {
            let scaled = self.scaled(&self.past[s][c].0);
            self.gram.push(scaled);
        }
        for i in 0..self.current.len() {
            let scaled = self.scaled(&self.current[i].0);
            self.gram.push(scaled);
        }
    }

    /// Adds a column of this step, unless its first half is zero or of
    /// another length than the scale.
    pub fn push(&mut self, column: Column) {
        if column.0.iter().any(|v| *v != 0.0) && column.0.len() == self.scale.len() {
            let scaled = self.scaled(&column.0);
            self.gram.push(scaled);
            self.current.push(column);
        }
    }

    /// The filtered factor of every column, newest first: this step's, then
    /// the past steps'.
    pub fn factor(&self, filter: f64) -> GramFactor {
        let n_past = self.past_index.len();
        let order: Vec<usize> = (n_past..n_past + self.current.len())
            .rev()
            .chain(0..n_past)
            .collect();
        self.gram.factor(&order, filter)
    }

    /// The column of cache index `c`.
    pub fn column(&self, c: usize) -> &Column {
        match self.past_index.get(c) {
            Some(&(s, i)) => &self.past[s][i],
            None => &self.current[c - self.past_index.len()],
        }
    }

    /// The scaled first halves and their inner products.
    pub fn gram(&self) -> &GramCache {
        &self.gram
    }

    /// Past columns in use this step.
    pub fn past_in_use(&self) -> usize {
        self.past_index.len()
    }

    /// Drops the past steps' columns for good; this step's stay.
    pub fn forget_past(&mut self) {
        self.past.clear();
        self.rebuild(false);
    }

    /// A step converged: its columns join the past ones.
    pub fn end_step(&mut self) {
        if self.reuse_steps > 0 && !self.current.is_empty() {
            self.past.push_front(std::mem::take(&mut self.current));
            self.past.truncate(self.reuse_steps);
        }
    }

    /// The past steps' columns (what a checkpoint keeps).
    pub fn past(&self) -> &VecDeque<Vec<Column>> {
        &self.past
    }

    /// Takes back the past columns of a checkpoint; `Err(steps)` if they are
    /// of more steps than are kept.
    pub fn restore_past(&mut self, past: VecDeque<Vec<Column>>) -> Result<(), usize> {
        if past.len() > self.reuse_steps {
            return Err(past.len());
        }
        self.past = past;
        self.current.clear();
        Ok(())
    }
}
