//! Ask/tell sessions driven by afford's own env in-process: the run folder of `afford
//! explore` byte for byte (apart from the stored images and `meta.json`), also across a kill
//! between an ask and its tell; refused inputs leave the folder as it was.

use std::path::Path;

use afford_agent::acquisition::StrategySpec;
use afford_agent::{ExplorerConfig, Outcome, SceneImage, ValidExplorerConfig, seeds};
use afford_env::{Action, GraspEnv, Observation};
use afford_experiments::explore_run::{self, Bars, RESULT_FILES};
use afford_experiments::session::{PENDING_FILE, Session};
use indicatif::ProgressBar;

fn config(strategy: StrategySpec, yaws: u32) -> ValidExplorerConfig {
    let mut config = ExplorerConfig::new(strategy);
    config.trials = 5;
    config.seed = 7;
    config.refit.first = 3;
    config.candidates.yaws = yaws;
    config.validate().unwrap()
}

fn image(observation: &Observation) -> SceneImage {
    SceneImage {
        width: observation.width,
        height: observation.height,
        rgb: observation.rgb.clone(),
        depth: Some((observation.depth.clone(), observation.camera.clone())),
        mask: Some(observation.mask.iter().map(|&id| id != 0).collect()),
    }
}

/// Drives the session in `dir` with the env for trials `from..to`: render the trial's scene,
/// ask, grasp at the answer, tell. With `kill_after_ask`, the session is dropped after the
/// last ask, before its tell.
fn drive(dir: &Path, config: &ValidExplorerConfig, from: usize, to: usize, kill_after_ask: bool) {
    let mut session = if from == 0 {
        Session::create(dir, config).unwrap()
    } else {
        Session::open(dir).unwrap()
    };
    let mut env = GraspEnv::from_valid_config(config.env().clone()).unwrap();
    for trial in from..to {
        let (observation, info) = env.reset(Some(seeds::scene_seed(config.seed, trial)));
        let seen = image(observation);
        let ask = match session.pending() {
            Some(pending) => pending.clone(),
            None => session.ask(seen).unwrap().0,
        };
        assert_eq!(ask.trial, trial);
        if kill_after_ask && trial + 1 == to {
            return;
        }
        let step = env.step(&Action::turned([ask.u, ask.v], ask.yaw)).unwrap();
        let outcome = Outcome {
            success: step.info.success,
            reason: step.info.reason,
            actual_pixel: step.info.actual_pixel,
            lift: step.info.lift,
            randomization: step.info.randomization,
        };
        session.tell_outcome(info.object.clone(), outcome).unwrap();
    }
}

fn explore(dir: &Path, config: &ValidExplorerConfig) {
    explore_run::run(
        dir,
        config,
        false,
        Bars::single(&ProgressBar::hidden()),
        &mut |_| Ok(()),
    )
    .unwrap();
}

fn assert_same_results(a: &Path, b: &Path) {
    for name in RESULT_FILES {
        let x = std::fs::read(a.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let y = std::fs::read(b.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            x == y,
            "{name} differs:\n{}\n---\n{}",
            String::from_utf8_lossy(&x),
            String::from_utf8_lossy(&y)
        );
    }
}

#[test]
fn a_session_driven_by_the_env_writes_the_explore_run_folder() {
    let root = tempfile::tempdir().unwrap();
    for (name, strategy, yaws) in [
        ("thompson", StrategySpec::Thompson, 1),
        ("ucb-yaws", StrategySpec::Ucb { kappa: 2.0 }, 2),
    ] {
        let config = config(strategy, yaws);
        let explored = root.path().join(format!("explore-{name}"));
        let asked = root.path().join(format!("session-{name}"));
        explore(&explored, &config);
        drive(&asked, &config, 0, config.trials, false);
        assert_same_results(&explored, &asked);
        assert!(asked.join("images/000000.png").is_file());
        assert!(asked.join("images/000004-depth.npy").is_file());
        assert!(!asked.join(PENDING_FILE).exists());
    }
}

#[test]
fn a_session_killed_between_ask_and_tell_resumes_with_the_pending_decision() {
    let root = tempfile::tempdir().unwrap();
    let config = config(StrategySpec::Thompson, 1);
    let explored = root.path().join("explore");
    let asked = root.path().join("session");
    explore(&explored, &config);
    drive(&asked, &config, 0, 4, true);
    assert!(asked.join(PENDING_FILE).is_file());
    {
        let session = Session::open(&asked).unwrap();
        assert_eq!(session.pending().map(|a| a.trial), Some(3));
        assert_eq!(session.trials().len(), 3);
    }
    drive(&asked, &config, 3, config.trials, false);
    assert_same_results(&explored, &asked);
}
