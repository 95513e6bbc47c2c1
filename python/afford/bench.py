"""``python -m afford.bench``: the Python package's speed, as one JSON object on stdout.

* ``env.trials_per_s``: grasp trials per second through ``GraspEnv.step`` on the scenes and
  pixels of ``afford bench``'s ``env.trials_per_s`` (the default world's stream after seed 0,
  each grasped at its mask's centre), to set beside it (target: at least 95% of it);
* ``vector.speedup_2``: trials per second of the native vector env with 2 worlds over 1 world
  (target on 2 cores: at least 1.7);
* ``strategy.python_overhead_ms``: the extra time per decision of a Python strategy over the
  built-in ``random`` in the same explorer (target: at most 0.1 ms).

Each figure is the median of 5 timed batches. A benchmark, not a test: run it on an idle machine.
"""

from __future__ import annotations

import json
import statistics
import time

import gymnasium as gym
import numpy as np

import afford

BATCH = 200
REPS = 5


def median_seconds(work) -> float:
    times = []
    for _ in range(REPS):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def mask_centre(mask: np.ndarray) -> np.ndarray:
    """The floor of the mask's centroid, as ``Observation::mask_centre``; the image centre if
    the object is out of view."""
    rows, cols = np.nonzero(mask)
    if len(rows) == 0:
        return np.array([mask.shape[1] // 2, mask.shape[0] // 2])
    return np.array([cols.sum() // len(cols), rows.sum() // len(rows)])


def env_trials_per_s() -> float:
    env = gym.make("afford/Grasp-v0").unwrapped
    env.reset(seed=0)

    def batch():
        for _ in range(BATCH):
            obs, _ = env.reset()
            env.step(mask_centre(obs["mask"]))

    return BATCH / median_seconds(batch)


def vector_trials_per_s(num_envs: int) -> float:
    vec = gym.make_vec("afford/Grasp-v0", num_envs=num_envs,
                       vectorization_mode="vector_entry_point")
    obs, _ = vec.reset(seed=0)
    steps = BATCH // num_envs

    def batch():
        nonlocal obs
        for _ in range(steps):
            actions = np.stack([mask_centre(m) for m in obs["mask"]])
            obs, *_ = vec.step(actions)

    return steps * num_envs / median_seconds(batch)


def strategy_overhead_ms() -> float:
    trials = 100
    options = dict(trials=trials, seed=0, stride=4)
    built_in = median_seconds(lambda: afford.explore("random", **options))
    python = median_seconds(
        lambda: afford.explore(lambda p, c, t, rng: int(rng.integers(len(c))), **options))
    return (python - built_in) / trials * 1e3


def main() -> None:
    figures = {"env.trials_per_s": env_trials_per_s()}
    one, two = vector_trials_per_s(1), vector_trials_per_s(2)
    figures["vector.trials_per_s_1"] = one
    figures["vector.trials_per_s_2"] = two
    figures["vector.speedup_2"] = two / one
    figures["strategy.python_overhead_ms"] = strategy_overhead_ms()
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
