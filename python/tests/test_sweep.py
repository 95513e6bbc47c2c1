"""afford.sweep on a local Ray of 2 CPUs (loopback only; one Ray for the module, stopped at its
end): the swept folder equals `afford compare`'s but for meta.json, after a worker that dies
(retried), after a driver killed mid-sweep (resumed), with a Python strategy (as
afford.compare), and a bad config or a failing task gives one line."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
ray = pytest.importorskip("ray")

import afford  # noqa: E402
from afford import _native, ray_sweep  # noqa: E402

OBJECTS = Path(__file__).resolve().parents[2] / "experiments" / "examples" / "objects"

# The world of afford_tests::tiny_compare with 2 entries × 2 seeds of 6 trials: 4 run units.
TINY = """seeds = 2
trials = 6
checkpoints = [0, 3, 6]

[[strategies]]
name = "random"

[[strategies]]
name = "ucb-k1"
kind = "ucb"
kappa = 1.0

[[battery]]
name = "novel"
objects = ["ball", "tea_box_1"]
poses = 1
candidates_per_scene = 4
truth_samples = 4

[[battery]]
name = "known"
objects = ["mug"]
poses = 1
candidates_per_scene = 4
truth_samples = 4

[analysis]
bootstrap_resamples = 200

[explore.refit]
first = 4

[explore.learner]
restarts = 0
max_iter = 30
"""
UNITS = 4


def tree(folder):
    """Every file of a folder but the meta.json files (wall times), by relative path."""
    return {
        p.relative_to(folder): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != "meta.json"
    }


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING")
    try:
        yield ray.get_runtime_context().gcs_address
    finally:
        ray.shutdown()


@pytest.fixture(scope="module")
def config(tmp_path_factory):
    path = tmp_path_factory.mktemp("config") / "tiny.toml"
    path.write_text(TINY)
    return path


def compared(afford_bin, config, root):
    """The files (as `tree` gives them) of the folder `afford compare` writes for `config`,
    run in `root` with a cache of its own."""
    done = subprocess.run(
        [afford_bin, "compare", "--config", config, "--out", root / "cli"]
        + ["--cache", root / "cache"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    return tree(root / "cli")


@pytest.fixture(scope="module")
def expected(config, afford_bin, tmp_path_factory):
    """The folder `afford compare` writes for the tiny config."""
    return compared(afford_bin, config, tmp_path_factory.mktemp("cli"))


def test_sweep_equals_compare(local_ray, config, expected, tmp_path, capfd):
    study = afford.sweep(config, tmp_path / "swept", cache=tmp_path / "cache")
    assert tree(tmp_path / "swept") == expected
    assert study.dir == tmp_path / "swept" and study.summary
    err = capfd.readouterr().err
    assert f"{UNITS}/{UNITS} units done" in err
    # A second sweep reuses the driver's cache: no battery task, the same folder.
    afford.sweep(config, tmp_path / "again", cache=tmp_path / "cache")
    assert tree(tmp_path / "again") == expected


def test_a_dead_worker_is_retried(local_ray, config, expected, tmp_path, monkeypatch):
    marker = tmp_path / "crashed"
    monkeypatch.setenv(ray_sweep.CRASH_ONCE_ENV, str(marker))
    afford.sweep(config, tmp_path / "swept", cache=tmp_path / "cache")
    assert marker.exists()
    assert tree(tmp_path / "swept") == expected


def test_a_killed_driver_resumes(local_ray, config, expected, tmp_path, capfd):
    out = tmp_path / "swept"
    env = dict(os.environ, **{ray_sweep.KILL_AFTER_ENV: "2"})
    command = [sys.executable, "-m", "afford.sweep", "--config", config, "--out", out]
    command += ["--cache", tmp_path / "cache", "--address", local_ray]
    killed = subprocess.run(command, env=env, capture_output=True, text=True)
    assert killed.returncode == -9, killed.stderr
    assert not (out / "metrics.csv").exists()
    finished = sorted(p.parent.name for p in out.glob("runs/*/checkpoints.csv"))
    assert len(finished) == 2
    capfd.readouterr()
    afford.sweep(config, out, resume=True, cache=tmp_path / "cache")
    assert f"{UNITS} units, 2 already done, 2 to run" in capfd.readouterr().err
    assert tree(out) == expected


def test_a_folder_holding_a_run_needs_resume(local_ray, config, tmp_path):
    afford.sweep(config, tmp_path / "swept", cache=tmp_path / "cache")
    with pytest.raises(afford.Error, match="already holds a run"):
        afford.sweep(config, tmp_path / "swept", cache=tmp_path / "cache")


def test_a_bad_config_is_one_line_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.replace("seeds = 2", "seeds = -1"))
    done = subprocess.run(
        [sys.executable, "-m", "afford.sweep", "--config", bad, "--out", tmp_path / "out"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert done.stderr.startswith("afford: error: ") and done.stderr.count("\n") == 1, done.stderr
    assert not (tmp_path / "out").exists()


def test_a_failing_task_stops_with_its_one_line(local_ray):
    task_of = ray.remote(max_retries=0)(ray_sweep.run_unit)
    task = task_of.remote("seeds = -1", "random__0", 1, [], [], None)
    with pytest.raises(afford.Error) as stopped:
        ray_sweep.get(ray, task, "unit random__0", {})
    message = str(stopped.value)
    assert message.startswith("unit random__0: sweep config.toml") and "\n" not in message, message


def test_a_python_strategy_is_swept_as_compare_runs_it(local_ray, config, tmp_path):
    def noisy_greedy(posteriors, candidates, trial, rng):
        return int((posteriors.mean + 1e-3 * rng.random(len(posteriors.mean))).argmax())

    strategies = {"noisy": noisy_greedy}
    afford.compare(config, tmp_path / "compared", strategies=strategies, cache=tmp_path / "c1")
    afford.sweep(config, tmp_path / "swept", strategies=strategies, cache=tmp_path / "c2")
    assert (tmp_path / "swept" / "runs" / "noisy__0" / "checkpoints.csv").exists()
    assert tree(tmp_path / "swept") == tree(tmp_path / "compared")


@pytest.fixture(scope="module")
def mesh_config(tmp_path_factory):
    """The tiny config on a user catalogue with a mesh object (an OBJ naming a material
    library), in a folder of its own."""
    root = tmp_path_factory.mktemp("mesh")
    shutil.copytree(OBJECTS, root / "objects")
    obj = root / "objects" / "mug.obj"
    obj.write_text("mtllib mug.mtl\nusemtl glaze\n" + obj.read_text())
    (root / "objects" / "mug.mtl").write_text("newmtl glaze\nKd 0.8 0.2 0.1\n")
    text = TINY.replace('objects = ["mug"]', 'objects = ["mesh_mug"]')
    text += '\n[explore.env]\ncatalogue = "objects/catalogue.toml"\n'
    path = root / "mesh.toml"
    path.write_text(text)
    return path


def test_a_task_reads_the_files_it_is_shipped_not_the_disk(mesh_config, tmp_path):
    plan = _native.SweepPlan(config_path=mesh_config)
    objects = mesh_config.parent / "objects"
    assert plan.files == [str(objects / "catalogue.toml"), str(objects / "mug.obj"),
                          str(objects / "mug.mtl")]
    files = plan.file_bytes()
    known = next(b for b in plan.batteries if b[2] == "known")
    built = _native.sweep_battery_scenes(plan.config, known[0], known[1], [0], 1, files)
    # A worker without the driver's disk: the files are gone, the shipped bytes suffice.
    objects.rename(tmp_path / "elsewhere")
    try:
        assert _native.sweep_battery_scenes(
            plan.config, known[0], known[1], [0], 1, files) == built
        with pytest.raises(afford.Error, match="catalogue.toml.*cannot read"):
            _native.sweep_battery_scenes(plan.config, known[0], known[1], [0], 1)
    finally:
        (tmp_path / "elsewhere").rename(objects)


def test_a_sweep_with_a_user_mesh_equals_compare(local_ray, mesh_config, afford_bin, tmp_path):
    expected = compared(afford_bin, mesh_config, tmp_path)
    afford.sweep(mesh_config, tmp_path / "swept", cache=tmp_path / "c2")
    assert tree(tmp_path / "swept") == expected
