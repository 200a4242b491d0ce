//! One coupling iteration of the bridge node (the adapter around the FE
//! library) on the paper's six-span viaduct, served in-process by the
//! protocol's `Host`: an `Advance` of step 1 with 4 wheelsets on the deck,
//! repeated (each repetition is a rollback to t₀, as a coupling iteration is).
//! Direct integration (the file's modal damping on 20 modes, and Rayleigh) and
//! modal superposition with 20 modes. Run:
//! `cargo bench -p railbridge-bridge --bench node_step`.

use criterion::{Criterion, criterion_group, criterion_main};
use railbridge_bridge::node::{BridgeNodeConfig, BridgeParticipant, NodeIntegration};
use railbridge_schemas::ids::{NodeId, RunId};
use railbridge_schemas::node_to_orchestrator::Reply;
use railbridge_schemas::orchestrator_to_node::{Command, Configure, Exchange, Handshake, Request};
use railbridge_schemas::participant::Host;
use railbridge_schemas::ports::Port;
use railbridge_schemas::railway::{self, RAIL_LOADS, RailLoad};
use std::hint::black_box;

const VIADUCT: &str = include_str!("../../cases/bridges/six-span-viaduct.toml");

fn req(step: u64, command: Command) -> Request {
    Request {
        step,
        iteration: 1,
        time_s: 0.0,
        command,
    }
}

fn loads() -> Exchange {
    let mut r = Vec::new();
    for x in [75.3, 77.8, 92.3, 94.8] {
        for y in [0.7175, -0.7175] {
            r.push(RailLoad {
                point_m: [x, y, 0.0],
                force_n: [0.0, 2.0e3, -8.5e4],
                moment_n_m: [0.0, 0.0, 0.0],
            });
        }
    }
    Exchange {
        inputs: vec![Port::new(RAIL_LOADS, railway::pack(&r))],
    }
}

fn host(model_toml: String, integration: NodeIntegration) -> Host<BridgeParticipant> {
    let node = NodeId::new("bridge").unwrap();
    let mut h = Host::new(node.clone(), BridgeParticipant::default());
    let hs = Command::Handshake(Handshake {
        run_id: RunId::new("bench").unwrap(),
        node_id: node,
    });
    assert!(matches!(h.handle(&req(0, hs)), Reply::Handshake(_)));
    let cfg = BridgeNodeConfig {
        wheelsets: 4,
        model_name: "six-span viaduct".into(),
        monitor_stations_m: vec![25.0, 75.0, 150.0],
        model_toml,
        integration,
        rigid_track: false,
    };
    let c = Command::Configure(Configure {
        dt_s: 0.002,
        alpha: -0.05,
        parameters_toml: toml::to_string(&cfg).unwrap(),
    });
    assert!(matches!(h.handle(&req(0, c)), Reply::Configured(_)));
    assert!(matches!(
        h.handle(&req(0, Command::Initialize(loads()))),
        Reply::Outputs(_)
    ));
    assert_eq!(h.handle(&req(0, Command::Commit)), Reply::Committed);
    h
}

fn benches(c: &mut Criterion) {
    let rayleigh = VIADUCT.replace(
        "kind = \"modal\"\nratio = 0.01",
        "kind = \"rayleigh\"\nfrequencies_hz = [1.1, 10.0]\nratios = [0.01, 0.01]",
    );
    assert_ne!(rayleigh, VIADUCT);
    for (name, text, integration) in [
        ("direct, Rayleigh", rayleigh, NodeIntegration::Direct),
        (
            "direct, modal damping on 20 modes",
            VIADUCT.to_string(),
            NodeIntegration::Direct,
        ),
        (
            "modal superposition, 20 modes",
            VIADUCT.to_string(),
            NodeIntegration::Modal { modes: 20 },
        ),
    ] {
        let mut h = host(text, integration);
        let ex = loads();
        let advance = req(1, Command::Advance(ex));
        c.bench_function(
            &format!("bridge node: one Advance iteration ({name})"),
            |b| b.iter(|| black_box(h.handle(black_box(&advance)))),
        );
    }
}

criterion_group!(node, benches);
criterion_main!(node);
