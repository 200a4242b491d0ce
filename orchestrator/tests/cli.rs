//! The `railbridge` command line on bad input: a clear message naming the
//! file, the key and what was expected, and exit code 2.

use std::path::Path;
use std::process::Command;

const GOOD: &str = include_str!("../../cases/two-mass-oscillator.toml");

/// `railbridge ARGS…`: the exit code (−1 for a signal), stdout and stderr.
fn railbridge(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_railbridge"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn validate(dir: &Path, text: &str) -> (i32, String) {
    let p = dir.join("case.toml");
    std::fs::write(&p, text).unwrap();
    let (code, _, err) = railbridge(&["validate", p.to_str().unwrap()]);
    (code, err)
}

#[test]
fn the_shipped_case_is_valid() {
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = validate(dir.path(), GOOD);
    assert_eq!(code, 0, "{err}");
}

/// The shipped vehicle–bridge cases (the README's main job and its
/// rigid-track companion) are valid: their files are found and every node
/// accepts its parameters.
#[test]
fn the_shipped_viaduct_cases_are_valid() {
    for name in [
        "viaduct-gust.toml",
        "viaduct-gust-rigid-track.toml",
        "viaduct-crosswind.toml",
        "viaduct-gust-flange.toml",
        "viaduct-gust-flange-rigid-track.toml",
    ] {
        let case = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../cases")
            .join(name);
        let o = Command::new(env!("CARGO_BIN_EXE_railbridge"))
            .args(["validate", case.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// The rigid-track companion differs from the paper's case only by
/// `bridge.rigid_track`, so the two runs compare the structure's effect alone.
#[test]
fn the_rigid_track_case_is_the_viaduct_case_without_the_structure() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases");
    let read = |name: &str| -> toml::Table {
        toml::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
    };
    let flexible = read("viaduct-gust.toml");
    let mut rigid = read("viaduct-gust-rigid-track.toml");
    let bridge = rigid["bridge"].as_table().cloned().unwrap();
    assert_eq!(bridge.get("rigid_track"), Some(&toml::Value::Boolean(true)));
    let mut bridge = bridge;
    bridge.remove("rigid_track");
    rigid.insert("bridge".into(), toml::Value::Table(bridge));
    assert_eq!(rigid, flexible);
}

/// The crosswind case differs from the paper's case only by its vehicle
/// file and the wind: the two runs compare the force-defined gust with the
/// aerodynamic model alone.
#[test]
fn the_crosswind_case_is_the_viaduct_case_with_a_wind() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases");
    let read = |name: &str| -> toml::Table {
        toml::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
    };
    let gust = read("viaduct-gust.toml");
    let mut wind = read("viaduct-crosswind.toml");
    let mut vehicle = wind["vehicle"].as_table().cloned().unwrap();
    assert!(vehicle.remove("crosswind").is_some());
    assert_eq!(
        vehicle.insert("file".into(), gust["vehicle"]["file"].clone()),
        Some(toml::Value::String(
            "vehicles/manchester-crosswind.toml".into()
        ))
    );
    wind.insert("vehicle".into(), toml::Value::Table(vehicle));
    assert_eq!(wind, gust);
}

/// The flange-contact pair is the paper's case and its rigid-track twin
/// with the gust scaled (the same scale in both), nothing else.
#[test]
fn the_flange_cases_are_the_viaduct_cases_with_a_stronger_gust() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases");
    let read = |name: &str| -> toml::Table {
        toml::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
    };
    let mut scales = Vec::new();
    for (flange, plain) in [
        ("viaduct-gust-flange.toml", "viaduct-gust.toml"),
        (
            "viaduct-gust-flange-rigid-track.toml",
            "viaduct-gust-rigid-track.toml",
        ),
    ] {
        let mut f = read(flange);
        let mut vehicle = f["vehicle"].as_table().cloned().unwrap();
        let scale = vehicle.remove("load_scale").expect("a load_scale");
        scales.push(scale["wind-gust"].as_float().unwrap());
        f.insert("vehicle".into(), toml::Value::Table(vehicle));
        assert_eq!(f, read(plain), "{flange}");
    }
    assert_eq!(scales[0], scales[1]);
    assert!(scales[0] > 1.0);
}

#[test]
fn malformed_cases_name_file_and_key_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, String, &str)] = &[
        (
            "unknown key",
            GOOD.replace("alpha = 0.0", "alpha = 0.0\nbeta = 0.3"),
            "beta",
        ),
        (
            "wrong type",
            GOOD.replace("time_step_s = 0.001", "time_step_s = \"small\""),
            "run.time_step_s",
        ),
        (
            "negative step",
            GOOD.replace("time_step_s = 0.001", "time_step_s = -0.001"),
            "run.time_step_s",
        ),
        (
            "alpha out of range",
            GOOD.replace("alpha = 0.0", "alpha = -0.5"),
            "run.alpha",
        ),
        (
            "no tolerance",
            GOOD.replace("absolute_tolerance = 1e-12", "")
                .replace("relative_tolerance = 1e-12", ""),
            "coupling",
        ),
        (
            "bad relaxation",
            GOOD.replace("initial_relaxation = 0.5", "initial_relaxation = 1.5"),
            "initial_relaxation",
        ),
        (
            "negative mass",
            GOOD.replace("mass1_kg = 1.0", "mass1_kg = -1.0"),
            "oscillator.mass1_kg",
        ),
        (
            "unknown scheme",
            GOOD.replace("\"serial-implicit\"", "\"sideways\""),
            "coupling.scheme",
        ),
        (
            "missing section",
            GOOD.split("[oscillator]").next().unwrap().to_string(),
            "oscillator",
        ),
        ("not TOML", "[run\nproblem = ".to_string(), "TOML"),
    ];
    for (what, text, key) in cases {
        let (code, err) = validate(dir.path(), text);
        assert_eq!(code, 2, "{what}: exit code {code}, stderr {err}");
        assert!(err.contains("case.toml"), "{what}: names the file: {err}");
        assert!(err.contains(key), "{what}: names `{key}`: {err}");
        assert!(!err.contains("panicked"), "{what}: {err}");
    }
}

#[test]
fn a_missing_case_file_exits_2() {
    let o = Command::new(env!("CARGO_BIN_EXE_railbridge"))
        .args(["validate", "/nonexistent/case.toml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/case.toml"));
}

/// `railbridge plot` on bad input: a directory without a run, a timeseries.csv
/// with a bad number (named by line and column), an unknown `--column` and more
/// labels than runs all exit 2 and name what is wrong.
#[test]
fn plot_on_bad_input_names_the_problem_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let plot = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_railbridge"))
            .arg("plot")
            .args(args)
            .output()
            .unwrap();
        (
            o.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let (code, err) = plot(&[empty.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("empty") && err.contains("timeseries.csv"),
        "{err}"
    );

    // A run directory holding only `timeseries.csv` with `csv`.
    let run_dir = |name: &str, csv: &str| {
        let d = dir.path().join(name);
        std::fs::create_dir(&d).unwrap();
        std::fs::write(d.join("timeseries.csv"), csv).unwrap();
        d
    };
    let bad = run_dir(
        "bad",
        "t,x1,iterations,residual\n0.0,1.0,1,0.0\n0.1,oops,2,0.0\n",
    );
    let (code, err) = plot(&[bad.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("line 3") && err.contains("`x1`") && err.contains("oops"),
        "{err}"
    );

    let good = run_dir(
        "good",
        "t,x1,x2,iterations,residual\n0.0,1.0,0.0,1,0.0\n0.1,0.5,0.2,2,0.0\n",
    );
    let g = good.to_str().unwrap();
    let (code, err) = plot(&[g, "--column", "nope"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`nope`") && err.contains("x1"), "{err}");
    let (code, err) = plot(&[g, "--label", "a", "--label", "b"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("2 labels for 1 runs"), "{err}");

    // And a good run without summary.json plots, labelled as such.
    let (code, err) = plot(&[g]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(good.join("figures/oscillator.svg")).unwrap();
    assert!(
        svg.contains("good (no summary)"),
        "the legend says the summary is missing"
    );
}

/// `railbridge validate` reads every kind of case file: each shipped file is
/// valid and says what it is, and a bad file of each kind exits 2 naming the
/// file and the key.
#[test]
fn validate_knows_every_kind_of_case_file() {
    let cases = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases");
    let dir = tempfile::tempdir().unwrap();
    let validate_file = |p: &Path| railbridge(&["validate", p.to_str().unwrap()]);
    // (shipped file, what it is, a change that breaks it, the key the error names)
    let kinds: &[(&str, &str, (&str, &str), &str)] = &[
        (
            "sweep-hslm-15m.toml",
            "a moving-load sweep case",
            ("span_m = 15.0", "span_m = -15.0"),
            "span_m",
        ),
        (
            "contact-table.toml",
            "a contact case",
            ("gauge_mm = 1435.0", "gauge_mm = \"wide\""),
            "profiles.gauge_mm",
        ),
        (
            "contact-patch.toml",
            "a contact case",
            ("friction = 0.3", "friction = -0.3"),
            "friction",
        ),
        (
            "bridges/six-span-viaduct.toml",
            "a bridge file",
            ("[deck]", "[deck]\nsurface = 1"),
            "surface",
        ),
        (
            "vehicles/manchester.toml",
            "a vehicle file",
            ("mass_kg = 32000.0", "mass_kg = -1.0"),
            "mass_kg",
        ),
    ];
    for (file, what, (from, to), key) in kinds {
        let shipped = cases.join(file);
        let (code, out, err) = validate_file(&shipped);
        assert_eq!(code, 0, "{file}: {err}");
        assert!(out.contains(what), "{file}: {out}");
        let text = std::fs::read_to_string(&shipped).unwrap();
        assert!(text.contains(from), "{file} holds `{from}`");
        // The copy names the profiles by their absolute paths.
        let bad = dir.path().join(format!(
            "bad-{}",
            shipped.file_name().unwrap().to_string_lossy()
        ));
        let profiles = format!("\"{}/profiles/", cases.display());
        std::fs::write(
            &bad,
            text.replacen(from, to, 1).replace("\"profiles/", &profiles),
        )
        .unwrap();
        let (code, _, err) = validate_file(&bad);
        assert_eq!(code, 2, "{file}: {err}");
        assert!(
            err.contains(bad.file_name().unwrap().to_str().unwrap()) && err.contains(key),
            "{file}: `{key}` not in: {err}"
        );
    }
    let unknown = dir.path().join("other.toml");
    std::fs::write(&unknown, "[something]\nx = 1\n").unwrap();
    let (code, _, err) = validate_file(&unknown);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not a case file railbridge knows"), "{err}");
}

/// The node command line (one definition for `railbridge node` and the thin
/// binaries) refuses an idle timeout that is not a positive number of seconds
/// up to 1e6 with exit 2 (and none below 1 ms, which would round to no wait),
/// instead of panicking or silently changing it.
#[test]
fn node_idle_timeouts_out_of_range_are_refused() {
    for bad in ["1e300", "nan", "-1", "0", "7e-216"] {
        let o = Command::new(env!("CARGO_BIN_EXE_railbridge"))
            .args([
                "node",
                "vehicle",
                "--run-id",
                "r",
                "--node-id",
                "n",
                "--connect",
                "tcp/127.0.0.1:1",
                "--idle-timeout-s",
                bad,
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(
            err.contains("idle-timeout-s") && !err.contains("panicked"),
            "{bad}: {err}"
        );
    }
}

/// `railbridge safety DIR` on what is not a vehicle–bridge run: no directory,
/// a summary without the running-safety inputs (an oscillator run), a
/// timeseries that is not one — each exits 2 naming the file and what is missing.
#[test]
fn safety_on_what_is_not_a_vehicle_run_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let safety = |d: &Path| {
        let (code, _, err) = railbridge(&["safety", d.to_str().unwrap()]);
        (code, err)
    };
    let (code, err) = safety(&dir.path().join("nowhere"));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("summary.json"), "{err}");
    std::fs::write(
        dir.path().join("summary.json"),
        r#"{"status": "completed"}"#,
    )
    .unwrap();
    let (code, err) = safety(dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("running_safety_inputs"), "{err}");
    std::fs::write(
        dir.path().join("summary.json"),
        r#"{"running_safety_inputs": {"speed_m_s": 2.0, "start_x_m": 0.0,
            "static_wheel_load_n": 5e4, "axle_load_n": 1e5, "friction": 0.3,
            "flange_angle_rad": 1.2, "left_onset_m": 0.005, "right_onset_m": -0.005}}"#,
    )
    .unwrap();
    std::fs::write(dir.path().join("timeseries.csv"), "t,x1\n0,1\n0.1,2\n").unwrap();
    let (code, err) = safety(dir.path());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("timeseries.csv") && err.contains("ws1_y_m"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

/// `railbridge bench scaling` on the paper's case, a few steps of each
/// variant: one table row per variant (the base, two cars, a window of two),
/// none failed, the train's case file removed afterwards; a bad bridge model
/// is refused before anything runs.
#[test]
fn bench_scaling_prints_one_row_per_variant() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/viaduct-gust.toml");
    let case = case.to_str().unwrap();
    let (code, out, err) = railbridge(&[
        "bench",
        "scaling",
        "--case",
        case,
        "--seconds",
        "0.004",
        "--cars",
        "1,2",
        "--bridge",
        "20",
        "--windows",
        "1,2",
    ]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| cars"))
        .collect();
    assert_eq!(rows.len(), 3, "{out}");
    assert!(rows.iter().all(|r| !r.contains("failed")), "{out}");
    assert!(
        rows[1].starts_with("| 2 | 20 modes | 1 |") && rows[2].starts_with("| 1 | 20 modes | 2 |"),
        "{out}"
    );
    let cases = Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases");
    let left: Vec<_> = std::fs::read_dir(&cases)
        .unwrap()
        .flatten()
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(".railbridge-bench")
        })
        .collect();
    assert!(left.is_empty(), "{left:?}");
    let (code, _, err) = railbridge(&["bench", "scaling", "--case", case, "--bridge", "many"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--bridge") && err.contains("many"), "{err}");
}
