"""N grasp worlds as one Gymnasium vector environment, stepped in parallel in Rust:
``gymnasium.make_vec("afford/Grasp-v0", num_envs=N, vectorization_mode="vector_entry_point")``.

Every step is a grasp and ends every world's episode, so the autoreset mode is ``SAME_STEP``:
``step`` returns the observation of each world's *next* scene, with the grasped scene in
``infos["final_obs"]`` and the grasp's info in ``infos["final_info"]`` (as Gymnasium's
``SyncVectorEnv`` does in that mode); ``rewards``, ``terminations`` (all true) and
``truncations`` (all false) are (N,) arrays. ``reset(seed=s)`` seeds world i with ``s + i``
(or with ``seed[i]`` given a list), so world i runs exactly as a single ``afford/Grasp-v0``
reset with that seed and then with ``reset()`` after every grasp. The keyword arguments are
the single environment's (``objects``, ``noise``, ``config``, ``catalogue``, ``yaws``; no
``record_frames``): with ``yaws=K > 1`` world i's action is ``(u, v, k)``, the hand turned by
``k·π/K``, and its ``action_mask`` is (K, H, W). The top-level infos are the next scenes'
(``object``, ``rest``, ``scene_seed`` as a uint64 array, ``action_mask``), the grasps' keys
only in ``final_info``. The vector env pickles by its constructor's arguments, as the single
one does.

Gymnasium's own vector envs work too: ``make_vec(..., vectorization_mode="sync")`` or
``"async"`` (one process per world). Their default autoreset mode is ``NEXT_STEP``: the step
after a grasp only resets (its action is ignored, its reward 0, its info the new scene's, no
grasp keys). Ask for ``vector_kwargs={"autoreset_mode": gymnasium.vector.AutoresetMode.SAME_STEP}``
to grasp at every step and read the grasps in ``final_info``, as here.
"""

from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _native
from .env import (check_action, check_seed, check_yaws, constructor_paths, native_config,
                  observation_spaces, python_info)


class GraspVectorEnv(VectorEnv):
    """``num_envs`` grasp worlds stepped in parallel (see the module documentation)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int = 1, objects=None, noise=None, config=None,
                 render_mode: str | None = None, catalogue=None, yaws: int = 1):
        config, catalogue = constructor_paths(config, catalogue)
        self._arguments = {"num_envs": num_envs, "objects": objects, "noise": noise,
                           "config": config, "render_mode": render_mode,
                           "catalogue": catalogue, "yaws": yaws}
        if render_mode is not None:
            raise ValueError("render_mode: the vector environment does not render")
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: expected an integer >= 1, got {num_envs!r}")
        self.num_envs = num_envs
        self.yaws = check_yaws(yaws)
        self.render_mode = None
        world = native_config(objects, noise, config, catalogue)
        self._native = _native.NativeVecEnv(num_envs, **world)
        probe = _native.NativeEnv(**world)
        self.width, self.height = probe.width, probe.height
        self.single_observation_space, self.single_action_space = observation_spaces(
            self.width, self.height, self.yaws)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    def __getstate__(self) -> dict:
        """The constructor's arguments and the spec ``gymnasium.make`` gave: the native
        worlds are not pickled but built anew."""
        return {"arguments": self._arguments, "spec": self.spec}

    def __setstate__(self, state: dict) -> None:
        """New worlds of the same arguments, before their first ``reset``."""
        self.__init__(**state["arguments"])
        self.spec = state["spec"]

    def _batch(self, returned):
        obs = {
            "rgb": np.stack([r[0] for r in returned]),
            "depth": np.stack([r[1] for r in returned]),
            "mask": np.stack([r[2] for r in returned]),
        }
        return obs

    def _info(self, returned) -> list[dict]:
        return [python_info(info, action_mask, self.yaws)
                for _, _, _, action_mask, info in returned]

    def reset(self, *, seed=None, options=None):
        """Resets world i with ``seed + i`` (or ``seed[i]``; ``None`` continues its stream)."""
        if options:
            raise ValueError("options: the vector environment takes none")
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(f"seed: {len(seed)} seeds for {self.num_envs} envs")
            seeds = [check_seed(s) for s in seed]
        else:
            base = check_seed(seed)
            seeds = [check_seed(base + i) for i in range(self.num_envs)]
        super().reset(seed=seeds[0])
        returned = self._native.reset(seeds)
        infos = {}
        for i, info in enumerate(self._info(returned)):
            infos = self._add_info(infos, info, i)
        return self._batch(returned), infos

    def step(self, actions):
        """World i grasps at ``actions[i] = (u, v)`` (``(u, v, k)`` with ``K > 1`` yaws) and
        draws its next scene."""
        actions = np.asarray(actions)
        parts = 2 if self.yaws == 1 else 3
        if actions.shape != (self.num_envs, parts):
            raise ValueError(
                f"actions: expected shape ({self.num_envs}, {parts}), got {actions.shape}")
        grasps = [check_action(a, self.width, self.height, self.yaws) for a in actions]
        results = self._native.step(grasps)
        rewards = np.array([r[0] for r in results], dtype=np.float64)
        grasped = [r[1] for r in results]
        following = [r[2] for r in results]
        infos = {}
        for i, (last, info) in enumerate(zip(grasped, self._info(grasped))):
            final_obs = {"rgb": last[0], "depth": last[1], "mask": last[2]}
            infos = self._add_info(infos, {"final_obs": final_obs, "final_info": info}, i)
        for i, info in enumerate(self._info(following)):
            infos = self._add_info(infos, info, i)
        terminations = np.ones(self.num_envs, dtype=np.bool_)
        truncations = np.zeros(self.num_envs, dtype=np.bool_)
        return self._batch(following), rewards, terminations, truncations, infos
