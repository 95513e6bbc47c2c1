//! Several environments stepped in parallel with rayon, one seed each.

use rayon::prelude::*;

use crate::action::Action;
use crate::config::EnvConfig;
use crate::env::{GraspEnv, Info, Step};
use crate::error::EnvError;
use crate::observation::Observation;

/// A batch of independent [`GraspEnv`]s. Results are in environment order and do not depend
/// on the thread count.
#[derive(Debug, Clone)]
pub struct VecEnv {
    envs: Vec<GraspEnv>,
}

impl VecEnv {
    /// `n` environments of the same configuration.
    pub fn new(config: EnvConfig, n: usize) -> Result<Self, EnvError> {
        if n == 0 {
            return Err(EnvError::InvalidArgument(
                "a VecEnv needs at least one env".into(),
            ));
        }
        let env = GraspEnv::new(config)?;
        Ok(Self { envs: vec![env; n] })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false: a `VecEnv` holds at least one environment.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The environments.
    pub fn envs(&self) -> &[GraspEnv] {
        &self.envs
    }

    /// The environments, to drive each on its own thread (a step and its next reset as one
    /// unit of parallel work, so a world with a short trial need not wait for the others
    /// between the two).
    pub fn envs_mut(&mut self) -> &mut [GraspEnv] {
        &mut self.envs
    }

    /// Resets environment i with `seeds[i]` (one seed per environment; `None` continues each
    /// one's stream); each observation is lent by its environment, as in [`GraspEnv::reset`].
    pub fn reset(&mut self, seeds: &[Option<u64>]) -> Result<Vec<(&Observation, Info)>, EnvError> {
        if seeds.len() != self.envs.len() {
            return Err(EnvError::InvalidArgument(format!(
                "{} seeds for {} envs",
                seeds.len(),
                self.envs.len()
            )));
        }
        Ok(self
            .envs
            .par_iter_mut()
            .zip(seeds.par_iter())
            .map(|(env, seed)| env.reset(*seed))
            .collect())
    }

    /// Steps environment i with `actions[i]`, all in parallel.
    pub fn step(&mut self, actions: &[Action]) -> Result<Vec<Step>, EnvError> {
        if actions.len() != self.envs.len() {
            return Err(EnvError::InvalidArgument(format!(
                "{} actions for {} envs",
                actions.len(),
                self.envs.len()
            )));
        }
        self.envs
            .par_iter_mut()
            .zip(actions.par_iter())
            .map(|(env, action)| env.step(action))
            .collect()
    }
}
