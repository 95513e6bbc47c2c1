"""``python -m afford.bench``: the Python package's speed, as one JSON object on stdout.

* ``env.trials_per_s``: grasp trials per second through ``GraspEnv.step`` on the scenes and
  pixels of ``afford bench``'s ``env.trials_per_s`` (the default world's stream after seed 0,
  each grasped at its mask's centre), to set beside it (target: at least 95% of it);
* ``vector.speedup_2``: trials per second of the native vector env with 2 worlds over 1 world
  (target on 2 cores: at least 1.7), with ``vector.native_share_N``, the share of the step
  time spent in the native call (the worlds' grasps, resets and arrays, in parallel with the
  GIL released; the rest is Python: stacking the batch and the info dicts), and
  ``vector.lockstep_bound_2``, the most 2 worlds stepped in lock-step could give on 2 cores:
  ``2·mean(T)/mean(max(T1, T2))`` over consecutive pairs of the 1-world run's trials, T a
  trial's physics steps (a world whose grasp ends early waits for the other's: a lift and hold
  takes far more steps than a miss);
* ``vector.speedup_16``: the same with 16 worlds over 1 (target on 2 cores: at least 1.8):
  each step's worlds are rayon tasks that the cores take as they come free, so the step waits
  only for its last grasp, not for a slowest one per core;
* ``strategy.python_overhead_ms``: the extra time per decision of a Python strategy (a
  trivial callback, ``rng.integers``) over the built-in ``greedy``, timed on the decisions
  alone (``_native.decision_seconds``: 1000 candidates, 2000 decisions interleaved in blocks
  of ten), the median of 7 such paired runs (target: at most 0.1 ms), with
  ``strategy.python_decision_ms`` and ``strategy.greedy_decision_ms``.

The other figures are the median of 5 timed batches. Each figure comes with the machine's
1-minute load average before and after it (``load.<figure>``): on a shared machine, a load
above the number of cores makes the figures unreliable. A benchmark, not a test.
"""

from __future__ import annotations

import json
import os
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


def vector_trials_per_s(num_envs: int) -> tuple[float, float, list[int]]:
    """Trials per second, the share of the step time spent in the native call, and every
    trial's physics steps."""
    vec = gym.make_vec("afford/Grasp-v0", num_envs=num_envs,
                       vectorization_mode="vector_entry_point")
    obs, _ = vec.reset(seed=0)
    steps = BATCH // num_envs
    native_step = vec.unwrapped._native.step
    native_s = [0.0]

    def timed_step(pixels):
        start = time.perf_counter()
        out = native_step(pixels)
        native_s[0] += time.perf_counter() - start
        return out

    vec.unwrapped._native = _Timed(vec.unwrapped._native, timed_step)

    lengths: list[int] = []

    def batch():
        nonlocal obs
        for _ in range(steps):
            actions = np.stack([mask_centre(m) for m in obs["mask"]])
            obs, _, _, _, infos = vec.step(actions)
            lengths.extend(int(s) for s in infos["final_info"]["steps"])

    total = median_seconds(batch)
    return steps * num_envs / total, native_s[0] / REPS / total, lengths


def lockstep_bound(lengths: list[int]) -> float:
    """``2·mean(T)/mean(max(T1, T2))`` over consecutive pairs of trial lengths ``T``."""
    t = np.array(lengths[: len(lengths) // 2 * 2], dtype=np.float64)
    return float(2 * t.mean() / np.maximum(t[0::2], t[1::2]).mean())


class _Timed:
    """The native vector env with its ``step`` timed."""

    def __init__(self, native, step):
        self._native, self.step = native, step

    def __getattr__(self, name):
        return getattr(self._native, name)


def strategy_overhead_ms() -> tuple[float, float, float]:
    """The median extra milliseconds per decision of a trivial Python callback over
    ``greedy``, and the two per-decision times of the median run."""
    runs = sorted(
        (afford._native.decision_seconds(lambda p, c, t, rng: int(rng.integers(len(c))),
                                         candidates=1000, decisions=2000)
         for _ in range(7)),
        key=lambda pair: pair[0] - pair[1],
    )
    python, greedy = runs[len(runs) // 2]
    return (python - greedy) * 1e3, python * 1e3, greedy * 1e3


def main() -> None:
    figures: dict[str, float | list[float]] = {}

    def measured(name, work):
        before = os.getloadavg()[0]
        value = work()
        figures[f"load.{name}"] = [round(before, 2), round(os.getloadavg()[0], 2)]
        return value

    figures["env.trials_per_s"] = measured("env", env_trials_per_s)
    one, share_1, lengths = measured("vector_1", lambda: vector_trials_per_s(1))
    two, share_2, _ = measured("vector_2", lambda: vector_trials_per_s(2))
    sixteen, share_16, _ = measured("vector_16", lambda: vector_trials_per_s(16))
    figures["vector.trials_per_s_1"] = one
    figures["vector.trials_per_s_2"] = two
    figures["vector.trials_per_s_16"] = sixteen
    figures["vector.speedup_2"] = two / one
    figures["vector.speedup_16"] = sixteen / one
    figures["vector.lockstep_bound_2"] = lockstep_bound(lengths)
    figures["vector.native_share_1"] = share_1
    figures["vector.native_share_2"] = share_2
    figures["vector.native_share_16"] = share_16
    overhead, python, greedy = measured("strategy", strategy_overhead_ms)
    figures["strategy.python_overhead_ms"] = overhead
    figures["strategy.python_decision_ms"] = python
    figures["strategy.greedy_decision_ms"] = greedy
    print(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
