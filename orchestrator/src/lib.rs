//! # railbridge — the orchestrator
//!
//! The `railbridge` command line and the library behind it, in two wings:
//!
//! - **the coupled run**: [`run`] (case files, placing nodes, the session
//!   lifecycle, the executor and its observers), [`coupling`] (the coupling
//!   engine: fixed-point iterations inside each HHT-α step, convergence
//!   measures, predictor, accelerators), [`problems`] (what a case computes,
//!   as plug-ins: the vehicle–bridge problem and the two-mass oscillator) and
//!   [`registry`] (the one table of node kinds and the table of problems);
//! - **the tools**: [`tools`], every other subcommand (moving-load sweeps,
//!   trains, modes, vehicle and contact analyses, plots, benchmarks, serving
//!   a node by hand).
//!
//! Shared by both: [`input`] (errors in what the user gave, exit code 2),
//! [`validate`] (`railbridge validate` for every kind of case file) and
//! [`progress`] (the progress bar).
//!
//! ## The coupling loop
//!
//! A run advances in fixed steps Δt. Inside step n → n+1 the orchestrator
//! iterates: every participant advances from its committed state at t_n with
//! the current iterate of its inputs and returns its outputs at t_{n+1}; the
//! orchestrator forms the residual r = x̃ − x of the coupling data, tests the
//! convergence measures, accelerates (constant under-relaxation, Aitken or
//! IQN-ILS) and iterates, or tells every participant to commit. See
//! [`coupling`].

pub mod coupling;
pub mod input;
pub mod problems;
pub mod progress;
pub mod registry;
pub mod run;
pub mod safety;
pub mod tools;
pub mod validate;
