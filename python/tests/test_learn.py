"""A grasp log of your own: a session's trials exported as a log with its images give back the
session's training set and `afford learner fit`'s model; bad rows are refused naming them."""

import csv
import json
import re
import subprocess

import numpy as np
import pytest

import afford
from test_session import CONFIG, drive

FIT = ["--standardize", "--restarts", "2", "--seed", "4"]


@pytest.fixture
def session_dir(tmp_path):
    config = tmp_path / "session.toml"
    config.write_text(CONFIG)
    session = afford.Session(tmp_path / "session", config=config)
    drive(session, afford.GraspEnv(config=session.env_config), session.trials)
    return session.dir


def export_log(session_dir, path):
    """The session's learned trials as a grasp log: image, reached pixel, yaw, outcome."""
    with open(path, "w", newline="") as out:
        log = csv.writer(out)
        log.writerow(["image", "u", "v", "yaw", "success", "depth", "camera"])
        for line in (session_dir / "trials.jsonl").read_text().splitlines():
            record = json.loads(line)
            if record.get("actual_pixel") is None or record["reason"] == "invalid":
                continue
            name = f"{record['trial']:06}"
            log.writerow([f"{name}.png", *record["actual_pixel"], record.get("yaw", 0.0),
                          int(record["success"]), f"{name}-depth.npy", f"{name}-camera.json"])


def test_a_log_of_a_sessions_trials_gives_its_training_set_and_the_fit_of_it(
        cli, session_dir, tmp_path):
    log = tmp_path / "grasps.csv"
    export_log(session_dir, log)
    images = session_dir / "images"
    x, s, u = afford._native.grasp_log(str(log), str(images))
    train = np.loadtxt(session_dir / "train.csv", delimiter=",", skiprows=1, ndmin=2)
    assert np.array_equal(x, train[:, :-2])
    assert np.array_equal(s, train[:, -2]) and np.array_equal(u, train[:, -1])
    cli("learn", "--log", log, "--images", images, *FIT, "--out", tmp_path / "learned.json")
    cli("learner", "fit", "--train", session_dir / "train.csv", *FIT, "--out", tmp_path / "fit.json")
    assert (tmp_path / "learned.json").read_bytes() == (tmp_path / "fit.json").read_bytes()
    afford.learn(log, images, out=tmp_path / "py.json", standardize=True, restarts=2, seed=4)
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "fit.json").read_bytes()


@pytest.mark.parametrize("row, message", [
    (["missing.png", 3, 4, 0, 1], "grasps.csv:3: image .*missing.png: no such file"),
    (["000000.png", 500, 4, 0, 1], "grasps.csv:3: pixel \\(500, 4\\) is outside the"),
    (["000000.png", 3, 4, 0, 2], "grasps.csv:3: success '2' is not 1 or 0"),
])
def test_a_bad_row_is_refused_naming_it(afford_bin, session_dir, tmp_path, row, message):
    log = tmp_path / "grasps.csv"
    log.write_text("image,u,v,yaw,success\n000000.png,3,4,0,1\n" + ",".join(map(str, row)) + "\n")
    out = tmp_path / "m.json"
    done = subprocess.run([str(afford_bin), "learn", "--log", str(log), "--images",
                           str(session_dir / "images"), "--out", str(out)],
                          capture_output=True, text=True)
    assert done.returncode == 2 and not out.exists()
    assert len(done.stderr.splitlines()) == 1
    assert re.search(message, done.stderr), done.stderr
    with pytest.raises(afford.Error, match=message):
        afford.learn(log, session_dir / "images", out=out)
    assert not out.exists()
