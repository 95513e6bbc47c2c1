//! The seed tree of afford: every random stream of a run, a comparison or a battery is a node
//! derived from one seed given once, by the rules of this crate and no others.
//!
//! # Why a crate of its own
//! The world (`afford-env`), the agent and the studies all derive seeds, and before this crate
//! each did it its own way. The rules now live in one place, so a new branch of the tree (the
//! scenes of a battery that no training run draws, the shards of a distributed comparison, the
//! per-trial generators of a strategy written in Python) is one more call on a [`Seed`], and
//! the derivations already in use keep their values: no number of an existing run changes.
//!
//! # The three rules
//! - [`Seed::branch`]: `mix(seed ^ key)`, with `mix` SplitMix64's finaliser (a bijection with
//!   full avalanche). Keys are stream tags or indices; [`Seed::nth`] spreads an index by the
//!   golden ratio first, so that neighbouring counters land far apart.
//! - [`Seed::labelled`]: the FNV-1a hash of a text label (`battery/0/mug/2`), for nodes named by
//!   things (objects, poses, pixels) rather than counted: adding an object leaves the others'
//!   seeds as they were.
//! - [`Seed::salted`]: a plain XOR with a salt, kept for the one stream that used it (the
//!   synthetic world's grasp draws), whose values tests and benchmarks rely on. New branches use
//!   [`Seed::branch`].
//!
//! The tree itself (which node feeds which) is drawn in docs/design.md#the-seed-tree.
//!
//! ```
//! use afford_seeds::Seed;
//! let run = Seed::new(7);
//! let scene_of_trial_3 = run.branch(0).branch(0x5343_454e_4500_0001).branch(3);
//! assert_eq!(scene_of_trial_3, run.branch(0).branch(0x5343_454e_4500_0001).branch(3));
//! assert_ne!(scene_of_trial_3, run.branch(0).branch(0x5343_454e_4500_0001).branch(4));
//! ```

use rand::SeedableRng;
use rand::rngs::ChaCha12Rng;

/// The golden-ratio increment of SplitMix64.
const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's output function: the increment, then the finaliser.
const fn mix(z: u64) -> u64 {
    let z = z.wrapping_add(GOLDEN);
    let z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    let z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A stable 64-bit FNV-1a hash of `bytes`: the same on every machine and Rust version (for
/// labelled seeds, and for the keys of cached files).
pub const fn fnv1a(bytes: &[u8]) -> u64 {
    let mut hash = 0xcbf2_9ce4_8422_2325_u64;
    let mut i = 0;
    while i < bytes.len() {
        hash = (hash ^ bytes[i] as u64).wrapping_mul(0x0100_0000_01b3);
        i += 1;
    }
    hash
}

/// A node of the seed tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Seed(u64);

impl Seed {
    /// The node of a seed given by the user (a run seed, a battery seed).
    pub const fn new(value: u64) -> Self {
        Self(value)
    }

    /// The node named by `label`: its FNV-1a hash (see [`fnv1a`]).
    pub const fn labelled(label: &str) -> Self {
        Self(fnv1a(label.as_bytes()))
    }

    /// Its value, as the 64-bit seeds of the APIs that take one (`reset(Some(seed))`).
    pub const fn value(self) -> u64 {
        self.0
    }

    /// The child on branch `key`: `mix(self ^ key)`.
    pub const fn branch(self, key: u64) -> Self {
        Self(mix(self.0 ^ key))
    }

    /// The `index`-th child of a counted branch: [`Seed::branch`] by `index · φ·2⁶⁴`.
    pub const fn nth(self, index: u64) -> Self {
        self.branch(index.wrapping_mul(GOLDEN))
    }

    /// `self ^ salt`, unmixed: only for the stream that has always used it (see the crate docs).
    pub const fn salted(self, salt: u64) -> Self {
        Self(self.0 ^ salt)
    }

    /// A generator seeded by this node.
    pub fn rng(self) -> ChaCha12Rng {
        ChaCha12Rng::seed_from_u64(self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_its_reference_values() {
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(Seed::labelled("a").value(), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn mix_is_splitmix64() {
        // SplitMix64 seeded with 0 outputs these first (the increment is applied before the
        // finaliser, so the n-th output is mix((n - 1)·φ)).
        assert_eq!(Seed::new(0).branch(0).value(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(Seed::new(0).nth(1).value(), 0x6e78_9e6a_a1b9_65f4);
    }

    #[test]
    fn branches_of_one_node_differ() {
        let root = Seed::new(42);
        let mut seen = std::collections::HashSet::new();
        for key in 0..1000 {
            assert!(seen.insert(root.branch(key)));
            assert!(seen.insert(root.nth(key + 1000)));
        }
    }
}
