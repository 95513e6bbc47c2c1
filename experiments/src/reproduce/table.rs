//! Step 4, the paper's Table II and Fig. 8: grasps on the novel objects at the best point taking the control error into account.

use afford_agent::acquisition::{Acquisition, Greedy};
use afford_agent::{GraspWorld, Reason, World};
use afford_agent::{noisy_posteriors, posteriors_at};
use afford_learner::Model;
use anyhow::Result;
use rand::SeedableRng;
use rand::rngs::ChaCha12Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;

use super::config::ReproduceConfig;
use super::table2::{Table2Row, paper_row, to_csv, to_markdown};
use super::{Purpose, bar, derived_seed, mean, world_of};
use crate::figures::heatmap::{Mark, MarkKind, render_png};
use crate::figures::pixel_maps::PixelMaps;
use crate::io::write_atomic;

/// One scene of a test object: the choices, the prediction, the truth and the outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Episode {
    /// The object.
    pub object: String,
    /// Index of the scene among the object's scenes.
    pub episode: usize,
    /// The scene seed.
    pub scene_seed: u64,
    /// Candidates chosen among.
    pub candidates: usize,
    /// The chosen pixel: highest noise-aware predicted p (the paper's asterisk).
    pub pixel: [u32; 2],
    /// The hand's yaw there, radians (0 unless `candidates.yaws` > 1).
    pub yaw: f64,
    /// The candidate of highest plain predicted p (the paper's triangle).
    pub max_pixel: [u32; 2],
    /// The hand's yaw at the triangle, radians.
    pub max_yaw: f64,
    /// Noise-aware predicted p at the chosen pixel.
    pub predicted: f64,
    /// Plain posterior mean at the chosen pixel.
    pub plain_mean: f64,
    /// Plain posterior variance at the chosen pixel.
    pub plain_var: f64,
    /// Plain posterior mean at the triangle.
    pub max_mean: f64,
    /// Ground-truth p at the chosen pixel (only for the first `grasps` scenes).
    pub truth: Option<f64>,
    /// Whether the grasp succeeded.
    pub success: bool,
    /// Why it ended so.
    pub reason: Reason,
}

/// Table II and the episodes it came from.
#[derive(Debug, Clone, Serialize)]
pub struct Table2 {
    /// One row per test object, in config order.
    pub rows: Vec<Table2Row>,
    /// Every episode, object by object.
    pub episodes: Vec<Episode>,
    /// The Fig. 8 pictures: object and file.
    pub files: Vec<(String, String)>,
}

/// Runs Table II on `table2.objects` and writes `table2.csv`, `table2.md`, `table2_grasps.csv`
/// and `maps/fig8_<object>.png` into `dir`.
pub fn table2(
    config: &ReproduceConfig,
    model: &Model,
    dir: &Path,
    progress: bool,
) -> Result<Table2> {
    let t = &config.table2;
    let progress_bar = bar(progress, t.objects.len() * t.repeats, "grasps");
    progress_bar.set_prefix("4 table II");
    let mut rows = Vec::new();
    let mut episodes = Vec::new();
    let mut files = Vec::new();
    for (g, object) in t.objects.iter().enumerate() {
        let world = world_of(config, object)?;
        let runs: Vec<Episode> = (0..t.repeats)
            .into_par_iter()
            .map_init(
                || world.clone(),
                |w, e| {
                    let episode = run_episode(config, model, w, g, e);
                    progress_bar.inc(1);
                    episode
                },
            )
            .collect::<Result<_>>()?;
        let first = &runs[..t.grasps];
        let valid = |eps: &[Episode]| eps.iter().filter(|e| e.reason != Reason::Invalid).count();
        let rate =
            |eps: &[Episode]| eps.iter().filter(|e| e.success).count() as f64 / valid(eps) as f64;
        let paper = paper_row(object);
        rows.push(Table2Row {
            object: object.clone(),
            trials: valid(first),
            predicted: mean(first.iter().map(|e| e.predicted)),
            observed: rate(first),
            truth: mean(first.iter().filter_map(|e| e.truth)),
            observed_100: rate(&runs),
            paper_predicted: paper.map(|p| p.predicted),
            paper_observed: paper.map(|p| p.observed),
        });
        if t.figures.contains(object) {
            let name = format!("maps/fig8_{object}.png");
            write_atomic(&dir.join(&name), &fig8(config, model, &world, g, &runs[0])?)?;
            files.push((object.clone(), name));
        }
        episodes.extend(runs);
    }
    progress_bar.finish();
    write_atomic(&dir.join("table2.csv"), &to_csv(&rows)?)?;
    let grasps_label = format!("{} scenes", t.repeats);
    write_atomic(
        &dir.join("table2.md"),
        to_markdown(&rows, &grasps_label).as_bytes(),
    )?;
    write_atomic(
        &dir.join("table2_grasps.csv"),
        grasps_csv(&episodes, config.candidates.yaws > 1).as_bytes(),
    )?;
    Ok(Table2 {
        rows,
        episodes,
        files,
    })
}

/// The candidate of highest mean (ties broken by `rng`).
fn best(posteriors: &[afford_learner::Posterior], rng: &mut ChaCha12Rng) -> Result<usize> {
    Ok(Greedy.choose(posteriors, 0, rng)?)
}

/// Scene `e` of test object `g`: choose, (for the first `grasps`) measure the truth, grasp.
fn run_episode(
    config: &ReproduceConfig,
    model: &Model,
    world: &mut GraspWorld,
    g: usize,
    e: usize,
) -> Result<Episode> {
    let scene_seed = derived_seed(config.seed, Purpose::TestScene, g, e);
    let object = world.reset(scene_seed)?;
    let actions = world.candidate_actions(&config.candidates)?;
    let plain = posteriors_at(world, model, &actions)?;
    let noisy = noisy_posteriors(world, model, &actions, &plain, config.candidates.stride)?;
    let mut rng = ChaCha12Rng::seed_from_u64(derived_seed(config.seed, Purpose::TestChoice, g, e));
    let chosen = best(&noisy, &mut rng)?;
    let top = best(&plain, &mut rng)?;
    let action = actions[chosen];
    let truth = if e < config.table2.grasps {
        let seed = derived_seed(config.seed, Purpose::TestTruth, g, e);
        Some(
            world
                .env()
                .success_probability_at(&action, config.table2.truth_samples, seed)?
                .p,
        )
    } else {
        None
    };
    let outcome = world.grasp(action)?;
    Ok(Episode {
        object,
        episode: e,
        scene_seed,
        candidates: actions.len(),
        pixel: action.pixel,
        yaw: action.yaw,
        max_pixel: actions[top].pixel,
        max_yaw: actions[top].yaw,
        predicted: noisy[chosen].mean(),
        plain_mean: plain[chosen].mean(),
        plain_var: plain[chosen].variance(),
        max_mean: plain[top].mean(),
        truth,
        success: outcome.success,
        reason: outcome.reason,
    })
}

/// The Fig. 8 picture of one scene: predicted p, variance and p > 0.5 overlay, each with the
/// triangle (max predicted p) and the asterisk (best point under the control error).
fn fig8(
    config: &ReproduceConfig,
    model: &Model,
    world: &GraspWorld,
    g: usize,
    episode: &Episode,
) -> Result<Vec<u8>> {
    let mut w = world.clone();
    w.reset(derived_seed(
        config.seed,
        Purpose::TestScene,
        g,
        episode.episode,
    ))?;
    let maps = PixelMaps::predict(model, w.perception(), w.view())?;
    let marks = vec![
        Mark::at_pixel(episode.max_pixel, MarkKind::MaxPredicted),
        Mark::at_pixel(episode.pixel, MarkKind::NoiseAware),
    ];
    let outcome = if episode.success {
        "success"
    } else {
        "failure"
    };
    let title = format!(
        "{}: noise-aware p = {:.2}, {outcome}",
        episode.object, episode.predicted
    );
    let legend = [
        "orange: p > 0.5",
        "triangle: max p",
        "asterisk: best",
        "under noise",
    ]
    .map(String::from)
    .to_vec();
    let panels = [
        maps.probability_panel(&title, marks.clone()),
        maps.variance_panel(&format!("{}: variance", episode.object), marks.clone()),
        maps.overlay_panel(&format!("{}: p > 0.5", episode.object), legend, marks),
    ];
    render_png(&panels, 3)
}

/// Every episode as CSV rows (shortest round-trip floats; empty truth beyond the first
/// `grasps`), with the hand's yaws (radians) after each pixel when `turned` (the candidates had
/// more than one), so that the paper's fixed hand keeps its file.
fn grasps_csv(episodes: &[Episode], turned: bool) -> String {
    let yaw = |name: &'static str| turned.then_some(name);
    let header: Vec<&str> = ["object", "episode", "scene_seed", "candidates", "u", "v"]
        .into_iter()
        .chain(yaw("yaw"))
        .chain(["max_u", "max_v"])
        .chain(yaw("max_yaw"))
        .chain([
            "predicted",
            "plain_mean",
            "plain_var",
            "max_mean",
            "truth",
            "success",
            "reason",
        ])
        .collect();
    let mut out = header.join(",") + "\n";
    for e in episodes {
        let reason = serde_json::to_value(e.reason)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default();
        let turn = |yaw: f64| turned.then(|| yaw.to_string());
        let fields: Vec<String> = [
            e.object.clone(),
            e.episode.to_string(),
            e.scene_seed.to_string(),
            e.candidates.to_string(),
            e.pixel[0].to_string(),
            e.pixel[1].to_string(),
        ]
        .into_iter()
        .chain(turn(e.yaw))
        .chain([e.max_pixel[0].to_string(), e.max_pixel[1].to_string()])
        .chain(turn(e.max_yaw))
        .chain([
            e.predicted.to_string(),
            e.plain_mean.to_string(),
            e.plain_var.to_string(),
            e.max_mean.to_string(),
            e.truth.map_or(String::new(), |t| t.to_string()),
            e.success.to_string(),
            reason,
        ])
        .collect();
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}
