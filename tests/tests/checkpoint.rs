//! Checkpoint and restart: `railbridge run CASE --out DIR --checkpoint-every-s
//! T` and `railbridge run --resume DIR`. Reference: the uninterrupted run of
//! the same case, whose `timeseries.csv` the resumed one must equal byte for
//! byte, whatever the placement of each part.

use railbridge_tests::{
    ExternalRun, OSC, STRICT_COUPLING, oscillator_case, pids_with, railbridge_bin, run_case_ok,
    viaduct_case,
};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn rows(path: &Path) -> usize {
    std::fs::read_to_string(path.join("timeseries.csv"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

fn summary(out: &Path) -> serde_json::Value {
    let p = out.join("summary.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{e}")))
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Starts `railbridge ARGS`, waits until `out/timeseries.csv` holds more
/// than `after` rows, and kills it with SIGKILL (no handler runs). Returns the
/// rows on disk then.
fn kill_after_rows(args: &[&str], out: &Path, after: usize) -> usize {
    let mut child = Command::new(railbridge_bin())
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(300);
    while rows(out) <= after {
        assert!(Instant::now() < deadline, "no row {after} within 300 s");
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended by itself ({status}) before row {after}: kill earlier");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    rows(out)
}

/// `railbridge run --resume OUT --placement in-process`, which must
/// complete; the `timeseries.csv` it leaves.
fn resume_to_the_end(out: &Path) -> Vec<u8> {
    let o = Command::new(railbridge_bin())
        .args([
            "run",
            "--resume",
            out.to_str().unwrap(),
            "--placement",
            "in-process",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read(out.join("timeseries.csv")).unwrap()
}

/// Waits until no process of run `run_id` is left (the spawned nodes die
/// with their orchestrator), at most 10 s.
fn no_process_of(run_id: &str) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while !pids_with(&[run_id]).is_empty() {
        assert!(Instant::now() < deadline, "nodes of {run_id} left behind");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The paper's viaduct case (`cases/viaduct-gust.toml`, 0.3 s: 300 steps of
/// bridge, vehicle and contact, IQN-ILS reusing 8 steps' columns, a linear
/// predictor): killed with SIGKILL three times, at three different steps, and
/// resumed each time in another placement (spawned, in-process, spawned,
/// in-process). `timeseries.csv` is byte-identical to the uninterrupted run,
/// `summary.json` names the three steps resumed from and the completed run
/// removes its checkpoint.
#[test]
fn resume_after_sigkill_at_three_steps_of_the_viaduct_case_is_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let case = viaduct_case(dir.path(), 0.3);
    let full = dir.path().join("full");
    run_case_ok(&case, &full, &["--placement", "in-process"]);
    let reference = std::fs::read(full.join("timeseries.csv")).unwrap();
    let out = dir.path().join("out");
    let (case_s, out_s) = (case.to_str().unwrap(), out.to_str().unwrap());
    let first = [
        "run",
        case_s,
        "--out",
        out_s,
        "--checkpoint-every-s",
        "0.02",
    ];
    let mut killed = vec![kill_after_rows(&first, &out, 60)];
    no_process_of(summary(&out)["run_id"].as_str().unwrap());
    for (after, placement) in [(150, "in-process"), (230, "spawned")] {
        let again = ["run", "--resume", out_s, "--placement", placement];
        killed.push(kill_after_rows(&again, &out, after));
    }
    let got = resume_to_the_end(&out);
    assert!(
        got == reference,
        "resumed after kills at rows {killed:?}: timeseries.csv differs from the uninterrupted run"
    );
    let s = summary(&out);
    assert_eq!(s["status"], "completed");
    assert_eq!(s["steps_completed"], 300);
    let steps: Vec<u64> = s["resumed_at_steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(steps.len(), 3, "{s:#}");
    assert!(
        steps.windows(2).all(|w| w[0] < w[1]) && steps.iter().all(|k| k % 20 == 0),
        "checkpoints every 20 steps, three different ones: {steps:?}"
    );
    assert_eq!(
        s["iterations_total"],
        summary(&full)["iterations_total"],
        "the counters go on from the checkpoint"
    );
    assert!(
        !out.join("checkpoint.bin").exists(),
        "a completed run removes it"
    );
}

/// Runs `case` in-process with `extra` uninterrupted into `full`, and again
/// into `out` with a checkpoint every `every_s` seconds, killed after 70
/// rows and resumed to the end; returns (uninterrupted, resumed)
/// `timeseries.csv` and the two directories.
fn killed_and_resumed(
    dir: &std::path::Path,
    case: &std::path::Path,
    extra: &[&str],
    every_s: &str,
) -> (Vec<u8>, Vec<u8>, std::path::PathBuf, std::path::PathBuf) {
    let full = dir.join("full");
    run_case_ok(
        case,
        &full,
        &[&["--placement", "in-process"][..], extra].concat(),
    );
    let reference = std::fs::read(full.join("timeseries.csv")).unwrap();
    let out = dir.join("out");
    let (case_s, out_s) = (case.to_str().unwrap(), out.to_str().unwrap());
    let first = [
        &[
            "run",
            case_s,
            "--out",
            out_s,
            "--placement",
            "in-process",
            "--checkpoint-every-s",
            every_s,
        ][..],
        extra,
    ]
    .concat();
    kill_after_rows(&first, &out, 70);
    let got = resume_to_the_end(&out);
    (reference, got, full, out)
}

/// Waveform iteration with checkpoints: windows of three steps, a
/// checkpoint every 20 steps — taken at the end of the window that reaches
/// a multiple of 20 (step 21, 42, 60, …). Killed once and resumed, the run is
/// byte-identical to the uninterrupted one (with the same windows), and its
/// counters count each window's iterations once.
#[test]
fn a_run_in_windows_resumes_byte_identical_from_a_window_end() {
    let dir = tempfile::tempdir().unwrap();
    let case = viaduct_case(dir.path(), 0.15);
    let (reference, got, full, out) = killed_and_resumed(
        dir.path(),
        &case,
        &["--set", "coupling.window_steps=3"],
        "0.02",
    );
    assert!(
        got == reference,
        "timeseries.csv differs from the uninterrupted run"
    );
    let s = summary(&out);
    let at = s["resumed_at_steps"][0].as_u64().unwrap();
    assert!(
        at.is_multiple_of(3) && at >= 60,
        "resumed at a window's end: step {at}"
    );
    let f = summary(&full);
    assert_eq!(s["iterations_total"], f["iterations_total"]);
    assert_eq!(s["round_trips"], f["round_trips"]);
    let (mean, total) = (
        f["iterations_mean"].as_f64().unwrap(),
        f["iterations_total"].as_f64().unwrap(),
    );
    let init = std::fs::read_to_string(full.join("timeseries.csv"))
        .unwrap()
        .lines()
        .nth(1)
        .and_then(|l| l.split(',').rev().nth(1).map(|v| v.parse::<f64>().unwrap()))
        .unwrap();
    assert!(
        (mean * 150.0 + init - total).abs() < 1e-6 * total,
        "mean {mean} per step over 150 steps and {init} initial iterations make {total}"
    );
}

/// The Jacobian scheme with checkpoints: its secant pairs and its last J_C
/// travel in the checkpoint. A checkpoint every 13 steps (no multiple of the
/// 10 steps between the contact's derivatives, so the step after a resume
/// runs on a J_C from before it): killed once and resumed, the run is
/// byte-identical to the uninterrupted one.
#[test]
fn a_run_with_the_jacobian_scheme_resumes_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let case = viaduct_case(dir.path(), 0.15);
    let (reference, got, _, out) = killed_and_resumed(
        dir.path(),
        &case,
        &[
            "--set",
            "coupling.acceleration={ kind = \"jacobian\", initial_relaxation = 0.5 }",
        ],
        "0.013",
    );
    assert!(
        got == reference,
        "timeseries.csv differs from the uninterrupted run"
    );
    let at = summary(&out)["resumed_at_steps"][0].as_u64().unwrap();
    assert!(
        at.is_multiple_of(13) && !at.is_multiple_of(10),
        "resumed at step {at}"
    );
}

/// SIGTERM with checkpoints: the run stops after a step, writes a checkpoint
/// of it and says how to go on. A resume with a changed case is refused
/// (exit 2, naming the case file); a directory without a checkpoint too. The
/// resume, in-process, completes byte-identical to the uninterrupted run.
#[test]
fn an_interrupted_run_says_how_to_resume_and_a_changed_case_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case.toml");
    let text = oscillator_case(&OSC, 0.001, 3.0, 0.0, STRICT_COUPLING);
    std::fs::write(&case, &text).unwrap();
    let full = dir.path().join("full");
    run_case_ok(&case, &full, &["--placement", "in-process"]);
    let out = dir.path().join("out");
    let mut child = Command::new(railbridge_bin())
        .args(["run", case.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--checkpoint-every-s", "0.5"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while rows(&out) < 300 {
        assert!(Instant::now() < deadline, "no rows within 120 s");
        std::thread::sleep(Duration::from_millis(10));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = child.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(143), "{err}");
    assert!(
        err.contains(&format!("railbridge run --resume {}", out.display())),
        "{err}"
    );
    let s = summary(&out);
    assert_eq!(s["status"], "interrupted");
    let step = s["steps_completed"].as_u64().unwrap();

    // A case file changed in any way (here by a comment) is not the same run.
    let changed = dir.path().join("changed.toml");
    std::fs::write(&changed, format!("{text}\n# changed\n")).unwrap();
    let o = Command::new(railbridge_bin())
        .args(["run", changed.to_str().unwrap(), "--resume"])
        .arg(&out)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("changed.toml") && e.contains("differs"), "{e}");
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = Command::new(railbridge_bin())
        .args(["run", "--resume"])
        .arg(&empty)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("checkpoint.bin") && e.contains("no checkpoint"),
        "{e}"
    );

    let o = Command::new(railbridge_bin())
        .args(["run", "--resume"])
        .arg(&out)
        .args(["--placement", "in-process"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::read(out.join("timeseries.csv")).unwrap()
            == std::fs::read(full.join("timeseries.csv")).unwrap(),
        "resumed from step {step}: timeseries.csv differs from the uninterrupted run"
    );
    assert_eq!(summary(&out)["resumed_at_steps"][0], step);
}

/// A node that keeps no checkpoints (the `forgetful-node` test binary, as
/// mass 1, external): the run that asks for checkpoints names it before its
/// first step, exit 2, and `summary.json` says failed with no step.
#[test]
fn a_node_without_checkpoints_is_named_before_the_first_step() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case.toml");
    std::fs::write(
        &case,
        oscillator_case(&OSC, 0.001, 1.0, 0.0, STRICT_COUPLING),
    )
    .unwrap();
    let out = dir.path().join("out");
    let run = ExternalRun::start(
        &case,
        &out,
        &["--external", "mass1", "--checkpoint-every-s", "0.1"],
    );
    let cmd = run.commands(1, Duration::from_secs(60)).remove(0);
    let mut node = Command::new(env!("CARGO_BIN_EXE_forgetful-node"))
        .args(&cmd[1..])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (status, err, _) = run.wait(Duration::from_secs(60));
    let _ = node.kill();
    let _ = node.wait();
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(
        err.contains("node `mass1`")
            && err.contains("does not support checkpoints")
            && err.contains("--checkpoint-every-s"),
        "{err}"
    );
    let s = summary(&out);
    assert_eq!(
        (s["status"].as_str(), s["steps_completed"].as_u64()),
        (Some("failed"), Some(0))
    );
}
