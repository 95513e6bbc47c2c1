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

* ``afford.objects()``, ``afford.print_config("compare")``, ``afford.truth(object, pixel)``,
  and the ``afford`` console script: the command line itself (see ``afford.cli``).

Long calls report progress (``progress=``, see ``afford.progress``). Bad input raises an
``afford.Error`` (a ``ValueError``) with the CLI's one-line message: ``afford.ConfigError`` for
a bad option or configuration, ``afford.FileError`` (also an ``OSError``) for a file that
cannot be read or written, ``afford.ExploreError`` for a run stopped by a failing Python
strategy or model; a wrong type or an unknown keyword raises a ``TypeError``.
"""

import gymnasium as _gym

from . import features
from ._native import ConfigError, Error, FileError
from .cli import default_config, objects, print_config, truth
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
    "ConfigError",
    "FileError",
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
    "objects",
    "default_config",
    "print_config",
    "truth",
]

ENV_ID = "afford/Grasp-v0"

if ENV_ID not in _gym.registry:
    _gym.register(
        id=ENV_ID,
        entry_point="afford.env:GraspEnv",
        vector_entry_point="afford.vector:GraspVectorEnv",
    )
