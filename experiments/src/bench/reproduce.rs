//! The `reproduce` section of `afford bench`: the wall time of the default `afford reproduce`.

use super::Figure;
use crate::reproduce::config::ReproduceConfig;
use std::time::Instant;

/// Runs the default reproduction once in a temporary folder and reports its wall time.
pub fn run() -> anyhow::Result<Vec<Figure>> {
    let dir = std::env::temp_dir().join(format!("afford-bench-reproduce-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let start = Instant::now();
    let config = ReproduceConfig::default().validate()?;
    let result = crate::reproduce::run(&config, &dir, false, false);
    let wall = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    result?;
    Ok(vec![Figure::new(
        "reproduce.wall_s",
        wall,
        "s",
        Some("<= 120"),
    )])
}
