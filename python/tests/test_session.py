"""Ask/tell sessions from Python: driven by afford's own env they write `afford explore`'s run
folder, a kill between ask and tell resumes with the pending decision, bad inputs are refused
with the folder unchanged."""

import subprocess
import sys

import numpy as np
import pytest

import afford
from conftest import REPO

RESULT_FILES = ["config.toml", "trials.jsonl", "train.csv", "metrics.csv", "model.json"]
CONFIG = """\
trials = 4
seed = 3

[strategy]
name = "thompson"

[candidates]
stride = 6

[refit]
first = 3

[env]
objects = ["ball", "mug"]
"""


@pytest.fixture
def config(tmp_path):
    path = tmp_path / "session.toml"
    path.write_text(CONFIG)
    return path


def drive(session, env, upto):
    """Render the trial's scene, ask, grasp at the answer, tell; until `upto` trials are told."""
    while session.told < upto:
        observation, _ = env.reset(seed=session.scene_seed())
        grasp = session.pending or session.ask(
            observation["rgb"], observation["depth"], observation["mask"], camera=env.camera)
        _, _, _, _, info = env.step((grasp.u, grasp.v))
        session.tell(info["success"], info=info)


def same_results(a, b):
    for name in RESULT_FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_a_session_driven_by_the_env_writes_the_explore_run_folder(cli, config, tmp_path):
    session = afford.Session(tmp_path / "session", config=config)
    env = afford.GraspEnv(config=session.env_config)
    drive(session, env, session.trials)
    assert session.done and session.pending is None
    cli("explore", "--config", config, "--quiet", "--out", tmp_path / "cli")
    same_results(tmp_path / "session", tmp_path / "cli")
    afford.explore("thompson", trials=None, seed=None, config=config, out=tmp_path / "py")
    same_results(tmp_path / "session", tmp_path / "py")
    assert (tmp_path / "session" / "images" / "000003-depth.npy").is_file()


def test_the_ask_tell_example_writes_the_explore_run_folder(cli, tmp_path):
    example = REPO / "experiments" / "examples" / "ask_tell.py"
    args = ["--strategy", "ucb", "--seed", "1", "--trials", "3", "--yaws", "2"]
    done = subprocess.run([sys.executable, str(example), "--out", str(tmp_path / "ex"), *args],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("trial ") == 3
    cli("explore", *args, "--quiet", "--out", tmp_path / "cli")
    same_results(tmp_path / "ex", tmp_path / "cli")


KILL_AFTER_ASK = """
import os, signal, sys
import afford
session = afford.Session(sys.argv[1], config=sys.argv[2])
env = afford.GraspEnv(config=session.env_config)
while True:
    observation, _ = env.reset(seed=session.scene_seed())
    grasp = session.ask(observation["rgb"], observation["depth"], camera=env.camera)
    if grasp.trial == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    _, _, _, _, info = env.step((grasp.u, grasp.v))
    session.tell(info["success"], info=info)
"""


def test_a_session_killed_between_ask_and_tell_resumes_with_its_pending_decision(
        cli, config, tmp_path):
    out = tmp_path / "session"
    done = subprocess.run([sys.executable, "-c", KILL_AFTER_ASK, str(out), str(config)])
    assert done.returncode == -9
    session = afford.Session(out, resume=True)
    assert session.told == 2 and session.pending.trial == 2
    drive(session, afford.GraspEnv(config=session.env_config), session.trials)
    cli("explore", "--config", config, "--quiet", "--out", tmp_path / "cli")
    same_results(out, tmp_path / "cli")


def folder_bytes(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_bad_inputs_are_refused_and_leave_the_folder_unchanged(config, tmp_path):
    session = afford.Session(tmp_path / "s", config=config)
    env = afford.GraspEnv(config=session.env_config)
    observation, _ = env.reset(seed=session.scene_seed())
    rgb, depth = observation["rgb"], observation["depth"]

    def refused(call, message):
        before = folder_bytes(tmp_path / "s")
        with pytest.raises(afford.Error, match=message):
            call()
        assert folder_bytes(tmp_path / "s") == before

    refused(lambda: session.tell(1), "no ask awaits an outcome")
    refused(lambda: session.ask(rgb, depth), "depth: needs camera=")
    grasp = session.ask(rgb, depth, camera=env.camera)
    assert grasp.trial == 0 and len(grasp.candidates) > 0
    assert tuple(grasp.candidates[grasp.index][:2]) == (grasp.u, grasp.v)
    refused(lambda: session.ask(rgb), "awaits its outcome")
    refused(lambda: session.tell(2), "must be 1")
    refused(lambda: session.tell(1, "missed"), "contradicts")
    refused(lambda: session.tell(0, "dropped"), "not a reason")
    session.tell(0)
    refused(lambda: session.ask(rgb[:-2]), "the session's images are")
    with pytest.raises(TypeError, match="success"):
        session.tell("yes")
    with pytest.raises(afford.Error, match="--model"):
        afford.Session(tmp_path / "m", strategy="thompson", model="forest")


def test_a_session_takes_image_files_and_the_cli_reads_its_folder(cli, tmp_path):
    cli("render", "--object", "mug", "--out", tmp_path / "rgb.png", "--depth", tmp_path / "d.npy",
        "--camera", tmp_path / "c.json", "--mask", tmp_path / "m.png")
    session = afford.Session(tmp_path / "s", strategy="greedy", trials=2, yaws=2,
                             camera=tmp_path / "c.json", use_mask=True)
    grasp = session.ask(tmp_path / "rgb.png", tmp_path / "d.npy", tmp_path / "m.png")
    assert grasp.yaw in (0.0, np.pi / 2)
    record = session.tell(True)
    assert record["success"] and record["trial"] == 0
    del session
    cli("session", "ask", "--out", tmp_path / "s", "--image", tmp_path / "rgb.png",
        "--depth", tmp_path / "d.npy", "--camera", tmp_path / "c.json", "--mask", tmp_path / "m.png")
