"""The paper's bank of 151 filters on NumPy images, through afford's perception (the same
path as ``afford features``): HSV saturation, then every filter.

* ``names()``: the 151 feature names, in descriptor order (``afford features --list``);
* ``bank(rgb)``: the (151, H, W) float32 response maps of an (H, W, 3) uint8 image
  (``afford features --image --out maps.npy``);
* ``describe(rgb, pixels)``: the (m, 151) float64 descriptors at (m, 2) pixels ``(u, v)``
  (``afford features --image --pixels --out``), exact and the same numbers as the CLI's.
"""

from __future__ import annotations

import numpy as np

from . import _native


def names(channels: str = "saturation") -> list[str]:
    """The feature names of the comma-separated ``channels`` (``saturation``, ``depth``)."""
    return _native.feature_names(channels)


def _image(rgb) -> np.ndarray:
    array = np.asarray(rgb)
    if array.dtype != np.uint8:
        raise TypeError(f"rgb: expected dtype uint8, got {array.dtype}")
    if array.ndim != 3 or array.shape[2] != 3 or array.shape[0] == 0 or array.shape[1] == 0:
        raise ValueError(f"rgb: expected shape (H, W, 3), got {array.shape}")
    return array


def bank(rgb) -> np.ndarray:
    """The (151, H, W) float32 response maps of an (H, W, 3) uint8 image's saturation."""
    return _native.bank(_image(rgb))


def describe(rgb, pixels) -> np.ndarray:
    """The (m, 151) float64 descriptors of an (H, W, 3) uint8 image at (m, 2) pixels (u, v)."""
    image = _image(rgb)
    array = np.asarray(pixels)
    if array.ndim == 1 and array.shape == (2,):
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"pixels: expected shape (m, 2), got {array.shape}")
    if array.size and not np.issubdtype(array.dtype, np.integer):
        raise TypeError(f"pixels: expected integers, got dtype {array.dtype}")
    return _native.describe(image, array.astype(np.int64, copy=False))
