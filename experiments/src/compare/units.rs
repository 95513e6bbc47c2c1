//! The units of work of a comparison: battery scenes and runs (entry × seed), each with a stable id.
//!
//! A comparison is nothing but these units: its batteries' scenes, each built from its own seed,
//! and the runs, each an explorer in its own folder evaluated on the finished battery. A unit's
//! id is derived from the resolved configuration alone (names, seeds, poses), never from the
//! order in which units are scheduled, so the same id names the same work on one machine or on
//! many (`afford compare` on one machine today; shards and Ray run the same units).

use super::battery::BatteryConfig;
use super::config::{CompareConfig, Comparison};

/// One scene of a battery: an object at one of its poses, in one of the comparison's worlds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneUnit {
    /// `<battery>/<object>/<pose>` in the first world, `<battery>@<world>/<object>/<pose>` in
    /// the others (entries whose overrides change the world).
    pub id: String,
    /// The index of the scene's world among the comparison's worlds.
    pub world: usize,
    /// Catalogue name of the object.
    pub object: String,
    /// The pose's index among the object's `poses`.
    pub pose: u64,
}

/// One run: a strategy entry with one seed, in its own folder `runs/<id>/`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunUnit {
    /// `<entry>__<seed>`: the name of the run's folder.
    pub id: String,
    /// The entry's index in the configuration's `strategies`.
    pub entry: usize,
    /// The run seed.
    pub seed: u64,
}

/// Every unit of a resolved comparison, in a fixed order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Units {
    /// The batteries' scenes, world by world, battery by battery in configuration order, then
    /// object by object, pose by pose.
    pub scenes: Vec<SceneUnit>,
    /// The runs, entry by entry in configuration order, seed by seed.
    pub runs: Vec<RunUnit>,
}

impl Units {
    /// The units of `comparison`.
    pub fn of(comparison: &Comparison) -> Self {
        let scenes = (0..comparison.worlds().len())
            .flat_map(|world| {
                comparison.battery.iter().flat_map(move |battery| {
                    scene_units(battery).into_iter().map(move |mut unit| {
                        if world > 0 {
                            unit.id = unit.id.replacen('/', &format!("@{world}/"), 1);
                        }
                        SceneUnit { world, ..unit }
                    })
                })
            })
            .collect();
        Self {
            scenes,
            runs: run_units(comparison),
        }
    }
}

/// The id of the run of entry `name` with `seed`.
pub fn run_id(name: &str, seed: u64) -> String {
    format!("{name}__{seed}")
}

/// The scenes of the battery `config`.
pub fn scene_units(config: &BatteryConfig) -> Vec<SceneUnit> {
    let battery = &config.name;
    config
        .objects
        .iter()
        .flat_map(|object| {
            (0..config.poses).map(move |pose| SceneUnit {
                id: format!("{battery}/{object}/{pose}"),
                world: 0,
                object: object.clone(),
                pose,
            })
        })
        .collect()
}

/// The runs of `config`: every entry with every seed.
pub fn run_units(config: &CompareConfig) -> Vec<RunUnit> {
    let seeds = config.seed_list();
    config
        .strategies
        .iter()
        .enumerate()
        .flat_map(|(entry, e)| {
            seeds.iter().map(move |&seed| RunUnit {
                id: run_id(&e.name, seed),
                entry,
                seed,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::config::StrategyEntry;

    #[test]
    fn units_have_stable_ids_from_the_config() {
        // The paper's seven strategies in one world.
        let mut config = CompareConfig {
            seeds: 2,
            base_seed: 3,
            strategies: afford_agent::acquisition::StrategySpec::KNOWN
                .into_iter()
                .map(StrategyEntry::named)
                .collect(),
            ..CompareConfig::default()
        };
        config.battery[0].objects = vec!["ball".into(), "can".into()];
        config.battery[0].poses = 2;
        config.battery[1].objects = vec!["mug".into()];
        config.battery[1].poses = 1;
        let units = Units::of(&Comparison::new(config.clone()).unwrap());
        let ids: Vec<&str> = units.scenes.iter().map(|s| s.id.as_str()).collect();
        assert_eq!(
            ids,
            [
                "novel/ball/0",
                "novel/ball/1",
                "novel/can/0",
                "novel/can/1",
                "known/mug/0"
            ]
        );
        assert_eq!(units.runs.len(), 7 * 2);
        assert_eq!(
            (
                units.runs[1].id.as_str(),
                units.runs[1].entry,
                units.runs[1].seed
            ),
            ("random__4", 0, 4)
        );
        assert_eq!(units.runs[2].id, "greedy__3");
        // An entry in another world adds that world's scenes under ids of their own.
        let mut wide = StrategyEntry::named("random-wide");
        wide.kind = Some("random".into());
        wide.explore = Some(toml::from_str("env.hand.opening = 0.16").unwrap());
        config.strategies.push(wide);
        let units = Units::of(&Comparison::new(config).unwrap());
        assert_eq!(units.scenes.len(), 10);
        assert_eq!(
            (units.scenes[5].id.as_str(), units.scenes[5].world),
            ("novel@1/ball/0", 1)
        );
    }
}
