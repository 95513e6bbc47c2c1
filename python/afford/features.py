"""The paper's bank of 151 filters on NumPy images, through afford's perception (the same
path as ``afford features``): each channel's image, then every filter on it.

* ``names(channels="saturation")``: the feature names, in descriptor order (``afford features
  --list``; ``<channel>/<filter>`` with more than the saturation channel);
* ``bank(rgb, channels=..., depth=None, camera=None)``: the (151·channels, H, W) float32
  response maps of an (H, W, 3) uint8 image (``afford features --image --out maps.npy``);
* ``describe(rgb, pixels, channels=..., depth=None, camera=None)``: the (m, 151·channels)
  float64 descriptors at (m, 2) pixels ``(u, v)`` (``afford features --image --pixels --out``),
  exact and the same numbers as the CLI's.

``channels`` are ``saturation`` (HSV saturation, the default) and ``depth`` (the height above
the table), comma-separated or a list, in descriptor order (``--channels``). The depth channel
needs ``depth``, the (H, W) float32 depth along the optical axis (the env's
``observation["depth"]``, whose ``DEPTH_FAR`` reads as a miss, or ``afford render --depth``'s
array, whose misses are ``inf``), and ``camera``, the camera that took it: a dict (the env's
``env.unwrapped.camera``), or the path of ``afford render --camera``'s JSON.
"""

from __future__ import annotations

import json
import os

import numpy as np

from . import _native


def _channels(channels) -> str:
    if isinstance(channels, str):
        return channels
    return ",".join(str(c) for c in channels)


def _depth(depth, camera) -> dict:
    """The native keyword arguments of a depth image and its camera."""
    out = {}
    if depth is not None:
        array = np.asarray(depth)
        if not np.issubdtype(array.dtype, np.floating):
            raise TypeError(f"depth: expected a float array, got dtype {array.dtype}")
        if array.ndim != 2:
            raise ValueError(f"depth: expected shape (H, W), got {array.shape}")
        out["depth"] = np.ascontiguousarray(array, dtype=np.float32)
    if isinstance(camera, dict):
        out["camera_json"] = json.dumps(camera)
    elif isinstance(camera, (str, os.PathLike)):
        try:
            with open(camera, encoding="utf-8") as file:
                out["camera_json"] = file.read()
        except OSError as e:
            raise _native.Error(f"{os.fspath(camera)}: cannot read: {e.strerror}") from e
    elif camera is not None:
        raise TypeError(f"camera: expected a dict or a path, got {type(camera).__name__}")
    return out


def names(channels="saturation") -> list[str]:
    """The feature names of ``channels`` (``saturation``, ``depth``)."""
    return _native.feature_names(_channels(channels))


def _image(rgb) -> np.ndarray:
    array = np.asarray(rgb)
    if array.dtype != np.uint8:
        raise TypeError(f"rgb: expected dtype uint8, got {array.dtype}")
    if array.ndim != 3 or array.shape[2] != 3 or array.shape[0] == 0 or array.shape[1] == 0:
        raise ValueError(f"rgb: expected shape (H, W, 3), got {array.shape}")
    return array


def bank(rgb, channels="saturation", depth=None, camera=None) -> np.ndarray:
    """The (151·channels, H, W) float32 response maps of an (H, W, 3) uint8 image."""
    return _native.bank(_image(rgb), _channels(channels), **_depth(depth, camera))


def describe(rgb, pixels, channels="saturation", depth=None, camera=None) -> np.ndarray:
    """The (m, 151·channels) float64 descriptors of an (H, W, 3) uint8 image at (m, 2)
    pixels (u, v)."""
    image = _image(rgb)
    array = np.asarray(pixels)
    if array.ndim == 1 and array.shape == (2,):
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"pixels: expected shape (m, 2), got {array.shape}")
    if array.size and not np.issubdtype(array.dtype, np.integer):
        raise TypeError(f"pixels: expected integers, got dtype {array.dtype}")
    return _native.describe(
        image, array.astype(np.int64, copy=False), _channels(channels), **_depth(depth, camera)
    )
