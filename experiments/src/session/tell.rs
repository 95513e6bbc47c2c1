//! [`Session::tell`]: the outcome of the pending decision, into the log and the model.

use anyhow::{Context, Result, bail};

use afford_agent::{Decision, Outcome, Reason, TrialRecord, World};
use afford_learner::Posterior;

use super::{Ask, COMMAND, PENDING_FILE, Session};
use crate::explore_run::{TRIALS_FILE, write_results};
use crate::io::AppendLog;

impl Session {
    /// The outcome of the pending grasp, made at the asked pixel: `reason` defaults to
    /// `success` for a success and `missed` for a failure, and must agree with `success`.
    pub fn tell(&mut self, success: bool, reason: Option<Reason>) -> Result<TrialRecord> {
        let pending = self.pending_or_refuse()?;
        let reason = reason.unwrap_or(if success {
            Reason::Success
        } else {
            Reason::Missed
        });
        if success != (reason == Reason::Success) {
            bail!(
                "--reason {}: contradicts --success {}",
                reason_name(reason),
                u8::from(success)
            );
        }
        let outcome = Outcome {
            success,
            reason,
            actual_pixel: Some([pending.u, pending.v]),
            lift: 0.0,
            randomization: None,
        };
        self.tell_outcome(String::new(), outcome)
    }

    /// The full outcome of the pending grasp on `object`, as a simulator reports it (the
    /// pixel actually reached, the lift, the scene's randomisation): logged, fed to the model
    /// (refitting when due), and the results written; after the last configured trial the
    /// model is finished as `afford explore` finishes it.
    pub fn tell_outcome(&mut self, object: String, outcome: Outcome) -> Result<TrialRecord> {
        let pending = self.pending_or_refuse()?.clone();
        let Some(explorer) = self.explorer.as_mut() else {
            bail!("{}: no image seen yet", self.folder.dir().display());
        };
        let (width, height) = explorer.world().size();
        if let Some(p) = outcome
            .actual_pixel
            .filter(|p| p[0] >= width || p[1] >= height)
        {
            bail!("actual pixel {p:?} is outside the {width}×{height} image");
        }
        let decision = Decision {
            index: pending.index,
            pixel: [pending.u, pending.v],
            yaw: pending.yaw,
            posterior: Posterior::new(pending.alpha, pending.beta),
            noisy: pending.noisy,
        };
        let record = explorer.record_outcome(object, pending.candidates, &decision, outcome)?;
        AppendLog::open(&self.folder.path(TRIALS_FILE))?.append_json(&record)?;
        let pending_path = self.folder.path(PENDING_FILE);
        std::fs::remove_file(&pending_path)
            .with_context(|| format!("{}: cannot remove", pending_path.display()))?;
        self.pending = None;
        let done = explorer.is_done();
        if done {
            explorer.finish()?;
        }
        write_results(&self.folder, explorer)?;
        self.folder.write_meta(COMMAND, done)?;
        Ok(record)
    }

    fn pending_or_refuse(&self) -> Result<&Ask> {
        self.pending.as_ref().ok_or_else(|| {
            anyhow::anyhow!(
                "{}: no ask awaits an outcome: ask before telling",
                self.dir().display()
            )
        })
    }
}

/// The reason named `name` as the trial log writes it.
pub fn parse_reason(name: &str) -> Result<Reason> {
    serde_json::from_value(serde_json::Value::String(name.to_string())).map_err(|_| {
        anyhow::anyhow!(
            "--reason {name}: not a reason (success, missed, slipped, blocked, invalid)"
        )
    })
}

/// The name of `reason` in the trial log.
fn reason_name(reason: Reason) -> String {
    serde_json::to_value(reason)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| format!("{reason:?}"))
}
