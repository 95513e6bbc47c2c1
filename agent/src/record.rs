//! The trial record: one line of the trial log, everything needed to study or replay a trial.

use afford_learner::Posterior;
use serde::{Deserialize, Serialize};

use crate::world::{Randomization, Reason};

/// One grasp trial as the explorer saw and did it. Serialised as one JSON object per line of
/// `trials.jsonl`; [`crate::Explorer::replay`] rebuilds the model from a sequence of them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialRecord {
    /// Index of the trial in its run, from 0.
    pub trial: usize,
    /// The object of the scene.
    pub object: String,
    /// The scene seed (derived from the run seed and the trial index).
    pub scene_seed: u64,
    /// The strategy's CLI name.
    pub strategy: String,
    /// How many candidate pixels the strategy chose among.
    pub candidates: usize,
    /// The selected pixel `[u, v]`.
    pub pixel: [u32; 2],
    /// The hand's yaw, radians in [0, π), when the candidates carry more than one (absent at
    /// `yaws = 1`, where it is 0, so those logs keep their bytes). The world does not perturb
    /// it: the yaw reached is this one, and the descriptor is in its frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw: Option<f64>,
    /// The pixel of the point the hand actually reached, after control noise (absent when the
    /// trial never got that far or the point left the image).
    pub actual_pixel: Option<[u32; 2]>,
    /// Whether the object was lifted and held.
    pub success: bool,
    /// The outcome's reason.
    pub reason: Reason,
    /// Lift of the object in metres, as measured by the world.
    pub lift: f64,
    /// Posterior α at the selected pixel, before the trial.
    pub alpha: f64,
    /// Posterior β at the selected pixel, before the trial.
    pub beta: f64,
    /// Posterior mean at the selected pixel, before the trial.
    pub mean: f64,
    /// Posterior variance at the selected pixel, before the trial.
    pub var: f64,
    /// With noise-aware choice, the noise-averaged posterior mean the strategy scored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noisy_mean: Option<f64>,
    /// With noise-aware choice, the variance of the noise-averaged posterior.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noisy_var: Option<f64>,
    /// What the world's domain randomisation drew for the scene (absent when it does not
    /// randomise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomization: Option<Randomization>,
    /// Features active in the model when the choice was made.
    pub active_features: usize,
    /// The raw descriptor (every feature) at the actual pixel, the point actually grasped;
    /// absent when there is no actual pixel.
    pub descriptor: Option<Vec<f64>>,
}

impl TrialRecord {
    /// Whether the trial counts as data: a valid outcome with a descriptor. Invalid trials are
    /// logged but never fed to the model.
    pub fn is_data(&self) -> bool {
        self.reason != Reason::Invalid && self.descriptor.is_some()
    }

    /// The posterior at the selected pixel that the record carries.
    pub fn posterior(&self) -> Posterior {
        Posterior::new(self.alpha, self.beta)
    }
}
