"""Features and the smoothed Beta model: the CLI's numbers bit for bit, and bad input."""

import csv
import json

import gymnasium
import numpy as np
import pytest

import afford


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


@pytest.fixture(scope="module")
def scene(tmp_path_factory, afford_bin):
    import subprocess

    folder = tmp_path_factory.mktemp("scene")
    subprocess.run([str(afford_bin), "render", "--object", "ball", "--seed", "3",
                    "--out", str(folder / "rgb.png")], check=True)
    env = afford.GraspEnv()
    obs, info = env.reset(seed=3, options={"object": "ball"})
    return folder, obs["rgb"], info["action_mask"]


def test_names_are_the_bank_of_afford_features(cli):
    listed = [line.split(",")[1] for line in cli("features", "--list").splitlines()[1:]]
    assert afford.features.names() == listed
    assert len(listed) == 151
    assert afford.features.names("saturation,depth")[151] == "depth/" + listed[0]


def test_descriptors_and_maps_are_the_cli_numbers(cli, scene, tmp_path):
    folder, rgb, mask = scene
    pixels = np.argwhere(mask)[::40][:, ::-1]
    with open(tmp_path / "p.csv", "w") as f:
        f.write("u,v\n" + "".join(f"{u},{v}\n" for u, v in pixels))
    cli("features", "--image", folder / "rgb.png", "--pixels", tmp_path / "p.csv",
        "--out", tmp_path / "d.csv")
    header, rows = read_csv(tmp_path / "d.csv")
    expected = np.array([[float(x) for x in row[2:]] for row in rows])
    got = afford.features.describe(rgb, pixels)
    assert got.dtype == np.float64 and got.shape == (len(pixels), 151)
    assert np.array_equal(got, expected)
    cli("features", "--image", folder / "rgb.png", "--out", tmp_path / "maps.npy")
    maps = afford.features.bank(rgb)
    assert maps.dtype == np.float32 and maps.shape == (151, 120, 160)
    assert np.array_equal(maps, np.load(tmp_path / "maps.npy"))


def test_the_depth_channel_gives_the_cli_numbers(cli, tmp_path):
    cli("render", "--object", "mug", "--seed", 5, "--out", tmp_path / "rgb.png",
        "--depth", tmp_path / "depth.npy", "--camera", tmp_path / "camera.json")
    env = gymnasium.make("afford/Grasp-v0")
    obs, info = env.reset(seed=5, options={"object": "mug"})
    pixels = np.argwhere(info["action_mask"])[::60][:, ::-1]
    with open(tmp_path / "p.csv", "w") as f:
        f.write("u,v\n" + "".join(f"{u},{v}\n" for u, v in pixels))
    depth_flags = ["--channels", "saturation,depth", "--depth", tmp_path / "depth.npy",
                   "--camera", tmp_path / "camera.json"]
    cli("features", "--image", tmp_path / "rgb.png", "--pixels", tmp_path / "p.csv",
        *depth_flags, "--out", tmp_path / "d.csv")
    cli("features", "--image", tmp_path / "rgb.png", *depth_flags, "--out", tmp_path / "maps.npy")
    header, rows = read_csv(tmp_path / "d.csv")
    expected = np.array([[float(x) for x in row[2:]] for row in rows])
    assert header[2:] == afford.features.names(["saturation", "depth"])
    from_files = dict(channels="saturation,depth", depth=np.load(tmp_path / "depth.npy"),
                      camera=tmp_path / "camera.json")
    from_env = dict(channels=["saturation", "depth"], depth=obs["depth"], camera=env.unwrapped.camera)
    assert env.unwrapped.camera == json.loads((tmp_path / "camera.json").read_text())
    for given in (from_files, from_env):
        got = afford.features.describe(obs["rgb"], pixels, **given)
        assert got.shape == (len(pixels), 302) and np.array_equal(got, expected)
        maps = afford.features.bank(obs["rgb"], **given)
        assert maps.shape == (302, 120, 160) and np.array_equal(maps, np.load(tmp_path / "maps.npy"))
    env.close()
    rgb, depth = obs["rgb"], obs["depth"]
    with pytest.raises(afford.Error, match="the depth channel needs depth="):
        afford.features.bank(rgb, channels="depth")
    with pytest.raises(afford.Error, match="depth image has shape"):
        afford.features.bank(rgb, channels="depth", depth=depth[:10], camera=from_env["camera"])
    with pytest.raises(afford.Error, match="NaN"):
        afford.features.bank(rgb, channels="depth", depth=np.full_like(depth, np.nan),
                             camera=from_env["camera"])
    with pytest.raises(afford.Error, match="camera: not a camera"):
        afford.features.bank(rgb, channels="depth", depth=depth, camera={"fov": 1})
    with pytest.raises(afford.Error, match="unknown channel|channel"):
        afford.features.bank(rgb, channels="colour")


def test_features_refuse_bad_arrays(scene):
    _, rgb, _ = scene
    with pytest.raises(TypeError, match="uint8"):
        afford.features.bank(rgb.astype(np.float32))
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        afford.features.bank(rgb[..., :2])
    with pytest.raises(afford.Error, match=r"pixel \[160, 0\] is outside the 160x120 image"):
        afford.features.describe(rgb, [[160, 0]])
    with pytest.raises(TypeError, match="integers"):
        afford.features.describe(rgb, [[1.5, 2.0]])


def training_set(rng, n=40, d=5):
    x = rng.normal(size=(n, d))
    s = (x[:, 0] + 0.3 * rng.normal(size=n) > 0).astype(float)
    return x, s, 1.0 - s


def write_training(path, x, s, u):
    with open(path, "w") as f:
        f.write(",".join(f"x{j}" for j in range(x.shape[1])) + ",successes,failures\n")
        for row, si, ui in zip(x, s, u):
            f.write(",".join(repr(float(v)) for v in [*row, si, ui]) + "\n")


@pytest.mark.parametrize("standardize", [False, True])
def test_a_fit_is_the_cli_fit_bit_for_bit(cli, tmp_path, standardize):
    x, s, u = training_set(np.random.default_rng(5))
    write_training(tmp_path / "t.csv", x, s, u)
    flags = ["--standardize"] if standardize else []
    out = json.loads(cli("learner", "fit", "--train", tmp_path / "t.csv", "--restarts", 2,
                         "--seed", 9, "--prior", "1,2", "--out", tmp_path / "cli.json", *flags))
    model = afford.SmoothedBeta(prior=(1.0, 2.0))
    summary = model.fit(x, s, u, restarts=2, seed=9, standardize=standardize)
    assert summary["loss"] == out["loss"] and summary["active"] == out["active"]
    assert model.weights.tolist() == out["weights"]
    assert model.active_features == out["active"]
    model.save(tmp_path / "py.json")
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()

    q = np.random.default_rng(6).normal(size=(7, x.shape[1]))
    with open(tmp_path / "q.csv", "w") as f:
        f.write(",".join(f"x{j}" for j in range(x.shape[1])) + "\n")
        f.writelines(",".join(repr(float(v)) for v in row) + "\n" for row in q)
    cli("learner", "predict", "--model", tmp_path / "cli.json", "--query", tmp_path / "q.csv",
        "--out", tmp_path / "p.csv")
    header, rows = read_csv(tmp_path / "p.csv")
    expected = np.array([[float(v) for v in row] for row in rows])
    post = afford.SmoothedBeta.load(tmp_path / "cli.json").posterior(q)
    assert header == ["alpha", "beta", "mean", "var"]
    assert np.array_equal(np.column_stack(post), expected)


def test_adding_a_point_moves_the_posterior_and_survives_save_and_load(tmp_path):
    x, s, u = training_set(np.random.default_rng(1), n=20, d=3)
    model = afford.SmoothedBeta()
    model.fit(x, s, u, restarts=1)
    before = model.posterior(x[:1]).mean[0]
    model.add(x[0], 1.0, 0.0)
    assert model.n == 21 and model.posterior(x[:1]).mean[0] > before
    model.save(tmp_path / "m.json")
    loaded = afford.SmoothedBeta.load(tmp_path / "m.json")
    assert np.array_equal(loaded.posterior(x).mean, model.posterior(x).mean)
    fresh = afford.SmoothedBeta()
    fresh.add([0.0, 1.0], 2.0, 1.0)
    assert fresh.posterior([[5.0, 5.0]]).alpha[0] == 3.0


def test_the_model_refuses_bad_data(tmp_path):
    x, s, u = training_set(np.random.default_rng(2), n=10, d=2)
    bad = x.copy()
    bad[3, 1] = np.nan
    with pytest.raises(afford.Error, match="finite"):
        afford.SmoothedBeta().fit(bad, s, u)
    with pytest.raises(ValueError, match=r"shape \(10,\)"):
        afford.SmoothedBeta().fit(x, s[:5], u)
    with pytest.raises(TypeError, match="numbers"):
        afford.SmoothedBeta().fit(np.array([["a", "b"]]), [1.0], [0.0])
    with pytest.raises(afford.Error):
        afford.SmoothedBeta(prior=(0.0, 1.0))
    model = afford.SmoothedBeta()
    with pytest.raises(afford.Error, match="no data"):
        model.posterior(x)
    model.fit(x, s, u, restarts=1)
    with pytest.raises(afford.Error, match="2 features per row, the model has 2|3 features"):
        model.posterior(np.zeros((1, 3)))
    (tmp_path / "bad.json").write_text("{\"format\": 1}")
    with pytest.raises(afford.Error, match="bad.json"):
        afford.SmoothedBeta.load(tmp_path / "bad.json")


def test_a_model_of_channels_checks_its_descriptors_and_records_them(tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('[strategy]\nname = "greedy"\n[features]\nchannels = ["saturation", "depth"]\n')
    run = afford.explore(config=config, trials=3, seed=1, objects="mug", stride=8,
                         out=tmp_path / "run")
    loaded = afford.SmoothedBeta.load(tmp_path / "run" / "model.json")
    assert loaded.channels == ["saturation", "depth"] and run.model.channels == loaded.channels
    loaded.save(tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == (tmp_path / "run" / "model.json").read_bytes()
    model = afford.SmoothedBeta(channels=["saturation", "depth"])
    with pytest.raises(afford.Error, match="151 features per row, the channels saturation,depth give 302"):
        model.add(np.zeros(151), 1.0, 0.0)
    model.add(np.zeros(302), 1.0, 0.0)
    model.save(tmp_path / "two.json")
    assert json.loads((tmp_path / "two.json").read_text())["channels"] == ["saturation", "depth"]
    assert afford.SmoothedBeta().channels is None
    with pytest.raises(afford.Error, match="channel"):
        afford.SmoothedBeta(channels="colour")


@pytest.mark.parametrize("prior_precision", [None, 3.0])
def test_a_logistic_fit_is_the_cli_fit_bit_for_bit(cli, tmp_path, prior_precision):
    x, s, u = training_set(np.random.default_rng(7))
    write_training(tmp_path / "t.csv", x, s, u)
    flags = [] if prior_precision is None else ["--prior-precision", prior_precision]
    out = json.loads(cli("learner", "fit", "--model", "bayes-logistic", "--train",
                         tmp_path / "t.csv", "--out", tmp_path / "cli.json", *flags))
    model = afford.BayesLogistic.fit(x, s, u, prior_precision=prior_precision)
    assert model.prior_precision == out["prior_precision"]
    assert model.active_features == out["active"] and model.n == len(x)
    model.save(tmp_path / "py.json")
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    q = np.random.default_rng(8).normal(size=(5, x.shape[1]))
    post = afford.load_model(tmp_path / "cli.json").posterior(q)
    assert np.all((post.mean > 0) & (post.mean < 1) & (post.var < post.mean * (1 - post.mean)))
    before = model.posterior(q).mean.copy()
    model.add(q[0], 1.0, 0.0)
    assert model.n == len(x) + 1 and model.posterior(q).mean[0] > before[0]
    with pytest.raises(Exception, match="features"):
        model.add(q[0][:-1], 1.0, 0.0)


def test_an_explorer_with_the_logistic_learner_returns_it(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text('[learner]\nmodel = "bayes-logistic"\n')
    run = afford.explore("thompson", trials=4, seed=1, out=tmp_path / "run", config=config)
    assert isinstance(run.model, afford.BayesLogistic) and run.model.n <= 4
    in_memory = afford.explore("thompson", trials=4, seed=1, config=config)
    assert isinstance(in_memory.model, afford.BayesLogistic)
    assert [t["pixel"] for t in in_memory.trials] == [t["pixel"] for t in run.trials]
