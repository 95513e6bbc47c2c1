//! The explorer's run folder: `config.toml` first, `meta.json`, the trial log appended and
//! flushed per trial, and at the end `train.csv`, `metrics.csv` and `model.json`; a killed run
//! resumes from its log.
//!
//! [`run`] (physics) and [`run_with_world`] (any [`World`]) are what `afford explore` calls and
//! what `afford compare` reuses, one folder per explorer. The `observer` is called once before
//! the first trial (with `record: None`), after every replayed trial of a resumed run
//! (`replayed: true`), after every new trial, and once more after [`Explorer::finish`]'s final
//! refit (`finished: true`, `record: None`), each time with the explorer itself, so a caller
//! can evaluate [`Explorer::model`] at checkpoints, and the last one on the model that
//! `model.json` saves. Progress goes to the given
//! `indicatif` [`Bars`] (`Bars::single(&ProgressBar::hidden())` for none).
//!
//! Resume: the log is read back, a last line without its newline (a kill mid-write) is dropped
//! with a warning and cut from the file, every complete line must parse and must be the next
//! trial of this run (index, scene seed, strategy); the explorer replays them into its model
//! with the same refits and continues. No logged trial runs again, and the folder ends with the
//! same `trials.jsonl`, `train.csv`, `metrics.csv` and `model.json` as an uninterrupted run.

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use afford_agent::acquisition::Acquisition;
use afford_agent::{Explorer, GraspWorld, Reason, TrialRecord, ValidExplorerConfig, World};

use crate::io::learner_csv::training_csv;
use crate::io::run_folder::{CONFIG_FILE, PYTHON_KIND, RunFolder};
use crate::io::{AppendLog, write_atomic, write_json_atomic};
use crate::metrics::{
    ACTIVE_FEATURES, FIT_ITERATIONS, INVALID, LOO_LOSS, MetricKind, NEG_LOG_POSTERIOR, POINTS,
    PREDICTED_P, PRIOR_PRECISION, SUCCESS_RATE, SUCCESSES, success_rate,
};

/// The command name written into `meta.json`.
const COMMAND: &str = "explore";
/// The trial log's file name.
pub const TRIALS_FILE: &str = "trials.jsonl";
/// The training set in the learner's CSV format, written at the end.
pub const TRAIN_FILE: &str = "train.csv";
/// The long metrics CSV, written at the end.
pub const METRICS_FILE: &str = "metrics.csv";
/// The final model, written at the end.
pub const MODEL_FILE: &str = "model.json";
/// Every file of a finished run folder besides `meta.json` (which holds times): what a
/// resumed run reproduces byte for byte.
pub const RESULT_FILES: [&str; 5] = [
    CONFIG_FILE,
    TRIALS_FILE,
    TRAIN_FILE,
    METRICS_FILE,
    MODEL_FILE,
];

/// What the observer sees at each checkpoint.
pub struct Checkpoint<'a, W: World> {
    /// The explorer, after `explorer.trials().len()` trials.
    pub explorer: &'a Explorer<W>,
    /// The trial just made or replayed (`None` before the first).
    pub record: Option<&'a TrialRecord>,
    /// Whether the trial was replayed from the log rather than run now.
    pub replayed: bool,
    /// Whether the run is over: every trial made and [`Explorer::finish`] done, so the model is
    /// the one `model.json` saves (no trial comes with it).
    pub finished: bool,
}

/// The result of a run, printed by `afford explore` as one JSON object.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExploreSummary {
    /// The run folder.
    pub dir: PathBuf,
    /// The strategy's CLI name.
    pub strategy: String,
    /// Trials in the log.
    pub trials: usize,
    /// Trials taken from the log of an earlier, interrupted run.
    pub replayed: usize,
    /// Successful trials.
    pub successes: usize,
    /// Successes over trials.
    pub success_rate: f64,
    /// Invalid trials (logged, not fed to the model).
    pub invalid: usize,
    /// Bandwidth fits made.
    pub fits: usize,
    /// Features active in the final model.
    pub active_features: usize,
    /// Warnings raised while resuming.
    pub warnings: Vec<String>,
}

/// A progress bar for `trials` trials on standard error: count, success rate, time left.
pub fn progress_bar(trials: usize) -> ProgressBar {
    let bar = ProgressBar::new(trials as u64);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix}{bar:30} {pos}/{len} trials  {msg}  {elapsed} elapsed, {eta} left",
    ) {
        bar.set_style(style);
    }
    bar
}

/// Runs (or resumes) an explorer of the physics world in `dir`.
pub fn run(
    dir: &Path,
    config: &ValidExplorerConfig,
    resume: bool,
    bars: Bars,
    observer: &mut dyn FnMut(&Checkpoint<GraspWorld>) -> Result<()>,
) -> Result<ExploreSummary> {
    let world = GraspWorld::new(config.env().clone(), &config.features)?;
    run_with_world(dir, config, world, resume, bars, observer)
}

/// Where a run shows itself on standard error.
#[derive(Clone, Copy)]
pub struct Bars<'a> {
    /// Set to this run's trial count and advanced per trial.
    pub trials: &'a ProgressBar,
    /// The bar on screen, hidden while a warning prints so that the two do not interleave
    /// (a caller that counts trials on its own bar passes a hidden `trials` and its own bar).
    pub screen: &'a ProgressBar,
}

impl<'a> Bars<'a> {
    /// One bar for both.
    pub fn single(bar: &'a ProgressBar) -> Self {
        Self {
            trials: bar,
            screen: bar,
        }
    }
}

/// Runs (or resumes) an explorer of `world` in `dir` (see the module documentation).
pub fn run_with_world<W: World>(
    dir: &Path,
    config: &ValidExplorerConfig,
    world: W,
    resume: bool,
    bars: Bars,
    observer: &mut dyn FnMut(&Checkpoint<W>) -> Result<()>,
) -> Result<ExploreSummary> {
    let folder = RunFolder::open(dir, COMMAND, &**config, resume)?;
    let explorer = Explorer::builder(config.clone()).world(world).build()?;
    drive(folder, explorer, bars, observer)
}

/// A strategy written outside Rust (a Python callable) with the qualified name that
/// `config.toml` records for it.
pub struct ForeignStrategy {
    /// The strategy the explorer chooses with, instead of the configured one.
    pub strategy: Box<dyn Acquisition>,
    /// The callable's qualified name (`module.function`).
    pub callable: String,
}

/// [`run`] choosing with `foreign`: `config.toml` records the strategy as
/// `[strategy] name = "python"` with its `callable`, so the command line refuses to resume the
/// folder (see [`crate::io::run_folder::refuse_python_resume`]) and a resume from Python is
/// accepted only with a callable of the same name.
pub fn run_foreign(
    dir: &Path,
    config: &ValidExplorerConfig,
    foreign: ForeignStrategy,
    resume: bool,
    bars: Bars,
    observer: &mut dyn FnMut(&Checkpoint<GraspWorld>) -> Result<()>,
) -> Result<ExploreSummary> {
    let mut recorded =
        toml::Value::try_from(&**config).context("config does not serialise to TOML")?;
    if let Some(table) = recorded.as_table_mut() {
        let mut strategy = toml::Table::new();
        strategy.insert("name".into(), PYTHON_KIND.into());
        strategy.insert("callable".into(), foreign.callable.into());
        table.insert("strategy".into(), strategy.into());
    }
    let folder = RunFolder::open(dir, COMMAND, &recorded, resume)?;
    let explorer = Explorer::builder(config.clone())
        .strategy(foreign.strategy)
        .build()?;
    drive(folder, explorer, bars, observer)
}

/// The run itself in an opened `folder`: the log read back and replayed when resuming, then
/// the remaining trials, each logged before the observer sees it, then the results.
fn drive<W: World>(
    folder: RunFolder,
    mut explorer: Explorer<W>,
    bars: Bars,
    observer: &mut dyn FnMut(&Checkpoint<W>) -> Result<()>,
) -> Result<ExploreSummary> {
    let progress = bars.trials;
    let trials = explorer.config().trials;
    let log_path = folder.path(TRIALS_FILE);
    let (logged, warnings) = if folder.resumed() {
        read_log(&log_path)?
    } else {
        (Vec::new(), Vec::new())
    };
    for warning in &warnings {
        #[allow(clippy::print_stderr)]
        bars.screen
            .suspend(|| eprintln!("afford: warning: {warning}"));
    }
    if logged.len() > trials {
        bail!(
            "{}: holds {} trials, more than the {trials} configured",
            log_path.display(),
            logged.len(),
        );
    }
    let replayed = logged.len();
    progress.set_length(trials as u64);
    observer(&Checkpoint {
        explorer: &explorer,
        record: None,
        replayed: false,
        finished: false,
    })?;
    for record in logged {
        explorer
            .replay(record)
            .with_context(|| format!("{}: cannot resume", log_path.display()))?;
        observer(&Checkpoint {
            explorer: &explorer,
            record: explorer.trials().last(),
            replayed: true,
            finished: false,
        })?;
    }
    progress.set_position(replayed as u64);
    progress.set_message(rate_message(explorer.trials()));
    let mut log = AppendLog::open(&log_path)?;
    while !explorer.is_done() {
        let record = explorer.step()?;
        log.append_json(&record)?;
        observer(&Checkpoint {
            explorer: &explorer,
            record: Some(&record),
            replayed: false,
            finished: false,
        })?;
        progress.inc(1);
        progress.set_message(rate_message(explorer.trials()));
    }
    explorer.finish()?;
    observer(&Checkpoint {
        explorer: &explorer,
        record: None,
        replayed: false,
        finished: true,
    })?;
    write_results(&folder, &explorer)?;
    folder.write_meta(COMMAND, true)?;
    Ok(summary(folder.dir(), &explorer, replayed, warnings))
}

fn rate_message(trials: &[TrialRecord]) -> String {
    format!("success {:.2}", success_rate(trials))
}

fn summary<W: World>(
    dir: &Path,
    explorer: &Explorer<W>,
    replayed: usize,
    warnings: Vec<String>,
) -> ExploreSummary {
    let trials = explorer.trials();
    let successes = trials.iter().filter(|r| r.success).count();
    ExploreSummary {
        dir: dir.to_path_buf(),
        strategy: explorer.strategy().name().to_string(),
        trials: trials.len(),
        replayed,
        successes,
        success_rate: success_rate(trials),
        invalid: trials
            .iter()
            .filter(|r| r.reason == Reason::Invalid)
            .count(),
        fits: explorer.fits().len(),
        active_features: explorer.model().active_features().len(),
        warnings,
    }
}

/// Reads a trial log: every complete line must be a record (an error names the file and
/// line); a last line without its newline is dropped, cut from the file and reported in the
/// returned warnings.
pub fn read_log(path: &Path) -> Result<(Vec<TrialRecord>, Vec<String>)> {
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Vec::new(), Vec::new())),
        Err(e) => return Err(e).with_context(|| format!("{}: cannot read", path.display())),
    };
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let mut warnings = Vec::new();
    if complete < bytes.len() {
        warnings.push(format!(
            "{}: dropped a truncated last line ({} bytes) left by an interrupted run",
            path.display(),
            bytes.len() - complete
        ));
        write_atomic(path, &bytes[..complete])?;
    }
    let text = std::str::from_utf8(&bytes[..complete])
        .with_context(|| format!("{}: not UTF-8", path.display()))?;
    let records = text
        .lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| {
            crate::io::checked_record(line).map_err(|e| {
                anyhow::anyhow!("{}:{}: not a trial record: {e}", path.display(), i + 1)
            })
        })
        .collect::<Result<Vec<TrialRecord>>>()?;
    Ok((records, warnings))
}

/// Writes `train.csv` (the model's data in the learner's training format: raw descriptors at
/// the actual pixels, 1/0 counts), `metrics.csv` and `model.json` from the final state.
pub(crate) fn write_results<W: World>(folder: &RunFolder, explorer: &Explorer<W>) -> Result<()> {
    let train = training_csv(explorer.model().data());
    let metrics = metrics_csv(explorer);
    write_atomic(&folder.path(TRAIN_FILE), train.as_bytes())?;
    write_atomic(&folder.path(METRICS_FILE), metrics.as_bytes())?;
    let channels = explorer.config().features.recorded();
    write_json_atomic(
        &folder.path(MODEL_FILE),
        &explorer.model().clone().with_channels(channels),
    )
}

/// The long metrics table `trials,metric,value`, one group of rows per trial count.
fn metrics_csv<W: World>(explorer: &Explorer<W>) -> String {
    let trials = explorer.trials();
    let fits = explorer.fits();
    let mut out = String::from("trials,metric,value\n");
    let (mut successes, mut invalid, mut points) = (0usize, 0usize, 0usize);
    let unfitted_active = trials.first().map_or(0, |r| r.active_features);
    for (i, record) in trials.iter().enumerate() {
        let t = i + 1;
        successes += usize::from(record.success);
        invalid += usize::from(record.reason == Reason::Invalid);
        points += usize::from(record.is_data());
        let fitted = fits.iter().rev().find(|f| f.points <= points);
        let active = fitted.map_or(unfitted_active, |f| f.active.len());
        let mut rows: Vec<(MetricKind, f64)> = vec![
            (SUCCESS_RATE, success_rate(&trials[..t])),
            (SUCCESSES, successes as f64),
            (INVALID, invalid as f64),
            (PREDICTED_P, record.mean),
            (POINTS, points as f64),
            (ACTIVE_FEATURES, active as f64),
        ];
        for fit in fits
            .iter()
            .filter(|f| f.points == points && record.is_data())
        {
            match fit.prior_precision {
                None => rows.push((LOO_LOSS, fit.loss)),
                Some(precision) => {
                    rows.push((NEG_LOG_POSTERIOR, fit.loss));
                    rows.push((PRIOR_PRECISION, precision));
                }
            }
            rows.push((FIT_ITERATIONS, fit.iterations as f64));
        }
        for (kind, value) in rows {
            let _ = writeln!(out, "{t},{},{value}", kind.name(None));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use afford_agent::acquisition::StrategySpec;
    use afford_agent::{
        CandidateParams, Outcome, SYNTHETIC_FEATURES, SyntheticParams, SyntheticWorld,
    };
    use afford_env::Action;

    /// A synthetic world that counts its grasps.
    #[derive(Clone)]
    struct Counting {
        inner: SyntheticWorld,
        grasps: usize,
    }

    impl World for Counting {
        fn reset(&mut self, scene_seed: u64) -> afford_agent::Result<String> {
            self.inner.reset(scene_seed)
        }
        fn size(&self) -> (u32, u32) {
            self.inner.size()
        }
        fn saturation(&self) -> &[f32] {
            self.inner.saturation()
        }
        fn mask(&self) -> Option<&[bool]> {
            self.inner.mask()
        }
        fn num_features(&self) -> usize {
            self.inner.num_features()
        }
        fn describe(&self, p: &[[u32; 2]], f: &[usize]) -> afford_agent::Result<Vec<f64>> {
            self.inner.describe(p, f)
        }
        fn control_noise(&self) -> f64 {
            self.inner.control_noise()
        }
        fn offset_pixel(&self, pixel: [u32; 2], offset: [f64; 2]) -> [u32; 2] {
            self.inner.offset_pixel(pixel, offset)
        }
        fn grasp(&mut self, action: Action) -> afford_agent::Result<Outcome> {
            self.grasps += 1;
            self.inner.grasp(action)
        }
        fn candidates(&self, params: &CandidateParams) -> afford_agent::Result<Vec<[u32; 2]>> {
            self.inner.candidates(params)
        }
    }

    fn world() -> Counting {
        let params = SyntheticParams {
            noise: 0.004,
            invalid_rate: 0.05,
            ..Default::default()
        };
        Counting {
            inner: SyntheticWorld::new(params).unwrap(),
            grasps: 0,
        }
    }

    fn config() -> ValidExplorerConfig {
        batch_config(1)
    }

    fn batch_config(batch: usize) -> ValidExplorerConfig {
        let mut config = afford_agent::ExplorerConfig::new(StrategySpec::Thompson);
        config.trials = 40;
        config.seed = 3;
        config.batch = batch;
        config.refit.first = 10;
        config.validate().unwrap()
    }

    fn run_in(dir: &Path, world: Counting, resume: bool) -> (ExploreSummary, usize) {
        run_batch_in(dir, world, resume, 1)
    }

    /// A run in rounds of `batch`, and the grasps of the world of each round's first trial.
    fn run_batch_in(
        dir: &Path,
        world: Counting,
        resume: bool,
        batch: usize,
    ) -> (ExploreSummary, usize) {
        let mut world = Some(world);
        let mut checkpoints = 0;
        let mut grasps = 0;
        let summary = run_with_world(
            dir,
            &batch_config(batch),
            world.take().unwrap(),
            resume,
            Bars::single(&ProgressBar::hidden()),
            &mut |c: &Checkpoint<Counting>| {
                checkpoints += 1;
                grasps = c.explorer.world().grasps;
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(
            checkpoints, 42,
            "one before the first trial, one per trial, one after finish()"
        );
        (summary, grasps)
    }

    #[test]
    fn a_killed_run_resumes_to_the_same_files_without_rerunning_trials() {
        let whole = tempfile::tempdir().unwrap();
        let (summary, grasps) = run_in(whole.path(), world(), false);
        assert_eq!((summary.trials, grasps, summary.replayed), (40, 40, 0));

        // A kill after 17 trials, halfway through writing the 18th line.
        let cut = tempfile::tempdir().unwrap();
        std::fs::copy(whole.path().join(CONFIG_FILE), cut.path().join(CONFIG_FILE)).unwrap();
        let log = std::fs::read_to_string(whole.path().join(TRIALS_FILE)).unwrap();
        let lines: Vec<&str> = log.lines().collect();
        let mut partial = lines[..17].join("\n");
        partial.push('\n');
        partial.push_str(&lines[17][..lines[17].len() / 2]);
        std::fs::write(cut.path().join(TRIALS_FILE), partial).unwrap();

        let (resumed, grasps) = run_in(cut.path(), world(), true);
        assert_eq!((resumed.replayed, grasps), (17, 23));
        assert_eq!(resumed.warnings.len(), 1, "{:?}", resumed.warnings);
        for name in RESULT_FILES {
            let a = std::fs::read(whole.path().join(name)).unwrap();
            let b = std::fs::read(cut.path().join(name)).unwrap();
            assert!(a == b, "{name} differs after resume");
        }
    }

    #[test]
    fn a_batch_killed_mid_round_resumes_to_the_same_files_without_regrasping() {
        let whole = tempfile::tempdir().unwrap();
        let (summary, grasps) = run_batch_in(whole.path(), world(), false, 8);
        assert_eq!(
            (summary.trials, grasps),
            (40, 5),
            "one grasp per round in world 0"
        );

        // A kill after 18 trials, two into the third round of 8.
        let cut = tempfile::tempdir().unwrap();
        std::fs::copy(whole.path().join(CONFIG_FILE), cut.path().join(CONFIG_FILE)).unwrap();
        let log = std::fs::read_to_string(whole.path().join(TRIALS_FILE)).unwrap();
        let kept: String = log.lines().take(18).map(|l| format!("{l}\n")).collect();
        std::fs::write(cut.path().join(TRIALS_FILE), kept).unwrap();

        let (resumed, grasps) = run_batch_in(cut.path(), world(), true, 8);
        assert_eq!(resumed.replayed, 18);
        assert_eq!(
            grasps, 2,
            "the third round's first trial is logged: not grasped again"
        );
        for name in RESULT_FILES {
            let a = std::fs::read(whole.path().join(name)).unwrap();
            let b = std::fs::read(cut.path().join(name)).unwrap();
            assert!(a == b, "{name} differs after resume");
        }
    }

    #[test]
    fn results_have_their_formats() {
        let dir = tempfile::tempdir().unwrap();
        run_in(dir.path(), world(), false);
        let train = std::fs::read_to_string(dir.path().join(TRAIN_FILE)).unwrap();
        let header = train.lines().next().unwrap();
        assert_eq!(header, "x0,x1,x2,x3,successes,failures");
        let log = std::fs::read_to_string(dir.path().join(TRIALS_FILE)).unwrap();
        let valid = log.lines().filter(|l| !l.contains("\"invalid\"")).count();
        assert_eq!(train.lines().count(), 1 + valid);
        for row in train.lines().skip(1) {
            let cells: Vec<f64> = row.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(cells.len(), SYNTHETIC_FEATURES + 2);
            assert_eq!(
                cells[SYNTHETIC_FEATURES] + cells[SYNTHETIC_FEATURES + 1],
                1.0
            );
        }
        let metrics = std::fs::read_to_string(dir.path().join(METRICS_FILE)).unwrap();
        assert!(metrics.starts_with("trials,metric,value\n"));
        assert!(metrics.contains("\n40,explore/success_rate,"));
        assert!(metrics.contains(",model/loo_loss,"));
        let model: afford_learner::SmoothedBeta =
            serde_json::from_str(&std::fs::read_to_string(dir.path().join(MODEL_FILE)).unwrap())
                .unwrap();
        assert_eq!(model.n(), valid);
        assert!(model.standardizer().is_some());
    }

    #[test]
    fn a_folder_with_a_run_is_not_overwritten_and_a_bad_log_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        run_in(dir.path(), world(), false);
        let again = run_with_world(
            dir.path(),
            &config(),
            world(),
            false,
            Bars::single(&ProgressBar::hidden()),
            &mut |_: &Checkpoint<Counting>| Ok(()),
        );
        assert!(again.is_err());
        let log = dir.path().join(TRIALS_FILE);
        let text = std::fs::read_to_string(&log).unwrap();
        std::fs::write(&log, format!("{{\"trial\": 0}}\n{text}")).unwrap();
        let err = read_log(&log).unwrap_err().to_string();
        assert!(err.contains("trials.jsonl:1:"), "{err}");
    }

    /// Regression: a flipped `success` in the middle of the log made a resume diverge silently.
    #[test]
    fn an_edited_record_is_refused_by_its_checksum_and_a_record_without_one_is_read() {
        let dir = tempfile::tempdir().unwrap();
        run_in(dir.path(), world(), false);
        let log = dir.path().join(TRIALS_FILE);
        let text = std::fs::read_to_string(&log).unwrap();
        let (records, _) = read_log(&log).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines.iter().all(|l| l.contains("\"checksum\":\"")));
        let flip = |line: &str| match records[1].success {
            true => line.replace("\"success\":true", "\"success\":false"),
            false => line.replace("\"success\":false", "\"success\":true"),
        };
        let mut edited: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        edited[1] = flip(lines[1]);
        std::fs::write(&log, edited.join("\n") + "\n").unwrap();
        let err = read_log(&log).unwrap_err().to_string();
        assert!(
            err.contains("trials.jsonl:2:") && err.contains("checksum"),
            "{err}"
        );
        // A log written before records had checksums reads as it did.
        let legacy: Vec<String> = records
            .iter()
            .map(|r| serde_json::to_string(r).unwrap())
            .collect();
        std::fs::write(&log, legacy.join("\n") + "\n").unwrap();
        assert_eq!(read_log(&log).unwrap().0, records);
    }
}
