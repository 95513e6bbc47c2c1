//! The `env` section of `afford bench`: whole grasp trials and observations per second on one
//! core, default scene and 160x120 camera, a new scene for every trial and observation; the
//! same trials with the hand turned a quarter (yaw π/2: the turned hand must cost about what the
//! unturned one does); and the same for a mesh object (module `mesh`).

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
        let trials_turned = trial_rate(&mut env, std::f64::consts::FRAC_PI_2)?;
        let mut figures = vec![
            Figure::new("env.trials_per_s", trials, "1/s", Some(">= 400")),
            Figure::new(
                "env.trials_per_s_yaw90",
                trials_turned,
                "1/s",
                Some(">= 0.9 x env.trials_per_s"),
            ),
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

/// Whole trials (reset, grasp at the mask centre, the hand unturned) and observations (resets)
/// per second of `env`, each the median of [`REPS`] batches of [`BATCH`], a new scene every
/// time.
pub(super) fn rates(env: &mut GraspEnv) -> Result<(f64, f64)> {
    let trials = trial_rate(env, 0.0)?;
    Ok((trials, observation_rate(env)))
}

/// Whole trials per second of `env` with the hand turned by `yaw`: the median of [`REPS`]
/// batches of [`BATCH`], the scenes of the stream of seed 0 whatever the yaw.
fn trial_rate(env: &mut GraspEnv, yaw: f64) -> Result<f64> {
    env.reset(Some(0));
    let mut failure = None;
    let trial_s = median_seconds(REPS, || {
        for _ in 0..BATCH {
            let (obs, _) = env.reset(None);
            let pixel = obs.mask_centre().unwrap_or([obs.width / 2, obs.height / 2]);
            if let Err(e) = env.step(&Action::turned(pixel, yaw)) {
                failure = Some(e);
            }
        }
    });
    match failure {
        Some(e) => Err(anyhow!("{e}")),
        None => Ok(BATCH as f64 / trial_s),
    }
}

/// Observations (resets) per second of `env`: the median of [`REPS`] batches of [`BATCH`].
fn observation_rate(env: &mut GraspEnv) -> f64 {
    let obs_s = median_seconds(REPS, || {
        for _ in 0..BATCH {
            env.reset(None);
        }
    });
    BATCH as f64 / obs_s
}
