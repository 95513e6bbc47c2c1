//! N grasp worlds stepped in parallel in Rust (`afford_env::VecEnv`, rayon) for the Gymnasium
//! vector environment `afford.vector.GraspVectorEnv`.
//!
//! Every step is a grasp, so every step ends an episode: with Gymnasium's `SAME_STEP`
//! autoreset, each world grasps, then draws its next scene from its own stream, all in one
//! parallel call with the GIL released, which also makes every returned array (copies,
//! depth bound, candidate mask) in parallel, so that only the wrapping into NumPy and the info
//! dicts hold the GIL; `step` returns the grasped scene (the final observation) and the next
//! one. World i reset with seed `s + i` and stepped so is the single
//! environment reset with that seed and then with `reset()` after every grasp.

use afford_env::{Action, GraspEnv, Info, Observation, Step, VecEnv};
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::env::{Keys, Prepared, Returned, env_config};
use crate::errors::{ToPy, error};

/// One world's step: the reward, the grasped scene with the step's info, the next scene with
/// its reset info.
type Grasped<'py> = (f64, Returned<'py>, Returned<'py>);

/// The worlds; see the module documentation.
#[pyclass(module = "afford._native", unsendable)]
pub struct NativeVecEnv {
    envs: VecEnv,
}

#[pymethods]
impl NativeVecEnv {
    /// `num_envs` worlds of one configuration (the arguments of `NativeEnv`).
    #[new]
    #[pyo3(signature = (num_envs, config_json=None, config_path=None, objects=None, noise=None, catalogue=None))]
    fn new(
        num_envs: usize,
        config_json: Option<&str>,
        config_path: Option<std::path::PathBuf>,
        objects: Option<Vec<String>>,
        noise: Option<f64>,
        catalogue: Option<std::path::PathBuf>,
    ) -> PyResult<Self> {
        let config = env_config(config_json, config_path, objects, noise, catalogue)?;
        Ok(Self {
            envs: VecEnv::new(config, num_envs).to_py()?,
        })
    }

    /// Resets world i with `seeds[i]` (`None` continues its stream), in parallel.
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Option<u64>>,
    ) -> PyResult<Vec<Returned<'py>>> {
        let envs = &mut self.envs;
        let scenes = py
            .detach(|| -> anyhow::Result<Vec<(Prepared, Info)>> {
                let infos: Vec<Info> = envs.reset(&seeds)?.into_iter().map(|(_, i)| i).collect();
                let prepared = prepared(envs.envs().iter().map(GraspEnv::observation))?;
                Ok(prepared.into_iter().zip(infos).collect())
            })
            .to_py()?;
        scenes
            .into_iter()
            .map(|(scene, info)| scene.returned(py, &info, Keys::Scene))
            .collect()
    }

    /// World i grasps at `grasps[i] = (u, v, yaw)` (radians) and draws its next scene, all in
    /// parallel; per world: the reward, the grasped scene with the step's info, and the next
    /// scene with its reset info.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        grasps: Vec<(u32, u32, f64)>,
    ) -> PyResult<Vec<Grasped<'py>>> {
        let n = self.envs.len();
        if grasps.len() != n {
            return Err(error(format!("{} actions for {n} envs", grasps.len())));
        }
        let actions: Vec<Action> = grasps
            .iter()
            .map(|&(u, v, yaw)| Action::turned([u, v], yaw))
            .collect();
        let envs = self.envs.envs_mut();
        // Per world, one task: the grasp, its scene's arrays, the next reset and its arrays;
        // no barrier between a world's step and its reset. One world per task (not rayon's
        // default chunks) lets a core that comes free take any world left, so with more
        // worlds than cores the call waits only for its last grasp.
        let worlds = py
            .detach(
                || -> anyhow::Result<Vec<(Step, Prepared, Prepared, Info)>> {
                    envs.par_iter_mut()
                        .zip(actions.par_iter())
                        .with_max_len(1)
                        .map(|(env, action)| {
                            let step = env.step(action)?;
                            let grasped = Prepared::new(env.observation())?;
                            let (observation, info) = env.reset(None);
                            let next = Prepared::new(observation)?;
                            Ok((step, grasped, next, info))
                        })
                        .collect()
                },
            )
            .to_py()?;
        worlds
            .into_iter()
            .map(|(step, last, scene, info)| {
                Ok((
                    step.reward,
                    last.returned(py, &step.info, Keys::Grasp)?,
                    scene.returned(py, &info, Keys::Scene)?,
                ))
            })
            .collect()
    }
}

/// The arrays of every observation, made in parallel (the GIL released by the caller).
fn prepared<'a>(
    observations: impl Iterator<Item = &'a Observation>,
) -> anyhow::Result<Vec<Prepared>> {
    let observations: Vec<&Observation> = observations.collect();
    observations.into_par_iter().map(Prepared::new).collect()
}
