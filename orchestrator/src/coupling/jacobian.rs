//! The Jacobian-informed coupling: Newton steps on the fixed point
//! x = H(x) of the coupling data with the derivative a node returns of its
//! coupling outputs and a secant model of the rest of the loop.
//!
//! In the serial-implicit scheme of a vehicle–bridge run the loop has two
//! halves: the vehicle and the bridge turn the loads x into the kinematics
//! y = S(x) (stage 1, linear structures integrated by HHT-α: S is affine in
//! the loads within a step, and its derivative changes only slowly from step
//! to step), and the contact turns the kinematics into the loads
//! x̃ = C(y) (stage 2, the nonlinear wheel–rail contact of section 3.3 of
//! the paper: Hertz, the creepages of eq. (8), FASTSIM, eqs. (9)–(10)). The
//! Newton step on the residual r = C(S(x)) − x is
//!
//! ```text
//! (I − J_C J_S) δ = r,      x_{k+1} = x_k + δ,
//! ```
//!
//! with J_C = ∂C/∂y and J_S = ∂S/∂x. The contact node returns J_C at the
//! current kinematics (port `load_jacobian`, block-diagonal, one block per
//! wheelset, by finite differences): the nonlinear half is differentiated
//! where it is. The linear half is learnt: every iteration adds the secant
//! pair (ΔX, ΔY) = (x_k − x_{k−1}, y_k − y_{k−1}) of the step, and the pairs
//! of the last `reuse_steps` steps are kept. Since S is (nearly) linear its
//! pairs do not go stale as the contact's would (which is what undoes
//! IQN-IMVJ on this coupling, [`super::iqn_imvj`]). The model is the
//! least-squares secant model J_S v = ΔY α(v), α(v) = argmin ‖D (ΔX α − v)‖₂
//! with the step's scaling D ([`super::accelerator`]) and the filtered QR
//! of D ΔX ([`super::qr::GramCache`]); with A = J_C ΔY (n × q) and
//! P v = α(v), the Newton system is (I − A P) δ = r, solved by the
//! Sherman–Morrison–Woodbury identity in the q columns:
//!
//! ```text
//! δ = r + A (I_q − P A)⁻¹ P r.
//! ```
//!
//! When the residual of an iteration is larger than the one before it, the
//! kept pairs of past steps are forgotten (the linear half changed: a
//! wheelset rolled onto the deck): the step goes on with its own pairs,
//! which are exact, and the next steps gather new ones.
//!
//! The secant pairs mix the loads with the contact points (`rail_loads`
//! carries both, and the step's scaling weighs the points as nothing beside
//! the forces): with the constant predictor the points jump V Δt at the first
//! iteration of a step and the deck's answer to that jump is learnt as an
//! answer to the forces. Use the linear predictor, which moves the points
//! with the vehicle (the paper's case does).
//!
//! In the directions no secant has seen, J_S is taken as zero and the step is
//! the plain fixed-point step δ = r; with no column at all (the first
//! iteration of the run), or before the writer has sent any J_C, it is the
//! constant under-relaxation δ = ω r.
//!
//! # The Jacobian port
//!
//! The engine looks for the output port [`JACOBIAN_PORT`]. Its writer must
//! write all the coupling data and read none of it (the serial-implicit
//! scheme); the port holds n_b blocks, block b the derivative of the b-th
//! n_b-th of each of the writer's coupling outputs (in the order of its
//! interface) with respect to the b-th n_b-th of each of its inputs (in
//! order), row-major; n_b follows from the lengths (for the contact node:
//! one block per wheelset, 30 × 25, [`railbridge_schemas::railway::LOAD_JACOBIAN`]).
//!
//! Cost per iteration: J_C ΔY for the new column (n_b R C), the q × q system
//! (q² n) and its LU (q³); the contact node's finite differences cost it 19
//! evaluations per wheelset per exchange.

use super::NodeInfo;
use super::accelerator::Accelerator;
use super::layout::PortLayout;
use super::secant::{Column, SecantColumns};
use std::collections::VecDeque;

/// The port the Jacobian scheme reads its J_C from (module docs).
pub const JACOBIAN_PORT: &str = railbridge_schemas::railway::LOAD_JACOBIAN;

/// Where the Jacobian port's blocks sit in the layout (module docs).
#[derive(Debug, Clone, Default)]
struct Blocks {
    /// Rows of one block.
    rows: usize,
    /// Columns of one block.
    columns: usize,
    /// Row i of block b → index of the coupling data (`b · rows + i`).
    row_index: Vec<usize>,
    /// Column j of block b → index of the layout's vector (`b · columns + j`).
    column_index: Vec<usize>,
    /// The port's values in the layout's vector.
    port: std::ops::Range<usize>,
}

/// The state of the Jacobian-informed coupling (module docs).
#[derive(Debug, Clone)]
pub struct JacobianNewton {
    initial_relaxation: f64,
    reuse_steps: usize,
    filter: f64,
    blocks: Blocks,
    /// This iteration's y (block by block) and J_C (the port's values).
    y: Vec<f64>,
    jc: Vec<f64>,
    /// The (ΔX, ΔY) pairs of this step and the kept ones.
    columns: SecantColumns,
    /// (x_{k−1}, y_{k−1}) of this step.
    previous: Option<(Vec<f64>, Vec<f64>)>,
    /// ‖D r_{k−1}‖ of this step.
    last_size: Option<f64>,
    /// By cache index of the columns' Gram cache, as the iterations need them: the column's
    /// A = J_C ΔY, D A, and the inner products of D A with the cached
    /// columns (`dot(gram.column(k), D A)` at k). Emptied when D, J_C or
    /// the cache change; an iteration adds one column's worth.
    products: Vec<Option<Products>>,
}

/// What [`JacobianNewton::products`] keeps of one column: A = J_C ΔY, D A
/// and its inner products with the cached columns.
type Products = (Vec<f64>, Vec<f64>, Vec<Option<f64>>);

impl JacobianNewton {
    /// A fresh state: ω of the very first iteration, the past steps whose
    /// secant pairs are kept, and the QR filter threshold.
    pub fn new(initial_relaxation: f64, reuse_steps: usize, filter: f64) -> Self {
        Self {
            initial_relaxation,
            reuse_steps,
            filter,
            blocks: Blocks::default(),
            y: Vec::new(),
            jc: Vec::new(),
            columns: SecantColumns::new(reuse_steps),
            previous: None,
            last_size: None,
            products: Vec::new(),
        }
    }

    /// J_C v for v of the kinematics (block by block), into the coupling data.
    fn jc_times(&self, v: &[f64], out: &mut [f64]) {
        let Blocks {
            rows,
            columns,
            row_index,
            ..
        } = &self.blocks;
        out.iter_mut().for_each(|o| *o = 0.0);
        for (b, vb) in v.chunks_exact(*columns).enumerate() {
            for i in 0..*rows {
                let start = (b * rows + i) * columns;
                let row = &self.jc[start..start + columns];
                out[row_index[b * rows + i]] += super::vector::dot(row, vb);
            }
        }
    }

    /// The Newton correction δ of this iteration (module docs).
    fn correction(&mut self, x: &[f64], r: &[f64]) -> Vec<f64> {
        if let Some((x_prev, y_prev)) = self.previous.take() {
            let dx: Vec<f64> = x.iter().zip(&x_prev).map(|(a, b)| a - b).collect();
            let dy: Vec<f64> = self.y.iter().zip(&y_prev).map(|(a, b)| a - b).collect();
            self.columns.push((dx, dy));
        }
        self.previous = Some((x.to_vec(), self.y.clone()));
        // A residual that grew: the kept pairs of past steps no longer
        // describe the linear half (a wheelset rolled onto the deck, say).
        // Forget them; this step's pairs are exact.
        let size = super::vector::norm(&self.columns.scaled(r));
        if self.last_size.is_some_and(|last| size > last) && self.columns.past_in_use() > 0 {
            self.columns.forget_past();
            self.products.clear();
        }
        self.last_size = Some(size);
        let factor = self.columns.factor(self.filter);
        if factor.is_empty() || self.jc.iter().all(|v| *v == 0.0) {
            return r.iter().map(|ri| self.initial_relaxation * ri).collect();
        }
        // A = J_C ΔY of the kept columns, P r and P A (from the kept
        // inner products, formed once per column and J_C).
        let kept = factor.kept().to_vec();
        let q = kept.len();
        let cached = self.columns.gram().len();
        let missing: Vec<(usize, Vec<f64>, Vec<f64>)> = kept
            .iter()
            .filter(|&&c| self.products.get(c).is_none_or(Option::is_none))
            .map(|&c| {
                let mut a = vec![0.0; r.len()];
                self.jc_times(&self.columns.column(c).1, &mut a);
                let scaled = self.columns.scaled(&a);
                (c, a, scaled)
            })
            .collect();
        self.products.resize(cached, None);
        for (c, a, scaled) in missing {
            self.products[c] = Some((a, scaled, vec![None; cached]));
        }
        let gram = self.columns.gram();
        let u = gram.solve_scaled(&factor, &self.columns.scaled(r));
        let mut m = nalgebra::DMatrix::<f64>::identity(q, q);
        for (i, &c) in kept.iter().enumerate() {
            let (_, scaled, dots) = self.products[c].as_mut().expect("filled above");
            dots.resize(cached, None);
            let y: Vec<f64> = kept
                .iter()
                .map(|&k| {
                    *dots[k].get_or_insert_with(|| super::vector::dot(gram.column(k), scaled))
                })
                .collect();
            let pa = gram.solve_products(&factor, y);
            for (j, v) in pa.iter().enumerate() {
                m[(j, i)] -= v;
            }
        }
        let mut delta = r.to_vec();
        // I − P A singular (the model claims a zero eigenvalue of the Newton
        // matrix): the plain step.
        if let Some(z) = m.lu().solve(&nalgebra::DVector::from_vec(u)) {
            for (&c, zi) in kept.iter().zip(z.iter()) {
                let (a, _, _) = self.products[c].as_ref().expect("filled above");
                for (d, av) in delta.iter_mut().zip(a) {
                    *d += zi * av;
                }
            }
        }
        delta
    }
}

impl Accelerator for JacobianNewton {
    fn bind(&mut self, layout: &PortLayout, nodes: &[NodeInfo]) -> Result<(), String> {
        self.blocks = bind(layout, nodes)?;
        // J_C = 0 until the port brings one.
        self.jc = vec![0.0; self.blocks.port.len()];
        Ok(())
    }

    fn observe(&mut self, values: &[f64]) {
        self.y.clear();
        self.y
            .extend(self.blocks.column_index.iter().map(|&i| values[i]));
        // All zeros: not evaluated in this exchange, the last one holds.
        let port = &values[self.blocks.port.clone()];
        if port.iter().any(|v| *v != 0.0) {
            self.jc.clear();
            self.jc.extend_from_slice(port);
            self.products.clear();
        }
    }

    fn start_step(&mut self, scale: &[f64]) {
        self.previous = None;
        self.last_size = None;
        self.products.clear();
        self.columns.start_step(scale);
    }

    fn next(&mut self, x: &mut [f64], _x_tilde: &[f64], r: &[f64]) {
        let delta = self.correction(x, r);
        x.iter_mut().zip(&delta).for_each(|(xi, d)| *xi += d);
    }

    /// Ends a converged step: its pairs join the kept ones.
    fn end_step(&mut self) {
        self.columns.end_step();
        self.previous = None;
    }

    /// The secant pairs of the last `reuse_steps` steps and the last J_C.
    fn save(&self) -> Option<Vec<u8>> {
        railbridge_schemas::checkpoint::to_bytes(&(self.columns.past(), &self.jc)).ok()
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), String> {
        let (past, jc): (VecDeque<Vec<Column>>, Vec<f64>) =
            railbridge_schemas::checkpoint::from_bytes(bytes).map_err(|e| e.0)?;
        if jc.len() != self.blocks.port.len() {
            return Err(format!(
                "the checkpoint holds a Jacobian of {} values, port `{JACOBIAN_PORT}` has {}",
                jc.len(),
                self.blocks.port.len()
            ));
        }
        self.columns.restore_past(past).map_err(|steps| {
            format!(
                "the checkpoint holds the secant pairs of {steps} steps, this Jacobian scheme keeps {}",
                self.reuse_steps
            )
        })?;
        self.jc = jc;
        self.products.clear();
        self.previous = None;
        Ok(())
    }
}

/// Finds the Jacobian port and its blocks in `layout` (module docs, "The
/// Jacobian port").
fn bind(layout: &PortLayout, nodes: &[NodeInfo]) -> Result<Blocks, String> {
    let port = layout
        .slot(JACOBIAN_PORT)
        .map(|s| &layout.slots()[s])
        .ok_or_else(|| {
            format!(
                "acceleration kind \"jacobian\" needs a node that writes port `{JACOBIAN_PORT}` \
                 (the contact node does with load_jacobian = true)"
            )
        })?;
    let writer = &nodes[port.writer];
    let slot_of = |name: &str| &layout.slots()[layout.slot(name).expect("a port of the layout")];
    let outputs: Vec<_> = writer
        .interface
        .outputs
        .iter()
        .map(|p| slot_of(&p.name))
        .filter(|s| s.coupling)
        .collect();
    let inputs: Vec<_> = writer
        .interface
        .inputs
        .iter()
        .map(|p| slot_of(&p.name))
        .collect();
    if let Some(s) = inputs.iter().find(|s| s.coupling) {
        return Err(format!(
            "acceleration kind \"jacobian\": node `{}` (the writer of `{JACOBIAN_PORT}`) reads \
             coupling data `{}`; the scheme needs the serial-implicit scheme, where it reads \
             only the other stages' fresh outputs",
            writer.id, s.name
        ));
    }
    let rows_total: usize = outputs.iter().map(|s| s.len).sum();
    let columns_total: usize = inputs.iter().map(|s| s.len).sum();
    if rows_total != layout.coupling_len() {
        return Err(format!(
            "acceleration kind \"jacobian\": node `{}` writes {rows_total} of the {} values of \
             the coupling data; the scheme needs one writer of all of it",
            writer.id,
            layout.coupling_len()
        ));
    }
    let len = port.len;
    let blocks = if len > 0 && (rows_total * columns_total).is_multiple_of(len) {
        rows_total * columns_total / len
    } else {
        0
    };
    let divides = |s: &&super::layout::Slot| blocks > 0 && s.len.is_multiple_of(blocks);
    if blocks == 0 || !outputs.iter().chain(&inputs).all(divides) {
        return Err(format!(
            "port `{JACOBIAN_PORT}` of node `{}` holds {len} values, which is no block-diagonal \
             derivative of its {rows_total} coupling outputs by its {columns_total} inputs",
            writer.id
        ));
    }
    let (rows, columns) = (rows_total / blocks, columns_total / blocks);
    let mut row_index = Vec::with_capacity(rows_total);
    let mut column_index = Vec::with_capacity(columns_total);
    for b in 0..blocks {
        for s in &outputs {
            let per = s.len / blocks;
            row_index.extend(s.offset + b * per..s.offset + (b + 1) * per);
        }
        for s in &inputs {
            let per = s.len / blocks;
            column_index.extend(s.offset + b * per..s.offset + (b + 1) * per);
        }
    }
    Ok(Blocks {
        rows,
        columns,
        row_index,
        column_index,
        port: port.range(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupling::settings::{
        Acceleration, Combine, CouplingSection, OnMaxIterations, Predictor, Scheme,
    };
    use crate::coupling::{Coupler, DirectBus};
    use railbridge_schemas::harness::NodeHarness;
    use railbridge_schemas::host::{Endpoint, Host};
    use railbridge_schemas::node_to_orchestrator::{Interface, Outputs};
    use railbridge_schemas::participant::{At, Participant, ParticipantError, Setup};
    use railbridge_schemas::ports::{Port, PortSpec};

    /// The linear half: kin = B loads + c (1 + t).
    const B: [[f64; 2]; 2] = [[0.8, 0.3], [-0.2, 1.1]];
    const C: [f64; 2] = [0.05, -0.02];

    fn structure(x: &[f64], t: f64) -> [f64; 2] {
        [
            B[0][0] * x[0] + B[0][1] * x[1] + C[0] * (1.0 + t),
            B[1][0] * x[0] + B[1][1] * x[1] + C[1] * (1.0 + t),
        ]
    }

    /// The nonlinear half: loads = C(kin), and its derivative.
    fn contact(y: &[f64]) -> ([f64; 2], [f64; 4]) {
        let f = [
            -1.5 * y[0] - 3.0 * y[0].powi(3) + 0.2 * y[1] + 0.1,
            -0.4 * y[0] - 0.9 * y[1] + 0.3 * y[1].sin(),
        ];
        let j = [-1.5 - 9.0 * y[0] * y[0], 0.2, -0.4, -0.9 + 0.3 * y[1].cos()];
        (f, j)
    }

    #[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
    struct Half {
        /// true: the contact half (writes `loads` and `load_jacobian`).
        contact: bool,
        /// The contact half writes its derivative at every exchange (0), or
        /// at the first iteration of every this many steps only (zeros
        /// otherwise).
        every_steps: u64,
    }

    impl Participant for Half {
        const KIND: &'static str = "half";
        type Config = Half;
        type State = ();
        fn configure(_: &Setup, config: Half) -> Result<Self, ParticipantError> {
            Ok(config)
        }
        fn interface(&self) -> Interface {
            let port = |name: &str, len| PortSpec {
                name: name.into(),
                len,
            };
            if self.contact {
                Interface {
                    inputs: vec![port("kin", 2)],
                    outputs: vec![port("loads", 2), port(JACOBIAN_PORT, 4)],
                    monitors: vec!["load0".into(), "load1".into()],
                }
            } else {
                Interface {
                    inputs: vec![port("loads", 2)],
                    outputs: vec![port("kin", 2)],
                    monitors: vec![],
                }
            }
        }
        fn initialize(&self, inputs: &[Port]) -> Result<((), Outputs), ParticipantError> {
            Ok(((), self.advance(&(), 0.0, inputs, &mut ())?))
        }
        fn initialize_at(
            &self,
            at: At,
            inputs: &[Port],
        ) -> Result<((), Outputs), ParticipantError> {
            Ok(((), self.advance_at(at, &(), 0.0, inputs, &mut ())?))
        }
        fn save(&self, _: &()) -> Result<Vec<u8>, ParticipantError> {
            Ok(Vec::new())
        }
        fn restore(&self, _: &[u8]) -> Result<(), ParticipantError> {
            Ok(())
        }
        fn advance(
            &self,
            _: &(),
            t: f64,
            inputs: &[Port],
            _: &mut (),
        ) -> Result<Outputs, ParticipantError> {
            let at = At {
                step: 1,
                iteration: 1,
            };
            self.advance_at(at, &(), t, inputs, &mut ())
        }
        fn advance_at(
            &self,
            at: At,
            _: &(),
            t: f64,
            inputs: &[Port],
            _: &mut (),
        ) -> Result<Outputs, ParticipantError> {
            let v = &inputs[0].values;
            Ok(if self.contact {
                let (f, mut j) = contact(v);
                if self.every_steps > 0
                    && (at.iteration > 1 || !at.step.is_multiple_of(self.every_steps))
                {
                    j = [0.0; 4];
                }
                Outputs {
                    outputs: vec![
                        Port::new("loads", f.to_vec()),
                        Port::new(JACOBIAN_PORT, j.to_vec()),
                    ],
                    monitors: f.to_vec(),
                }
            } else {
                Outputs {
                    outputs: vec![Port::new("kin", structure(v, t).to_vec())],
                    monitors: vec![],
                }
            })
        }
    }

    fn coupler(acceleration: Acceleration, every_steps: u64) -> (Coupler, DirectBus) {
        let mut infos = Vec::new();
        let mut endpoints: Vec<Box<dyn Endpoint>> = Vec::new();
        for (i, contact) in [false, true].into_iter().enumerate() {
            let mut h = NodeHarness::<Host<Half>>::host(&format!("n{i}"));
            let interface = h
                .configure_with(
                    0.1,
                    0.0,
                    &Half {
                        contact,
                        every_steps,
                    },
                )
                .expect("configured");
            infos.push(NodeInfo {
                id: h.endpoint().node_id().clone(),
                interface,
            });
            endpoints.push(Box::new(h.into_endpoint()));
        }
        let settings = CouplingSection {
            scheme: Scheme::SerialImplicit,
            max_iterations: 60,
            on_max_iterations: OnMaxIterations::Error,
            absolute_tolerance: Some(1e-12),
            relative_tolerance: None,
            convergence: Combine::All,
            acceleration,
            predictor: Predictor::Linear,
            window_steps: 1,
        };
        (
            Coupler::new(infos, &[0, 1], &settings).unwrap(),
            DirectBus(endpoints),
        )
    }

    /// The fixed point x = C(B x + c(t)) by Newton's method with the exact
    /// derivatives of both halves (an independent solve).
    fn fixed_point(t: f64) -> [f64; 2] {
        let mut x = [0.0, 0.0];
        for _ in 0..50 {
            let y = structure(&x, t);
            let (f, j) = contact(&y);
            let r = [f[0] - x[0], f[1] - x[1]];
            // d r/d x = J_C B − I.
            let a = [
                [
                    j[0] * B[0][0] + j[1] * B[1][0] - 1.0,
                    j[0] * B[0][1] + j[1] * B[1][1],
                ],
                [
                    j[2] * B[0][0] + j[3] * B[1][0],
                    j[2] * B[0][1] + j[3] * B[1][1] - 1.0,
                ],
            ];
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            x[0] -= (a[1][1] * r[0] - a[0][1] * r[1]) / det;
            x[1] -= (-a[1][0] * r[0] + a[0][0] * r[1]) / det;
        }
        x
    }

    /// Runs 30 steps; returns the iterations of each step, checking the
    /// loads against the independent fixed point at every step.
    fn run(acceleration: Acceleration, every_steps: u64) -> Vec<u32> {
        let (mut c, mut bus) = coupler(acceleration, every_steps);
        c.initialize(&mut bus, 0.0).unwrap();
        (1..=30u64)
            .map(|step| {
                let t = 0.1 * (step - 1) as f64;
                let r = c.advance(&mut bus, step, t).unwrap();
                let want = fixed_point(t);
                for (got, want) in r.monitors.iter().zip(want) {
                    assert!(
                        (got - want).abs() < 1e-10,
                        "step {step}: loads {:?} against {want:?}",
                        r.monitors
                    );
                }
                r.iterations
            })
            .collect()
    }

    /// Reference: the fixed point of x = C(B x + c(t)) solved independently
    /// (Newton with both exact derivatives), to 1e-10 at every step (the
    /// absolute measure 1e-12 times the loop's gain). The plain iteration
    /// diverges (J_C B has an eigenvalue of modulus ≈ 1.3). Once two secant
    /// pairs span the two loads, the model of the linear half is exact and
    /// the scheme is Newton's method: from the linear predictor, 3
    /// iterations per step (quadratic convergence to 1e-12; IQN-ILS needs
    /// 4); the same when the derivative comes only at the first iteration of
    /// each step (zeros after it: the last one holds, a chord Newton), and at
    /// most 4 when it comes every third step.
    #[test]
    fn the_jacobian_scheme_is_newtons_method_once_the_linear_half_is_learnt() {
        let jacobian = Acceleration::Jacobian {
            initial_relaxation: 0.5,
            reuse_steps: 5,
            filter: 1e-6,
            every_steps: 1,
        };
        let ils = Acceleration::IqnIls {
            initial_relaxation: 0.5,
            reuse_steps: 5,
            filter: 1e-6,
        };
        let newton = run(jacobian, 0);
        let chord = run(jacobian, 1);
        let third = run(jacobian, 3);
        let secant = run(ils, 0);
        assert!(newton[3..].iter().all(|&i| i <= 3), "{newton:?}");
        assert!(chord[3..].iter().all(|&i| i <= 3), "{chord:?}");
        assert!(third[3..].iter().all(|&i| i <= 4), "{third:?}");
        let total = |v: &[u32]| v.iter().sum::<u32>();
        for scheme in [&newton, &chord, &third] {
            assert!(
                total(scheme) < total(&secant),
                "Jacobian {scheme:?}, IQN-ILS {secant:?}"
            );
        }
    }

    /// Reference: the same run uninterrupted. A checkpoint of the coupling
    /// (the scheme's secant pairs and its last J_C with it) taken after step
    /// 4 and restored into a fresh coupler gives steps 5–10 bit for bit, with
    /// the derivative arriving only at the first iteration of every third
    /// step (so step 5 runs on the J_C of step 3, the restored one); a
    /// Jacobian of the wrong size is refused.
    #[test]
    fn a_restored_jacobian_scheme_goes_on_bit_for_bit() {
        let acceleration = Acceleration::Jacobian {
            initial_relaxation: 0.5,
            reuse_steps: 3,
            filter: 1e-6,
            every_steps: 1,
        };
        let steps = |c: &mut Coupler, bus: &mut DirectBus, range: std::ops::RangeInclusive<u64>| {
            range
                .map(|step| {
                    let r = c.advance(bus, step, 0.1 * (step - 1) as f64).unwrap();
                    (
                        r.iterations,
                        r.monitors.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    )
                })
                .collect::<Vec<_>>()
        };
        let (mut whole, mut bus) = coupler(acceleration, 3);
        whole.initialize(&mut bus, 0.0).unwrap();
        let want = steps(&mut whole, &mut bus, 1..=10);
        let (mut first, mut bus) = coupler(acceleration, 3);
        first.initialize(&mut bus, 0.0).unwrap();
        steps(&mut first, &mut bus, 1..=4);
        let (state, snapshots) = first.checkpoint(&mut bus).unwrap();
        let (mut second, mut bus) = coupler(acceleration, 3);
        second
            .restore(&mut bus, 4, 0.3, &state, &snapshots)
            .unwrap();
        assert_eq!(steps(&mut second, &mut bus, 5..=10), want[4..]);
        let mut twin = JacobianNewton::new(0.5, 3, 1e-6);
        twin.bind(&second.layout, &second.nodes).unwrap();
        let wrong = railbridge_schemas::checkpoint::to_bytes(&(
            VecDeque::<Vec<Column>>::new(),
            vec![0.0; 3],
        ))
        .unwrap();
        let e = twin.restore(&wrong).unwrap_err();
        assert!(e.contains("Jacobian of 3 values"), "{e}");
    }

    /// The port's layout is checked: a Jacobian port whose length is no
    /// block-diagonal derivative of the writer's coupling outputs by its
    /// inputs is refused, naming the port and the node.
    #[test]
    fn a_jacobian_port_of_the_wrong_length_is_refused() {
        let (c, _) = coupler(
            Acceleration::Jacobian {
                initial_relaxation: 0.5,
                reuse_steps: 3,
                filter: 1e-6,
                every_steps: 1,
            },
            0,
        );
        let mut nodes = c.nodes.clone();
        nodes[1].interface.outputs[1].len = 3;
        let layout = PortLayout::new(vec![
            ("kin".into(), 0, 2, false),
            ("loads".into(), 1, 2, true),
            (JACOBIAN_PORT.into(), 1, 3, false),
        ]);
        let e = bind(&layout, &nodes).unwrap_err();
        assert!(e.contains(JACOBIAN_PORT) && e.contains("`n1`"), "{e}");
        let none = PortLayout::new(vec![
            ("kin".into(), 0, 2, false),
            ("loads".into(), 1, 2, true),
        ]);
        assert!(bind(&none, &nodes).unwrap_err().contains("needs a node"));
    }
}
