//! N grasp worlds stepped in parallel in Rust (`afford_env::VecEnv`, rayon) for the Gymnasium
//! vector environment `afford.vector.GraspVectorEnv`.
//!
//! Every step is a grasp, so every step ends an episode: with Gymnasium's `SAME_STEP`
//! autoreset, each world grasps, then draws its next scene from its own stream, all in one
//! parallel call with the GIL released; `step` returns the grasped scene (the final
//! observation) and the next one. World i reset with seed `s + i` and stepped so is the single
//! environment reset with that seed and then with `reset()` after every grasp.

use afford_env::{Action, Observation, VecEnv};
use pyo3::prelude::*;

use crate::env::{Returned, env_config, returned};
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
        let infos = py
            .detach(|| {
                envs.reset(&seeds)
                    .map(|all| all.into_iter().map(|(_, info)| info).collect::<Vec<_>>())
            })
            .to_py()?;
        self.envs
            .envs()
            .iter()
            .zip(&infos)
            .map(|(env, info)| returned(py, env.observation(), info))
            .collect()
    }

    /// World i grasps at `pixels[i]` and draws its next scene, all in parallel; per world:
    /// the reward, the grasped scene with the step's info, and the next scene with its reset
    /// info.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        pixels: Vec<(u32, u32)>,
    ) -> PyResult<Vec<Grasped<'py>>> {
        let n = self.envs.len();
        if pixels.len() != n {
            return Err(error(format!("{} actions for {n} envs", pixels.len())));
        }
        let actions: Vec<Action> = pixels.iter().map(|&(u, v)| Action::at([u, v])).collect();
        let envs = &mut self.envs;
        let (steps, grasped, infos) = py
            .detach(|| -> Result<_, afford_env::EnvError> {
                let steps = envs.step(&actions)?;
                let grasped: Vec<Observation> = envs
                    .envs()
                    .iter()
                    .map(|e| e.observation().clone())
                    .collect();
                let infos: Vec<_> = envs
                    .reset(&vec![None; n])?
                    .into_iter()
                    .map(|(_, info)| info)
                    .collect();
                Ok((steps, grasped, infos))
            })
            .to_py()?;
        self.envs
            .envs()
            .iter()
            .zip(steps.iter().zip(&grasped).zip(&infos))
            .map(|(env, ((step, last), info))| {
                Ok((
                    step.reward,
                    returned(py, last, &step.info)?,
                    returned(py, env.observation(), info)?,
                ))
            })
            .collect()
    }
}
