"""A model fitted to a grasp log of your own (``afford learn`` from Python).

``learn(log, images, out=None, channels=None, model="smoothed-beta", **fit)``: the log is a CSV
with the header ``image,u,v[,yaw],success[,depth,camera]`` (files relative to ``images``; the
pixel the hand reached, the yaw in radians, 1 or 0), each row described as an explorer's trial
is; the fit is ``afford learner fit``'s (``prior=``, ``restarts=``, ``seed=``,
``standardize=``, ``max_iter=`` for the smoothed Beta, ``prior_precision=`` for
``model="bayes-logistic"``). With ``out`` the model is saved as ``afford learn --out`` saves
it, its channels recorded, for ``afford map --model`` and ``initial_model=``. A row whose
image is missing or whose pixel is outside its image raises ``afford.Error`` naming the row.
"""

from __future__ import annotations

import os
from typing import Any

from . import _native
from .learner import BayesLogistic, SmoothedBeta


def learn(log: str | os.PathLike, images: str | os.PathLike, out: str | os.PathLike | None = None,
          channels: str | list[str] | None = None, model: str = "smoothed-beta",
          prior: tuple[float, float] = (1.0, 1.0), restarts: int = 5, seed: int = 0,
          standardize: bool = False, max_iter: int | None = None,
          prior_precision: float | None = None) -> Any:
    """The model fitted to the grasp log; see the module documentation."""
    if isinstance(channels, (list, tuple)):
        channels = ",".join(str(c) for c in channels)
    names = channels or "saturation"
    x, successes, failures = _native.grasp_log(os.fspath(log), os.fspath(images), names)
    if model == "bayes-logistic":
        fitted = BayesLogistic.fit(x, successes, failures, prior_precision=prior_precision,
                                   channels=names)
    elif model == "smoothed-beta":
        if prior_precision is not None:
            raise _native.Error("prior_precision: a setting of model='bayes-logistic'")
        fitted = SmoothedBeta(prior, channels=names)
        fitted.fit(x, successes, failures, restarts=restarts, seed=seed, standardize=standardize,
                   max_iter=max_iter)
    else:
        raise _native.Error(f"model={model!r}: not a model family (smoothed-beta, bayes-logistic)")
    if out is not None:
        fitted.save(out)
    return fitted
