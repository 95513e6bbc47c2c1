//! Batch exploration: a round of `batch = B` grasps, one in the scene of each of B worlds,
//! grasped in parallel, then recorded in order.
//!
//! Trials count grasps. Round `r` holds trials `rB .. (r + 1)B` (the last round of a run whose
//! trials B does not divide holds the rest); its world `j` shows the scene of trial `rB + j`
//! and chooses with that trial's generator, so every world has its own branch of the seed tree
//! and a round's bytes do not depend on the thread count. Every choice of a round is made on
//! the model as it was at the round's start:
//! - `thompson` and `random` choose independently (one posterior draw, or one pick, per world);
//! - every other strategy (greedy, ucb, bayes-ucb, max-variance, epsilon-greedy, a Python
//!   one) chooses one world after the other on a **kriging believer**: after each choice the
//!   model is told a fantasised outcome at the chosen grasp, its posterior mean as a
//!   fractional success, before the next world chooses. Where two worlds show the same image,
//!   the later one does not choose a candidate the earlier one chose (a fantasised mean leaves
//!   a greedy score where it was).
//!
//! Then the outcomes are recorded in trial order, each added to the real model (refitting on
//! schedule) as a single trial would be; the fantasies are dropped. The round's records carry
//! the posterior each world's strategy saw (fantasies included) and the active features of
//! the round's model.
//!
//! A run resumed after a kill mid-round rebuilds the model of the round's start from the log,
//! decides the whole round again (the same choices, checked against the logged ones), and
//! grasps only the worlds whose trials are not logged.

use rayon::prelude::*;

use afford_learner::Model;

use crate::candidates::CandidateParams;
use crate::error::Result;
use crate::explorer::Decision;
use crate::model::add_counts;
use crate::seeds;
use crate::world::{Action, Outcome, World};

/// The trials `start .. end` of the round that trial `done` belongs to, in a run of `trials`
/// trials and rounds of `batch`; beyond the run's trials every trial is a round of its own.
pub(crate) fn round_of(done: usize, batch: usize, trials: usize) -> (usize, usize) {
    if done < trials {
        let start = done - done % batch;
        (start, (start + batch).min(trials))
    } else {
        (done, done + 1)
    }
}

/// One world's scene of a round: its object and candidate grasps.
pub(crate) struct Scene {
    pub(crate) object: String,
    pub(crate) candidates: Vec<Action>,
}

/// Resets `worlds[j]` to the scene of trial `start + j` of the run seeded `seed`, all in
/// parallel, and picks each scene's candidates.
pub(crate) fn reset_all<W: World>(
    worlds: &mut [W],
    seed: u64,
    start: usize,
    params: &CandidateParams,
) -> Result<Vec<Scene>> {
    worlds
        .par_iter_mut()
        .enumerate()
        .map(|(j, world)| {
            let object = world.reset(seeds::scene_seed(seed, start + j))?;
            let candidates = world.candidate_actions(params)?;
            Ok(Scene { object, candidates })
        })
        .collect()
}

/// The choices of a round, `decide(world, model, candidates, j)` making world `j`'s: all in
/// parallel on `model` when the strategy chooses `independently`, otherwise one after the
/// other on the kriging believer (see the module documentation). A scene whose image an
/// earlier world of the round shows loses the candidates chosen there, unless none would be
/// left; its candidate list is updated to what its world chose from.
pub(crate) fn choose_all<W, F>(
    worlds: &[W],
    scenes: &mut [Scene],
    model: &Model,
    independently: bool,
    decide: F,
) -> Result<Vec<Decision>>
where
    W: World,
    F: Fn(&W, &Model, &[Action], usize) -> Result<Decision> + Sync,
{
    if independently && scenes.len() > 1 {
        return scenes
            .par_iter()
            .zip(worlds)
            .enumerate()
            .map(|(j, (scene, world))| decide(world, model, &scene.candidates, j))
            .collect();
    }
    // The believer is made only when a later world of the round will read it.
    let mut believer: Option<Model> = None;
    let mut decisions: Vec<Decision> = Vec::with_capacity(scenes.len());
    for j in 0..scenes.len() {
        let world = &worlds[j];
        let taken: Vec<Action> = (0..j)
            .filter(|&i| same_image(&worlds[i], world))
            .map(|i| Action::turned(decisions[i].pixel, decisions[i].yaw))
            .collect();
        let scene = &mut scenes[j];
        if scene.candidates.iter().any(|a| !taken.contains(a)) {
            scene.candidates.retain(|a| !taken.contains(a));
        }
        let decision = decide(
            world,
            believer.as_ref().unwrap_or(model),
            &scene.candidates,
            j,
        )?;
        if j + 1 < scenes.len() {
            let all: Vec<usize> = (0..world.num_features()).collect();
            let chosen = Action::turned(decision.pixel, decision.yaw);
            let x = world.describe_at(&[chosen], &all)?;
            let mean = decision.posterior.mean();
            let believer = believer.get_or_insert_with(|| model.clone());
            add_counts(believer, &x, mean, 1.0 - mean)?;
        }
        decisions.push(decision);
    }
    Ok(decisions)
}

/// Whether two worlds show the same image (size and saturation).
fn same_image<W: World>(a: &W, b: &W) -> bool {
    a.size() == b.size() && a.saturation() == b.saturation()
}

/// One grasp's outcome and the full raw descriptor at the pixel the hand reached (in the frame
/// of the chosen yaw), if it reached one.
pub(crate) type Grasped = (Outcome, Option<Vec<f64>>);

/// Grasps `decisions[j]` in `worlds[j]`, all in parallel.
pub(crate) fn grasp_all<W: World>(
    worlds: &mut [W],
    decisions: &[Decision],
) -> Result<Vec<Grasped>> {
    worlds
        .par_iter_mut()
        .zip(decisions)
        .map(|(world, decision)| {
            let outcome = world.grasp(Action::turned(decision.pixel, decision.yaw))?;
            let descriptor = reached_descriptor(world, &outcome, decision.yaw)?;
            Ok((outcome, descriptor))
        })
        .collect()
}

/// The full raw descriptor at the pixel `outcome` reached, turned by `yaw`, if it reached one.
pub(crate) fn reached_descriptor<W: World>(
    world: &W,
    outcome: &Outcome,
    yaw: f64,
) -> Result<Option<Vec<f64>>> {
    match outcome.actual_pixel {
        Some(p) => {
            let all: Vec<usize> = (0..world.num_features()).collect();
            Ok(Some(world.describe_at(&[Action::turned(p, yaw)], &all)?))
        }
        None => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use super::round_of;

    #[test]
    fn rounds_tile_the_trials_and_the_last_holds_the_rest() {
        assert_eq!(round_of(0, 8, 20), (0, 8));
        assert_eq!(round_of(7, 8, 20), (0, 8));
        assert_eq!(round_of(8, 8, 20), (8, 16));
        assert_eq!(round_of(17, 8, 20), (16, 20));
        assert_eq!(round_of(20, 8, 20), (20, 21));
        assert_eq!(round_of(5, 1, 20), (5, 6));
    }
}
