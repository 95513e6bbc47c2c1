//! The gym-style environment: `reset` draws a scene, `step` runs one grasp, plus ground truth.

use rand::rngs::ChaCha12Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::Serialize;

use crate::action::Action;
use crate::catalogue::ObjectSpec;
use crate::config::{EnvConfig, ValidEnvConfig};
use crate::error::EnvError;
use crate::frames::FrameRecorder;
use crate::grasp::{Reason, TrialOutcome, TrialView, run_trial};
use afford_seeds::Seed;

use crate::math::{Pose, arr3};
use crate::observation::{Frame, Observation};
use crate::randomize::Randomization;
use crate::render::render;
use crate::spaces::{ActionSpace, ObservationSpace};
use crate::world::{PreparedObject, Scene};

/// The counted branches ([`Seed::nth`]) of one scene seed.
const SCENE_STREAM: u64 = 1;
const CONTROL_STREAM: u64 = 2;

/// What happened in an episode so far.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Info {
    /// Whether the grasp succeeded (false at reset).
    pub success: bool,
    /// The object's catalogue name.
    pub object: String,
    /// The object's resting pose (for example `upright`, `lying`).
    pub rest: String,
    /// The seed that fixes the scene and the grasp's control noise.
    pub scene_seed: u64,
    /// The selected pixel (`None` at reset).
    pub pixel: Option<[u32; 2]>,
    /// The hand's yaw of the grasp, radians (0 at reset); left out of the JSON when 0, so that
    /// the unturned hand's records keep their bytes.
    #[serde(skip_serializing_if = "crate::is_unturned")]
    pub yaw: f64,
    /// The point the hand actually aimed at: the 3-D point under the pixel plus the control
    /// noise on the table plane (`None` at reset, or if the pixel's ray meets nothing).
    pub actual_point: Option<[f64; 3]>,
    /// The pixel of `actual_point`, if it is inside the image.
    pub actual_pixel: Option<[u32; 2]>,
    /// Rise of the object's centre of mass, metres.
    pub lift: f64,
    /// Why the grasp ended so. At reset, before any grasp, this is `Missed` and `pixel` is
    /// `None`.
    pub reason: Reason,
    /// Simulated physics steps.
    pub steps: u64,
    /// What `[randomize]` drew for the scene; absent when nothing is randomised.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub randomization: Option<Randomization>,
}

/// The result of [`GraspEnv::step`]. The episode is over; the scene the grasp was made in is
/// still [`GraspEnv::observation`] until `reset` draws a new one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    /// 1.0 on success, 0.0 otherwise.
    pub reward: f64,
    /// Always true: one grasp per episode.
    pub terminated: bool,
    /// Always false: there is no time limit within an episode.
    pub truncated: bool,
    /// The outcome.
    pub info: Info,
}

/// Monte-Carlo ground truth at a pixel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Truth {
    /// Success rate over the valid samples (NaN if none is valid).
    pub p: f64,
    /// Its standard error, `sqrt(p (1 - p) / n)` over the n valid samples.
    pub stderr: f64,
    /// Samples drawn.
    pub samples: usize,
    /// Samples left out because their physics went bad.
    pub invalid: usize,
}

/// The grasp world behind a gym-style API.
#[derive(Debug, Clone)]
pub struct GraspEnv {
    config: ValidEnvConfig,
    objects: Vec<PreparedObject>,
    /// The reset stream: scene seeds are `Seed(stream_seed).nth(0).nth(counter)`.
    stream_seed: u64,
    stream_counter: u64,
    scene: Scene,
    /// The scene's object as `[randomize]` varied it (`None`: the catalogue's own).
    scene_object: Option<PreparedObject>,
    /// The scene's observation, rendered in place by every reset and lent out.
    observation: Observation,
    done: bool,
}

impl GraspEnv {
    /// A world drawing its scenes from `config.objects` (names in the configuration's
    /// catalogue), reset with seed 0.
    pub fn new(config: EnvConfig) -> Result<Self, EnvError> {
        Self::from_valid_config(config.validate()?)
    }

    /// [`GraspEnv::new`] for a configuration checked already.
    pub fn from_valid_config(config: ValidEnvConfig) -> Result<Self, EnvError> {
        let catalogue = config.catalogue();
        let specs = config
            .objects
            .iter()
            .map(|name| catalogue.find(name).cloned())
            .collect::<Result<Vec<_>, _>>()?;
        Self::build(config, specs)
    }

    /// A world drawing its scenes from the given object specifications (for example a catalogue
    /// object made narrower); `config.objects` is then not used. A spec that gives no rest
    /// finds its rests by dropping. Reset with seed 0.
    pub fn with_objects(config: EnvConfig, specs: Vec<ObjectSpec>) -> Result<Self, EnvError> {
        Self::build(config.validate()?, specs)
    }

    fn build(config: ValidEnvConfig, specs: Vec<ObjectSpec>) -> Result<Self, EnvError> {
        if specs.is_empty() {
            return Err(EnvError::InvalidArgument("no objects given".into()));
        }
        let objects = specs
            .into_iter()
            .map(|spec| {
                let id = config.catalogue().mask_label(&spec.name);
                PreparedObject::new(crate::rests::with_rests(spec)?, id)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let scene = Scene::random(&config, &objects, 0, &mut Seed::new(0).rng(), None);
        let mut env = Self {
            observation: Observation::empty(scene.camera.clone()),
            config,
            objects,
            scene,
            scene_object: None,
            done: false,
            stream_seed: 0,
            stream_counter: 0,
        };
        env.reset(Some(0));
        Ok(env)
    }

    /// Starts an episode: a new scene (object, stable pose, light and camera jitter) from `seed`,
    /// or from the current stream if `None`. A given seed makes this and every later scene
    /// reproducible; the scene seed also fixes the control noise of the next grasp. The
    /// observation is rendered in place and lent: it stays [`GraspEnv::observation`] until the
    /// next reset, so a caller that keeps it past then clones it.
    pub fn reset(&mut self, seed: Option<u64>) -> (&Observation, Info) {
        let scene_seed = match seed {
            Some(s) => {
                self.stream_seed = s;
                self.stream_counter = 0;
                s
            }
            None => {
                self.stream_counter += 1;
                Seed::new(self.stream_seed)
                    .nth(0)
                    .nth(self.stream_counter)
                    .value()
            }
        };
        let mut rng = Seed::new(scene_seed).nth(SCENE_STREAM).rng();
        let randomization = self.config.randomize.draw(scene_seed);
        self.scene = Scene::random(
            &self.config,
            &self.objects,
            scene_seed,
            &mut rng,
            randomization,
        );
        self.scene_object = self
            .scene
            .randomization
            .as_ref()
            .filter(|r| r.varies_object())
            .map(|r| self.objects[self.scene.object].varied(r));
        self.done = false;
        let solids = self.object().solids(&self.scene.pose);
        self.observation.camera.clone_from(&self.scene.camera);
        render(
            &self.scene.light(&self.config),
            &solids,
            &mut self.observation,
        );
        if let Some(r) = &self.scene.randomization {
            r.add_depth_noise(scene_seed, &mut self.observation.depth);
        }
        (&self.observation, self.reset_info())
    }

    /// The object of the current scene, as randomisation varied it.
    fn object(&self) -> &PreparedObject {
        self.scene_object
            .as_ref()
            .unwrap_or(&self.objects[self.scene.object])
    }

    fn reset_info(&self) -> Info {
        let object = self.object();
        Info {
            success: false,
            object: object.spec.name.clone(),
            rest: object
                .spec
                .rests
                .get(self.scene.rest)
                .map_or("upright", |r| r.name.as_str())
                .to_string(),
            scene_seed: self.scene.seed,
            pixel: None,
            yaw: 0.0,
            actual_point: None,
            actual_pixel: None,
            lift: 0.0,
            reason: Reason::Missed,
            steps: 0,
            randomization: self.scene.randomization.clone(),
        }
    }

    /// One grasp at `action`'s pixel with the hand turned by its yaw; an error for a pixel
    /// outside the image, a yaw outside [0, π) or when the episode is over.
    pub fn step(&mut self, action: &Action) -> Result<Step, EnvError> {
        self.step_observed(action, None)
    }

    /// Like [`GraspEnv::step`], and also returns RGB frames of the trial with the hand drawn,
    /// one every `every` physics steps (at least 1).
    pub fn step_with_frames(
        &mut self,
        action: &Action,
        every: usize,
    ) -> Result<(Step, Vec<Frame>), EnvError> {
        let mut recorder = FrameRecorder::new(
            self.scene.camera.clone(),
            self.scene.light(&self.config),
            self.object().clone(),
            every,
        );
        let step =
            self.step_observed(action, Some(&mut |view: &TrialView| recorder.record(view)))?;
        Ok((step, recorder.into_frames()))
    }

    fn step_observed(
        &mut self,
        action: &Action,
        observe: Option<&mut dyn FnMut(&TrialView)>,
    ) -> Result<Step, EnvError> {
        self.action_space().check(action)?;
        if self.done {
            return Err(EnvError::NeedsReset);
        }
        self.done = true;
        let noise = self.draw_noise_from_stream();
        let (outcome, actual) = self.trial(action, noise, observe);
        let mut info = self.reset_info();
        info.pixel = Some(action.pixel);
        info.yaw = action.yaw;
        info.actual_point = actual;
        info.actual_pixel = actual
            .and_then(|p| self.scene.camera.project(p))
            .and_then(|uv| self.scene.camera.pixel_of(uv));
        info.success = outcome.reason == Reason::Success;
        info.reason = outcome.reason;
        info.lift = outcome.lift;
        info.steps = outcome.steps;
        Ok(Step {
            reward: if info.success { 1.0 } else { 0.0 },
            terminated: true,
            truncated: false,
            info,
        })
    }

    /// The control noise of the scene's grasp, fixed by the scene seed.
    fn draw_noise_from_stream(&self) -> [f64; 2] {
        let mut rng = Seed::new(self.scene.seed).nth(CONTROL_STREAM).rng();
        draw_noise(&mut rng, self.config.noise)
    }

    /// The 3-D point under `pixel`: the first surface its ray meets (object or table).
    pub fn point_at(&self, pixel: [u32; 2]) -> Option<[f64; 3]> {
        let (origin, dir) = self.scene.camera.ray(pixel);
        let o = crate::math::vec3(origin);
        let d = crate::math::vec3(dir);
        let solids = self.object().solids(&self.scene.pose);
        let t_table = if d.y < 0.0 { -o.y / d.y } else { f32::INFINITY };
        let t = match crate::render::cast(&solids, o, d, t_table) {
            Some(hit) => hit.t,
            None => {
                let p = o + d * t_table;
                let on_table = t_table.is_finite()
                    && p.x.abs() <= crate::render::TABLE_HALF[0]
                    && p.z.abs() <= crate::render::TABLE_HALF[1];
                if !on_table {
                    return None;
                }
                t_table
            }
        };
        Some(arr3(o + d * t))
    }

    /// One trial from the post-reset scene at `action`'s pixel and yaw with control noise
    /// `noise` (metres, x and z): the outcome and the aimed point.
    fn trial(
        &self,
        action: &Action,
        noise: [f64; 2],
        observe: Option<&mut dyn FnMut(&TrialView)>,
    ) -> (TrialOutcome, Option<[f64; 3]>) {
        let Some(point) = self.point_at(action.pixel) else {
            return (
                TrialOutcome {
                    reason: Reason::Invalid,
                    lift: 0.0,
                    steps: 0,
                },
                None,
            );
        };
        let actual = [point[0] + noise[0], point[1], point[2] + noise[1]];
        let object = self.object();
        let outcome = run_trial(
            &self.config,
            object,
            &self.scene.pose,
            [actual[0] as f32, actual[2] as f32],
            action.yaw as f32,
            observe,
        );
        (outcome, Some(actual))
    }

    /// The current observation (of the last reset).
    pub fn observation(&self) -> &Observation {
        &self.observation
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The pixels of the image.
    pub fn action_space(&self) -> ActionSpace {
        ActionSpace {
            width: self.config.camera.width,
            height: self.config.camera.height,
        }
    }

    /// Images of the configured size with ids of the configured objects.
    pub fn observation_space(&self) -> ObservationSpace {
        ObservationSpace {
            width: self.config.camera.width,
            height: self.config.camera.height,
            ids: self.objects.iter().map(|o| o.id).collect(),
        }
    }

    /// The world pose of the object in the current scene (translation, axis-angle rotation).
    pub fn object_pose(&self) -> ([f64; 3], [f64; 3]) {
        let pose: Pose = self.scene.pose;
        (arr3(pose.translation), arr3(pose.rotation.to_scaled_axis()))
    }

    /// Ground truth: the success rate at `pixel` of the current scene over `samples` trials
    /// with independent control noise, each from the post-reset scene, run in parallel. The
    /// result depends only on the scene, `pixel`, `samples` and `seed`, not on the thread count.
    /// Invalid samples are left out of `p` and counted. The hand is unturned; see
    /// [`GraspEnv::success_probability_at`] for a turned one.
    pub fn success_probability(
        &self,
        pixel: [u32; 2],
        samples: usize,
        seed: u64,
    ) -> Result<Truth, EnvError> {
        self.success_probability_at(&Action::at(pixel), samples, seed)
    }

    /// [`GraspEnv::success_probability`] at `action`'s pixel with the hand turned by its yaw;
    /// the same samples' control noise whatever the yaw.
    pub fn success_probability_at(
        &self,
        action: &Action,
        samples: usize,
        seed: u64,
    ) -> Result<Truth, EnvError> {
        self.action_space().check(action)?;
        if samples == 0 {
            return Err(EnvError::InvalidArgument("samples must be > 0".into()));
        }
        let reasons: Vec<Reason> = (0..samples)
            .into_par_iter()
            .map(|i| {
                let mut rng = Seed::new(seed).nth(i as u64).rng();
                let noise = draw_noise(&mut rng, self.config.noise);
                self.trial(action, noise, None).0.reason
            })
            .collect();
        Ok(truth_of(&reasons))
    }
}

/// The summary of trial outcomes: success rate over the valid ones and its standard error.
pub(crate) fn truth_of(reasons: &[Reason]) -> Truth {
    let invalid = reasons.iter().filter(|r| **r == Reason::Invalid).count();
    let valid = reasons.len() - invalid;
    let successes = reasons.iter().filter(|r| **r == Reason::Success).count();
    let p = successes as f64 / valid as f64;
    Truth {
        p,
        stderr: (p * (1.0 - p) / valid as f64).sqrt(),
        samples: reasons.len(),
        invalid,
    }
}

/// Gaussian control noise of standard deviation `sigma` along x and z.
fn draw_noise(rng: &mut ChaCha12Rng, sigma: f64) -> [f64; 2] {
    let a: f64 = StandardNormal.sample(rng);
    let b: f64 = StandardNormal.sample(rng);
    [sigma * a, sigma * b]
}
