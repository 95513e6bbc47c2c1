//! Domain randomisation (`[env.randomize]`): ranges that a scene's appearance and physics are
//! drawn from, each off unless given.
//!
//! Every value is drawn from the scene seed, each quantity from a branch of its own
//! (`Seed(z).nth(3).branch(k)`, k its place in [`RandomizeConfig`]), so a seed still fixes every
//! byte, and giving one more range leaves the values of the others as they were. The scene draw
//! itself (`nth(1)`: object, pose, camera and light jitter) and the control noise (`nth(2)`) do
//! not move, so with randomisation off every scene, render and grasp is what it was; the
//! per-pixel depth noise comes from `nth(4)`. What was drawn is returned as a [`Randomization`]
//! in the episode's info (and so in `trials.jsonl`).
//!
//! The object's changes (colours, friction, mass, scale) make a varied copy of the prepared
//! object for the scene, which the camera, the grasp and the Monte-Carlo truth all use; the
//! scale is uniform about the object's origin, so a mesh keeps its decomposition, scaled.

use afford_seeds::Seed;
use rand::RngExt;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::error::{EnvError, readable};

/// The branch of a scene seed that the randomised values are drawn from.
pub(crate) const RANDOMIZE_STREAM: u64 = 3;
/// The branch of a scene seed that the per-pixel depth noise is drawn from.
pub(crate) const DEPTH_NOISE_STREAM: u64 = 4;

/// A closed range `[low, high]` a value is drawn from uniformly (`low == high` fixes it).
pub type Range = [f64; 2];

/// `[env.randomize]`: what varies from scene to scene, and within which range. Every key is
/// optional; none is given by default, and then nothing is randomised.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomizeConfig {
    /// Shift of the hue of every colour of the object (parts and patterns), degrees, in
    /// [-180, 180].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hue_shift_deg: Option<Range>,
    /// Factor on the saturation of every colour of the object, in [0, 10] (the result is
    /// clamped to full saturation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub saturation_scale: Option<Range>,
    /// The table's colour, `[[r, g, b], [r, g, b]]`: each channel drawn between the two
    /// corners, 0–255 (the default table is grey 150).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table_colour: Option<[[f64; 3]; 2]>,
    /// Factor on the object's friction coefficient, in [0, 10].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_scale: Option<Range>,
    /// Factor on the object's mass, in (0, 10].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_scale: Option<Range>,
    /// Uniform factor on the object's size (mass kept, so its density changes), in [0.2, 5].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scale: Option<Range>,
    /// The light's azimuth, degrees, in place of `light.azimuth_deg` (its jitter still applies).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub light_azimuth_deg: Option<Range>,
    /// The light's elevation, degrees, in place of `light.elevation_deg`, in (0, 90].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub light_elevation_deg: Option<Range>,
    /// The camera's distance to the workspace, metres, in place of `camera.distance`, in
    /// [0.2, 3] (its jitter still applies).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera_distance: Option<Range>,
    /// The camera's pitch, degrees, in place of `camera.pitch_deg`, in (5, 85].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera_pitch_deg: Option<Range>,
    /// Standard deviation of Gaussian noise added to every depth pixel that meets a surface,
    /// metres, in [0, 0.05] (RGB and mask are not affected).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth_noise: Option<Range>,
}

/// The values one scene drew ([`RandomizeConfig`]); a key is present when its range is given.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Randomization {
    /// Hue shift of the object's colours, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hue_shift_deg: Option<f64>,
    /// Factor on the object's colour saturation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub saturation_scale: Option<f64>,
    /// The table's colour.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table_colour: Option<[u8; 3]>,
    /// Factor on the object's friction.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub friction_scale: Option<f64>,
    /// Factor on the object's mass.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_scale: Option<f64>,
    /// Factor on the object's size.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
    /// The light's azimuth before jitter, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub light_azimuth_deg: Option<f64>,
    /// The light's elevation before jitter, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub light_elevation_deg: Option<f64>,
    /// The camera's distance before jitter, metres.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera_distance: Option<f64>,
    /// The camera's pitch before jitter, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera_pitch_deg: Option<f64>,
    /// Standard deviation of the depth noise, metres.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth_noise: Option<f64>,
}

impl Randomization {
    /// Whether the object itself differs from its catalogue entry.
    pub(crate) fn varies_object(&self) -> bool {
        self.hue_shift_deg.is_some()
            || self.saturation_scale.is_some()
            || self.friction_scale.is_some()
            || self.mass_scale.is_some()
            || self.scale.is_some()
    }

    /// `colour` with this draw's hue shift and saturation factor.
    pub(crate) fn colour(&self, colour: [u8; 3]) -> [u8; 3] {
        if self.hue_shift_deg.is_none() && self.saturation_scale.is_none() {
            return colour;
        }
        let (h, s, v) = hsv(colour);
        let h = h + self.hue_shift_deg.unwrap_or(0.0);
        let s = (s * self.saturation_scale.unwrap_or(1.0)).clamp(0.0, 1.0);
        rgb(h, s, v)
    }

    /// Gaussian noise of the drawn standard deviation on every finite `depth`, from the
    /// scene's depth-noise branch, in pixel order.
    pub(crate) fn add_depth_noise(&self, scene_seed: u64, depth: &mut [f32]) {
        let Some(sigma) = self.depth_noise.filter(|s| *s > 0.0) else {
            return;
        };
        let Ok(normal) = Normal::new(0.0, sigma) else {
            return;
        };
        let mut rng = Seed::new(scene_seed).nth(DEPTH_NOISE_STREAM).rng();
        for d in depth.iter_mut().filter(|d| d.is_finite()) {
            *d = (*d as f64 + normal.sample(&mut rng)).max(0.0) as f32;
        }
    }
}

impl RandomizeConfig {
    /// Whether nothing is randomised (every key absent).
    pub fn is_off(&self) -> bool {
        *self == Self::default()
    }

    /// The values of the scene of seed `scene_seed`, or `None` when nothing is randomised.
    pub(crate) fn draw(&self, scene_seed: u64) -> Option<Randomization> {
        if self.is_off() {
            return None;
        }
        let node = Seed::new(scene_seed).nth(RANDOMIZE_STREAM);
        let uniform = |k: u64, range: &Option<Range>| {
            range.map(|[low, high]| {
                let u: f64 = node.branch(k).rng().random();
                low + u * (high - low)
            })
        };
        let table_colour = self.table_colour.map(|[low, high]| {
            let mut rng = node.branch(2).rng();
            std::array::from_fn(|c| {
                let u: f64 = rng.random();
                (low[c] + u * (high[c] - low[c])).round().clamp(0.0, 255.0) as u8
            })
        });
        Some(Randomization {
            hue_shift_deg: uniform(0, &self.hue_shift_deg),
            saturation_scale: uniform(1, &self.saturation_scale),
            table_colour,
            friction_scale: uniform(3, &self.friction_scale),
            mass_scale: uniform(4, &self.mass_scale),
            scale: uniform(5, &self.scale),
            light_azimuth_deg: uniform(6, &self.light_azimuth_deg),
            light_elevation_deg: uniform(7, &self.light_elevation_deg),
            camera_distance: uniform(8, &self.camera_distance),
            camera_pitch_deg: uniform(9, &self.camera_pitch_deg),
            depth_noise: uniform(10, &self.depth_noise),
        })
    }

    /// Checks every range: finite, low <= high, inside the bounds each key documents.
    pub(crate) fn check(&self) -> Result<(), EnvError> {
        let ranges: [(&str, Option<Range>, f64, f64, bool); 10] = [
            ("hue_shift_deg", self.hue_shift_deg, -180.0, 180.0, true),
            ("saturation_scale", self.saturation_scale, 0.0, 10.0, true),
            ("friction_scale", self.friction_scale, 0.0, 10.0, true),
            ("mass_scale", self.mass_scale, 0.0, 10.0, false),
            ("scale", self.scale, 0.2, 5.0, true),
            (
                "light_azimuth_deg",
                self.light_azimuth_deg,
                -360.0,
                360.0,
                true,
            ),
            (
                "light_elevation_deg",
                self.light_elevation_deg,
                0.0,
                90.0,
                false,
            ),
            ("camera_distance", self.camera_distance, 0.2, 3.0, true),
            ("camera_pitch_deg", self.camera_pitch_deg, 5.0, 85.0, false),
            ("depth_noise", self.depth_noise, 0.0, 0.05, true),
        ];
        for (key, range, low, high, low_included) in ranges {
            if let Some(range) = range {
                check_range(key, range, low, high, low_included)?;
            }
        }
        if let Some([low, high]) = self.table_colour {
            for c in 0..3 {
                check_range("table_colour", [low[c], high[c]], 0.0, 255.0, true)?;
            }
        }
        Ok(())
    }
}

/// `Err` naming `randomize.<key>` unless `range` is finite, ordered and within the bounds.
fn check_range(
    key: &str,
    [lo, hi]: Range,
    low: f64,
    high: f64,
    low_included: bool,
) -> Result<(), EnvError> {
    let above = if low_included { lo >= low } else { lo > low };
    if lo.is_finite() && hi.is_finite() && lo <= hi && above && hi <= high {
        return Ok(());
    }
    let open = if low_included { "[" } else { "(" };
    Err(EnvError::config(
        &format!("randomize.{key}"),
        format!("[{}, {}]", readable(lo), readable(hi)),
        &format!("must be a range [low, high] with low <= high inside {open}{low}, {high}]"),
    ))
}

/// Hue (degrees), saturation and value of an sRGB colour.
fn hsv([r, g, b]: [u8; 3]) -> (f64, f64, f64) {
    let [r, g, b] = [r, g, b].map(|c| c as f64 / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let delta = max - min;
    let hue = if delta == 0.0 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / delta).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / delta + 2.0)
    } else {
        60.0 * ((r - g) / delta + 4.0)
    };
    let saturation = if max == 0.0 { 0.0 } else { delta / max };
    (hue, saturation, max)
}

/// The sRGB colour of hue `h` (degrees, any value), saturation `s` and value `v`.
fn rgb(h: f64, s: f64, v: f64) -> [u8; 3] {
    let h = h.rem_euclid(360.0) / 60.0;
    let c = v * s;
    let x = c * (1.0 - (h.rem_euclid(2.0) - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [r, g, b].map(|k| ((k + m) * 255.0).round().clamp(0.0, 255.0) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_survive_the_trip_through_hsv_and_shift_by_hue() {
        for colour in [
            [200, 30, 30],
            [30, 200, 30],
            [12, 34, 250],
            [150, 150, 150],
            [0; 3],
        ] {
            let (h, s, v) = hsv(colour);
            assert_eq!(rgb(h, s, v), colour);
        }
        let red_to_green = Randomization {
            hue_shift_deg: Some(120.0),
            ..Default::default()
        };
        assert_eq!(red_to_green.colour([200, 0, 0]), [0, 200, 0]);
        let grey = Randomization {
            saturation_scale: Some(0.0),
            ..Default::default()
        };
        assert_eq!(grey.colour([200, 100, 0]), [200, 200, 200]);
    }

    #[test]
    fn draws_are_fixed_by_the_seed_inside_their_ranges_and_independent_of_other_keys() {
        let config = RandomizeConfig {
            hue_shift_deg: Some([-30.0, 30.0]),
            scale: Some([0.8, 1.2]),
            table_colour: Some([[100.0, 100.0, 100.0], [200.0, 150.0, 100.0]]),
            ..Default::default()
        };
        assert!(RandomizeConfig::default().draw(5).is_none());
        let a = config.draw(5).unwrap();
        assert_eq!(config.draw(5).unwrap(), a);
        assert_ne!(config.draw(6).unwrap(), a);
        for seed in 0..50 {
            let d = config.draw(seed).unwrap();
            assert!((-30.0..=30.0).contains(&d.hue_shift_deg.unwrap()));
            assert!((0.8..=1.2).contains(&d.scale.unwrap()));
            let [r, g, b] = d.table_colour.unwrap();
            assert!((100..=200).contains(&r) && (100..=150).contains(&g) && b == 100);
            assert!(d.mass_scale.is_none());
        }
        let more = RandomizeConfig {
            mass_scale: Some([0.5, 2.0]),
            ..config.clone()
        };
        let b = more.draw(5).unwrap();
        assert_eq!((b.hue_shift_deg, b.scale), (a.hue_shift_deg, a.scale));
    }

    #[test]
    fn bad_ranges_are_refused_naming_the_key() {
        let bad = [
            RandomizeConfig {
                scale: Some([1.2, 0.8]),
                ..Default::default()
            },
            RandomizeConfig {
                depth_noise: Some([0.0, f64::NAN]),
                ..Default::default()
            },
            RandomizeConfig {
                mass_scale: Some([0.0, 1.0]),
                ..Default::default()
            },
        ];
        for (config, key) in bad.iter().zip(["scale", "depth_noise", "mass_scale"]) {
            let err = config.check().unwrap_err().to_string();
            assert!(err.contains(&format!("randomize.{key}")), "{err}");
        }
        assert!(
            RandomizeConfig {
                table_colour: Some([[0.0; 3], [256.0, 0.0, 0.0]]),
                ..Default::default()
            }
            .check()
            .is_err()
        );
    }
}
