//! End-to-end: per-node placement — one node external (someone else starts
//! it from the printed command) while the others are spawned; an external
//! node that never comes; failures before the first step recorded in
//! `summary.json`.

use railbridge_tests::{
    ExternalRun, OSC, STRICT_COUPLING, oscillator_case, railbridge_bin, run_case, run_case_ok,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

fn case(dir: &Path, placement: &str) -> PathBuf {
    let p = dir.join("case.toml");
    let text = oscillator_case(&OSC, 0.001, 0.3, 0.0, STRICT_COUPLING)
        + &format!("\n[placement]\n{placement}\n");
    std::fs::write(&p, text).unwrap();
    p
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Reference: determinism across placements. One node external (started
/// from the printed command as `railbridge node …`), the other spawned:
/// `timeseries.csv` byte-identical to the all-spawned run. The case's
/// `placement.external` and `--external` do the same, and so does the other
/// node served directly in-process (`in_process_session = "direct"`).
#[test]
fn one_external_node_beside_spawned_ones_gives_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let plain = case(dir.path(), "mode = \"spawned\"");
    let reference = dir.path().join("spawned");
    run_case_ok(&plain, &reference, &[]);
    let want = std::fs::read(reference.join("timeseries.csv")).unwrap();
    let in_case = dir.path().join("in-case.toml");
    std::fs::write(
        &in_case,
        std::fs::read_to_string(&plain).unwrap().replace(
            "mode = \"spawned\"",
            "mode = \"spawned\"\nexternal = [\"mass2\"]",
        ),
    )
    .unwrap();
    // The other node served directly by the orchestrator (in-process,
    // no zenoh) while the external one is behind zenoh: the same again.
    let direct = dir.path().join("direct.toml");
    std::fs::write(
        &direct,
        std::fs::read_to_string(&plain).unwrap().replace(
            "mode = \"spawned\"",
            "mode = \"in-process\"\nin_process_session = \"direct\"\nexternal = [\"mass2\"]",
        ),
    )
    .unwrap();
    for (case, extra, name, placement) in [
        (&plain, vec!["--external", "mass2"], "flag", "spawned"),
        (&in_case, vec![], "case", "spawned"),
        (&direct, vec![], "direct", "in-process"),
    ] {
        let out = dir.path().join(name);
        let run = ExternalRun::start(case, &out, &extra);
        let commands = run.commands(1, Duration::from_secs(20));
        assert_eq!(commands[0][0], "example-oscillator-mass2", "{commands:?}");
        let mut node = Command::new(railbridge_bin())
            .arg("node")
            .args(&commands[0])
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let (status, log, _) = run.wait(Duration::from_secs(60));
        assert!(status.success(), "{name}: {log}");
        assert!(node.wait().unwrap().success());
        let got = std::fs::read(out.join("timeseries.csv")).unwrap();
        assert!(got == want, "{name}: external mass2 differs from spawned");
        let s = summary(&out);
        assert_eq!(
            s["placement"],
            format!("{placement} (external: mass2)"),
            "{s}"
        );
    }
}

/// An external node that never comes: the run fails (exit 1) within
/// `node_timeout_s` + 1 s, names the node, and `summary.json` says
/// `failed`, with no steps.
#[test]
fn an_external_node_that_never_comes_fails_in_time_and_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let c = case(dir.path(), "node_timeout_s = 2.0");
    let out = dir.path().join("out");
    let run = ExternalRun::start(&c, &out, &["--external", "mass2"]);
    let (status, log, waited) = run.wait(Duration::from_secs(30));
    assert_eq!(status.code(), Some(1), "{log}");
    assert!(
        waited < Duration::from_secs(3),
        "gave up after {waited:?}, node_timeout_s is 2 s"
    );
    assert!(log.contains("external node `mass2` did not come"), "{log}");
    let s = summary(&out);
    assert_eq!(s["status"], "failed", "{s}");
    assert_eq!(s["steps_completed"], 0, "{s}");
    assert!(s["error"].as_str().unwrap().contains("mass2"), "{s}");
}

/// A failure before the first step — here a node of the wrong kind behind an
/// external node's id, refused at the handshake — is recorded: exit 1, and
/// `summary.json` says `failed` with the error naming the node and the kinds.
#[test]
fn a_failure_before_the_first_step_is_recorded_in_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let c = case(dir.path(), "");
    let out = dir.path().join("out");
    let run = ExternalRun::start(&c, &out, &["--external", "mass2"]);
    let commands = run.commands(1, Duration::from_secs(20));
    // The printed command, but the wrong kind.
    let mut wrong = Command::new(railbridge_bin())
        .arg("node")
        .arg("example-oscillator-mass1")
        .args(&commands[0][1..])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (status, log, _) = run.wait(Duration::from_secs(30));
    let _ = wrong.kill();
    let _ = wrong.wait();
    assert_eq!(status.code(), Some(1), "{log}");
    let s = summary(&out);
    assert_eq!(s["status"], "failed", "{s}");
    assert_eq!(s["steps_completed"], 0, "{s}");
    let e = s["error"].as_str().unwrap();
    assert!(
        e.contains("mass2") && e.contains("example-oscillator-mass1"),
        "{e}"
    );
}

/// Reference: the house rule on bad input. An `--external` id or a
/// `placement.external` entry that is no node of the run exits 2 and lists
/// the nodes there are.
#[test]
fn an_unknown_external_node_is_refused_naming_the_nodes() {
    let dir = tempfile::tempdir().unwrap();
    let c = case(dir.path(), "");
    let o = run_case(&c, &dir.path().join("out"), &["--external", "vehicle"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--external") && err.contains("`vehicle`") && err.contains("mass1, mass2"),
        "{err}"
    );
    let bad = case(dir.path(), "external = [\"mass3\"]");
    let o = run_case(&bad, &dir.path().join("out2"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("case.toml") && err.contains("placement.external") && err.contains("mass3"),
        "{err}"
    );
}
