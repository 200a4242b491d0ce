//! Results are never lost: `railbridge run` into a directory that holds an
//! earlier run's results refuses (exit 2, naming the directory and
//! `--force`) and leaves them as they were; with `--force` the new run
//! writes beside them and takes their place only once it has completed — a
//! new run that fails leaves the earlier results untouched.

use railbridge_tests::{OSC, STRICT_COUPLING, oscillator_case, run_case, run_case_ok};

#[test]
fn a_finished_run_is_kept_unless_force_and_replaced_only_by_a_completed_one() {
    let dir = tempfile::tempdir().unwrap();
    let case = |name: &str, end: f64, extra: &str| {
        let p = dir.path().join(format!("{name}.toml"));
        std::fs::write(
            &p,
            oscillator_case(&OSC, 0.001, end, 0.0, STRICT_COUPLING) + extra,
        )
        .unwrap();
        p
    };
    let first = case("first", 0.1, "");
    let second = case("second", 0.2, "");
    let out = dir.path().join("out");
    run_case_ok(&first, &out, &[]);
    let kept = std::fs::read(out.join("timeseries.csv")).unwrap();

    // Without --force: refused, nothing changed.
    let o = run_case(&second, &out, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&out.display().to_string()) && err.contains("--force"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("timeseries.csv")).unwrap(), kept);

    // With --force, a new run that fails (an external node that never
    // comes): the earlier results are untouched, the error says where the
    // new run's are.
    let failing = case(
        "failing",
        0.2,
        "\n[placement]\nexternal = [\"mass2\"]\nnode_timeout_s = 1.0\n",
    );
    let o = run_case(&failing, &out, &["--force"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("untouched"), "{err}");
    assert_eq!(std::fs::read(out.join("timeseries.csv")).unwrap(), kept);

    // With --force, a run that completes takes their place; nothing is left beside it
    // but the failed run's directory, which the error named.
    let (_, rows) = run_case_ok(&second, &out, &["--force"]);
    assert_eq!(rows.len(), 201, "the second run's steps 0..=200");
    let left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("out."))
        .collect();
    assert_eq!(left.len(), 1, "only the failed run's directory: {left:?}");
    assert!(left[0].starts_with("out.partial-"), "{left:?}");
}
