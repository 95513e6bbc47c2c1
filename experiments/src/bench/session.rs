//! The `session` section of `afford bench`: an ask/tell session on the default 160x120
//! scene (its RGB, depth, camera and mask), in a temporary folder: an ask (the descriptors of
//! every candidate, the posterior, the choice, the images stored) with K = 1 and K = 8 hand
//! orientations, and a tell between refits (the update and the results written).

use afford_agent::acquisition::StrategySpec;
use afford_agent::{ExplorerConfig, SceneImage};
use afford_env::{EnvConfig, GraspEnv};
use anyhow::{Result, anyhow};
use std::time::Instant;

use super::Figure;
use crate::session::Session;

/// Timed ask/tell pairs per figure (the median is reported).
const REPS: usize = 15;

/// Measures the session figures.
pub fn run() -> Result<Vec<Figure>> {
    let mut env = GraspEnv::new(EnvConfig::default()).map_err(|e| anyhow!("{e}"))?;
    let (obs, _) = env.reset(Some(0));
    let image = SceneImage {
        width: obs.width,
        height: obs.height,
        rgb: obs.rgb.clone(),
        depth: Some((obs.depth.clone(), obs.camera.clone())),
        mask: Some(obs.mask.iter().map(|&id| id != 0).collect()),
    };
    let (ask_1, tell_1) = ask_tell_ms(&image, 1)?;
    let (ask_8, _) = ask_tell_ms(&image, 8)?;
    Ok(vec![
        Figure::new("session.ask_ms_160x120", ask_1, "ms", Some("<= 15")),
        Figure::new("session.ask_ms_160x120_k8", ask_8, "ms", Some("<= 40")),
        Figure::new("session.tell_ms", tell_1, "ms", Some("<= 5")),
    ])
}

/// The median milliseconds of an ask and of a tell with `yaws` orientations, no refit due.
fn ask_tell_ms(image: &SceneImage, yaws: u32) -> Result<(f64, f64)> {
    let mut config = ExplorerConfig::new(StrategySpec::Thompson);
    config.trials = REPS + 1;
    config.refit.first = 1_000;
    config.candidates.yaws = yaws;
    let config = config.validate()?;
    let dir = std::env::temp_dir().join(format!(
        "afford-bench-session-{}-{yaws}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let mut session = Session::create(&dir, &config)?;
    // The first ask builds the explorer (the first scene's standardisation): not timed.
    session.ask(image.clone())?;
    session.tell(false, None)?;
    let (mut asks, mut tells) = (Vec::new(), Vec::new());
    for trial in 0..REPS {
        let start = Instant::now();
        session.ask(image.clone())?;
        asks.push(start.elapsed().as_secs_f64() * 1e3);
        let start = Instant::now();
        session.tell(trial % 2 == 0, None)?;
        tells.push(start.elapsed().as_secs_f64() * 1e3);
    }
    drop(session);
    let _ = std::fs::remove_dir_all(&dir);
    Ok((median(asks), median(tells)))
}

/// The median of `values`.
fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}
