//! Step 3, the paper's Fig. 7: predicted p, posterior variance, p > 0.5 over the saturation channel, and the ground truth the paper lacked.

use afford_agent::{CandidateParams, GraspWorld, TrialRecord, World};
use afford_learner::Model;
use anyhow::Result;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::HashMap;
use std::path::Path;

use super::config::ReproduceConfig;
use super::transfer::{marks_in_scene, object_points};
use super::{Purpose, bar, derived_seed, world_of};
use crate::figures::heatmap::render_png;
use crate::figures::pixel_maps::PixelMaps;
use crate::io::write_atomic;

/// The legend of an overlay panel with grasp trials.
pub fn trial_legend() -> Vec<String> {
    ["orange: p > 0.5", "+ success", "x failure"]
        .map(String::from)
        .to_vec()
}

/// The numbers of one Fig. 7 scene.
#[derive(Debug, Clone, Serialize)]
pub struct MapImage {
    /// The object.
    pub object: String,
    /// Its scene seed.
    pub scene_seed: u64,
    /// The training trial made in this scene, if the scene is a training scene.
    pub trial: Option<usize>,
    /// Whether that trial succeeded.
    pub trial_success: Option<bool>,
    /// Training trials of the object whose grasped point is visible in this scene (marked).
    pub marked_trials: usize,
    /// Pixels of the ground-truth grid (object pixels on the stride).
    pub truth_pixels: usize,
    /// Mean predicted p over those pixels.
    pub predicted_mean: f64,
    /// Mean ground-truth p over those pixels.
    pub truth_mean: f64,
    /// Mean absolute difference of predicted and true p over those pixels.
    pub mean_abs_error: f64,
    /// Pearson correlation of predicted and true p over those pixels (NaN when either is
    /// constant).
    pub correlation: f64,
}

/// The Fig. 7 results: one entry per scene, and the picture of each object.
#[derive(Debug, Clone, Serialize)]
pub struct MapsReport {
    /// Every scene drawn.
    pub images: Vec<MapImage>,
    /// `maps/...png` of each object, in order.
    pub files: Vec<(String, String)>,
}

/// One scene to draw: its world (reset to it), object and training trial.
struct Scene {
    world: GraspWorld,
    object: String,
    scene_seed: u64,
    trial: Option<TrialRecord>,
    /// Index of the object in `maps.objects`.
    group: usize,
}

/// Draws Fig. 7 into `dir/maps/fig7_<object>.png` (one row per scene: p, variance, overlay,
/// truth) for `maps.objects`. The scenes are those of the object's first training trials;
/// when it has fewer than `maps.images`, fresh scenes of it fill the rest.
pub fn fig7(
    config: &ReproduceConfig,
    world: &GraspWorld,
    model: &Model,
    records: &[TrialRecord],
    dir: &Path,
    progress: bool,
) -> Result<MapsReport> {
    let mut scenes = Vec::new();
    let mut carried = Vec::new();
    for (g, object) in config.maps.objects.iter().enumerate() {
        let all: Vec<&TrialRecord> = records.iter().filter(|r| &r.object == object).collect();
        carried.push(object_points(world, &all)?);
        let trials = &all[..all.len().min(config.maps.images)];
        for record in trials {
            let mut w = world.clone();
            w.reset(record.scene_seed)?;
            scenes.push(Scene {
                world: w,
                object: object.clone(),
                scene_seed: record.scene_seed,
                trial: Some((*record).clone()),
                group: g,
            });
        }
        if trials.len() < config.maps.images {
            let mut w = world_of(config, object)?;
            for k in trials.len()..config.maps.images {
                let seed = derived_seed(config.seed, Purpose::MapScene, g, k);
                w.reset(seed)?;
                scenes.push(Scene {
                    world: w.clone(),
                    object: object.clone(),
                    scene_seed: seed,
                    trial: None,
                    group: g,
                });
            }
        }
    }
    let grid = CandidateParams {
        stride: config.maps.truth_stride,
        ..config.candidates
    };
    let pixels: Vec<Vec<[u32; 2]>> = scenes
        .iter()
        .map(|s| s.world.candidates(&grid))
        .collect::<Result<_, _>>()?;
    let jobs: Vec<(usize, usize)> = pixels
        .iter()
        .enumerate()
        .flat_map(|(i, p)| (0..p.len()).map(move |k| (i, k)))
        .collect();
    let progress_bar = bar(progress, jobs.len(), "truth pixels");
    progress_bar.set_prefix("3 maps");
    let truths: Vec<f64> = jobs
        .par_iter()
        .map(|&(i, k)| {
            let seed = derived_seed(config.seed, Purpose::MapTruth, i, k);
            let truth = scenes[i].world.env().success_probability(
                pixels[i][k],
                config.maps.truth_samples,
                seed,
            );
            progress_bar.inc(1);
            truth.map(|t| t.p)
        })
        .collect::<Result<_, _>>()?;
    progress_bar.finish();

    let mut images = Vec::new();
    let mut panels_by_object: Vec<(String, Vec<crate::figures::heatmap::Panel>)> = Vec::new();
    let mut offset = 0;
    for (i, scene) in scenes.iter().enumerate() {
        let truth = &truths[offset..offset + pixels[i].len()];
        offset += pixels[i].len();
        let (w, h) = scene.world.size();
        let maps = PixelMaps::predict(model, scene.world.perception(), scene.world.view())?;
        let truth_at: HashMap<[u32; 2], f64> = pixels[i]
            .iter()
            .copied()
            .zip(truth.iter().copied())
            .collect();
        let predicted: Vec<f64> = pixels[i]
            .iter()
            .map(|&[u, v]| maps.mean[(v * w + u) as usize])
            .collect();
        let marks = marks_in_scene(&scene.world, &carried[scene.group]);
        images.push(MapImage {
            object: scene.object.clone(),
            scene_seed: scene.scene_seed,
            trial: scene.trial.as_ref().map(|r| r.trial),
            trial_success: scene.trial.as_ref().map(|r| r.success),
            marked_trials: marks.len(),
            truth_pixels: truth.len(),
            predicted_mean: super::mean(predicted.iter().copied()),
            truth_mean: super::mean(truth.iter().copied()),
            mean_abs_error: super::mean(predicted.iter().zip(truth).map(|(p, t)| (p - t).abs())),
            correlation: pearson(&predicted, truth),
        });
        let label = match &scene.trial {
            Some(r) => format!("{}, trial {}: ", scene.object, r.trial),
            None => format!("{}, scene {}: ", scene.object, scene.scene_seed),
        };
        let stride = config.maps.truth_stride;
        let origin = (stride - 1) / 2;
        let cell = |c: u32| origin + c / stride * stride;
        let truth_raster: Vec<f64> = (0..w * h)
            .map(|q| {
                let (u, v) = (q % w, q / w);
                truth_at
                    .get(&[cell(u), cell(v)])
                    .copied()
                    .unwrap_or(f64::NAN)
            })
            .collect();
        let row = vec![
            maps.probability_panel(&format!("{label}predicted p"), Vec::new()),
            maps.variance_panel(&format!("{label}variance"), Vec::new()),
            maps.overlay_panel(&format!("{label}p > 0.5"), trial_legend(), marks),
            maps.scalar_panel(
                &format!(
                    "{label}truth ({} grasps/px, stride {stride})",
                    config.maps.truth_samples
                ),
                truth_raster,
                (0.0, 1.0),
                "p",
                Vec::new(),
            ),
        ];
        match panels_by_object
            .iter_mut()
            .find(|(o, _)| o == &scene.object)
        {
            Some((_, panels)) => panels.extend(row),
            None => panels_by_object.push((scene.object.clone(), row)),
        }
    }
    let mut files = Vec::new();
    for (object, panels) in panels_by_object {
        let name = format!("maps/fig7_{object}.png");
        write_atomic(&dir.join(&name), &render_png(&panels, 4)?)?;
        files.push((object, name));
    }
    Ok(MapsReport { images, files })
}

/// The Pearson correlation of two equal-length samples (NaN when either is constant or there
/// are fewer than two values).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 2 {
        return f64::NAN;
    }
    let (ma, mb) = (
        a[..n].iter().sum::<f64>() / n as f64,
        b[..n].iter().sum::<f64>() / n as f64,
    );
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a[..n].iter().zip(&b[..n]) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pearson_of_known_samples() {
        assert!((pearson(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]) - 1.0).abs() < 1e-15);
        assert!((pearson(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]) + 1.0).abs() < 1e-15);
        assert!(pearson(&[1.0, 1.0], &[1.0, 2.0]).is_nan());
        assert!(pearson(&[1.0], &[1.0]).is_nan());
    }
}
