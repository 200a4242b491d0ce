//! No input a peer or a file can give makes the protocol crate panic.
//!
//! Guards every parser of received bytes or text in `railbridge-schemas`:
//! `codec::decode` of every message type (`Request`, `Reply` and the
//! `harness::Recording` a file holds), fed arbitrary bytes and real encodings
//! with bytes flipped, overwritten, inserted, deleted or cut off; the
//! identifiers, key expressions, monitor names, port records and TOML
//! parameters that arrive inside messages; a `Host` (and a replay) driven by
//! any sequence of requests; and, with feature `link` (on whenever the
//! workspace is tested), the authentication trailers (`auth::open_request`,
//! `auth::open_reply`, also as the whole node-side pipeline from payload to
//! sealed reply), the hex readers of the run secret and the node instance,
//! the endpoint check of case files and the node command line
//! (`--idle-timeout-s`, `--spin-wait-us`, `--run-secret`).
//!
//! Errors are fine; a panic is a failure. Every property runs at most 2048
//! cases (512 for most), from a fixed seed, with no failure persistence and no dependence on
//! `PROPTEST_*` variables, so CI sees the same inputs every time.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestCaseError, TestRunner};
use railbridge_schemas::codec::{self, Message};
use railbridge_schemas::harness::{self, NodeHarness, Recorded, Recording, Tolerance};
use railbridge_schemas::host::{Endpoint, Host};
use railbridge_schemas::ids::{NodeId, RunId};
use railbridge_schemas::node_to_orchestrator::{self as n2o, Failure, Interface, Outputs, Reply};
use railbridge_schemas::orchestrator_to_node::{Command, Configure, Exchange, Handshake, Request};
use railbridge_schemas::participant::{Participant, ParticipantError, Setup};
use railbridge_schemas::ports::{Port, PortSpec};
use railbridge_schemas::railway::monitor::Monitor;
use railbridge_schemas::railway::{
    self, LoadJacobian, RailLoad, TrackKinematics, WheelLoad, WheelsetKinematics,
};
use serde::Deserialize;

/// `cases` cases from seed `seed`; every field a `PROPTEST_*` variable could
/// change is set here.
fn config(cases: u32, seed: u64) -> Config {
    Config {
        cases,
        max_local_rejects: 65_536,
        max_global_rejects: 4 * cases,
        max_flat_map_regens: 1_000_000,
        failure_persistence: None,
        source_file: None,
        fork: false,
        timeout: 0,
        max_shrink_time: 30_000,
        max_shrink_iters: 2_000,
        max_default_size_range: 100,
        verbose: 0,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(seed),
        ..Config::default()
    }
}

/// Runs property `test` on `cases` values of `strategy` from seed `seed`
/// (a `TestRunner` of its own: the `proptest!` macro would let `PROPTEST_*`
/// variables change the configuration).
fn property<S: Strategy>(
    cases: u32,
    seed: u64,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) {
    let mut runner = TestRunner::new(config(cases, seed));
    if let Err(e) = runner.run(&strategy, test) {
        panic!("{e}");
    }
}

// ---------------------------------------------------------------- strategies

/// Text as it may arrive: anything, empty, or close to what is expected.
fn text() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(String::new()),
        "\\PC{0,12}",
        any::<String>(),
        "[A-Za-z0-9_-]{1,12}",
        "[ -~]{0,70}",
    ]
}

fn id_text() -> impl Strategy<Value = String> {
    "[A-Za-z0-9_-]{1,16}"
}

fn run_id() -> impl Strategy<Value = RunId> {
    id_text().prop_map(|s| RunId::new(s).expect("the pattern makes valid ids"))
}

fn node_id() -> impl Strategy<Value = NodeId> {
    id_text().prop_map(|s| NodeId::new(s).expect("the pattern makes valid ids"))
}

/// Numbers including the ones that break arithmetic.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        -10.0..10.0f64,
        prop::sample::select(vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e308,
            -1e308,
            1e-320,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
        ]),
    ]
}

fn port() -> impl Strategy<Value = Port> {
    (text(), prop::collection::vec(number(), 0..8)).prop_map(|(n, v)| Port::new(n, v))
}

fn ports() -> impl Strategy<Value = Vec<Port>> {
    prop::collection::vec(port(), 0..4)
}

fn port_spec() -> impl Strategy<Value = PortSpec> {
    (text(), any::<u32>()).prop_map(|(name, len)| PortSpec { name, len })
}

fn command() -> impl Strategy<Value = Command> {
    prop_oneof![
        (run_id(), node_id())
            .prop_map(|(run_id, node_id)| Command::Handshake(Handshake { run_id, node_id })),
        (number(), number(), text()).prop_map(|(time_step_s, alpha, parameters_toml)| {
            Command::Configure(Configure {
                time_step_s,
                alpha,
                parameters_toml,
            })
        }),
        ports().prop_map(|inputs| Command::Initialize(Exchange { inputs })),
        ports().prop_map(|inputs| Command::Advance(Exchange { inputs })),
        Just(Command::Commit),
        Just(Command::Shutdown),
    ]
}

fn request() -> impl Strategy<Value = Request> {
    (any::<u64>(), any::<u32>(), number(), command()).prop_map(
        |(step, iteration, time_s, command)| Request {
            step,
            iteration,
            time_s,
            command,
        },
    )
}

fn reply() -> impl Strategy<Value = Reply> {
    prop_oneof![
        (node_id(), text(), text()).prop_map(|(node_id, kind, software)| {
            Reply::Handshake(n2o::Handshake {
                node_id,
                kind,
                software,
            })
        }),
        (
            prop::collection::vec(port_spec(), 0..3),
            prop::collection::vec(port_spec(), 0..3),
            prop::collection::vec(text(), 0..3),
        )
            .prop_map(|(inputs, outputs, monitors)| {
                Reply::Configured(Interface {
                    inputs,
                    outputs,
                    monitors,
                })
            }),
        (ports(), prop::collection::vec(number(), 0..4))
            .prop_map(|(outputs, monitors)| Reply::Outputs(Outputs { outputs, monitors })),
        Just(Reply::Committed),
        Just(Reply::ShuttingDown),
        (run_id(), node_id(), any::<u64>(), number(), text()).prop_map(
            |(run_id, node_id, step, time_s, message)| {
                Reply::Failed(Failure {
                    run_id,
                    node_id,
                    step,
                    time_s,
                    message,
                })
            }
        ),
    ]
}

fn recording() -> impl Strategy<Value = Recording> {
    (
        node_id(),
        text(),
        prop::collection::vec(
            (request(), reply()).prop_map(|(request, reply)| Recorded { request, reply }),
            0..4,
        ),
    )
        .prop_map(|(node_id, kind, exchanges)| Recording {
            node_id,
            kind,
            exchanges,
        })
}

/// One change to a byte string; positions are taken modulo its length.
#[derive(Debug, Clone)]
enum Edit {
    /// XOR one byte with a non-zero mask.
    Flip(usize, u8),
    /// Overwrite one byte.
    Set(usize, u8),
    /// Insert a byte (0xff makes varints long, 0x00 empty).
    Insert(usize, u8),
    /// Delete a byte.
    Delete(usize),
    /// Keep only the first bytes.
    Truncate(usize),
    /// Repeat a stretch of bytes.
    Duplicate(usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let byte = prop_oneof![any::<u8>(), Just(0x00), Just(0xff), Just(0x80), Just(0x7f)];
    prop_oneof![
        (any::<usize>(), 1..=255u8).prop_map(|(i, m)| Edit::Flip(i, m)),
        (any::<usize>(), byte.clone()).prop_map(|(i, b)| Edit::Set(i, b)),
        (any::<usize>(), byte).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), 1..16usize).prop_map(|(i, n)| Edit::Duplicate(i, n)),
    ]
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(edit(), 1..6)
}

fn apply(bytes: &mut Vec<u8>, edits: &[Edit]) {
    for e in edits {
        let len = bytes.len();
        match *e {
            Edit::Flip(i, m) if len > 0 => bytes[i % len] ^= m,
            Edit::Set(i, b) if len > 0 => bytes[i % len] = b,
            Edit::Insert(i, b) => bytes.insert(i % (len + 1), b),
            Edit::Delete(i) if len > 0 => {
                bytes.remove(i % len);
            }
            Edit::Truncate(i) => bytes.truncate(i % (len + 1)),
            Edit::Duplicate(i, n) if len > 0 => {
                let start = i % len;
                let stretch: Vec<u8> = bytes[start..(start + n).min(len)].to_vec();
                bytes.splice(start..start, stretch);
            }
            _ => {}
        }
    }
}

/// Decodes `bytes` as every message type; panics propagate to proptest.
fn decode_all(bytes: &[u8]) {
    let _ = codec::decode::<Request>(bytes);
    let _ = codec::decode::<Reply>(bytes);
    let _ = codec::decode::<Recording>(bytes);
}

/// Decodes `bytes` as `M` and, if that works, writes and reads it again:
/// what was accepted must encode and decode.
fn decode_and_reencode<M: Message + std::fmt::Debug>(bytes: &[u8]) -> Result<(), TestCaseError> {
    if let Ok(m) = codec::decode::<M>(bytes) {
        let again = codec::encode(&m);
        prop_assert!(
            codec::decode::<M>(&again).is_ok(),
            "{m:?} decoded from {bytes:?} does not decode after encoding"
        );
    }
    Ok(())
}

// ------------------------------------------------------------ the toy node

/// y = gain · u, the state is the last input: enough for every phase of the host.
struct Toy {
    gain: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ToyConfig {
    gain: f64,
}

fn toy_input(inputs: &[Port]) -> Result<f64, ParticipantError> {
    let p = railbridge_schemas::ports::find(inputs, "u")
        .ok_or_else(|| ParticipantError::new("no input port `u`"))?;
    match p.values.as_slice() {
        [u] => Ok(*u),
        other => Err(ParticipantError::new(format!(
            "port `u`: expected 1 value, got {}",
            other.len()
        ))),
    }
}

impl Participant for Toy {
    const KIND: &'static str = "toy";
    type Config = ToyConfig;
    type State = f64;
    fn check(config: &ToyConfig) -> Result<(), ParticipantError> {
        if config.gain.is_finite() {
            Ok(())
        } else {
            Err(ParticipantError::new("gain: expected a finite number"))
        }
    }
    fn configure(_: &Setup, config: ToyConfig) -> Result<Self, ParticipantError> {
        Ok(Self { gain: config.gain })
    }
    fn interface(&self) -> Interface {
        Interface {
            inputs: vec![PortSpec {
                name: "u".into(),
                len: 1,
            }],
            outputs: vec![PortSpec {
                name: "y".into(),
                len: 1,
            }],
            monitors: vec!["u".into()],
        }
    }
    fn initialize(&self, inputs: &[Port]) -> Result<(f64, Outputs), ParticipantError> {
        let u = toy_input(inputs)?;
        Ok((u, self.outputs(u)))
    }
    fn advance(
        &self,
        _: &f64,
        _: f64,
        inputs: &[Port],
        trial: &mut f64,
    ) -> Result<Outputs, ParticipantError> {
        *trial = toy_input(inputs)?;
        Ok(self.outputs(*trial))
    }
}

impl Toy {
    fn outputs(&self, u: f64) -> Outputs {
        Outputs {
            outputs: vec![Port::new("y", vec![self.gain * u])],
            monitors: vec![u],
        }
    }
}

const TOY_NODE: &str = "toy-node";
const TOY_RUN: &str = "toy-run";

/// Requests a toy node may get: mostly in order (small steps, its own ids,
/// good parameters), so that every phase of the host is reached, and
/// sometimes anything.
fn toy_request() -> impl Strategy<Value = Request> {
    let ids = prop_oneof![
        4 => Just((RunId::new(TOY_RUN).unwrap(), NodeId::new(TOY_NODE).unwrap())),
        1 => (run_id(), node_id()),
    ];
    let parameters = prop_oneof![
        4 => Just("gain = 2.0".to_string()),
        1 => Just("gain = nan".to_string()),
        1 => Just("gain = \"x\"".to_string()),
        1 => text(),
    ];
    let inputs = prop_oneof![
        4 => number().prop_map(|u| vec![Port::new("u", vec![u])]),
        1 => ports(),
    ];
    let command = prop_oneof![
        2 => ids.prop_map(|(run_id, node_id)| Command::Handshake(Handshake { run_id, node_id })),
        2 => (
            prop_oneof![4 => Just(0.01), 1 => number()],
            prop_oneof![4 => Just(0.0), 1 => number()],
            parameters,
        )
            .prop_map(|(time_step_s, alpha, parameters_toml)| {
                Command::Configure(Configure {
                    time_step_s,
                    alpha,
                    parameters_toml,
                })
            }),
        2 => inputs.clone().prop_map(|inputs| Command::Initialize(Exchange { inputs })),
        6 => inputs.prop_map(|inputs| Command::Advance(Exchange { inputs })),
        3 => Just(Command::Commit),
        1 => Just(Command::Shutdown),
    ];
    let step = prop_oneof![8 => 0..5u64, 1 => any::<u64>(), 1 => Just(u64::MAX)];
    (step, any::<u32>(), number(), command).prop_map(|(step, iteration, time_s, command)| Request {
        step,
        iteration,
        time_s,
        command,
    })
}

fn toy_host() -> Host<Toy> {
    Host::new(NodeId::new(TOY_NODE).unwrap())
}

// ------------------------------------------------------------ the properties

/// Arbitrary bytes, and arbitrary bytes behind a correct schema version.
#[test]
fn decode_never_panics_on_arbitrary_bytes() {
    let s = (prop::collection::vec(any::<u8>(), 0..256), any::<bool>());
    property(2048, 0x7261_696c_0001, s, |(bytes, versioned)| {
        let mut payload = Vec::new();
        if versioned {
            payload.push(railbridge_schemas::SCHEMA_VERSION as u8);
        }
        payload.extend_from_slice(&bytes);
        decode_all(&payload);
        Ok(())
    });
}

#[test]
fn decode_never_panics_on_a_mutated_request() {
    let s = (request(), edits());
    property(2048, 0x7261_696c_0002, s, |(req, edits)| {
        let mut bytes = codec::encode(&req);
        prop_assert!(codec::decode::<Request>(&bytes).is_ok());
        apply(&mut bytes, &edits);
        decode_all(&bytes);
        decode_and_reencode::<Request>(&bytes)?;
        Ok(())
    });
}

#[test]
fn decode_never_panics_on_a_mutated_reply() {
    let s = (reply(), edits());
    property(2048, 0x7261_696c_0003, s, |(rep, edits)| {
        let mut bytes = codec::encode(&rep);
        prop_assert!(codec::decode::<Reply>(&bytes).is_ok());
        apply(&mut bytes, &edits);
        decode_all(&bytes);
        decode_and_reencode::<Reply>(&bytes)?;
        Ok(())
    });
}

#[test]
fn decode_never_panics_on_a_mutated_recording() {
    let s = (recording(), edits());
    property(1024, 0x7261_696c_0004, s, |(rec, edits)| {
        let mut bytes = codec::encode(&rec);
        prop_assert!(codec::decode::<Recording>(&bytes).is_ok());
        apply(&mut bytes, &edits);
        decode_all(&bytes);
        decode_and_reencode::<Recording>(&bytes)?;
        Ok(())
    });
}

/// Ids, liveliness keys, monitor names, the file names of `FileText`.
#[test]
fn text_parsers_never_panic() {
    let s = (text(), run_id());
    property(512, 0x7261_696c_0005, s, |(s, run)| {
        let _ = s.parse::<NodeId>();
        let _ = s.parse::<RunId>();
        let _ = RunId::new(s.clone());
        if let Some(m) = Monitor::parse(&s) {
            // Text and variant are one-to-one.
            prop_assert_eq!(m.to_string(), s.clone());
            let _ = m.wheelset();
        }
        let key = format!("railbridge/{run}/alive/node/{s}");
        let _ = railbridge_schemas::keys::node_of_alive_key(&run, &key);
        let _ = railbridge_schemas::keys::node_of_alive_key(&run, &s);
        let file = railbridge_schemas::files::FileText {
            path: s.clone(),
            text: String::new(),
        };
        let _ = (file.file_name(), file.stem());
        Ok(())
    });
}

/// Monitor names that are nearly right: a known prefix or suffix around
/// arbitrary text or numbers.
#[test]
fn monitor_names_near_the_real_ones_never_panic() {
    let s = (
        prop::sample::select(vec![
            "",
            "ws",
            "ws1",
            "car1_",
            "deck_uz_m@",
            "deck_uy_m@",
            "deck_az_m_s2@",
            "deck_ay_m_s2@",
            "_",
        ]),
        prop_oneof![
            text(),
            any::<i64>().prop_map(|n| n.to_string()),
            number().prop_map(|x| x.to_string()),
            Just("18446744073709551616".to_string()),
        ],
        prop::sample::select(vec![
            "",
            "_y_m",
            "_left_q_n",
            "_right_y_n",
            "carbody_ay_m_s2",
            "_speed_m_s",
            "traction_n",
            "_",
        ]),
    );
    property(512, 0x7261_696c_0006, s, |(head, middle, tail)| {
        let name = format!("{head}{middle}{tail}");
        if let Some(m) = Monitor::parse(&name) {
            prop_assert_eq!(m.to_string(), name);
        }
        Ok(())
    });
}

/// The railway ports' readers, with any values and record counts.
#[test]
fn port_records_never_panic() {
    let s = (
        ports(),
        prop_oneof![
            text(),
            prop::sample::select(vec![
                railway::WHEELSET_KINEMATICS,
                railway::TRACK_KINEMATICS,
                railway::WHEEL_LOADS,
                railway::RAIL_LOADS,
                railway::WHEEL_LOAD_JACOBIAN,
                "u",
            ])
            .prop_map(String::from),
        ],
        0..8usize,
    );
    property(512, 0x7261_696c_0007, s, |(inputs, name, records)| {
        let _ = railway::read::<WheelsetKinematics>(&inputs, &name, records);
        let _ = railway::read::<TrackKinematics>(&inputs, &name, records);
        let _ = railway::read::<WheelLoad>(&inputs, &name, records);
        let _ = railway::read::<RailLoad>(&inputs, &name, records);
        let _ = railway::read::<LoadJacobian>(&inputs, &name, records);
        for p in &inputs {
            let _ = railway::unpack::<WheelLoad>(&p.name, &p.values, p.values.len() / 6);
        }
        Ok(())
    });
}

/// TOML parameters as they arrive in `Configure`: any text, and TOML with
/// values of any type where numbers are expected.
#[test]
fn toml_parameters_never_panic() {
    let s = (
        text(),
        prop::sample::select(vec!["gain", "x", "", "a.b", "[t]"]),
        prop_oneof![
            text().prop_map(|t| format!("{t:?}")),
            number().prop_map(|x| x.to_string()),
            any::<i64>().prop_map(|n| n.to_string()),
            Just("nan".to_string()),
            Just("-inf".to_string()),
            Just("1979-05-27".to_string()),
            Just("[1, \"a\", {b = 2}]".to_string()),
            Just("{".to_string()),
        ],
    );
    property(512, 0x7261_696c_0008, s, |(s, key, value)| {
        use railbridge_schemas::params;
        let _ = params::from_toml_str::<toml::Table>(&s);
        let _ = params::from_toml_str::<ToyConfig>(&s);
        let doc = format!("{key} = {value}\n");
        let _ = params::from_toml_str::<ToyConfig>(&doc);
        if let Ok(v) = params::from_toml_str::<toml::Value>(&doc) {
            let _ = params::from_value::<ToyConfig>(v.clone());
            let _ = params::to_toml_string(&v);
        }
        let _ = params::ParamError::key(s.clone(), "m")
            .within(&s)
            .to_string();
        Ok(())
    });
}

/// A host answers any sequence of requests without panicking, and
/// nothing but failures once it has shut down.
#[test]
fn a_host_answers_any_sequence_of_requests() {
    let s = (prop::collection::vec(toy_request(), 0..24),);
    property(512, 0x7261_696c_0009, s, |(requests,)| {
        let mut host = toy_host();
        let mut shut_down = false;
        for r in &requests {
            let reply = host.handle(r);
            if shut_down {
                prop_assert!(
                    matches!(reply, Reply::Failed(_)),
                    "{reply:?} after the shutdown"
                );
            }
            if matches!(reply, Reply::ShuttingDown) {
                shut_down = true;
            }
            prop_assert_eq!(host.is_shut_down(), shut_down);
            // What it answers encodes and decodes.
            prop_assert!(codec::decode::<Reply>(&codec::encode(&reply)).is_ok());
        }
        Ok(())
    });
}

/// A replay of any recording, recorded replies of any shape, any tolerance.
#[test]
fn a_replay_of_any_recording_never_panics() {
    let s = (
        prop::collection::vec((toy_request(), reply()), 0..12),
        number(),
        number(),
    );
    property(
        256,
        0x7261_696c_000a,
        s,
        |(exchanges, absolute, relative)| {
            let recording = Recording {
                node_id: NodeId::new(TOY_NODE).unwrap(),
                kind: "toy".into(),
                exchanges: exchanges
                    .into_iter()
                    .map(|(request, reply)| Recorded { request, reply })
                    .collect(),
            };
            let mut h = NodeHarness::over(toy_host(), NodeId::new(TOY_NODE).unwrap());
            let _ = h.replay(&recording, Tolerance { absolute, relative });
            for r in &recording.exchanges {
                let _ = harness::compare(&r.reply, &r.reply, Tolerance::EXACT);
                let _ = harness::command_name(&r.request.command);
            }
            Ok(())
        },
    );
}

/// Feature `link`: the authentication layer, the hex readers, endpoints and
/// the node command line.
#[cfg(feature = "link")]
mod link {
    use super::*;
    use clap::{Args, FromArgMatches};
    use railbridge_schemas::auth::{self, Instance, RunSecret};
    use railbridge_schemas::link::NodeArgs;

    /// A fixed secret (the tests must not depend on the OS's generator for
    /// what they check).
    fn secret(seed: u8) -> RunSecret {
        let hex: String = (0..auth::SECRET_LEN)
            .map(|i| format!("{:02x}", (i as u8).wrapping_mul(31).wrapping_add(seed)))
            .collect();
        RunSecret::from_hex(&hex).unwrap()
    }

    fn instance() -> impl Strategy<Value = Instance> {
        prop_oneof![
            Just(Instance::UNBOUND),
            any::<[u8; auth::INSTANCE_LEN]>().prop_map(Instance),
        ]
    }

    fn re(pattern: &str) -> BoxedStrategy<String> {
        proptest::string::string_regex(pattern)
            .expect("a valid pattern")
            .boxed()
    }

    /// Hex as it may be typed: right, nearly right, or anything.
    fn hex_text(digits: usize) -> impl Strategy<Value = String> {
        prop_oneof![
            text().boxed(),
            re(&format!("[0-9a-fA-F]{{{digits}}}")),
            re(&format!("[-0-9a-fA-F+ ]{{{digits}}}")),
            re(&format!("\\PC{{{digits}}}")),
            re(&format!("[0-9a-f]{{{}}}", digits / 2))
                .prop_map(|h| format!(" {h}{h}\n"))
                .boxed(),
            // Pairs of a digit behind a sign or a space, as integer parsers take them.
            prop::collection::vec(
                (
                    prop_oneof![8 => re("[0-9a-fA-F]"), 1 => re("[-+ ]")],
                    re("[0-9a-f]"),
                ),
                digits / 2
            )
            .prop_map(|pairs| pairs.into_iter().map(|(a, b)| format!("{a}{b}")).collect())
            .boxed(),
            (re(&format!("[0-9a-f]{{{}}}", digits - 2)), re("\\PC"))
                .prop_map(|(h, c)| format!("{h}{c}{c}"))
                .boxed(),
        ]
    }

    /// Numbers as they may be typed on a command line.
    fn number_text() -> impl Strategy<Value = String> {
        prop_oneof![
            text(),
            number().prop_map(|x| x.to_string()),
            number().prop_map(|x| format!("{x:e}")),
            any::<i64>().prop_map(|n| n.to_string()),
            any::<u64>().prop_map(|n| n.to_string()),
            "[-+]?[0-9]{0,8}(\\.[0-9]{0,4})?([eE][-+]?[0-9]{1,4})?",
            prop::sample::select(vec![
                "",
                " ",
                "0",
                "-0",
                "+0",
                "1e6",
                "1e6.0",
                "1000001",
                "0x10",
                "nan",
                "NaN",
                "inf",
                "-inf",
                "infinity",
                "1e-320",
                "18446744073709551616",
                "٣",
            ])
            .prop_map(String::from),
        ]
    }

    fn parse_node_args(args: &[String]) -> Result<NodeArgs, clap::Error> {
        let cmd = NodeArgs::augment_args(clap::Command::new("node").no_binary_name(true));
        let matches = cmd.try_get_matches_from(args)?;
        NodeArgs::from_arg_matches(&matches)
    }

    /// Anything, and payloads of exactly the trailer's length and around it.
    #[test]
    fn open_request_and_reply_never_panic_on_arbitrary_bytes() {
        let s = (
            prop_oneof![
                0..200usize,
                Just(auth::REQUEST_TRAILER_LEN),
                Just(auth::REPLY_TRAILER_LEN),
                (auth::REPLY_TRAILER_LEN - 1)..(auth::REQUEST_TRAILER_LEN + 2)
            ],
            prop::collection::vec(any::<u8>(), 200),
            run_id(),
            node_id(),
            any::<[u8; auth::TAG_LEN]>(),
        );
        property(512, 0x7261_696c_0101, s, |(len, fill, run, node, tag)| {
            let payload = &fill[..len];
            let s = secret(1);
            prop_assert!(auth::open_request(&s, &run, &node, payload).is_none());
            prop_assert!(auth::open_reply(&s, &tag, payload).is_none());
            Ok(())
        });
    }

    /// A sealed request or reply with any change does not open (nor panic);
    /// unchanged, it opens to what was sealed.
    #[test]
    fn a_changed_sealed_payload_never_opens() {
        let s = (
            request(),
            reply(),
            any::<u64>(),
            instance(),
            edits(),
            run_id(),
            node_id(),
        );
        property(
            512,
            0x7261_696c_0102,
            s,
            |(req, rep, sequence, inst, edits, run, node)| {
                let s = secret(2);
                let body = codec::encode(&req);
                let mut sealed = body.clone();
                let tag = auth::seal_request(&s, &run, &node, sequence, &inst, &mut sealed);
                let mut changed = sealed.clone();
                apply(&mut changed, &edits);
                match auth::open_request(&s, &run, &node, &changed) {
                    Some(o) => {
                        prop_assert_eq!(&changed, &sealed, "a changed request opened");
                        prop_assert_eq!(o.body, &body[..]);
                        prop_assert_eq!((o.sequence, o.instance, o.tag), (sequence, inst, tag));
                    }
                    None => prop_assert_ne!(&changed, &sealed, "an unchanged request did not open"),
                }
                let reply_body = codec::encode(&rep);
                let mut sealed = reply_body.clone();
                auth::seal_reply(&s, &tag, &inst, &mut sealed);
                let mut changed = sealed.clone();
                apply(&mut changed, &edits);
                match auth::open_reply(&s, &tag, &changed) {
                    Some((b, i)) => {
                        prop_assert_eq!(&changed, &sealed, "a changed reply opened");
                        prop_assert_eq!((b, i), (&reply_body[..], inst));
                    }
                    None => prop_assert_ne!(&changed, &sealed, "an unchanged reply did not open"),
                }
                Ok(())
            },
        );
    }

    /// What a node does with a payload (open, decode, answer, seal) and what
    /// the orchestrator does with the answer (open, decode), for sealed
    /// requests with changes in them.
    #[test]
    fn the_node_side_pipeline_never_panics() {
        let s = (prop::collection::vec(
            (toy_request(), prop::collection::vec(edit(), 0..3)),
            1..12,
        ),);
        property(512, 0x7261_696c_0103, s, |(requests,)| {
            let s = secret(3);
            let run = RunId::new(TOY_RUN).unwrap();
            let node = NodeId::new(TOY_NODE).unwrap();
            let me = Instance([7; auth::INSTANCE_LEN]);
            let mut host = toy_host();
            for (sequence, (req, edits)) in requests.iter().enumerate() {
                let mut payload = codec::encode(req);
                auth::seal_request(
                    &s,
                    &run,
                    &node,
                    sequence as u64,
                    &Instance::UNBOUND,
                    &mut payload,
                );
                apply(&mut payload, edits);
                let Some(opened) = auth::open_request(&s, &run, &node, &payload) else {
                    continue;
                };
                let reply = match codec::decode::<Request>(opened.body) {
                    Ok(r) => host.handle(&r),
                    Err(e) => host.failure(0, 0.0, e.to_string()),
                };
                let mut answer = codec::encode(&reply);
                auth::seal_reply(&s, &opened.tag, &me, &mut answer);
                let (body, inst) =
                    auth::open_reply(&s, &opened.tag, &answer).expect("a sealed reply opens");
                prop_assert_eq!(inst, me);
                prop_assert!(codec::decode::<Reply>(body).is_ok());
            }
            Ok(())
        });
    }

    /// The run secret and the instance from hex: never a panic, and what
    /// is accepted is exactly the digits (around spaces) of the value.
    #[test]
    fn hex_readers_never_panic() {
        let s = (
            hex_text(2 * auth::SECRET_LEN),
            hex_text(2 * auth::INSTANCE_LEN),
        );
        property(512, 0x7261_696c_0104, s, |(s64, s32)| {
            for text in [&s64, &s32] {
                let t = text.trim();
                let digits_of =
                    |n: usize| t.len() == 2 * n && t.bytes().all(|b| b.is_ascii_hexdigit());
                let secret = RunSecret::from_hex(text);
                let instance = Instance::from_hex(text);
                prop_assert_eq!(secret.is_ok(), digits_of(auth::SECRET_LEN), "{:?}", text);
                prop_assert_eq!(
                    instance.is_ok(),
                    digits_of(auth::INSTANCE_LEN),
                    "{:?}",
                    text
                );
                match secret {
                    Ok(s) => prop_assert_eq!(s.to_hex(), t.to_ascii_lowercase()),
                    Err(e) => prop_assert!(!e.to_string().is_empty()),
                }
                if let Ok(i) = instance {
                    prop_assert_eq!(i.to_hex(), t.to_ascii_lowercase());
                }
            }
            Ok(())
        });
    }

    /// Endpoints as a case file writes them.
    #[test]
    fn endpoint_check_never_panics() {
        let s = (prop_oneof![
            text(),
            (
                prop::sample::select(vec![
                    "tcp",
                    "tls",
                    "udp",
                    "quic",
                    "",
                    "tcp/",
                    "unixsock-stream"
                ]),
                prop_oneof![
                    text(),
                    "[0-9.]{0,16}",
                    Just("[::1]".to_string()),
                    Just("localhost".to_string())
                ],
                prop_oneof![text(), number_text()],
                prop_oneof![
                    Just(String::new()),
                    text().prop_map(|t| format!("#{t}")),
                    text().prop_map(|t| format!("?{t}"))
                ],
            )
                .prop_map(|(p, h, port, rest)| format!("{p}/{h}:{port}{rest}")),
        ],);
        property(512, 0x7261_696c_0105, s, |(s,)| {
            if let Ok(e) = railbridge_schemas::link::check_endpoint(&s) {
                prop_assert_eq!(e, s);
            }
            Ok(())
        });
    }

    /// The node command line: any text for the numeric flags and the
    /// secret; what is accepted makes serve options (`Duration`s, which
    /// panic on a negative, NaN or huge number of seconds).
    #[test]
    fn node_command_line_never_panics() {
        let s = (
            number_text(),
            number_text(),
            prop_oneof![
                3 => Just(secret(4).to_hex()),
                1 => hex_text(2 * auth::SECRET_LEN),
            ],
            prop_oneof![3 => id_text(), 1 => text()],
            any::<bool>(),
        );
        property(
            512,
            0x7261_696c_0106,
            s,
            |(idle, spin, secret_text, run, equals)| {
                let flag = |name: &str, value: &str| -> Vec<String> {
                    if equals {
                        vec![format!("--{name}={value}")]
                    } else {
                        vec![format!("--{name}"), value.to_string()]
                    }
                };
                let mut args = Vec::new();
                args.extend(flag("run-id", &run));
                args.extend(flag("node-id", "n"));
                args.extend(flag("connect", "tcp/127.0.0.1:7447"));
                args.extend(flag("run-secret", &secret_text));
                args.extend(flag("idle-timeout-s", &idle));
                args.extend(flag("spin-wait-us", &spin));
                if let Ok(a) = parse_node_args(&args) {
                    let o = a.serve_options();
                    // (A positive timeout below 1 ns is accepted and becomes zero.)
                    prop_assert!(o.idle_timeout.as_secs_f64() <= 1e6);
                    prop_assert!(o.spin_wait.as_micros() <= 1_000_000);
                }
                Ok(())
            },
        );
    }
}
