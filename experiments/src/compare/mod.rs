//! `afford compare`: strategies × seeds × trials of the explorer, each model evaluated on a battery of novel-object scenes at checkpoints, aggregated across seeds.
//!
//! A comparison is made of units of work ([`units`]): the battery's scenes ([`battery`], built
//! once and cached) and the runs, one per strategy entry and seed, each an explorer in its own
//! folder ([`runner`]), all of them or a shard's ([`shard`], merged back by [`report`]). The
//! runs' metrics (`metrics.csv`, names from [`crate::metrics`]) are
//! aggregated across seeds ([`aggregate`], with the statistics of [`stats`]) into
//! `aggregate.csv`, the ranking of `summary.md` ([`summary`]) and the learning curves
//! ([`curves`]), with the runs' calibration bins as reliability diagrams ([`reliability`]);
//! [`report`] writes those and merges comparison folders (`afford report`). Its
//! configuration, with the embedded default, is [`config`]; [`export`] writes the batteries as
//! plain files and scores any model on them.

pub mod aggregate;
pub mod battery;
pub mod ceiling;
pub mod config;
pub mod curves;
pub mod effects;
pub mod export;
pub mod reliability;
pub mod report;
pub mod runner;
pub mod shard;
pub mod stats;
pub mod summary;
pub mod units;
