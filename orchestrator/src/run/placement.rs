//! Placing nodes: spawned child processes, in-process threads, or external.
//!
//! Whatever the placement, nodes answer the same protocol requests: spawned
//! nodes are `railbridge node KIND …` child processes connected over loopback;
//! in-process nodes are threads serving on the orchestrator's own session (or,
//! with `in_process_session = "own"`, each on its own session connected to
//! the orchestrator's), or, with `in_process_session = "direct"`, hosts the
//! orchestrator calls itself, without zenoh ([`DirectNode`]); external nodes
//! are started by someone else with the command the orchestrator prints.

use crate::coupling::Bus;
use crate::problems::NodeSpec;
use crate::registry::Registry;
use railbridge_schemas::auth::{self, RunSecret};
use railbridge_schemas::host::Endpoint;
use railbridge_schemas::ids::{NodeId, RunId};
use railbridge_schemas::link::{self, LinkConfig, LinkError, Orchestra, ServeOptions, TlsFiles};
use railbridge_schemas::node_to_orchestrator::Reply;
use railbridge_schemas::orchestrator_to_node::Request;
use railbridge_schemas::params::ParamError;
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader};
use std::process::{Child, Stdio};
use std::thread::JoinHandle;
use std::time::Duration;

/// `[placement]` of a case: where the nodes run.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementSection {
    /// Where the nodes run.
    #[serde(default)]
    pub mode: PlacementMode,
    /// Nodes (by id) that are external whatever `mode` says: the orchestrator
    /// prints the command that starts each and waits for it (e.g.
    /// `["vehicle"]` to swap in one's own vehicle model).
    #[serde(default)]
    pub external: Vec<String>,
    /// Endpoints the orchestrator listens on (`tcp/HOST:PORT`, or `tls/HOST:PORT`
    /// with `[placement.tls]`); port 0 lets the OS pick one. Nodes are told to
    /// connect to them, unless `connect` is given.
    #[serde(default = "default_listen")]
    pub listen: Vec<String>,
    /// Endpoints of a zenoh router the orchestrator connects to (e.g. one served by
    /// `railbridge router --listen EP` on a host every node can reach); the nodes
    /// are then told to connect there too. Empty (the default): no router.
    #[serde(default)]
    pub connect: Vec<String>,
    /// TLS with mutual authentication (zenoh's TLS transport, for `tls/`
    /// endpoints): the CA that signs every certificate of the run, and the
    /// orchestrator's own certificate and key (PEM files, relative to the case
    /// file). Nodes need a certificate of the same CA (`--tls-*`).
    #[serde(default)]
    pub tls: Option<TlsFiles>,
    /// How long to wait for a node to appear (an external one too) or to
    /// answer, seconds (default 30).
    #[serde(default = "default_node_timeout")]
    pub node_timeout_s: f64,
    /// In-process placement: the nodes serve on the orchestrator's session
    /// (`shared`, the default: zenoh delivers locally, no TCP hop), or each
    /// opens its own zenoh session over loopback TCP (`own`: the wire path of
    /// a spawned run, in one process), or the orchestrator calls their hosts
    /// itself (`direct`: no zenoh, no encoding, no authentication tags — the
    /// fastest path; the requests and replies are the same values).
    #[serde(default)]
    pub in_process_session: InProcessSession,
    /// How long a waiting thread (the orchestrator for a reply, a node for its
    /// next request) polls before it blocks, µs (0: block at once). Polling
    /// saves the OS wake-up of a sleeping thread — 50–150 µs on an idle
    /// virtual machine — at the cost of CPU while waiting.
    #[serde(default = "default_spin_wait_us")]
    pub spin_wait_us: f64,
}

/// The zenoh session of in-process nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum InProcessSession {
    /// Each node has its own session connected over loopback.
    Own,
    /// Nodes serve on the orchestrator's session (the default).
    #[default]
    Shared,
    /// No session: the orchestrator hands each request to the node's host
    /// and takes its reply, on its own thread ([`DirectNode`]).
    Direct,
}

impl Default for PlacementSection {
    fn default() -> Self {
        Self {
            mode: PlacementMode::default(),
            external: Vec::new(),
            listen: default_listen(),
            connect: Vec::new(),
            tls: None,
            node_timeout_s: default_node_timeout(),
            in_process_session: InProcessSession::default(),
            spin_wait_us: default_spin_wait_us(),
        }
    }
}

/// Largest `node_timeout_s`, s (about 11.6 days).
pub const MAX_NODE_TIMEOUT_S: f64 = railbridge_schemas::link::MAX_TIMEOUT_S;

fn default_listen() -> Vec<String> {
    vec!["tcp/127.0.0.1:0".into()]
}
fn default_node_timeout() -> f64 {
    30.0
}
fn default_spin_wait_us() -> f64 {
    railbridge_schemas::link::DEFAULT_SPIN_WAIT.as_secs_f64() * 1e6
}

/// Node placement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum PlacementMode {
    /// Child processes on this machine, over loopback.
    #[default]
    Spawned,
    /// Each node on its own thread, serving on the orchestrator's zenoh
    /// session (or on its own, with `in_process_session = "own"`), or served
    /// by the orchestrator itself without zenoh (`in_process_session = "direct"`).
    InProcess,
    /// Wait for nodes started by someone else (`railbridge node …`).
    External,
}

impl PlacementMode {
    /// The name used in case files and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::Spawned => "spawned",
            Self::InProcess => "in-process",
            Self::External => "external",
        }
    }
}

impl PlacementSection {
    /// [`PlacementSection::spin_wait_us`] as a duration.
    pub fn spin_wait(&self) -> std::time::Duration {
        std::time::Duration::from_secs_f64(self.spin_wait_us * 1e-6)
    }

    /// Checks the values (keys relative to `[placement]`).
    pub fn check(&self) -> Result<(), ParamError> {
        if self.listen.is_empty() && self.connect.is_empty() {
            return Err(ParamError::key(
                "listen",
                "expected at least one endpoint such as \"tcp/127.0.0.1:0\" \
                 (or a router's endpoint in placement.connect)",
            ));
        }
        for (key, list) in [("listen", &self.listen), ("connect", &self.connect)] {
            for (i, endpoint) in list.iter().enumerate() {
                railbridge_schemas::link::check_endpoint(endpoint)
                    .map_err(|e| ParamError::key(format!("{key}[{i}]"), e))?;
            }
        }
        if !(self.spin_wait_us.is_finite() && (0.0..=1e6).contains(&self.spin_wait_us)) {
            return Err(ParamError::key(
                "spin_wait_us",
                format!(
                    "expected a polling window in µs between 0 and 1e6, got {}",
                    self.spin_wait_us
                ),
            ));
        }
        let min = railbridge_schemas::link::MIN_TIMEOUT_S;
        if !(self.node_timeout_s.is_finite()
            && (min..=MAX_NODE_TIMEOUT_S).contains(&self.node_timeout_s))
        {
            return Err(ParamError::key(
                "node_timeout_s",
                format!(
                    "expected a number of seconds, {min} ≤ s ≤ {MAX_NODE_TIMEOUT_S:e}, got {}",
                    railbridge_schemas::params::number(self.node_timeout_s)
                ),
            ));
        }
        Ok(())
    }
}

/// Prints, for each external node, the command that starts it: one line on
/// stdout each, starting with `railbridge node ` (a script can read them);
/// a note on stderr says what they are.
pub fn print_external_commands(nodes: &[&NodeSpec], to: &NodeLink<'_>) {
    if nodes.is_empty() {
        return;
    }
    let ids: Vec<&str> = nodes.iter().map(|n| n.id.as_str()).collect();
    eprintln!(
        "railbridge: run {} waits for its external node(s) {}; start each with the command below \
         (it carries the run's secret: hand it only to the node's host){}",
        to.run,
        ids.join(", "),
        if to.tls.is_some() {
            "; on another host, put that host's own certificate and key in --tls-cert/--tls-key"
        } else {
            ""
        }
    );
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    for spec in nodes {
        let _ = writeln!(out, "{}", node_command_line(spec, to));
    }
    let _ = out.flush();
}

/// The command line that starts node `spec` by hand: the run, the node, the
/// endpoints, the run secret and (with TLS) the orchestrator's own TLS files.
pub fn node_command_line(spec: &NodeSpec, to: &NodeLink<'_>) -> String {
    let mut s = format!(
        "railbridge node {} --run-id {} --node-id {}",
        spec.kind, to.run, spec.id
    );
    for e in to.endpoints {
        s.push_str(&format!(" --connect {e}"));
    }
    s.push_str(&format!(" --run-secret {}", to.secret.to_hex()));
    for (flag, value) in tls_args(to.tls) {
        s.push_str(&format!(" {flag} {}", value.display()));
    }
    s
}

/// `--tls-ca F --tls-cert F --tls-key F` of `tls`, as (flag, file) pairs.
fn tls_args(tls: Option<&TlsFiles>) -> Vec<(&'static str, &std::path::Path)> {
    tls.map(|t| {
        vec![
            ("--tls-ca", t.ca_file.as_path()),
            ("--tls-cert", t.cert_file.as_path()),
            ("--tls-key", t.key_file.as_path()),
        ]
    })
    .unwrap_or_default()
}

struct SpawnedNode {
    id: NodeId,
    child: Child,
    forwarder: Option<JoinHandle<()>>,
}

/// The thread of an in-process node: it ends with the node's serve result.
type NodeThread = JoinHandle<Result<(), LinkError>>;

/// How placed nodes reach the orchestrator ([`Placed::start`]).
#[derive(Debug, Clone, Copy)]
pub struct NodeLink<'a> {
    /// The run the nodes serve.
    pub run: &'a RunId,
    /// The orchestrator's endpoints (or its router's), which nodes connect to.
    pub endpoints: &'a [String],
    /// The run secret every request is sealed with.
    pub secret: &'a RunSecret,
    /// TLS files, for `tls/` endpoints.
    pub tls: Option<&'a TlsFiles>,
    /// In-process nodes serve on this session when given (no TCP hop).
    pub shared_session: Option<&'a link::Session>,
    /// How long a waiting node thread polls before it blocks.
    pub spin_wait: Duration,
}

/// Nodes placed for a run. Dropping it kills spawned processes that are still
/// running and waits for them: no orphan survives the orchestrator.
pub struct Placed {
    spawned: Vec<SpawnedNode>,
    threads: Vec<(NodeId, Option<NodeThread>)>,
}

impl Placed {
    /// Starts `nodes` as `mode` says, connected to `endpoints` of run `run`.
    ///
    /// In-process nodes open their own zenoh session connected to `endpoints`,
    /// or, when `shared_session` is given, serve on that session: zenoh then
    /// delivers their queries locally, without a TCP hop.
    pub fn start(
        registry: &Registry,
        mode: PlacementMode,
        all_nodes: &[NodeSpec],
        external: &[NodeId],
        to: &NodeLink<'_>,
    ) -> anyhow::Result<Self> {
        let NodeLink {
            run,
            endpoints,
            secret,
            tls,
            shared_session,
            spin_wait,
        } = *to;
        let mut placed = Self {
            spawned: Vec::new(),
            threads: Vec::new(),
        };
        let (outside, nodes): (Vec<&NodeSpec>, Vec<&NodeSpec>) = all_nodes
            .iter()
            .partition(|n| mode == PlacementMode::External || external.contains(&n.id));
        print_external_commands(&outside, to);
        match mode {
            PlacementMode::External => {}
            PlacementMode::Spawned => {
                let exe = std::env::current_exe()?;
                if let Some(spec) = nodes.iter().find(|n| !registry.is_builtin_kind(&n.kind)) {
                    anyhow::bail!(
                        "node `{}` is of kind `{}`, which the railbridge binary does not serve: \
                         place it in-process or external",
                        spec.id,
                        spec.kind
                    );
                }
                for spec in &nodes {
                    let mut cmd = std::process::Command::new(&exe);
                    cmd.arg("node")
                        .arg(&spec.kind)
                        .arg("--run-id")
                        .arg(run.as_str())
                        .arg("--node-id")
                        .arg(spec.id.as_str());
                    for e in endpoints {
                        cmd.arg("--connect").arg(e);
                    }
                    for (flag, value) in tls_args(tls) {
                        cmd.arg(flag).arg(value);
                    }
                    // The secret goes through the environment: a command line
                    // is visible to every user of the machine.
                    cmd.env(auth::SECRET_ENV, secret.to_hex());
                    cmd.arg("--spin-wait-us")
                        .arg(format!("{}", spin_wait.as_micros()));
                    cmd.stdin(Stdio::null())
                        .stdout(Stdio::null())
                        .stderr(Stdio::piped());
                    set_parent_death_signal(&mut cmd);
                    // A process group of its own: Ctrl-C on the terminal reaches the
                    // orchestrator only, which stops after the step and shuts the node down.
                    {
                        use std::os::unix::process::CommandExt;
                        cmd.process_group(0);
                    }
                    let mut child = cmd
                        .spawn()
                        .map_err(|e| anyhow::anyhow!("cannot start node `{}`: {e}", spec.id))?;
                    let stderr = child.stderr.take().expect("stderr is piped");
                    let id = spec.id.clone();
                    let forwarder = std::thread::Builder::new()
                        .name(format!("stderr-{id}"))
                        .spawn(move || {
                            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                                eprintln!("[{id}] {line}");
                            }
                        })?;
                    placed.spawned.push(SpawnedNode {
                        id: spec.id.clone(),
                        child,
                        forwarder: Some(forwarder),
                    });
                }
            }
            PlacementMode::InProcess => {
                for spec in &nodes {
                    let endpoint = registry
                        .kind(&spec.kind)
                        .ok_or_else(|| anyhow::anyhow!("unknown node kind `{}`", spec.kind))?
                        .make(spec.id.clone());
                    let (run, id, secret, cfg) = (
                        run.clone(),
                        spec.id.clone(),
                        secret.clone(),
                        LinkConfig {
                            tls: tls.cloned(),
                            ..LinkConfig::connect_to(endpoints.to_vec())
                        },
                    );
                    debug_assert_eq!(endpoint.node_id(), &id);
                    let shared = shared_session.cloned();
                    let handle = std::thread::Builder::new()
                        .name(format!("node-{id}"))
                        .spawn(move || {
                            let options = ServeOptions {
                                spin_wait,
                                ..ServeOptions::default()
                            };
                            match shared {
                                // On the orchestrator's session zenoh delivers the
                                // query locally: answer it in the delivery callback.
                                Some(session) => link::serve_in_callback(
                                    &session, &run, &secret, endpoint, &options,
                                ),
                                None => {
                                    let session = link::open_session(&cfg)?;
                                    let r =
                                        link::serve(&session, &run, &secret, endpoint, &options);
                                    drop(session);
                                    r
                                }
                            }
                        })?;
                    placed.threads.push((spec.id.clone(), Some(handle)));
                }
            }
        }
        Ok(placed)
    }

    /// Whether `node` is one of ours (a spawned process or an in-process
    /// thread) and still runs. False for an external node: we cannot know.
    pub fn is_running(&mut self, node: &NodeId) -> bool {
        let process = self
            .spawned
            .iter_mut()
            .any(|n| &n.id == node && matches!(n.child.try_wait(), Ok(None)));
        let thread = self
            .threads
            .iter()
            .any(|(id, h)| id == node && h.as_ref().is_some_and(|h| !h.is_finished()));
        process || thread
    }

    /// Fails if a spawned process exited or an in-process node thread ended.
    pub fn check(&mut self) -> Result<(), LinkError> {
        for n in &mut self.spawned {
            if let Ok(Some(status)) = n.child.try_wait() {
                return Err(LinkError::NodeLost {
                    node: n.id.clone(),
                    reason: format!("its process exited ({status})"),
                });
            }
        }
        for (id, handle) in &mut self.threads {
            if handle.as_ref().is_some_and(|h| h.is_finished()) {
                let reason = match handle.take().expect("checked").join() {
                    Ok(Ok(())) => "its thread ended".to_string(),
                    Ok(Err(e)) => format!("its thread ended: {e}"),
                    Err(_) => "its thread panicked".to_string(),
                };
                return Err(LinkError::NodeLost {
                    node: id.clone(),
                    reason,
                });
            }
        }
        Ok(())
    }

    /// Waits (up to `timeout`) for every node to end after a shutdown, then kills what is left.
    pub fn finish(mut self, timeout: Duration) -> anyhow::Result<()> {
        let deadline = std::time::Instant::now() + timeout;
        let mut first_error = None;
        for n in &mut self.spawned {
            loop {
                match n.child.try_wait() {
                    Ok(Some(status)) => {
                        if !status.success() && first_error.is_none() {
                            first_error =
                                Some(anyhow::anyhow!("node `{}` exited with {status}", n.id));
                        }
                        break;
                    }
                    // A stopped process (SIGSTOP) cannot leave by itself: no wait.
                    Ok(None)
                        if std::time::Instant::now() < deadline && !is_stopped(n.child.id()) =>
                    {
                        std::thread::sleep(Duration::from_millis(5))
                    }
                    _ => {
                        let _ = n.child.kill();
                        let _ = n.child.wait();
                        break;
                    }
                }
            }
            if let Some(f) = n.forwarder.take() {
                let _ = f.join();
            }
        }
        for (id, handle) in &mut self.threads {
            if let Some(h) = handle.take() {
                match h.join() {
                    Ok(Ok(())) => {}
                    Ok(Err(e)) => {
                        first_error.get_or_insert_with(|| {
                            anyhow::anyhow!("node `{id}` ended with an error: {e}")
                        });
                    }
                    Err(_) => {
                        first_error.get_or_insert_with(|| anyhow::anyhow!("node `{id}` panicked"));
                    }
                }
            }
        }
        first_error.map_or(Ok(()), Err)
    }
}

impl Drop for Placed {
    fn drop(&mut self) {
        for n in &mut self.spawned {
            if let Ok(None) = n.child.try_wait() {
                let _ = n.child.kill();
            }
            let _ = n.child.wait();
            if let Some(f) = n.forwarder.take() {
                let _ = f.join();
            }
        }
        // In-process threads end by themselves when the orchestrator's session
        // and liveliness token go away (`serve` returns `OrchestratorGone`).
    }
}

#[cfg(target_os = "linux")]
fn set_parent_death_signal(cmd: &mut std::process::Command) {
    use std::os::unix::process::CommandExt;
    // SAFETY: prctl(PR_SET_PDEATHSIG) is async-signal-safe and touches no memory of the parent.
    unsafe {
        cmd.pre_exec(|| {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
}

/// Whether process `pid` is stopped (state `T` or `t` in `/proc/PID/stat`).
#[cfg(target_os = "linux")]
fn is_stopped(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|stat| {
            // The state follows the command name, which is in parentheses and
            // may itself hold spaces or parentheses.
            let rest = &stat[stat.rfind(')')? + 1..];
            rest.split_whitespace().next().map(|s| s == "T" || s == "t")
        })
        .unwrap_or(false)
}

#[cfg(not(target_os = "linux"))]
fn is_stopped(_pid: u32) -> bool {
    false
}

#[cfg(not(target_os = "linux"))]
fn set_parent_death_signal(_cmd: &mut std::process::Command) {}

/// An in-process node the orchestrator serves itself (`in_process_session =
/// "direct"`): its host answers each request on the orchestrator's thread,
/// with no transport between them. A panic of the node ends it, and it is
/// named in the error, as a node whose thread or process died.
pub struct DirectNode {
    id: NodeId,
    endpoint: Box<dyn Endpoint>,
    /// Why the node is gone (it panicked), once it is.
    lost: Option<String>,
}

impl DirectNode {
    /// The node `id` of kind `kind`, made by `registry`.
    pub fn make(registry: &Registry, kind: &str, id: NodeId) -> anyhow::Result<Self> {
        let endpoint = registry
            .kind(kind)
            .ok_or_else(|| anyhow::anyhow!("unknown node kind `{kind}`"))?
            .make(id.clone());
        Ok(Self::new(id, endpoint))
    }

    /// Node `id` served by `endpoint`.
    pub fn new(id: NodeId, endpoint: Box<dyn Endpoint>) -> Self {
        Self {
            id,
            endpoint,
            lost: None,
        }
    }

    /// The node's reply to `request`, or [`LinkError::NodeLost`] if it
    /// panicked (now or before).
    pub fn handle(&mut self, request: &Request) -> Result<Reply, LinkError> {
        if let Some(reason) = &self.lost {
            return Err(LinkError::NodeLost {
                node: self.id.clone(),
                reason: reason.clone(),
            });
        }
        let endpoint = &mut self.endpoint;
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| endpoint.handle(request))).map_err(
            |panic| {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "no message".into());
                let reason = format!("it panicked ({what})");
                self.lost = Some(reason.clone());
                LinkError::NodeLost {
                    node: self.id.clone(),
                    reason,
                }
            },
        )
    }
}

/// The [`Bus`] of a run: one zenoh query per request to a node behind zenoh
/// (the requests of one call in flight together), a direct call for a
/// [`DirectNode`] (made while the queries are in flight).
pub struct NodeBus<'a> {
    /// The orchestrator's link.
    pub orchestra: &'a Orchestra,
    /// Node ids, by index.
    pub nodes: Vec<NodeId>,
    /// The nodes served directly, by index (`None`: behind zenoh).
    pub direct: &'a mut [Option<DirectNode>],
    /// How long a node may take to answer.
    pub timeout: Duration,
    /// Placed nodes, checked while waiting.
    pub placed: &'a mut Placed,
}

impl Bus for NodeBus<'_> {
    fn exchange(&mut self, calls: &[(usize, Request)]) -> anyhow::Result<Vec<Reply>> {
        let mut pending = Vec::with_capacity(calls.len());
        for (i, req) in calls {
            if self.direct[*i].is_none() {
                pending.push(self.orchestra.send(&self.nodes[*i], req)?);
            }
        }
        let mut replies: Vec<Option<Reply>> = Vec::with_capacity(calls.len());
        for (i, req) in calls {
            replies.push(match &mut self.direct[*i] {
                Some(node) => Some(node.handle(req)?),
                None => None,
            });
        }
        let placed = &mut *self.placed;
        let mut pending = pending.into_iter();
        for slot in replies.iter_mut().filter(|r| r.is_none()) {
            let p = pending.next().expect("one query per node behind zenoh");
            let reply = self
                .orchestra
                .receive(p, self.timeout, &mut || placed.check())
                .map_err(|e| match e {
                    // The token of a node whose process still runs vanishes when
                    // its session stops answering (zenoh's lease expires): a
                    // stopped or hung process, not a gone one.
                    LinkError::NodeLost { node, reason } if placed.is_running(&node) => {
                        LinkError::NotAnswering {
                            detail: format!(
                                "its process runs, but its zenoh session stopped answering ({reason})"
                            ),
                            node,
                        }
                    }
                    e => e,
                })?;
            *slot = Some(reply);
        }
        Ok(replies
            .into_iter()
            .map(|r| r.expect("every call answered"))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use railbridge_schemas::ids::RunId;
    use railbridge_schemas::orchestrator_to_node::Command;

    /// A node whose every answer is a panic.
    struct Panicking(NodeId);

    impl Endpoint for Panicking {
        fn kind(&self) -> &str {
            "panicking"
        }
        fn node_id(&self) -> &NodeId {
            &self.0
        }
        fn run_id(&self) -> Option<&RunId> {
            None
        }
        fn handle(&mut self, _: &Request) -> Reply {
            panic!("the model's matrix is singular")
        }
        fn is_shut_down(&self) -> bool {
            false
        }
    }

    /// A direct node that panics is lost, named with the panic's message, on
    /// that request and every later one: the orchestrator goes on to shut the
    /// others down and write its files.
    #[test]
    fn a_direct_node_that_panics_is_lost_and_named() {
        let id = NodeId::new("vehicle").unwrap();
        let mut node = DirectNode::new(id.clone(), Box::new(Panicking(id)));
        let request = Request {
            step: 1,
            iteration: 1,
            time_s: 0.0,
            command: Command::Shutdown,
        };
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let first = node.handle(&request);
        std::panic::set_hook(hook);
        for e in [first.unwrap_err(), node.handle(&request).unwrap_err()] {
            let text = e.to_string();
            assert!(
                text.contains("`vehicle`") && text.contains("the model's matrix is singular"),
                "{text}"
            );
        }
    }
}
