//! `railbridge router --listen EP`: a zenoh router (zenoh's own, from the
//! library) for deployments where the nodes and the orchestrator reach each
//! other only through a relay host. The orchestrator then runs with
//! `--connect EP` (or `[placement] connect = ["EP"]`) and tells its nodes to
//! connect there too. The router only routes: it holds no run secret, and
//! what it forwards is sealed end to end (WIRE.md §3a); with `--tls-*` its
//! links are TLS with mutual authentication.

use railbridge_schemas::link::{self, LinkConfig};
use std::path::PathBuf;

/// Arguments of `railbridge router`.
#[derive(Debug, clap::Args)]
#[command(
    about = "Serve a zenoh router for runs whose nodes reach the orchestrator only through it",
    long_about = "Serves a zenoh router (zenoh's own router, in this process) on the given endpoints \
until it is stopped (Ctrl-C or SIGTERM). Prints one line `railbridge router listening on EP` per \
endpoint on stdout once it is ready (port 0 is replaced by the port the OS picked). Start the \
orchestrator with `railbridge run CASE --connect EP` and the nodes with the printed commands: \
they connect to the router, not to the orchestrator. Requests and replies stay sealed with the \
run's secret, which the router never sees; with --tls-ca/--tls-cert/--tls-key every link to the \
router is TLS with mutual authentication (tls/ endpoints)."
)]
pub struct Args {
    /// Endpoint to listen on, e.g. tcp/0.0.0.0:7447 or tls/192.0.2.1:7447 (repeatable).
    #[arg(long, required = true, value_parser = railbridge_schemas::link::check_endpoint)]
    pub listen: Vec<String>,
    /// TLS: the CA certificate, PEM (with --tls-cert and --tls-key).
    #[arg(long, value_name = "FILE", requires_all = ["tls_cert", "tls_key"])]
    pub tls_ca: Option<PathBuf>,
    /// TLS: the router's certificate, PEM, signed by the CA.
    #[arg(long, value_name = "FILE", requires_all = ["tls_ca", "tls_key"])]
    pub tls_cert: Option<PathBuf>,
    /// TLS: the router's private key, PEM.
    #[arg(long, value_name = "FILE", requires_all = ["tls_ca", "tls_cert"])]
    pub tls_key: Option<PathBuf>,
}

/// Serves the router until the process is stopped.
pub fn run(args: Args) -> anyhow::Result<()> {
    let config = LinkConfig {
        listen: args.listen.clone(),
        connect: Vec::new(),
        tls: link::tls_files(&args.tls_ca, &args.tls_cert, &args.tls_key),
    };
    let session = link::open_session(&config).map_err(|e| {
        crate::input::InputError::new(
            "--listen",
            format!("cannot serve a router on {:?}: {e}", args.listen),
        )
    })?;
    {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        for e in link::listening_endpoints(&session) {
            writeln!(out, "railbridge router listening on {e}")?;
        }
        out.flush()?;
    }
    // The router works on zenoh's threads; this one only keeps the session open.
    loop {
        std::thread::park();
    }
}
