//! End-to-end robustness: a node killed mid-run, a node of another schema
//! version, two runs at once.

use railbridge_tests::{
    ExternalRun, OSC, STRICT_COUPLING, oscillator_case, pids_with, railbridge_bin, read_timeseries,
};
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn case(dir: &Path, end: f64) -> std::path::PathBuf {
    let p = dir.join("case.toml");
    std::fs::write(&p, oscillator_case(&OSC, 0.001, end, 0.0, STRICT_COUPLING)).unwrap();
    p
}

fn wait_until(limit: Duration, mut f: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

/// Starts `case` spawned as run `run_id` into `out`, waits until 50 steps
/// are written, and returns the orchestrator and the pid of node `mass2`.
fn start_spawned_run(case: &Path, out: &Path, run_id: &str) -> (std::process::Child, u32) {
    let orch = Command::new(railbridge_bin())
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--placement", "spawned", "--run-id", run_id])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let ts = out.join("timeseries.csv");
    assert!(
        wait_until(Duration::from_secs(30), || std::fs::read_to_string(&ts)
            .map(|s| s.lines().count() > 50)
            .unwrap_or(false)),
        "the run did not start"
    );
    let victims = pids_with(&[run_id, "--node-id mass2"]);
    assert_eq!(victims.len(), 1, "exactly one mass2 process: {victims:?}");
    (orch, victims[0])
}

/// Kill -9 of a spawned node mid-run: the orchestrator exits non-zero within
/// 3 s naming the node, the step and the time; timeseries.csv stays a valid
/// CSV; summary.json says partial; no node process survives.
#[test]
fn a_killed_node_is_named_and_the_results_stay_readable() {
    let dir = tempfile::tempdir().unwrap();
    let case = case(dir.path(), 600.0);
    let out = dir.path().join("out");
    let run_id = format!("killtest{}", std::process::id());
    let (mut orch, victim) = start_spawned_run(&case, &out, &run_id);
    let ts = out.join("timeseries.csv");
    let killed_at = Instant::now();
    // SAFETY: kill(2) on a pid we just found; no memory is involved.
    assert_eq!(unsafe { libc::kill(victim as i32, libc::SIGKILL) }, 0);
    let mut exited = false;
    while killed_at.elapsed() < Duration::from_secs(3) {
        if orch.try_wait().unwrap().is_some() {
            exited = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    if !exited {
        let _ = orch.kill();
    }
    let status = orch.wait().unwrap();
    assert!(
        exited,
        "the orchestrator did not exit within 3 s of the kill"
    );
    assert!(!status.success());
    let mut stderr = String::new();
    BufReader::new(orch.stderr.take().unwrap())
        .lines()
        .map_while(Result::ok)
        .for_each(|l| {
            stderr.push_str(&l);
            stderr.push('\n');
        });
    let last = stderr
        .lines()
        .rfind(|l| l.starts_with("error:"))
        .unwrap_or_default()
        .to_string();
    assert!(last.contains("mass2"), "the error names the node: {stderr}");
    assert!(
        last.contains("step ") && last.contains("t = "),
        "the error names step and time: {last}"
    );
    let (header, rows) = read_timeseries(&ts);
    assert_eq!(header.len(), 7);
    assert!(rows.len() > 50 && rows.iter().all(|r| r.len() == 7));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["partial"], true);
    assert_eq!(summary["completed"], false);
    assert_eq!(summary["status"], "failed");
    assert!(summary["error"].as_str().unwrap().contains("mass2"));
    assert!(
        wait_until(Duration::from_secs(2), || pids_with(&[&run_id]).is_empty()),
        "orphans: {:?}",
        pids_with(&[&run_id])
    );
}

/// A spawned node stopped with SIGSTOP (a hung process) is named as not
/// answering — not as gone — once `node_timeout_s` (2 s here) has passed
/// without its reply, and the run ends: the orchestrator exits 1 within a few
/// seconds more, the results say partial, and no node process is left.
#[test]
fn a_stopped_node_is_named_as_not_answering_within_the_node_timeout() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case.toml");
    let timeout_s = 2.0;
    std::fs::write(
        &case,
        format!(
            "{}\n[placement]\nnode_timeout_s = {timeout_s:?}\n",
            oscillator_case(&OSC, 0.001, 600.0, 0.0, STRICT_COUPLING)
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let run_id = format!("stoptest{}", std::process::id());
    let (mut orch, victim) = start_spawned_run(&case, &out, &run_id);
    let stopped_at = Instant::now();
    // SAFETY: kill(2) on a pid we just found; no memory is involved.
    assert_eq!(unsafe { libc::kill(victim as i32, libc::SIGSTOP) }, 0);
    let limit = Duration::from_secs_f64(timeout_s + 3.0);
    let exited = wait_until(limit, || orch.try_wait().unwrap().is_some());
    let waited = stopped_at.elapsed();
    if !exited {
        let _ = orch.kill();
    }
    let status = orch.wait().unwrap();
    // Whatever happened, the stopped process must not outlive the test.
    // SAFETY: as above; the pid may be gone already, which is fine.
    unsafe {
        libc::kill(victim as i32, libc::SIGKILL);
        libc::kill(victim as i32, libc::SIGCONT);
    }
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut orch.stderr.take().unwrap(), &mut stderr).unwrap();
    assert!(
        exited,
        "the orchestrator did not exit within {limit:?}: {stderr}"
    );
    assert_eq!(status.code(), Some(1), "{stderr}");
    eprintln!("exited {:.2} s after SIGSTOP", waited.as_secs_f64());
    assert!(
        waited.as_secs_f64() >= timeout_s - 0.1,
        "named before the timeout ({waited:?}): {stderr}"
    );
    let last = stderr
        .lines()
        .rfind(|l| l.starts_with("error:"))
        .unwrap_or_default();
    assert!(
        last.contains("node `mass2` is not answering") && !last.contains("gone"),
        "{stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "failed");
    assert_eq!(summary["partial"], true);
    assert!(
        wait_until(Duration::from_secs(3), || pids_with(&[&run_id]).is_empty()),
        "orphans: {:?}",
        pids_with(&[&run_id])
    );
}

/// A node built with another SCHEMA_VERSION (the `rogue-node` test binary) is
/// refused at the handshake, and the error names both versions.
#[test]
fn a_node_of_another_schema_version_is_refused_at_the_handshake() {
    let dir = tempfile::tempdir().unwrap();
    let case = case(dir.path(), 0.1);
    let run_id = format!("rogue{}", std::process::id());
    let run = ExternalRun::start(
        &case,
        &dir.path().join("out"),
        &["--placement", "external", "--run-id", &run_id],
    );
    // The orchestrator prints how to start each node, with its endpoint.
    let commands = run.commands(2, Duration::from_secs(20));
    let args_of = |id: &str| -> Vec<String> {
        commands
            .iter()
            .find(|c| c.iter().any(|w| w == id))
            .unwrap_or_else(|| panic!("no command for {id}: {commands:?}"))[1..]
            .to_vec()
    };
    let mut rogue = Command::new(env!("CARGO_BIN_EXE_rogue-node"))
        .args(args_of("mass1"))
        .spawn()
        .unwrap();
    let mut good = Command::new(railbridge_bin())
        .arg("node")
        .arg("example-oscillator-mass2")
        .args(args_of("mass2"))
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (status, text, waited) = run.wait(Duration::from_secs(20));
    let _ = rogue.kill();
    let _ = rogue.wait();
    assert!(
        wait_until(Duration::from_secs(5), || good
            .try_wait()
            .unwrap()
            .is_some()),
        "the good node should leave when the orchestrator goes"
    );
    assert!(
        waited < Duration::from_secs(20) && !status.success(),
        "the orchestrator must refuse the run"
    );
    let v = railbridge_schemas::SCHEMA_VERSION;
    assert!(
        text.contains(&format!("schema version {}", v + 1))
            && text.contains(&format!("schema version {v}"))
            && text.contains("mass1"),
        "error names node and both versions: {text}"
    );
}

/// Two runs of the same case started at the same time on this machine do not
/// see each other (keys are scoped by run id, ports are picked by the OS) and
/// give the same numbers (determinism).
#[test]
fn two_runs_at_once_do_not_interfere() {
    let dir = tempfile::tempdir().unwrap();
    let case = case(dir.path(), 0.5);
    let children: Vec<_> = ["a", "b"]
        .iter()
        .map(|n| {
            Command::new(railbridge_bin())
                .args([
                    "run",
                    case.to_str().unwrap(),
                    "--out",
                    dir.path().join(n).to_str().unwrap(),
                    "--placement",
                    "spawned",
                ])
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let a = std::fs::read(dir.path().join("a/timeseries.csv")).unwrap();
    let b = std::fs::read(dir.path().join("b/timeseries.csv")).unwrap();
    assert!(a.len() > 1000 && a == b);
}
