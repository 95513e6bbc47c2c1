"""The native vector environment: world i is the single env seeded seed + i, SAME_STEP."""

import gymnasium as gym
import numpy as np
import pytest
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
