//! [`Session::ask`]: the next decision on an image from the caller.

use anyhow::{Result, bail};

use afford_agent::{Explorer, ImageWorld, SceneImage};
use afford_env::Action;

use super::{Ask, COMMAND, PENDING_FILE, Session, images};
use crate::io::write_json_atomic;

impl Session {
    /// The grasp to make on `image` and the candidate grasps it was chosen from. Its images
    /// are stored, then the decision as pending; refused, with the folder unchanged, while a
    /// decision is pending, once every configured trial is told, and for an image of another
    /// size than the first.
    pub fn ask(&mut self, image: SceneImage) -> Result<(Ask, Vec<Action>)> {
        if let Some(pending) = &self.pending {
            bail!(
                "{}: trial {}'s ask awaits its outcome: tell it before asking again",
                self.dir().display(),
                pending.trial
            );
        }
        if self.is_done() {
            bail!(
                "{}: the session has told all its {} trials",
                self.dir().display(),
                self.config.trials
            );
        }
        let trial = self.trials().len();
        let (candidates, decision) = match &mut self.explorer {
            Some(explorer) => {
                explorer.world_mut().show(image.clone())?;
                explorer.decide_next()?
            }
            None => {
                let world = ImageWorld::new(
                    image.clone(),
                    &self.config.features,
                    self.config.env().noise,
                )?;
                let explorer = Explorer::builder(self.config.clone())
                    .world(world)
                    .build()?;
                let decided = explorer.decide_next()?;
                self.explorer = Some(explorer);
                decided
            }
        };
        let ask = Ask {
            trial,
            u: decision.pixel[0],
            v: decision.pixel[1],
            yaw: decision.yaw,
            mean: decision.posterior.mean(),
            var: decision.posterior.variance(),
            alpha: decision.posterior.alpha,
            beta: decision.posterior.beta,
            noisy: decision.noisy,
            index: decision.index,
            candidates: candidates.len(),
        };
        images::store(self.dir(), trial, &image)?;
        write_json_atomic(&self.folder.path(PENDING_FILE), &ask)?;
        self.folder.write_meta(COMMAND, false)?;
        self.pending = Some(ask.clone());
        Ok((ask, candidates))
    }
}
