//! The decisions of afford: candidate pixels, acquisition strategies and the exploration loop.

pub mod acquisition;
pub mod candidates;
pub mod error;
pub mod noise_aware;
pub mod record;
pub mod seeds;
pub mod world;
