//! Key expressions. Every key of a run lives under `railbridge/<run-id>/`.
//!
//! | key | what |
//! |---|---|
//! | `railbridge/<run>/node/<node>/rpc` | the node's queryable: requests in, replies out |
//! | `railbridge/<run>/alive/node/<node>/<instance>` | the liveliness token of one serving process of the node (`<instance>`: its nonce, 32 hex digits) |
//! | `railbridge/<run>/alive/orchestrator` | the orchestrator's liveliness token |
//! | `railbridge/<run>/bench/echo` | an echo queryable used only by `railbridge bench link` |

use crate::ids::{NodeId, RunId};

/// Prefix of every key of the project.
pub const ROOT: &str = "railbridge";

/// Prefix of every key of run `run`: `railbridge/<run>`.
pub fn run_prefix(run: &RunId) -> String {
    format!("{ROOT}/{run}")
}

/// The request–reply key of node `node`.
pub fn node_rpc(run: &RunId, node: &NodeId) -> String {
    format!("{ROOT}/{run}/node/{node}/rpc")
}

/// The liveliness token of the serving process `instance` (its nonce in hex)
/// of node `node`.
pub fn node_alive(run: &RunId, node: &NodeId, instance: &str) -> String {
    format!("{ROOT}/{run}/alive/node/{node}/{instance}")
}

/// All node liveliness tokens of a run (for a liveliness subscriber).
pub fn all_nodes_alive(run: &RunId) -> String {
    format!("{ROOT}/{run}/alive/node/*/*")
}

/// The liveliness token of the orchestrator of a run.
pub fn orchestrator_alive(run: &RunId) -> String {
    format!("{ROOT}/{run}/alive/orchestrator")
}

/// The echo queryable of the link benchmark.
pub fn bench_echo(run: &RunId) -> String {
    format!("{ROOT}/{run}/bench/echo")
}

/// The node id and the instance text at the end of a node liveliness key, if
/// `key` is one of run `run`.
pub fn node_of_alive_key<'k>(run: &RunId, key: &'k str) -> Option<(NodeId, &'k str)> {
    let prefix = format!("{ROOT}/{run}/alive/node/");
    let (node, instance) = key.strip_prefix(&prefix)?.split_once('/')?;
    Some((NodeId::new(node).ok()?, instance))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_scoped_by_run() {
        let run = RunId::new("r1").unwrap();
        let node = NodeId::new("mass1").unwrap();
        assert_eq!(node_rpc(&run, &node), "railbridge/r1/node/mass1/rpc");
        let key = node_alive(&run, &node, "00ff");
        assert_eq!(key, "railbridge/r1/alive/node/mass1/00ff");
        assert_eq!(node_of_alive_key(&run, &key), Some((node.clone(), "00ff")));
        let other = RunId::new("r2").unwrap();
        assert_eq!(node_of_alive_key(&other, &key), None);
    }
}
