//! Subcommands of `railbridge` that are not the coupling run itself. Each file
//! holds one subcommand's arguments and its `run` function.

pub mod contact;
pub mod modes;
pub mod plot;
pub mod sweep;
pub mod trains;
pub mod vehicle;
