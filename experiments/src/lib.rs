//! The studies of afford: the `afford` command line, run folders, evaluation, aggregation,
//! tables, plots and benchmarks.
//!
//! This is the only crate that prints or writes result files: `env`, `learner` and `agent`
//! return values and errors, and everything a person sees is made here. Every subcommand lives
//! in its own module under [`cmd`] (its arguments and calls); the studies themselves live in
//! [`compare`] and [`reproduce`], shared file handling (atomic writes, CSV, run folders) in
//! [`io`], configuration files in [`toml_config`], metric names in [`metrics`], charts in
//! [`plot`], and the `afford bench` sections in [`bench`].

pub mod bench;
pub mod cli;
pub mod cmd;
pub mod compare;
pub mod depth_input;
pub mod derived_store;
pub mod env_config;
pub mod explore_run;
pub mod folder_lock;
pub mod heatmap;
pub mod io;
pub mod kill_point;
pub mod learner_csv;
pub mod metrics;
pub mod npy;
pub mod pixel_maps;
pub mod plot;
pub mod png;
pub mod reproduce;
pub mod run_folder;
pub mod session;
pub mod toml_config;
