//! The engine's seams, used from outside as a maintainer would: a new node
//! kind is one participant plus one table entry (and a problem that places
//! it), a new accelerator is one type implementing `Accelerator`.
//!
//! The toy node kind is the second half of a three-mass chain,
//!
//! ```text
//!  ground ─k1─ [m1] ─kc─ [m2] ─k23─ [m3] ─k3─ ground
//! ```
//!
//! masses 2 and 3 in one node that takes the place of the two-mass
//! oscillator's `mass2`: it reads `[x1, v1]` and writes the coupling force on
//! mass 1, F = kc (x2 − x1). The existing `mass1` kind is the other node.
//! Reference: a monolithic HHT-α integration of the 3-DOF system written here
//! (independent of both participants). At a converged fixed point the
//! partitioned solution is the monolithic one; tolerance 1e-9 m against
//! displacements of 1e-2 m (the coupling tolerance is 1e-12).

use nalgebra::{Matrix3, Vector3};
use railbridge::coupling::accelerator::Accelerator;
use railbridge::coupling::settings::{
    Acceleration, Combine, CouplingSection, OnMaxIterations, Predictor, Scheme,
};
use railbridge::coupling::{Coupler, DirectBus, NodeInfo};
use railbridge::problems::oscillator::{
    DISPLACEMENT_PORT, FORCE_PORT, InitialState, MASS1_KIND, Mass1, OscillatorParameters,
};
use railbridge::problems::{NodeSpec, Plan, PlanContext, Problem};
use railbridge::registry::{NodeKind, Registry};
use railbridge::run::placement::PlacementMode;
use railbridge::run::{RunOptions, run_with};
use railbridge_schemas::files::SectionError;
use railbridge_schemas::harness::NodeHarness;
use railbridge_schemas::hht::HhtStep;
use railbridge_schemas::host::{Endpoint, Host};
use railbridge_schemas::node_to_orchestrator::{Interface, Outputs};
use railbridge_schemas::participant::{Participant, ParticipantError, Setup};
use railbridge_schemas::ports::{self, Port, PortSpec};
use serde::{Deserialize, Serialize};

const M: [f64; 3] = [1.0, 2.0, 1.5];
const K1: f64 = 100.0;
const KC: f64 = 50.0;
const K23: f64 = 80.0;
const K3: f64 = 120.0;
const X0: [f64; 3] = [0.01, 0.0, -0.005];
const DT: f64 = 0.001;
const ALPHA: f64 = -0.1;
const STEPS: usize = 400;

// ---- the toy node kind: masses 2 and 3 --------------------------------

/// Parameters of the toy node.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ChainEnd {
    m2_kg: f64,
    m3_kg: f64,
    kc_n_per_m: f64,
    k23_n_per_m: f64,
    k3_n_per_m: f64,
    x2_m: f64,
    x3_m: f64,
}

/// u, v, a of masses 2 and 3, and the x1 they were computed with.
#[derive(Debug, Clone, Copy, Default)]
struct ChainState {
    u: [f64; 2],
    v: [f64; 2],
    a: [f64; 2],
    x1: f64,
}

struct Mass23 {
    p: ChainEnd,
    step: HhtStep,
}

impl Mass23 {
    fn stiffness(&self) -> [[f64; 2]; 2] {
        let p = &self.p;
        [
            [p.kc_n_per_m + p.k23_n_per_m, -p.k23_n_per_m],
            [-p.k23_n_per_m, p.k23_n_per_m + p.k3_n_per_m],
        ]
    }
    fn out(&self, s: &ChainState) -> Outputs {
        Outputs {
            outputs: vec![Port::new(
                FORCE_PORT,
                vec![self.p.kc_n_per_m * (s.u[0] - s.x1)],
            )],
            monitors: vec![s.u[0], s.u[1]],
        }
    }
}

fn x1_of(inputs: &[Port]) -> Result<f64, ParticipantError> {
    ports::find(inputs, DISPLACEMENT_PORT)
        .map(|p| p.values[0])
        .ok_or_else(|| ParticipantError::new("missing x1"))
}

impl Participant for Mass23 {
    const KIND: &'static str = "toy-chain-end";
    type Config = ChainEnd;
    type State = ChainState;

    fn configure(setup: &Setup, p: ChainEnd) -> Result<Self, ParticipantError> {
        let step = HhtStep::new(setup.hht, setup.time_step_s)
            .map_err(|e| ParticipantError::new(e.to_string()))?;
        Ok(Self { p, step })
    }
    fn interface(&self) -> Interface {
        Interface {
            inputs: vec![PortSpec {
                name: DISPLACEMENT_PORT.into(),
                len: 2,
            }],
            outputs: vec![PortSpec {
                name: FORCE_PORT.into(),
                len: 1,
            }],
            monitors: vec!["x2".into(), "x3".into()],
        }
    }
    fn initialize(&self, inputs: &[Port]) -> Result<(ChainState, Outputs), ParticipantError> {
        let x1 = x1_of(inputs)?;
        let k = self.stiffness();
        let u = [self.p.x2_m, self.p.x3_m];
        let f = [self.p.kc_n_per_m * x1, 0.0];
        let a = [
            (f[0] - k[0][0] * u[0] - k[0][1] * u[1]) / self.p.m2_kg,
            (f[1] - k[1][0] * u[0] - k[1][1] * u[1]) / self.p.m3_kg,
        ];
        let s = ChainState {
            u,
            v: [0.0; 2],
            a,
            x1,
        };
        Ok((s, self.out(&s)))
    }
    fn advance(
        &self,
        c: &ChainState,
        _t_n: f64,
        inputs: &[Port],
        trial: &mut ChainState,
    ) -> Result<Outputs, ParticipantError> {
        // (M + (1+α) β Δt² K) a' = (1+α) f' − α f − (1+α) K ũ + α K u.
        let x1 = x1_of(inputs)?;
        let (al, k, m) = (
            self.step.alpha(),
            self.stiffness(),
            [self.p.m2_kg, self.p.m3_kg],
        );
        let mut up = [0.0; 2];
        let mut vp = [0.0; 2];
        for i in 0..2 {
            (up[i], vp[i]) = self.step.predict(c.u[i], c.v[i], c.a[i]);
        }
        let kc = self.p.kc_n_per_m;
        let f = |x: f64| [kc * x, 0.0];
        let (f1, f0) = (f(x1), f(c.x1));
        let mut rhs = [0.0; 2];
        let mut lhs = [[0.0; 2]; 2];
        let bdt2 = self.step.displacement_factor();
        for i in 0..2 {
            rhs[i] = (1.0 + al) * f1[i] - al * f0[i];
            for j in 0..2 {
                rhs[i] += -(1.0 + al) * k[i][j] * up[j] + al * k[i][j] * c.u[j];
                lhs[i][j] = (1.0 + al) * bdt2 * k[i][j] + if i == j { m[i] } else { 0.0 };
            }
        }
        let det = lhs[0][0] * lhs[1][1] - lhs[0][1] * lhs[1][0];
        let a = [
            (rhs[0] * lhs[1][1] - lhs[0][1] * rhs[1]) / det,
            (lhs[0][0] * rhs[1] - lhs[1][0] * rhs[0]) / det,
        ];
        let mut s = ChainState { a, x1, ..*c };
        for i in 0..2 {
            (s.u[i], s.v[i]) = self.step.correct(up[i], vp[i], a[i]);
        }
        *trial = s;
        Ok(self.out(trial))
    }
}

// ---- the toy problem that places it --------------------------------------

struct ThreeMass;

fn mass1_parameters() -> OscillatorParameters {
    OscillatorParameters {
        mass1_kg: M[0],
        // Mass 1's node reads only m1, k1, kc and its own initial state.
        mass2_kg: 1.0,
        stiffness1_n_per_m: K1,
        stiffness2_n_per_m: 1.0,
        coupling_stiffness_n_per_m: KC,
        initial: InitialState {
            x1_m: X0[0],
            v1_m_s: 0.0,
            x2_m: 0.0,
            v2_m_s: 0.0,
        },
    }
}

fn chain_end() -> ChainEnd {
    ChainEnd {
        m2_kg: M[1],
        m3_kg: M[2],
        kc_n_per_m: KC,
        k23_n_per_m: K23,
        k3_n_per_m: K3,
        x2_m: X0[1],
        x3_m: X0[2],
    }
}

impl Problem for ThreeMass {
    fn name(&self) -> &'static str {
        "three-mass-chain"
    }
    fn about(&self) -> &'static str {
        "a test problem: mass 1 and a chain of masses 2 and 3"
    }
    fn sections(&self) -> &'static [&'static str] {
        &["chain"]
    }
    fn kinds(&self) -> &'static [&'static str] {
        &[MASS1_KIND, Mass23::KIND]
    }
    fn plan(&self, _: &PlanContext<'_>, _: &toml::Table) -> Result<Plan, SectionError> {
        Ok(Plan {
            nodes: vec![
                NodeSpec::new("mass1", MASS1_KIND, 0, &mass1_parameters())?,
                NodeSpec::new("chain", Mass23::KIND, 1, &chain_end())?,
            ],
            facts: Default::default(),
        })
    }
}

static THREE_MASS: ThreeMass = ThreeMass;

/// The monolithic reference: x1, x2, x3 at every step.
fn monolithic() -> Vec<[f64; 3]> {
    let m = Matrix3::from_diagonal(&Vector3::from(M));
    let k = Matrix3::new(K1 + KC, -KC, 0.0, -KC, KC + K23, -K23, 0.0, -K23, K23 + K3);
    let (al, b, g) = (
        ALPHA,
        (1.0 - ALPHA).powi(2) / 4.0,
        (1.0 - 2.0 * ALPHA) / 2.0,
    );
    let mut u = Vector3::from(X0);
    let mut v = Vector3::zeros();
    let mut a = m.try_inverse().unwrap() * (-k * u);
    let lhs = (m + k * ((1.0 + al) * b * DT * DT)).try_inverse().unwrap();
    let mut out = vec![[u.x, u.y, u.z]];
    for _ in 0..STEPS {
        let up = u + v * DT + a * ((0.5 - b) * DT * DT);
        let vp = v + a * ((1.0 - g) * DT);
        let an = lhs * (-(k * up) * (1.0 + al) + (k * u) * al);
        u = up + an * (b * DT * DT);
        v = vp + an * (g * DT);
        a = an;
        out.push([u.x, u.y, u.z]);
    }
    out
}

fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// A new node kind: the toy participant above, one registry entry and the
/// problem that places it; a full run, in-process over zenoh.
#[test]
fn a_new_node_kind_is_one_participant_and_one_table_entry() {
    let registry = Registry::builtin()
        .with_kind(NodeKind::of::<Mass23>("the end of a three-mass chain"))
        .with_problem(&THREE_MASS);
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("chain.toml");
    std::fs::write(
        &case,
        format!(
            "[run]\nproblem = \"three-mass-chain\"\ntime_step_s = {DT:?}\nend_time_s = {:?}\n\
             alpha = {ALPHA:?}\n\n[coupling]\nmax_iterations = 100\nabsolute_tolerance = 1e-12\n\
             acceleration = {{ kind = \"aitken\", initial_relaxation = 0.5 }}\n\n[chain]\n",
            STEPS as f64 * DT
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    run_with(
        &registry,
        &RunOptions {
            placement: Some(PlacementMode::InProcess),
            ..RunOptions::new(&case, &out)
        },
    )
    .unwrap();
    let (header, rows) = read_csv(&out.join("timeseries.csv"));
    assert_eq!(header[..5], ["t", "x1", "v1", "x2", "x3"]);
    let reference = monolithic();
    assert_eq!(rows.len(), STEPS + 1);
    let mut worst: f64 = 0.0;
    for (row, r) in rows.iter().zip(&reference) {
        for (got, want) in [row[1], row[3], row[4]].iter().zip(r) {
            worst = worst.max((got - want).abs());
        }
    }
    assert!(worst < 1e-9, "partitioned vs monolithic: {worst:e} m");

    // The binary does not serve the toy kind: spawning it is refused, named.
    let e = run_with(
        &registry,
        &RunOptions {
            placement: Some(PlacementMode::Spawned),
            ..RunOptions::new(&case, dir.path().join("spawned"))
        },
    )
    .unwrap_err();
    assert!(format!("{e:#}").contains("toy-chain-end"), "{e:#}");
}

// ---- a toy accelerator -----------------------------------------------------

/// Relaxation that halves ω at every iteration of a step, from 1 down to
/// 0.3 (a toy: on a contraction it converges, at worst as 0.7ᵏ).
struct Halving {
    omega: f64,
    steps: usize,
}

impl Accelerator for Halving {
    fn start_step(&mut self, scale: &[f64]) {
        assert!(scale.iter().all(|s| *s > 0.0));
        self.omega = 1.0;
        self.steps += 1;
    }
    fn next(&mut self, x: &mut [f64], _x_tilde: &[f64], r: &[f64]) {
        self.omega = (0.5 * self.omega).max(0.3);
        for (xi, ri) in x.iter_mut().zip(r) {
            *xi += self.omega * ri;
        }
    }
    fn end_step(&mut self) {}
}

/// A new accelerator is one type: the engine runs it and gets the same fixed
/// point as with a built-in one (reference: the two-mass oscillator's
/// coupled solution with Aitken, to 1e-10 m; both iterate to 1e-13).
#[test]
fn a_new_accelerator_is_one_type() {
    let settings = CouplingSection {
        scheme: Scheme::SerialImplicit,
        max_iterations: 500,
        on_max_iterations: OnMaxIterations::Error,
        absolute_tolerance: Some(1e-13),
        relative_tolerance: None,
        convergence: Combine::All,
        acceleration: Acceleration::Aitken {
            initial_relaxation: 0.5,
        },
        predictor: Predictor::Constant,
        window_steps: 1,
    };
    let p = mass1_parameters();
    let mut two = p;
    two.mass2_kg = 2.0;
    two.stiffness2_n_per_m = 200.0;
    let nodes = || {
        let mut infos = Vec::new();
        let mut endpoints: Vec<Box<dyn Endpoint>> = Vec::new();
        let mut h1 = NodeHarness::<Host<Mass1>>::host("mass1");
        infos.push(NodeInfo {
            id: h1.endpoint().node_id().clone(),
            interface: h1.configure_with(DT, 0.0, &two).unwrap(),
        });
        endpoints.push(Box::new(h1.into_endpoint()));
        let mut h2 = NodeHarness::<Host<railbridge::problems::oscillator::Mass2>>::host("mass2");
        infos.push(NodeInfo {
            id: h2.endpoint().node_id().clone(),
            interface: h2.configure_with(DT, 0.0, &two).unwrap(),
        });
        endpoints.push(Box::new(h2.into_endpoint()));
        (infos, DirectBus(endpoints))
    };
    let run = |mut c: Coupler, mut bus: DirectBus| -> Vec<Vec<f64>> {
        let mut rows = vec![c.initialize(&mut bus, 0.0).unwrap().monitors];
        for step in 1..=50u64 {
            rows.push(
                c.advance(&mut bus, step, (step - 1) as f64 * DT)
                    .unwrap()
                    .monitors,
            );
        }
        rows
    };
    let (infos, bus) = nodes();
    let builtin = run(Coupler::new(infos, &[0, 1], &settings).unwrap(), bus);
    let (infos, bus) = nodes();
    let toy = Coupler::with_accelerator(
        infos,
        &[0, 1],
        &settings,
        Box::new(Halving {
            omega: 1.0,
            steps: 0,
        }),
    )
    .unwrap();
    let toy = run(toy, bus);
    for (a, b) in builtin.iter().zip(&toy) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-10, "{x} vs {y}");
        }
    }
}
