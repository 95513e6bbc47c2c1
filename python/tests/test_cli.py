"""The command line in the package: the `afford` console script against the cargo binary
(same bytes), and the catalogue, default configurations and ground truth as calls."""

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import afford

SCRIPT = Path(sys.executable).parent / "afford"
TINY_COMPARE = """
seeds = 1
trials = 2
checkpoints = [0, 2]
strategies = [{ name = "random" }, { name = "greedy" }]

[[battery]]
name = "novel"
objects = ["ball"]
poses = 1
candidates_per_scene = 2
truth_samples = 2

[analysis]
bootstrap_resamples = 20

[explore.learner]
restarts = 0
max_iter = 5
"""


def tree(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name not in ("meta.json", ".lock")}


def both(afford_bin, tmp_path, *args):
    """Runs `afford ARGS` as the console script and as the cargo binary, each in its own
    folder (`{out}` in an argument is that folder); returns both outcomes."""
    outcomes = []
    for name, program in (("script", SCRIPT), ("binary", afford_bin)):
        folder = tmp_path / name
        folder.mkdir()
        argv = [str(program), *(str(a).replace("{out}", str(folder)) for a in args)]
        outcomes.append((folder, subprocess.run(argv, capture_output=True)))
    return outcomes


def test_the_console_script_renders_the_bytes_of_the_binary(afford_bin, tmp_path):
    assert SCRIPT.is_file(), "pip install ./python installs the console script"
    (a, script), (b, binary) = both(afford_bin, tmp_path, "render", "--object", "mug", "--seed", 3,
                                    "--out", "{out}/rgb.png", "--depth", "{out}/d.npy",
                                    "--mask", "{out}/m.png", "--camera", "{out}/c.json")
    assert script.returncode == binary.returncode == 0, script.stderr
    assert script.stdout == binary.stdout
    assert tree(a) == tree(b) and len(tree(a)) == 4


def test_the_console_script_compares_to_the_bytes_of_the_binary(afford_bin, tmp_path):
    config = tmp_path / "tiny.toml"
    config.write_text(TINY_COMPARE)
    (a, script), (b, binary) = both(afford_bin, tmp_path, "compare", "--config", config, "--jobs", 1,
                                    "--cache", "{out}/cache", "--out", "{out}/cmp")
    assert script.returncode == binary.returncode == 0, script.stderr
    assert script.stdout.replace(bytes(a), b"") == binary.stdout.replace(bytes(b), b"")
    files = tree(a / "cmp")
    assert files == tree(b / "cmp") and Path("aggregate.csv") in files


def test_the_console_script_refuses_bad_input_as_the_binary_does(afford_bin, tmp_path):
    (_, script), (_, binary) = both(afford_bin, tmp_path, "truth", "--object", "mug",
                                    "--pixel", "1,1", "--samples", 0)
    assert script.returncode == binary.returncode == 2
    assert script.stderr == binary.stderr == b"afford: error: --samples 0: at least one sample is needed\n"


def test_objects_configs_and_truth_are_the_cli_s(cli):
    import json

    assert afford.objects() == json.loads(cli("objects", "--json"))
    assert afford.default_config("compare") == cli("compare", "--print-config")
    assert afford.default_config("reproduce") == cli("reproduce", "--print-config")
    explore = tomllib.loads(afford.default_config("explore"))
    assert explore["strategy"]["name"] == "greedy" and explore["trials"] == 100
    truth = afford.truth("mug", (80, 60), yaw=30.0, samples=4, seed=2)
    assert truth == json.loads(cli("truth", "--object", "mug", "--pixel", "80,60", "--yaw", 30,
                                   "--samples", 4, "--seed", 2))
    with pytest.raises(afford.ConfigError, match="--samples 0: at least one sample"):
        afford.truth("mug", (80, 60), samples=0)
    with pytest.raises(afford.ConfigError, match="one of"):
        afford.default_config("sweep")
