//! End-to-end: `railbridge conformance` puts nodes through the node contract.
//! Our own nodes (the oscillator masses on the oscillator case, vehicle,
//! bridge and contact on the paper's viaduct case), started by hand from the
//! printed command, pass every check; deliberately wrong nodes fail, and the
//! failed check is named: another schema version (the `rogue-node` test
//! binary) fails the handshake, a node that does not roll back (the
//! `forgetful-node` test binary) fails the rollback check.

use railbridge_tests::railbridge_bin;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn cases() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases")
}

/// Runs `railbridge conformance KIND --case CASE`, starts the node under test
/// with `node` (a program and its leading arguments) plus the printed
/// arguments, and returns the exit code and the printed check lines.
fn conformance(kind: &str, case: &Path, node: &[&str]) -> (Option<i32>, Vec<String>, String) {
    let mut c = Command::new(railbridge_bin())
        .args(["conformance", kind, "--case", case.to_str().unwrap()])
        .args(["--timeout-s", "30"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = BufReader::new(c.stdout.take().unwrap());
    let stderr = c.stderr.take().unwrap();
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        for l in BufReader::new(stderr).lines().map_while(Result::ok) {
            s.push_str(&l);
            s.push('\n');
        }
        s
    });
    let mut lines = Vec::new();
    let mut started = None;
    for line in stdout.lines().map_while(Result::ok) {
        if started.is_none() && line.starts_with("railbridge node ") {
            let args: Vec<&str> = line.split_whitespace().skip(3).collect();
            started = Some(
                Command::new(node[0])
                    .args(&node[1..])
                    .args(args)
                    .stderr(Stdio::null())
                    .spawn()
                    .unwrap(),
            );
        } else {
            lines.push(line);
        }
    }
    let start = Instant::now();
    let status = loop {
        if let Some(s) = c.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "conformance hangs"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    if let Some(mut n) = started {
        let _ = n.kill();
        let _ = n.wait();
    }
    (status.code(), lines, err.join().unwrap())
}

/// The line of check `name`.
fn line<'a>(lines: &'a [String], name: &str) -> &'a str {
    lines
        .iter()
        .find(|l| l.split_whitespace().nth(1) == Some(name))
        .unwrap_or_else(|| panic!("no `{name}` line in {lines:?}"))
}

const CHECKS: [&str; 12] = [
    "handshake",
    "configure",
    "ports",
    "initialize",
    "advance",
    "rollback",
    "commit",
    "checkpoint",
    "bad",
    "window",
    "strangers",
    "shutdown",
];

#[test]
fn our_own_nodes_pass_every_check() {
    let bin = railbridge_bin();
    let bin = bin.to_str().unwrap();
    let oscillator = cases().join("two-mass-oscillator.toml");
    let viaduct = cases().join("viaduct-gust.toml");
    for (kind, case) in [
        ("example-oscillator-mass1", &oscillator),
        ("example-oscillator-mass2", &oscillator),
        ("vehicle", &viaduct),
        ("bridge", &viaduct),
        ("contact", &viaduct),
    ] {
        let (code, lines, err) = conformance(kind, case, &[bin, "node", kind]);
        assert_eq!(code, Some(0), "{kind}: {lines:#?}\n{err}");
        for c in CHECKS {
            assert!(line(&lines, c).starts_with("ok"), "{kind}: {lines:#?}");
        }
        assert!(
            line(&lines, "window").contains("one by one"),
            "{kind} serves time windows: {lines:#?}"
        );
    }
}

#[test]
fn a_node_of_another_schema_version_fails_the_handshake() {
    let case = cases().join("two-mass-oscillator.toml");
    let (code, lines, _) = conformance(
        "example-oscillator-mass1",
        &case,
        &[env!("CARGO_BIN_EXE_rogue-node")],
    );
    assert_eq!(code, Some(1), "{lines:#?}");
    let l = line(&lines, "handshake");
    assert!(l.starts_with("FAIL") && l.contains("schema version"), "{l}");
}

#[test]
fn a_node_that_does_not_roll_back_fails_the_rollback_check() {
    let case = cases().join("two-mass-oscillator.toml");
    let (code, lines, _) = conformance(
        "example-oscillator-mass1",
        &case,
        &[env!("CARGO_BIN_EXE_forgetful-node")],
    );
    assert_eq!(code, Some(1), "{lines:#?}");
    assert!(line(&lines, "handshake").starts_with("ok"), "{lines:#?}");
    assert!(line(&lines, "rollback").starts_with("FAIL"), "{lines:#?}");
}

/// The Python vehicle of `examples/python-vehicle/` (another language, the
/// same contract) passes every check on the paper's viaduct case.
#[test]
fn the_python_vehicle_passes_every_check() {
    let python = railbridge_tests::python_env();
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/python-vehicle/vehicle_node.py");
    let (code, lines, err) = conformance(
        "vehicle",
        &cases().join("viaduct-gust.toml"),
        &[python.to_str().unwrap(), script.to_str().unwrap()],
    );
    assert_eq!(code, Some(0), "{lines:#?}\n{err}");
    for c in CHECKS {
        assert!(line(&lines, c).starts_with("ok"), "{lines:#?}");
    }
    assert!(
        line(&lines, "window").contains("one by one"),
        "the Python vehicle serves time windows: {lines:#?}"
    );
}
