//! The plants and scenarios of the FLOP thesis, each a `plant!` invocation, and the
//! scenarios the command-line programs run.

pub mod cartpole;
pub mod config;
pub mod scalar;
