//! The `env` section of `afford bench`: whole grasp trials and observations per second on one
//! core, default scene and 160x120 camera, a new scene for every trial and observation; and the
//! same for a mesh object (module `mesh`).

use afford_env::{Action, EnvConfig, GraspEnv};
use anyhow::{Result, anyhow};

use super::{Figure, median_seconds};

/// Trials or observations per timed batch.
const BATCH: usize = 200;
/// Timed batches (the median is reported).
const REPS: usize = 5;

/// Measures the env figures on one thread: the default world, then the world of the 5,000
/// triangle mesh mug (`mesh`).
pub fn run() -> Result<Vec<Figure>> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    pool.install(|| {
        let mut env = GraspEnv::new(EnvConfig::default()).map_err(|e| anyhow!("{e}"))?;
        let (trials, observations) = rates(&mut env)?;
        let mut figures = vec![
            Figure::new("env.trials_per_s", trials, "1/s", Some(">= 400")),
            Figure::new(
                "env.observations_per_s_160x120",
                observations,
                "1/s",
                Some(">= 1500"),
            ),
        ];
        figures.extend(super::mesh::run()?);
        Ok(figures)
    })
}

/// Whole trials (reset, grasp at the mask centre) and observations (resets) per second of
/// `env`, each the median of [`REPS`] batches of [`BATCH`], a new scene every time.
pub(super) fn rates(env: &mut GraspEnv) -> Result<(f64, f64)> {
    env.reset(Some(0));
    let mut failure = None;
    let trial_s = median_seconds(REPS, || {
        for _ in 0..BATCH {
            let (obs, _) = env.reset(None);
            let pixel = obs.mask_centre().unwrap_or([obs.width / 2, obs.height / 2]);
            if let Err(e) = env.step(&Action::at(pixel)) {
                failure = Some(e);
            }
        }
    });
    if let Some(e) = failure {
        return Err(anyhow!("{e}"));
    }
    let obs_s = median_seconds(REPS, || {
        for _ in 0..BATCH {
            env.reset(None);
        }
    });
    Ok((BATCH as f64 / trial_s, BATCH as f64 / obs_s))
}
