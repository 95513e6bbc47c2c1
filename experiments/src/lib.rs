//! The studies of afford as a library: comparisons of acquisition strategies across seeds,
//! the paper's experiment, batteries of scored scenes, metrics, figures and run folders. The
//! `afford` command line (crate `afford-cli`) is argument parsing and printing over it, and the
//! Python package calls the same functions, so a study means the same from either.
//!
//! Why this shape: the crates below (`env`, `learner`, `agent`) return values and errors and
//! write nothing; here is everything that reads a configuration, writes a result file or
//! draws a figure, grouped by what a caller asks for. Options come as typed structs checked
//! with the configuration files' messages ([`explore_options::ExploreOptions`],
//! [`compare_options::CompareOptions`]); every file is read and written through [`io`] (atomically,
//! one writer per folder); every picture through [`figures`].
//!
//! - [`compare`]: the main study (`afford compare`): batteries, runs, aggregates, effects,
//!   summary, curves, reports.
//! - [`reproduce`]: the paper's experiment end to end (Table II, Fig. 7, Fig. 8).
//! - [`compare_options`]: a comparison's options, resolved.
//! - [`explore_run`] and [`explore_options`]: one explorer into a run folder.
//! - [`metrics`]: the metric kinds and their names.
//! - [`toml_config`] and [`env_config`]: configuration files and their one error style.
//! - [`io`]: atomic writes, logs, run folders, locks, kill points, file formats.
//! - [`figures`]: heat maps, pixel maps, the sinus and filter-bank pictures, one PNG/SVG path.
//! - [`bench`]: the sections of `afford bench`.
//!
//! A tiny comparison, two strategies on one battery, run into a folder:
//!
//! ```
//! use afford_experiments::compare::config::{Overrides, resolve_source};
//! use afford_experiments::compare::runner::{self, Options};
//! use afford_experiments::toml_config::Source;
//!
//! let config = r#"
//! seeds = 2
//! trials = 2
//! checkpoints = [0, 2]
//! strategies = [{ name = "random" }, { name = "greedy" }]
//!
//! [[battery]]
//! name = "novel"
//! objects = ["ball"]
//! poses = 1
//! candidates_per_scene = 2
//! truth_samples = 2
//!
//! [analysis]
//! bootstrap_resamples = 50
//!
//! [explore.learner]
//! restarts = 0
//! max_iter = 5
//! "#;
//! let source = Source::embedded("tiny.toml", config);
//! let (comparison, _) = resolve_source(Some(source), None, &Overrides::default())?;
//! let dir = tempfile::tempdir()?;
//! let (out, cache) = (dir.path().join("cmp"), dir.path().join("cache"));
//! let options = Options { out: &out, cache: &cache, resume: false, jobs: 1, python: None };
//! let summary = runner::run(&comparison, &options)?;
//! assert!(summary.contains("greedy"));
//! assert!(out.join("aggregate.csv").is_file());
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod bench;
pub mod compare;
pub mod compare_options;
pub mod env_config;
pub mod explore_options;
pub mod explore_run;
pub mod figures;
pub mod grasp_log;
pub mod io;
pub mod metrics;
pub mod progress;
pub mod reproduce;
pub mod session;
pub mod toml_config;

// The comparison's modules name these at the crate root.
use io::{folder_lock, npy, run_folder};
