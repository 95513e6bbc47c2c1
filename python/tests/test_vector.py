"""The vector environments: the native one (world i is the single env seeded seed + i,
SAME_STEP), Gymnasium's sync and async ones over the single env, and pickling."""

import pickle
import threading
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import afford

SMALL = {"camera": {"width": 48, "height": 36}}


def test_world_i_is_the_single_env_seeded_seed_plus_i():
    vec = gym.make_vec("afford/Grasp-v0", num_envs=3, vectorization_mode="vector_entry_point",
                       config=SMALL, objects=["ball", "mug"])
    assert vec.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, infos = vec.reset(seed=10)
    assert obs in vec.observation_space
    singles = [gym.make("afford/Grasp-v0", config=SMALL, objects=["ball", "mug"]) for _ in range(3)]
    single_obs = [env.reset(seed=10 + i)[0] for i, env in enumerate(singles)]
    for i in range(3):
        assert np.array_equal(obs["rgb"][i], single_obs[i]["rgb"])
    for step in range(2):
        actions = np.array([[24 + i, 18] for i in range(3)])
        obs, rewards, terminations, truncations, infos = vec.step(actions)
        assert terminations.all() and not truncations.any()
        for i, env in enumerate(singles):
            last, reward, _, _, info = env.step(actions[i])
            assert rewards[i] == reward
            assert infos["final_info"]["reason"][i] == info["reason"]
            assert np.array_equal(infos["final_obs"][i]["rgb"], last["rgb"])
            following, info = env.reset()
            assert np.array_equal(obs["rgb"][i], following["rgb"])
            assert np.array_equal(infos["action_mask"][i], info["action_mask"])
            assert infos["scene_seed"][i] == info["scene_seed"]
    vec.close()


def test_the_vector_env_refuses_bad_actions():
    vec = gym.make_vec("afford/Grasp-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       config=SMALL)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        vec.step(np.zeros((3, 2), dtype=np.int64))
    with pytest.raises(afford.Error, match="outside the 48x36 image"):
        vec.step(np.array([[0, 0], [48, 0]]))


def test_with_yaws_world_i_grasps_as_the_single_env_with_the_hand_turned():
    vec = gym.make_vec("afford/Grasp-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       objects=["bat"], yaws=2)
    assert vec.single_action_space.nvec.tolist() == [160, 120, 2]
    _, infos = vec.reset(seed=3)
    assert infos["action_mask"].shape == (2, 2, 120, 160)
    single = gym.make("afford/Grasp-v0", objects=["bat"], yaws=2)
    single.reset(seed=3)
    # Scene 3's bat lies along world x under pixel 80,60: the turned hand (k = 1) holds it.
    actions = np.array([[80, 60, 1], [80, 60, 0]])
    _, rewards, _, _, infos = vec.step(actions)
    _, reward, _, _, info = single.step(actions[0])
    assert rewards[0] == reward == 1.0
    assert infos["final_info"]["yaw"][0] == info["yaw"] == np.pi / 2
    assert infos["final_info"]["yaw"][1] == 0.0
    with pytest.raises(ValueError, match=r"shape \(2, 3\)"):
        vec.step(np.array([[80, 60], [80, 60]]))
    with pytest.raises(afford.Error, match="yaw index 2"):
        vec.step(np.array([[80, 60, 2], [80, 60, 0]]))
    vec.close()


def same_step():
    return {"autoreset_mode": AutoresetMode.SAME_STEP}


def grasps(obs):
    """Each world's grasp at its object's mask centre."""
    pixels = []
    for mask in obs["mask"]:
        rows, cols = np.nonzero(mask)
        pixels.append([int(cols.mean()), int(rows.mean())] if len(rows) else [24, 18])
    return np.array(pixels)


def run_steps(vec, steps=3):
    """Resets with seed 7 and grasps `steps` times; returns every (obs, rewards, infos)."""
    obs, infos = vec.reset(seed=7)
    out = [(obs, None, infos)]
    for _ in range(steps):
        obs, rewards, _, _, infos = vec.step(grasps(obs))
        out.append((obs, rewards, infos))
    return out


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_gymnasium_s_sync_and_async_vector_envs_give_the_native_vector_env_s_bytes(mode):
    native = gym.make_vec("afford/Grasp-v0", num_envs=2, vectorization_mode="vector_entry_point",
                          config=SMALL)
    expected = run_steps(native)
    native.close()
    vec = gym.make_vec("afford/Grasp-v0", num_envs=2, vectorization_mode=mode, config=SMALL,
                       vector_kwargs=same_step())
    got = run_steps(vec)
    vec.close()
    for (obs, rewards, infos), (want_obs, want_rewards, want_infos) in zip(got, expected):
        assert all(np.array_equal(obs[k], want_obs[k]) for k in obs)
        assert rewards is None or np.array_equal(rewards, want_rewards)
        assert infos["scene_seed"].dtype == np.uint64
        assert np.array_equal(infos["scene_seed"], want_infos["scene_seed"])
        # The top level is the next scene's: no grasp keys outside final_info.
        assert "success" not in infos and "reason" not in infos and "pixel" not in infos
        if rewards is not None:
            final = infos["final_info"]
            assert list(final["reason"]) == list(want_infos["final_info"]["reason"])
            assert np.array_equal(final["success"], rewards == 1.0)
            assert final["scene_seed"].dtype == np.uint64


def test_by_default_the_step_after_a_grasp_only_resets():
    vec = gym.make_vec("afford/Grasp-v0", num_envs=2, vectorization_mode="sync", config=SMALL)
    obs, _ = vec.reset(seed=7)
    obs, _, terminations, _, infos = vec.step(grasps(obs))
    assert terminations.all() and infos["_success"].all()
    obs, rewards, terminations, _, infos = vec.step(grasps(obs))
    assert not terminations.any() and (rewards == 0).all()
    assert "success" not in infos and infos["_object"].all()
    vec.close()


def test_an_async_vector_env_closes_after_a_failed_step():
    vec = gym.make_vec("afford/Grasp-v0", num_envs=2, vectorization_mode="async", config=SMALL,
                       vector_kwargs=same_step())
    vec.reset(seed=0)
    with warnings.catch_warnings():
        # Gymnasium logs a worker's error as a warning.
        warnings.simplefilter("ignore")
        with pytest.raises(afford.Error, match="outside the 48x36 image"):
            vec.step(np.array([[0, 0], [48, 0]]))
        closing = threading.Thread(target=vec.close)
        closing.start()
        closing.join(60)
    assert not closing.is_alive(), "close() hangs"


@pytest.mark.parametrize("vector", [False, True])
def test_a_pickled_env_is_a_new_world_of_the_same_arguments(vector):
    if vector:
        env = gym.make_vec("afford/Grasp-v0", num_envs=2, vectorization_mode="vector_entry_point",
                           config=SMALL, objects="mug,ball")
    else:
        env = gym.make("afford/Grasp-v0", config=SMALL, objects="mug,ball", yaws=2)
    env.reset(seed=5)
    copy = pickle.loads(pickle.dumps(env))
    (obs, info), (obs2, info2) = env.reset(seed=9), copy.reset(seed=9)
    assert all(np.array_equal(obs[k], obs2[k]) for k in obs)
    assert np.array_equal(info["scene_seed"], info2["scene_seed"])
    action = env.action_space.sample()
    stepped, stepped2 = env.step(action), copy.step(action)
    assert all(np.array_equal(stepped[0][k], stepped2[0][k]) for k in stepped[0])
    assert np.array_equal(stepped[1], stepped2[1])
    env.close()
    copy.close()


def test_an_unpickled_env_passes_gymnasium_s_checker():
    env = gym.make("afford/Grasp-v0", config=SMALL, objects="train", render_mode="rgb_array")
    env = pickle.loads(pickle.dumps(env))
    check_env(env.unwrapped)
    env.close()
