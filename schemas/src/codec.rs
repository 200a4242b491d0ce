//! The one codec entry point: [`encode`] and [`decode`].
//!
//! A message on the wire is the postcard encoding of the pair
//! `(SCHEMA_VERSION: u32, body)`: the version as a postcard varint, then the
//! body. [`decode`] reads the version first and refuses a message of another
//! version with [`CodecError::VersionMismatch`], naming both versions, before it
//! looks at the body. Call sites never name the codec.

use crate::SCHEMA_VERSION;
use serde::{Serialize, de::DeserializeOwned};

mod sealed {
    pub trait Sealed {}
    impl Sealed for crate::orchestrator_to_node::Request {}
    impl Sealed for crate::node_to_orchestrator::Reply {}
    impl Sealed for crate::harness::Recording {}
}

/// A top-level message of the protocol (a request or a reply).
pub trait Message: Serialize + DeserializeOwned + sealed::Sealed {
    /// Name of the edge the message travels, for error messages.
    const EDGE: &'static str;
}
impl Message for crate::orchestrator_to_node::Request {
    const EDGE: &'static str = "orchestrator_to_node";
}
impl Message for crate::node_to_orchestrator::Reply {
    const EDGE: &'static str = "node_to_orchestrator";
}
/// A recording of one node's exchanges (not a message on the wire, but
/// written with the same codec so that its version is checked the same way).
impl Message for crate::harness::Recording {
    const EDGE: &'static str = "recording";
}

/// Why bytes could not be decoded into a message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CodecError {
    /// The peer speaks another schema version.
    #[error(
        "schema version mismatch on {edge}: the peer speaks schema version {theirs}, we speak {ours}"
    )]
    VersionMismatch {
        /// The edge of the message.
        edge: &'static str,
        /// Our [`SCHEMA_VERSION`].
        ours: u32,
        /// The version the bytes carry.
        theirs: u32,
    },
    /// The bytes are not a valid message of our version.
    #[error("malformed {edge} message ({len} bytes): {reason}")]
    Malformed {
        /// The edge of the message.
        edge: &'static str,
        /// Length of the payload.
        len: usize,
        /// What postcard reported.
        reason: String,
    },
}

/// Encodes a message, schema version first.
pub fn encode<M: Message>(message: &M) -> Vec<u8> {
    // Serializing plain data structs into a Vec cannot fail.
    postcard::to_stdvec(&(SCHEMA_VERSION, message))
        .expect("postcard serialization of a protocol message into a Vec cannot fail")
}

/// Decodes a message, checking the schema version first.
pub fn decode<M: Message>(bytes: &[u8]) -> Result<M, CodecError> {
    let malformed = |reason: String| CodecError::Malformed {
        edge: M::EDGE,
        len: bytes.len(),
        reason,
    };
    let (version, body) =
        postcard::take_from_bytes::<u32>(bytes).map_err(|e| malformed(e.to_string()))?;
    if version != SCHEMA_VERSION {
        return Err(CodecError::VersionMismatch {
            edge: M::EDGE,
            ours: SCHEMA_VERSION,
            theirs: version,
        });
    }
    let (message, rest) =
        postcard::take_from_bytes::<M>(body).map_err(|e| malformed(e.to_string()))?;
    if !rest.is_empty() {
        return Err(malformed(format!("{} trailing bytes", rest.len())));
    }
    Ok(message)
}

/// Encodes a message as if it were of schema version `version`: only for tests
/// that play a node built with another version.
#[doc(hidden)]
pub fn encode_with_version<M: Message>(version: u32, message: &M) -> Vec<u8> {
    postcard::to_stdvec(&(version, message))
        .expect("postcard serialization of a protocol message into a Vec cannot fail")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ids::{NodeId, RunId};
    use crate::node_to_orchestrator::{Outputs, Reply};
    use crate::orchestrator_to_node::{Command, Exchange, Handshake, Request};
    use crate::ports::Port;
    use proptest::prelude::*;

    fn advance(values: Vec<f64>) -> Request {
        Request {
            step: 7,
            iteration: 3,
            time_s: 0.25,
            command: Command::Advance(Exchange {
                inputs: vec![Port::new("force", values)],
            }),
        }
    }

    proptest! {
        #[test]
        fn requests_round_trip_bit_exactly(values in proptest::collection::vec(any::<f64>(), 0..20)) {
            let req = advance(values.clone());
            let back: Request = decode(&encode(&req)).unwrap();
            let Command::Advance(ex) = back.command else { panic!("wrong command") };
            let bits: Vec<u64> = ex.inputs[0].values.iter().map(|v| v.to_bits()).collect();
            let want: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
            prop_assert_eq!(bits, want);
        }
    }

    #[test]
    fn another_version_is_refused_with_both_numbers() {
        let bytes = encode_with_version(SCHEMA_VERSION + 1, &Reply::Committed);
        let err = decode::<Reply>(&bytes).unwrap_err();
        assert_eq!(
            err,
            CodecError::VersionMismatch {
                edge: "node_to_orchestrator",
                ours: SCHEMA_VERSION,
                theirs: SCHEMA_VERSION + 1
            }
        );
        let msg = err.to_string();
        assert!(
            msg.contains(&SCHEMA_VERSION.to_string())
                && msg.contains(&(SCHEMA_VERSION + 1).to_string())
        );
    }

    #[test]
    fn garbage_and_trailing_bytes_are_malformed() {
        assert!(matches!(
            decode::<Reply>(&[]),
            Err(CodecError::Malformed { .. })
        ));
        let mut bytes = encode(&Reply::Committed);
        bytes.push(0);
        assert!(matches!(
            decode::<Reply>(&bytes),
            Err(CodecError::Malformed { .. })
        ));
    }

    /// The byte layout documented in WIRE.md, checked literally.
    #[test]
    fn wire_layout_matches_wire_md() {
        assert_eq!(
            SCHEMA_VERSION, 4,
            "WIRE.md's byte examples are of schema version 4"
        );
        // Handshake request: version 4, step 0, iteration 0, time 0.0, Command::Handshake = 0,
        // run id "r", node id "n".
        let req = Request {
            step: 0,
            iteration: 0,
            time_s: 0.0,
            command: Command::Handshake(Handshake {
                run_id: RunId::new("r").unwrap(),
                node_id: NodeId::new("n").unwrap(),
            }),
        };
        assert_eq!(
            encode(&req),
            vec![4, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, b'r', 1, b'n']
        );
        // Outputs reply: version 4, Reply::Outputs = 2, one port "x" with [1.0], one monitor 2.0.
        let rep = Reply::Outputs(Outputs {
            outputs: vec![Port::new("x", vec![1.0])],
            monitors: vec![2.0],
        });
        let mut want = vec![4, 2, 1, 1, b'x', 1];
        want.extend_from_slice(&1.0f64.to_le_bytes());
        want.push(1);
        want.extend_from_slice(&2.0f64.to_le_bytes());
        assert_eq!(encode(&rep), want);
        // Checkpoint request of step 300 (t_n = 0.3 s), iteration 0: step as
        // the varint AC 02, Command::Checkpoint = 6, no fields.
        let req = Request {
            step: 300,
            iteration: 0,
            time_s: 0.3,
            command: Command::Checkpoint,
        };
        let mut want = vec![4, 0xAC, 0x02, 0];
        want.extend_from_slice(&0.3f64.to_le_bytes());
        want.push(6);
        assert_eq!(encode(&req), want);
        // Its reply: Reply::Checkpoint = 6, kind "bridge", state of 3 bytes.
        let rep = Reply::Checkpoint(crate::checkpoint::Snapshot {
            kind: "bridge".into(),
            state: vec![1, 2, 3],
        });
        let mut want = vec![4, 6, 6];
        want.extend_from_slice(b"bridge");
        want.extend_from_slice(&[3, 1, 2, 3]);
        assert_eq!(encode(&rep), want);
        // Restore of that snapshot: Command::Restore = 7 and the snapshot;
        // its reply Reply::Restored = 7.
        let req = Request {
            step: 300,
            iteration: 0,
            time_s: 0.3,
            command: Command::Restore(crate::checkpoint::Snapshot {
                kind: "bridge".into(),
                state: vec![1, 2, 3],
            }),
        };
        let bytes = encode(&req);
        assert_eq!(
            &bytes[12..],
            &[7, 6, b'b', b'r', b'i', b'd', b'g', b'e', 3, 1, 2, 3]
        );
        assert_eq!(encode(&Reply::Restored), vec![4, 7]);
        // A window of steps 11 and 12 from t_n = 1.0 s, iteration 1:
        // Command::AdvanceWindow = 8, 2 steps, each one port "u" of one value;
        // its reply Reply::WindowOutputs = 8, the outputs of both steps.
        let f = |v: f64| v.to_le_bytes().to_vec();
        let req = Request {
            step: 11,
            iteration: 1,
            time_s: 1.0,
            command: Command::AdvanceWindow(crate::orchestrator_to_node::Window {
                steps: vec![
                    crate::orchestrator_to_node::Exchange {
                        inputs: vec![Port::new("u", vec![1.0])],
                    },
                    crate::orchestrator_to_node::Exchange {
                        inputs: vec![Port::new("u", vec![2.0])],
                    },
                ],
            }),
        };
        let want = [
            vec![4, 11, 1],
            f(1.0),
            vec![8, 2, 1, 1, b'u', 1],
            f(1.0),
            vec![1, 1, b'u', 1],
            f(2.0),
        ]
        .concat();
        assert_eq!(encode(&req), want);
        let rep = Reply::WindowOutputs(vec![
            Outputs {
                outputs: vec![Port::new("x", vec![1.0])],
                monitors: vec![],
            },
            Outputs {
                outputs: vec![Port::new("x", vec![3.0])],
                monitors: vec![],
            },
        ]);
        let want = [
            vec![4, 8, 2, 1, 1, b'x', 1],
            f(1.0),
            vec![0, 1, 1, b'x', 1],
            f(3.0),
            vec![0],
        ]
        .concat();
        assert_eq!(encode(&rep), want);
    }
}
