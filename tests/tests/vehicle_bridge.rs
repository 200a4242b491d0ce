//! End-to-end: the vehicle–bridge problem — the Manchester vehicle (vehicle
//! node), an FE bridge (bridge node) and the S1002/UIC60 contact (contact
//! node) coupled by the `railbridge` binary over zenoh.
//!
//! The bridge of these tests is a simply supported 30 m span (the six-span
//! viaduct's eigen solve would dominate a debug-build test), so that an
//! independent closed-form reference exists: the modal solution of eq. (6)
//! for moving constant axle loads.

use railbridge_schemas::railway::monitor::Monitor;
use railbridge_tests::column;
use railbridge_tests::span30::*;
use railbridge_tests::{ExternalRun, railbridge_bin, replay_recordings_exactly, run_case_ok};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// Manchester vehicle: car body, two bogies and four wheelsets (cases/vehicles/manchester.toml).
const VEHICLE_MASS_KG: f64 = 32_000.0 + 2.0 * 2_615.0 + 4.0 * 1_813.0;
/// Wheelset x in vehicle coordinates (cases/vehicles/manchester.toml).
const WHEELSET_X_M: [f64; 4] = [10.78, 8.22, -8.22, -10.78];
const SPEED_M_S: f64 = 100.0 / 3.6;

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases")
}

/// A vehicle–bridge case: the vehicle's origin at `start_x_m` at t = 0.
fn case(dir: &Path, start_x_m: f64, end_time_s: f64, placement: &str) -> PathBuf {
    std::fs::write(dir.join("bridge.toml"), bridge_file()).unwrap();
    let cases = cases_dir();
    let text = format!(
        r#"[run]
problem = "vehicle-bridge"
time_step_s = 0.001
end_time_s = {end_time_s:?}
alpha = -0.05

[coupling]
scheme = "serial-implicit"
max_iterations = 40
relative_tolerance = 1e-5
absolute_tolerance = 1.0
convergence = "any"
acceleration = {{ kind = "iqn-ils", initial_relaxation = 0.5, reuse_steps = 8 }}

[placement]
mode = "{placement}"

[vehicle]
file = "{vehicle}"
speed_m_s = {SPEED_M_S:?}
start_x_m = {start_x_m:?}

[bridge]
file = "bridge.toml"
integration = {{ method = "modal", modes = 12 }}
monitor_stations_m = [{mid:?}]

[contact]
grid = {{ strips = 20, elements = 20 }}

[contact.profiles]
wheel = "{wheel}"
rail = "{rail}"
rail_cant_rad = 0.0
gauge_mm = 1435.0
flange_back_mm = 1360.0
wheel_radius_mm = 460.0
flange_back_position_mm = -70.0

[contact.material]
shear_modulus_pa = 82.0e9
poisson_ratio = 0.28
friction = 0.3
"#,
        vehicle = cases.join("vehicles/manchester.toml").display(),
        wheel = cases.join("profiles/MBench_S1002_v3.prw").display(),
        rail = cases.join("profiles/MBench_UIC60_v3.prr").display(),
        mid = SPAN_M / 2.0,
    );
    let p = dir.join(format!("case-{placement}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// Reference: determinism of the protocol (DESIGN.md, "in-process and
/// distributed give the same numbers"). The vehicle's front wheelset enters
/// the deck during the run, so all three nodes do real work. Tolerance: none —
/// the files are compared byte for byte.
#[test]
fn spawned_and_in_process_vehicle_bridge_runs_are_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    // Front wheelset at x = -0.5 m at t = 0: on the deck after 18 ms.
    let start = -0.5 - WHEELSET_X_M[0];
    let c = case(dir.path(), start, 0.06, "in-process");
    let a = dir.path().join("spawned");
    let b = dir.path().join("in-process");
    run_case_ok(&c, &a, &["--placement", "spawned"]);
    let (header, rows) = run_case_ok(&c, &b, &["--placement", "in-process"]);
    let ta = std::fs::read(a.join("timeseries.csv")).unwrap();
    let tb = std::fs::read(b.join("timeseries.csv")).unwrap();
    assert!(ta == tb, "spawned and in-process timeseries.csv differ");
    // In-process nodes on the orchestrator's session (the default) answer
    // inside zenoh's delivery callback; with their own sessions they talk
    // over loopback TCP: the same numbers again.
    let shared = dir.path().join("case-own.toml");
    let text = std::fs::read_to_string(&c).unwrap().replace(
        "mode = \"in-process\"",
        "mode = \"in-process\"\nin_process_session = \"own\"",
    );
    std::fs::write(&shared, text).unwrap();
    let s = dir.path().join("shared");
    run_case_ok(&shared, &s, &[]);
    let ts = std::fs::read(s.join("timeseries.csv")).unwrap();
    assert!(
        ta == ts,
        "spawned and in-process (own sessions) timeseries.csv differ"
    );
    // Served by the orchestrator itself (no zenoh, no encoding): the same
    // numbers again.
    let direct = dir.path().join("case-direct.toml");
    let text = std::fs::read_to_string(&c).unwrap().replace(
        "mode = \"in-process\"",
        "mode = \"in-process\"\nin_process_session = \"direct\"",
    );
    std::fs::write(&direct, text).unwrap();
    let d = dir.path().join("direct");
    run_case_ok(&direct, &d, &[]);
    let td = std::fs::read(d.join("timeseries.csv")).unwrap();
    assert!(
        ta == td,
        "spawned and in-process (direct) timeseries.csv differ"
    );
    let uz = column(&header, &format!("deck_uz_m@{}", SPAN_M / 2.0));
    assert!(
        rows.last().unwrap()[uz] < -1e-7,
        "the deck deflects under the first wheelset: {}",
        rows.last().unwrap()[uz]
    );
    // Every column the three nodes declare is a monitor of the railway
    // schema (what `railbridge plot` reads); only the orchestrator's own
    // columns are not.
    for h in &header {
        if !["t", "iterations", "residual"].contains(&h.as_str()) {
            assert!(
                Monitor::parse(h).is_some(),
                "column `{h}` is not in the monitor schema"
            );
        }
    }
}

/// Reference: the node contract — every node's `Advance` is a pure function
/// of its committed state and inputs. The exchanges of a spawned vehicle–bridge
/// run (`--record`), replayed against fresh vehicle, bridge and contact nodes
/// in this process, give the recorded replies bit for bit.
#[test]
fn recorded_vehicle_bridge_exchanges_replay_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let start = -0.5 - WHEELSET_X_M[0];
    let c = case(dir.path(), start, 0.04, "spawned");
    let rec = dir.path().join("exchanges");
    run_case_ok(
        &c,
        &dir.path().join("out"),
        &["--record", rec.to_str().unwrap()],
    );
    let (nodes, exchanges) = replay_recordings_exactly(&rec);
    assert_eq!(nodes, 3);
    assert!(exchanges > 3 * 40, "{exchanges} exchanges");
}

/// The thin node binary `name` of this build (beside `railbridge`).
fn node_bin(name: &str) -> PathBuf {
    let bin = railbridge_bin().with_file_name(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(
        bin.exists(),
        "{} not found: the workspace build makes it (tests enable feature `serve`)",
        bin.display()
    );
    bin
}

/// Reference: determinism across placements again, now with the three nodes
/// started by hand from the commands an external run prints, as the thin
/// binaries `railbridge-vehicle-node`, `railbridge-bridge-node` and
/// `railbridge-contact-node` (what a user does on other machines). Tolerance:
/// byte-identical `timeseries.csv` against the in-process run.
#[test]
fn thin_node_binaries_serve_an_external_run_identically() {
    let dir = tempfile::tempdir().unwrap();
    let start = -0.5 - WHEELSET_X_M[0];
    let c = case(dir.path(), start, 0.04, "in-process");
    let reference = dir.path().join("in-process");
    run_case_ok(&c, &reference, &[]);
    let out = dir.path().join("external");
    let run = ExternalRun::start(&c, &out, &["--placement", "external"]);
    let nodes: Vec<_> = run
        .commands(3, Duration::from_secs(60))
        .into_iter()
        .map(|words| {
            Command::new(node_bin(&format!("railbridge-{}-node", words[0])))
                .args(&words[1..])
                .spawn()
                .unwrap()
        })
        .collect();
    let (status, log, _) = run.wait(Duration::from_secs(300));
    for mut n in nodes {
        assert!(n.wait().unwrap().success(), "a node binary failed");
    }
    assert!(status.success(), "external run failed:\n{log}");
    let a = std::fs::read(reference.join("timeseries.csv")).unwrap();
    let b = std::fs::read(out.join("timeseries.csv")).unwrap();
    assert!(
        a == b,
        "external (thin binaries) and in-process timeseries.csv differ"
    );
}

/// Reference: statics by hand — the symmetric Manchester vehicle's eight
/// wheels each carry m g / 8 (within 0.1 %), and on a
/// straight rigid track it must stay there: the run starts in equilibrium
/// (the orchestrator places the wheelsets at the Hertz static height). The
/// vehicle runs 200 m before the bridge (rigid track). Tolerances: wheel loads
/// within 0.1 % of m g / 8 at every step; the lateral forces of a wheelset
/// cancel to 1 N; no lateral motion (1e-9 m); car-body vertical acceleration
/// below 1e-3 m/s².
#[test]
fn a_vehicle_on_rigid_track_stays_in_static_equilibrium() {
    let dir = tempfile::tempdir().unwrap();
    let c = case(dir.path(), -200.0, 0.3, "in-process");
    let (header, rows) = run_case_ok(&c, &dir.path().join("out"), &[]);
    let q_ref = VEHICLE_MASS_KG * 9.81 / 8.0;
    let az = column(&header, "carbody_az_m_s2");
    for w in 1..=4 {
        let ql = column(&header, &format!("ws{w}_left_q_n"));
        let qr = column(&header, &format!("ws{w}_right_q_n"));
        let yl = column(&header, &format!("ws{w}_left_y_n"));
        let yr = column(&header, &format!("ws{w}_right_y_n"));
        let y = column(&header, &format!("ws{w}_y_m"));
        for row in &rows {
            for q in [row[ql], row[qr]] {
                assert!(
                    (q - q_ref).abs() <= 1e-3 * q_ref,
                    "t = {}: wheel load {q} N against m g / 8 = {q_ref} N",
                    row[0]
                );
            }
            assert!((row[yl] + row[yr]).abs() < 1.0, "lateral forces cancel");
            assert!(row[y].abs() < 1e-9, "no lateral motion: {}", row[y]);
            assert!(row[az].abs() < 1e-3, "car body at rest: {}", row[az]);
        }
    }
    // The running-safety assessment of the same run: at rest in equilibrium
    // nothing is near a limit; its inputs are the run's (Q₀ = m g / 8, the
    // steepest contact angle of the S1002 flange on the 1:40 UIC60 near 70°).
    let out = dir.path().join("out");
    let o = std::process::Command::new(railbridge_bin())
        .args(["safety", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("running_safety.json")).unwrap())
            .unwrap();
    let f = |path: &[&str]| {
        path.iter()
            .fold(&a, |v, k| &v[*k])
            .as_f64()
            .unwrap_or_else(|| panic!("{path:?} in {a}"))
    };
    let q0 = f(&["inputs", "static_wheel_load_n"]);
    assert!((q0 - q_ref).abs() <= 1e-3 * q_ref, "{q0}");
    assert!((f(&["inputs", "axle_load_n"]) - 2.0 * q0).abs() < 1e-6);
    let gamma = f(&["inputs", "flange_angle_rad"]).to_degrees();
    eprintln!("flange angle of the S1002/UIC60 pair: {gamma:.2}°");
    assert!((60.0..80.0).contains(&gamma), "{gamma}°");
    assert!(f(&["wheel_unloading", "max"]).abs() < 1e-3);
    // Each wheel leans on its coned tread: Y/Q at rest is about the tangent
    // of the tread's contact angle (a few hundredths); the pair cancels in ΣY.
    let yq = f(&["y_over_q_2m", "max"]);
    eprintln!("Y/Q at rest {yq:.4}");
    assert!(yq > 0.0 && yq < 0.1, "{yq}");
    assert!(f(&["sum_y_2m_n", "max"]) < 1.0);
    assert_eq!(a["passed"], true);
    assert_eq!(f(&["flange_contact_s", "max"]), 0.0);
    // The run made the same assessment at its end, in summary.json.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["running_safety"], a);
}

/// Reference: the definition of the rigid track (`[bridge] rigid_track = true`,
/// the seed paper's Figure 9 comparison, "no structure"): it must give exactly
/// what the same vehicle does when the bridge is out of its reach (the same
/// deck moved 1 km down the line), since off the deck the track is rigid
/// ground. The vehicle is the gust vehicle of the paper's case with its gust
/// triggered early (last wheelset past x = -25 m, at t ≈ 28 ms), so the car
/// body really moves, and its front wheelsets run onto the deck. Tolerance:
/// byte-identical `timeseries.csv`; the flexible deck in place gives other
/// wheel loads (the check bites).
#[test]
fn a_rigid_track_equals_a_bridge_out_of_reach() {
    let dir = tempfile::tempdir().unwrap();
    let cases = cases_dir();
    let gust = std::fs::read_to_string(cases.join("vehicles/manchester-gust.toml"))
        .unwrap()
        .replace(
            "start_when_last_wheelset_passes_x_m = 0.0",
            "start_when_last_wheelset_passes_x_m = -25.0",
        );
    assert!(gust.contains("= -25.0"), "the gust trigger was moved");
    std::fs::write(dir.path().join("gust.toml"), gust).unwrap();
    // Front wheelset 4.2 m before the deck at t = 0: on it after 0.15 s.
    let start = -15.0;
    let flexible = std::fs::read_to_string(case(dir.path(), start, 0.25, "in-process"))
        .unwrap()
        .replace(
            &cases.join("vehicles/manchester.toml").display().to_string(),
            "gust.toml",
        );
    assert!(flexible.contains("file = \"gust.toml\""));
    let write = |name: &str, text: String| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    std::fs::write(
        dir.path().join("far.toml"),
        bridge_file().replace("[deck]\n", "[deck]\norigin_m = [1000.0, 0.0, 0.0]\n"),
    )
    .unwrap();
    let rigid = write(
        "rigid.toml",
        flexible.replace("[bridge]\n", "[bridge]\nrigid_track = true\n"),
    );
    let far = write(
        "far-case.toml",
        flexible.replace("file = \"bridge.toml\"", "file = \"far.toml\""),
    );
    let flexible = write("flexible.toml", flexible);
    let (header, rows) = run_case_ok(&rigid, &dir.path().join("rigid"), &[]);
    run_case_ok(&far, &dir.path().join("far"), &[]);
    let (_, flex_rows) = run_case_ok(&flexible, &dir.path().join("flexible"), &[]);
    let a = std::fs::read(dir.path().join("rigid/timeseries.csv")).unwrap();
    let b = std::fs::read(dir.path().join("far/timeseries.csv")).unwrap();
    assert!(
        a == b,
        "rigid track and a bridge out of reach give different timeseries.csv"
    );
    let y = column(&header, "carbody_y_m");
    let peak_y = rows.iter().fold(0.0f64, |m, r| m.max(r[y].abs()));
    assert!(peak_y > 1e-3, "the gust moves the car body: {peak_y} m");
    let loaded = column(&header, "bridge_loaded_wheels");
    assert!(rows.iter().all(|r| r[loaded] == 0.0));
    assert!(
        flex_rows.last().unwrap()[loaded] > 0.0,
        "the front wheelsets are on the flexible deck at the end"
    );
    let q = column(&header, "ws1_left_q_n");
    let dq = rows
        .iter()
        .zip(&flex_rows)
        .map(|(r, f)| (r[q] - f[q]).abs())
        .fold(0.0, f64::max);
    assert!(
        dq > 10.0,
        "the flexible deck changes the wheel loads: {dq} N"
    );

    // `railbridge plot` overlays the two runs (the paper's Figs. 9-11 layout):
    // one chart per quantity, each in SVG and PNG, the runs named in the legend.
    let figures = dir.path().join("figures");
    let o = Command::new(railbridge_bin())
        .arg("plot")
        .arg(dir.path().join("flexible"))
        .arg(dir.path().join("rigid"))
        .args([
            "--label",
            "flexible deck",
            "--label",
            "rigid track",
            "--out",
        ])
        .arg(&figures)
        .args(["--column", "ws1_left_q_n"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for stem in [
        "wheelset_lateral",
        "carbody_lateral",
        "carbody_lateral_acceleration",
        "wheel_lateral_forces",
        "wheel_vertical_forces",
        "derailment_ratio",
        "deck_vertical",
        "deck_lateral",
        "iterations",
        "column_ws1_left_q_n",
    ] {
        let svg = std::fs::read_to_string(figures.join(format!("{stem}.svg")))
            .unwrap_or_else(|e| panic!("{stem}.svg: {e}"));
        assert!(
            svg.contains("flexible deck") && svg.contains("rigid track"),
            "{stem}.svg names both runs"
        );
        let png = std::fs::metadata(figures.join(format!("{stem}.png"))).unwrap();
        assert!(png.len() > 1000, "{stem}.png is an image");
    }
}

/// Reference: the fixed point of a step does not depend on its first iterate,
/// so the linear predictor (`[coupling] predictor = "linear"`) must give the
/// constant predictor's results up to the coupling tolerance (relative 1e-5 on
/// the norm of the loads port: every wheel force within 1e-4 of the peak wheel
/// load Q, the car body within 1e-6 m) in fewer iterations — the contact points move V Δt = 28 mm a step,
/// which the linear predictor removes. The vehicle runs onto the deck.
#[test]
fn the_linear_predictor_gives_the_same_run_in_fewer_iterations() {
    let dir = tempfile::tempdir().unwrap();
    let constant = case(dir.path(), -12.0, 0.25, "in-process");
    let text = std::fs::read_to_string(&constant).unwrap();
    let linear = dir.path().join("linear.toml");
    std::fs::write(
        &linear,
        text.replace("[placement]\n", "predictor = \"linear\"\n\n[placement]\n"),
    )
    .unwrap();
    assert!(
        std::fs::read_to_string(&linear)
            .unwrap()
            .contains("predictor = \"linear\"")
    );
    let (header, a) = run_case_ok(&constant, &dir.path().join("constant"), &[]);
    let (_, b) = run_case_ok(&linear, &dir.path().join("linear"), &[]);
    assert_eq!(a.len(), b.len());
    let loaded = column(&header, "bridge_loaded_wheels");
    assert!(
        a.last().unwrap()[loaded] > 0.0,
        "the vehicle reaches the deck"
    );
    let its = column(&header, "iterations");
    let total = |rows: &[Vec<f64>]| rows.iter().map(|r| r[its]).sum::<f64>();
    let (ta, tb) = (total(&a), total(&b));
    assert!(tb < 0.8 * ta, "iterations: linear {tb}, constant {ta}");
    // The measure is on the whole port, whose norm the vertical loads set.
    let q = column(&header, "ws1_left_q_n");
    let q_peak = a.iter().fold(0.0f64, |m, r| m.max(r[q].abs()));
    for name in [
        "ws1_left_q_n",
        "ws1_left_y_n",
        "ws4_right_q_n",
        "ws4_right_y_n",
    ] {
        let c = column(&header, name);
        let d = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (r, s)| m.max((r[c] - s[c]).abs()));
        assert!(
            d <= 1e-4 * q_peak,
            "{name}: differs by {d} N (Q peak {q_peak} N)"
        );
    }
    let y = column(&header, "carbody_y_m");
    let d = a
        .iter()
        .zip(&b)
        .fold(0.0f64, |m, (r, s)| m.max((r[y] - s[y]).abs()));
    assert!(d <= 1e-6, "carbody_y_m differs by {d} m");
}

/// Midspan deflection of a simply supported span under moving constant loads
/// by modal superposition (eq. (6) of the seed paper with sine modes), written
/// independently of the bridge library: n modes, Newmark average
/// acceleration with a 0.05 ms step.
fn moving_load_midspan(loads: &[(f64, f64)], times: &[f64], modes: usize) -> Vec<f64> {
    let (l, m) = (SPAN_M, MASS_KG_PER_M);
    let w1 = 2.0 * std::f64::consts::PI * F1_HZ;
    let dt = 5e-5;
    let mut q = vec![0.0; modes];
    let mut v = vec![0.0; modes];
    let force = |t: f64, n: usize| -> f64 {
        loads
            .iter()
            .map(|&(x0, p)| {
                let x = x0 + SPEED_M_S * t;
                if (0.0..=l).contains(&x) {
                    -p * ((n as f64) * std::f64::consts::PI * x / l).sin()
                } else {
                    0.0
                }
            })
            .sum::<f64>()
            * 2.0
            / (m * l)
    };
    let omega = |n: usize| (n * n) as f64 * w1;
    let mut a: Vec<f64> = (0..modes).map(|i| force(0.0, i + 1)).collect();
    let mut out = Vec::with_capacity(times.len());
    let mut t = 0.0;
    let mut next = 0;
    while next < times.len() {
        while next < times.len() && times[next] <= t + 1e-12 {
            out.push(
                (0..modes)
                    .map(|i| q[i] * ((i + 1) as f64 * std::f64::consts::PI / 2.0).sin())
                    .sum(),
            );
            next += 1;
        }
        let t1 = t + dt;
        for i in 0..modes {
            let (w, c) = (omega(i + 1), 2.0 * ZETA * omega(i + 1));
            // Newmark γ = 1/2, β = 1/4 on q̈ + c q̇ + w² q = f.
            let lhs = 1.0 + c * dt / 2.0 + w * w * dt * dt / 4.0;
            let rhs = force(t1, i + 1)
                - c * (v[i] + dt / 2.0 * a[i])
                - w * w * (q[i] + dt * v[i] + dt * dt / 4.0 * a[i]);
            let a1 = rhs / lhs;
            q[i] += dt * v[i] + dt * dt / 4.0 * (a[i] + a1);
            v[i] += dt / 2.0 * (a[i] + a1);
            a[i] = a1;
        }
        t = t1;
    }
    out
}

/// Reference: the moving-load solution of the same span (eq. (6), sine modes,
/// independent code above) under the vehicle's static axle loads m g / 4 at
/// 100 km/h. The coupled model differs by the vehicle–bridge interaction,
/// which is small here: the unsprung mass (4 × 1.8 t) is 3 % of the span's
/// modal mass (225 t) and the speed parameter α = v / (2 f₁ L) = 0.09 is far
/// from resonance. Tolerance: the peak midspan deflection within 1 %, and the
/// whole history within 2 % of the peak (measured: +0.13 % and 0.31 %).
#[test]
fn a_crossing_matches_the_moving_load_solution_of_the_same_span() {
    let dir = tempfile::tempdir().unwrap();
    // Front wheelset 1 m before the deck at t = 0; the car body passes
    // midspan at t ≈ 1.03 s.
    let start = -1.0 - WHEELSET_X_M[0];
    let c = case(dir.path(), start, 1.2, "in-process");
    let (header, rows) = run_case_ok(&c, &dir.path().join("out"), &[]);
    let uz = column(&header, &format!("deck_uz_m@{}", SPAN_M / 2.0));
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let axle = VEHICLE_MASS_KG * 9.81 / 4.0;
    let loads: Vec<(f64, f64)> = WHEELSET_X_M.iter().map(|x| (start + x, axle)).collect();
    let reference = moving_load_midspan(&loads, &times, 5);
    let peak_ref = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let peak = rows.iter().fold(0.0f64, |m, r| m.max(r[uz].abs()));
    let worst = rows
        .iter()
        .zip(&reference)
        .map(|(r, u)| (r[uz] - u).abs())
        .fold(0.0, f64::max);
    println!(
        "midspan peak: coupled {peak:.6e} m, moving loads {peak_ref:.6e} m ({:+.2} %); worst difference {:.2} % of the peak",
        100.0 * (peak - peak_ref) / peak_ref,
        100.0 * worst / peak_ref
    );
    assert!(peak_ref > 5e-4, "the reference deflects: {peak_ref}");
    assert!(
        (peak - peak_ref).abs() <= 0.01 * peak_ref,
        "peak {peak} against {peak_ref}"
    );
    assert!(worst <= 0.02 * peak_ref, "history differs by {worst}");
}

/// Reference: the house rule on bad input — the file, the key, what was
/// expected, exit code 2, before any node starts.
#[test]
fn bad_vehicle_bridge_cases_name_the_key_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(case(dir.path(), -20.0, 0.1, "in-process")).unwrap();
    let cases: &[(&str, String, &str)] = &[
        (
            "missing section",
            good.replace("[bridge]\n", "[bridgee]\n"),
            "bridgee",
        ),
        (
            "unknown bridge key",
            good.replace("monitor_stations_m", "monitor_station_m"),
            "bridge.monitor_station_m",
        ),
        (
            "missing vehicle file",
            good.replace("vehicles/manchester.toml", "vehicles/nope.toml"),
            "vehicle.file",
        ),
        (
            "station off the deck",
            good.replace(
                &format!("monitor_stations_m = [{:?}]", SPAN_M / 2.0),
                "monitor_stations_m = [45.0]",
            ),
            "45",
        ),
        (
            "bad contact value",
            good.replace("friction = 0.3", "friction = -0.3"),
            "friction",
        ),
    ];
    for (what, text, needle) in cases {
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, text).unwrap();
        let o = Command::new(railbridge_bin())
            .args(["validate", p.to_str().unwrap()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(
            err.contains("bad.toml") && err.contains(needle),
            "{what}: `{needle}` not in: {err}"
        );
    }
}

/// The largest difference of the wheel forces between the case's run (IQN-ILS,
/// step by step) and the same run with `variant`, at the shipped coupling
/// tolerance and at one 100 times tighter, with the total coupling
/// iterations of both shipped runs (case, variant); both with the linear
/// predictor if `linear_predictor`. 0.3 s, the front wheelset entering the
/// deck.
fn against_the_case(variant: &[&str], linear_predictor: bool) -> (f64, f64, [f64; 2]) {
    let dir = tempfile::tempdir().unwrap();
    let mut c = case(dir.path(), -0.5 - WHEELSET_X_M[0], 0.3, "in-process");
    if linear_predictor {
        let linear = dir.path().join("case-linear.toml");
        let text = std::fs::read_to_string(&c).unwrap();
        std::fs::write(
            &linear,
            text.replace("[placement]\n", "predictor = \"linear\"\n\n[placement]\n"),
        )
        .unwrap();
        c = linear;
    }
    let forces = |out: &str, extra: &[&str]| {
        let (header, rows) = run_case_ok(&c, &dir.path().join(out), extra);
        let cols: Vec<usize> = (0..header.len())
            .filter(|&i| header[i].starts_with("ws") && header[i].ends_with("_n"))
            .collect();
        assert!(cols.len() >= 16, "{header:?}");
        let it = column(&header, "iterations");
        let iterations: f64 = rows.iter().map(|r| r[it]).sum();
        (cols, rows, iterations)
    };
    let max_diff = |a: &(Vec<usize>, Vec<Vec<f64>>, f64), b: &(Vec<usize>, Vec<Vec<f64>>, f64)| {
        assert_eq!(a.1.len(), b.1.len());
        a.1.iter()
            .zip(&b.1)
            .flat_map(|(x, y)| a.0.iter().map(move |&i| (x[i] - y[i]).abs()))
            .fold(0.0f64, f64::max)
    };
    let (case_run, variant_run) = (forces("case", &[]), forces("variant", variant));
    let shipped = max_diff(&case_run, &variant_run);
    let tight = [
        "--set",
        "coupling.relative_tolerance=1e-7",
        "--set",
        "coupling.absolute_tolerance=0.01",
    ];
    let tighter = max_diff(
        &forces("case-tight", &tight),
        &forces("variant-tight", &[&tight[..], variant].concat()),
    );
    (shipped, tighter, [case_run.2, variant_run.2])
}

/// Waveform iteration (`window_steps` = 3) against step by step. Reference:
/// both iterate to the same fixed point of every step, so they differ by no
/// more than the coupling tolerance lets the iterates differ. Measured
/// (0.3 s, the front wheelset entering the deck): at the shipped tolerance
/// (1e-5 relative — on the wheel loads' norm of ~230 kN, 2.3 N — or 1 N)
/// the wheel forces differ by at most 5.1 N (asserted: 10 N); with the
/// tolerance 100 times tighter, by 0.06 N (asserted: a twentieth of the first).
#[test]
fn a_time_window_converges_to_the_step_by_step_results() {
    let (shipped, tighter, _) = against_the_case(&["--set", "coupling.window_steps=3"], false);
    eprintln!(
        "wheel forces, window of 3 against step by step: {shipped:.3e} N shipped, {tighter:.3e} N tight"
    );
    assert!(shipped < 10.0, "{shipped} N at the shipped tolerance");
    assert!(
        tighter < shipped / 20.0,
        "{tighter} N at the tighter tolerance, {shipped} N at the shipped one"
    );
}

/// The Jacobian scheme (`acceleration = { kind = "jacobian" }`: Newton steps
/// with the contact's `load_jacobian`) against the case's IQN-ILS, both with
/// the linear predictor (with the constant one the contact points jump V Δt
/// at the first iteration, and the secant model of the vehicle and bridge
/// takes the deck's answer to that jump for an answer to the forces: no
/// fewer iterations than IQN-ILS; see the scheme's docs). Reference:
/// both iterate to the same fixed point of every step, so they differ by no
/// more than the coupling tolerance lets the iterates differ. Measured (0.3 s,
/// the front wheelset entering the deck): at the shipped tolerance the wheel
/// forces differ by at most 7.5 N (asserted: 10 N), with the tolerance 100
/// times tighter by 0.07 N (asserted: a twentieth of the first); the scheme
/// needs 670 coupling iterations, IQN-ILS 714 (asserted: fewer).
#[test]
fn the_jacobian_scheme_converges_to_the_case_results_in_fewer_iterations() {
    let (shipped, tighter, [ils, jacobian]) = against_the_case(
        &[
            "--set",
            "coupling.acceleration={ kind = \"jacobian\", initial_relaxation = 0.5 }",
        ],
        true,
    );
    eprintln!(
        "wheel forces, Jacobian scheme against IQN-ILS: {shipped:.3e} N shipped, {tighter:.3e} N tight; \
         iterations {jacobian} against {ils}"
    );
    assert!(shipped < 10.0, "{shipped} N at the shipped tolerance");
    assert!(
        tighter < shipped / 20.0,
        "{tighter} N at the tighter tolerance, {shipped} N at the shipped one"
    );
    assert!(
        jacobian < ils,
        "{jacobian} iterations against IQN-ILS's {ils}"
    );
}

/// The Jacobian scheme with the constant predictor works but gains nothing
/// (see the scheme's docs): `railbridge validate` (and `run`) say so on
/// stderr and still accept the case; with the linear predictor they say
/// nothing.
#[test]
fn the_jacobian_scheme_warns_of_the_constant_predictor() {
    let dir = tempfile::tempdir().unwrap();
    let c = case(dir.path(), -0.5 - WHEELSET_X_M[0], 0.01, "in-process");
    let validate = |predictor: &str| {
        let o = Command::new(railbridge_bin())
            .arg("validate")
            .arg(&c)
            .args([
                "--set",
                "coupling.acceleration={ kind = \"jacobian\", initial_relaxation = 0.5 }",
                "--set",
                &format!("coupling.predictor=\"{predictor}\""),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let constant = validate("constant");
    assert!(
        constant.contains("WARN") && constant.contains("predictor = \"linear\""),
        "{constant}"
    );
    let linear = validate("linear");
    assert!(!linear.contains("WARN"), "{linear}");
}
