//! `schemas/WIRE.md` is enough to write a node: it states the schema version
//! of the code, and its Python node (§9), taken from the document as it is,
//! takes the place of our mass 2 in a run and gives the same numbers.

use railbridge_tests::{
    ExternalRun, Oscillator, STRICT_COUPLING, oscillator_case, python_env, run_case_ok,
};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

fn wire_md() -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../schemas/WIRE.md");
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The version in the title, the one §3 calls current, the byte examples'
/// first byte and the Python node's constant are all the code's
/// `SCHEMA_VERSION`.
#[test]
fn wire_md_states_the_schema_version_of_the_code() {
    let text = wire_md();
    let v = railbridge_schemas::SCHEMA_VERSION;
    let title = text.lines().next().unwrap();
    assert_eq!(
        title,
        format!("# railbridge wire protocol — schema version {v}")
    );
    assert!(
        text.contains(&format!("The current version is **{v}**.")),
        "§3 names the current version"
    );
    let examples = text
        .matches(&format!("{v:02X}                     schema version {v}"))
        .count();
    assert_eq!(examples, 7, "every byte example starts with version {v}");
    assert!(
        text.contains(&format!("SCHEMA_VERSION = {v}\n")),
        "the Python node's version"
    );
    for stale in (1..v).map(|old| format!("schema version {old}")) {
        assert!(!text.contains(&stale), "WIRE.md still speaks of {stale}");
    }
}

/// Reference: the Rust mass 2 (`example-oscillator-mass2`). The Python node of
/// WIRE.md §9 runs the same HHT-α arithmetic in the same order in IEEE double
/// precision, so the run with it external is byte-identical to the run with
/// ours spawned (tolerance: none).
#[test]
fn the_python_node_of_wire_md_takes_the_place_of_mass2() {
    let text = wire_md();
    let code = text
        .split("```python\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("a ```python block in WIRE.md");
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("mass2.py");
    std::fs::write(&script, code).unwrap();
    let python = python_env();
    let osc = Oscillator {
        m: [1.0, 2.0],
        k: [100.0, 200.0],
        kc: 50.0,
        initial: [0.01, 0.0, 0.0, 0.0],
    };
    let case = dir.path().join("case.toml");
    std::fs::write(
        &case,
        oscillator_case(&osc, 0.001, 0.5, -0.1, STRICT_COUPLING),
    )
    .unwrap();
    let reference = dir.path().join("rust");
    run_case_ok(&case, &reference, &["--placement", "spawned"]);
    let out = dir.path().join("python");
    let run = ExternalRun::start(&case, &out, &["--external", "mass2"]);
    let commands = run.commands(1, Duration::from_secs(30));
    assert_eq!(commands[0][0], "example-oscillator-mass2");
    let mut node = Command::new(&python)
        .arg(&script)
        .args(&commands[0][1..])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (status, log, waited) = run.wait(Duration::from_secs(120));
    let node_out = {
        let _ = node.kill();
        node.wait_with_output().unwrap()
    };
    assert!(
        status.success(),
        "run with the Python mass 2 failed:\n{log}\nnode: {}",
        String::from_utf8_lossy(&node_out.stderr)
    );
    eprintln!("the run with the Python mass 2 took {waited:?}");
    let a = std::fs::read_to_string(reference.join("timeseries.csv")).unwrap();
    let b = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert_eq!(a.lines().count(), 502, "a header and 501 rows");
    assert!(a == b, "the Python node's run differs from the Rust node's");
}
