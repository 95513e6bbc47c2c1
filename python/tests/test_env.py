"""The Gymnasium environment afford/Grasp-v0: the checker, the spaces, the CLI's bytes, bad input."""

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import afford
from conftest import REPO, read_png

SMALL = {"camera": {"width": 64, "height": 48}}
TRAIN = ["blue_ball", "pink_box", "plastic_bottle", "mug", "steam_iron", "rubber_duck"]


def make(**kwargs):
    return gym.make("afford/Grasp-v0", **kwargs)


def test_the_checker_passes_without_any_warning():
    env = make(render_mode="rgb_array")
    check_env(env.unwrapped)
    env.close()


def test_spaces_and_one_grasp_per_episode():
    env = make(config=SMALL, objects=["mug", "ball"], noise=0.0)
    space = env.observation_space
    assert space["rgb"].shape == (48, 64, 3) and space["rgb"].dtype == np.uint8
    assert space["depth"].high.max() == afford.DEPTH_FAR
    assert env.action_space.nvec.tolist() == [64, 48]
    obs, info = env.reset(seed=4)
    assert obs in space
    mask = info["action_mask"]
    assert mask.dtype == bool and mask.shape == (48, 64) and mask.any()
    v, u = np.argwhere(mask)[0]
    obs, reward, terminated, truncated, info = env.step(np.array([u, v]))
    assert obs in space
    assert reward in (0.0, 1.0) and terminated and not truncated
    assert info["pixel"] == (u, v) and info["reason"] in (
        "success", "missed", "slipped", "blocked", "invalid")
    assert info["success"] == (reward == 1.0)
    with pytest.raises(afford.Error, match="the episode is over"):
        env.step(np.array([u, v]))


def test_a_seeded_reset_gives_the_bytes_of_afford_render(cli, tmp_path):
    cli("render", "--object", "mug", "--seed", 11, "--out", tmp_path / "rgb.png",
        "--depth", tmp_path / "d.npy", "--mask", tmp_path / "m.png")
    env = make(render_mode="rgb_array")
    obs, info = env.reset(seed=11, options={"object": "mug"})
    assert info["object"] == "mug"
    assert np.array_equal(obs["rgb"], read_png(tmp_path / "rgb.png"))
    depth = np.load(tmp_path / "d.npy")
    assert np.array_equal(obs["depth"], np.where(np.isinf(depth), afford.DEPTH_FAR, depth))
    assert np.array_equal(obs["mask"] != 0, read_png(tmp_path / "m.png")[..., 0] == 255)
    assert np.array_equal(env.render(), obs["rgb"])
    again, _ = env.reset(seed=11, options={"object": "mug"})
    assert all(np.array_equal(again[k], obs[k]) for k in obs)


def test_recorded_frames_are_the_grasp_film_of_afford_grasp(cli, tmp_path):
    out = json.loads(cli("grasp", "--object", "ball", "--seed", 2, "--pixel", "80,60",
                         "--frames", tmp_path))
    env = make(record_frames=True)
    env.reset(seed=2, options={"object": "ball"})
    _, reward, _, _, info = env.step(np.array([80, 60]))
    frames = info["frames"]
    assert frames.dtype == np.uint8 and frames.shape[1:] == (120, 160, 3)
    assert frames.shape[0] == out["frames"]
    assert np.array_equal(frames[0], read_png(tmp_path / "frame_0000.png"))
    assert reward == out["reward"] and info["reason"] == out["reason"]
    assert list(info["actual_pixel"]) == out["actual_pixel"] and info["lift"] == out["lift"]


def test_bad_input_raises_the_cli_line():
    env = make(config=SMALL)
    env.reset(seed=0)
    with pytest.raises(afford.Error, match=r"pixel \[64, 0\] is outside the 64x48 image"):
        env.step(np.array([64, 0]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.array([1, 2, 3]))
    with pytest.raises(TypeError, match="integers"):
        env.step(np.array([1.5, 2.0]))
    with pytest.raises(afford.Error, match="unknown object `teapot`"):
        make(objects=["teapot"])
    with pytest.raises(afford.Error, match="unknown field `fingers`"):
        make(config={"hand": {"fingers": 3}})
    with pytest.raises(afford.Error, match="hand.closing_force"):
        make(config={"hand": {"closing_force": -1.0}})
    with pytest.raises(ValueError, match="unknown key 'colour'"):
        env.reset(options={"colour": "red"})
    with pytest.raises(afford.Error, match="unknown object"):
        env.reset(seed=0, options={"object": "teapot"})
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)


def test_an_env_toml_path_is_read_with_its_line(tmp_path):
    path = tmp_path / "ENV.toml"
    path.write_text("noise = 0.02\n[hand]\nfingers = 3\n")
    with pytest.raises(afford.Error, match=r"ENV.toml:3:"):
        make(config=path)
    path.write_text("noise = 0.0\n[camera]\nwidth = 32\nheight = 24\n")
    env = make(config=path)
    assert env.action_space.nvec.tolist() == [32, 24]


def test_a_ray_that_meets_nothing_reads_depth_far(cli, tmp_path):
    (tmp_path / "ENV.toml").write_text("[camera]\ndistance = 1.0\n")
    cli("render", "--object", "mug", "--seed", 1, "--config", tmp_path / "ENV.toml",
        "--out", tmp_path / "rgb.png", "--depth", tmp_path / "d.npy")
    depth = np.load(tmp_path / "d.npy")
    env = make(config=tmp_path / "ENV.toml")
    obs, _ = env.reset(seed=1, options={"object": "mug"})
    assert np.isinf(depth).any()
    assert np.array_equal(obs["depth"] == afford.DEPTH_FAR, np.isinf(depth))
    assert obs in env.observation_space


def test_a_user_catalogue_gives_the_bytes_of_afford_render_catalogue(cli, tmp_path):
    catalogue = REPO / "experiments" / "examples" / "objects" / "catalogue.toml"
    cli("render", "--catalogue", catalogue, "--object", "mesh_mug", "--seed", 2,
        "--out", tmp_path / "rgb.png")
    env = make(catalogue=catalogue, objects=["pill_bottle", "mesh_mug"])
    obs, info = env.reset(seed=2, options={"object": "mesh_mug"})
    assert np.array_equal(obs["rgb"], read_png(tmp_path / "rgb.png"))
    assert set(np.unique(obs["mask"])) <= {0, 17}  # the 17th object of the catalogue in use
    with pytest.raises(afford.Error, match="nowhere.toml"):
        make(catalogue=tmp_path / "nowhere.toml")


def test_a_randomised_world_reports_what_each_scene_drew():
    config = dict(SMALL, randomize={"scale": [0.9, 1.1], "table_colour": [[100, 100, 100], [200, 200, 200]]})
    env = make(config=config, objects=["mug"])
    _, info = env.reset(seed=3)
    drawn = info["randomization"]
    assert 0.9 <= drawn["scale"] <= 1.1
    assert len(drawn["table_colour"]) == 3 and all(100 <= c <= 200 for c in drawn["table_colour"])
    _, again = make(config=config, objects=["mug"]).reset(seed=3)
    assert again["randomization"] == drawn
    assert "randomization" not in make(config=SMALL).reset(seed=3)[1]


def test_the_yaw_is_part_of_the_action_with_more_than_one_orientation(cli):
    env = make(objects=["bat"], yaws=2)
    assert env.action_space.nvec.tolist() == [160, 120, 2]
    _, info = env.reset(seed=3)
    mask = info["action_mask"]
    assert mask.shape == (2, 120, 160) and np.array_equal(mask[0], mask[1]) and mask.any()
    # The bat of scene 3 lies along world x under pixel 80,60: the hand turned a quarter
    # (k = 1 of 2) grasps it as `afford grasp --yaw 90` does.
    _, reward, _, _, info = env.step(np.array([80, 60, 1]))
    out = json.loads(cli("grasp", "--object", "bat", "--seed", 3, "--pixel", "80,60",
                         "--yaw", 90))
    assert reward == out["reward"] == 1.0
    assert info["yaw"] == out["yaw"] == np.pi / 2
    env.reset(seed=3)
    with pytest.raises(afford.Error, match="yaw index 2"):
        env.step(np.array([80, 60, 2]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.array([80, 60]))
    # One orientation keeps the two-part action and the (H, W) mask.
    plain = make(objects=["bat"])
    assert plain.action_space.nvec.tolist() == [160, 120]
    assert plain.reset(seed=3)[1]["action_mask"].shape == (120, 160)
    with pytest.raises(ValueError, match="yaws: 0"):
        make(yaws=0)


def test_objects_take_set_labels_as_the_cli_does():
    train = make(config=SMALL, objects="train")
    named = make(config=SMALL, objects=TRAIN)
    assert json.loads(train.unwrapped._native.config_json())["objects"] == TRAIN
    for seed in range(3):
        obs, info = train.reset(seed=seed)
        same, same_info = named.reset(seed=seed)
        assert info["object"] == same_info["object"]
        assert np.array_equal(obs["rgb"], same["rgb"])


def test_a_user_catalogue_s_own_set_label(tmp_path):
    objects = shutil.copytree(REPO / "experiments" / "examples" / "objects", tmp_path / "objects")
    path = objects / "catalogue.toml"
    path.write_text(path.read_text().replace('set = "test"', 'set = "mine"'))
    env = make(config=SMALL, catalogue=path, objects="mine")
    seen = {env.reset(seed=seed)[1]["object"] for seed in range(8)}
    assert seen == {"pill_bottle", "mesh_mug"}
    with pytest.raises(afford.Error, match="unknown object"):
        make(config=SMALL, catalogue=path, objects="yours")


def test_reset_s_info_has_the_scene_s_keys_and_step_s_the_grasp_s_too():
    env = make(config=SMALL)
    _, info = env.reset(seed=1)
    assert set(info) == {"object", "rest", "scene_seed", "action_mask"}
    assert isinstance(info["scene_seed"], np.uint64)
    _, _, _, _, info = env.step(np.array([32, 24]))
    assert {"success", "reason", "pixel", "actual_pixel", "actual_point", "lift", "steps",
            "yaw", "object", "rest", "scene_seed", "action_mask"} == set(info)
