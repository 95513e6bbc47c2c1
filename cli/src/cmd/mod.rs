//! One module per `afford` subcommand: its clap `Args` and its `run`.

pub mod battery;
pub mod bench;
pub mod compare;
pub mod eval;
pub mod explore;
pub mod features;
pub mod grasp;
pub mod learner;
pub mod map;
pub mod objects;
pub mod render;
pub mod report;
pub mod reproduce;
pub mod session;
pub mod sinus;
pub mod truth;
