//! A model of grasp success written outside the agent (for example a Python object), in the
//! explorer's loop in place of its smoothed Beta model, so that another learner can be run
//! under the same scenes, strategies and seeds.
//!
//! The model sees what the smoothed Beta sees: the raw descriptors (every feature of the
//! perception) of the candidates, one Beta posterior per candidate back, and each valid trial
//! added at the pixel the hand reached. It is refitted at the explorer's own refit schedule
//! (the number of points added) and, with `final_fit`, once more at the end; what a refit does,
//! and whether the model draws random numbers, is the model's business (a reproducible model
//! seeds itself). Noise-aware scoring, which averages the smoothed Beta over landing pixels,
//! is not available to it.

use afford_learner::Posterior;

use crate::config::RefitSchedule;
use crate::error::{AgentError, Result};
use crate::world::{Action, World};

/// A model of grasp success written outside the agent (see the module documentation).
pub trait ForeignModel: Send + Sync + std::fmt::Debug {
    /// The posterior at each of the `xs.len() / d` rows of raw descriptors `xs` (row-major).
    fn posteriors(&self, xs: &[f64], d: usize) -> Result<Vec<Posterior>>;
    /// Adds one trial: raw descriptor `x` with one success or one failure.
    fn add(&mut self, x: &[f64], success: bool) -> Result<()>;
    /// Refits on everything added so far.
    fn refit(&mut self) -> Result<()>;
}

/// A foreign model with the count of its points and of the points at its last refit.
#[derive(Debug)]
pub struct ForeignLearner {
    model: Box<dyn ForeignModel>,
    points: usize,
    refitted_at: usize,
}

impl ForeignLearner {
    /// `model`, with nothing added yet.
    pub fn new(model: Box<dyn ForeignModel>) -> Self {
        Self {
            model,
            points: 0,
            refitted_at: 0,
        }
    }

    /// The posteriors of the world's current image for the grasps `actions` (in the hand's
    /// frame), on every feature; a posterior whose shapes are not finite and positive is
    /// refused.
    pub fn posteriors_at<W: World>(&self, world: &W, actions: &[Action]) -> Result<Vec<Posterior>> {
        let d = world.num_features();
        let all: Vec<usize> = (0..d).collect();
        let xs = world.describe_at(actions, &all)?;
        let posteriors = self.model.posteriors(&xs, d)?;
        if posteriors.len() != actions.len() {
            return Err(AgentError::BadParameter {
                name: "model",
                problem: format!(
                    "{} posteriors for {} candidates",
                    posteriors.len(),
                    actions.len()
                ),
            });
        }
        let shape = |v: f64| v.is_finite() && v > 0.0;
        if let Some(bad) = posteriors
            .iter()
            .find(|p| !shape(p.alpha) || !shape(p.beta))
        {
            return Err(AgentError::BadParameter {
                name: "model",
                problem: format!(
                    "a posterior Beta({}, {}): both shapes must be finite and positive",
                    bad.alpha, bad.beta
                ),
            });
        }
        Ok(posteriors)
    }

    /// Adds one trial, then refits when `schedule` is due at the new count.
    pub fn add(&mut self, x: &[f64], success: bool, schedule: &RefitSchedule) -> Result<()> {
        self.model.add(x, success)?;
        self.points += 1;
        if schedule.is_due(self.points) {
            self.refit()?;
        }
        Ok(())
    }

    /// Ends the run: refits once more when `schedule` asks for a final fit and points were
    /// added since the last refit.
    pub fn finish(&mut self, schedule: &RefitSchedule) -> Result<()> {
        if schedule.final_fit && self.refitted_at < self.points && self.points >= 2 {
            self.refit()?;
        }
        Ok(())
    }

    fn refit(&mut self) -> Result<()> {
        self.model.refit()?;
        self.refitted_at = self.points;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acquisition::StrategySpec;
    use crate::{Explorer, ExplorerConfig, SyntheticParams, SyntheticWorld};
    use std::sync::{Arc, Mutex};

    /// Beta(1 + points, 1) everywhere, counting its calls.
    #[derive(Debug, Default)]
    struct Counting {
        calls: Arc<Mutex<(usize, Vec<usize>)>>,
    }

    impl ForeignModel for Counting {
        fn posteriors(&self, xs: &[f64], d: usize) -> Result<Vec<Posterior>> {
            let points = self.calls.lock().unwrap().0;
            Ok(vec![Posterior::new(1.0 + points as f64, 1.0); xs.len() / d])
        }
        fn add(&mut self, _: &[f64], _: bool) -> Result<()> {
            self.calls.lock().unwrap().0 += 1;
            Ok(())
        }
        fn refit(&mut self) -> Result<()> {
            let mut calls = self.calls.lock().unwrap();
            let points = calls.0;
            calls.1.push(points);
            Ok(())
        }
    }

    #[test]
    fn a_foreign_model_is_asked_added_to_and_refitted_on_the_schedule() {
        let mut config = ExplorerConfig::new(StrategySpec::Greedy);
        config.trials = 9;
        config.refit.first = 2;
        config.refit.factor = 2;
        let config = config.validate().unwrap();
        let world = SyntheticWorld::new(SyntheticParams::default()).unwrap();
        let model = Counting::default();
        let calls = model.calls.clone();
        let mut explorer = Explorer::builder(config)
            .world(world)
            .model(Box::new(model))
            .build()
            .unwrap();
        while !explorer.is_done() {
            explorer.step().unwrap();
        }
        explorer.finish().unwrap();
        let valid = explorer.trials().iter().filter(|r| r.is_data()).count();
        for (i, record) in explorer.trials().iter().enumerate() {
            let before = explorer.trials()[..i]
                .iter()
                .filter(|r| r.is_data())
                .count();
            assert_eq!(record.alpha, 1.0 + before as f64);
        }
        let (points, refits) = calls.lock().unwrap().clone();
        assert_eq!(points, valid);
        let mut expected: Vec<usize> = [2, 4, 8].into_iter().filter(|&p| p <= valid).collect();
        if expected.last() != Some(&valid) {
            expected.push(valid);
        }
        assert_eq!(refits, expected);
    }

    #[test]
    fn noise_aware_scoring_is_refused_with_a_foreign_model() {
        let mut config = ExplorerConfig::new(StrategySpec::Greedy);
        config.noise_aware = true;
        let config = config.validate().unwrap();
        let world = SyntheticWorld::new(SyntheticParams::default()).unwrap();
        let refused = Explorer::builder(config)
            .world(world)
            .model(Box::new(Counting::default()))
            .build();
        assert!(refused.is_err());
    }
}
