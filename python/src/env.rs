//! The grasp world for Python: `NativeEnv`, one `afford_env::GraspEnv` behind the calls that
//! the Gymnasium class `afford.GraspEnv` (python/afford/env.py) makes.
//!
//! Why the split: Gymnasium's spaces, seeding and checker are Python objects, so the gym
//! contract is kept in Python, and this side only turns the Rust observation into NumPy arrays
//! (the one copy each array needs) and runs the grasps with the GIL released.
//!
//! `reset(object=name)` shows a scene of that object alone, the scene `afford render --object
//! name --seed s` draws: a world of the same configuration with `objects = [name]`, kept per
//! name so that its reset stream continues.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use afford_agent::CandidateParams;
use afford_env::{Action, Catalogue, EnvConfig, GraspEnv, Info, Observation};
use afford_learner::features::saturation;
use numpy::ndarray::{Array2, Array3, Array4};
use numpy::{IntoPyArray, PyArray2, PyArray3, PyArray4};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::ToPy;

/// The far bound of the depth observation, metres: a ray that meets nothing (the background
/// beyond the table) reads this value, and so does anything farther (nothing in a world whose
/// camera is within a few metres of the table). Gymnasium's checker warns about an infinite
/// bound, hence a finite one.
pub const DEPTH_FAR: f32 = 10.0;

/// The world's configuration from a JSON text (a Python dict) or an `ENV.toml` path, then the
/// keyword overrides (a `catalogue` file made absolute against the working directory), checked
/// once.
pub fn env_config(
    config_json: Option<&str>,
    config_path: Option<PathBuf>,
    objects: Option<Vec<String>>,
    noise: Option<f64>,
    catalogue: Option<PathBuf>,
) -> PyResult<EnvConfig> {
    let mut config = match (config_json, config_path) {
        (Some(json), _) => serde_json::from_str::<EnvConfig>(json)
            .map_err(|e| crate::errors::error(format!("config: {e}")))?,
        (None, Some(path)) => afford_experiments::env_config::load_env_config(&path).to_py()?,
        (None, None) => EnvConfig::default(),
    };
    if let Some(noise) = noise {
        config.noise = noise;
    }
    if let Some(catalogue) = catalogue {
        config.catalogue = Some(catalogue);
    }
    // A dict's relative catalogue path is relative to the working directory.
    config.resolve_paths(std::path::Path::new(""));
    if let Some(objects) = objects {
        config.objects = expand_set_labels(objects, config.catalogue.as_deref())?;
    }
    config.check().to_py()?;
    Ok(config)
}

/// `objects` with each set label of the catalogue in use (`train`, `test`, or a user
/// catalogue's own) replaced by its members in catalogue order, as `afford explore --objects`
/// reads a label; names stay as they are (the configuration's check refuses unknown ones).
fn expand_set_labels(objects: Vec<String>, catalogue: Option<&Path>) -> PyResult<Vec<String>> {
    let catalogue = Catalogue::resolve(catalogue).to_py()?;
    Ok(objects
        .into_iter()
        .flat_map(|name| {
            let members = catalogue.set_members(&name);
            if members.is_empty() {
                vec![name]
            } else {
                members
            }
        })
        .collect())
}

/// One grasp world; see the module documentation.
#[pyclass(module = "afford._native", unsendable)]
pub struct NativeEnv {
    config: EnvConfig,
    main: GraspEnv,
    /// Worlds of one object each, for `reset(object=...)`.
    single: HashMap<String, GraspEnv>,
    /// The key of `single` showing the current scene, or `None` for `main`.
    active: Option<String>,
}

impl NativeEnv {
    /// The world showing the current scene.
    fn current(&self) -> &GraspEnv {
        match self.active.as_ref().and_then(|name| self.single.get(name)) {
            Some(env) => env,
            None => &self.main,
        }
    }

    /// The world showing the current scene, mutably.
    fn current_mut(&mut self) -> &mut GraspEnv {
        match self
            .active
            .as_ref()
            .and_then(|name| self.single.get_mut(name))
        {
            Some(env) => env,
            None => &mut self.main,
        }
    }
}

/// The arrays of an observation: RGB, depth, mask.
pub type Images<'py> = (
    Bound<'py, PyArray3<u8>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<u8>>,
);

/// An observation's arrays made ready without the GIL (so the vector env makes them in
/// parallel): RGB (H, W, 3), depth (H, W) with misses at [`DEPTH_FAR`], mask (H, W), and the
/// agent's candidate pixels (the default candidate rule: saturation above 0.25 on a stride-2
/// grid) as an (H, W) bool mask. Each vector moves into its NumPy array without a copy.
pub struct Prepared {
    rgb: Array3<u8>,
    depth: Array2<f32>,
    mask: Array2<u8>,
    action_mask: Array2<bool>,
}

impl Prepared {
    /// The arrays of `obs`.
    pub fn new(obs: &Observation) -> anyhow::Result<Self> {
        let (w, h) = (obs.width, obs.height);
        let shape = (h as usize, w as usize);
        let depth: Vec<f32> = obs.depth.iter().map(|d| d.min(DEPTH_FAR)).collect();
        let sat = saturation(&obs.rgb, w as usize, h as usize)?;
        let mut action_mask = Array2::from_elem(shape, false);
        for [u, v] in CandidateParams::default().select(&sat, None, w, h)? {
            action_mask[(v as usize, u as usize)] = true;
        }
        Ok(Self {
            rgb: Array3::from_shape_vec((shape.0, shape.1, 3), obs.rgb.clone())?,
            depth: Array2::from_shape_vec(shape, depth)?,
            mask: Array2::from_shape_vec(shape, obs.mask.clone())?,
            action_mask,
        })
    }

    /// The observation's three arrays for Python.
    fn images(self, py: Python<'_>) -> Images<'_> {
        (
            self.rgb.into_pyarray(py),
            self.depth.into_pyarray(py),
            self.mask.into_pyarray(py),
        )
    }

    /// What a reset or a step returns to Python, with `info`'s `keys`.
    pub fn returned<'py>(
        self,
        py: Python<'py>,
        info: &Info,
        keys: Keys,
    ) -> PyResult<Returned<'py>> {
        let Self {
            rgb,
            depth,
            mask,
            action_mask,
        } = self;
        Ok((
            rgb.into_pyarray(py),
            depth.into_pyarray(py),
            mask.into_pyarray(py),
            action_mask.into_pyarray(py),
            info_dict(py, info, keys)?,
        ))
    }
}

/// Which of an `Info`'s keys a dict carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keys {
    /// A reset's: the scene's keys alone (a reset has made no grasp, so its grasp fields hold
    /// placeholders that Gymnasium's conventions leave out).
    Scene,
    /// A step's: the scene's keys and the grasp's.
    Grasp,
}

/// An `Info` as a Python dict: the scene's `object`, `rest`, `scene_seed` and in a randomised
/// world `randomization` (the scene's drawn values by key: numbers, the table's colour an
/// `(r, g, b)` tuple); with [`Keys::Grasp`] also `success`, `reason`, `pixel`,
/// `actual_pixel`, `actual_point`, `lift`, `steps`, `yaw` (the hand's, radians; pixels as
/// `(u, v)` tuples or `None`).
pub fn info_dict<'py>(py: Python<'py>, info: &Info, keys: Keys) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    if keys == Keys::Grasp {
        dict.set_item("success", info.success)?;
        let reason = serde_json::to_value(info.reason)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        dict.set_item("reason", reason)?;
        dict.set_item("pixel", info.pixel.map(|[u, v]| (u, v)))?;
        dict.set_item("actual_pixel", info.actual_pixel.map(|[u, v]| (u, v)))?;
        dict.set_item("actual_point", info.actual_point.map(|[x, y, z]| (x, y, z)))?;
        dict.set_item("lift", info.lift)?;
        dict.set_item("steps", info.steps)?;
        dict.set_item("yaw", info.yaw)?;
    }
    dict.set_item("object", &info.object)?;
    dict.set_item("rest", &info.rest)?;
    dict.set_item("scene_seed", info.scene_seed)?;
    if let Some(drawn) = &info.randomization {
        let values = PyDict::new(py);
        if let Ok(serde_json::Value::Object(map)) = serde_json::to_value(drawn) {
            for (key, value) in map {
                match value {
                    serde_json::Value::Array(items) => {
                        let items: Vec<u64> = items.iter().filter_map(|v| v.as_u64()).collect();
                        values.set_item(key, pyo3::types::PyTuple::new(py, items)?)?
                    }
                    other => values.set_item(key, other.as_f64())?,
                }
            }
        }
        dict.set_item("randomization", values)?;
    }
    Ok(dict)
}

/// The arrays and info of a reset or a step: `(rgb, depth, mask, action_mask, info)`.
pub type Returned<'py> = (
    Bound<'py, PyArray3<u8>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<u8>>,
    Bound<'py, PyArray2<bool>>,
    Bound<'py, PyDict>,
);

/// What a reset or a step of `obs` returns to Python, with `info`'s `keys`.
pub fn returned<'py>(
    py: Python<'py>,
    obs: &Observation,
    info: &Info,
    keys: Keys,
) -> PyResult<Returned<'py>> {
    Prepared::new(obs).to_py()?.returned(py, info, keys)
}

/// A step's reward, scene and info, and with `record_frames` the (T, H, W, 3) frames.
type Stepped<'py> = (f64, Returned<'py>, Option<Bound<'py, PyArray4<u8>>>);

/// Physics steps between two recorded frames: `afford grasp --frames`'s spacing.
const FRAME_EVERY: usize = 4;

#[pymethods]
impl NativeEnv {
    /// A world from a config (`config_json`, a JSON object of ENV.toml's keys, or
    /// `config_path`, an ENV.toml file), with `objects`, `noise` and `catalogue` (a catalogue
    /// file laid over the built-in one) overriding it.
    #[new]
    #[pyo3(signature = (config_json=None, config_path=None, objects=None, noise=None, catalogue=None))]
    fn new(
        config_json: Option<&str>,
        config_path: Option<PathBuf>,
        objects: Option<Vec<String>>,
        noise: Option<f64>,
        catalogue: Option<PathBuf>,
    ) -> PyResult<Self> {
        let config = env_config(config_json, config_path, objects, noise, catalogue)?;
        let main = GraspEnv::new(config.clone()).to_py()?;
        Ok(Self {
            config,
            main,
            single: HashMap::new(),
            active: None,
        })
    }

    /// Image width, pixels.
    #[getter]
    fn width(&self) -> u32 {
        self.main.action_space().width
    }

    /// Image height, pixels.
    #[getter]
    fn height(&self) -> u32 {
        self.main.action_space().height
    }

    /// The configuration as JSON (every key of ENV.toml).
    fn config_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.config).map_err(|e| crate::errors::error(e.to_string()))
    }

    /// A new scene from `seed` (or the current stream), of `object` alone when given.
    #[pyo3(signature = (seed=None, object=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        object: Option<String>,
    ) -> PyResult<Returned<'py>> {
        if let Some(name) = &object
            && !self.single.contains_key(name)
        {
            let mut config = self.config.clone();
            config.objects = vec![name.clone()];
            let env = GraspEnv::new(config).to_py()?;
            self.single.insert(name.clone(), env);
        }
        self.active = object;
        let env = self.current_mut();
        let info = py.detach(|| env.reset(seed).1);
        returned(py, self.current().observation(), &info, Keys::Scene)
    }

    /// One grasp at pixel `(u, v)` of the current scene with the hand turned by `yaw` radians
    /// (in [0, π)), the GIL released; with `record_frames`, also the (T, H, W, 3) frames
    /// `afford grasp --frames` writes.
    #[pyo3(signature = (u, v, record_frames=false, yaw=0.0))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        u: u32,
        v: u32,
        record_frames: bool,
        yaw: f64,
    ) -> PyResult<Stepped<'py>> {
        let action = Action::turned([u, v], yaw);
        let env = self.current_mut();
        let (step, frames) = py
            .detach(|| {
                if record_frames {
                    env.step_with_frames(&action, FRAME_EVERY)
                        .map(|(s, f)| (s, Some(f)))
                } else {
                    env.step(&action).map(|s| (s, None))
                }
            })
            .to_py()?;
        let frames = match frames {
            Some(frames) => {
                let (h, w) = (self.height() as usize, self.width() as usize);
                let bytes: Vec<u8> = frames.into_iter().flat_map(|f| f.rgb).collect();
                let t = bytes.len() / (h * w * 3).max(1);
                let array = Array4::from_shape_vec((t, h, w, 3), bytes)
                    .map_err(|e| crate::errors::error(e.to_string()))?;
                Some(array.into_pyarray(py))
            }
            None => None,
        };
        let obs = self.current().observation();
        Ok((
            step.reward,
            returned(py, obs, &step.info, Keys::Grasp)?,
            frames,
        ))
    }

    /// The current scene's camera as JSON (what `afford render --camera` writes).
    fn camera_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.current().observation().camera)
            .map_err(|e| crate::errors::error(e.to_string()))
    }

    /// The current scene's camera image, (H, W, 3) uint8.
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let prepared = Prepared::new(self.current().observation()).to_py()?;
        Ok(prepared.images(py).0)
    }
}
