//! The `afford` command line as a library: argument parsing ([`run`]) and one module per
//! subcommand over the study library `afford_experiments`. The `afford` binary and the Python
//! package's `afford` console script both call [`run`], so both are the same program.

mod args;
mod cli;
mod cmd;

pub use cli::run;
