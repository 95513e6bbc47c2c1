//! The world's configuration (`ENV.toml`): objects, control noise, hand, camera, light, trial timing.
//!
//! A configuration is checked once, at the boundary: [`EnvConfig::validate`] turns it into a
//! [`ValidEnvConfig`], the only form the world is built from and passes inward.

use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::catalogue::{Catalogue, TRAIN_OBJECTS};
use crate::error::{EnvError, readable};
use crate::randomize::RandomizeConfig;

/// Everything that shapes the world and the grasp trial. Every field has a documented default
/// ([`EnvConfig::default`]); unknown keys are refused when deserialising.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// A catalogue file laid over the built-in catalogue (objects added, or built-in ones
    /// replaced by name; see [`Catalogue::resolve`]); none by default. A relative path is
    /// relative to the file that names it once [`EnvConfig::resolve_paths`] has run, and to
    /// the working folder before. Not written out when absent, so a default configuration
    /// reads as before catalogues were files.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub catalogue: Option<PathBuf>,
    /// Catalogue names the scenes are drawn from, uniformly (default: the 6 training objects).
    pub objects: Vec<String>,
    /// Standard deviation of the control noise, metres, Gaussian on the table plane and
    /// independent along both horizontal axes (default 0.01; 0 allowed).
    pub noise: f64,
    /// The hand.
    pub hand: HandConfig,
    /// The camera.
    pub camera: CameraConfig,
    /// The light.
    pub light: LightConfig,
    /// Physics time step, seconds (default 1/120; in [0.0001, 1/120]).
    pub dt: f64,
    /// How far the hand lifts after closing, metres (default 0.15; in [0.001, 1]).
    pub lift_height: f64,
    /// Lifting speed, metres per second (default 0.3; in [0.01, 0.3]).
    pub lift_speed: f64,
    /// How long the hand holds still at the top, seconds (default 0.5; in [0.5, 10]).
    pub hold_time: f64,
    /// The rise of the object's centre of mass that counts as lifted, metres (default 0.10; in
    /// [0.001, 1] and at most `lift_height`).
    pub success_rise: f64,
    /// Half side of the square of the table where objects are placed, metres (default 0.04).
    pub workspace: f64,
    /// Domain randomisation (`[randomize]` of an ENV.toml, `[env.randomize]` of an explorer's
    /// config): ranges drawn from per scene; off by default, and then not written out.
    #[serde(skip_serializing_if = "RandomizeConfig::is_off")]
    pub randomize: RandomizeConfig,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            catalogue: None,
            objects: TRAIN_OBJECTS.iter().map(|s| s.to_string()).collect(),
            noise: 0.01,
            hand: HandConfig::default(),
            camera: CameraConfig::default(),
            light: LightConfig::default(),
            dt: 1.0 / 120.0,
            lift_height: 0.15,
            lift_speed: 0.3,
            hold_time: 0.5,
            success_rise: 0.10,
            workspace: 0.04,
            randomize: RandomizeConfig::default(),
        }
    }
}

/// The two-finger hand: a palm with two fingers on force-limited prismatic joints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HandConfig {
    /// Distance between the fingers' inner faces when open, metres (default 0.11; in
    /// [0.005, 0.5]).
    pub opening: f64,
    /// Finger length below the palm, metres (default 0.08; in [0.005, 0.5]).
    pub finger_length: f64,
    /// Finger width across the closing direction, metres (default 0.08, the width of four fingers side by side; in [0.001, 0.5]).
    pub finger_width: f64,
    /// Finger thickness along the closing direction, metres (default 0.012; in [0.001, 0.1]).
    pub finger_thickness: f64,
    /// Maximum force of each finger's motor, newtons (default 12, a small servo gripper; in
    /// [0.001, 1000]).
    pub closing_force: f64,
    /// Closing speed of each finger, metres per second (default 0.25; in [0.001, 5]).
    pub closing_speed: f64,
    /// Friction coefficient of the finger pads (default 1.0, rubber; in [0, 10]). The coefficient of a
    /// finger-object contact is the smaller of this and the object's.
    pub friction: f64,
    /// Mass of each finger, kilograms (default 0.05; in [0.001, 10]).
    pub finger_mass: f64,
    /// Height of the fingertips above the table at the lowest point of the descent, metres
    /// (default 0.005; in [0, 0.1]).
    pub tip_clearance: f64,
}

impl Default for HandConfig {
    fn default() -> Self {
        Self {
            opening: 0.11,
            finger_length: 0.08,
            finger_width: 0.08,
            finger_thickness: 0.012,
            closing_force: 12.0,
            closing_speed: 0.25,
            friction: 1.0,
            finger_mass: 0.05,
            tip_clearance: 0.005,
        }
    }
}

/// The pinhole camera, in front of the table looking down at it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// Image width, pixels (default 160).
    pub width: u32,
    /// Image height, pixels (default 120).
    pub height: u32,
    /// Vertical field of view, degrees (default 32).
    pub fov_y_deg: f64,
    /// Distance from the camera to the centre of the workspace, metres (default 0.6; in
    /// [0.05, 5]).
    pub distance: f64,
    /// Angle of the optical axis below the horizontal, degrees (default 45).
    pub pitch_deg: f64,
    /// Standard deviation of the per-episode jitter of the camera position, metres
    /// (default 0.005).
    pub jitter_position: f64,
    /// Standard deviation of the per-episode jitter of the camera's aim, degrees (default 0.5).
    pub jitter_angle_deg: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            width: 160,
            height: 120,
            fov_y_deg: 32.0,
            distance: 0.6,
            pitch_deg: 45.0,
            jitter_position: 0.005,
            jitter_angle_deg: 0.5,
        }
    }
}

/// The directional light and the ambient term of the Lambert shading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LightConfig {
    /// Direction the light comes from, degrees around the vertical from the camera's side
    /// (0 = from behind the camera, positive = from its right; default -35).
    pub azimuth_deg: f64,
    /// Elevation of the light above the table, degrees (default 60).
    pub elevation_deg: f64,
    /// Standard deviation of the per-episode jitter of both angles, degrees (default 5).
    pub jitter_deg: f64,
    /// Ambient share of the shading, in [0, 1] (default 0.35); the directional light gives the
    /// rest.
    pub ambient: f64,
}

impl Default for LightConfig {
    fn default() -> Self {
        Self {
            azimuth_deg: -35.0,
            elevation_deg: 60.0,
            jitter_deg: 5.0,
            ambient: 0.35,
        }
    }
}

/// `Err` naming `field` unless `value` is finite and `ok(value)` holds.
fn require(field: &str, value: f64, ok: bool, problem: &str) -> Result<(), EnvError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(EnvError::config(field, readable(value), problem))
    }
}

/// An [`EnvConfig`] whose every value has passed [`EnvConfig::check`], with the catalogue it
/// names resolved; only [`EnvConfig::validate`] makes one. Reads as the configuration it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidEnvConfig {
    config: EnvConfig,
    catalogue: Arc<Catalogue>,
}

impl Deref for ValidEnvConfig {
    type Target = EnvConfig;

    fn deref(&self) -> &EnvConfig {
        &self.config
    }
}

impl ValidEnvConfig {
    /// The configuration, to change and validate again.
    pub fn into_inner(self) -> EnvConfig {
        self.config
    }

    /// The catalogue in use: the built-in one, or with the configuration's file laid over it.
    pub fn catalogue(&self) -> &Arc<Catalogue> {
        &self.catalogue
    }
}

impl EnvConfig {
    /// This configuration, checked ([`EnvConfig::check`]), with its catalogue resolved.
    pub fn validate(self) -> Result<ValidEnvConfig, EnvError> {
        let catalogue = self.checked_catalogue()?;
        Ok(ValidEnvConfig {
            config: self,
            catalogue,
        })
    }

    /// Makes a relative `catalogue` path relative to `base_dir`, the folder of the file this
    /// configuration was read from, and absolute, so the configuration can be written
    /// anywhere (a run folder's `config.toml`) and still name the same file.
    pub fn resolve_paths(&mut self, base_dir: &Path) {
        if let Some(path) = &mut self.catalogue {
            *path = resolve_path(base_dir, path);
        }
    }

    /// Checks every value: the catalogue file, known object names, the trial timing limits of
    /// the design (dt at most 1/120 s, lift speed at most 0.3 m/s, hold at least 0.5 s), and
    /// physical bounds on every size, force, speed and time (what the simulation can do, so no
    /// step count derived from them overflows and no trial runs for ever).
    pub fn check(&self) -> Result<(), EnvError> {
        self.checked_catalogue().map(drop)
    }

    /// The catalogue in use, once every value has been checked against it.
    fn checked_catalogue(&self) -> Result<Arc<Catalogue>, EnvError> {
        let catalogue = Catalogue::resolve(self.catalogue.as_deref())?;
        self.check_values(&catalogue)?;
        Ok(catalogue)
    }

    fn check_values(&self, catalogue: &Catalogue) -> Result<(), EnvError> {
        if self.objects.is_empty() {
            return Err(EnvError::config(
                "objects",
                "[]",
                "needs at least one object",
            ));
        }
        for name in &self.objects {
            catalogue.find(name)?;
        }
        require(
            "noise",
            self.noise,
            (0.0..=0.1).contains(&self.noise),
            "must be in [0, 0.1] metres",
        )?;
        let h = &self.hand;
        // Physical bounds: what a real hand, camera and lift can be (no size below a
        // millimetre, no force below a millinewton, no speed below a millimetre a second), and
        // what the simulation can do (a trial of at most about a minute of simulated time, at
        // most 10^6 steps), so no count derived from them overflows.
        let bounded = [
            ("hand.opening", h.opening, 0.005, 0.5, "metres"),
            ("hand.finger_length", h.finger_length, 0.005, 0.5, "metres"),
            ("hand.finger_width", h.finger_width, 0.001, 0.5, "metres"),
            (
                "hand.finger_thickness",
                h.finger_thickness,
                0.001,
                0.1,
                "metres",
            ),
            (
                "hand.closing_force",
                h.closing_force,
                0.001,
                1000.0,
                "newtons",
            ),
            ("hand.closing_speed", h.closing_speed, 0.001, 5.0, "m/s"),
            ("hand.finger_mass", h.finger_mass, 0.001, 10.0, "kilograms"),
            ("lift_height", self.lift_height, 0.001, 1.0, "metres"),
            ("success_rise", self.success_rise, 0.001, 1.0, "metres"),
            ("camera.distance", self.camera.distance, 0.05, 5.0, "metres"),
        ];
        for (field, value, low, high, unit) in bounded {
            require(
                field,
                value,
                value >= low && value <= high,
                &format!("must be in [{low}, {high}] {unit}"),
            )?;
        }
        require(
            "hand.friction",
            h.friction,
            (0.0..=10.0).contains(&h.friction),
            "must be in [0, 10]",
        )?;
        require(
            "hand.tip_clearance",
            h.tip_clearance,
            (0.0..=0.1).contains(&h.tip_clearance),
            "must be in [0, 0.1] metres",
        )?;
        require(
            "dt",
            self.dt,
            self.dt >= 1e-4 && self.dt <= 1.0 / 120.0 + 1e-12,
            "must be in [0.0001, 1/120] seconds",
        )?;
        require(
            "lift_speed",
            self.lift_speed,
            self.lift_speed >= 0.01 && self.lift_speed <= 0.3,
            "must be in [0.01, 0.3] m/s",
        )?;
        require(
            "hold_time",
            self.hold_time,
            (0.5..=10.0).contains(&self.hold_time),
            "must be in [0.5, 10] seconds",
        )?;
        require(
            "success_rise",
            self.success_rise,
            self.success_rise <= self.lift_height,
            "must be <= lift_height",
        )?;
        require(
            "workspace",
            self.workspace,
            (0.0..=0.2).contains(&self.workspace),
            "must be in [0, 0.2] metres",
        )?;
        let c = &self.camera;
        if c.width == 0 || c.height == 0 || c.width > 8192 || c.height > 8192 {
            return Err(EnvError::config(
                "camera.width x camera.height",
                format!("{}x{}", c.width, c.height),
                "image size must be between 1x1 and 8192x8192",
            ));
        }
        require(
            "camera.fov_y_deg",
            c.fov_y_deg,
            c.fov_y_deg > 1.0 && c.fov_y_deg < 150.0,
            "must be in (1, 150) degrees",
        )?;
        require(
            "camera.pitch_deg",
            c.pitch_deg,
            c.pitch_deg > 5.0 && c.pitch_deg <= 85.0,
            "must be in (5, 85] degrees",
        )?;
        require(
            "camera.jitter_position",
            c.jitter_position,
            (0.0..=0.1).contains(&c.jitter_position),
            "must be in [0, 0.1] metres",
        )?;
        require(
            "camera.jitter_angle_deg",
            c.jitter_angle_deg,
            (0.0..=10.0).contains(&c.jitter_angle_deg),
            "must be in [0, 10] degrees",
        )?;
        let l = &self.light;
        require(
            "light.elevation_deg",
            l.elevation_deg,
            l.elevation_deg > 0.0 && l.elevation_deg <= 90.0,
            "must be in (0, 90] degrees",
        )?;
        require("light.azimuth_deg", l.azimuth_deg, true, "must be finite")?;
        require(
            "light.jitter_deg",
            l.jitter_deg,
            (0.0..=45.0).contains(&l.jitter_deg),
            "must be in [0, 45] degrees",
        )?;
        require(
            "light.ambient",
            l.ambient,
            (0.0..=1.0).contains(&l.ambient),
            "must be in [0, 1]",
        )?;
        self.randomize.check()
    }
}

/// `path` as a configuration file in `base_dir` names it: relative to that folder, made
/// absolute (the one rule for every path a config holds).
pub fn resolve_path(base_dir: &Path, path: &Path) -> PathBuf {
    let joined = base_dir.join(path);
    std::path::absolute(&joined).unwrap_or(joined)
}
