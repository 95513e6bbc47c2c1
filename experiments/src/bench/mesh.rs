//! The mesh figures of the `env` bench section: the built-in mug written as a 5,000-triangle
//! cup mesh (walls 4 mm thick, lathed with 620 sides; generated here, not downloaded), the time
//! of its first load (parse, checks and convex decomposition, cached afterwards) with its
//! number of hulls, then trials and observations per second of a world showing it.

use std::time::Instant;

use afford_env::{
    EnvConfig, Geometry, GraspEnv, MeshGeometry, Normals, find_object, mesh_summary, mug_obj,
};
use anyhow::{Result, anyhow};

use super::Figure;

/// Sides of the lathed cup: 8 triangles per side, plus 36 for the handle.
const SIDES: usize = 620;
/// Wall and floor thickness of the cup, metres.
const WALL: f64 = 0.004;

/// Measures the mesh figures on the current thread.
pub fn run() -> Result<Vec<Figure>> {
    let file = std::env::temp_dir().join(format!("afford-bench-mug-{}.obj", std::process::id()));
    std::fs::write(&file, mug_obj(SIDES, Some(WALL)))?;
    let result = measure(&file);
    let _ = std::fs::remove_file(&file);
    result
}

fn measure(file: &std::path::Path) -> Result<Vec<Figure>> {
    let geometry = MeshGeometry {
        file: file.to_path_buf(),
        scale: 1.0,
        normals: Normals::Smooth,
        decomposition: Default::default(),
    };
    let started = Instant::now();
    let summary = mesh_summary(&geometry).map_err(|e| anyhow!("{e}"))?;
    let decomposition_s = started.elapsed().as_secs_f64();
    let mut spec = find_object("mug").map_err(|e| anyhow!("{e}"))?.clone();
    let mut part = spec.parts[0].clone();
    part.offset = [0.0; 3];
    part.geometry = Geometry::Mesh(geometry);
    spec.parts = vec![part];
    spec.name = "mesh_mug".into();
    let mut env =
        GraspEnv::with_objects(EnvConfig::default(), vec![spec]).map_err(|e| anyhow!("{e}"))?;
    let (trials, observations) = super::env::rates(&mut env)?;
    Ok(vec![
        Figure::new(
            "env.decomposition_s_mesh5k",
            decomposition_s,
            "s",
            Some("<= 2"),
        ),
        Figure::new("env.hulls_mesh5k", summary.hulls as f64, "hulls", None),
        Figure::new(
            "env.triangles_mesh5k",
            summary.triangles as f64,
            "triangles",
            None,
        ),
        Figure::new("env.trials_per_s_mesh5k", trials, "1/s", Some(">= 250")),
        Figure::new(
            "env.observations_per_s_mesh5k_160x120",
            observations,
            "1/s",
            Some(">= 600"),
        ),
    ])
}
