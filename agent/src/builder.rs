//! [`ExplorerBuilder`]: how an [`Explorer`] is made, with each choice defaulting to the
//! configuration's.

use crate::acquisition::Acquisition;
use crate::config::ValidExplorerConfig;
use crate::error::{AgentError, Result};
use crate::explorer::Explorer;
use crate::foreign_model::ForeignModel;
use crate::grasp_world::GraspWorld;
use crate::record::TrialRecord;
use crate::world::World;

/// The world to explore: given, or made from the configuration when the explorer is built (so
/// a default that is replaced costs nothing).
enum WorldSource<W> {
    Given(W),
    Made(fn(&ValidExplorerConfig) -> Result<W>),
}

/// The physics world of `config.env`.
fn physics_world(config: &ValidExplorerConfig) -> Result<GraspWorld> {
    GraspWorld::new(config.env().clone(), &config.features)
}

/// The choices of an [`Explorer`] before it is built (see [`Explorer::builder`]).
///
/// Defaults: the physics world of `config.env` ([`GraspWorld`]), the configured strategy
/// (`config.strategy`), the smoothed Beta of `config.learner`, and no trials.
pub struct ExplorerBuilder<W: World = GraspWorld> {
    config: ValidExplorerConfig,
    world: WorldSource<W>,
    strategy: Option<Box<dyn Acquisition>>,
    model: Option<Box<dyn ForeignModel>>,
    records: Vec<TrialRecord>,
}

impl Explorer<GraspWorld> {
    /// A builder of an explorer of `config`, with every choice at its default (see
    /// [`ExplorerBuilder`]).
    pub fn builder(config: ValidExplorerConfig) -> ExplorerBuilder<GraspWorld> {
        ExplorerBuilder {
            config,
            world: WorldSource::Made(physics_world),
            strategy: None,
            model: None,
            records: Vec::new(),
        }
    }
}

impl<W: World> ExplorerBuilder<W> {
    /// Explores `world` instead of the physics world of `config.env`, which is then ignored.
    pub fn world<V: World>(self, world: V) -> ExplorerBuilder<V> {
        ExplorerBuilder {
            config: self.config,
            world: WorldSource::Given(world),
            strategy: self.strategy,
            model: self.model,
            records: self.records,
        }
    }

    /// Chooses with `strategy` instead of the configured one (for example a strategy written
    /// in Python); the trial records carry its name.
    pub fn strategy(mut self, strategy: Box<dyn Acquisition>) -> Self {
        self.strategy = Some(strategy);
        self
    }

    /// Learns with `model` in place of the smoothed Beta (see [`crate::foreign_model`]);
    /// [`Explorer::model`] and [`Explorer::fits`] then stay those of an unfitted smoothed
    /// Beta. [`ExplorerBuilder::build`] refuses it with `noise_aware`, which needs the
    /// smoothed Beta.
    pub fn model(mut self, model: Box<dyn ForeignModel>) -> Self {
        self.model = Some(model);
        self
    }

    /// Continues after the logged `records`: replaying them gives the model the state it had
    /// after those trials (see [`Explorer::replay`]).
    pub fn resume_from(mut self, records: impl IntoIterator<Item = TrialRecord>) -> Self {
        self.records = records.into_iter().collect();
        self
    }

    /// The explorer. Observes the first scene once to set the model's default
    /// standardisation (see [`crate::model`]), then replays the records to resume from.
    pub fn build(self) -> Result<Explorer<W>> {
        if self.model.is_some() && self.config.noise_aware {
            return Err(AgentError::BadParameter {
                name: "noise_aware",
                problem: "noise-aware scoring needs the smoothed Beta model, not a foreign one"
                    .to_string(),
            });
        }
        if self.model.is_some() && self.config.batch > 1 {
            return Err(AgentError::BadParameter {
                name: "batch",
                problem: "a batch needs a model of the agent's own, not a foreign one".to_string(),
            });
        }
        let world = match self.world {
            WorldSource::Given(world) => world,
            WorldSource::Made(make) => make(&self.config)?,
        };
        let strategy = match self.strategy {
            Some(strategy) => strategy,
            None => self.config.strategy.build()?,
        };
        let mut explorer = Explorer::start(self.config, world, strategy, self.model)?;
        for record in self.records {
            explorer.replay(record)?;
        }
        Ok(explorer)
    }
}
