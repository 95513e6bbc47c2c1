//! Candidate grasp pixels: the points of a stride grid where the image looks like object.
//!
//! "Looks like object" means saturation above a threshold: the table is grey (saturation near
//! 0) and the objects are coloured, so the agent needs no privileged information to know where
//! to look. The env's segmentation mask is used instead only when asked for
//! ([`CandidateParams::use_mask`]), for experiments that want to separate "where is the object"
//! from "where can it be grasped".
//!
//! A candidate grasp is a pixel and the hand's yaw: the candidate pixels ×
//! [`CandidateParams::yaws`] evenly spaced yaws `k·π/K` ([`CandidateParams::actions`], pixel
//! by pixel, each pixel's yaws in increasing order). `K = 1`, the default, is the paper's
//! fixed hand: yaw 0 alone, and the key is not written out, so configs and battery keys keep
//! their bytes.

use afford_env::Action;
use serde::{Deserialize, Serialize};

use crate::error::{AgentError, Result, check_range};

/// The most hand orientations a candidate pixel may be tried at.
pub const MAX_YAWS: u32 = 16;

fn one_yaw() -> u32 {
    1
}

fn is_one_yaw(yaws: &u32) -> bool {
    *yaws == 1
}

/// How candidates are picked from an image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CandidateParams {
    /// Minimum saturation, in [0, 1], of a candidate pixel (default 0.25).
    pub threshold: f32,
    /// Grid spacing `s` in pixels, ≥ 1 (default 2): pixels `(o + i·s, o + j·s)` with
    /// `o = ⌊(s − 1)/2⌋`, each near the centre of its s×s cell.
    pub stride: u32,
    /// Use the env's segmentation mask instead of the saturation test (default false).
    pub use_mask: bool,
    /// Hand orientations per candidate pixel, `1..=`[`MAX_YAWS`] (default 1: yaw 0 alone).
    #[serde(default = "one_yaw", skip_serializing_if = "is_one_yaw")]
    pub yaws: u32,
}

impl Default for CandidateParams {
    fn default() -> Self {
        Self {
            threshold: 0.25,
            stride: 2,
            use_mask: false,
            yaws: 1,
        }
    }
}

impl CandidateParams {
    /// Checks the threshold range, a positive stride and `1..=`[`MAX_YAWS`] yaws.
    pub fn check(&self) -> Result<()> {
        if !(1..=MAX_YAWS).contains(&self.yaws) {
            return Err(AgentError::BadParameter {
                name: "candidates.yaws",
                problem: format!("{} is not in 1..={MAX_YAWS}", self.yaws),
            });
        }
        check_range("candidates.threshold", f64::from(self.threshold), 0.0, 1.0)?;
        if self.stride == 0 {
            return Err(AgentError::BadParameter {
                name: "candidates.stride",
                problem: "must be at least 1".to_string(),
            });
        }
        Ok(())
    }

    /// The yaws every candidate pixel is tried at: `k·π/K` for `k = 0..K`, radians.
    pub fn yaw_angles(&self) -> Vec<f64> {
        let k = self.yaws.max(1);
        (0..k)
            .map(|i| f64::from(i) * std::f64::consts::PI / f64::from(k))
            .collect()
    }

    /// The candidate grasps at `pixels`: each pixel at every yaw of [`Self::yaw_angles`],
    /// pixel by pixel.
    pub fn actions(&self, pixels: &[[u32; 2]]) -> Vec<Action> {
        let yaws = self.yaw_angles();
        pixels
            .iter()
            .flat_map(|&p| yaws.iter().map(move |&yaw| Action::turned(p, yaw)))
            .collect()
    }

    /// The grid pixels, row by row, of a `width`×`height` image.
    pub fn grid(&self, width: u32, height: u32) -> impl Iterator<Item = [u32; 2]> {
        let s = self.stride.max(1);
        let start = (s - 1) / 2;
        (start..height)
            .step_by(s as usize)
            .flat_map(move |v| (start..width).step_by(s as usize).map(move |u| [u, v]))
    }

    /// The candidate pixels of an image given its saturation (row-major, `width`×`height`) and,
    /// optionally, its object mask: grid pixels whose saturation exceeds the threshold, or
    /// that lie on the mask when [`CandidateParams::use_mask`] is set (an error without one).
    ///
    /// When no grid pixel qualifies (an object out of view or washed out), every grid pixel is
    /// a candidate: each is a legal action, and a miss there is a real trial.
    pub fn select(
        &self,
        saturation: &[f32],
        mask: Option<&[bool]>,
        width: u32,
        height: u32,
    ) -> Result<Vec<[u32; 2]>> {
        let n = width as usize * height as usize;
        if saturation.len() != n {
            return Err(AgentError::BadParameter {
                name: "saturation",
                problem: format!("{} values for a {width}x{height} image", saturation.len()),
            });
        }
        let on_object: Box<dyn Fn(usize) -> bool + '_> = if self.use_mask {
            let mask = mask.ok_or_else(|| AgentError::BadParameter {
                name: "candidates.use_mask",
                problem: "the world provides no object mask".to_string(),
            })?;
            if mask.len() != n {
                return Err(AgentError::BadParameter {
                    name: "mask",
                    problem: format!("{} values for a {width}x{height} image", mask.len()),
                });
            }
            Box::new(move |i| mask[i])
        } else {
            Box::new(|i| saturation[i] > self.threshold)
        };
        let index = |[u, v]: [u32; 2]| v as usize * width as usize + u as usize;
        let chosen: Vec<[u32; 2]> = self
            .grid(width, height)
            .filter(|&p| on_object(index(p)))
            .collect();
        Ok(if chosen.is_empty() {
            self.grid(width, height).collect()
        } else {
            chosen
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(width: u32, height: u32) -> Vec<f32> {
        (0..height)
            .flat_map(|v| {
                (0..width).map(move |u| {
                    if (4..8).contains(&u) && v < 3 {
                        0.9
                    } else {
                        0.0
                    }
                })
            })
            .collect()
    }

    #[test]
    fn saturated_grid_pixels_only() {
        let sat = blob(10, 6);
        let params = CandidateParams {
            stride: 1,
            ..Default::default()
        };
        let c = params.select(&sat, None, 10, 6).unwrap();
        assert_eq!(c.len(), 12);
        assert!(c.iter().all(|&[u, v]| (4..8).contains(&u) && v < 3));
        let coarse = CandidateParams {
            stride: 2,
            ..Default::default()
        };
        // Stride 2 starts at 0: columns 4 and 6, rows 0 and 2.
        assert_eq!(
            coarse.select(&sat, None, 10, 6).unwrap(),
            vec![[4, 0], [6, 0], [4, 2], [6, 2]]
        );
    }

    #[test]
    fn mask_replaces_saturation_when_asked() {
        let sat = blob(10, 6);
        let mut mask = vec![false; 60];
        mask[5 * 10 + 9] = true;
        let params = CandidateParams {
            stride: 1,
            use_mask: true,
            ..Default::default()
        };
        assert_eq!(
            params.select(&sat, Some(&mask), 10, 6).unwrap(),
            vec![[9, 5]]
        );
        assert!(params.select(&sat, None, 10, 6).is_err());
    }

    #[test]
    fn empty_selection_falls_back_to_the_grid() {
        let sat = vec![0.0; 60];
        let params = CandidateParams {
            stride: 3,
            ..Default::default()
        };
        let c = params.select(&sat, None, 10, 6).unwrap();
        assert_eq!(c.len(), 3 * 2);
        assert_eq!(c[0], [1, 1]);
    }

    #[test]
    fn yaws_are_evenly_spaced_over_a_half_turn() {
        let one = CandidateParams::default();
        assert_eq!(one.actions(&[[3, 4]]), vec![Action::at([3, 4])]);
        let four = CandidateParams {
            yaws: 4,
            ..Default::default()
        };
        let actions = four.actions(&[[3, 4], [5, 6]]);
        assert_eq!(actions.len(), 8);
        assert_eq!(actions[0], Action::at([3, 4]));
        assert_eq!(actions[2].yaw, std::f64::consts::FRAC_PI_2);
        assert_eq!(actions[4].pixel, [5, 6]);
        assert!(actions.iter().all(|a| a.check_yaw().is_ok()));
    }

    #[test]
    fn bad_parameters_and_shapes_are_refused() {
        let bad = CandidateParams {
            stride: 0,
            ..Default::default()
        };
        assert!(bad.check().is_err());
        for yaws in [0, MAX_YAWS + 1] {
            let bad = CandidateParams {
                yaws,
                ..Default::default()
            };
            let e = bad.check().unwrap_err().to_string();
            assert!(e.contains("candidates.yaws"), "{e}");
        }
        assert!(
            CandidateParams::default()
                .select(&[0.0; 5], None, 10, 6)
                .is_err()
        );
    }
}
