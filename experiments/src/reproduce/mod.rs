//! The paper's experiment end to end: collect, fit, Fig. 7 maps, Table II and Fig. 8, report.
//!
//! [`run`] executes the protocol of `afford reproduce` into a run folder (see
//! [`config::ReproduceConfig`] for every step's knobs):
//! 1. [`collect`]: the explorer with the `random` strategy and no refits grasps once in each of
//!    `collect.trials` scenes of the training objects; every trial is appended to `trials.jsonl`
//!    as it happens.
//! 2. [`fit_weights`]: the leave-one-out bandwidth fit on standardised descriptors from seeded
//!    random starts; `model.json`, `features.csv` and `fit.json` (every start, and how much their
//!    active sets overlap).
//! 3. [`figures::fig7`]: predicted p, variance, p > 0.5 overlay and ground truth of training
//!    scenes.
//! 4. [`table::table2`]: noise-aware greedy grasps on the test objects, with ground truth and a
//!    longer run of the same protocol; `table2.csv`, `table2.md`, `table2_grasps.csv` and the
//!    Fig. 8 pictures.
//! 5. [`report::write_report`]: `report.md` quoting the numbers.
//!
//! Every random draw comes from a seed derived from the run seed, a purpose and an index
//! ([`derived_seed`]), and every parallel loop maps indices to results independently, so the
//! same seed gives the same files whatever the thread count.

pub mod config;
pub mod figures;
pub mod report;
pub mod table;
pub mod table2;
pub mod transfer;

use afford_agent::acquisition::StrategySpec;
use afford_agent::seeds::{self, Stream};
use afford_agent::{
    CandidateParams, Explorer, ExplorerConfig, GraspWorld, RefitSchedule, TrialRecord,
};
use afford_env::EnvConfig;
use afford_learner::{Dataset, Fit, FitParams, Model, Prior, SmoothedBeta, Stop};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::explore_run;
use crate::io::run_folder::RunFolder;
use crate::io::{AppendLog, write_atomic, write_json_atomic};
use crate::metrics::success_rate;
use config::{ReproduceConfig, ValidReproduceConfig};

/// The command name written into `meta.json`.
pub const COMMAND: &str = "reproduce";

/// Purposes of [`derived_seed`], one per independent use of randomness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Purpose {
    /// The random starts of the bandwidth fit.
    Fit = 1,
    /// Monte-Carlo samples of a Fig. 7 ground-truth pixel.
    MapTruth = 2,
    /// Extra Fig. 7 scenes when an object has too few training trials.
    MapScene = 3,
    /// The scenes of a test object in Table II.
    TestScene = 4,
    /// Tie-breaks of the choice in a Table II scene.
    TestChoice = 5,
    /// Monte-Carlo samples of the ground truth at a chosen point.
    TestTruth = 6,
}

/// The seed of item `index` of `purpose` (under `group`, e.g. an object's index) in a run
/// seeded with `seed`.
pub fn derived_seed(seed: u64, purpose: Purpose, group: usize, index: usize) -> u64 {
    let base = seeds::derive(seed, purpose as usize, Stream::Scene);
    seeds::derive(
        seeds::derive(base, group, Stream::Choice),
        index,
        Stream::Fit,
    )
}

/// The training world with `object` alone in it, seen through the configuration's channels
/// (the scenes of Fig. 7 and Table II).
pub fn world_of(config: &ReproduceConfig, object: &str) -> Result<GraspWorld> {
    let env = EnvConfig {
        objects: vec![object.to_string()],
        ..config.env.clone()
    };
    Ok(GraspWorld::new(env.validate()?, &config.features)?)
}

/// A progress bar of `len` steps on standard error (hidden when `show` is false).
pub fn bar(show: bool, len: usize, what: &str) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len as u64);
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{{prefix:>12}} {{bar:30}} {{pos}}/{{len}} {what}  {{msg}}  {{elapsed}} elapsed, {{eta}} left"
    )) {
        bar.set_style(style);
    }
    bar
}

/// The outcome of step 2.
#[derive(Debug, Clone, Serialize)]
pub struct FitReport {
    /// Training points (valid trials with a descriptor).
    pub points: usize,
    /// Leave-one-out loss of the best start.
    pub loss: f64,
    /// Its iterations.
    pub iterations: usize,
    /// Index of the best start.
    pub best: usize,
    /// The best start's active features: index, name, weight (z-score units).
    pub active: Vec<ActiveFeature>,
    /// Mean pairwise Jaccard overlap of the starts' active sets (1 with one start).
    pub active_set_jaccard: f64,
    /// Every start.
    pub starts: Vec<StartSummary>,
    /// Wall time of the fit, seconds.
    pub wall_s: f64,
}

/// One active feature of the fitted model.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActiveFeature {
    /// Its index in the bank.
    pub index: usize,
    /// Its name.
    pub name: String,
    /// Its kernel weight on the standardised descriptor.
    pub weight: f64,
}

/// One start of the fit.
#[derive(Debug, Clone, Serialize)]
pub struct StartSummary {
    /// Final loss.
    pub loss: f64,
    /// Iterations.
    pub iterations: usize,
    /// Why it stopped.
    pub stop: Stop,
    /// Its active features by name.
    pub active: Vec<String>,
}

/// What `afford reproduce` prints: where the results are and the headline numbers.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The run folder.
    pub dir: PathBuf,
    /// Training trials.
    pub trials: usize,
    /// Their success rate.
    pub train_success_rate: f64,
    /// Active features of the fitted model.
    pub active_features: usize,
    /// Its leave-one-out loss.
    pub loss: f64,
    /// Mean pairwise Jaccard overlap of the starts' active sets.
    pub active_set_jaccard: f64,
    /// Mean observed success rate over the test objects (the paper's 5 grasps each).
    pub table2_observed: f64,
    /// The same over the longer run.
    pub table2_observed_long: f64,
    /// Wall time of each step, seconds: collect, fit, maps, table2.
    pub step_s: StepTimes,
    /// Wall time, seconds.
    pub wall_s: f64,
}

/// Wall time of each step, seconds.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StepTimes {
    /// Step 1, the training trials.
    pub collect: f64,
    /// Step 2, the bandwidth fit.
    pub fit: f64,
    /// Step 3, the Fig. 7 maps with their ground truth.
    pub maps: f64,
    /// Step 4, Table II and Fig. 8.
    pub table2: f64,
}

/// Runs the whole protocol into `dir` (which must not hold a run, unless `resume`), with
/// progress bars on standard error when `progress`. A resumed run replays the trials its log
/// holds, makes the missing ones and computes every later step again, so it writes the files
/// of an uninterrupted run.
pub fn run(
    config: &ValidReproduceConfig,
    dir: &Path,
    resume: bool,
    progress: bool,
) -> Result<Summary> {
    let start = Instant::now();
    let folder = RunFolder::open(dir, COMMAND, &**config, resume)?;
    let world = GraspWorld::new(config.env().clone(), &config.features)?;

    let mut clock = Instant::now();
    let mut lap = || {
        let seconds = clock.elapsed().as_secs_f64();
        clock = Instant::now();
        seconds
    };
    let mut step_s = StepTimes::default();
    let log = folder.path("trials.jsonl");
    let logged = if folder.resumed() {
        let (records, warnings) = explore_run::read_log(&log)?;
        for warning in warnings {
            #[allow(clippy::print_stderr)]
            {
                eprintln!("afford: warning: {warning}");
            }
        }
        records
    } else {
        Vec::new()
    };
    let records = collect(config, world.clone(), logged, &log, progress)?;
    step_s.collect = lap();
    let (model, fit) = fit_weights(config, &records)?;
    write_json_atomic(&folder.path("model.json"), &model)?;
    let model = Model::from(model);
    let features = report::features_csv(&fit.active)?;
    write_atomic(&folder.path("features.csv"), &features)?;
    write_json_atomic(&folder.path("fit.json"), &fit)?;
    step_s.fit = lap();
    let maps = figures::fig7(config, &world, &model, &records, dir, progress)?;
    step_s.maps = lap();
    let table = table::table2(config, &model, dir, progress)?;
    step_s.table2 = lap();

    let summary = Summary {
        dir: dir.to_path_buf(),
        trials: records.len(),
        train_success_rate: success_rate(&records),
        active_features: fit.active.len(),
        loss: fit.loss,
        active_set_jaccard: fit.active_set_jaccard,
        table2_observed: mean(table.rows.iter().map(|r| r.observed)),
        table2_observed_long: mean(table.rows.iter().map(|r| r.observed_100)),
        step_s,
        wall_s: start.elapsed().as_secs_f64(),
    };
    let text = report::write_report(config, &records, &fit, &maps, &table, &summary);
    write_atomic(&folder.path("report.md"), text.as_bytes())?;
    folder.write_meta(COMMAND, true)?;
    Ok(summary)
}

/// The mean of finite values (NaN when there are none).
pub fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values
        .filter(|v| v.is_finite())
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n as f64
}

/// Step 1: `collect.trials` random grasps on the training objects, each appended to `log_path`
/// as it is made, after the `logged` trials of an interrupted run are replayed. The explorer
/// runs with the `random` strategy and a refit schedule that never fires, so no model steers
/// the collection (as in the paper, where the data came first).
pub fn collect(
    config: &ReproduceConfig,
    world: GraspWorld,
    logged: Vec<TrialRecord>,
    log_path: &Path,
    progress: bool,
) -> Result<Vec<TrialRecord>> {
    let mut explorer_config = ExplorerConfig::new(StrategySpec::Random);
    explorer_config.trials = config.collect.trials;
    explorer_config.seed = config.seed;
    explorer_config.candidates = CandidateParams {
        stride: config.collect.candidate_stride,
        ..config.candidates
    };
    explorer_config.features = config.features.clone();
    explorer_config.refit = RefitSchedule {
        first: usize::MAX,
        factor: 2,
        final_fit: false,
    };
    let mut explorer = Explorer::builder(explorer_config.validate()?)
        .world(world)
        .build()?;
    if logged.len() > config.collect.trials {
        anyhow::bail!(
            "{}: holds {} trials, more than the {} configured",
            log_path.display(),
            logged.len(),
            config.collect.trials
        );
    }
    for record in logged {
        explorer
            .replay(record)
            .with_context(|| format!("{}: cannot resume", log_path.display()))?;
    }
    let mut log = AppendLog::open(log_path)?;
    let bar = bar(progress, config.collect.trials, "trials");
    bar.set_prefix("1 collect");
    bar.set_position(explorer.trials().len() as u64);
    while !explorer.is_done() {
        let record = explorer.step()?;
        log.append_json(&record)?;
        bar.inc(1);
        bar.set_message(format!("success {:.2}", success_rate(explorer.trials())));
    }
    bar.finish();
    Ok(explorer.trials().to_vec())
}

/// The training set of the trial records: one point per valid trial with a descriptor of `d`
/// features.
pub fn dataset(records: &[TrialRecord], d: usize) -> Result<Dataset> {
    let mut data = Dataset::new(d);
    for record in records.iter().filter(|r| r.is_data()) {
        if let Some(x) = &record.descriptor {
            let s = f64::from(u8::from(record.success));
            data.push(x, s, 1.0 - s)
                .with_context(|| format!("trial {}", record.trial))?;
        }
    }
    Ok(data)
}

/// Step 2: the leave-one-out fit, and its report.
pub fn fit_weights(
    config: &ReproduceConfig,
    records: &[TrialRecord],
) -> Result<(SmoothedBeta, FitReport)> {
    let start = Instant::now();
    let data = dataset(records, config.features.num_features())?;
    if data.n() < 2 {
        anyhow::bail!(
            "only {} valid training trials: a leave-one-out fit needs at least 2",
            data.n()
        );
    }
    let params = FitParams::default()
        .prior(Prior::new(config.fit.prior_alpha, config.fit.prior_beta)?)
        .restarts(config.fit.restarts)
        .seed(derived_seed(config.seed, Purpose::Fit, 0, 0))
        .standardize(true)
        .max_iter(config.fit.max_iter);
    let fit = params.fit(&data)?;
    let names = config.features.feature_names();
    let report = fit_report(&fit, &names, data.n(), start.elapsed().as_secs_f64());
    Ok((fit.model.with_channels(config.features.recorded()), report))
}

/// The report of a fit: active features by name, starts, overlap of their active sets.
fn fit_report(fit: &Fit, names: &[String], points: usize, wall_s: f64) -> FitReport {
    let weights = fit.model.weights();
    let starts = fit
        .starts
        .iter()
        .map(|s| StartSummary {
            loss: s.loss,
            iterations: s.iterations,
            stop: s.stop,
            active: s.active.iter().map(|&j| names[j].clone()).collect(),
        })
        .collect();
    let sets: Vec<&[usize]> = fit.starts.iter().map(|s| s.active.as_slice()).collect();
    FitReport {
        points,
        loss: fit.loss,
        iterations: fit.iterations,
        best: fit.best,
        active: fit
            .active
            .iter()
            .map(|&j| ActiveFeature {
                index: j,
                name: names[j].clone(),
                weight: weights[j],
            })
            .collect(),
        active_set_jaccard: mean_pairwise_jaccard(&sets),
        starts,
        wall_s,
    }
}

/// The mean Jaccard index `|A ∩ B| / |A ∪ B|` over all pairs of sets (two empty sets count as
/// identical); 1 when there are fewer than two sets.
pub fn mean_pairwise_jaccard(sets: &[&[usize]]) -> f64 {
    let mut total = 0.0;
    let mut pairs = 0usize;
    for (i, a) in sets.iter().enumerate() {
        for b in &sets[i + 1..] {
            let inter = a.iter().filter(|x| b.contains(x)).count();
            let union = a.len() + b.len() - inter;
            total += if union == 0 {
                1.0
            } else {
                inter as f64 / union as f64
            };
            pairs += 1;
        }
    }
    if pairs == 0 {
        1.0
    } else {
        total / pairs as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jaccard_of_known_sets() {
        assert_eq!(mean_pairwise_jaccard(&[&[1, 2, 3]]), 1.0);
        assert_eq!(mean_pairwise_jaccard(&[&[1, 2], &[1, 2]]), 1.0);
        assert_eq!(mean_pairwise_jaccard(&[&[1, 2], &[3]]), 0.0);
        // {1,2,3} vs {2,3,4}: 2/4; {1,2,3} vs {}: 0; {2,3,4} vs {}: 0.
        let m = mean_pairwise_jaccard(&[&[1, 2, 3], &[2, 3, 4], &[]]);
        assert!((m - 0.5 / 3.0).abs() < 1e-15);
        assert_eq!(mean_pairwise_jaccard(&[&[], &[]]), 1.0);
    }

    #[test]
    fn derived_seeds_differ_by_purpose_group_and_index() {
        let a = derived_seed(0, Purpose::MapTruth, 0, 0);
        assert_eq!(a, derived_seed(0, Purpose::MapTruth, 0, 0));
        assert_ne!(a, derived_seed(0, Purpose::TestTruth, 0, 0));
        assert_ne!(a, derived_seed(0, Purpose::MapTruth, 1, 0));
        assert_ne!(a, derived_seed(0, Purpose::MapTruth, 0, 1));
        assert_ne!(a, derived_seed(1, Purpose::MapTruth, 0, 0));
    }

    #[test]
    fn mean_skips_undefined_values() {
        assert_eq!(mean([1.0, f64::NAN, 3.0].into_iter()), 2.0);
        assert!(mean(std::iter::empty()).is_nan());
    }
}
