//! A fitted model over every pixel of an image: posterior mean and variance maps from the agent's perception (the filter bank's response maps).

use afford_agent::{Perception, View};
use afford_learner::Model;
use anyhow::{Result, bail};

use crate::figures::heatmap::{Layer, Mark, Panel};

/// The posterior mean and variance of grasp success at every pixel of one image.
#[derive(Debug, Clone, PartialEq)]
pub struct PixelMaps {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// The saturation channel, row-major.
    pub saturation: Vec<f32>,
    /// Posterior mean per pixel, row-major.
    pub mean: Vec<f64>,
    /// Posterior variance per pixel, row-major.
    pub variance: Vec<f64>,
}

impl PixelMaps {
    /// The maps of `view` under `model`, which must take the perception's raw descriptors.
    ///
    /// Descriptors come from the perception's `f32` response maps (only the model's active
    /// features are read), so a map costs one pass of the bank over the image instead of one
    /// descriptor computation per pixel.
    pub fn predict(model: &Model, perception: &Perception, view: &View) -> Result<Self> {
        let features = perception.num_features();
        if model.d() != features {
            bail!(
                "the model takes {} features, the filter bank gives {features}",
                model.d()
            );
        }
        let (width, height) = view.size();
        let pixels = width as usize * height as usize;
        let active = model.active_features();
        let posteriors = if active.is_empty() {
            // Every weight is zero: the kernel is 1 everywhere and every pixel sees all data.
            vec![model.posteriors(&vec![0.0; features])[0]; pixels]
        } else {
            let maps = perception.response_maps(view)?;
            let queries: Vec<f64> = (0..pixels)
                .flat_map(|i| {
                    active
                        .iter()
                        .map(|&f| f64::from(maps[f * pixels + i]))
                        .collect::<Vec<_>>()
                })
                .collect();
            model.posteriors_active(&queries)
        };
        Ok(Self {
            width,
            height,
            saturation: view.saturation().to_vec(),
            mean: posteriors.iter().map(|p| p.mean()).collect(),
            variance: posteriors.iter().map(|p| p.variance()).collect(),
        })
    }

    /// The pixel of highest posterior mean (the first in row-major order on ties) among those
    /// for which `allowed` holds, if any.
    pub fn argmax(&self, allowed: impl Fn([u32; 2]) -> bool) -> Option<[u32; 2]> {
        let w = self.width;
        self.mean
            .iter()
            .enumerate()
            .map(|(i, &p)| ([i as u32 % w, i as u32 / w], p))
            .filter(|&(px, _)| allowed(px))
            .fold(None, |best: Option<([u32; 2], f64)>, (px, p)| match best {
                Some((_, q)) if q >= p => best,
                _ => Some((px, p)),
            })
            .map(|(px, _)| px)
    }
}

impl PixelMaps {
    /// A panel of the posterior mean over [0, 1] with `marks`.
    pub fn probability_panel(&self, title: &str, marks: Vec<Mark>) -> Panel {
        self.scalar_panel(title, self.mean.clone(), (0.0, 1.0), "p", marks)
    }

    /// A panel of the posterior variance over [0, its maximum] with `marks`.
    pub fn variance_panel(&self, title: &str, marks: Vec<Mark>) -> Panel {
        let max = self.variance.iter().copied().fold(0.0, f64::max);
        let top = if max > 0.0 { max } else { 1.0 };
        self.scalar_panel(title, self.variance.clone(), (0.0, top), "var", marks)
    }

    /// A panel of `values` of this image (missing ones as NaN, shown over the saturation)
    /// over `range` with `marks`.
    pub fn scalar_panel(
        &self,
        title: &str,
        values: Vec<f64>,
        range: (f64, f64),
        label: &str,
        marks: Vec<Mark>,
    ) -> Panel {
        Panel {
            title: title.to_string(),
            width: self.width,
            height: self.height,
            layer: Layer::Scalar {
                values,
                range,
                label: label.to_string(),
                underlay: Some(self.saturation.clone()),
            },
            marks,
        }
    }

    /// The saturation channel with the pixels of p > 0.5 tinted, a legend and `marks`.
    pub fn overlay_panel(&self, title: &str, legend: Vec<String>, marks: Vec<Mark>) -> Panel {
        Panel {
            title: title.to_string(),
            width: self.width,
            height: self.height,
            layer: Layer::Overlay {
                saturation: self.saturation.clone(),
                highlight: self.mean.iter().map(|&p| p > 0.5).collect(),
                legend,
            },
            marks,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use afford_agent::FeatureParams;
    use afford_learner::features::NUM_FEATURES;
    use afford_learner::{Dataset, Prior, SmoothedBeta};

    /// A 96×80 image: grey table with a saturated red square in the middle.
    fn square_image() -> (Vec<u8>, u32, u32) {
        let (w, h) = (96u32, 80u32);
        let rgb = (0..h)
            .flat_map(|v| {
                (0..w).flat_map(move |u| {
                    if (30..60).contains(&u) && (25..55).contains(&v) {
                        [220, 30, 30]
                    } else {
                        [120, 120, 120]
                    }
                })
            })
            .collect();
        (rgb, w, h)
    }

    #[test]
    fn maps_follow_the_training_points_and_agree_with_exact_descriptors() {
        let (rgb, w, h) = square_image();
        let perception = Perception::new(w, h, &FeatureParams::default()).unwrap();
        let view = perception.look_at(&rgb, None).unwrap();
        let all: Vec<usize> = (0..NUM_FEATURES).collect();
        // Successes on the square, failures on the table.
        let on = [[40, 35], [45, 45], [50, 40]];
        let off = [[5, 5], [85, 70], [10, 70]];
        let pixels: Vec<[u32; 2]> = on.iter().chain(&off).copied().collect();
        let x = perception.describe(&view, &pixels, &all).unwrap();
        let successes = vec![1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        let failures: Vec<f64> = successes.iter().map(|s| 1.0 - s).collect();
        let data = Dataset::from_parts(NUM_FEATURES, x.clone(), successes, failures).unwrap();
        let mut weights = vec![0.0; NUM_FEATURES];
        weights[0] = 20.0;
        let model = SmoothedBeta::new(data, weights, Prior::default(), None).unwrap();
        let maps = PixelMaps::predict(&model.clone().into(), &perception, &view).unwrap();
        let at = |[u, v]: [u32; 2]| (v * w + u) as usize;
        assert!(maps.mean[at([45, 40])] > 0.6, "{}", maps.mean[at([45, 40])]);
        assert!(maps.mean[at([80, 10])] < 0.4, "{}", maps.mean[at([80, 10])]);
        for (k, &px) in pixels.iter().enumerate() {
            let exact = model.posterior(&x[k * NUM_FEATURES..(k + 1) * NUM_FEATURES]);
            assert!((exact.mean() - maps.mean[at(px)]).abs() < 1e-4);
            assert!((exact.variance() - maps.variance[at(px)]).abs() < 1e-5);
        }
        let best = maps.argmax(|_| true).unwrap();
        assert!((30..60).contains(&best[0]) && (25..55).contains(&best[1]));
        assert_eq!(maps.argmax(|_| false), None);
    }

    /// The maps of an RGB image under `model` through the saturation channel, as `afford map`
    /// makes them.
    fn maps_of(model: &Model, rgb: &[u8], width: u32, height: u32) -> Result<PixelMaps> {
        let perception = Perception::new(width, height, &FeatureParams::default())?;
        let view = perception.look_at(rgb, None)?;
        PixelMaps::predict(model, &perception, &view)
    }

    #[test]
    fn a_model_of_other_features_or_a_narrow_image_is_refused() {
        let data = Dataset::from_parts(2, vec![0.0, 1.0], vec![1.0], vec![0.0]).unwrap();
        let model = SmoothedBeta::new(data, vec![1.0, 1.0], Prior::default(), None)
            .unwrap()
            .into();
        let (rgb, w, h) = square_image();
        assert!(maps_of(&model, &rgb, w, h).is_err());
        let data = Dataset::from_parts(NUM_FEATURES, vec![0.0; NUM_FEATURES], vec![1.0], vec![0.0])
            .unwrap();
        let model = SmoothedBeta::new(data, vec![0.0; NUM_FEATURES], Prior::default(), None)
            .unwrap()
            .into();
        assert!(maps_of(&model, &vec![0; 40 * 40 * 3], 40, 40).is_err());
        let flat = maps_of(&model, &rgb, w, h).unwrap();
        assert!(flat.mean.iter().all(|&p| (p - 2.0 / 3.0).abs() < 1e-12));
    }
}
