//! The session lifecycle of a run, around the coupling loop: the
//! orchestrator's zenoh session and link, the placed nodes, the handshake
//! (schema versions and kinds), the configuration (interfaces), and the
//! shutdown of every node whatever happened.

use super::placement::{
    DirectNode, InProcessSession, NodeBus, NodeLink, Placed, PlacementMode, PlacementSection,
};
use crate::coupling::{Bus, NodeInfo};
use crate::problems::NodeSpec;
use crate::registry::Registry;
use anyhow::Context;
use railbridge_schemas::auth::RunSecret;
use railbridge_schemas::codec::CodecError;
use railbridge_schemas::ids::{NodeId, RunId};
use railbridge_schemas::link::{self, LinkConfig, LinkError, Orchestra};
use railbridge_schemas::node_to_orchestrator::Reply;
use railbridge_schemas::orchestrator_to_node::{Command, Configure, Handshake, Request};
use std::time::Duration;

/// The orchestrator's link and the placed nodes of one run.
pub struct Session {
    orchestra: Orchestra,
    placed: Placed,
    /// The nodes the orchestrator serves itself, by index (`None`: behind zenoh).
    direct: Vec<Option<DirectNode>>,
    ids: Vec<NodeId>,
    timeout: Duration,
}

impl Session {
    /// Opens the orchestrator's session as `placement` says (listening on
    /// `placement.listen`, or connected to the router of `placement.connect`,
    /// with `placement.tls`), places `nodes` as `mode` says (the `external`
    /// ones, and all with `mode = external`, are started by someone else from
    /// the printed commands) and waits until every node is up, at most
    /// `node_timeout_s`. Every request of the run is sealed with `secret`.
    /// In-process nodes with `in_process_session = "direct"` are not placed
    /// behind zenoh: the orchestrator serves them itself ([`DirectNode`]).
    pub fn open(
        registry: &Registry,
        run_id: &RunId,
        secret: RunSecret,
        nodes: &[NodeSpec],
        mode: PlacementMode,
        external: &[NodeId],
        placement: &PlacementSection,
    ) -> anyhow::Result<Self> {
        let session = link::open_session(&LinkConfig {
            listen: placement.listen.clone(),
            connect: placement.connect.clone(),
            tls: placement.tls.clone(),
        })
        .map_err(|e| {
            // An endpoint that parses but cannot be served (an address of
            // another host, a port in use) is a bad value of the case or flag.
            crate::input::InputError::new(
                "placement.listen/connect (or --listen/--connect)",
                format!(
                    "cannot open the orchestrator's zenoh session (listen {:?}, connect {:?}): {e}",
                    placement.listen, placement.connect
                ),
            )
        })?;
        // Nodes meet the orchestrator at its router when it has one, else
        // where it listens.
        let endpoints = if placement.connect.is_empty() {
            link::listening_endpoints(&session)
        } else {
            placement.connect.clone()
        };
        anyhow::ensure!(
            !endpoints.is_empty(),
            "the orchestrator's session listens on no endpoint"
        );
        tracing::info!(run = %run_id, ?endpoints, "orchestrator listening");
        let mut orchestra = Orchestra::new(session, run_id.clone(), secret)?;
        orchestra.set_spin_wait(placement.spin_wait());
        let timeout = Duration::from_secs_f64(placement.node_timeout_s);
        let shared = (mode == PlacementMode::InProcess
            && placement.in_process_session == InProcessSession::Shared)
            .then(|| orchestra.session());
        let serve_directly = |n: &NodeSpec| {
            mode == PlacementMode::InProcess
                && placement.in_process_session == InProcessSession::Direct
                && !external.contains(&n.id)
        };
        let direct = nodes
            .iter()
            .map(|n| {
                serve_directly(n)
                    .then(|| DirectNode::make(registry, &n.kind, n.id.clone()))
                    .transpose()
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let behind_zenoh: Vec<NodeSpec> = nodes
            .iter()
            .filter(|n| !serve_directly(n))
            .cloned()
            .collect();
        let mut placed = Placed::start(
            registry,
            mode,
            &behind_zenoh,
            external,
            &NodeLink {
                run: run_id,
                endpoints: &endpoints,
                secret: orchestra.secret(),
                tls: placement.tls.as_ref(),
                shared_session: shared,
                spin_wait: placement.spin_wait(),
            },
        )?;
        let ids: Vec<NodeId> = nodes.iter().map(|n| n.id.clone()).collect();
        let waited: Vec<NodeId> = behind_zenoh.iter().map(|n| n.id.clone()).collect();
        orchestra
            .wait_for_nodes(&waited, timeout, &mut || placed.check())
            .map_err(|e| match e {
                LinkError::Timeout { node, waited_s }
                    if mode == PlacementMode::External || external.contains(&node) =>
                {
                    anyhow::anyhow!(
                        "external node `{node}` did not come within {waited_s:.1} s \
                         (placement.node_timeout_s): start it with the printed `railbridge node` command"
                    )
                }
                LinkError::Timeout { node, waited_s } => anyhow::anyhow!(
                    "node `{node}` did not come up within {waited_s:.1} s (placement.node_timeout_s)"
                ),
                other => anyhow::Error::new(other),
            })
            .with_context(|| format!("run {run_id}: waiting for the nodes"))?;
        Ok(Self {
            orchestra,
            placed,
            direct,
            ids,
            timeout,
        })
    }

    /// The bus to the nodes.
    pub fn bus(&mut self) -> NodeBus<'_> {
        NodeBus {
            orchestra: &self.orchestra,
            nodes: self.ids.clone(),
            direct: &mut self.direct,
            timeout: self.timeout,
            placed: &mut self.placed,
        }
    }

    /// Shuts every node down. After a failed run (`clean = false`) it does not
    /// wait for the replies. A node that leaves right after its shutdown reply
    /// (or is already gone) is not an error.
    pub fn close(mut self, clean: bool) -> anyhow::Result<()> {
        let mut result = Ok(());
        let mut pending = Vec::new();
        let req = setup_request(Command::Shutdown);
        for (id, direct) in self.ids.iter().zip(&mut self.direct) {
            if let Some(node) = direct {
                // A node that panicked is gone already: nothing to shut down.
                let _ = node.handle(&req);
            } else if !self.orchestra.is_lost(id) {
                match self.orchestra.send(id, &req) {
                    Ok(p) => pending.push(p),
                    Err(e) => result = Err(e),
                }
            }
        }
        if clean {
            for p in pending {
                match self
                    .orchestra
                    .receive(p, Duration::from_secs(5), &mut || Ok(()))
                {
                    Ok(_) | Err(LinkError::NodeLost { .. }) => {}
                    Err(e) => result = Err(e),
                }
            }
        }
        let finish = self.placed.finish(Duration::from_secs(5));
        result.context("shutting the nodes down")?;
        finish
    }
}

/// The same request for every node, by index.
fn to_every(nodes: &[NodeSpec], request: impl Fn(&NodeSpec) -> Request) -> Vec<(usize, Request)> {
    nodes
        .iter()
        .enumerate()
        .map(|(i, n)| (i, request(n)))
        .collect()
}

/// A request of the set-up (step 0, no iteration).
fn setup_request(command: Command) -> Request {
    Request {
        step: 0,
        iteration: 0,
        time_s: 0.0,
        command,
    }
}

/// The handshake: every node answers as the node and kind it is meant to be,
/// in our schema version.
pub fn handshake(bus: &mut dyn Bus, nodes: &[NodeSpec], run_id: &RunId) -> anyhow::Result<()> {
    let calls = to_every(nodes, |n| {
        setup_request(Command::Handshake(Handshake {
            run_id: run_id.clone(),
            node_id: n.id.clone(),
        }))
    });
    let replies = bus.exchange(&calls).map_err(|e| {
        if let Some(LinkError::Codec { context, source: CodecError::VersionMismatch { ours, theirs, .. } }) = e.downcast_ref::<LinkError>() {
            anyhow::anyhow!("handshake refused: {context} speaks schema version {theirs}, this orchestrator speaks schema version {ours}")
        } else {
            e.context("handshake")
        }
    })?;
    for (n, reply) in nodes.iter().zip(replies) {
        match reply {
            Reply::Handshake(h) if h.node_id == n.id && h.kind == n.kind => {
                tracing::info!(node = %n.id, kind = %h.kind, software = %h.software, "node joined");
            }
            Reply::Handshake(h) => anyhow::bail!(
                "handshake: node `{}` is a `{}` node `{}`, expected a `{}`",
                n.id,
                h.kind,
                h.node_id,
                n.kind
            ),
            Reply::Failed(f) => anyhow::bail!("handshake refused: {f}"),
            other => anyhow::bail!("handshake: node `{}` answered {other:?}", n.id),
        }
    }
    Ok(())
}

/// The configuration: every node gets Δt, α and its parameters, and answers
/// with its interface.
pub fn configure(
    bus: &mut dyn Bus,
    nodes: &[NodeSpec],
    time_step_s: f64,
    alpha: f64,
) -> anyhow::Result<Vec<NodeInfo>> {
    let calls = to_every(nodes, |n| {
        setup_request(Command::Configure(Configure {
            time_step_s,
            alpha,
            parameters_toml: n.parameters_toml.clone(),
        }))
    });
    let replies = bus.exchange(&calls).context("configuring the nodes")?;
    nodes
        .iter()
        .zip(replies)
        .map(|(n, reply)| match reply {
            Reply::Configured(interface) => Ok(NodeInfo {
                id: n.id.clone(),
                interface,
            }),
            Reply::Failed(f) => Err(anyhow::anyhow!("configuration refused: {f}")),
            other => Err(anyhow::anyhow!(
                "node `{}` answered {other:?} to its configuration",
                n.id
            )),
        })
        .collect()
}
