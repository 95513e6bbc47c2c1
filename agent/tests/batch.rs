//! Batch exploration on the synthetic world: a batch of one is the single-trial loop, a batch's
//! bytes do not depend on the thread count, a batch never repeats a candidate of one image,
//! and a run resumed mid-round continues as the uninterrupted one.

use afford_agent::acquisition::StrategySpec;
use afford_agent::{
    Explorer, ExplorerConfig, Outcome, SyntheticParams, SyntheticWorld, TrialRecord,
    ValidExplorerConfig, World,
};
use afford_env::Action;

fn config(strategy: StrategySpec, trials: usize, batch: usize) -> ValidExplorerConfig {
    let mut config = ExplorerConfig::new(strategy);
    config.trials = trials;
    config.seed = 11;
    config.batch = batch;
    config.refit.first = 8;
    config.validate().unwrap()
}

fn noisy() -> SyntheticWorld {
    SyntheticWorld::new(SyntheticParams {
        noise: 0.004,
        invalid_rate: 0.05,
        ..SyntheticParams::default()
    })
    .unwrap()
}

fn records<W: World>(config: ValidExplorerConfig, world: W) -> Vec<TrialRecord> {
    let mut explorer = Explorer::builder(config).world(world).build().unwrap();
    while !explorer.is_done() {
        explorer.step().unwrap();
    }
    explorer.trials().to_vec()
}

const STRATEGIES: [StrategySpec; 4] = [
    StrategySpec::Thompson,
    StrategySpec::Random,
    StrategySpec::Ucb { kappa: 2.0 },
    StrategySpec::Greedy,
];

#[test]
fn a_batch_of_one_is_the_loop_of_single_decisions() {
    for strategy in STRATEGIES {
        let batched = records(config(strategy, 30, 1), noisy());
        let mut explorer = Explorer::builder(config(strategy, 30, 1))
            .world(noisy())
            .build()
            .unwrap();
        for trial in 0..30 {
            let seed = afford_agent::seeds::scene_seed(11, trial);
            let object = explorer.world_mut().reset(seed).unwrap();
            let (candidates, decision) = explorer.decide_next().unwrap();
            let outcome: Outcome = explorer
                .world_mut()
                .grasp(Action::turned(decision.pixel, decision.yaw))
                .unwrap();
            explorer
                .record_outcome(object, candidates.len(), &decision, outcome)
                .unwrap();
        }
        assert_eq!(batched, explorer.trials(), "{}", strategy.name());
    }
}

#[test]
fn a_batch_gives_the_same_records_at_one_and_two_threads() {
    for strategy in STRATEGIES {
        let at = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| records(config(strategy, 37, 8), noisy()))
        };
        let one = at(1);
        assert_eq!(one.len(), 37);
        assert_eq!(one, at(2), "{}", strategy.name());
        let single = records(config(strategy, 37, 1), noisy());
        assert_eq!(
            one[..8].iter().map(|r| r.scene_seed).collect::<Vec<_>>(),
            single[..8].iter().map(|r| r.scene_seed).collect::<Vec<_>>()
        );
        if strategy.name() != "random" {
            assert_ne!(
                one,
                single,
                "{}: a batch learns between rounds only",
                strategy.name()
            );
        }
    }
}

/// The synthetic world showing one scene whatever the seed: every world of a round sees the
/// same image.
#[derive(Clone)]
struct OneScene(SyntheticWorld);

impl World for OneScene {
    fn reset(&mut self, _scene_seed: u64) -> afford_agent::Result<String> {
        self.0.reset(7)
    }
    fn size(&self) -> (u32, u32) {
        self.0.size()
    }
    fn saturation(&self) -> &[f32] {
        self.0.saturation()
    }
    fn mask(&self) -> Option<&[bool]> {
        self.0.mask()
    }
    fn num_features(&self) -> usize {
        self.0.num_features()
    }
    fn describe(&self, p: &[[u32; 2]], f: &[usize]) -> afford_agent::Result<Vec<f64>> {
        self.0.describe(p, f)
    }
    fn control_noise(&self) -> f64 {
        self.0.control_noise()
    }
    fn offset_pixel(&self, pixel: [u32; 2], offset: [f64; 2]) -> [u32; 2] {
        self.0.offset_pixel(pixel, offset)
    }
    fn grasp(&mut self, action: Action) -> afford_agent::Result<Outcome> {
        self.0.grasp(action)
    }
}

#[test]
fn a_batch_never_repeats_a_candidate_of_one_image() {
    for strategy in [
        StrategySpec::Greedy,
        StrategySpec::Ucb { kappa: 2.0 },
        StrategySpec::BayesUcb,
        StrategySpec::MaxVariance,
        StrategySpec::EpsilonGreedy { epsilon: 0.1 },
    ] {
        let world = OneScene(SyntheticWorld::new(SyntheticParams::default()).unwrap());
        let trials = records(config(strategy, 48, 16), world);
        for round in trials.chunks(16) {
            let mut pixels: Vec<[u32; 2]> = round.iter().map(|r| r.pixel).collect();
            pixels.sort_unstable();
            pixels.dedup();
            assert_eq!(pixels.len(), 16, "{}: {round:?}", strategy.name());
        }
    }
}

#[test]
fn a_run_resumed_mid_round_continues_as_the_uninterrupted_one() {
    for strategy in STRATEGIES {
        let whole = records(config(strategy, 30, 8), noisy());
        for cut in [3, 8, 13, 29] {
            let mut resumed = Explorer::builder(config(strategy, 30, 8))
                .world(noisy())
                .resume_from(whole[..cut].to_vec())
                .build()
                .unwrap();
            while !resumed.is_done() {
                resumed.step().unwrap();
            }
            assert_eq!(resumed.trials(), whole, "{} cut at {cut}", strategy.name());
        }
    }
}

#[test]
fn a_batch_out_of_bounds_is_refused_naming_the_key() {
    for batch in [0, afford_agent::MAX_BATCH + 1] {
        let mut config = ExplorerConfig::new(StrategySpec::Thompson);
        config.batch = batch;
        let err = config.validate().unwrap_err().to_string();
        assert!(
            err.contains("batch") && err.contains(&batch.to_string()),
            "{err}"
        );
    }
}
