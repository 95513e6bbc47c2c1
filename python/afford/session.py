"""Ask/tell sessions: exploration in a world afford does not own (a robot, another simulator).

The caller shows an image and asks for a grasp; it grasps there itself and tells the outcome::

    session = afford.Session("runs/robot", strategy="thompson", seed=0, trials=200)
    while not session.done:
        rgb = camera.capture()                     # (H, W, 3) uint8, the same size every time
        grasp = session.ask(rgb)                   # grasp.u, grasp.v, grasp.yaw, grasp.mean, …
        session.tell(robot.grasp_at(grasp.u, grasp.v, grasp.yaw))   # 1 if lifted and held

The session is the run folder ``afford session new|ask|tell`` writes (``config.toml``,
``images/``, ``trials.jsonl``, ``train.csv``, ``metrics.csv``, ``model.json``), and its
decisions are ``afford explore``'s: the options are ``afford explore``'s (``yaws=``,
``stride=``, ``noise_aware=``, ``use_mask=``, ``kappa=``, ``epsilon=``, ``noise=``,
``config=``), with ``model=`` (``"smoothed-beta"`` or ``"bayes-logistic"``) and ``channels=``
(``"saturation,depth"``). ``camera=`` (a dict or the JSON file ``afford render --camera``
writes) is the camera of every depth image unless an ``ask`` names its own. A session killed
between ``ask`` and ``tell`` reopens (``resume=True``) with the pending decision in
``pending``. Bad input (an image of another size, a depth without a camera, a second ask, a
tell without an ask, a success other than 0/1) raises ``afford.Error`` and leaves the folder
as it was.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native

ImageLike = npt.ArrayLike | str | os.PathLike


@dataclass(frozen=True)
class Grasp:
    """A decision: the grasp to make at pixel ``(u, v)`` with the hand turned by ``yaw``
    (radians in [0, π)), the posterior there (``mean``, ``var``, ``alpha``, ``beta``), the
    trial it belongs to, and the (m, 3) float64 candidate rows ``(u, v, yaw)`` it was chosen
    from (``index`` among them; empty for a decision reopened from ``pending.json``)."""

    trial: int
    u: int
    v: int
    yaw: float
    mean: float
    var: float
    alpha: float
    beta: float
    index: int
    candidates: np.ndarray

    @staticmethod
    def from_json(text: str, candidates: np.ndarray | None = None) -> "Grasp":
        ask = json.loads(text)
        rows = np.zeros((0, 3)) if candidates is None else candidates
        return Grasp(ask["trial"], ask["u"], ask["v"], ask["yaw"], ask["mean"], ask["var"],
                     ask["alpha"], ask["beta"], ask["index"], rows)


def _camera_json(camera: Any) -> str | None:
    if camera is None:
        return None
    if isinstance(camera, dict):
        return json.dumps(camera)
    if isinstance(camera, (str, os.PathLike)):
        return Path(camera).read_text(encoding="utf-8")
    raise TypeError(f"camera: expected a dict or a JSON file, got {type(camera).__name__}")


def _rgb(rgb: ImageLike) -> np.ndarray:
    if isinstance(rgb, (str, os.PathLike)):
        return _native.read_rgb(os.fspath(rgb))
    array = np.asarray(rgb)
    if array.dtype != np.uint8 or array.ndim != 3:
        raise TypeError(f"rgb: expected an (H, W, 3) uint8 array or a file, got {array.dtype} "
                        f"of shape {array.shape}")
    return array


def _depth(depth: ImageLike | None) -> np.ndarray | None:
    if depth is None:
        return None
    if isinstance(depth, (str, os.PathLike)):
        depth = np.load(os.fspath(depth))
    array = np.asarray(depth)
    if array.ndim != 2 or not np.issubdtype(array.dtype, np.floating):
        raise TypeError(f"depth: expected an (H, W) float array or a .npy file, got {array.dtype} "
                        f"of shape {array.shape}")
    return array.astype(np.float32, copy=False)


def _mask(mask: ImageLike | None, width: int, height: int) -> np.ndarray | None:
    if mask is None:
        return None
    if isinstance(mask, (str, os.PathLike)):
        return _native.read_mask(os.fspath(mask), width, height)
    array = np.asarray(mask)
    if array.ndim != 2:
        raise TypeError(f"mask: expected an (H, W) array or an image file, got shape {array.shape}")
    return array != 0


def _randomization_json(randomization: dict | None) -> str | None:
    if randomization is None:
        return None
    return json.dumps({k: list(v) if isinstance(v, tuple) else v for k, v in randomization.items()})


class Session:
    """An ask/tell session in the folder ``out``; see the module documentation. With
    ``resume=True`` a folder that holds a session reopens with its own options (``config.toml``)
    and the others given here are not used."""

    def __init__(self, out: str | os.PathLike, strategy: str | None = None, seed: int | None = None,
                 trials: int | None = None, *, yaws: int | None = None, stride: int | None = None,
                 noise: float | None = None, noise_aware: bool = False, use_mask: bool = False,
                 kappa: float | None = None, epsilon: float | None = None,
                 model: str | None = None, channels: str | list[str] | None = None,
                 camera: Any = None, resume: bool = False,
                 config: str | os.PathLike | None = None) -> None:
        if isinstance(channels, (list, tuple)):
            channels = ",".join(channels)
        self._camera = _camera_json(camera)
        self._native = _native.NativeSession(
            os.fspath(out), bool(resume), strategy, seed, trials, yaws, stride, noise,
            bool(noise_aware), bool(use_mask), kappa, epsilon, model, channels,
            None if config is None else os.fspath(config))

    @property
    def dir(self) -> Path:
        """The session folder."""
        return Path(self._native.dir())

    @property
    def seed(self) -> int:
        """The session's seed."""
        return self._native.seed()

    @property
    def told(self) -> int:
        """Outcomes told so far."""
        return self._native.told()

    @property
    def trials(self) -> int:
        """Trials the session makes in all."""
        return self._native.total_trials()

    @property
    def done(self) -> bool:
        """Whether every trial has been told."""
        return self._native.is_done()

    @property
    def pending(self) -> Grasp | None:
        """The decision asked for and not yet told (after a resume, the one a kill left)."""
        text = self._native.pending()
        return None if text is None else Grasp.from_json(text)

    @property
    def env_config(self) -> dict:
        """The world's configuration (``ENV.toml``'s keys) of the session's options:
        ``afford.GraspEnv(config=session.env_config)`` is the world ``afford explore`` would
        explore with them."""
        return json.loads(self._native.env_config_json())

    @property
    def warnings(self) -> list[str]:
        """Warnings raised while resuming (a truncated last log line dropped)."""
        return self._native.warnings()

    def scene_seed(self, trial: int | None = None) -> int:
        """The scene seed ``afford explore`` with this seed shows at ``trial`` (default the
        next): ``env.reset(seed=session.scene_seed())`` drives a session with afford's env."""
        return _native.scene_seed(self.seed, self.told if trial is None else int(trial))

    def ask(self, rgb: ImageLike, depth: ImageLike | None = None, mask: ImageLike | None = None,
            camera: Any = None) -> Grasp:
        """The grasp to make on ``rgb`` (an (H, W, 3) uint8 array or an image file), with its
        ``depth`` (metres along the optical axis, (H, W) or a ``.npy``; needs a camera) and its
        object ``mask`` ((H, W), not 0 is object, or an image file)."""
        image = _rgb(rgb)
        height, width = image.shape[:2]
        depth_array = _depth(depth)
        if camera is not None:
            camera_json = _camera_json(camera)
        else:
            camera_json = None if depth_array is None else self._camera
        text, candidates = self._native.ask(image, depth_array, camera_json,
                                            _mask(mask, width, height))
        return Grasp.from_json(text, candidates)

    def tell(self, success: bool | int, reason: str | None = None, *,
             info: dict | None = None) -> dict:
        """The outcome of the pending grasp: ``success`` 1/True if the object was lifted and
        held, else 0/False; ``reason`` one of success, missed, slipped, blocked, invalid (an
        invalid trial is logged and not learned from; default success or missed). ``info``: a
        simulator's full outcome, as afford's env's ``step`` info (``reason``, ``object``,
        ``actual_pixel``, ``lift``, ``randomization``). Returns the trial's record."""
        if isinstance(success, (bool, np.bool_)):
            success = int(success)
        if not isinstance(success, (int, np.integer)):
            raise TypeError(f"success: expected 1/0 or True/False, got {type(success).__name__}")
        if info is None:
            text = self._native.tell(int(success), reason)
        else:
            pixel = info.get("actual_pixel")
            text = self._native.tell(
                int(success), reason if reason is not None else info["reason"],
                info.get("object", ""), None if pixel is None else tuple(int(p) for p in pixel),
                float(info.get("lift", 0.0)), _randomization_json(info.get("randomization")))
        return json.loads(text)
