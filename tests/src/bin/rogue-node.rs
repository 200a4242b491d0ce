//! A deliberately wrong test node: it plays a node **built with another
//! `SCHEMA_VERSION`** (ours + 1). It joins a run like a real node (queryable,
//! then liveliness token) and answers every request with a handshake reply
//! stamped with the wrong version, so the orchestrator must refuse it at the
//! handshake and name both versions.
//!
//! It holds the run secret (as a node of an older build started with the
//! printed command would), so its replies are sealed and reach the
//! orchestrator's version check.
//!
//! Usage: `rogue-node --run-id R --node-id N --connect ENDPOINT --run-secret HEX`

use railbridge_schemas::auth::{self, Instance, RunSecret};
use railbridge_schemas::codec;
use railbridge_schemas::ids::{NodeId, RunId};
use railbridge_schemas::keys;
use railbridge_schemas::link::{self, LinkConfig};
use railbridge_schemas::node_to_orchestrator::{Handshake, Reply};
use std::time::{Duration, Instant};
use zenoh::Wait;

fn arg(args: &[String], name: &str) -> anyhow::Result<String> {
    let i = args
        .iter()
        .position(|a| a == name)
        .ok_or_else(|| anyhow::anyhow!("missing {name}"))?;
    args.get(i + 1)
        .cloned()
        .ok_or_else(|| anyhow::anyhow!("missing value of {name}"))
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let run = RunId::new(arg(&args, "--run-id")?)?;
    let node = NodeId::new(arg(&args, "--node-id")?)?;
    let secret = RunSecret::from_hex(&arg(&args, "--run-secret")?)?;
    let instance = Instance::fresh();
    let session = link::open_session(&LinkConfig::connect_to(vec![arg(&args, "--connect")?]))?;
    let q = session
        .declare_queryable(keys::node_rpc(&run, &node))
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let _token = session
        .liveliness()
        .declare_token(keys::node_alive(&run, &node, &instance.to_hex()))
        .wait()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let reply = Reply::Handshake(Handshake {
        node_id: node.clone(),
        kind: "rogue".into(),
        software: "rogue-node".into(),
    });
    let bytes = codec::encode_with_version(railbridge_schemas::SCHEMA_VERSION + 1, &reply);
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(30) {
        if let Ok(Some(query)) = q.recv_timeout(Duration::from_millis(100)) {
            let payload = query
                .payload()
                .map(|p| p.to_bytes().into_owned())
                .unwrap_or_default();
            let Some(request) = auth::open_request(&secret, &run, &node, &payload) else {
                continue;
            };
            let mut sealed = bytes.clone();
            auth::seal_reply(&secret, &request.tag, &instance, &mut sealed);
            query
                .reply(query.key_expr().clone(), sealed)
                .wait()
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            // Linger a moment: the reply must leave before the session closes
            // (and the liveliness token with it).
            std::thread::sleep(Duration::from_millis(500));
            return Ok(());
        }
    }
    anyhow::bail!("no request within 30 s")
}
