//! A port of Gymnasium's environment checker (`gymnasium.utils.env_checker.check_env`).

use afford_seeds::Seed;

use crate::action::Action;
use crate::env::GraspEnv;
use crate::error::EnvError;

fn fail(message: impl Into<String>) -> EnvError {
    EnvError::CheckFailed(message.into())
}

/// Checks the gym contract on `env`, as Gymnasium's `check_env` does: the reset observation is
/// in the observation space; `reset` with a seed is deterministic (same seed, same observation
/// and info; a different seed may differ) and `reset(None)` continues the stream
/// reproducibly; `step` leaves the observation of its scene in the space, returns a reward of
/// 0 or 1, `terminated`
/// set, and is deterministic after the same seeded reset; sampled actions are in the action
/// space and actions outside it are rejected with an error; stepping a finished episode is
/// refused. Leaves `env` reset with seed 0.
pub fn check_env(env: &mut GraspEnv) -> Result<(), EnvError> {
    let obs_space = env.observation_space();
    let action_space = env.action_space();

    // Reset: space membership and determinism.
    let (obs_a, info_a) = env.reset(Some(123));
    let obs_a = obs_a.clone();
    if !obs_space.contains(&obs_a) {
        return Err(fail(
            "the reset observation is not in the observation space",
        ));
    }
    if env.observation() != &obs_a {
        return Err(fail("observation() differs from what reset returned"));
    }
    let (obs_b, info_b) = env.reset(Some(123));
    if *obs_b != obs_a || info_a != info_b {
        return Err(fail(
            "reset(Some(123)) twice gave different observations or infos",
        ));
    }
    let next_a = env.reset(None).0.clone();
    env.reset(Some(123));
    let (next_b, _) = env.reset(None);
    if *next_b != next_a {
        return Err(fail(
            "reset(None) after the same seeded reset gave different scenes",
        ));
    }

    // Actions: sampling and rejection.
    let mut rng = Seed::new(7).rng();
    for _ in 0..16 {
        if !action_space.contains(&action_space.sample(&mut rng)) {
            return Err(fail("a sampled action is not in the action space"));
        }
    }
    let outside = [
        Action::at([action_space.width, 0]),
        Action::at([0, action_space.height]),
        Action::at([u32::MAX, u32::MAX]),
        Action::turned([0, 0], f64::NAN),
        Action::turned([0, 0], std::f64::consts::PI),
        Action::turned([0, 0], -0.5),
    ];
    for action in outside {
        if action_space.contains(&action) {
            return Err(fail(format!("the action space contains {action:?}")));
        }
        if env.step(&action).is_ok() {
            return Err(fail(format!("step accepted the invalid action {action:?}")));
        }
    }

    // Step: contents and determinism.
    let step_once = |env: &mut GraspEnv| {
        env.reset(Some(321));
        let action = Action::at([action_space.width / 2, action_space.height / 2]);
        env.step(&action)
    };
    let step_a = step_once(env)?;
    if !obs_space.contains(env.observation()) {
        return Err(fail("the step observation is not in the observation space"));
    }
    if step_a.reward != 0.0 && step_a.reward != 1.0 {
        return Err(fail(format!("reward {} is neither 0 nor 1", step_a.reward)));
    }
    if !step_a.terminated || step_a.truncated {
        return Err(fail("a grasp episode must end terminated, not truncated"));
    }
    if (step_a.reward == 1.0) != step_a.info.success {
        return Err(fail("reward and info.success disagree"));
    }
    if env.step(&Action::at([0, 0])).is_ok() {
        return Err(fail(
            "step after the episode ended was accepted without reset",
        ));
    }
    let step_b = step_once(env)?;
    if step_a != step_b {
        return Err(fail(
            "the same seeded reset and action gave different steps",
        ));
    }
    env.reset(Some(0));
    Ok(())
}
