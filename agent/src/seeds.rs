//! Deterministic per-trial seeds derived from the run seed, one independent stream per use.
//!
//! Every random choice of trial `t` draws from a generator seeded by `(run seed, t, stream)`
//! alone, never from a generator carried across trials. That is what makes a resumed run
//! exact (replaying the log needs no RNG state) and what gives common random numbers: the
//! scene of trial `t` depends only on the run seed and `t`, so every strategy run with the
//! same seed sees the same sequence of scenes.

use rand::SeedableRng;
use rand::rngs::StdRng;

/// The independent uses of randomness in a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// The scene: object, pose, light and camera jitter, and the env's control noise.
    Scene,
    /// The acquisition strategy's draws and tie-breaks.
    Choice,
    /// The random restarts of a bandwidth refit.
    Fit,
}

impl Stream {
    fn tag(self) -> u64 {
        match self {
            Stream::Scene => 0x5343_454e_4500_0001,
            Stream::Choice => 0x4348_4f49_4345_0002,
            Stream::Fit => 0x4649_5400_0000_0003,
        }
    }
}

/// SplitMix64's finaliser: a bijective mix of 64 bits with full avalanche.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of `stream` at trial `trial` of a run seeded with `seed`.
pub fn derive(seed: u64, trial: usize, stream: Stream) -> u64 {
    mix(mix(mix(seed) ^ stream.tag()) ^ trial as u64)
}

/// The scene seed of trial `trial`: the same for every strategy run with `seed`.
pub fn scene_seed(seed: u64, trial: usize) -> u64 {
    derive(seed, trial, Stream::Scene)
}

/// A generator for `stream` at trial `trial`.
pub fn rng(seed: u64, trial: usize, stream: Stream) -> StdRng {
    StdRng::seed_from_u64(derive(seed, trial, stream))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_and_trials_give_distinct_seeds() {
        let mut seen = std::collections::HashSet::new();
        for seed in 0..4 {
            for trial in 0..50 {
                for stream in [Stream::Scene, Stream::Choice, Stream::Fit] {
                    assert!(seen.insert(derive(seed, trial, stream)));
                }
            }
        }
    }

    #[test]
    fn derivation_is_a_pure_function() {
        assert_eq!(scene_seed(7, 3), scene_seed(7, 3));
        assert_ne!(scene_seed(7, 3), scene_seed(8, 3));
    }
}
