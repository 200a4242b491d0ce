//! TLS with mutual authentication (zenoh's TLS transport, WIRE.md §3b), with
//! certificates made in the test (`railbridge::tools::certs`, rcgen).
//! Reference: the same case over plain TCP, byte for byte (tolerance: none).
//! A node with a certificate of another CA, or with none, cannot join: the
//! orchestrator names it within `node_timeout_s` + 1 s.

use railbridge::tools::certs::TestCa;
use railbridge_schemas::link::TlsFiles;
use railbridge_tests::{
    ExternalRun, OSC, STRICT_COUPLING, oscillator_case, railbridge_bin, run_case_ok,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

const NODE_TIMEOUT_S: f64 = 3.0;

/// The oscillator case, over TLS when `tls` is given (the orchestrator's files).
fn case(dir: &Path, name: &str, tls: Option<&TlsFiles>) -> PathBuf {
    let mut text = oscillator_case(&OSC, 0.001, 0.3, 0.0, STRICT_COUPLING);
    text.push_str(&format!(
        "\n[placement]\nnode_timeout_s = {NODE_TIMEOUT_S:?}\n"
    ));
    if let Some(t) = tls {
        text.push_str(&format!(
            "listen = [\"tls/127.0.0.1:0\"]\n\n[placement.tls]\nca_file = {:?}\ncert_file = {:?}\nkey_file = {:?}\n",
            t.ca_file, t.cert_file, t.key_file
        ));
    }
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

/// The printed node command with its TLS files replaced by `tls` (or with no
/// TLS files at all).
fn with_tls(command: &[String], tls: Option<&TlsFiles>) -> Vec<String> {
    let mut out = Vec::new();
    let mut it = command.iter();
    while let Some(a) = it.next() {
        if a.starts_with("--tls-") {
            it.next();
        } else {
            out.push(a.clone());
        }
    }
    if let Some(t) = tls {
        for (flag, file) in [
            ("--tls-ca", &t.ca_file),
            ("--tls-cert", &t.cert_file),
            ("--tls-key", &t.key_file),
        ] {
            out.push(flag.into());
            out.push(file.display().to_string());
        }
    }
    out
}

/// Spawned nodes over TLS (they present the orchestrator's certificate) and an
/// external node with its own certificate of the same CA give the very bytes
/// of the plain-TCP run.
#[test]
fn the_right_certificate_joins_and_matches_plain_tcp() {
    let dir = tempfile::tempdir().unwrap();
    let ca = TestCa::new(dir.path(), "run").unwrap();
    let orchestrator = ca
        .issue("orchestrator", &["localhost", "127.0.0.1"])
        .unwrap();
    let node = ca.issue("mass2", &["localhost", "127.0.0.1"]).unwrap();
    let plain = case(dir.path(), "plain", None);
    run_case_ok(&plain, &dir.path().join("tcp"), &[]);
    let want = std::fs::read(dir.path().join("tcp/timeseries.csv")).unwrap();

    let tls = case(dir.path(), "tls", Some(&orchestrator));
    run_case_ok(&tls, &dir.path().join("tls-spawned"), &[]);
    let got = std::fs::read(dir.path().join("tls-spawned/timeseries.csv")).unwrap();
    assert!(got == want, "spawned over TLS differs from plain TCP");

    let out = dir.path().join("tls-external");
    let run = ExternalRun::start(&tls, &out, &["--external", "mass2"]);
    let command = run.commands(1, Duration::from_secs(20)).remove(0);
    assert!(
        command.iter().any(|a| a.starts_with("tls/127.0.0.1:")),
        "the printed endpoint is a tls/ one: {command:?}"
    );
    let child = Command::new(railbridge_bin())
        .arg("node")
        .args(with_tls(&command, Some(&node)))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (status, log, _) = run.wait(Duration::from_secs(60));
    let node_out = child.wait_with_output().unwrap();
    assert!(status.success(), "{log}");
    assert!(
        node_out.status.success(),
        "{}",
        String::from_utf8_lossy(&node_out.stderr)
    );
    let got = std::fs::read(out.join("timeseries.csv")).unwrap();
    assert!(
        got == want,
        "an external node over TLS differs from plain TCP"
    );
}

/// A node with a certificate of another CA, and one with no certificate,
/// cannot open a session with the orchestrator; the run fails within
/// `node_timeout_s` + 1 s naming the node, and no step is done.
#[test]
fn another_ca_or_no_certificate_cannot_join() {
    let dir = tempfile::tempdir().unwrap();
    let ca = TestCa::new(dir.path(), "run").unwrap();
    let orchestrator = ca
        .issue("orchestrator", &["localhost", "127.0.0.1"])
        .unwrap();
    let stranger_ca = TestCa::new(&dir.path().join("stranger"), "stranger").unwrap();
    let stranger = stranger_ca
        .issue("mass2", &["localhost", "127.0.0.1"])
        .unwrap();
    let tls = case(dir.path(), "tls", Some(&orchestrator));
    // The stranger trusts the run's CA (it knows the server) but presents a
    // certificate of its own CA; the other has no certificate at all.
    let foreign = TlsFiles {
        ca_file: orchestrator.ca_file.clone(),
        ..stranger
    };
    for (name, files) in [("another CA", Some(&foreign)), ("no certificate", None)] {
        let out = dir.path().join(name.replace(' ', "-"));
        let run = ExternalRun::start(&tls, &out, &["--external", "mass2"]);
        let command = run.commands(1, Duration::from_secs(20)).remove(0);
        let mut child = Command::new(railbridge_bin())
            .arg("node")
            .args(with_tls(&command, files))
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (status, log, waited) = run.wait(Duration::from_secs(60));
        let _ = child.kill();
        let node_out = child.wait_with_output().unwrap();
        assert_eq!(status.code(), Some(1), "{name}: {log}");
        assert!(
            waited.as_secs_f64() < NODE_TIMEOUT_S + 1.0,
            "{name}: gave up after {waited:?}, node_timeout_s is {NODE_TIMEOUT_S} s"
        );
        assert!(
            log.contains("external node `mass2` did not come"),
            "{name}: {log}"
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["steps_completed"], 0, "{name}: {summary}");
        eprintln!(
            "{name}: refused; the node said: {}",
            String::from_utf8_lossy(&node_out.stderr).trim()
        );
    }
}
