"""The grasp world as a Gymnasium environment, ``afford/Grasp-v0``.

One episode is one grasp: ``reset`` draws a scene (object, resting pose, light and camera
jitter) from its seed, ``step`` grasps at a pixel and ends the episode. The world is afford's
own (``afford_env::GraspEnv`` in Rust); this class keeps Gymnasium's contract (spaces,
seeding, ``render``) over it.

Observation, a ``Dict``:

* ``rgb``: ``Box(0, 255, (H, W, 3), uint8)``, the camera image;
* ``depth``: ``Box(0, DEPTH_FAR, (H, W), float32)``, depth along the optical axis in metres.
  A ray that meets nothing (the background beyond the table) reads exactly ``DEPTH_FAR``
  (10 m): Rust's ``+inf``, given a finite bound because Gymnasium's checker warns about an
  infinite one;
* ``mask``: ``Box(0, 255, (H, W), uint8)``, the object's id (catalogue index + 1), 0 on the
  table and background.

Action: ``MultiDiscrete([W, H])``, the pixel ``(u, v)`` (column, row from the top left). With
``yaws=K > 1`` the hand's orientation is part of the action: ``MultiDiscrete([W, H, K])``,
``(u, v, k)`` grasping with the hand turned by ``k·π/K`` radians about the vertical (``k = 0`` is
the paper's hand, closing along world x), and ``action_mask`` is (K, H, W): the candidate pixels
at every yaw. ``yaws=1`` (the default) keeps the two-part action and the (H, W) mask.

``reset``'s info describes the scene: ``object``, ``rest``, ``scene_seed`` (a
``numpy.uint64``: stream seeds use all 64 bits, and Gymnasium's vector envs batch it into a
uint64 array), ``action_mask`` (the agent's candidate pixels as an (H, W) bool array) and, in
a randomised world, ``randomization``. ``step`` returns reward 1.0 on success and 0.0
otherwise, ``terminated=True``, ``truncated=False`` and the scene's info with the grasp's:
``success``, ``reason`` (``success``, ``missed``, ``slipped``, ``blocked``, ``invalid``),
``pixel``, ``actual_pixel`` (the pixel the hand reached after the control noise, or ``None``),
``actual_point``, ``lift``, ``steps`` and ``yaw`` (the hand's, radians). With
``record_frames=True`` the step's ``info["frames"]`` is the (T, H, W, 3) uint8 grasp film
``afford grasp --frames`` writes. The observation ``step`` returns is the scene the grasp was
made in.

The env pickles by its constructor's arguments (paths made absolute): unpickling builds a new
world, which a ``reset`` starts; the same seed then gives the same bytes. Gymnasium's
``make_vec`` modes ``"sync"`` and ``"async"`` work (see ``afford.vector`` for the autoreset
mode to ask them for).

``reset(seed=s)`` gives the scene ``afford render --seed s`` gives for the same world
(``options={"object": name}`` for ``afford render --object name``); ``reset()`` without a seed
continues the stream of the last seed.
"""

from __future__ import annotations

import json
import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _native

#: Depth of a ray that meets nothing, metres: the depth space's upper bound.
DEPTH_FAR: float = _native.DEPTH_FAR

_OPTIONS = ("object",)


def native_config(objects=None, noise=None, config=None, catalogue=None) -> dict:
    """The native world's keyword arguments for a config (a dict of ENV.toml's keys, or an
    ENV.toml path) with ``objects``, ``noise`` and ``catalogue`` overriding it. ``objects`` is
    a list of names and set labels, or one string of them separated by commas, as ``afford
    explore --objects`` reads it (``"train"``, ``"mug,ball"``)."""
    if isinstance(objects, str):
        objects = [name.strip() for name in objects.split(",")]
    if objects is not None:
        objects = [str(o) for o in objects]
    if noise is not None:
        noise = float(noise)
    if catalogue is not None:
        catalogue = os.fspath(catalogue)
    kwargs = {"objects": objects, "noise": noise, "catalogue": catalogue}
    if isinstance(config, dict):
        kwargs["config_json"] = json.dumps(config)
    elif isinstance(config, (str, os.PathLike)):
        kwargs["config_path"] = os.fspath(config)
    elif config is not None:
        raise TypeError(f"config: expected a dict or a path to ENV.toml, got {type(config).__name__}")
    return kwargs


def constructor_paths(config=None, catalogue=None) -> tuple[Any, Any]:
    """``config`` and ``catalogue`` with a path made absolute, so that an env rebuilt from them
    (unpickled, perhaps in another working directory) reads the same files."""
    if isinstance(config, (str, os.PathLike)):
        config = os.path.abspath(config)
    if catalogue is not None:
        catalogue = os.path.abspath(catalogue)
    return config, catalogue


def python_info(info: dict, action_mask: np.ndarray, yaws: int) -> dict:
    """A native info dict as the env returns it: ``action_mask`` for ``yaws`` and
    ``scene_seed`` as ``numpy.uint64`` (a stream seed uses all 64 bits, more than the int64
    Gymnasium's vector envs batch a Python int into)."""
    info["scene_seed"] = np.uint64(info["scene_seed"])
    info["action_mask"] = yaw_mask(action_mask, yaws)
    return info


def check_pixel(action: Any, width: int, height: int) -> tuple[int, int]:
    """The pixel ``(u, v)`` of an action of ``MultiDiscrete([width, height])``, or the error."""
    array = np.asarray(action)
    if array.shape != (2,):
        raise ValueError(f"action: expected a pixel (u, v) of shape (2,), got shape {array.shape}")
    if not np.issubdtype(array.dtype, np.integer):
        raise TypeError(f"action: expected integers, got dtype {array.dtype}")
    u, v = int(array[0]), int(array[1])
    if not (0 <= u < width and 0 <= v < height):
        raise _native.Error(
            f"pixel [{u}, {v}] is outside the {width}x{height} image (u < {width}, v < {height})"
        )
    return u, v


def check_seed(seed: Any) -> int | None:
    """A seed as the world takes it: ``None`` or an integer in [0, 2**64)."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"seed: expected an integer, got {type(seed).__name__}")
    if not 0 <= int(seed) < 2**64:
        raise ValueError(f"seed: {seed} is outside [0, 2**64)")
    return int(seed)


def check_yaws(yaws: Any) -> int:
    """The number of hand orientations ``K``: an integer in [1, 16]."""
    if isinstance(yaws, bool) or not isinstance(yaws, (int, np.integer)):
        raise TypeError(f"yaws: expected an integer, got {type(yaws).__name__}")
    if not 1 <= int(yaws) <= 16:
        raise ValueError(f"yaws: {yaws} is not in [1, 16]")
    return int(yaws)


def check_action(action: Any, width: int, height: int, yaws: int) -> tuple[int, int, float]:
    """The pixel and the hand's yaw (radians) of an action of the space ``observation_spaces``
    gives for ``yaws``: ``(u, v)`` at yaw 0 when ``yaws == 1``, else ``(u, v, k)`` at
    ``k·π/yaws``; or the error."""
    if yaws == 1:
        return (*check_pixel(action, width, height), 0.0)
    array = np.asarray(action)
    if array.shape != (3,):
        raise ValueError(
            f"action: expected (u, v, k) of shape (3,) with {yaws} yaws, got shape {array.shape}")
    if not np.issubdtype(array.dtype, np.integer):
        raise TypeError(f"action: expected integers, got dtype {array.dtype}")
    k = int(array[2])
    if not 0 <= k < yaws:
        raise _native.Error(f"yaw index {k} is outside 0..{yaws}")
    return (*check_pixel(array[:2], width, height), k * np.pi / yaws)


def yaw_mask(action_mask: np.ndarray, yaws: int) -> np.ndarray:
    """The candidate pixels' (H, W) mask, or (K, H, W) at every yaw when ``yaws = K > 1``."""
    if yaws == 1:
        return action_mask
    return np.broadcast_to(action_mask, (yaws, *action_mask.shape)).copy()


def observation_spaces(
    width: int, height: int, yaws: int = 1
) -> tuple[spaces.Dict, spaces.MultiDiscrete]:
    """The observation and action spaces of a ``width`` x ``height`` camera whose hand takes
    ``yaws`` orientations."""
    observation = spaces.Dict(
        {
            "rgb": spaces.Box(0, 255, (height, width, 3), np.uint8),
            "depth": spaces.Box(0.0, DEPTH_FAR, (height, width), np.float32),
            "mask": spaces.Box(0, 255, (height, width), np.uint8),
        }
    )
    if yaws > 1:
        return observation, spaces.MultiDiscrete([width, height, yaws])
    return observation, spaces.MultiDiscrete([width, height])


class GraspEnv(gym.Env):
    """afford's grasp world, one grasp per episode (see the module documentation).

    Args:
        objects: catalogue names and set labels (``"train"``, ``"test"``, a user catalogue's
            own) the scenes are drawn from, as a list or one comma-separated string (default:
            the 6 training objects).
        noise: the hand's control noise, metres (default 0.01).
        config: the world's configuration, a dict of ENV.toml's keys or an ENV.toml path;
            ``objects`` and ``noise`` override it.
        render_mode: ``None`` or ``"rgb_array"`` (the camera image).
        record_frames: put the grasp's frames in ``info["frames"]``.
        catalogue: a catalogue file (TOML or JSON) laid over the built-in objects, as
            ``afford --catalogue`` takes it (overrides the config's ``catalogue``).
        yaws: orientations of the hand, ``K`` in [1, 16]: with ``K > 1`` the action is
            ``(u, v, k)``, the hand turned by ``k·π/K`` (see the module documentation).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        objects=None,
        noise=None,
        config=None,
        render_mode: str | None = None,
        record_frames: bool = False,
        catalogue=None,
        yaws: int = 1,
    ):
        config, catalogue = constructor_paths(config, catalogue)
        self._arguments = {"objects": objects, "noise": noise, "config": config,
                           "render_mode": render_mode, "record_frames": record_frames,
                           "catalogue": catalogue, "yaws": yaws}
        self.yaws = check_yaws(yaws)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: {render_mode!r}; known: None, 'rgb_array'")
        self.render_mode = render_mode
        self.record_frames = bool(record_frames)
        self._native = _native.NativeEnv(**native_config(objects, noise, config, catalogue))
        self.width, self.height = self._native.width, self._native.height
        self.observation_space, self.action_space = observation_spaces(
            self.width, self.height, self.yaws
        )

    def __getstate__(self) -> dict:
        """The constructor's arguments and the spec ``gymnasium.make`` gave: the native
        world is not pickled but built anew."""
        return {"arguments": self._arguments, "spec": self.spec}

    def __setstate__(self, state: dict) -> None:
        """A new world of the same arguments, before its first ``reset``."""
        self.__init__(**state["arguments"])
        self.spec = state["spec"]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """A new scene from ``seed`` (or the stream), of ``options["object"]`` alone if given."""
        seed = check_seed(seed)
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - set(_OPTIONS))
        if unknown:
            raise ValueError(f"options: unknown key {unknown[0]!r}; known: {', '.join(_OPTIONS)}")
        obj = options.get("object")
        if obj is not None and not isinstance(obj, str):
            raise TypeError(f"options['object']: expected a catalogue name, got {type(obj).__name__}")
        rgb, depth, mask, action_mask, info = self._native.reset(seed, obj)
        info = python_info(info, action_mask, self.yaws)
        return {"rgb": rgb, "depth": depth, "mask": mask}, info

    def step(self, action):
        """One grasp at ``action = (u, v)``, or ``(u, v, k)`` with ``K > 1`` yaws (the hand
        turned by ``k·π/K``); the episode ends."""
        u, v, yaw = check_action(action, self.width, self.height, self.yaws)
        reward, (rgb, depth, mask, action_mask, info), frames = self._native.step(
            u, v, self.record_frames, yaw
        )
        info = python_info(info, action_mask, self.yaws)
        if frames is not None:
            info["frames"] = frames
        return {"rgb": rgb, "depth": depth, "mask": mask}, reward, True, False, info

    @property
    def camera(self) -> dict:
        """The current scene's camera (intrinsics and pose, what ``afford render --camera``
        writes), for ``afford.features``' depth channel."""
        return json.loads(self._native.camera_json())

    def render(self):
        """The camera image of the current scene with ``render_mode="rgb_array"``, else None."""
        if self.render_mode == "rgb_array":
            return self._native.render()
        return None
