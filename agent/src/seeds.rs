//! Deterministic per-trial seeds derived from the run seed, one independent stream per use:
//! the agent's branch of the seed tree (see `afford_seeds` and ARCHITECTURE.md).
//!
//! Every random choice of trial `t` draws from a generator seeded by `(run seed, t, stream)`
//! alone, never from a generator carried across trials. That is what makes a resumed run
//! exact (replaying the log needs no RNG state) and what gives common random numbers: the
//! scene of trial `t` depends only on the run seed and `t`, so every strategy run with the
//! same seed sees the same sequence of scenes.

use afford_seeds::Seed;
use rand::rngs::ChaCha12Rng;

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
    /// The branch key of the stream under a run's node.
    const fn tag(self) -> u64 {
        match self {
            Stream::Scene => 0x5343_454e_4500_0001,
            Stream::Choice => 0x4348_4f49_4345_0002,
            Stream::Fit => 0x4649_5400_0000_0003,
        }
    }
}

/// The node of `stream` at trial `trial` of a run seeded with `seed`: run seed → its mixed node
/// → the stream's tag → the trial.
pub fn node(seed: u64, trial: usize, stream: Stream) -> Seed {
    Seed::new(seed)
        .branch(0)
        .branch(stream.tag())
        .branch(trial as u64)
}

/// The seed of `stream` at trial `trial` of a run seeded with `seed`.
pub fn derive(seed: u64, trial: usize, stream: Stream) -> u64 {
    node(seed, trial, stream).value()
}

/// The scene seed of trial `trial`: the same for every strategy run with `seed`.
pub fn scene_seed(seed: u64, trial: usize) -> u64 {
    derive(seed, trial, Stream::Scene)
}

/// The label of the branch under a trial's choice node that seeds a strategy written outside
/// Rust (a Python callable's `numpy.random.Generator`); the built-in strategies keep drawing
/// from the choice node itself.
pub const FOREIGN_STRATEGY_LABEL: &str = "python";

/// The seed of the generator of a strategy written outside Rust at trial `trial` of a run
/// seeded with `seed`: the trial's choice node, branched by the FNV-1a hash of
/// [`FOREIGN_STRATEGY_LABEL`].
pub fn foreign_strategy_seed(seed: u64, trial: usize) -> u64 {
    node(seed, trial, Stream::Choice)
        .branch(afford_seeds::fnv1a(FOREIGN_STRATEGY_LABEL.as_bytes()))
        .value()
}

/// A generator for `stream` at trial `trial`.
pub fn rng(seed: u64, trial: usize, stream: Stream) -> ChaCha12Rng {
    node(seed, trial, stream).rng()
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

    /// The values of the derivation this module had before the seed tree was one crate, so
    /// every existing run keeps its scenes, choices and fits.
    #[test]
    fn derivation_keeps_its_values() {
        assert_eq!(derive(7, 3, Stream::Scene), 0x627d_896d_acac_a679);
        assert_eq!(derive(7, 3, Stream::Choice), 0x6d9a_b6f9_fcab_a5fd);
        assert_eq!(derive(7, 3, Stream::Fit), 0x7aa3_26cf_ed5d_e3f0);
    }

    #[test]
    fn a_foreign_strategy_draws_from_its_own_branch_of_the_choice_node() {
        let seed = foreign_strategy_seed(7, 3);
        assert_eq!(seed, foreign_strategy_seed(7, 3));
        assert_ne!(seed, derive(7, 3, Stream::Choice));
        assert_ne!(seed, foreign_strategy_seed(7, 4));
    }
}
