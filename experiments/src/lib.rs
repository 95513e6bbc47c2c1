//! The studies of afford: the `afford` command line, run folders, evaluation, aggregation,
//! tables, plots and benchmarks.
//!
//! This is the only crate that prints or writes result files: `env`, `learner` and `agent`
//! return values and errors, and everything a person sees is made here. Every subcommand lives
//! in its own module under [`cmd`]; shared file handling (atomic writes, CSV, run folders) lives
//! in [`io`], charts in [`plot`], and the `afford bench` sections in [`bench`].

pub mod aggregate;
pub mod battery;
pub mod bench;
pub mod cli;
pub mod cmd;
pub mod compare_config;
pub mod config;
pub mod curves;
pub mod env_config;
pub mod explore_run;
pub mod heatmap;
pub mod io;
pub mod learner_csv;
pub mod npy;
pub mod pixel_maps;
pub mod plot;
pub mod reproduce;
pub mod run_folder;
pub mod stats;
pub mod summary;
pub mod table2;
