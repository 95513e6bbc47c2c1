//! The exploration loop: reset → observe → candidates → posteriors → choose → grasp → record →
//! add to the model → refit on schedule.
//!
//! A trial `t` of a run with seed `s` resets the world to scene `seeds::scene_seed(s, t)`,
//! picks the candidates (pixels × the configured yaws of the hand, see [`crate::candidates`]),
//! describes them in the hand's frame on the model's active features (all of them before the
//! first fit), asks the model for a posterior at each (averaged over the control noise with
//! `noise_aware`), lets the strategy choose with the generator of `(s, t, Choice)`, grasps,
//! and records the outcome with the raw descriptor at the pixel the hand actually reached (in
//! the frame of the hand's yaw, which the world does not perturb: the yaw reached is the yaw
//! chosen).
//! A valid trial is added to the model in O(d); when the model reaches a scheduled size the
//! bandwidths are refitted with the seed of `(s, points, Fit)`. An invalid trial is recorded
//! and never added.
//!
//! Because no random state survives from one trial to the next, [`Explorer::replay`] of the
//! recorded trials rebuilds exactly the state the run had after them (same additions, same
//! fits with the same seeds), and the next [`Explorer::step`] is the one the uninterrupted run
//! would have made.

use std::collections::{HashMap, VecDeque};

use afford_learner::{Model, Posterior, Standardizer};
use rand::Rng;

use crate::acquisition::{Acquisition, argmax};
use crate::batch::{self, Grasped, Scene};
use crate::config::{ExplorerConfig, ValidExplorerConfig};
use crate::error::{AgentError, Result};
use crate::foreign_model::{ForeignLearner, ForeignModel};
use crate::grasp_world::GraspWorld;
use crate::model::{ExplorerModel, FitSummary};
use crate::noise_aware::{moment_matched, offsets};
use crate::record::TrialRecord;
use crate::seeds::{self, Stream};
use crate::world::{Action, Outcome, World};

/// The outcome of one decision on the current scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// Index of the chosen candidate.
    pub index: usize,
    /// The chosen pixel.
    pub pixel: [u32; 2],
    /// The chosen yaw of the hand, radians.
    pub yaw: f64,
    /// The model's posterior at the chosen pixel.
    pub posterior: Posterior,
    /// With noise-aware choice, the noise-averaged posterior the strategy scored there.
    pub noisy: Option<Posterior>,
}

/// The model's posteriors for the grasps `actions` on the world's current image, describing
/// only the model's active features (in each grasp's hand frame).
pub fn posteriors_at<W: World>(
    world: &W,
    model: &Model,
    actions: &[Action],
) -> Result<Vec<Posterior>> {
    let active = model.active_features();
    if active.is_empty() {
        // No feature separates any two points: every query has the same posterior.
        return Ok(vec![model.posteriors_active(&[])[0]; actions.len()]);
    }
    let xs = world.describe_at(actions, &active)?;
    Ok(model.posteriors_active(&xs))
}

/// The noise-averaged posteriors of `candidates` whose plain posteriors are `plain` (see
/// [`crate::noise_aware`]); `plain` itself when the world has no control noise.
///
/// Landing pixels are snapped to the nearest pixel of the candidates' grid of spacing `grid`
/// (see [`crate::CandidateParams::grid`]; 1 keeps them exact), so that most of them are
/// candidates already described: with the default spacing 2 this adds at most one pixel of
/// rounding (σ of about 0.6 px) to a noise of several pixels, and cuts the extra descriptors
/// several-fold. A landing keeps its candidate's yaw (the control noise moves the hand, it
/// does not turn it).
pub fn noisy_posteriors<W: World>(
    world: &W,
    model: &Model,
    candidates: &[Action],
    plain: &[Posterior],
    grid: u32,
) -> Result<Vec<Posterior>> {
    let sigma = world.control_noise();
    if sigma == 0.0 {
        return Ok(plain.to_vec());
    }
    let nodes = offsets();
    let size = world.size();
    let key = |a: &Action| (a.pixel, a.yaw.to_bits());
    let mut index: HashMap<([u32; 2], u64), usize> = candidates
        .iter()
        .enumerate()
        .map(|(i, a)| (key(a), i))
        .collect();
    let mut extra: Vec<Action> = Vec::new();
    let landings: Vec<Vec<usize>> = candidates
        .iter()
        .map(|c| {
            nodes
                .iter()
                .map(|&[x, y]| {
                    let p = world.offset_pixel(c.pixel, [sigma * x, sigma * y]);
                    let landing = Action::turned(snap(p, grid, size), c.yaw);
                    *index.entry(key(&landing)).or_insert_with(|| {
                        extra.push(landing);
                        candidates.len() + extra.len() - 1
                    })
                })
                .collect()
        })
        .collect();
    let mut all = plain.to_vec();
    all.extend(posteriors_at(world, model, &extra)?);
    Ok(landings
        .iter()
        .enumerate()
        .map(|(c, landing)| {
            if landing.iter().all(|&i| i == c) {
                plain[c]
            } else {
                let mixture: Vec<Posterior> = landing.iter().map(|&i| all[i]).collect();
                moment_matched(&mixture)
            }
        })
        .collect())
}

/// The pixel of the grid of spacing `grid` (offset `⌊(grid − 1)/2⌋`, as the candidates') nearest
/// to `pixel` in a `width × height` image.
fn snap(pixel: [u32; 2], grid: u32, (width, height): (u32, u32)) -> [u32; 2] {
    let s = grid.max(1);
    let o = (s - 1) / 2;
    let axis = |p: u32, len: u32| {
        let last = len.saturating_sub(1).saturating_sub(o) / s;
        let k = (p + s / 2).saturating_sub(o) / s;
        o + k.min(last) * s
    };
    [axis(pixel[0], width), axis(pixel[1], height)]
}

/// One decision: the posteriors of `candidates` on the world's current image, and the
/// strategy's choice among them after `trial` trials. With `noise_aware = Some(grid)` the
/// strategy scores the noise-averaged posteriors instead (landing pixels snapped to the grid
/// of that spacing; see [`noisy_posteriors`]).
///
/// Thompson sampling with a model that has a joint posterior (the logistic one) and without
/// noise-aware scoring is exact: one draw of the model's weights from `rng`, the candidate of
/// the largest drawn success probability chosen (ties by `rng`), and only its posterior
/// computed. Otherwise every candidate's Beta posterior is computed and handed to the
/// strategy.
pub fn decide<W: World>(
    world: &W,
    model: &Model,
    strategy: &dyn Acquisition,
    noise_aware: Option<u32>,
    candidates: &[Action],
    trial: usize,
    rng: &mut dyn Rng,
) -> Result<Decision> {
    if strategy.is_thompson() && noise_aware.is_none() && model.has_joint_posterior() {
        let active = model.active_features();
        let xs = if active.is_empty() {
            Vec::new()
        } else {
            world.describe_at(candidates, &active)?
        };
        if let Some(scores) = model.sampled_probabilities(&xs, candidates.len(), rng) {
            let index = argmax(scores, rng)?;
            let width = active.len();
            let posterior = model.posteriors_active(&xs[index * width..(index + 1) * width])[0];
            return Ok(Decision {
                index,
                pixel: candidates[index].pixel,
                yaw: candidates[index].yaw,
                posterior,
                noisy: None,
            });
        }
    }
    let plain = posteriors_at(world, model, candidates)?;
    let noisy = match noise_aware {
        Some(grid) => Some(noisy_posteriors(world, model, candidates, &plain, grid)?),
        None => None,
    };
    let index = strategy.choose_at(noisy.as_deref().unwrap_or(&plain), candidates, trial, rng)?;
    Ok(Decision {
        index,
        pixel: candidates[index].pixel,
        yaw: candidates[index].yaw,
        posterior: plain[index],
        noisy: noisy.map(|n| n[index]),
    })
}

/// An agent exploring a world: its configuration, strategy, model and trial history.
pub struct Explorer<W: World = GraspWorld> {
    config: ValidExplorerConfig,
    /// The world, then its copies for the other grasps of a round (see [`crate::batch`]).
    worlds: Vec<W>,
    strategy: Box<dyn Acquisition>,
    model: ExplorerModel,
    /// The model before any trial: a round resumed after a kill is decided on the model of
    /// its start, rebuilt from it.
    unfitted: ExplorerModel,
    /// A model written outside the agent that takes the smoothed Beta's place, if any.
    foreign: Option<ForeignLearner>,
    trials: Vec<TrialRecord>,
    /// The records of the current round not yet taken, in trial order.
    ready: VecDeque<TrialRecord>,
}

impl<W: World> Explorer<W> {
    /// An explorer of `world` choosing with `strategy` and learning with `foreign` if given,
    /// with no trials yet. Observes the first scene once to set the model's default
    /// standardisation (see [`crate::model`]).
    pub(crate) fn start(
        config: ValidExplorerConfig,
        mut world: W,
        strategy: Box<dyn Acquisition>,
        foreign: Option<Box<dyn ForeignModel>>,
    ) -> Result<Self> {
        world.reset(seeds::scene_seed(config.seed, 0))?;
        let candidates = world.candidate_actions(&config.candidates)?;
        let features: Vec<usize> = (0..world.num_features()).collect();
        let xs = world.describe_at(&candidates, &features)?;
        let scale = Standardizer::fit_rows(&xs, features.len());
        let model = ExplorerModel::unfitted(scale, config.refit, config.learner)?;
        let worlds = vec![world; config.batch];
        Ok(Self {
            config,
            worlds,
            strategy,
            unfitted: model.clone(),
            model,
            foreign: foreign.map(ForeignLearner::new),
            trials: Vec::new(),
            ready: VecDeque::new(),
        })
    }

    /// Runs the next trial and returns its record: with `batch = 1` a reset, the decision
    /// ([`Explorer::decide_next`]), the grasp and the update ([`Explorer::record_outcome`]);
    /// with a batch, the first trial of a round plays the whole round (see [`crate::batch`])
    /// and each call takes the next of its records into the model.
    pub fn step(&mut self) -> Result<TrialRecord> {
        let trial = self.trials.len();
        let record = match self.ready.pop_front().filter(|r| r.trial == trial) {
            Some(record) => record,
            None => {
                self.ready = self.play_round()?.into();
                self.ready.pop_front().ok_or(AgentError::NoCandidates)?
            }
        };
        self.absorb(&record)?;
        self.trials.push(record.clone());
        Ok(record)
    }

    /// The records of the round of the next trial, from the next trial on, none of them taken
    /// into the model yet: resets, choices and grasps of the round's worlds in parallel.
    fn play_round(&mut self) -> Result<Vec<TrialRecord>> {
        let done = self.trials.len();
        let (start, end) = batch::round_of(done, self.config.batch, self.config.trials);
        // After a resume mid-round, the round's choices are the ones made on its start.
        let rebuilt = match done > start {
            true => Some(self.model_after(start)?),
            false => None,
        };
        let model = rebuilt.as_ref().unwrap_or(&self.model).model();
        let worlds = &mut self.worlds[..end - start];
        let mut scenes =
            batch::reset_all(worlds, self.config.seed, start, &self.config.candidates)?;
        let decide = |world: &W, model: &Model, candidates: &[Action], j: usize| {
            self.decide_on(world, model, candidates, start + j)
        };
        let decisions = batch::choose_all(
            &self.worlds[..end - start],
            &mut scenes,
            model,
            self.strategy.chooses_independently(),
            decide,
        )?;
        for (record, decision) in self.trials[start..].iter().zip(&decisions) {
            let yaw = (self.config.candidates.yaws > 1).then_some(decision.yaw);
            if (record.pixel, record.yaw) != (decision.pixel, yaw) {
                return Err(AgentError::LogMismatch {
                    trial: record.trial,
                    problem: format!(
                        "the logged grasp at {:?} is not the round's choice, {:?}",
                        record.pixel, decision.pixel
                    ),
                });
            }
        }
        let fresh = done - start;
        let grasped = batch::grasp_all(&mut self.worlds[fresh..end - start], &decisions[fresh..])?;
        let active = self.active_features(model);
        Ok(scenes
            .into_iter()
            .zip(decisions)
            .skip(fresh)
            .zip(grasped)
            .enumerate()
            .map(|(i, ((scene, decision), grasped))| {
                self.make_record(done + i, scene, &decision, grasped, active)
            })
            .collect())
    }

    /// The model after the first `trials` logged trials, rebuilt from the unfitted one.
    fn model_after(&self, trials: usize) -> Result<ExplorerModel> {
        let mut model = self.unfitted.clone();
        for record in &self.trials[..trials] {
            feed(&mut model, self.config.seed, record)?;
        }
        Ok(model)
    }

    /// The next trial's decision on the world's current image, without resetting or grasping:
    /// the candidate grasps and the strategy's choice among them, drawn from the generator of
    /// `(seed, trial, Choice)`. [`Explorer::step`] is a reset, this, the grasp and
    /// [`Explorer::record_outcome`]; a caller that owns the world (an ask/tell session) makes
    /// the grasp itself in between.
    pub fn decide_next(&self) -> Result<(Vec<Action>, Decision)> {
        let world = &self.worlds[0];
        let candidates = world.candidate_actions(&self.config.candidates)?;
        let decision = self.decide_on(world, self.model.model(), &candidates, self.trials.len())?;
        Ok((candidates, decision))
    }

    /// The decision of trial `trial` among `candidates` on `world`'s current image, with
    /// `model` (or the foreign one), drawn from the generator of `(seed, trial, Choice)`.
    fn decide_on(
        &self,
        world: &W,
        model: &Model,
        candidates: &[Action],
        trial: usize,
    ) -> Result<Decision> {
        let mut rng = seeds::rng(self.config.seed, trial, Stream::Choice);
        match &self.foreign {
            Some(foreign) => {
                let plain = foreign.posteriors_at(world, candidates)?;
                let index = self
                    .strategy
                    .choose_at(&plain, candidates, trial, &mut rng)?;
                Ok(Decision {
                    index,
                    pixel: candidates[index].pixel,
                    yaw: candidates[index].yaw,
                    posterior: plain[index],
                    noisy: None,
                })
            }
            None => decide(
                world,
                model,
                self.strategy.as_ref(),
                self.config
                    .noise_aware
                    .then_some(self.config.candidates.stride),
                candidates,
                trial,
                &mut rng,
            ),
        }
    }

    /// The features the records of decisions made with `model` name as active.
    fn active_features(&self, model: &Model) -> usize {
        match &self.foreign {
            Some(_) => self.worlds[0].num_features(),
            None => model.active_features().len(),
        }
    }

    /// Records the next trial, `decision` (made by [`Explorer::decide_next`] among
    /// `candidates` grasps on the world's current image, which must still show that scene) and
    /// its `outcome` on `object`: the descriptor at the pixel actually reached, the record, and
    /// the model's update (refitting when due). Returns the record.
    pub fn record_outcome(
        &mut self,
        object: String,
        candidates: usize,
        decision: &Decision,
        outcome: Outcome,
    ) -> Result<TrialRecord> {
        let descriptor = batch::reached_descriptor(&self.worlds[0], &outcome, decision.yaw)?;
        let scene = Scene {
            object,
            candidates: Vec::new(),
        };
        let active = self.active_features(self.model.model());
        let mut record = self.make_record(
            self.trials.len(),
            scene,
            decision,
            (outcome, descriptor),
            active,
        );
        record.candidates = candidates;
        self.absorb(&record)?;
        self.trials.push(record.clone());
        Ok(record)
    }

    /// The record of trial `trial`: `decision` among `scene`'s candidates, its outcome and
    /// the descriptor reached, with `active` features in the deciding model.
    fn make_record(
        &self,
        trial: usize,
        scene: Scene,
        decision: &Decision,
        (outcome, descriptor): Grasped,
        active: usize,
    ) -> TrialRecord {
        let posterior = decision.posterior;
        TrialRecord {
            trial,
            object: scene.object,
            scene_seed: seeds::scene_seed(self.config.seed, trial),
            strategy: self.strategy.name().to_string(),
            candidates: scene.candidates.len(),
            pixel: decision.pixel,
            yaw: (self.config.candidates.yaws > 1).then_some(decision.yaw),
            actual_pixel: outcome.actual_pixel,
            success: outcome.success,
            reason: outcome.reason,
            lift: outcome.lift,
            alpha: posterior.alpha,
            beta: posterior.beta,
            mean: posterior.mean(),
            var: posterior.variance(),
            noisy_mean: decision.noisy.map(|p| p.mean()),
            noisy_var: decision.noisy.map(|p| p.variance()),
            randomization: outcome.randomization,
            active_features: active,
            descriptor,
        }
    }

    /// Takes a logged trial as if it had just been run: checks that it is the next trial of
    /// this run (index, scene seed, strategy, descriptor length), then updates the model
    /// exactly as [`Explorer::step`] did. The world is not touched.
    pub fn replay(&mut self, record: TrialRecord) -> Result<()> {
        let trial = self.trials.len();
        let mismatch = |problem: String| Err(AgentError::LogMismatch { trial, problem });
        if record.trial != trial {
            return mismatch(format!("the record is trial {}", record.trial));
        }
        let scene_seed = seeds::scene_seed(self.config.seed, trial);
        if record.scene_seed != scene_seed {
            return mismatch(format!(
                "scene seed {} instead of {scene_seed}",
                record.scene_seed
            ));
        }
        if record.strategy != self.strategy.name() {
            return mismatch(format!("strategy '{}'", record.strategy));
        }
        let d = self.worlds[0].num_features();
        if let Some(x) = record.descriptor.as_ref().filter(|x| x.len() != d) {
            return mismatch(format!("descriptor of {} features instead of {d}", x.len()));
        }
        self.absorb(&record)?;
        self.trials.push(record);
        Ok(())
    }

    /// Feeds a valid trial to the model (refitting when due); an invalid one is left out.
    fn absorb(&mut self, record: &TrialRecord) -> Result<()> {
        if let (true, Some(x), Some(foreign)) =
            (record.is_data(), &record.descriptor, &mut self.foreign)
        {
            return foreign.add(x, record.success, &self.config.refit);
        }
        feed(&mut self.model, self.config.seed, record)
    }

    /// Ends the run: refits on all the data when the schedule's `final_fit` asks for it and
    /// the last fit saw fewer points (and there are at least two). Returns that fit, if any.
    pub fn finish(&mut self) -> Result<Option<&FitSummary>> {
        if let Some(foreign) = &mut self.foreign {
            foreign.finish(&self.config.refit)?;
            return Ok(None);
        }
        let n = self.model.model().n();
        if self.config.refit.final_fit && self.model.is_stale() && n >= 2 {
            let fit_seed = seeds::derive(self.config.seed, n, Stream::Fit);
            self.model.refit(fit_seed).map(Some)
        } else {
            Ok(None)
        }
    }

    /// The current model: raw descriptors in, posteriors out (its standardisation inside).
    pub fn model(&self) -> &Model {
        self.model.model()
    }

    /// Every bandwidth fit so far.
    pub fn fits(&self) -> &[FitSummary] {
        self.model.fits()
    }

    /// Every trial so far, in order.
    pub fn trials(&self) -> &[TrialRecord] {
        &self.trials
    }

    /// Whether the configured number of trials has been reached.
    pub fn is_done(&self) -> bool {
        self.trials.len() >= self.config.trials
    }

    /// The configuration.
    pub fn config(&self) -> &ExplorerConfig {
        &self.config
    }

    /// The strategy.
    pub fn strategy(&self) -> &dyn Acquisition {
        self.strategy.as_ref()
    }

    /// The world (showing the scene of the last trial or of the last reset; with a batch,
    /// of the first trial of the last round).
    pub fn world(&self) -> &W {
        &self.worlds[0]
    }

    /// The world, mutably (for example to evaluate the model on other scenes between trials;
    /// the next [`Explorer::step`] resets it anyway).
    pub fn world_mut(&mut self) -> &mut W {
        &mut self.worlds[0]
    }
}

/// Feeds a valid trial of the run seeded `seed` to `model` (refitting when due, with the seed
/// of its size); an invalid one is left out.
fn feed(model: &mut ExplorerModel, seed: u64, record: &TrialRecord) -> Result<()> {
    if let (true, Some(x)) = (record.is_data(), &record.descriptor) {
        let fit_seed = seeds::derive(seed, model.model().n() + 1, Stream::Fit);
        model.add(x, record.success, fit_seed)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::snap;

    #[test]
    fn snapping_lands_on_the_candidate_grid() {
        // Grid of spacing 2 starts at 0; of spacing 3 at 1.
        assert_eq!(snap([5, 4], 2, (10, 6)), [6, 4]);
        assert_eq!(snap([9, 5], 2, (10, 6)), [8, 4]);
        assert_eq!(snap([0, 0], 3, (10, 6)), [1, 1]);
        assert_eq!(snap([9, 5], 3, (10, 6)), [7, 4]);
        assert_eq!(snap([3, 2], 1, (10, 6)), [3, 2]);
    }
}
