//! Scoring a model on the battery: greedy choice, regret, squared error and calibration of its
//! posterior means against the Monte-Carlo truth, and the battery's own headline facts.

use afford_learner::Model;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

use super::{Battery, Candidate, Scene};
use crate::metrics::{self, ECE, GREEDY_P, MSE, REGRET};

/// Bins of the expected calibration error.
pub const ECE_BINS: usize = 10;

/// The headline facts of a battery; `battery.json` of a comparison folder lists those of its
/// batteries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatterySummary {
    /// The battery's name (empty in the summary of a folder written before batteries were
    /// named).
    #[serde(default)]
    pub name: String,
    /// The cache key.
    pub key: String,
    /// Distinct objects.
    pub objects: usize,
    /// Scenes.
    pub scenes: usize,
    /// Candidates over all scenes.
    pub candidates: usize,
    /// Monte-Carlo grasps per candidate.
    pub truth_samples: u64,
    /// Mean true p over all candidates.
    pub mean_p: f64,
    /// Mean over scenes of the best true p in the scene.
    pub mean_best_p: f64,
    /// Mean variance (squared standard error) of the truth estimates: the part of
    /// `eval/<battery>/mse` that no model can remove.
    pub noise_floor: f64,
    /// The entries scored on this battery, when a comparison builds it in more than one world
    /// (entries whose overrides change the hand, noise, camera or channels); empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub entries: Vec<String>,
    /// The greedy_p of a logistic model trained on the truth of every other object of the
    /// batteries of its world (see [`crate::compare::ceiling`]); absent in older folders.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ceiling: Option<f64>,
}

/// The metrics of one model on the battery.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Mean over scenes of the true p at the candidate with the highest posterior mean (ties
    /// share the choice equally).
    pub greedy_p: f64,
    /// Mean over scenes of (best true p − true p obtained).
    pub regret: f64,
    /// Mean over candidates of (posterior mean − true p)².
    pub mse: f64,
    /// Expected calibration error over [`ECE_BINS`] equal bins of the posterior mean:
    /// Σ_b (n_b / N) |mean prediction in b − mean true p in b|.
    pub ece: f64,
}

impl Evaluation {
    /// The metrics as (name, value) pairs for `metrics.csv`, named for `battery`
    /// (`eval/<battery>/<kind>`).
    pub fn named(&self, battery: &str) -> [(String, f64); 4] {
        [
            (GREEDY_P, self.greedy_p),
            (REGRET, self.regret),
            (MSE, self.mse),
            (ECE, self.ece),
        ]
        .map(|(kind, value)| (kind.name(Some(battery)), value))
    }
}

/// Refuses `model` unless it takes descriptors of `features` features, those of battery `name`.
pub fn check_feature_count(model: &Model, name: &str, features: usize) -> Result<()> {
    if model.d() != features {
        bail!(
            "the model has {} features, the battery {name} {features}",
            model.d()
        );
    }
    Ok(())
}

/// The calibration bin of a posterior mean: [`ECE_BINS`] equal-width bins of [0, 1], the last
/// closed (what both the ECE and the reliability diagrams use).
pub fn calibration_bin(mean: f64) -> usize {
    ((mean * ECE_BINS as f64).floor().max(0.0) as usize).min(ECE_BINS - 1)
}

/// One calibration bin of a model on a battery: how many candidates its posterior means put
/// there, and the sums of those means and of their true p (sums, so runs pool exactly).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CalibrationBin {
    /// Candidates in the bin.
    pub count: u64,
    /// Sum of their posterior means.
    pub predicted: f64,
    /// Sum of their Monte-Carlo true p.
    pub truth: f64,
}

/// The metrics of posterior `means` on `scenes`, each scene with its candidates' means.
fn evaluate_scenes(scenes: &[(&Scene, &[f64])]) -> Evaluation {
    let (mut greedy, mut regret) = (0.0, 0.0);
    let (mut squared, mut n) = (0.0, 0usize);
    // Per bin: count, sum of predictions, sum of truths; (n_b / N)·|mean m − mean p| is
    // |Σ m − Σ p| / N.
    let mut bins = [(0usize, 0.0, 0.0); ECE_BINS];
    for (scene, m) in scenes {
        let top = m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let chosen: Vec<f64> = scene
            .candidates
            .iter()
            .zip(*m)
            .filter(|(_, mean)| **mean == top)
            .map(|(c, _)| c.p)
            .collect();
        let obtained = chosen.iter().sum::<f64>() / chosen.len() as f64;
        let best = scene
            .candidates
            .iter()
            .map(|c| c.p)
            .fold(f64::NEG_INFINITY, f64::max);
        greedy += obtained;
        regret += best - obtained;
        for (c, &mean) in scene.candidates.iter().zip(*m) {
            squared += (mean - c.p).powi(2);
            n += 1;
            let b = calibration_bin(mean);
            bins[b].0 += 1;
            bins[b].1 += mean;
            bins[b].2 += c.p;
        }
    }
    let count = scenes.len() as f64;
    let n = n as f64;
    let ece = bins
        .iter()
        .filter(|b| b.0 > 0)
        .map(|&(_, sum_m, sum_p)| (sum_m - sum_p).abs() / n)
        .sum();
    Evaluation {
        greedy_p: greedy / count,
        regret: regret / count,
        mse: squared / n,
        ece,
    }
}

impl Battery {
    /// Every scene with its slice of posterior `means` (one per candidate, in
    /// [`Battery::descriptors`] order); refuses a count that is not the battery's.
    fn split<'a>(&'a self, means: &'a [f64]) -> Result<Vec<(&'a Scene, &'a [f64])>> {
        if means.len() != self.len() || self.is_empty() {
            bail!(
                "{} predictions for a battery of {} candidates",
                means.len(),
                self.len()
            );
        }
        let mut offset = 0;
        Ok(self
            .scenes
            .iter()
            .map(|scene| {
                let m = &means[offset..offset + scene.candidates.len()];
                offset += scene.candidates.len();
                (scene, m)
            })
            .collect())
    }

    /// Evaluates posterior `means` (one per candidate, in [`Battery::descriptors`] order).
    pub fn evaluate(&self, means: &[f64]) -> Result<Evaluation> {
        Ok(evaluate_scenes(&self.split(means)?))
    }

    /// Evaluates posterior `means` on each object's scenes alone, objects in order of first
    /// appearance: where a model transfers and where it does not.
    pub fn evaluate_by_object(&self, means: &[f64]) -> Result<Vec<(String, Evaluation)>> {
        let scenes = self.split(means)?;
        let mut objects: Vec<&str> = Vec::new();
        for (scene, _) in &scenes {
            if !objects.contains(&scene.object.as_str()) {
                objects.push(&scene.object);
            }
        }
        Ok(objects
            .into_iter()
            .map(|object| {
                let own: Vec<(&Scene, &[f64])> = scenes
                    .iter()
                    .filter(|(scene, _)| scene.object == object)
                    .copied()
                    .collect();
                (object.to_string(), evaluate_scenes(&own))
            })
            .collect())
    }

    /// The posterior means of `model` at the battery's candidates; `descriptors` is
    /// [`Battery::descriptors`]. Refuses a model whose feature count differs from the
    /// battery's.
    fn means(&self, model: &Model, descriptors: &[f64]) -> Result<Vec<f64>> {
        check_feature_count(model, &self.name, self.descriptor_len())?;
        Ok(model
            .posteriors(descriptors)
            .iter()
            .map(|p| p.mean())
            .collect())
    }

    /// The metrics of `model`'s posterior means on the battery, named for it
    /// (`eval/<battery>/<kind>`): what a comparison records at a checkpoint and `afford eval`
    /// prints. `descriptors` is [`Battery::descriptors`], built once by a caller that scores
    /// many models. Refuses a model whose feature count differs from the battery's.
    pub fn score(&self, model: &Model, descriptors: &[f64]) -> Result<[(String, f64); 4]> {
        Ok(self
            .evaluate(&self.means(model, descriptors)?)?
            .named(&self.name))
    }

    /// The reliability diagram's bins of `model` on the battery: per [`calibration_bin`] of
    /// the posterior means, the count and the sums of means and truths, from the same means
    /// and truths as [`Battery::score`] (its ECE is Σ_b |predicted − truth| / N).
    pub fn calibration(
        &self,
        model: &Model,
        descriptors: &[f64],
    ) -> Result<[CalibrationBin; ECE_BINS]> {
        let means = self.means(model, descriptors)?;
        let truths = self.scenes.iter().flat_map(|s| &s.candidates).map(|c| c.p);
        let mut bins = [CalibrationBin::default(); ECE_BINS];
        for (mean, truth) in means.into_iter().zip(truths) {
            let bin = &mut bins[calibration_bin(mean)];
            bin.count += 1;
            bin.predicted += mean;
            bin.truth += truth;
        }
        Ok(bins)
    }

    /// greedy_p and mse of `model` on each object's scenes, named
    /// `eval/<battery>/<kind>@<object>` ([`metrics::object_name`]), object by object: what a
    /// comparison records at its last checkpoint for the summary's per-object tables.
    pub fn score_by_object(
        &self,
        model: &Model,
        descriptors: &[f64],
    ) -> Result<Vec<(String, f64)>> {
        let by_object = self.evaluate_by_object(&self.means(model, descriptors)?)?;
        Ok(by_object
            .into_iter()
            .flat_map(|(object, e)| {
                [(GREEDY_P, e.greedy_p), (MSE, e.mse)].map(|(kind, value)| {
                    let metric = kind.name(Some(&self.name));
                    (metrics::object_name(&metric, &object), value)
                })
            })
            .collect())
    }

    /// The battery's headline facts.
    pub fn summary(&self) -> BatterySummary {
        let candidates: Vec<&Candidate> = self
            .scenes
            .iter()
            .flat_map(|s| s.candidates.iter())
            .collect();
        let n = candidates.len() as f64;
        let mut objects: Vec<&str> = self.scenes.iter().map(|s| s.object.as_str()).collect();
        objects.sort_unstable();
        objects.dedup();
        let best: f64 = self
            .scenes
            .iter()
            .map(|s| s.candidates.iter().map(|c| c.p).fold(0.0, f64::max))
            .sum();
        BatterySummary {
            name: self.name.clone(),
            key: self.key.clone(),
            objects: objects.len(),
            scenes: self.scenes.len(),
            candidates: candidates.len(),
            truth_samples: self.truth_samples,
            mean_p: candidates.iter().map(|c| c.p).sum::<f64>() / n,
            mean_best_p: best / self.scenes.len() as f64,
            noise_floor: candidates.iter().map(|c| c.stderr * c.stderr).sum::<f64>() / n,
            entries: Vec::new(),
            ceiling: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::compare::battery::tests::battery;

    #[test]
    fn a_perfect_model_has_no_regret_nor_error() {
        let b = battery();
        let e = b.evaluate(&[0.9, 0.1, 0.2, 0.6]).unwrap();
        assert!((e.greedy_p - 0.75).abs() < 1e-12);
        assert!(e.regret.abs() < 1e-12);
        assert!(e.mse.abs() < 1e-12 && e.ece.abs() < 1e-12);
    }

    #[test]
    fn ties_share_the_choice_and_errors_add_up() {
        let b = battery();
        // The prior: every mean 0.5, so each scene's choice is uniform.
        let e = b.evaluate(&[0.5; 4]).unwrap();
        assert!((e.greedy_p - (0.5 + 0.4) / 2.0).abs() < 1e-12);
        assert!((e.regret - ((0.9 - 0.5) + (0.6 - 0.4)) / 2.0).abs() < 1e-12);
        let mse = (0.16 + 0.16 + 0.09 + 0.01) / 4.0;
        assert!((e.mse - mse).abs() < 1e-12);
        // One bin: |0.5 − mean p 0.45|.
        assert!((e.ece - 0.05).abs() < 1e-12);
        // A wrong model picks the worst candidates.
        let e = b.evaluate(&[0.1, 0.9, 0.6, 0.2]).unwrap();
        assert!((e.greedy_p - 0.15).abs() < 1e-12);
        assert!(b.evaluate(&[0.5; 3]).is_err());
    }

    #[test]
    fn each_object_is_scored_on_its_own_scenes() {
        let b = battery();
        let means = [0.1, 0.9, 0.2, 0.6];
        let by_object = b.evaluate_by_object(&means).unwrap();
        let objects: Vec<&str> = by_object.iter().map(|(o, _)| o.as_str()).collect();
        assert_eq!(objects, ["ball", "can"]);
        // ball: the model picks p = 0.1 of (0.9, 0.1); can: it picks 0.6, the best.
        let (ball, can) = (by_object[0].1, by_object[1].1);
        assert!((ball.greedy_p - 0.1).abs() < 1e-12 && (ball.regret - 0.8).abs() < 1e-12);
        assert!((ball.mse - (0.64 + 0.64) / 2.0).abs() < 1e-12);
        assert!((can.greedy_p - 0.6).abs() < 1e-12 && can.mse.abs() < 1e-12);
        // The whole battery is the mean over its (equal-sized) objects.
        let whole = b.evaluate(&means).unwrap();
        assert!((whole.greedy_p - (ball.greedy_p + can.greedy_p) / 2.0).abs() < 1e-12);
        assert!((whole.mse - (ball.mse + can.mse) / 2.0).abs() < 1e-12);
    }

    #[test]
    fn calibration_bins_hold_the_means_and_truths_of_the_ece() {
        use afford_learner::{Dataset, Prior, SmoothedBeta};
        let b = battery();
        // A model without data: the prior mean 0.5 at every candidate, all in bin 5 with the
        // truths 0.9 + 0.1 + 0.2 + 0.6; its ECE is |2.0 − 1.8| / 4.
        let model = SmoothedBeta::new(Dataset::new(2), vec![1.0; 2], Prior::default(), None)
            .unwrap()
            .into();
        let bins = b.calibration(&model, &b.descriptors()).unwrap();
        for (i, bin) in bins.iter().enumerate() {
            if i == 5 {
                assert_eq!(bin.count, 4);
                assert!((bin.predicted - 2.0).abs() < 1e-12 && (bin.truth - 1.8).abs() < 1e-12);
            } else {
                assert_eq!(*bin, super::CalibrationBin::default(), "bin {i}");
            }
        }
        let ece = b.score(&model, &b.descriptors()).unwrap()[3].1;
        assert!((ece - 0.05).abs() < 1e-12, "{ece}");
        assert_eq!(super::calibration_bin(1.0), 9);
        assert_eq!(super::calibration_bin(0.0), 0);
        assert_eq!(super::calibration_bin(0.35), 3);
    }

    #[test]
    fn metrics_are_named_for_their_battery() {
        let e = battery().evaluate(&[0.5; 4]).unwrap();
        let names: Vec<String> = e.named("known").into_iter().map(|(n, _)| n).collect();
        assert_eq!(
            names,
            [
                "eval/known/greedy_p",
                "eval/known/regret",
                "eval/known/mse",
                "eval/known/ece"
            ]
        );
    }

    #[test]
    fn summary_holds_the_noise_floor() {
        let s = battery().summary();
        assert_eq!(s.name, "novel");
        assert_eq!((s.objects, s.scenes, s.candidates), (2, 2, 4));
        assert!((s.noise_floor - (0.01 + 0.01 + 0.0 + 0.04) / 4.0).abs() < 1e-12);
        assert!((s.mean_best_p - 0.75).abs() < 1e-12);
    }
}
