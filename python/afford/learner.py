"""The smoothed Beta learner (paper section III) on NumPy descriptors.

A query ``x`` sees every training point ``i`` (with ``S_i`` successes and ``U_i`` failures)
through the kernel ``K(x, x_i) = exp(-1/2 sum_j w_j (x_j - x_ij)^2)`` and gets
``Beta(alpha0 + sum K S_i, beta0 + sum K U_i)``. ``fit`` chooses the weights ``w >= 0`` by
minimising the leave-one-out loss from seeded random starts: the same call, and the same bits,
as ``afford learner fit``; ``save``/``load`` read and write its ``model.json``.
"""

from __future__ import annotations

import os
from typing import NamedTuple

import numpy as np

from . import _native


class Posteriors(NamedTuple):
    """Beta posteriors at m queries, four (m,) float64 arrays."""

    alpha: np.ndarray
    beta: np.ndarray
    mean: np.ndarray
    var: np.ndarray


def _matrix(name: str, x) -> np.ndarray:
    array = np.asarray(x)
    if array.ndim == 1:
        array = array[None, :]
    if array.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D array (n, d), got shape {array.shape}")
    if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
        raise TypeError(f"{name}: expected numbers, got dtype {array.dtype}")
    return np.ascontiguousarray(array, dtype=np.float64)


def _vector(name: str, x, n: int) -> np.ndarray:
    array = np.asarray(x, dtype=np.float64)
    if array.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {array.shape}")
    return array


class _Model:
    """What both model families share: the native model's posteriors, one-point updates,
    counts, channels and ``model.json``."""

    _native: _native.NativeSmoothedBeta | _native.NativeBayesLogistic

    @property
    def active_features(self) -> list[int]:
        """The indices of the features the model reads."""
        return self._native.active_features

    @property
    def channels(self) -> list[str] | None:
        """The descriptor channels in descriptor order, or ``None`` for any descriptors."""
        return self._native.channels

    @property
    def n(self) -> int:
        """Training points."""
        return self._native.n

    def posterior(self, X) -> Posteriors:
        """The posteriors at the rows of raw features ``X`` (m, d)."""
        return Posteriors(*self._native.posterior(_matrix("X", X)))

    def add(self, x, s: float, u: float) -> None:
        """Adds one point with ``s`` successes and ``u`` failures (see the class)."""
        self._native.add(np.ascontiguousarray(x, dtype=np.float64).reshape(-1), float(s), float(u))

    def save(self, path: str | os.PathLike) -> None:
        """Writes the model as ``model.json`` (the CLI's format)."""
        self._native.save(os.fspath(path))


class SmoothedBeta(_Model):
    """The smoothed Beta model with prior ``Beta(prior[0], prior[1])``; empty until ``fit``,
    ``add`` or ``load``. ``add`` is O(d) and keeps the weights.

    Descriptors are any numbers, unless ``channels`` (``"saturation,depth"`` or a list, as
    ``afford.features`` takes them) says they are the perception's: then each row must have
    the channels' 151 features each, and ``save`` records the channels in ``model.json`` as
    ``afford explore`` does (so ``afford map`` and ``afford eval`` read them)."""

    def __init__(self, prior: tuple[float, float] = (1.0, 1.0), channels=None):
        alpha, beta = prior
        if channels is not None and not isinstance(channels, str):
            channels = ",".join(str(c) for c in channels)
        self._native = _native.NativeSmoothedBeta(float(alpha), float(beta), channels)

    @classmethod
    def _wrap(cls, native: _native.NativeSmoothedBeta) -> "SmoothedBeta":
        model = cls.__new__(cls)
        model._native = native
        return model

    def fit(self, X, successes, failures, restarts: int = 5, seed: int = 0,
            standardize: bool = False, max_iter: int | None = None) -> dict:
        """Fits the weights on raw features ``X`` (n, d) with per-point counts; returns the fit's
        summary (``loss``, ``active``, ``iterations``, ``best_start``, ``standardize``)."""
        x = _matrix("X", X)
        n = x.shape[0]
        return self._native.fit(
            x, _vector("successes", successes, n), _vector("failures", failures, n),
            restarts=int(restarts), seed=int(seed), standardize=bool(standardize),
            max_iter=None if max_iter is None else int(max_iter),
        )

    @property
    def weights(self) -> np.ndarray:
        """The kernel weights, (d,) float64 (z-score units when standardised)."""
        return self._native.weights

    @property
    def prior(self) -> tuple[float, float]:
        """The prior ``(alpha, beta)``."""
        return self._native.prior

    @classmethod
    def load(cls, path: str | os.PathLike) -> "SmoothedBeta":
        """Reads a ``model.json`` written by ``afford learner fit``, ``afford explore`` or
        ``save``."""
        return cls._wrap(_native.NativeSmoothedBeta.load(os.fspath(path)))


class BayesLogistic(_Model):
    """Bayesian logistic regression on standardised descriptors with a Laplace posterior (the
    ``bayes-logistic`` learner of ``afford explore``): its prior precision chosen by the
    evidence unless given; every posterior is the Beta with the predictive mean and variance of
    the success probability; ``add`` updates the posterior (a rank-one update and two Newton
    steps). Made by ``fit``, ``load`` or an explorer."""

    def __init__(self, native: _native.NativeBayesLogistic):
        self._native = native

    @classmethod
    def fit(cls, X, successes, failures, prior_precision: float | None = None,
            channels: str | None = None) -> "BayesLogistic":
        """Fits the model to raw features ``X`` (n, d) with per-point counts; ``channels``
        (``"saturation,depth"``), if given, are recorded as the descriptors'."""
        x = _matrix("X", X)
        n = x.shape[0]
        return cls(_native.NativeBayesLogistic.fit(
            x, _vector("successes", successes, n), _vector("failures", failures, n),
            prior_precision=None if prior_precision is None else float(prior_precision),
            channels=channels,
        ))

    @property
    def prior_precision(self) -> float:
        """The weights' prior precision of the last fit."""
        return self._native.prior_precision

    @classmethod
    def load(cls, path: str | os.PathLike) -> "BayesLogistic":
        """Reads a logistic ``model.json``."""
        return cls(_native.NativeBayesLogistic.load(os.fspath(path)))


def load_model(path: str | os.PathLike) -> "SmoothedBeta | BayesLogistic":
    """Reads a ``model.json`` of either family."""
    if _native.NativeBayesLogistic.family(os.fspath(path)) == "bayes-logistic":
        return BayesLogistic.load(path)
    return SmoothedBeta.load(path)


def wrap_native(native) -> "SmoothedBeta | BayesLogistic":
    """The Python model of a native one of either family."""
    if isinstance(native, _native.NativeBayesLogistic):
        return BayesLogistic(native)
    return SmoothedBeta._wrap(native)
