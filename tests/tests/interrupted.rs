//! Interrupted runs are recorded: SIGTERM or SIGINT (Ctrl-C) on `railbridge
//! run` stops the run at the end of the step in progress, shuts the nodes
//! down, writes `summary.json` with status `interrupted` and the last
//! committed step, prints one line and exits with 128 + the signal number.
//! Reference: the uninterrupted run, of which the interrupted
//! `timeseries.csv` must be a byte-for-byte prefix ending at that step.

use railbridge_tests::{
    OSC, STRICT_COUPLING, oscillator_case, pids_with, railbridge_bin, run_case_ok,
};
use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn rows(path: &std::path::Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

#[test]
fn sigterm_and_sigint_stop_the_run_after_a_step_and_record_it_as_interrupted() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case.toml");
    std::fs::write(
        &case,
        oscillator_case(&OSC, 0.001, 20.0, 0.0, STRICT_COUPLING),
    )
    .unwrap();
    // The reference: the first 2 s of the same case, uninterrupted.
    let short = dir.path().join("short.toml");
    std::fs::write(
        &short,
        oscillator_case(&OSC, 0.001, 2.0, 0.0, STRICT_COUPLING),
    )
    .unwrap();
    let full = dir.path().join("full");
    run_case_ok(&short, &full, &[]);
    let reference = std::fs::read(full.join("timeseries.csv")).unwrap();
    for (signal, name, code) in [
        (libc::SIGTERM, "SIGTERM", 143),
        (libc::SIGINT, "SIGINT", 130),
    ] {
        let out = dir.path().join(name);
        let mut child = Command::new(railbridge_bin())
            .args(["run", case.to_str().unwrap(), "--out"])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Rows are written as the run goes (flushed about once a second).
        let deadline = Instant::now() + Duration::from_secs(60);
        while rows(&out.join("timeseries.csv")) < 50 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        let run_id = serde_json::from_str::<serde_json::Value>(
            &std::fs::read_to_string(out.join("summary.json")).unwrap(),
        )
        .unwrap()["run_id"]
            .as_str()
            .unwrap()
            .to_string();
        // SAFETY: kill(2) on our own child's pid.
        assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
        let deadline = Instant::now() + Duration::from_secs(30);
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            assert!(Instant::now() < deadline, "{name}: the run did not stop");
            std::thread::sleep(Duration::from_millis(10));
        };
        let mut stderr = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut stderr)
            .unwrap();
        assert_eq!(status.code(), Some(code), "{name}: {stderr}");
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "{name}: one line on stderr: {stderr}");
        assert!(
            lines[0].contains(&format!("interrupted by {name} after step")),
            "{stderr}"
        );
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["status"], "interrupted", "{summary}");
        assert_eq!(summary["partial"], true, "{summary}");
        let step = summary["steps_completed"].as_u64().unwrap();
        assert!(
            step > 0 && step < 20_000,
            "{name}: stopped after step {step}"
        );
        assert!(
            lines[0].contains(&format!("after step {step} ")),
            "{stderr}"
        );
        let got = std::fs::read(out.join("timeseries.csv")).unwrap();
        assert_eq!(
            rows(&out.join("timeseries.csv")) as u64,
            step + 1,
            "{name}: the rows of steps 0..={step}"
        );
        if step < 2000 {
            assert!(
                reference.starts_with(&got),
                "{name}: the interrupted timeseries.csv is not a prefix of the uninterrupted one"
            );
        }
        assert!(
            pids_with(&[&run_id]).is_empty(),
            "{name}: node processes of run {run_id} are left"
        );
    }
}
