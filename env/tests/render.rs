//! The camera: every object is visible and saturated against the grey table; images are seeded.

mod common;

use afford_env::{EnvConfig, GraspEnv, catalogue};
use common::{env_of, saturation};

#[test]
fn every_object_renders_saturated_against_the_table() {
    for spec in catalogue().unwrap() {
        let mut env = env_of(&spec.name);
        let (obs, info) = env.reset(Some(3));
        assert_eq!(info.object, spec.name);
        let n = (obs.width * obs.height) as usize;
        let (mut object_sat, mut object_px, mut table_sat, mut table_px) = (0.0, 0, 0.0, 0);
        for i in 0..n {
            let s = saturation(&obs.rgb[3 * i..3 * i + 3]);
            if obs.mask[i] != 0 {
                object_sat += s;
                object_px += 1;
                assert!(
                    obs.depth[i].is_finite() && obs.depth[i] > 0.1,
                    "{}",
                    spec.name
                );
            } else if obs.depth[i].is_finite() {
                table_sat += s;
                table_px += 1;
            }
        }
        assert!(object_px > 100, "{}: {object_px} mask pixels", spec.name);
        let (object_sat, table_sat) = (object_sat / object_px as f64, table_sat / table_px as f64);
        assert!(
            object_sat > table_sat + 0.4,
            "{}: saturation {object_sat} vs table {table_sat}",
            spec.name
        );
    }
}

#[test]
fn images_are_seeded() {
    let mut env = GraspEnv::new(EnvConfig::default()).unwrap();
    let a = env.reset(Some(11)).0.clone();
    let b = env.reset(Some(12)).0.clone();
    let (c, _) = env.reset(Some(11));
    assert_eq!(*c, a);
    assert_ne!(a.rgb, b.rgb);
    let mut other = GraspEnv::new(EnvConfig::default()).unwrap();
    assert_eq!(*other.reset(Some(11)).0, a);
}

#[test]
fn shadows_darken_the_table() {
    let mut env = env_of("tea_box_1");
    let (obs, _) = env.reset(Some(0));
    let table: Vec<u8> = (0..obs.mask.len())
        .filter(|i| obs.mask[*i] == 0 && obs.depth[*i].is_finite())
        .map(|i| obs.rgb[3 * i])
        .collect();
    let lit = *table.iter().max().unwrap();
    let dark = table.iter().filter(|g| **g < lit - 20).count();
    assert!(dark > 30, "{dark} shadowed table pixels");
}

#[test]
fn depth_agrees_with_the_camera_model() {
    let mut env = env_of("mug");
    env.reset(Some(2));
    let obs = env.observation();
    for (u, v) in [(10u32, 100u32), (80, 60), (150, 20)] {
        let i = (v * obs.width + u) as usize;
        let Some(point) = env.point_at([u, v]) else {
            continue;
        };
        let c = &obs.camera;
        let d: Vec<f64> = (0..3).map(|k| point[k] - c.position[k]).collect();
        let z: f64 = (0..3).map(|k| c.rotation[k][2] * d[k]).sum();
        assert!(
            (z - obs.depth[i] as f64).abs() < 1e-4,
            "{z} vs {}",
            obs.depth[i]
        );
        let uv = c.project(point).unwrap();
        assert!((uv[0] - (u as f64 + 0.5)).abs() < 1e-3 && (uv[1] - (v as f64 + 0.5)).abs() < 1e-3);
    }
}
