//! A fixed decision problem for benchmarks: a real camera image, its candidates, and a model
//! of a given size, so `cargo bench` and `afford bench` time the same thing.

use afford_env::EnvConfig;
use afford_learner::features::NUM_FEATURES;
use afford_learner::{BayesLogisticParams, Dataset, Model, Prior, SmoothedBeta, Standardizer};
use rand::rngs::ChaCha12Rng;
use rand::{RngExt, SeedableRng};

use crate::acquisition::{Acquisition, StrategySpec};
use crate::candidates::CandidateParams;
use crate::error::Result;
use crate::explorer::{Decision, decide};
use crate::grasp_world::GraspWorld;
use crate::perception::FeatureParams;
use crate::world::{Action, World};

/// One scene of the default env, `candidates` candidate pixels on it, and a model of `points`
/// trials at random pixels of that scene: a smoothed Beta with `active` features of equal
/// weight (all 151 when `active` is `None`, as before the first fit), or a logistic model
/// fitted to them ([`DecisionFixture::logistic`]).
pub struct DecisionFixture {
    /// The world, showing the scene.
    pub world: GraspWorld,
    /// The candidate grasps.
    pub candidates: Vec<Action>,
    /// The model.
    pub model: Model,
    /// The strategy.
    pub strategy: Box<dyn Acquisition>,
    /// Score by the noise-averaged posterior.
    pub noise_aware: bool,
}

impl DecisionFixture {
    /// Builds the fixture from `seed` (scene, training pixels and outcomes); each candidate
    /// pixel is tried at `yaws` orientations of the hand (see [`CandidateParams::actions`]).
    pub fn new(
        points: usize,
        active: Option<usize>,
        candidates: usize,
        yaws: u32,
        strategy: StrategySpec,
        seed: u64,
    ) -> Result<Self> {
        let (world, actions, data) =
            scene(points, candidates, yaws, seed, &FeatureParams::default())?;
        let scale = Standardizer::fit(&data);
        let k = active.unwrap_or(NUM_FEATURES).clamp(1, NUM_FEATURES);
        let mut weights = vec![0.0; NUM_FEATURES];
        for i in 0..k {
            weights[i * NUM_FEATURES / k] = 1.0 / k as f64;
        }
        let model = SmoothedBeta::new(data, weights, Prior::default(), Some(scale))?;
        Ok(Self {
            world,
            candidates: actions,
            model: model.into(),
            strategy: strategy.build()?,
            noise_aware: false,
        })
    }

    /// [`DecisionFixture::new`] with a logistic model fitted (prior precision by the evidence)
    /// to the trials, described on every feature of the `features` channels.
    pub fn logistic(
        points: usize,
        candidates: usize,
        yaws: u32,
        strategy: StrategySpec,
        seed: u64,
        features: &FeatureParams,
    ) -> Result<Self> {
        let (world, actions, data) = scene(points, candidates, yaws, seed, features)?;
        let model = BayesLogisticParams::default().fit(&data)?;
        Ok(Self {
            world,
            candidates: actions,
            model: model.into(),
            strategy: strategy.build()?,
            noise_aware: false,
        })
    }

    /// One decision at trial `trial`, seeded by it.
    pub fn decide(&self, trial: usize) -> Result<Decision> {
        let mut rng = ChaCha12Rng::seed_from_u64(trial as u64);
        decide(
            &self.world,
            &self.model,
            self.strategy.as_ref(),
            self.noise_aware
                .then_some(CandidateParams::default().stride),
            &self.candidates,
            trial,
            &mut rng,
        )
    }
}

/// The fixture's world on its scene, the candidate grasps and the training trials (raw
/// descriptors on every feature of `features`' channels).
fn scene(
    points: usize,
    candidates: usize,
    yaws: u32,
    seed: u64,
    features: &FeatureParams,
) -> Result<(GraspWorld, Vec<Action>, Dataset)> {
    let mut world = GraspWorld::new(EnvConfig::default().validate()?, features)?;
    world.reset(seed)?;
    let mut pool = world.candidates(&CandidateParams::default())?;
    if pool.len() < candidates {
        pool = world.candidates(&CandidateParams {
            stride: 1,
            ..Default::default()
        })?;
    }
    let chosen: Vec<[u32; 2]> = (0..candidates)
        .map(|i| pool[i * pool.len() / candidates.max(1) % pool.len()])
        .collect();
    let grasps = CandidateParams {
        yaws,
        ..Default::default()
    };
    grasps.check()?;
    let (w, h) = world.size();
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let pixels: Vec<[u32; 2]> = (0..points)
        .map(|_| [rng.random_range(0..w), rng.random_range(0..h)])
        .collect();
    let d = world.num_features();
    let all: Vec<usize> = (0..d).collect();
    let x = world.describe(&pixels, &all)?;
    let successes: Vec<f64> = (0..points)
        .map(|_| f64::from(u8::from(rng.random::<f64>() < 0.3)))
        .collect();
    let failures = successes.iter().map(|s| 1.0 - s).collect();
    let data = Dataset::from_parts(d, x, successes, failures)?;
    Ok((world, grasps.actions(&chosen), data))
}
