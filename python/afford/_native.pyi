"""Type stubs of the native module ``afford._native`` (python/src/*.rs); use the package's
Python layer (``afford.GraspEnv``, ``afford.features``, ``afford.SmoothedBeta``,
``afford.explore``), which checks types and shapes before calling in."""

from os import PathLike
from typing import Any, Callable

import numpy as np
import numpy.typing as npt

DEPTH_FAR: float
NUM_FEATURES: int

class Error(ValueError):
    """Bad input: the CLI's one-line message."""

class ConfigError(Error):
    """A bad option or configuration value."""

class FileError(Error, OSError):
    """A file that cannot be read or written."""

class ExploreError(Error):
    """A run stopped by a failing Python strategy or model."""
    trial: int
    trials: list[dict[str, Any]]

class NativeEnv:
    width: int
    height: int
    def __init__(
        self,
        config_json: str | None = None,
        config_path: str | PathLike[str] | None = None,
        objects: list[str] | None = None,
        noise: float | None = None,
        catalogue: str | PathLike[str] | None = None,
    ) -> None: ...
    def config_json(self) -> str: ...
    def reset(
        self, seed: int | None = None, object: str | None = None
    ) -> tuple[
        npt.NDArray[np.uint8],
        npt.NDArray[np.float32],
        npt.NDArray[np.uint8],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]: ...
    def step(
        self, u: int, v: int, record_frames: bool = False, yaw: float = 0.0
    ) -> tuple[
        float,
        tuple[
            npt.NDArray[np.uint8],
            npt.NDArray[np.float32],
            npt.NDArray[np.uint8],
            npt.NDArray[np.bool_],
            dict[str, Any],
        ],
        npt.NDArray[np.uint8] | None,
    ]: ...
    def camera_json(self) -> str: ...
    def render(self) -> npt.NDArray[np.uint8]: ...

def feature_names(channels: str = "saturation") -> list[str]: ...
def bank(
    rgb: npt.NDArray[np.uint8],
    channels: str = "saturation",
    depth: npt.NDArray[np.float32] | None = None,
    camera_json: str | None = None,
) -> npt.NDArray[np.float32]: ...
def describe(
    rgb: npt.NDArray[np.uint8],
    pixels: npt.NDArray[np.int64],
    channels: str = "saturation",
    depth: npt.NDArray[np.float32] | None = None,
    camera_json: str | None = None,
) -> npt.NDArray[np.float64]: ...

_Posterior = tuple[
    npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]
]

class NativeSmoothedBeta:
    weights: npt.NDArray[np.float64]
    active_features: list[int]
    prior: tuple[float, float]
    channels: list[str] | None
    n: int
    def __init__(self, alpha: float = 1.0, beta: float = 1.0, channels: str | None = None) -> None: ...
    def fit(
        self,
        x: npt.NDArray[np.float64],
        successes: npt.NDArray[np.float64],
        failures: npt.NDArray[np.float64],
        restarts: int = 5,
        seed: int = 0,
        standardize: bool = False,
        max_iter: int | None = None,
    ) -> dict[str, Any]: ...
    def posterior(self, x: npt.NDArray[np.float64]) -> _Posterior: ...
    def add(self, x: npt.NDArray[np.float64], s: float, u: float) -> None: ...
    def save(self, path: str | PathLike[str]) -> None: ...
    @staticmethod
    def load(path: str | PathLike[str]) -> NativeSmoothedBeta: ...

class NativeBayesLogistic:
    prior_precision: float
    active_features: list[int]
    channels: list[str] | None
    n: int
    @staticmethod
    def fit(
        x: npt.NDArray[np.float64],
        successes: npt.NDArray[np.float64],
        failures: npt.NDArray[np.float64],
        prior_precision: float | None = None,
        channels: str | None = None,
    ) -> NativeBayesLogistic: ...
    def posterior(self, x: npt.NDArray[np.float64]) -> _Posterior: ...
    def add(self, x: npt.NDArray[np.float64], s: float, u: float) -> None: ...
    def save(self, path: str | PathLike[str]) -> None: ...
    @staticmethod
    def load(path: str | PathLike[str]) -> NativeBayesLogistic: ...
    @staticmethod
    def family(path: str | PathLike[str]) -> str: ...

class ExploreOptions:
    """The study library's ``ExploreOptions``: ``afford explore``'s flags, typed; ``None`` (or
    ``False``) leaves the config file's value or the default."""
    def __init__(
        self,
        *,
        strategy: str | None = None,
        trials: int | None = None,
        seed: int | None = None,
        objects: str | None = None,
        catalogue: str | PathLike[str] | None = None,
        kappa: float | None = None,
        epsilon: float | None = None,
        noise_aware: bool = False,
        batch: int | None = None,
        noise: float | None = None,
        stride: int | None = None,
        yaws: int | None = None,
        use_mask: bool = False,
        channels: str | None = None,
        model: str | None = None,
        config: str | PathLike[str] | None = None,
    ) -> None: ...
    def config_toml(self) -> str: ...

class NativeExplorer:
    def __init__(
        self, options: ExploreOptions, strategy: Callable[..., int] | None = None, model: Any = None
    ) -> None: ...
    def step(self) -> str: ...
    def is_done(self) -> bool: ...
    def trials(self) -> int: ...
    def total_trials(self) -> int: ...
    def finish(self) -> None: ...
    def model(self) -> NativeSmoothedBeta | NativeBayesLogistic: ...

def explore_folder(
    options: ExploreOptions,
    out: str | PathLike[str],
    resume: bool = False,
    strategy: Callable[..., int] | None = None,
    callable_name: str | None = None,
    progress: Callable[[str], object] | None = None,
) -> str: ...
class CompareOptions:
    """The study library's ``CompareOptions``: the configuration (a dict's JSON, a TOML path,
    or neither: the default), ``afford compare``'s overriding flags, the folder, the cache
    (default ``runs/.cache``), the worker threads (1 to 256, default the cores) and resume."""
    def __init__(
        self,
        *,
        config_json: str | None = None,
        config_path: str | PathLike[str] | None = None,
        seeds: int | None = None,
        base_seed: int | None = None,
        trials: int | None = None,
        catalogue: str | PathLike[str] | None = None,
        out: str | PathLike[str] | None = None,
        cache: str | PathLike[str] | None = None,
        jobs: int | None = None,
        resume: bool = False,
    ) -> None: ...

def compare(
    options: CompareOptions,
    strategies: list[tuple[str, str, Callable[..., int]]] = ...,
    progress: Callable[[str], object] | None = None,
) -> str: ...

def run_cli(args: list[str]) -> int: ...
def objects_json(catalogue: str | PathLike[str] | None = None) -> str: ...
def default_config(command: str) -> str: ...
def truth_json(
    object: str,
    pixel: tuple[int, int],
    yaw: float = 0.0,
    samples: int = 64,
    seed: int = 0,
    noise: float | None = None,
    catalogue: str | PathLike[str] | None = None,
) -> str: ...

class SweepPlan:
    config: str
    units: list[tuple[str, int]]
    batteries: list[tuple[int, int, str, str, int]]
    files: list[str]
    python: list[str]
    def __init__(self, config_json: str | None = None, config_path: str | PathLike[str] | None = None) -> None: ...
    def file_bytes(self) -> list[tuple[str, bytes]]: ...
    def cached(self, cache: str | PathLike[str], world: int, index: int) -> bytes | None: ...

class SweepFolder:
    def __init__(self, plan: SweepPlan, out: str | PathLike[str], resume: bool = False) -> None: ...
    def finished(self) -> list[str]: ...
    def store(self, id: str, files: list[tuple[str, bytes]]) -> None: ...
    def finish(self, batteries: list[bytes], cache: str | PathLike[str], jobs: int) -> str: ...

def sweep_battery_scenes(config: str, world: int, index: int, scenes: list[int], threads: int, files: list[tuple[str, bytes]] = ...) -> bytes: ...
def sweep_battery(config: str, world: int, index: int, parts: list[bytes], files: list[tuple[str, bytes]] = ...) -> bytes: ...
def sweep_unit(config: str, id: str, batteries: list[bytes], threads: int, strategies: list[Any] = ..., files: list[tuple[str, bytes]] = ...) -> list[tuple[str, bytes]]: ...

class NativeVecEnv:
    def __init__(
        self,
        num_envs: int,
        config_json: str | None = None,
        config_path: str | PathLike[str] | None = None,
        objects: list[str] | None = None,
        noise: float | None = None,
        catalogue: str | PathLike[str] | None = None,
    ) -> None: ...
    def reset(self, seeds: list[int | None]) -> list[tuple[Any, ...]]: ...
    def step(self, grasps: list[tuple[int, int, float]]) -> list[tuple[float, tuple[Any, ...], tuple[Any, ...]]]: ...

def decision_seconds(
    strategy: Callable[..., int], candidates: int = 1000, decisions: int = 1000
) -> tuple[float, float]: ...

PROGRESS_EVERY: float
def progress_line(what: str, unit: str, done: int, total: int, elapsed: float) -> str: ...

class NativeSession:
    def __init__(
        self,
        out: str | PathLike[str],
        resume: bool = False,
        strategy: str | None = None,
        seed: int | None = None,
        trials: int | None = None,
        yaws: int | None = None,
        stride: int | None = None,
        noise: float | None = None,
        noise_aware: bool = False,
        use_mask: bool = False,
        kappa: float | None = None,
        epsilon: float | None = None,
        model: str | None = None,
        channels: str | None = None,
        config: str | PathLike[str] | None = None,
    ) -> None: ...
    def ask(
        self,
        rgb: npt.NDArray[np.uint8],
        depth: npt.NDArray[np.float32] | None = None,
        camera_json: str | None = None,
        mask: npt.NDArray[np.bool_] | None = None,
    ) -> tuple[str, npt.NDArray[np.float64]]: ...
    def tell(
        self,
        success: int,
        reason: str | None = None,
        object: str | None = None,
        actual_pixel: tuple[int, int] | None = None,
        lift: float | None = None,
        randomization_json: str | None = None,
    ) -> str: ...
    def pending(self) -> str | None: ...
    def told(self) -> int: ...
    def total_trials(self) -> int: ...
    def is_done(self) -> bool: ...
    def seed(self) -> int: ...
    def config_toml(self) -> str: ...
    def env_config_json(self) -> str: ...
    def warnings(self) -> list[str]: ...
    def dir(self) -> str: ...

def read_rgb(path: str | PathLike[str]) -> npt.NDArray[np.uint8]: ...
def read_mask(path: str | PathLike[str], width: int, height: int) -> npt.NDArray[np.bool_]: ...
def scene_seed(seed: int, trial: int) -> int: ...

def grasp_log(
    log: str | PathLike[str], images: str | PathLike[str], channels: str = "saturation"
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
