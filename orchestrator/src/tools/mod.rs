//! The standalone tools of `railbridge`: every subcommand that is not a
//! coupled run. Each file holds one subcommand's arguments and its `run`
//! function; the physics and the design rules they apply live in the node
//! libraries, the tools read files and write results.
//!
//! | file | subcommand |
//! |---|---|
//! | `sweep.rs` | `railbridge sweep`: moving-load design checks (EN 1991-2) |
//! | `trains.rs` | `railbridge trains`: the train library |
//! | `track.rs` | `railbridge track irregularities`: track irregularities of a case, and their spectra |
//! | `modes.rs` | `railbridge modes`: FE modal analysis of a bridge |
//! | `vehicle.rs` | `railbridge vehicle`: statics, modes and hunting of a vehicle |
//! | `contact.rs` | `railbridge contact`: contact tables, patches, sweeps |
//! | `plot.rs` | `railbridge plot`: time histories of runs (drawing in `chart.rs`) |
//! | `safety.rs` | `railbridge safety`: running-safety assessment of a run |
//! | `study/` | `railbridge study`: parametric studies, bisections (characteristic wind curves), Slurm arrays |
//! | `bench.rs` | `railbridge bench`: benchmarks that print figures (`link`) |
//! | `scaling.rs` | `railbridge bench scaling`: the cost of a coupled case against cars, bridge model and window |
//! | `certs.rs` | throwaway TLS certificates (`bench link --tls`, tests) |
//! | `conformance.rs` | `railbridge conformance`: an external node through the node contract |
//! | `node.rs` | `railbridge node`: serve one node by hand |
//! | `router.rs` | `railbridge router`: a zenoh router between nodes and the orchestrator |

pub mod bench;
pub mod certs;
pub mod chart;
pub mod conformance;
pub mod contact;
pub mod modes;
pub mod node;
pub mod plot;
pub mod router;
pub mod safety;
pub mod scaling;
pub mod study;
pub mod sweep;
pub mod track;
pub mod trains;
pub mod vehicle;
