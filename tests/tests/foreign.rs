//! Only the run's own nodes can touch a run (WIRE.md §3a): a stranger's zenoh
//! session on the orchestrator's endpoint sends every kind of foreign
//! traffic into a running case — gets on `railbridge/<run>/**`, garbage bytes,
//! a well-formed `Shutdown` (bare, and sealed with another secret), a request
//! of an older schema version, replays of the run's own requests, queryables
//! on the nodes' keys that answer with garbage and with forged replies, puts
//! and deletes, forged liveliness tokens — and a second node joins with an
//! existing id. Reference: the same case undisturbed; `timeseries.csv` must be
//! byte-identical (tolerance: none), the second node refused and named.

use railbridge_schemas::auth::{self, Instance, RunSecret};
use railbridge_schemas::codec;
use railbridge_schemas::ids::{NodeId, RunId};
use railbridge_schemas::keys;
use railbridge_schemas::link::{self, LinkConfig};
use railbridge_schemas::node_to_orchestrator::Reply;
use railbridge_schemas::orchestrator_to_node::{Command, Request};
use railbridge_tests::{
    ExternalRun, OSC, STRICT_COUPLING, oscillator_case, railbridge_bin, run_case_ok,
};
use std::process::{Command as Process, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;

fn shutdown() -> Request {
    Request {
        step: 0,
        iteration: 0,
        time_s: 0.0,
        command: Command::Shutdown,
    }
}

/// The value of `--flag` in a printed node command.
fn value(command: &[String], flag: &str) -> String {
    let i = command
        .iter()
        .position(|a| a == flag)
        .unwrap_or_else(|| panic!("{flag} in {command:?}"));
    command[i + 1].clone()
}

/// Everything a stranger on the network can do to a run without its secret,
/// over and over until `stop`; returns how many attacks were made.
fn attack(session: &zenoh::Session, run: &RunId, nodes: &[NodeId], stop: &AtomicBool) -> usize {
    let prefix = keys::run_prefix(run);
    let captured = Arc::new(Mutex::new(Vec::<(String, Vec<u8>)>::new()));
    // Queryables on the nodes' keys: they see the run's requests (and keep
    // them for replays) and answer with garbage and with a forged reply.
    let mut queryables = Vec::new();
    for node in nodes {
        let key = keys::node_rpc(run, node);
        let keep = captured.clone();
        let k2 = key.clone();
        let forged = codec::encode(&Reply::ShuttingDown);
        queryables.push(
            session
                .declare_queryable(&key)
                .callback(move |q| {
                    let payload = q.payload().map(|p| p.to_bytes().into_owned());
                    if let Some(p) = payload {
                        let mut c = keep.lock().unwrap();
                        if c.len() < 50 {
                            c.push((k2.clone(), p));
                        }
                    }
                    let _ = q.reply(q.key_expr().clone(), b"garbage".to_vec()).wait();
                    let mut sealed = forged.clone();
                    sealed.extend_from_slice(&[7u8; auth::REPLY_TRAILER_LEN]);
                    let _ = q.reply(q.key_expr().clone(), sealed).wait();
                })
                .wait()
                .unwrap(),
        );
    }
    let stranger = RunSecret::fresh();
    let mut tokens = Vec::new();
    let mut n = 0;
    let get = |key: &str, payload: Option<Vec<u8>>| {
        let mut g = session.get(key).timeout(Duration::from_millis(50));
        if let Some(p) = payload {
            g = g.payload(p);
        }
        // Replies (there should be none from the nodes) are drained and dropped.
        if let Ok(replies) = g.wait() {
            while let Ok(Some(_)) = replies.recv_timeout(Duration::from_millis(1)) {}
        }
    };
    while !stop.load(Ordering::Relaxed) {
        get(&format!("{prefix}/**"), None);
        for node in nodes {
            let key = keys::node_rpc(run, node);
            get(&key, Some(b"\x00\xffgarbage bytes".to_vec()));
            get(&key, Some(codec::encode(&shutdown())));
            get(
                &key,
                Some(codec::encode_with_version(
                    railbridge_schemas::SCHEMA_VERSION - 1,
                    &shutdown(),
                )),
            );
            let mut forged = codec::encode(&shutdown());
            auth::seal_request(
                &stranger,
                run,
                node,
                u64::MAX,
                &Instance::UNBOUND,
                &mut forged,
            );
            get(&key, Some(forged));
        }
        // Replays of what the run's orchestrator sent (sealed with the real
        // secret, but old sequence numbers).
        let replays: Vec<(String, Vec<u8>)> = captured.lock().unwrap().clone();
        for (key, payload) in replays.iter().take(5) {
            get(key, Some(payload.clone()));
        }
        let _ = session
            .put(format!("{prefix}/node/{}/rpc", nodes[0]), b"put".to_vec())
            .wait();
        let _ = session
            .delete(format!("{prefix}/alive/node/{}/x", nodes[0]))
            .wait();
        // Forged liveliness tokens: a new instance of a node, and one that
        // names no instance; declared and dropped again.
        if tokens.len() < 4 {
            tokens.push(
                session
                    .liveliness()
                    .declare_token(keys::node_alive(
                        run,
                        &nodes[0],
                        &Instance::fresh().to_hex(),
                    ))
                    .wait()
                    .unwrap(),
            );
            tokens.push(
                session
                    .liveliness()
                    .declare_token(keys::node_alive(run, &nodes[1], "forged"))
                    .wait()
                    .unwrap(),
            );
        } else {
            tokens.clear();
        }
        n += 1;
        std::thread::sleep(Duration::from_millis(20));
    }
    drop(queryables);
    n
}

/// The run completes under every kind of foreign traffic and gives the same
/// bytes as undisturbed; a second node with an existing id is refused and
/// named (by the orchestrator and by itself), and the run goes on with the
/// first.
#[test]
fn foreign_traffic_changes_nothing_and_a_second_node_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case.toml");
    std::fs::write(
        &case,
        oscillator_case(&OSC, 0.001, 3.0, 0.0, STRICT_COUPLING),
    )
    .unwrap();
    let reference = dir.path().join("undisturbed");
    run_case_ok(&case, &reference, &[]);
    let want = std::fs::read(reference.join("timeseries.csv")).unwrap();

    let out = dir.path().join("attacked");
    let run = ExternalRun::start(&case, &out, &["--placement", "external"]);
    let commands = run.commands(2, Duration::from_secs(20));
    let run_id = RunId::new(value(&commands[0], "--run-id")).unwrap();
    let endpoint = value(&commands[0], "--connect");
    let nodes: Vec<NodeId> = commands
        .iter()
        .map(|c| NodeId::new(value(c, "--node-id")).unwrap())
        .collect();
    let start = |c: &Vec<String>| {
        Process::new(railbridge_bin())
            .arg("node")
            .args(c)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut firsts: Vec<_> = commands.iter().map(start).collect();
    // The stranger: its own session on the orchestrator's endpoint, with no secret.
    let session = link::open_session(&LinkConfig::connect_to(vec![endpoint])).unwrap();
    let stop = AtomicBool::new(false);
    let (attacks, second) = std::thread::scope(|s| {
        let attacker = s.spawn(|| attack(&session, &run_id, &nodes, &stop));
        // Once the run is going, a second process joins as mass2 with the
        // printed command: it must be refused and exit naming itself.
        let deadline = Instant::now() + Duration::from_secs(30);
        while !out.join("timeseries.csv").exists() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(300));
        let second = start(&commands[1]).wait_with_output().unwrap();
        std::thread::sleep(Duration::from_millis(300));
        stop.store(true, Ordering::Relaxed);
        (attacker.join().unwrap(), second)
    });
    let (status, log, _) = run.wait(Duration::from_secs(120));
    for f in &mut firsts {
        let _ = f.wait();
    }
    assert!(status.success(), "the attacked run failed: {log}");
    assert!(attacks > 3, "only {attacks} rounds of attacks");
    let second_err = String::from_utf8_lossy(&second.stderr);
    assert!(
        !second.status.success() && second_err.contains("refused"),
        "the second mass2 was not refused: {:?} {second_err}",
        second.status
    );
    assert!(
        log.contains(&format!("refused a second node `{}`", nodes[1])),
        "the orchestrator names the second node: {log}"
    );
    let got = std::fs::read(out.join("timeseries.csv")).unwrap();
    assert!(
        got == want,
        "the attacked run differs from the undisturbed one ({attacks} rounds of attacks)"
    );
    eprintln!("{attacks} rounds of foreign traffic; timeseries.csv byte-identical");
}

/// Two processes that come with the same node id before the run starts: the
/// one that answers the handshake first serves the run, the other is refused
/// and named (by the orchestrator, and by itself when the next request is
/// not for it), and the run gives the same bytes as with one.
#[test]
fn two_nodes_with_the_same_id_at_the_start_the_first_serves_the_second_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("case.toml");
    std::fs::write(
        &case,
        oscillator_case(&OSC, 0.001, 0.3, 0.0, STRICT_COUPLING),
    )
    .unwrap();
    let reference = dir.path().join("alone");
    run_case_ok(&case, &reference, &[]);
    let want = std::fs::read(reference.join("timeseries.csv")).unwrap();
    let out = dir.path().join("twice");
    let run = ExternalRun::start(&case, &out, &["--external", "mass2"]);
    let command = run.commands(1, Duration::from_secs(20)).remove(0);
    let twins: Vec<_> = (0..2)
        .map(|_| {
            Process::new(railbridge_bin())
                .arg("node")
                .args(&command)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let (status, log, _) = run.wait(Duration::from_secs(60));
    let outputs: Vec<_> = twins
        .into_iter()
        .map(|c| c.wait_with_output().unwrap())
        .collect();
    assert!(status.success(), "{log}");
    let refused: Vec<String> = outputs
        .iter()
        .filter(|o| !o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stderr).into_owned())
        .collect();
    assert_eq!(
        outputs.iter().filter(|o| o.status.success()).count(),
        1,
        "exactly one mass2 served the run: {refused:?}"
    );
    assert!(
        refused.len() == 1 && refused[0].contains("refused: another node serves as `mass2`"),
        "{refused:?}"
    );
    assert!(log.contains("refused a second node `mass2`"), "{log}");
    let got = std::fs::read(out.join("timeseries.csv")).unwrap();
    assert!(
        got == want,
        "the run with two mass2 differs from the run with one"
    );
}
