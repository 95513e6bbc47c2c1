//! What the agent sees: the one path from a camera image to descriptors.
//!
//! The explorer ([`crate::GraspWorld`]), the comparison battery, the probability maps of
//! `afford map` and the reproduction's figures, and `afford features` all turn images into
//! descriptors through [`Perception`], so "what the explorer sees" and "what the battery and
//! the maps score" are the same code: a change of descriptors (another channel, another bank)
//! is made here once.
//!
//! A [`Perception`] runs the learner's 151-filter bank on each of its [`Channel`]s: the HSV
//! saturation (the paper's, the default) and the depth image turned into height above the
//! table (metres, misses at table height), which the camera model of the observation makes
//! possible. A descriptor is 151 values per channel, concatenated in the channels' order; its
//! names are the bank's (`log_s3`) for saturation alone and `<channel>/<filter>`
//! (`depth/log_s3`) otherwise, so a saturation-only model keeps today's names and files.
//!
//! A [`View`] is one image as the descriptors need it: each channel's image and, where the env
//! provides it, the object mask (privileged information the candidate rule may use). The
//! saturation is always kept, because the candidate rule reads it whatever the channels.
//! Descriptors come either at a few pixels on a subset of features ([`Perception::describe`],
//! exact f64) or as whole response maps ([`Perception::response_maps`], f32, every pixel).
//!
//! Descriptors in the hand's frame ([`Perception::describe_at`]): a grasp with the
//! hand turned by a yaw is described by the bank on every channel's image turned about the
//! pixel (the learner's [`FilterBank::turned_descriptors`]: bilinear, the border reflected) so
//! that the hand's closing direction appears there as the unturned hand's does. The angle is
//! measured, not assumed: the closing direction `(cos yaw, 0, −sin yaw)` and the unturned one
//! `(1, 0, 0)` are projected through the view's camera at the 3-D point under the pixel (its
//! depth, or the table plane where the ray misses), and the image is turned by the difference
//! of their image angles ([`hand_turn`]). The camera looks down from the front, so world −z
//! (yaw 90°) appears foreshortened towards the top of the image (−v), and the perspective
//! makes the angle vary from pixel to pixel. Yaw 0 turns by exactly 0, which takes the
//! unturned path: today's descriptors bit for bit.

use afford_env::{Action, Camera, Observation};
use afford_learner::features::{
    FeatureError, FilterBank, NUM_FEATURES, TurnedPixel, feature_names, saturation,
};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::{AgentError, Result};

/// An image the filter bank runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Channel {
    /// The HSV saturation, in [0, 1] (the paper's channel).
    Saturation,
    /// Height above the table from the depth image, metres; 0 where the ray meets nothing.
    Depth,
}

impl Channel {
    /// Every channel, in the order of their names' list.
    pub const ALL: [Channel; 2] = [Channel::Saturation, Channel::Depth];

    /// The channel's name in configs, the command line and descriptor names.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Saturation => "saturation",
            Channel::Depth => "depth",
        }
    }

    /// The channel of `name`, or an error listing the known ones.
    pub fn from_name(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| AgentError::UnknownChannel {
                name: name.to_string(),
                known: Self::ALL.map(Channel::name).join(", "),
            })
    }
}

impl std::fmt::Display for Channel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Serialize for Channel {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Channel {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        // The key is named here because a TOML error gives only the value's position.
        Channel::from_name(&name).map_err(|e| serde::de::Error::custom(format!("channels: {e}")))
    }
}

/// Which channels the descriptors are made of (the `[features]` table of a config).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeatureParams {
    /// The channels, in descriptor order: at least one, none twice (default `["saturation"]`).
    pub channels: Vec<Channel>,
}

impl Default for FeatureParams {
    fn default() -> Self {
        Self {
            channels: vec![Channel::Saturation],
        }
    }
}

impl FeatureParams {
    /// Whether these are the default (saturation alone), which configs do not write out, so
    /// the files of a default run stay as they were before channels existed.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The channels of a comma-separated list of names (`saturation,depth`), checked.
    pub fn from_list(list: &str) -> Result<Self> {
        let channels = list
            .split(',')
            .map(|name| Channel::from_name(name.trim()))
            .collect::<Result<Vec<_>>>()?;
        let params = Self { channels };
        params.check()?;
        Ok(params)
    }

    /// Number of features in a full descriptor: 151 per channel.
    pub fn num_features(&self) -> usize {
        NUM_FEATURES * self.channels.len()
    }

    /// The names of the features in descriptor order: the bank's for saturation alone,
    /// `<channel>/<filter>` otherwise.
    pub fn feature_names(&self) -> Vec<String> {
        let filters = feature_names();
        if self.channels == [Channel::Saturation] {
            return filters;
        }
        self.channels
            .iter()
            .flat_map(|c| filters.iter().map(move |f| format!("{c}/{f}")))
            .collect()
    }

    /// The channel names a model file records: none for the default (saturation alone), so
    /// a default model's file stays as it was before channels existed.
    pub fn recorded(&self) -> Vec<String> {
        if self.is_default() {
            return Vec::new();
        }
        self.channels.iter().map(|c| c.name().to_string()).collect()
    }

    /// The channels a model file recorded (see [`FeatureParams::recorded`]; none: saturation
    /// alone), checked.
    pub fn from_recorded(names: &[String]) -> Result<Self> {
        if names.is_empty() {
            return Ok(Self::default());
        }
        let channels = names
            .iter()
            .map(|name| Channel::from_name(name))
            .collect::<Result<Vec<_>>>()?;
        let params = Self { channels };
        params.check()?;
        Ok(params)
    }

    /// What is wrong with the list, if anything: no channel, or one channel twice.
    pub fn problem(&self) -> Option<String> {
        if self.channels.is_empty() {
            return Some("the list is empty".to_string());
        }
        self.channels
            .iter()
            .enumerate()
            .find(|(i, c)| self.channels[..*i].contains(c))
            .map(|(_, c)| format!("{c} appears twice"))
    }

    /// Checks that there is at least one channel and none appears twice.
    pub fn check(&self) -> Result<()> {
        match self.problem() {
            Some(problem) => Err(AgentError::BadParameter {
                name: "features.channels",
                problem,
            }),
            None => Ok(()),
        }
    }
}

/// The height above the table (world y, table top at 0) of each pixel of a depth image taken
/// by `camera` (depth along the optical axis, `+inf` where the ray meets nothing), metres; a
/// miss, or a point a rounding error below the table, is at table height.
pub fn height_map(depth: &[f32], camera: &Camera) -> Result<Vec<f32>> {
    let (width, height) = (camera.width as usize, camera.height as usize);
    if depth.len() != width * height {
        return Err(FeatureError::WrongLength {
            what: "depth image",
            width,
            height,
            expected: width * height,
            actual: depth.len(),
        }
        .into());
    }
    Ok(depth
        .iter()
        .enumerate()
        .map(|(i, &d)| {
            let d = f64::from(d);
            if !d.is_finite() {
                return 0.0;
            }
            let (u, v) = ((i % width) as f64 + 0.5, (i / width) as f64 + 0.5);
            let (dir, cosine) = camera.ray_at(u, v);
            (camera.position[1] + dir[1] * d / cosine).max(0.0) as f32
        })
        .collect())
}

/// The 3-D point under the centre of `pixel`: at its depth, or where its ray meets the table
/// plane (y = 0) when the depth is a miss; `None` when neither exists.
fn point_under(camera: &Camera, depth: &[f32], pixel: [u32; 2]) -> Option<[f64; 3]> {
    let index = pixel[1] as usize * camera.width as usize + pixel[0] as usize;
    let (dir, cosine) = camera.ray_at(f64::from(pixel[0]) + 0.5, f64::from(pixel[1]) + 0.5);
    let d = f64::from(*depth.get(index)?);
    let distance = if d.is_finite() {
        d / cosine
    } else if dir[1] < 0.0 {
        -camera.position[1] / dir[1]
    } else {
        return None;
    };
    Some(std::array::from_fn(|k| {
        camera.position[k] + dir[k] * distance
    }))
}

/// The image angle (radians from +u towards +v) of the world's horizontal direction
/// `(cos yaw, 0, −sin yaw)` at `point`: the two points a millimetre either side, projected.
fn image_angle(camera: &Camera, point: [f64; 3], yaw: f64) -> Option<f64> {
    const STEP: f64 = 1e-3;
    let (sin, cos) = yaw.sin_cos();
    let direction = [cos, 0.0, -sin];
    let [a, b] =
        [-STEP, STEP].map(|s| camera.project(std::array::from_fn(|k| point[k] + s * direction[k])));
    let (a, b) = (a?, b?);
    Some((b[1] - a[1]).atan2(b[0] - a[0]))
}

/// The angle by which the image is turned about `pixel` to describe a grasp at `yaw` in the
/// hand's frame (see the module's doc): the image angle of the closing direction at `yaw`
/// minus that of the unturned hand's, exactly 0 at yaw 0; `None` where no 3-D point lies under
/// the pixel or the camera does not see it.
pub fn hand_turn(camera: &Camera, depth: &[f32], pixel: [u32; 2], yaw: f64) -> Option<f64> {
    if yaw == 0.0 {
        return Some(0.0);
    }
    let point = point_under(camera, depth, pixel)?;
    Some(image_angle(camera, point, yaw)? - image_angle(camera, point, 0.0)?)
}

/// The camera and depth image of a view, which turn a yaw into an image angle.
#[derive(Debug, Clone, PartialEq)]
struct Geometry {
    camera: Camera,
    depth: Vec<f32>,
}

/// One image, seen: its size, each channel's image, (from the env) the object mask, and the
/// camera and depth where they are known.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    width: u32,
    height: u32,
    saturation: Vec<f32>,
    heights: Option<Vec<f32>>,
    mask: Option<Vec<bool>>,
    geometry: Option<Geometry>,
}

impl View {
    /// Width and height, pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The saturation channel, row-major, in [0, 1].
    pub fn saturation(&self) -> &[f32] {
        &self.saturation
    }

    /// The image of `channel`, row-major, if this view has it.
    pub fn image(&self, channel: Channel) -> Option<&[f32]> {
        match channel {
            Channel::Saturation => Some(&self.saturation),
            Channel::Depth => self.heights.as_deref(),
        }
    }

    /// The object mask, row-major, where the image came from the env.
    pub fn mask(&self) -> Option<&[bool]> {
        self.mask.as_deref()
    }

    /// This view with `mask` (row-major, one value per pixel) as its object mask, as an
    /// image from outside the env may bring one.
    pub fn with_mask(mut self, mask: Vec<bool>) -> Result<Self> {
        let pixels = self.width as usize * self.height as usize;
        if mask.len() != pixels {
            return Err(AgentError::BadParameter {
                name: "mask",
                problem: format!(
                    "{} values for a {}×{} image",
                    mask.len(),
                    self.width,
                    self.height
                ),
            });
        }
        self.mask = Some(mask);
        Ok(self)
    }

    /// The saturation channel, given up (for pictures drawn over it).
    pub fn into_saturation(self) -> Vec<f32> {
        self.saturation
    }

    /// The turn of the image about each action's pixel that describes it in the hand's frame
    /// (see [`hand_turn`]); an error for a turned hand where the view has no camera and depth
    /// or no point lies under the pixel.
    pub fn turns(&self, actions: &[Action]) -> Result<Vec<TurnedPixel>> {
        actions
            .iter()
            .map(|action| {
                let angle = match &self.geometry {
                    _ if action.yaw == 0.0 => Some(0.0),
                    Some(g) => hand_turn(&g.camera, &g.depth, action.pixel, action.yaw),
                    None => None,
                };
                let angle = angle.ok_or_else(|| AgentError::BadParameter {
                    name: "yaw",
                    problem: format!(
                        "a hand turned by {} rad at pixel {:?} needs the camera and a point \
                         under the pixel",
                        action.yaw, action.pixel
                    ),
                })?;
                Ok(TurnedPixel {
                    pixel: action.pixel,
                    angle,
                })
            })
            .collect()
    }
}

/// A depth image (metres along the optical axis, `+inf` for a miss) and the camera that took
/// it, which turns depth into height.
#[derive(Debug, Clone, Copy)]
pub struct DepthImage<'a> {
    /// Row-major depth, one value per pixel.
    pub depth: &'a [f32],
    /// The camera.
    pub camera: &'a Camera,
}

/// The descriptors of images of one size: the filter bank and the channels it runs on.
#[derive(Debug, Clone)]
pub struct Perception {
    bank: FilterBank,
    features: FeatureParams,
}

impl Perception {
    /// The perception of `width × height` images through the channels of `features`.
    pub fn new(width: u32, height: u32, features: &FeatureParams) -> Result<Self> {
        features.check()?;
        Ok(Self {
            bank: FilterBank::new(width as usize, height as usize)?,
            features: features.clone(),
        })
    }

    /// The filter bank.
    pub fn bank(&self) -> &FilterBank {
        &self.bank
    }

    /// The channels, in descriptor order.
    pub fn channels(&self) -> &[Channel] {
        &self.features.channels
    }

    /// Number of features in a full descriptor: 151 per channel.
    pub fn num_features(&self) -> usize {
        self.features.num_features()
    }

    /// The names of the features in descriptor order (see [`FeatureParams::feature_names`]).
    pub fn feature_names(&self) -> Vec<String> {
        self.features.feature_names()
    }

    /// An observation of the env, with its depth, camera and object mask.
    pub fn look(&self, observation: &Observation) -> Result<View> {
        let depth = DepthImage {
            depth: &observation.depth,
            camera: &observation.camera,
        };
        let mut view = self.look_at(&observation.rgb, Some(depth))?;
        view.mask = Some(observation.mask.iter().map(|&id| id != 0).collect());
        Ok(view)
    }

    /// A row-major RGB image of this perception's size (`width × height × 3` bytes), with its
    /// depth image where there is one (needed for the depth channel), and no mask (an image
    /// from a file).
    pub fn look_at(&self, rgb: &[u8], depth: Option<DepthImage<'_>>) -> Result<View> {
        let (width, height) = (self.bank.width(), self.bank.height());
        let heights = if self.channels().contains(&Channel::Depth) {
            let depth = depth.ok_or(AgentError::NoDepth)?;
            let (w, h) = (depth.camera.width as usize, depth.camera.height as usize);
            if (w, h) != (width, height) {
                return Err(AgentError::BadParameter {
                    name: "camera",
                    problem: format!("the camera is {w}×{h}, the image {width}×{height}"),
                });
            }
            Some(height_map(depth.depth, depth.camera)?)
        } else {
            None
        };
        let geometry = depth
            .filter(|d| d.depth.len() == width * height)
            .map(|d| Geometry {
                camera: d.camera.clone(),
                depth: d.depth.to_vec(),
            });
        Ok(View {
            width: width as u32,
            height: height as u32,
            saturation: saturation(rgb, width, height)?,
            heights,
            mask: None,
            geometry,
        })
    }

    /// The image of `channel` in `view`, which must have been seen by this perception.
    fn image<'v>(&self, view: &'v View, channel: Channel) -> Result<&'v [f32]> {
        view.image(channel).ok_or(AgentError::NoDepth)
    }

    /// Raw descriptors of `view` at `pixels`, restricted to `features` (indices into the full
    /// descriptor), row-major: `pixels.len() × features.len()`.
    pub fn describe(
        &self,
        view: &View,
        pixels: &[[u32; 2]],
        features: &[usize],
    ) -> Result<Vec<f64>> {
        self.per_channel(view, pixels.len(), features, |image, local| {
            self.bank.descriptors(image, pixels, local)
        })
    }

    /// Raw descriptors of `view` for grasps `actions` in the hand's frame (see the module's
    /// doc), restricted to `features`, row-major: `actions.len() × features.len()`. Every
    /// channel turns alike; actions at yaw 0 get exactly [`Perception::describe`]'s values.
    pub fn describe_at(
        &self,
        view: &View,
        actions: &[Action],
        features: &[usize],
    ) -> Result<Vec<f64>> {
        if actions.iter().all(|a| a.yaw == 0.0) {
            let pixels: Vec<[u32; 2]> = actions.iter().map(|a| a.pixel).collect();
            return self.describe(view, &pixels, features);
        }
        let turns = view.turns(actions)?;
        self.per_channel(view, actions.len(), features, |image, local| {
            self.bank.turned_descriptors(image, &turns, local)
        })
    }

    /// The descriptors of `rows` places on `features`: `bank(image, local features)` on each
    /// channel's own features, the columns put back in order.
    fn per_channel(
        &self,
        view: &View,
        rows: usize,
        features: &[usize],
        bank: impl Fn(&[f32], &[usize]) -> std::result::Result<Vec<f64>, FeatureError>,
    ) -> Result<Vec<f64>> {
        if let Some(&index) = features.iter().find(|&&f| f >= self.num_features()) {
            return Err(FeatureError::UnknownFeature { index }.into());
        }
        if let [channel] = self.channels()[..] {
            return Ok(bank(self.image(view, channel)?, features)?);
        }
        let mut out = vec![0.0; rows * features.len()];
        for (c, &channel) in self.channels().iter().enumerate() {
            let (columns, local): (Vec<usize>, Vec<usize>) = features
                .iter()
                .enumerate()
                .filter(|(_, f)| *f / NUM_FEATURES == c)
                .map(|(column, f)| (column, f % NUM_FEATURES))
                .unzip();
            if local.is_empty() {
                continue;
            }
            let values = bank(self.image(view, channel)?, &local)?;
            for (p, row) in values.chunks_exact(local.len()).enumerate() {
                for (&column, &value) in columns.iter().zip(row) {
                    out[p * features.len() + column] = value;
                }
            }
        }
        Ok(out)
    }

    /// Every feature's response map of `view`, feature-major: `num_features × height × width`
    /// values (f32; the maps of the bank, for pictures and per-pixel predictions).
    pub fn response_maps(&self, view: &View) -> Result<Vec<f32>> {
        let mut maps = Vec::new();
        for &channel in self.channels() {
            maps.extend(self.bank.response_maps(self.image(view, channel)?)?);
        }
        Ok(maps)
    }
}
