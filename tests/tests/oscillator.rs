//! End-to-end: the two-mass oscillator run by the real `railbridge` binary,
//! its nodes as real processes (or threads) talking over zenoh on loopback.

use railbridge_tests::{
    OSC, Oscillator, STRICT_COUPLING, oscillator_case, replay_recordings_exactly, run_case_ok,
};
use std::path::{Path, PathBuf};

fn write_case(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn run_ok(case: &Path, out: &Path, placement: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    run_case_ok(case, out, &["--placement", placement])
}

fn rel_state_error(row: &[f64], reference: &[f64; 4]) -> f64 {
    let diff: f64 = (0..4)
        .map(|i| (row[i + 1] - reference[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    let norm: f64 = reference.iter().map(|v| v * v).sum::<f64>().sqrt();
    diff / norm
}

/// Reference: a monolithic HHT-α integration of the same 2-DOF system
/// (`railbridge_tests::Oscillator::monolithic_hht`, independent code).
/// Tolerance: 1e-9 relative to the state-vector norm at every step, with the
/// coupling converged to 1e-12.
#[test]
fn spawned_run_equals_the_monolithic_hht_solution() {
    let dir = tempfile::tempdir().unwrap();
    let (dt, steps) = (0.001, 2000);
    for (alpha, scheme) in [(0.0, "serial-implicit"), (-0.1, "parallel-implicit")] {
        // Jacobi (parallel) iterations: Aitken's single ω suits one dominant
        // eigenvalue, not the ± pair of a Jacobi iteration, so plain iteration here.
        let coupling = if scheme == "serial-implicit" {
            STRICT_COUPLING.to_string()
        } else {
            STRICT_COUPLING.replace("serial-implicit", scheme).replace(
                "{ kind = \"aitken\", initial_relaxation = 0.5 }",
                "{ kind = \"none\" }",
            )
        };
        let case = write_case(
            dir.path(),
            &format!("c{scheme}.toml"),
            &oscillator_case(&OSC, dt, dt * steps as f64, alpha, &coupling),
        );
        let out = dir.path().join(format!("out-{scheme}"));
        let (header, rows) = run_ok(&case, &out, "spawned");
        assert_eq!(
            header,
            ["t", "x1", "v1", "x2", "v2", "iterations", "residual"]
        );
        assert_eq!(rows.len(), steps + 1);
        let mono = OSC.monolithic_hht(dt, alpha, steps);
        let worst = rows
            .iter()
            .zip(&mono)
            .map(|(r, m)| rel_state_error(r, m))
            .fold(0.0, f64::max);
        eprintln!("{scheme}, α = {alpha}: worst relative difference to monolithic {worst:.3e}");
        assert!(
            worst < 1e-9,
            "{scheme}, α = {alpha}: worst relative difference {worst:e}"
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["completed"], true);
        assert_eq!(summary["placement"], "spawned");
        assert_eq!(summary["steps_completed"], steps as u64);
        assert!(summary["iterations_mean"].as_f64().unwrap() >= 2.0);
    }
}

/// Determinism: the same case in spawned and in-process placement gives
/// byte-identical `timeseries.csv`.
#[test]
fn spawned_and_in_process_timeseries_are_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let case = write_case(
        dir.path(),
        "c.toml",
        &oscillator_case(&OSC, 0.001, 0.5, -0.05, STRICT_COUPLING),
    );
    run_ok(&case, &dir.path().join("a"), "spawned");
    run_ok(&case, &dir.path().join("b"), "in-process");
    let a = std::fs::read(dir.path().join("a/timeseries.csv")).unwrap();
    let b = std::fs::read(dir.path().join("b/timeseries.csv")).unwrap();
    assert!(a.len() > 1000);
    assert!(a == b, "spawned and in-process timeseries differ");
    // In-process nodes on the orchestrator's session (answering inside zenoh's
    // delivery callback), both schemes: the same bytes.
    for scheme in ["serial-implicit", "parallel-implicit"] {
        let coupling = STRICT_COUPLING.replace("serial-implicit", scheme);
        let text = format!(
            "{}\n[placement]\nin_process_session = \"shared\"\n",
            oscillator_case(&OSC, 0.001, 0.5, -0.05, &coupling)
        );
        let shared = write_case(dir.path(), "s.toml", &text);
        let out = dir.path().join(format!("s-{scheme}"));
        run_ok(&shared, &out, "in-process");
        let own = dir.path().join(format!("o-{scheme}"));
        let own_case = write_case(
            dir.path(),
            "o.toml",
            &oscillator_case(&OSC, 0.001, 0.5, -0.05, &coupling),
        );
        run_ok(&own_case, &own, "spawned");
        let x = std::fs::read(out.join("timeseries.csv")).unwrap();
        let y = std::fs::read(own.join("timeseries.csv")).unwrap();
        assert!(
            x == y,
            "{scheme}: shared-session and spawned timeseries differ"
        );
    }
}

/// Reference: the closed-form modal solution (`Oscillator::exact`). The
/// trapezoidal rule (α = 0) is second-order accurate (Hughes, *The Finite
/// Element Method*, §9.1), so halving Δt divides the error by 4.
/// Tolerance: measured order 2 ± 0.1 over three step sizes.
#[test]
fn error_against_the_closed_form_falls_at_second_order() {
    let dir = tempfile::tempdir().unwrap();
    let end = 2.0;
    let mut errors = Vec::new();
    for (i, dt) in [0.004, 0.002, 0.001].into_iter().enumerate() {
        let case = write_case(
            dir.path(),
            &format!("c{i}.toml"),
            &oscillator_case(&OSC, dt, end, 0.0, STRICT_COUPLING),
        );
        let (_, rows) = run_ok(&case, &dir.path().join(format!("o{i}")), "in-process");
        let err = rows
            .iter()
            .map(|r| {
                (r[1] - OSC.exact(r[0])[0])
                    .abs()
                    .max((r[3] - OSC.exact(r[0])[2]).abs())
            })
            .fold(0.0, f64::max);
        errors.push(err);
    }
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        eprintln!(
            "closed-form error {:.3e} -> {:.3e}: order {order:.4}",
            w[0], w[1]
        );
        assert!(
            (order - 2.0).abs() <= 0.1,
            "measured order {order} (errors {errors:?})"
        );
    }
}

/// Spectral radius ρ of the HHT-α amplification matrix of ü + ω²u = 0 at Ω = ωΔt
/// (Hilber, Hughes & Taylor 1977): the map (u, Δt u̇, Δt² ü)_n → (…)_{n+1},
/// assembled here from the scheme's equations and solved for its eigenvalues.
fn hht_spectral_radius(alpha: f64, omega_dt: f64) -> f64 {
    let (beta, gamma) = ((1.0 - alpha).powi(2) / 4.0, (1.0 - 2.0 * alpha) / 2.0);
    let w2 = omega_dt * omega_dt;
    // Unknowns scaled by Δt: x = u, y = Δt v, z = Δt² a.
    // z1 (1 + (1+α)β w2) = −(1+α) w2 (x + y + (½−β) z) + α w2 x
    let d = 1.0 + (1.0 + alpha) * beta * w2;
    let zx = (-(1.0 + alpha) * w2 + alpha * w2) / d;
    let zy = -(1.0 + alpha) * w2 / d;
    let zz = -(1.0 + alpha) * w2 * (0.5 - beta) / d;
    let row_z = [zx, zy, zz];
    let row_x = [1.0 + beta * zx, 1.0 + beta * zy, 0.5 - beta + beta * zz];
    let row_y = [gamma * zx, 1.0 + gamma * zy, 1.0 - gamma + gamma * zz];
    let a = nalgebra::Matrix3::from_rows(&[row_x.into(), row_y.into(), row_z.into()]);
    a.complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// Reference: the HHT-α spectral radius (above). With α = −0.1 a pure
/// high-frequency mode (x1 = −x2, equal masses and springs, Ω_h ≈ 1) loses energy
/// per step as ρ², while with α = 0 it keeps it. Tolerance: the regression slope of
/// ln E against the step index equals 2 ln ρ within 3 %.
#[test]
fn hht_alpha_damps_the_high_mode_as_its_spectral_radius_predicts() {
    let osc = Oscillator {
        m: [1.0, 1.0],
        k: [1.0, 1.0],
        kc: 5000.0,
        initial: [1.0, 0.0, -1.0, 0.0],
    };
    let (w, _) = osc.modes();
    let dt = 0.01;
    let dir = tempfile::tempdir().unwrap();
    for alpha in [-0.1, 0.0] {
        let case = write_case(
            dir.path(),
            &format!("a{alpha}.toml"),
            &oscillator_case(&osc, dt, 4.0, alpha, STRICT_COUPLING),
        );
        let (_, rows) = run_ok(&case, &dir.path().join(format!("o{alpha}")), "in-process");
        // Energy of the antisymmetric mode q = (x1 − x2)/2.
        let e: Vec<f64> = rows
            .iter()
            .map(|r| 0.5 * (((r[2] - r[4]) / 2.0).powi(2) + (w[1] * (r[1] - r[3]) / 2.0).powi(2)))
            .collect();
        let (n, sx, sy) = (
            e.len() as f64,
            (0..e.len()).map(|i| i as f64).sum::<f64>(),
            e.iter().map(|v| v.ln()).sum::<f64>(),
        );
        let sxx: f64 = (0..e.len()).map(|i| (i as f64).powi(2)).sum();
        let sxy: f64 = e.iter().enumerate().map(|(i, v)| i as f64 * v.ln()).sum();
        let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        let rho = hht_spectral_radius(alpha, w[1] * dt);
        if alpha == 0.0 {
            assert!((rho - 1.0).abs() < 1e-12, "trapezoidal ρ = {rho}");
            assert!(
                slope.abs() < 1e-6,
                "α = 0 must not dissipate: slope {slope:e}"
            );
        } else {
            let want = 2.0 * rho.ln();
            eprintln!(
                "α = {alpha}: Ω_h = {:.3}, ρ = {rho:.6}, slope {slope:.6e}, 2 ln ρ = {want:.6e}",
                w[1] * dt
            );
            assert!(want < -1e-3, "the test must see real damping (ρ = {rho})");
            assert!(
                ((slope - want) / want).abs() < 0.03,
                "slope {slope:e}, 2 ln ρ = {want:e} (ρ = {rho})"
            );
        }
    }
}

/// Reference: the node contract — an `Advance` is a pure function of the
/// committed state and its inputs. Every exchange of a spawned run, recorded
/// with `--record`, replayed against fresh nodes in this process, gives the
/// recorded replies bit for bit (handshake, configuration, initialization,
/// every iteration of every step, commit).
#[test]
fn recorded_exchanges_replay_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let case = write_case(
        dir.path(),
        "c.toml",
        &oscillator_case(&OSC, 0.001, 0.2, -0.1, STRICT_COUPLING),
    );
    let rec = dir.path().join("exchanges");
    run_case_ok(
        &case,
        &dir.path().join("out"),
        &["--record", rec.to_str().unwrap()],
    );
    let (nodes, exchanges) = replay_recordings_exactly(&rec);
    assert_eq!(nodes, 2);
    assert!(exchanges > 2 * 200, "{exchanges} exchanges");
}

/// The shipped case's comment offers the parallel-implicit scheme with
/// IQN-ILS: taken at its word (only those two lines changed), it runs to the
/// end. With Aitken instead (the scheme's default acceleration) a step stalls
/// (Aitken's one relaxation factor cannot damp the ± eigenvalue pair of the
/// Jacobi iteration) and the error says what to use.
#[test]
fn the_shipped_oscillator_case_runs_parallel_implicit_as_its_comment_says() {
    let shipped = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/two-mass-oscillator.toml"),
    )
    .unwrap();
    let advice = "acceleration = { kind = \"iqn-ils\", initial_relaxation = 0.5 }";
    assert!(shipped.contains(advice), "the comment names {advice}");
    let aitken = "acceleration = { kind = \"aitken\", initial_relaxation = 0.5 }";
    let parallel = shipped.replacen(
        "scheme = \"serial-implicit\"",
        "scheme = \"parallel-implicit\"",
        1,
    );
    assert!(parallel.contains(aitken));
    let dir = tempfile::tempdir().unwrap();
    let case = write_case(
        dir.path(),
        "parallel.toml",
        &parallel.replacen(aitken, advice, 1),
    );
    let (_, rows) = run_ok(&case, &dir.path().join("iqn"), "in-process");
    assert_eq!(rows.len(), 5001, "5 s of 1 ms steps and t = 0");
    let stalls = write_case(dir.path(), "aitken.toml", &parallel);
    let out = railbridge_tests::run_case(
        &stalls,
        &dir.path().join("aitken"),
        &["--placement", "in-process"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("did not converge") && err.contains("iqn-ils"),
        "{err}"
    );
    assert_eq!(
        err.matches("t = ").count(),
        1,
        "the step and its time are named once: {err}"
    );
}

/// `on_max_iterations = "warn"` on a case whose every step stops short: the
/// first ten are logged, the rest only counted — summary.json has all of them,
/// one per step after t = 0 (not one more), and stderr stays a few lines.
#[test]
fn unconverged_steps_are_counted_not_logged_one_by_one() {
    let dir = tempfile::tempdir().unwrap();
    let coupling = STRICT_COUPLING.replace("max_iterations = 100", "max_iterations = 1")
        + "\non_max_iterations = \"warn\"";
    let case = write_case(
        dir.path(),
        "warn.toml",
        &oscillator_case(&OSC, 0.001, 0.5, 0.0, &coupling),
    );
    let out = dir.path().join("out");
    let run = railbridge_tests::run_case(&case, &out, &["--placement", "in-process"]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert_eq!(err.matches("did not converge").count(), 10, "{err}");
    assert!(err.lines().count() <= 12, "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["steps_completed"], 500);
    assert_eq!(summary["steps_not_converged"], 500);
}

/// IQN-IMVJ keeps its inverse Jacobian from step to step. Reference: the
/// oscillator's coupling is linear, so the kept Jacobian is exact once a few
/// steps have spanned the coupling data, and every later step converges in
/// two iterations (one update) — fewer than Aitken's; the converged data is
/// the same fixed point, so the results equal Aitken's to the coupling
/// tolerance (1e-12 absolute on forces ~1 N: compared to 1e-9 m).
#[test]
fn iqn_imvj_converges_in_two_iterations_on_the_linear_oscillator() {
    let dir = tempfile::tempdir().unwrap();
    let imvj = STRICT_COUPLING.replace(
        "{ kind = \"aitken\", initial_relaxation = 0.5 }",
        "{ kind = \"iqn-imvj\", initial_relaxation = 0.5 }",
    );
    assert_ne!(imvj, STRICT_COUPLING);
    let mut runs = Vec::new();
    for (name, coupling) in [("aitken", STRICT_COUPLING), ("imvj", imvj.as_str())] {
        let case = write_case(
            dir.path(),
            &format!("{name}.toml"),
            &oscillator_case(&OSC, 0.001, 0.5, -0.05, coupling),
        );
        let out = dir.path().join(name);
        let (header, rows) = run_ok(&case, &out, "in-process");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        runs.push((header, rows, summary));
    }
    let (header, aitken, s_aitken) = &runs[0];
    let (_, imvj, s_imvj) = &runs[1];
    let it = header.iter().position(|h| h == "iterations").unwrap();
    assert!(
        imvj[10..].iter().all(|r| r[it] <= 2.0),
        "every step after the first ten converges in two iterations"
    );
    let (mi, ma) = (
        s_imvj["iterations_mean"].as_f64().unwrap(),
        s_aitken["iterations_mean"].as_f64().unwrap(),
    );
    assert!(mi < ma, "IQN-IMVJ {mi} iterations per step, Aitken {ma}");
    let x1 = header.iter().position(|h| h == "x1").unwrap();
    for (a, b) in aitken.iter().zip(imvj) {
        assert!((a[x1] - b[x1]).abs() < 1e-9, "x1 {} vs {}", a[x1], b[x1]);
    }
}
