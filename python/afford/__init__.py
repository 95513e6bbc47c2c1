"""afford from Python: a Gymnasium environment of the grasp world, the filter bank and the
smoothed Beta learner on NumPy arrays, and explorers with strategies written in Python, all on
afford's native (Rust) code.

* ``gymnasium.make("afford/Grasp-v0", objects=[...], noise=..., config=..., render_mode=...)``
  (registered on import; see ``afford.env``) and ``gymnasium.make_vec`` in every mode (see
  ``afford.vector``);
* ``afford.features.names()``, ``.bank(rgb)``, ``.describe(rgb, pixels)``;
* ``afford.SmoothedBeta`` (fit, posterior, add, save/load of the CLI's ``model.json``);
* ``afford.explore(strategy=..., trials=..., seed=..., out=None, **options)``;
* ``afford.compare(config=..., out=..., strategies={"mine": callable})`` and
  ``afford.load_metrics(folder)`` (see ``afford.study``);
* ``afford.Session(out, strategy=..., seed=...)``: ask/tell exploration in a world of your own
  (``ask(rgb)`` → a grasp, ``tell(success)``; see ``afford.session``);
* ``afford.learn(log, images, out=...)``: a model fitted to a grasp log of your own (see
  ``afford.learn``'s module);
* ``afford.sweep(config=..., out=..., address=None)``: the same comparison as Ray tasks, on a
  cluster or a local Ray (see ``afford.ray_sweep``; ``python -m afford.sweep``; needs ``ray``).

Long calls report progress (``progress=``, see ``afford.progress``). Bad input raises
``afford.Error`` (a ``ValueError``) with the CLI's one-line message, or a
``TypeError`` for a wrong type.
"""

import gymnasium as _gym

from . import features
from ._native import Error
from .env import DEPTH_FAR, GraspEnv
from .explore import ExploreError, Run, explore
from .learner import BayesLogistic, Posteriors, SmoothedBeta, load_model
from .study import Study, compare, load_metrics
from .ray_sweep import sweep
from .session import Grasp, Session
from .learn import learn

__all__ = [
    "DEPTH_FAR",
    "Error",
    "ExploreError",
    "Run",
    "Grasp",
    "Session",
    "GraspEnv",
    "Posteriors",
    "SmoothedBeta",
    "BayesLogistic",
    "load_model",
    "Study",
    "compare",
    "explore",
    "learn",
    "load_metrics",
    "sweep",
    "features",
]

ENV_ID = "afford/Grasp-v0"

if ENV_ID not in _gym.registry:
    _gym.register(
        id=ENV_ID,
        entry_point="afford.env:GraspEnv",
        vector_entry_point="afford.vector:GraspVectorEnv",
    )
