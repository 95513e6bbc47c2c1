//! The world the explorer acts in, as a small trait: a scene to look at, descriptors at its
//! pixels, and grasps with outcomes.
//!
//! [`World`] is what the loop needs and nothing more, so the loop runs on the physics
//! simulator ([`crate::GraspWorld`], the env's `GraspEnv` with the learner's filter bank) and on
//! [`SyntheticWorld`], a Bernoulli problem on a small image with no physics, whose success
//! probability is known exactly: fast enough for tests and benchmarks of the strategies.

use afford_seeds::Seed;
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};

use crate::candidates::CandidateParams;
use crate::error::{AgentError, Result, check_range};

pub use afford_env::{Action, Randomization, Reason};

/// The outcome of one grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Whether the object was lifted and held.
    pub success: bool,
    /// Why.
    pub reason: Reason,
    /// The pixel of the point the hand actually reached, if known and inside the image.
    pub actual_pixel: Option<[u32; 2]>,
    /// How far the object rose, metres.
    pub lift: f64,
    /// What the world's domain randomisation drew for the scene, if it randomises.
    pub randomization: Option<Randomization>,
}

/// A world the explorer can look at and grasp in, one scene per trial. A batch explores
/// copies of it in parallel, one per grasp of a round.
pub trait World: Clone + Send + Sync {
    /// Puts the scene of `scene_seed` in front of the agent; returns its object's name. The same
    /// seed gives the same scene and the same grasp noise.
    fn reset(&mut self, scene_seed: u64) -> Result<String>;

    /// Width and height of the current image.
    fn size(&self) -> (u32, u32);

    /// Saturation of the current image, row-major, in [0, 1].
    fn saturation(&self) -> &[f32];

    /// The object mask of the current image (privileged information), if the world has one.
    fn mask(&self) -> Option<&[bool]>;

    /// Number of features in a full descriptor.
    fn num_features(&self) -> usize;

    /// Raw descriptors of the current image at `pixels`, restricted to `features` (indices into
    /// the full descriptor), row-major: `pixels.len() × features.len()`.
    fn describe(&self, pixels: &[[u32; 2]], features: &[usize]) -> Result<Vec<f64>>;

    /// Raw descriptors of the current image for the grasps `actions`, in the hand's frame
    /// (see [`crate::Perception::describe_at`]), restricted to `features`, row-major:
    /// `actions.len() × features.len()`. At yaw 0 these are [`World::describe`]'s; a world
    /// with no hand orientation (the default) refuses any other yaw.
    fn describe_at(&self, actions: &[Action], features: &[usize]) -> Result<Vec<f64>> {
        if let Some(turned) = actions.iter().find(|a| a.yaw != 0.0) {
            return Err(AgentError::BadParameter {
                name: "yaw",
                problem: format!("{} rad: this world's hand does not turn", turned.yaw),
            });
        }
        let pixels: Vec<[u32; 2]> = actions.iter().map(|a| a.pixel).collect();
        self.describe(&pixels, features)
    }

    /// Standard deviation of the control noise, metres on the table plane.
    fn control_noise(&self) -> f64;

    /// The pixel the hand would reach aiming at `pixel` with an `offset` (metres, on the table
    /// plane, along the world's horizontal axes), clamped into the image.
    fn offset_pixel(&self, pixel: [u32; 2], offset: [f64; 2]) -> [u32; 2];

    /// Grasps at `action`'s pixel with the hand turned by its yaw, in the current scene; a
    /// world with no hand orientation refuses a yaw other than 0.
    fn grasp(&mut self, action: Action) -> Result<Outcome>;

    /// The candidate pixels of the current scene (see [`CandidateParams::select`]).
    fn candidates(&self, params: &CandidateParams) -> Result<Vec<[u32; 2]>> {
        let (w, h) = self.size();
        params.select(self.saturation(), self.mask(), w, h)
    }

    /// The candidate grasps of the current scene: the candidate pixels at every yaw of
    /// `params` (see [`CandidateParams::actions`]).
    fn candidate_actions(&self, params: &CandidateParams) -> Result<Vec<Action>> {
        Ok(params.actions(&self.candidates(params)?))
    }
}

/// The salt of a synthetic scene's grasp draws (ASCII "grasp"): the one salted branch of the
/// seed tree, kept for the values the strategy tests rely on.
const GRASP_SALT: u64 = 0x0067_7261_7370;

/// The shape of a [`SyntheticWorld`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticParams {
    /// Image width, pixels (default 40).
    pub width: u32,
    /// Image height, pixels (default 30).
    pub height: u32,
    /// Size of a pixel on the table, metres (default 0.005).
    pub metres_per_pixel: f64,
    /// Control noise σ, metres (default 0).
    pub noise: f64,
    /// Probability that a grasp is invalid (default 0).
    pub invalid_rate: f64,
}

impl Default for SyntheticParams {
    fn default() -> Self {
        Self {
            width: 40,
            height: 30,
            metres_per_pixel: 0.005,
            noise: 0.0,
            invalid_rate: 0.0,
        }
    }
}

/// Features of a [`SyntheticWorld`] descriptor.
pub const SYNTHETIC_FEATURES: usize = 4;

/// A Bernoulli grasping problem without physics. Each scene is a saturated disc (the object)
/// at a seeded place and size on a grey image. A pixel's descriptor has
/// [`SYNTHETIC_FEATURES`] features: its distance from the disc's centre in radii (the one
/// that matters), its signed horizontal offset in radii, seeded per-pixel noise, and a
/// constant. A grasp lands at the aimed pixel plus Gaussian noise and succeeds with
/// probability `0.9·exp(−4 r²)` of the landing pixel's radial distance `r` inside the disc,
/// 0 outside it.
#[derive(Debug, Clone)]
pub struct SyntheticWorld {
    params: SyntheticParams,
    scene_seed: u64,
    saturation: Vec<f32>,
    mask: Vec<bool>,
    descriptors: Vec<f64>,
}

impl SyntheticWorld {
    /// A world of the given shape, showing the scene of seed 0 until the first reset.
    pub fn new(params: SyntheticParams) -> Result<Self> {
        if params.width == 0 || params.height == 0 {
            return Err(AgentError::BadParameter {
                name: "synthetic.size",
                problem: "width and height must be positive".to_string(),
            });
        }
        check_range(
            "synthetic.metres_per_pixel",
            params.metres_per_pixel,
            1e-9,
            1e9,
        )?;
        check_range("synthetic.noise", params.noise, 0.0, 1e9)?;
        check_range("synthetic.invalid_rate", params.invalid_rate, 0.0, 1.0)?;
        let mut world = Self {
            params,
            scene_seed: 0,
            saturation: Vec::new(),
            mask: Vec::new(),
            descriptors: Vec::new(),
        };
        world.draw_scene(0);
        Ok(world)
    }

    fn draw_scene(&mut self, scene_seed: u64) {
        let SyntheticParams { width, height, .. } = self.params;
        let mut rng = Seed::new(scene_seed).rng();
        let (w, h) = (f64::from(width), f64::from(height));
        let radius = rng.random_range(0.15..0.25) * w.min(h);
        let centre = [
            rng.random_range(radius..(w - radius).max(radius + 1e-9)),
            rng.random_range(radius..(h - radius).max(radius + 1e-9)),
        ];
        let n = (width * height) as usize;
        self.scene_seed = scene_seed;
        self.saturation = Vec::with_capacity(n);
        self.mask = Vec::with_capacity(n);
        self.descriptors = Vec::with_capacity(n * SYNTHETIC_FEATURES);
        for v in 0..height {
            for u in 0..width {
                let dx = (f64::from(u) + 0.5 - centre[0]) / radius;
                let dy = (f64::from(v) + 0.5 - centre[1]) / radius;
                let r = dx.hypot(dy);
                let noise: f64 = StandardNormal.sample(&mut rng);
                self.saturation.push(if r <= 1.0 { 0.8 } else { 0.02 });
                self.mask.push(r <= 1.0);
                self.descriptors.extend_from_slice(&[r, dx, noise, 1.0]);
            }
        }
    }

    fn index(&self, [u, v]: [u32; 2]) -> usize {
        v as usize * self.params.width as usize + u as usize
    }

    /// The exact success probability of a grasp landing on `pixel` of the current scene.
    pub fn success_probability(&self, pixel: [u32; 2]) -> f64 {
        let r = self.descriptors[self.index(pixel) * SYNTHETIC_FEATURES];
        if r <= 1.0 {
            0.9 * (-4.0 * r * r).exp()
        } else {
            0.0
        }
    }

    fn clamp(&self, u: f64, v: f64) -> [u32; 2] {
        let max_u = f64::from(self.params.width - 1);
        let max_v = f64::from(self.params.height - 1);
        [
            u.round().clamp(0.0, max_u) as u32,
            v.round().clamp(0.0, max_v) as u32,
        ]
    }
}

impl World for SyntheticWorld {
    fn reset(&mut self, scene_seed: u64) -> Result<String> {
        self.draw_scene(scene_seed);
        Ok("disc".to_string())
    }

    fn size(&self) -> (u32, u32) {
        (self.params.width, self.params.height)
    }

    fn saturation(&self) -> &[f32] {
        &self.saturation
    }

    fn mask(&self) -> Option<&[bool]> {
        Some(&self.mask)
    }

    fn num_features(&self) -> usize {
        SYNTHETIC_FEATURES
    }

    fn describe(&self, pixels: &[[u32; 2]], features: &[usize]) -> Result<Vec<f64>> {
        let (w, h) = self.size();
        let mut out = Vec::with_capacity(pixels.len() * features.len());
        for &p in pixels {
            if p[0] >= w || p[1] >= h {
                return Err(AgentError::World(format!("pixel {p:?} outside the image")));
            }
            let row = &self.descriptors[self.index(p) * SYNTHETIC_FEATURES..][..SYNTHETIC_FEATURES];
            for &f in features {
                out.push(*row.get(f).ok_or_else(|| {
                    AgentError::World(format!("feature {f} of {SYNTHETIC_FEATURES}"))
                })?);
            }
        }
        Ok(out)
    }

    fn control_noise(&self) -> f64 {
        self.params.noise
    }

    fn offset_pixel(&self, pixel: [u32; 2], offset: [f64; 2]) -> [u32; 2] {
        let mpp = self.params.metres_per_pixel;
        self.clamp(
            f64::from(pixel[0]) + offset[0] / mpp,
            f64::from(pixel[1]) + offset[1] / mpp,
        )
    }

    fn grasp(&mut self, action: Action) -> Result<Outcome> {
        if action.yaw != 0.0 {
            return Err(AgentError::BadParameter {
                name: "yaw",
                problem: format!("{} rad: the synthetic hand does not turn", action.yaw),
            });
        }
        let pixel = action.pixel;
        let (w, h) = self.size();
        if pixel[0] >= w || pixel[1] >= h {
            return Err(AgentError::World(format!(
                "pixel {pixel:?} outside the image"
            )));
        }
        // The grasp's randomness is fixed by the scene seed, like the env's control noise.
        let mut rng = Seed::new(self.scene_seed).salted(GRASP_SALT).rng();
        let sigma = self.params.noise;
        let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
        let offset = [sigma * normal(), sigma * normal()];
        let invalid = rng.random::<f64>() < self.params.invalid_rate;
        let coin: f64 = rng.random();
        if invalid {
            return Ok(Outcome {
                success: false,
                reason: Reason::Invalid,
                actual_pixel: None,
                lift: 0.0,
                randomization: None,
            });
        }
        let actual = self.offset_pixel(pixel, offset);
        let on_object = self.mask[self.index(actual)];
        let success = coin < self.success_probability(actual);
        Ok(Outcome {
            success,
            reason: match (success, on_object) {
                (true, _) => Reason::Success,
                (false, true) => Reason::Slipped,
                (false, false) => Reason::Missed,
            },
            actual_pixel: Some(actual),
            lift: if success { 0.15 } else { 0.0 },
            randomization: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_are_seeded_and_differ() {
        let mut a = SyntheticWorld::new(SyntheticParams::default()).unwrap();
        let mut b = a.clone();
        a.reset(5).unwrap();
        b.reset(5).unwrap();
        assert_eq!(a.saturation(), b.saturation());
        assert_eq!(
            a.grasp(Action::at([20, 15])).unwrap(),
            b.grasp(Action::at([20, 15])).unwrap()
        );
        b.reset(6).unwrap();
        assert_ne!(a.saturation(), b.saturation());
    }

    #[test]
    fn candidates_lie_on_the_disc_and_describe_picks_features() {
        let mut world = SyntheticWorld::new(SyntheticParams::default()).unwrap();
        world.reset(3).unwrap();
        let c = world.candidates(&CandidateParams::default()).unwrap();
        assert!(!c.is_empty());
        let x = world.describe(&c, &[0, 3]).unwrap();
        assert_eq!(x.len(), 2 * c.len());
        assert!(x.chunks(2).all(|row| row[0] <= 1.0 && row[1] == 1.0));
        assert!(world.describe(&[[40, 0]], &[0]).is_err());
        assert!(world.describe(&[[0, 0]], &[4]).is_err());
    }

    #[test]
    fn offsets_move_by_metres_over_pixel_size() {
        let world = SyntheticWorld::new(SyntheticParams::default()).unwrap();
        assert_eq!(world.offset_pixel([10, 10], [0.01, -0.005]), [12, 9]);
        assert_eq!(world.offset_pixel([0, 0], [-1.0, -1.0]), [0, 0]);
    }
}
