//! Ask/tell sessions: exploration in a world the caller owns (a robot, another simulator).
//!
//! The caller shows an image and [`Session::ask`]s for a grasp; it grasps there itself and
//! [`Session::tell`]s the outcome. The decisions are the explorer's own
//! ([`afford_agent::Explorer::decide_next`] and [`afford_agent::Explorer::record_outcome`] on
//! an [`ImageWorld`]): candidates from the image by the configured threshold, stride and mask
//! rule, the strategy's draws from the seed tree's `(seed, trial, Choice)` node, the model's
//! update and refits as in `afford explore`. Driven by afford's own env (its render asked
//! about, its grasp told), a session writes `afford explore`'s run folder.
//!
//! The session is a run folder ([`crate::io::run_folder::RunFolder`], locked for one writer):
//! `config.toml` first, the images of every decision ([`images`]), `trials.jsonl` appended per
//! outcome, and after every outcome `train.csv`, `metrics.csv` and `model.json` of the model so
//! far (after the last configured trial, of [`afford_agent::Explorer::finish`]'s model, as a
//! finished `afford explore` run's). An ask is written to `pending.json` before it is
//! answered, so a session killed between ask and tell resumes with that decision.
//!
//! A refused input (a second ask, a tell without an ask, an image of another size, …) leaves
//! every file of the folder as it was: `meta.json` is written by a successful ask or tell.

mod ask;
pub mod images;
mod tell;

pub use tell::parse_reason;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use std::path::Path;

use afford_agent::{Explorer, ExplorerConfig, ImageWorld, TrialRecord, ValidExplorerConfig};
use afford_learner::Posterior;

use crate::explore_run::{TRIALS_FILE, read_log};
use crate::run_folder::{CONFIG_FILE, RunFolder, python_callables};

/// The command name written into `meta.json`.
const COMMAND: &str = "session";
/// The decision asked for and not yet told.
pub const PENDING_FILE: &str = "pending.json";

/// A decision: the grasp to make and the model's posterior there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ask {
    /// The trial this decision belongs to, from 0.
    pub trial: usize,
    /// The pixel's column.
    pub u: u32,
    /// The pixel's row.
    pub v: u32,
    /// The hand's yaw, radians in [0, π).
    pub yaw: f64,
    /// The posterior mean of success there.
    pub mean: f64,
    /// The posterior variance there.
    pub var: f64,
    /// The posterior's α.
    pub alpha: f64,
    /// The posterior's β.
    pub beta: f64,
    /// With noise-aware choice, the noise-averaged posterior the strategy scored.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noisy: Option<Posterior>,
    /// The index of the chosen grasp among the candidates.
    pub index: usize,
    /// How many candidate grasps there were.
    pub candidates: usize,
}

/// An open session: its folder (locked), configuration, explorer and pending decision.
pub struct Session {
    folder: RunFolder,
    config: ValidExplorerConfig,
    /// Built at the first ask, whose image sets the model's standardisation.
    explorer: Option<Explorer<ImageWorld>>,
    pending: Option<Ask>,
    warnings: Vec<String>,
}

impl Session {
    /// A new session in `dir` with `config` (refused when the folder already holds a run).
    pub fn create(dir: &Path, config: &ValidExplorerConfig) -> Result<Self> {
        if config.batch > 1 {
            bail!(
                "batch = {}: a session asks for one grasp at a time (batch = 1)",
                config.batch
            );
        }
        let folder = RunFolder::open(dir, COMMAND, &**config, false)?;
        Ok(Self {
            folder,
            config: config.clone(),
            explorer: None,
            pending: None,
            warnings: Vec::new(),
        })
    }

    /// The session in `dir`, resumed: its `config.toml`, its trials replayed into the model,
    /// and its pending decision, if any.
    pub fn open(dir: &Path) -> Result<Self> {
        let config = read_config(dir)?;
        let folder = RunFolder::claim(dir, &*config, true)?;
        let (records, warnings) = read_log(&folder.path(TRIALS_FILE))?;
        let pending = read_pending(&folder, records.len())?;
        let mut session = Self {
            folder,
            config,
            explorer: None,
            pending,
            warnings,
        };
        session.rebuild(records)?;
        Ok(session)
    }

    /// Rebuilds the explorer from the stored first image and the logged `records`, showing
    /// the pending decision's image.
    fn rebuild(&mut self, records: Vec<TrialRecord>) -> Result<()> {
        if records.is_empty() && self.pending.is_none() {
            return Ok(());
        }
        let dir = self.folder.dir();
        let world = ImageWorld::new(
            images::load(dir, 0)?,
            &self.config.features,
            self.config.env().noise,
        )?;
        let mut explorer = Explorer::builder(self.config.clone())
            .world(world)
            .build()?;
        let log = self.folder.path(TRIALS_FILE);
        for record in records {
            explorer
                .replay(record)
                .with_context(|| format!("{}: cannot resume", log.display()))?;
        }
        if let Some(pending) = &self.pending {
            explorer
                .world_mut()
                .show(images::load(dir, pending.trial)?)?;
        }
        self.explorer = Some(explorer);
        Ok(())
    }

    /// The decision asked for and not yet told, if any.
    pub fn pending(&self) -> Option<&Ask> {
        self.pending.as_ref()
    }

    /// Outcomes told so far.
    pub fn trials(&self) -> &[TrialRecord] {
        self.explorer.as_ref().map_or(&[], |e| e.trials())
    }

    /// The configuration.
    pub fn config(&self) -> &ValidExplorerConfig {
        &self.config
    }

    /// The explorer, once the first image has been seen.
    pub fn explorer(&self) -> Option<&Explorer<ImageWorld>> {
        self.explorer.as_ref()
    }

    /// Warnings raised while resuming (a truncated last log line dropped).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        self.folder.dir()
    }

    /// Whether every configured trial has been told.
    pub fn is_done(&self) -> bool {
        self.trials().len() >= self.config.trials
    }
}

/// The configuration in a session folder's `config.toml`, checked; a folder written for
/// Python strategies is refused.
fn read_config(dir: &Path) -> Result<ValidExplorerConfig> {
    let path = dir.join(CONFIG_FILE);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "{}: cannot read (no session here? start one with afford session new)",
            path.display()
        )
    })?;
    let value: toml::Value =
        toml::from_str(&text).with_context(|| format!("{}: not a valid config", path.display()))?;
    if let Some(callable) = python_callables(&value).first() {
        bail!(
            "{}: the session chooses with the Python strategy {callable}",
            path.display()
        );
    }
    let config: ExplorerConfig =
        toml::from_str(&text).with_context(|| format!("{}: not a valid config", path.display()))?;
    config
        .validate()
        .with_context(|| format!("{}: not a valid config", path.display()))
}

/// The pending decision of a folder holding `told` outcomes: `pending.json` when it is the
/// next trial's; one a kill left behind after its outcome was logged is removed.
fn read_pending(folder: &RunFolder, told: usize) -> Result<Option<Ask>> {
    let path = folder.path(PENDING_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let ask: Ask = crate::io::read_json(&path, "a pending ask")?;
    if ask.trial < told {
        std::fs::remove_file(&path)
            .with_context(|| format!("{}: cannot remove", path.display()))?;
        return Ok(None);
    }
    if ask.trial > told {
        bail!(
            "{}: the ask of trial {} follows {told} told trials",
            path.display(),
            ask.trial
        );
    }
    Ok(Some(ask))
}
