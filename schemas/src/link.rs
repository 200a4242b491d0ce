//! The zenoh link: serving a [`Participant`] as a node, and the orchestrator's
//! client side. Feature `link`.
//!
//! Sessions are always opened with explicit endpoints, multicast and gossip
//! scouting off; the orchestrator is a zenoh router that listens (on `tcp/127.0.0.1:0`
//! by default, so the OS picks a free port) and nodes are clients that connect to it. Every
//! request is a zenoh query with [`CongestionControl::Block`] (replies inherit
//! the query's QoS), so nothing is dropped under load.

use crate::auth::{self, Instance, RunSecret};
use crate::codec::{self, CodecError};
use crate::host::{Endpoint, Host};
use crate::ids::{NodeId, RunId};
use crate::keys;
use crate::node_to_orchestrator::Reply;
use crate::orchestrator_to_node::Request;
use crate::participant::Participant;
use std::collections::BTreeSet;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::qos::CongestionControl;
use zenoh::query::{ConsolidationMode, QueryTarget};
use zenoh::sample::SampleKind;

pub use zenoh::Session;

/// Errors of the link.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// Zenoh refused something (opening a session, declaring, querying).
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// A message could not be decoded (including a schema version mismatch).
    #[error("{context}: {source}")]
    Codec {
        /// Which exchange.
        context: String,
        /// What the codec said.
        #[source]
        source: CodecError,
    },
    /// A node disappeared (its liveliness token vanished or its process exited).
    #[error("node `{node}` is gone: {reason}")]
    NodeLost {
        /// The node.
        node: NodeId,
        /// What was observed.
        reason: String,
    },
    /// A node did not answer in time.
    #[error("node `{node}` is not answering: no reply within {waited_s:.1} s")]
    Timeout {
        /// The node.
        node: NodeId,
        /// How long we waited.
        waited_s: f64,
    },
    /// A node whose process (or thread) still runs stopped answering: its
    /// session went silent (a stopped or hung process).
    #[error("node `{node}` is not answering: {detail}")]
    NotAnswering {
        /// The node.
        node: NodeId,
        /// What was observed.
        detail: String,
    },
    /// The orchestrator of the run went away while this node was serving.
    #[error("the orchestrator of run {0} went away")]
    OrchestratorGone(RunId),
    /// Another process serves this node id in the run: this one was refused.
    #[error(
        "refused: another node serves as `{node}` in run {run} (a second node with an existing id)"
    )]
    Refused {
        /// The node id.
        node: NodeId,
        /// The run.
        run: RunId,
    },
}

fn z<E: std::fmt::Display>(e: E) -> LinkError {
    LinkError::Zenoh(e.to_string())
}

/// The files of zenoh's TLS transport with mutual authentication: the
/// certificate authority that every peer's certificate must chain to, and
/// this process's own certificate and private key (PEM files).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TlsFiles {
    /// The CA certificate (PEM) that signs every certificate of the run.
    pub ca_file: std::path::PathBuf,
    /// This process's certificate (PEM), signed by the CA.
    pub cert_file: std::path::PathBuf,
    /// This process's private key (PEM, PKCS#8 or RSA).
    pub key_file: std::path::PathBuf,
}

/// Where a session listens and what it connects to (zenoh endpoints such as
/// `tcp/127.0.0.1:0` or `tls/192.0.2.10:7447`), and its TLS files.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LinkConfig {
    /// Endpoints to listen on.
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// TLS files for `tls/` endpoints (mutual authentication: both sides
    /// present a certificate of the same CA).
    pub tls: Option<TlsFiles>,
}

impl LinkConfig {
    /// Listen on loopback, on a port the OS picks: the orchestrator's default.
    pub fn loopback_listener() -> Self {
        Self {
            listen: vec!["tcp/127.0.0.1:0".into()],
            ..Self::default()
        }
    }
    /// Connect to these endpoints, listen nowhere: a node's default.
    pub fn connect_to(endpoints: Vec<String>) -> Self {
        Self {
            connect: endpoints,
            ..Self::default()
        }
    }
}

/// A JSON string literal (zenoh's configuration is JSON5).
fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The link protocols our sessions speak (`tcp/HOST:PORT`, `tls/HOST:PORT`).
pub const PROTOCOLS: [&str; 2] = ["tcp", "tls"];

/// Checks a zenoh endpoint as a user wrote it: `PROTOCOL/HOST:PORT` with a
/// protocol of [`PROTOCOLS`] and a port in 0..=65535 (0: the OS picks one).
/// Returns the endpoint unchanged, or what is wrong with it.
pub fn check_endpoint(text: &str) -> Result<String, String> {
    let expected =
        "expected an endpoint PROTOCOL/HOST:PORT such as tcp/127.0.0.1:7447 or tls/192.0.2.10:7447";
    let endpoint: zenoh::config::EndPoint = text
        .parse()
        .map_err(|e| format!("{expected}, got `{text}` ({e})"))?;
    let protocol = endpoint.protocol();
    if !PROTOCOLS.contains(&protocol.as_str()) {
        return Err(format!(
            "{expected}, got `{text}`: the protocol `{}` is not one of {}",
            protocol.as_str(),
            PROTOCOLS.join(", ")
        ));
    }
    let address = endpoint.address();
    let port = address
        .as_str()
        .rsplit_once(':')
        .and_then(|(host, port)| (!host.is_empty()).then_some(port))
        .map(str::parse::<u16>);
    match port {
        Some(Ok(_)) => Ok(text.to_string()),
        _ => Err(format!(
            "{expected}, got `{text}`: `{}` is not HOST:PORT with a port 0-65535",
            address.as_str()
        )),
    }
}

/// Opens a zenoh session: explicit endpoints, no multicast or gossip scouting;
/// a router when it listens (the orchestrator, `railbridge router`), a client
/// otherwise (a node, or an orchestrator that connects to a router).
pub fn open_session(cfg: &LinkConfig) -> Result<Session, LinkError> {
    let mode = if cfg.listen.is_empty() {
        "client"
    } else {
        "router"
    };
    let list = |v: &[String]| {
        let items: Vec<String> = v.iter().map(|e| json_string(e)).collect();
        format!("[{}]", items.join(","))
    };
    let tls = match &cfg.tls {
        None => String::new(),
        Some(t) => {
            for (what, path) in [
                ("CA certificate", &t.ca_file),
                ("certificate", &t.cert_file),
                ("private key", &t.key_file),
            ] {
                if !path.is_file() {
                    return Err(LinkError::Zenoh(format!(
                        "TLS {what} {} is not a readable file",
                        path.display()
                    )));
                }
            }
            let p = |p: &std::path::Path| json_string(&p.display().to_string());
            format!(
                r#"transport: {{ link: {{ tls: {{
                    root_ca_certificate: {ca},
                    listen_certificate: {cert}, listen_private_key: {key},
                    connect_certificate: {cert}, connect_private_key: {key},
                    enable_mtls: true,
                }} }} }},"#,
                ca = p(&t.ca_file),
                cert = p(&t.cert_file),
                key = p(&t.key_file),
            )
        }
    };
    let json = format!(
        r#"{{
            mode: "{mode}",
            listen: {{ endpoints: {listen} }},
            connect: {{ endpoints: {connect}, timeout_ms: 10000, exit_on_failure: true }},
            scouting: {{ multicast: {{ enabled: false }}, gossip: {{ enabled: false }} }},
            {tls}
        }}"#,
        listen = list(&cfg.listen),
        connect = list(&cfg.connect),
    );
    let config = zenoh::Config::from_json5(&json).map_err(z)?;
    zenoh::open(config).wait().map_err(z)
}

/// The endpoints a session actually listens on (with the port the OS picked).
pub fn listening_endpoints(session: &Session) -> Vec<String> {
    session
        .info()
        .locators()
        .wait()
        .into_iter()
        .map(|l| l.to_string())
        .collect()
}

/// How many times the orchestrator sends a request again that zenoh closed
/// without a reply while the node is not lost, before it reports the node lost.
pub const MAX_RESENDS: u32 = 200;

/// How long a liveliness token may be gone before its owner counts as lost:
/// a link that breaks and comes back (zenoh reconnects a client by itself;
/// seen with zenoh 1.10.2's TLS link, whose connection is sometimes reset in
/// mid-run) redeclares the token within about a second. A node does not give
/// up on its orchestrator, nor the orchestrator on a node, before this.
pub const PRESENCE_GRACE: Duration = Duration::from_secs(3);

/// How a node serves.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// Give up if no request arrives for this long (the orchestrator is stuck or gone).
    pub idle_timeout: Duration,
    /// Poll for the next request for this long (yielding the CPU between polls)
    /// before blocking: see [`DEFAULT_SPIN_WAIT`].
    pub spin_wait: Duration,
}

/// How long a node polls for its next request, and the orchestrator for a
/// reply, before blocking on the channel. A blocked thread is woken by the OS
/// scheduler, which on an idle virtual machine costs 50–150 µs (CPU idle
/// states) — more than a whole loopback round trip under load. Polling with
/// `yield_now` for a short window keeps the waiting thread awake across the
/// gaps of a coupling iteration and gives the CPU to any runnable thread.
pub const DEFAULT_SPIN_WAIT: Duration = Duration::from_micros(300);

/// Polls `poll` until it yields a value or `window` has passed, yielding the
/// CPU between polls. `None` when the window passed empty.
fn spin_poll<T>(window: Duration, mut poll: impl FnMut() -> Option<T>) -> Option<T> {
    if window.is_zero() {
        return None;
    }
    let start = Instant::now();
    loop {
        if let Some(t) = poll() {
            return Some(t);
        }
        if start.elapsed() >= window {
            return None;
        }
        std::thread::yield_now();
    }
}

impl Default for ServeOptions {
    fn default() -> Self {
        Self {
            idle_timeout: Duration::from_secs(120),
            spin_wait: DEFAULT_SPIN_WAIT,
        }
    }
}

/// What a serving node knows of its run: the run, its own id and instance,
/// the run secret, and the last request sequence it accepted (WIRE.md §3a).
struct Guard {
    run: RunId,
    node: NodeId,
    secret: RunSecret,
    instance: Instance,
    last_sequence: Option<u64>,
}

/// What to do with one query.
enum Verdict {
    /// Not from this run's orchestrator (or a replay): no reply; logged at debug level.
    Ignore(&'static str),
    /// The request is for another instance of this node id: this process was
    /// refused (a second node with an existing id).
    Refused,
    /// Serve it: the body and the tag the reply must cover.
    Serve(Vec<u8>, auth::Tag),
}

impl Guard {
    fn new(run: &RunId, node: &NodeId, secret: &RunSecret) -> Self {
        Self {
            run: run.clone(),
            node: node.clone(),
            secret: secret.clone(),
            instance: Instance::fresh(),
            last_sequence: None,
        }
    }

    fn judge(&mut self, payload: &[u8]) -> Verdict {
        let Some(opened) = auth::open_request(&self.secret, &self.run, &self.node, payload) else {
            return Verdict::Ignore("its authentication tag does not hold");
        };
        if self
            .last_sequence
            .is_some_and(|last| opened.sequence <= last)
        {
            return Verdict::Ignore("it is a replay (its sequence number is not new)");
        }
        if !opened.instance.is_unbound() && opened.instance != self.instance {
            return Verdict::Refused;
        }
        self.last_sequence = Some(opened.sequence);
        Verdict::Serve(opened.body.to_vec(), opened.tag)
    }

    fn refused(&self) -> LinkError {
        LinkError::Refused {
            node: self.node.clone(),
            run: self.run.clone(),
        }
    }
}

/// Serves `endpoint` (a [`Host`] of a participant) as its node of run `run`
/// until a `Shutdown` request, the orchestrator's disappearance, or the idle
/// timeout. Only requests sealed with `secret` by the run's orchestrator are
/// answered (WIRE.md §3a); anything else is ignored and logged at debug level.
///
/// Declares the node's queryable and then its liveliness token (so that the
/// token's appearance means the node is ready), watches the orchestrator's token,
/// and answers each request with one reply.
pub fn serve<E: Endpoint>(
    session: &Session,
    run: &RunId,
    secret: &RunSecret,
    mut endpoint: E,
    options: &ServeOptions,
) -> Result<(), LinkError> {
    let node = endpoint.node_id().clone();
    let mut guard = Guard::new(run, &node, secret);
    let host = &mut endpoint;
    let queryable = session
        .declare_queryable(keys::node_rpc(run, &node))
        .wait()
        .map_err(z)?;
    let presence = NodePresence::announce(session, run, &node, &guard.instance)?;
    let mut last_request = Instant::now();
    loop {
        let polled = spin_poll(options.spin_wait, || queryable.try_recv().ok().flatten());
        let query = match polled.map_or_else(
            || queryable.recv_timeout(Duration::from_millis(100)),
            |q| Ok(Some(q)),
        ) {
            Ok(Some(q)) => q,
            Ok(None) => {
                presence.check(run, last_request, options)?;
                continue;
            }
            Err(e) => return Err(z(e)),
        };
        match answer(host, &mut guard, &query)? {
            Answered::Ignored => presence.check(run, last_request, options)?,
            Answered::Served => last_request = Instant::now(),
            Answered::ShutDown => return Ok(()),
        }
    }
}

/// As [`serve`], but answers every request inside zenoh's delivery callback
/// instead of on this thread: no hand-over to a waiting thread, so no wake-up.
/// Meant for nodes on the orchestrator's own session (in-process placement,
/// `in_process_session = "shared"`), where zenoh delivers a query locally; the
/// participant's work then runs on the thread that delivers the query. This
/// thread only watches for the shutdown, the orchestrator's disappearance and
/// the idle timeout.
pub fn serve_in_callback<E: Endpoint + 'static>(
    session: &Session,
    run: &RunId,
    secret: &RunSecret,
    endpoint: E,
    options: &ServeOptions,
) -> Result<(), LinkError> {
    use std::sync::mpsc;
    let node = endpoint.node_id().clone();
    let guard = Guard::new(run, &node, secret);
    let instance = guard.instance;
    let (events, outcome) = mpsc::channel::<Result<(), LinkError>>();
    let last_request = Arc::new(Mutex::new(Instant::now()));
    // zenoh may call the callback from any of its threads: the host is locked.
    let host = Mutex::new((endpoint, guard));
    let last = last_request.clone();
    let _queryable = session
        .declare_queryable(keys::node_rpc(run, &node))
        .callback(move |query| {
            let mut locked = host.lock().unwrap_or_else(|p| p.into_inner());
            let (host, guard) = &mut *locked;
            match answer(host, guard, &query) {
                Ok(Answered::Ignored) => {}
                Ok(Answered::Served) => {
                    *last.lock().unwrap_or_else(|p| p.into_inner()) = Instant::now();
                }
                Ok(Answered::ShutDown) => {
                    let _ = events.send(Ok(()));
                }
                Err(e) => {
                    let _ = events.send(Err(e));
                }
            }
        })
        .wait()
        .map_err(z)?;
    let presence = NodePresence::announce(session, run, &node, &instance)?;
    loop {
        match outcome.recv_timeout(Duration::from_millis(100)) {
            Ok(result) => return result,
            Err(mpsc::RecvTimeoutError::Disconnected) => return Ok(()),
            Err(mpsc::RecvTimeoutError::Timeout) => {}
        }
        let last = *last_request.lock().unwrap_or_else(|p| p.into_inner());
        presence.check(run, last, options)?;
    }
}

/// What [`answer`] did with a query.
enum Answered {
    /// Not from the run's orchestrator: nothing was sent back.
    Ignored,
    /// Answered.
    Served,
    /// Answered a `Shutdown`: the node is done.
    ShutDown,
}

/// Serves one query: checks that the run's orchestrator sent it, decodes the
/// request, lets `host` handle it and replies (sealed). A request from the
/// orchestrator that cannot be decoded is answered with a failure and then
/// returned as the error; one for another instance of this node id ends the
/// node with [`LinkError::Refused`].
fn answer<E: Endpoint>(
    host: &mut E,
    guard: &mut Guard,
    query: &zenoh::query::Query,
) -> Result<Answered, LinkError> {
    let payload = query
        .payload()
        .map(|p| p.to_bytes().into_owned())
        .unwrap_or_default();
    let (body, tag) = match guard.judge(&payload) {
        Verdict::Serve(body, tag) => (body, tag),
        Verdict::Ignore(why) => {
            tracing::debug!(
                node = %guard.node, run = %guard.run, key = %query.key_expr(), len = payload.len(),
                "ignored a query that is not from this run's orchestrator: {why}"
            );
            return Ok(Answered::Ignored);
        }
        Verdict::Refused => return Err(guard.refused()),
    };
    let (reply, fatal) = match codec::decode::<Request>(&body) {
        Ok(request) => (host.handle(&request), None),
        Err(e) => {
            let reply = crate::host::failure(
                host.run_id(),
                &guard.node,
                0,
                0.0,
                format!("cannot decode the request: {e}"),
            );
            (reply, Some(e))
        }
    };
    let mut bytes = codec::encode(&reply);
    auth::seal_reply(&guard.secret, &tag, &guard.instance, &mut bytes);
    query
        .reply(query.key_expr().clone(), bytes)
        .wait()
        .map_err(z)?;
    if let Some(source) = fatal {
        return Err(LinkError::Codec {
            context: format!("node `{}` receiving a request", guard.node),
            source,
        });
    }
    Ok(if host.is_shut_down() {
        Answered::ShutDown
    } else {
        Answered::Served
    })
}

/// A serving node's liveliness: its own token, and a watch on the
/// orchestrator's. Declared after the node's queryable, so that the token's
/// appearance means the node is ready.
struct NodePresence {
    /// Whether the orchestrator's token was seen, and since when it is gone.
    orchestrator: Arc<Mutex<(bool, Option<Instant>)>>,
    _watch: zenoh::pubsub::Subscriber<()>,
    _token: zenoh::liveliness::LivelinessToken,
}

impl NodePresence {
    fn announce(
        session: &Session,
        run: &RunId,
        node: &NodeId,
        instance: &Instance,
    ) -> Result<Self, LinkError> {
        let orchestrator = Arc::new(Mutex::new((false, None)));
        let watch = orchestrator.clone();
        let _watch = session
            .liveliness()
            .declare_subscriber(keys::orchestrator_alive(run))
            .history(true)
            .callback(move |sample| {
                let mut w = watch.lock().unwrap_or_else(|p| p.into_inner());
                match sample.kind() {
                    SampleKind::Put => *w = (true, None),
                    SampleKind::Delete => w.1 = Some(Instant::now()),
                }
            })
            .wait()
            .map_err(z)?;
        let _token = session
            .liveliness()
            .declare_token(keys::node_alive(run, node, &instance.to_hex()))
            .wait()
            .map_err(z)?;
        Ok(Self {
            orchestrator,
            _watch,
            _token,
        })
    }

    /// Fails once the orchestrator has come and gone (for longer than
    /// [`PRESENCE_GRACE`]), or after the idle timeout.
    fn check(
        &self,
        run: &RunId,
        last_request: Instant,
        options: &ServeOptions,
    ) -> Result<(), LinkError> {
        let (seen, gone) = *self.orchestrator.lock().unwrap_or_else(|p| p.into_inner());
        if seen && gone.is_some_and(|t| t.elapsed() > PRESENCE_GRACE) {
            return Err(LinkError::OrchestratorGone(run.clone()));
        }
        if last_request.elapsed() > options.idle_timeout {
            return Err(LinkError::Zenoh(format!(
                "no request for {} s: giving up",
                options.idle_timeout.as_secs()
            )));
        }
        Ok(())
    }
}

/// Liveliness of the nodes of a run, as seen by the orchestrator: the alive
/// instances of each node id, the instances whose token vanished, and the
/// instance each node is bound to (the one that answered its handshake).
#[derive(Debug, Default)]
struct Presence {
    alive: std::collections::BTreeMap<NodeId, BTreeSet<Instance>>,
    /// Instances whose token vanished, and when.
    lost: std::collections::BTreeMap<(NodeId, Instance), Instant>,
    bound: std::collections::BTreeMap<NodeId, Instance>,
}

impl Presence {
    /// Whether `node` has an instance alive (its bound one, once bound).
    fn is_up(&self, node: &NodeId) -> bool {
        let alive = self.alive.get(node);
        match self.bound.get(node) {
            Some(b) => alive.is_some_and(|a| a.contains(b)),
            None => alive.is_some_and(|a| !a.is_empty()),
        }
    }
}

/// The command line of a node: `--run-id RUN --node-id NODE --connect
/// ENDPOINT [--connect …] --run-secret HEX [--tls-ca F --tls-cert F --tls-key F]
/// [--idle-timeout-s S] [--spin-wait-us US]`. One definition for
/// `railbridge node KIND …` and the thin node binaries.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct NodeArgs {
    /// The run to join (the orchestrator prints it).
    #[arg(long)]
    pub run_id: RunId,
    /// This node's id within the run.
    #[arg(long)]
    pub node_id: NodeId,
    /// Zenoh endpoint of the orchestrator, e.g. tcp/192.0.2.10:7447 or tls/192.0.2.10:7447 (repeatable).
    #[arg(long = "connect", required = true, value_parser = check_endpoint)]
    pub connect: Vec<String>,
    /// The run's secret, 64 hex digits (the orchestrator prints it; spawned nodes get it in
    /// the environment). Requests not sealed with it are ignored (WIRE.md §3a).
    #[arg(long, env = auth::SECRET_ENV, hide_env_values = true, value_parser = run_secret)]
    pub run_secret: RunSecret,
    /// TLS: the CA certificate (PEM) of the run, for tls/ endpoints (with --tls-cert and --tls-key).
    #[arg(long, value_name = "FILE", requires_all = ["tls_cert", "tls_key"])]
    pub tls_ca: Option<std::path::PathBuf>,
    /// TLS: this node's certificate (PEM), signed by the run's CA.
    #[arg(long, value_name = "FILE", requires_all = ["tls_ca", "tls_key"])]
    pub tls_cert: Option<std::path::PathBuf>,
    /// TLS: this node's private key (PEM).
    #[arg(long, value_name = "FILE", requires_all = ["tls_ca", "tls_cert"])]
    pub tls_key: Option<std::path::PathBuf>,
    /// Give up after this many seconds without a request (1e-3 ≤ S ≤ 1e6).
    #[arg(long, default_value_t = DEFAULT_IDLE_TIMEOUT_S, value_parser = timeout_seconds, allow_negative_numbers = true)]
    pub idle_timeout_s: f64,
    /// Poll for the next request this long before blocking, µs (0: block at once; at most 1e6).
    #[arg(long, default_value_t = DEFAULT_SPIN_WAIT.as_micros() as u64, value_parser = clap::value_parser!(u64).range(0..=1_000_000))]
    pub spin_wait_us: u64,
}

/// How long a node waits for a request before it gives up, by default, s.
pub const DEFAULT_IDLE_TIMEOUT_S: f64 = 120.0;

fn run_secret(text: &str) -> Result<RunSecret, String> {
    RunSecret::from_hex(text).map_err(|e| format!("the run secret: {e}"))
}

/// The TLS files of `--tls-ca/--tls-cert/--tls-key` (all three or none; clap checks).
pub fn tls_files(
    ca: &Option<std::path::PathBuf>,
    cert: &Option<std::path::PathBuf>,
    key: &Option<std::path::PathBuf>,
) -> Option<TlsFiles> {
    match (ca, cert, key) {
        (Some(ca), Some(cert), Some(key)) => Some(TlsFiles {
            ca_file: ca.clone(),
            cert_file: cert.clone(),
            key_file: key.clone(),
        }),
        _ => None,
    }
}

/// Shortest timeout a flag or case may give, s: shorter ones would round to
/// no wait at all.
pub const MIN_TIMEOUT_S: f64 = 1e-3;

/// Longest timeout a flag or case may give, s (about 11.6 days).
pub const MAX_TIMEOUT_S: f64 = 1e6;

/// A timeout flag's value: seconds in [`MIN_TIMEOUT_S`, `MAX_TIMEOUT_S`].
pub fn timeout_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && (MIN_TIMEOUT_S..=MAX_TIMEOUT_S).contains(&s) => Ok(s),
        _ => Err(format!(
            "expected seconds, {MIN_TIMEOUT_S} ≤ S ≤ {MAX_TIMEOUT_S:e}, got `{text}`"
        )),
    }
}

impl NodeArgs {
    /// How the node serves.
    pub fn serve_options(&self) -> ServeOptions {
        ServeOptions {
            idle_timeout: Duration::from_secs_f64(self.idle_timeout_s),
            spin_wait: Duration::from_micros(self.spin_wait_us),
        }
    }

    /// Connects to the orchestrator and serves `endpoint` until the run is
    /// over. The error names the node and the run.
    pub fn serve<E: Endpoint>(&self, endpoint: E) -> Result<(), String> {
        let kind = endpoint.kind().to_string();
        let config = LinkConfig {
            tls: tls_files(&self.tls_ca, &self.tls_cert, &self.tls_key),
            ..LinkConfig::connect_to(self.connect.clone())
        };
        let session = open_session(&config).map_err(|e| {
            format!(
                "{kind} node `{}`: cannot connect to {:?}: {e}",
                self.node_id, self.connect
            )
        })?;
        serve(
            &session,
            &self.run_id,
            &self.run_secret,
            endpoint,
            &self.serve_options(),
        )
        .map_err(|e| format!("{kind} node `{}` of run {}: {e}", self.node_id, self.run_id))
    }
}

/// The whole `main` of a thin node binary serving participants of type `P`:
/// parses [`NodeArgs`], connects and serves until the orchestrator shuts the
/// node down. Returns the process exit code: 0 after a shutdown (or
/// `--help`), 2 for bad arguments, 1 for a failure (printed to stderr with the
/// node's name).
pub fn node_main<P: Participant>() -> i32 {
    use clap::{Args as _, FromArgMatches as _};
    // The about texts are set after the arguments: `augment_args` would
    // otherwise put `NodeArgs`'s own doc comment in their place.
    let command = NodeArgs::augment_args(
        clap::Command::new(format!("railbridge-{}-node", P::KIND))
            .version(env!("CARGO_PKG_VERSION")),
    )
    .about(format!(
        "Serves one `{}` node of a railbridge run over zenoh (schemas/WIRE.md).",
        P::KIND
    ))
    .long_about(None)
    .after_help(
        "The orchestrator prints these values for external placement \
         (`railbridge run CASE --placement external`).",
    );
    let parsed = command
        .try_get_matches()
        .and_then(|m| NodeArgs::from_arg_matches(&m));
    let args = match parsed {
        Ok(a) => a,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let id = args.node_id.clone();
    match args.serve(Host::<P>::new(id)) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("{e}");
            1
        }
    }
}

/// The orchestrator's side of the link: its liveliness token, a watch on the
/// nodes' tokens, one querier per node, the run secret that seals every
/// request, and the node instances the run is bound to (WIRE.md §3a).
pub struct Orchestra {
    session: Session,
    run: RunId,
    secret: RunSecret,
    presence: Arc<Mutex<Presence>>,
    queriers: Mutex<std::collections::BTreeMap<NodeId, zenoh::query::Querier<'static>>>,
    /// The sequence number of the last request sent (strictly increasing).
    sequence: std::sync::atomic::AtomicU64,
    spin_wait: Duration,
    _watch: zenoh::pubsub::Subscriber<()>,
    _token: zenoh::liveliness::LivelinessToken,
}

/// A request in flight to one node.
pub struct Pending {
    node: NodeId,
    /// The codec's bytes of the request (sealed anew when it is sent again).
    body: Vec<u8>,
    /// How many times it was sent again after ending without a reply.
    resent: u32,
    /// The tag of the request, which its reply must cover.
    tag: auth::Tag,
    /// The instance the request is for ([`Instance::UNBOUND`]: the first to answer is bound).
    instance: Instance,
    replies: zenoh::handlers::FifoChannelHandler<zenoh::query::Reply>,
}

impl Orchestra {
    /// Declares the orchestrator of run `run` on `session`; its requests are
    /// sealed with `secret`.
    pub fn new(session: Session, run: RunId, secret: RunSecret) -> Result<Self, LinkError> {
        let presence = Arc::new(Mutex::new(Presence::default()));
        let p = presence.clone();
        let run_for_cb = run.clone();
        let watch = session
            .liveliness()
            .declare_subscriber(keys::all_nodes_alive(&run))
            .history(true)
            .callback(move |sample| {
                let key = sample.key_expr().as_str();
                let Some((node, text)) = keys::node_of_alive_key(&run_for_cb, key) else {
                    return;
                };
                let Ok(instance) = Instance::from_hex(text) else {
                    tracing::debug!(key, "ignored a liveliness token that names no instance");
                    return;
                };
                let mut p = p.lock().unwrap_or_else(|e| e.into_inner());
                match sample.kind() {
                    SampleKind::Put => {
                        if p.bound.get(&node).is_some_and(|b| *b != instance) {
                            tracing::warn!(
                                "run {run_for_cb}: refused a second node `{node}` (instance {}): \
                                 the run goes on with the first",
                                instance.to_hex()
                            );
                        }
                        p.alive.entry(node.clone()).or_default().insert(instance);
                        p.lost.remove(&(node, instance));
                    }
                    SampleKind::Delete => {
                        if let Some(a) = p.alive.get_mut(&node) {
                            a.remove(&instance);
                        }
                        p.lost.insert((node, instance), Instant::now());
                    }
                }
            })
            .wait()
            .map_err(z)?;
        let token = session
            .liveliness()
            .declare_token(keys::orchestrator_alive(&run))
            .wait()
            .map_err(z)?;
        Ok(Self {
            session,
            run,
            secret,
            presence,
            queriers: Mutex::new(std::collections::BTreeMap::new()),
            sequence: std::sync::atomic::AtomicU64::new(0),
            spin_wait: DEFAULT_SPIN_WAIT,
            _watch: watch,
            _token: token,
        })
    }

    /// The session.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The run.
    pub fn run(&self) -> &RunId {
        &self.run
    }

    /// The run secret (for the nodes this orchestrator places itself).
    pub fn secret(&self) -> &RunSecret {
        &self.secret
    }

    fn presence(&self) -> std::sync::MutexGuard<'_, Presence> {
        self.presence.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Whether `node` has been seen alive and then lost for longer than
    /// [`PRESENCE_GRACE`]: once bound, its bound instance's token vanished (and
    /// a look-up confirms it is not there: a stranger's token of the same key
    /// that comes and goes changes nothing); before, every instance seen is gone.
    pub fn is_lost(&self, node: &NodeId) -> bool {
        let long_gone = |t: &Instant| t.elapsed() > PRESENCE_GRACE;
        let (bound, lost) = {
            let p = self.presence();
            match p.bound.get(node) {
                Some(b) => (
                    Some(*b),
                    p.lost.get(&(node.clone(), *b)).is_some_and(long_gone),
                ),
                None => (
                    None,
                    !p.is_up(node) && p.lost.iter().any(|((n, _), t)| n == node && long_gone(t)),
                ),
            }
        };
        match (bound, lost) {
            (Some(b), true) if self.token_exists(node, &b) => {
                self.presence().lost.remove(&(node.clone(), b));
                false
            }
            (_, lost) => lost,
        }
    }

    /// Asks zenoh whether the liveliness token of `node`'s `instance` exists.
    fn token_exists(&self, node: &NodeId, instance: &Instance) -> bool {
        let key = keys::node_alive(&self.run, node, &instance.to_hex());
        match self
            .session
            .liveliness()
            .get(&key)
            .timeout(Duration::from_millis(500))
            .wait()
        {
            Ok(replies) => {
                let deadline = Instant::now() + Duration::from_millis(600);
                while let Ok(Some(r)) =
                    replies.recv_timeout(deadline.saturating_duration_since(Instant::now()))
                {
                    if r.result().is_ok() {
                        return true;
                    }
                }
                false
            }
            Err(_) => false,
        }
    }

    /// The instance `node` is bound to, once it answered its first request.
    pub fn bound_instance(&self, node: &NodeId) -> Option<Instance> {
        self.presence().bound.get(node).copied()
    }

    /// Waits until every node of `nodes` is alive, calling `watchdog` between
    /// polls (it may fail, e.g. when a spawned process exited).
    pub fn wait_for_nodes(
        &self,
        nodes: &[NodeId],
        timeout: Duration,
        watchdog: &mut dyn FnMut() -> Result<(), LinkError>,
    ) -> Result<(), LinkError> {
        let start = Instant::now();
        loop {
            let missing: Vec<NodeId> = {
                let p = self.presence();
                nodes.iter().filter(|n| !p.is_up(n)).cloned().collect()
            };
            let Some(first) = missing.first() else {
                return Ok(());
            };
            watchdog()?;
            if start.elapsed() > timeout {
                return Err(LinkError::Timeout {
                    node: first.clone(),
                    waited_s: start.elapsed().as_secs_f64(),
                });
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Sets how long [`Orchestra::receive`] polls for a reply before blocking
    /// (default [`DEFAULT_SPIN_WAIT`]; zero: block at once).
    pub fn set_spin_wait(&mut self, window: Duration) {
        self.spin_wait = window;
    }

    /// Sends `request` to `node` without waiting for the reply, sealed with
    /// the run secret for the node's bound instance (or for any, before it is
    /// bound).
    ///
    /// Uses one declared querier per node (declared at its first request), so
    /// the key expression is resolved once, not at every coupling iteration.
    /// The query goes to every queryable on the node's key: a stranger's
    /// queryable there cannot take the request away from the node, and its
    /// replies are ignored.
    pub fn send(&self, node: &NodeId, request: &Request) -> Result<Pending, LinkError> {
        let mut queriers = self.queriers.lock().unwrap_or_else(|e| e.into_inner());
        if !queriers.contains_key(node) {
            let querier = self
                .session
                .declare_querier(keys::node_rpc(&self.run, node))
                .congestion_control(CongestionControl::Block)
                .express(true)
                .target(QueryTarget::All)
                .consolidation(ConsolidationMode::None)
                .timeout(Duration::from_secs(3600))
                .wait()
                .map_err(z)?;
            queriers.insert(node.clone(), querier);
        }
        drop(queriers);
        self.dispatch(node, codec::encode(request), 0)
    }

    /// Seals `body` for `node` with a fresh sequence number and sends it.
    fn dispatch(&self, node: &NodeId, body: Vec<u8>, resent: u32) -> Result<Pending, LinkError> {
        let instance = self.bound_instance(node).unwrap_or(Instance::UNBOUND);
        let sequence = self
            .sequence
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            + 1;
        let (payload, tag) = self.seal(node, sequence, &instance, body.clone());
        let queriers = self.queriers.lock().unwrap_or_else(|e| e.into_inner());
        let replies = queriers[node].get().payload(payload).wait().map_err(z)?;
        Ok(Pending {
            node: node.clone(),
            body,
            resent,
            tag,
            instance,
            replies,
        })
    }

    /// `request` for `node`, sealed with the run secret and the given
    /// sequence number (an old one makes a replay): for `railbridge conformance`.
    pub fn sealed_with_sequence(&self, node: &NodeId, request: &Request, sequence: u64) -> Vec<u8> {
        let instance = self.bound_instance(node).unwrap_or(Instance::UNBOUND);
        self.seal(node, sequence, &instance, codec::encode(request))
            .0
    }

    /// `body` with its request trailer for `node`, and the tag.
    fn seal(
        &self,
        node: &NodeId,
        sequence: u64,
        instance: &Instance,
        mut body: Vec<u8>,
    ) -> (Vec<u8>, auth::Tag) {
        let tag = auth::seal_request(&self.secret, &self.run, node, sequence, instance, &mut body);
        (body, tag)
    }

    /// Sends `payload` as it is to `node`'s key and counts the replies that
    /// come within `wait`: for `railbridge conformance`, which checks that a
    /// node answers nothing that is not sealed for it (WIRE.md §3a).
    pub fn probe(
        &self,
        node: &NodeId,
        payload: Vec<u8>,
        wait: Duration,
    ) -> Result<usize, LinkError> {
        let replies = self
            .session
            .get(keys::node_rpc(&self.run, node))
            .payload(payload)
            .target(QueryTarget::All)
            .consolidation(ConsolidationMode::None)
            .timeout(wait)
            .wait()
            .map_err(z)?;
        let deadline = Instant::now() + wait + Duration::from_millis(100);
        let mut n = 0;
        while let Ok(Some(r)) =
            replies.recv_timeout(deadline.saturating_duration_since(Instant::now()))
        {
            if r.result().is_ok() {
                n += 1;
            }
        }
        Ok(n)
    }

    /// The reply of `pending` in `reply`, if it is the node's: sealed with the
    /// run secret for this very request, by the node's bound instance (binding
    /// the node to the instance that answered, when it was not bound yet).
    /// Anything else is ignored (logged at debug level).
    fn accept(
        &self,
        pending: &Pending,
        reply: zenoh::query::Reply,
    ) -> Option<Result<Reply, LinkError>> {
        let node = &pending.node;
        let Ok(sample) = reply.into_result() else {
            tracing::debug!(%node, "ignored an error reply to a request of node `{node}`");
            return None;
        };
        let payload = sample.payload().to_bytes();
        let Some((body, instance)) = auth::open_reply(&self.secret, &pending.tag, &payload) else {
            tracing::debug!(%node, len = payload.len(), "ignored a reply that is not the node's (its tag does not hold)");
            return None;
        };
        if pending.instance.is_unbound() {
            let mut p = self.presence();
            let bound = *p.bound.entry(node.clone()).or_insert(instance);
            if bound != instance {
                tracing::warn!(
                    "run {}: refused a second node `{node}` (instance {}): the run goes on with the first",
                    self.run,
                    instance.to_hex()
                );
                return None;
            }
            let others: Vec<String> = p
                .alive
                .get(node)
                .into_iter()
                .flatten()
                .filter(|i| **i != instance)
                .map(|i| i.to_hex())
                .collect();
            for other in others {
                tracing::warn!(
                    "run {}: refused a second node `{node}` (instance {other}): the run goes on with the first",
                    self.run
                );
            }
        } else if instance != pending.instance {
            tracing::debug!(%node, "ignored a reply of another instance of node `{node}`");
            return None;
        }
        Some(
            codec::decode::<Reply>(body).map_err(|source| LinkError::Codec {
                context: format!("reply of node `{node}`"),
                source,
            }),
        )
    }

    /// Waits for the reply of a request sent with [`Orchestra::send`].
    ///
    /// Fails if the node's liveliness token vanishes, if `watchdog` fails, or
    /// after `timeout`. Replies that are not the node's are skipped.
    pub fn receive(
        &self,
        mut pending: Pending,
        timeout: Duration,
        watchdog: &mut dyn FnMut() -> Result<(), LinkError>,
    ) -> Result<Reply, LinkError> {
        let start = Instant::now();
        let polled = spin_poll(self.spin_wait, || {
            let reply = pending.replies.try_recv().ok().flatten()?;
            Some(self.accept(&pending, reply))
        });
        if let Some(Some(result)) = polled {
            return result;
        }
        let mut slice = Duration::from_micros(200);
        loop {
            match pending.replies.recv_timeout(slice) {
                Ok(Some(reply)) => {
                    if let Some(result) = self.accept(&pending, reply) {
                        return result;
                    }
                    continue;
                }
                Ok(None) => {}
                Err(_) if pending.resent < MAX_RESENDS && !self.is_lost(&pending.node) => {
                    // zenoh closed the query without a reply although the node is
                    // alive (seen over TLS: the query never reached the node's
                    // queryable). Every request may be repeated (WIRE.md §6: an
                    // Advance is a pure function of the committed state, a repeated
                    // Commit of the committed step is answered `Committed`), so it
                    // is sent again, sealed anew.
                    tracing::debug!(node = %pending.node, resent = pending.resent + 1, "a request ended without a reply: sent again");
                    watchdog()?;
                    // A broken link takes about a second to come back: back off
                    // to 20 ms between attempts.
                    std::thread::sleep(Duration::from_millis(u64::from(pending.resent.min(20))));
                    let body = std::mem::take(&mut pending.body);
                    pending = self.dispatch(&pending.node, body, pending.resent + 1)?;
                    continue;
                }
                Err(_) => {
                    return Err(LinkError::NodeLost {
                        node: pending.node.clone(),
                        reason: "its request ended without a reply".into(),
                    });
                }
            }
            if self.is_lost(&pending.node) {
                // The reply may have been delivered just before the token vanished.
                while let Ok(Some(reply)) = pending.replies.try_recv() {
                    if let Some(result) = self.accept(&pending, reply) {
                        return result;
                    }
                }
                return Err(LinkError::NodeLost {
                    node: pending.node.clone(),
                    reason: "its liveliness token vanished".into(),
                });
            }
            watchdog()?;
            if start.elapsed() > timeout {
                return Err(LinkError::Timeout {
                    node: pending.node.clone(),
                    waited_s: start.elapsed().as_secs_f64(),
                });
            }
            slice = (slice * 2).min(Duration::from_millis(20));
        }
    }
}
