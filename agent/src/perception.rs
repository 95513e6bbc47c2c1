//! What the agent sees: the one path from a camera image to descriptors.
//!
//! The explorer ([`crate::GraspWorld`]), the comparison battery, the probability maps of
//! `afford map` and the reproduction's figures, and `afford features` all turn images into
//! descriptors through [`Perception`], so "what the explorer sees" and "what the battery and
//! the maps score" are the same code: a change of descriptors (another channel, another bank)
//! is made here once.
//!
//! A [`View`] is one image as the descriptors need it: the saturation channel and, where the
//! env provides it, the object mask (privileged information the candidate rule may use). The
//! descriptors themselves come from the learner's 151-filter bank, either at a few pixels on a
//! subset of features ([`Perception::describe`], exact f64) or as whole response maps
//! ([`Perception::response_maps`], f32, for every pixel at once).

use afford_env::Observation;
use afford_learner::features::{FilterBank, NUM_FEATURES, saturation};

use crate::error::Result;

/// One image, seen: its size, saturation channel and (from the env) object mask.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    width: u32,
    height: u32,
    saturation: Vec<f32>,
    mask: Option<Vec<bool>>,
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

    /// The object mask, row-major, where the image came from the env.
    pub fn mask(&self) -> Option<&[bool]> {
        self.mask.as_deref()
    }

    /// The saturation channel, given up (for pictures drawn over it).
    pub fn into_saturation(self) -> Vec<f32> {
        self.saturation
    }
}

/// The descriptors of images of one size: the filter bank and the channel it runs on.
#[derive(Debug, Clone)]
pub struct Perception {
    bank: FilterBank,
}

impl Perception {
    /// The perception of `width × height` images.
    pub fn new(width: u32, height: u32) -> Result<Self> {
        Ok(Self {
            bank: FilterBank::new(width as usize, height as usize)?,
        })
    }

    /// The filter bank.
    pub fn bank(&self) -> &FilterBank {
        &self.bank
    }

    /// Number of features in a full descriptor.
    pub fn num_features(&self) -> usize {
        NUM_FEATURES
    }

    /// An observation of the env, with its object mask.
    pub fn look(&self, observation: &Observation) -> Result<View> {
        let mask = observation.mask.iter().map(|&id| id != 0).collect();
        let mut view = self.look_at(&observation.rgb)?;
        view.mask = Some(mask);
        Ok(view)
    }

    /// A row-major RGB image of this perception's size (`width × height × 3` bytes), with no
    /// mask (an image from a file).
    pub fn look_at(&self, rgb: &[u8]) -> Result<View> {
        let (width, height) = (self.bank.width(), self.bank.height());
        Ok(View {
            width: width as u32,
            height: height as u32,
            saturation: saturation(rgb, width, height)?,
            mask: None,
        })
    }

    /// Raw descriptors of `view` at `pixels`, restricted to `features` (indices into the full
    /// descriptor), row-major: `pixels.len() × features.len()`.
    pub fn describe(
        &self,
        view: &View,
        pixels: &[[u32; 2]],
        features: &[usize],
    ) -> Result<Vec<f64>> {
        Ok(self.bank.descriptors(&view.saturation, pixels, features)?)
    }

    /// Every feature's response map of `view`, feature-major: `num_features × height × width`
    /// values (f32; the maps of the bank, for pictures and per-pixel predictions).
    pub fn response_maps(&self, view: &View) -> Result<Vec<f32>> {
        Ok(self.bank.response_maps(&view.saturation)?)
    }
}
