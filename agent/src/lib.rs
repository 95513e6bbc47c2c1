//! The decisions of afford: candidate pixels, acquisition strategies and the exploration loop.
//!
//! # Design
//! The agent looks at a scene, proposes candidate grasp pixels where the image looks like
//! object ([`candidates`]), describes them with the learner's filter bank, asks the smoothed
//! Beta model for a posterior at each, lets an [`acquisition`] strategy choose one, grasps,
//! and grows its dataset with the descriptor of the point actually reached. Strategies see
//! only posteriors, so each is a few lines behind one trait, and the same loop compares them.
//!
//! The loop is written against a small [`world::World`] trait rather than the simulator, so it
//! runs unchanged on the physics env and on a synthetic Bernoulli problem
//! ([`world::SyntheticWorld`]) whose truth is known: the strategies can be tested in
//! milliseconds and the loop's bookkeeping (resume, invalid trials) without physics.
//!
//! Reproducibility is by construction: every random draw of trial `t` comes from a generator
//! seeded by `(run seed, t, purpose)` ([`seeds`]), never carried over from earlier trials. A
//! resumed run therefore needs only its trial log, and seed `i` shows every strategy the same
//! scenes (common random numbers).
//!
//! # Use
//! - [`ExplorerConfig::validate`] checks a configuration once, into the
//!   [`ValidExplorerConfig`] that the explorer takes.
//! - [`Explorer::builder`]`(config)…`[`build`](ExplorerBuilder::build)`()` builds an explorer
//!   of the physics world ([`GraspWorld`], from `config.env`), or with
//!   [`world`](ExplorerBuilder::world) of any world, with the configured strategy unless
//!   [`strategy`](ExplorerBuilder::strategy) gives another; [`Explorer::step`] runs one trial and returns its [`TrialRecord`];
//!   [`Explorer::model`] is the current [`afford_learner::SmoothedBeta`] (raw descriptors in);
//!   [`Explorer::trials`] the records so far; [`Explorer::finish`] the optional final refit.
//! - [`ExplorerBuilder::resume_from`]`(records)` (or [`Explorer::replay`] one record at a
//!   time) replays a trial log into the
//!   model with the same refits, giving the state the run had after those trials.
//! - [`explorer::decide`] is one decision on the current scene, for callers (benchmarks,
//!   evaluations) that hold a model of their own; [`fixture`] is the benchmarks' decision.
//! - The model before the first fit, and how fits are warm-started: [`model`]. Noise-aware
//!   scoring (the paper's Fig. 8): [`noise_aware`]. File I/O (run folders, the trial log) is
//!   the `experiments` crate's job.

//!
//! # Example
//! Twenty trials of Thompson sampling on the synthetic world, then the final refit:
//! ```
//! use afford_agent::acquisition::StrategySpec;
//! use afford_agent::{Explorer, ExplorerConfig, SyntheticParams, SyntheticWorld};
//!
//! let mut config = ExplorerConfig::new(StrategySpec::Thompson);
//! config.trials = 20;
//! let world = SyntheticWorld::new(SyntheticParams::default())?;
//! let mut explorer = Explorer::builder(config.validate()?).world(world).build()?;
//! while !explorer.is_done() {
//!     let record = explorer.step()?;
//!     assert_eq!(record.strategy, "thompson");
//! }
//! explorer.finish()?;
//! assert_eq!(explorer.trials().len(), 20);
//! # Ok::<(), afford_agent::AgentError>(())
//! ```

pub mod acquisition;
mod batch;
mod builder;
mod candidates;
mod config;
mod error;
mod explorer;
pub mod fixture;
mod foreign_model;
mod grasp_world;
mod image_world;
mod model;
mod noise_aware;
mod perception;
mod record;
pub mod seeds;
mod world;

pub use builder::ExplorerBuilder;
pub use candidates::CandidateParams;
pub use config::{
    ExplorerConfig, LearnerParams, MAX_BATCH, MAX_TRIALS, RefitSchedule, ValidExplorerConfig,
};
pub use error::{AgentError, Result};
pub use explorer::{Decision, Explorer, decide, noisy_posteriors, posteriors_at};
pub use foreign_model::ForeignModel;
pub use grasp_world::GraspWorld;
pub use image_world::{ImageWorld, SceneImage};
pub use model::FitSummary;
pub use perception::{Channel, DepthImage, FeatureParams, Perception, View, hand_turn};
pub use record::TrialRecord;
pub use world::{Outcome, Reason, SYNTHETIC_FEATURES, SyntheticParams, SyntheticWorld, World};
