"""Explorers from Python: the CLI's run folder, Python strategies, their errors."""

import numpy as np
import pytest

import afford

RESULT_FILES = ["config.toml", "trials.jsonl", "train.csv", "metrics.csv", "model.json"]
SMALL = dict(trials=4, seed=2, objects="ball,mug", stride=6)


def test_a_built_in_strategy_writes_the_cli_run_folder(cli, tmp_path):
    cli("explore", "--strategy", "ucb", "--kappa", "1.5", "--trials", 4, "--seed", 2,
        "--objects", "ball,mug", "--stride", 6, "--quiet", "--out", tmp_path / "cli")
    run = afford.explore("ucb", kappa=1.5, out=tmp_path / "py", **SMALL)
    for name in RESULT_FILES:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert run.summary["trials"] == 4 and len(run.trials) == 4
    memory = afford.explore("ucb", kappa=1.5, **SMALL)
    assert memory.trials == run.trials
    assert np.array_equal(memory.model.weights, run.model.weights)


def greedy_with_noise(posteriors, candidates, trial, rng):
    assert candidates.shape == (len(posteriors.mean), 2) and candidates.dtype == np.int64
    return int(np.argmax(posteriors.mean + 1e-3 * rng.random(len(posteriors.mean))))


def test_a_python_strategy_is_reproducible_and_draws_per_trial():
    first = afford.explore(greedy_with_noise, **SMALL)
    again = afford.explore(greedy_with_noise, **SMALL)
    assert first.trials == again.trials
    assert {t["strategy"] for t in first.trials} == {"python"}
    draws = []
    afford.explore(lambda p, c, t, rng: draws.append(rng.random()) or 0, **SMALL)
    assert len(set(draws)) == 4
    other = []
    afford.explore(lambda p, c, t, rng: other.append(rng.random()) or 0, **{**SMALL, "seed": 3})
    assert other != draws


@pytest.mark.parametrize(
    "strategy, message",
    [
        (lambda p, c, t, r: 1 / 0 if t == 2 else 0, "trial 2: ZeroDivisionError"),
        (lambda p, c, t, r: "left" if t == 2 else 0, "trial 2: TypeError: the strategy returned 'left'"),
        (lambda p, c, t, r: 10**9 if t == 2 else 0, "trial 2: IndexError: the strategy returned index"),
        (lambda p, c, t, r: True if t == 2 else 0, "trial 2: TypeError"),
    ],
)
def test_a_failing_strategy_stops_the_run_naming_the_trial(strategy, message):
    with pytest.raises(afford.ExploreError, match=message) as caught:
        afford.explore(strategy, **SMALL)
    assert caught.value.trial == 2
    assert [t["trial"] for t in caught.value.trials] == [0, 1]


def test_bad_options_raise_the_cli_line(tmp_path):
    with pytest.raises(afford.Error, match="unknown strategy 'best'"):
        afford.explore("best", trials=1)
    with pytest.raises(afford.Error, match="unexpected argument '--colour'"):
        afford.explore("greedy", trials=1, colour="red")
    with pytest.raises(afford.Error, match="--kappa applies to ucb only"):
        afford.explore("greedy", trials=1, kappa=2.0)
    with pytest.raises(afford.Error, match="unknown object 'teapot'"):
        afford.explore("greedy", trials=1, objects="teapot")
    with pytest.raises(ValueError, match="Python strategy"):
        afford.explore(greedy_with_noise, trials=1, out=tmp_path / "x")
    with pytest.raises(TypeError):
        afford.explore(3, trials=1)
