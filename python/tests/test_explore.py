"""Explorers from Python: the CLI's run folder, Python strategies, their errors."""

import subprocess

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


def test_a_python_strategy_sees_each_candidate_yaw_and_its_choice_is_grasped():
    seen = []

    def most_turned(posteriors, candidates, trial, rng):
        assert candidates.shape == (len(posteriors.mean), 3) and candidates.dtype == np.float64
        seen.append(sorted(set(candidates[:, 2])))
        return int(np.argmax(candidates[:, 2]))

    run = afford.explore(most_turned, yaws=4, **SMALL)
    assert seen == [[k * np.pi / 4 for k in range(4)]] * 4
    assert [t["yaw"] for t in run.trials] == [3 * np.pi / 4] * 4


@pytest.mark.parametrize(
    "strategy, message",
    [
        (lambda p, c, t, r: 1 / 0 if t == 2 else 0, "trial 2: ZeroDivisionError"),
        (lambda p, c, t, r: "left" if t == 2 else 0, "trial 2: TypeError: the strategy returned 'left'"),
        (lambda p, c, t, r: 10**9 if t == 2 else 0, "trial 2: IndexError: the strategy returned index"),
        (lambda p, c, t, r: True if t == 2 else 0, "trial 2: TypeError"),
    ],
)
@pytest.mark.parametrize("in_folder", [False, True])
def test_a_failing_strategy_stops_the_run_naming_the_trial(strategy, message, in_folder, tmp_path):
    out = tmp_path / "run" if in_folder else None
    with pytest.raises(afford.ExploreError, match=message) as caught:
        afford.explore(strategy, out=out, **SMALL)
    assert caught.value.trial == 2
    assert [t["trial"] for t in caught.value.trials] == [0, 1]
    if in_folder:
        assert len((out / "trials.jsonl").read_text().splitlines()) == 2


def test_bad_options_raise_the_cli_line(tmp_path):
    with pytest.raises(afford.Error, match="unknown strategy 'best'"):
        afford.explore("best", trials=1)
    with pytest.raises(TypeError, match="'colour'"):
        afford.explore("greedy", trials=1, colour="red")
    with pytest.raises(afford.Error, match="--kappa applies to ucb only"):
        afford.explore("greedy", trials=1, kappa=2.0)
    with pytest.raises(afford.Error, match="unknown object 'teapot'"):
        afford.explore("greedy", trials=1, objects="teapot")
    with pytest.raises(TypeError):
        afford.explore(3, trials=1)



def test_a_python_strategy_writes_a_run_folder_that_resumes_from_python(afford_bin, tmp_path):
    stop_at = [2]

    def stopping(posteriors, candidates, trial, rng):
        if trial == stop_at[0]:
            raise RuntimeError("stopped")
        return greedy_with_noise(posteriors, candidates, trial, rng)

    with pytest.raises(afford.ExploreError, match="trial 2: RuntimeError: stopped") as caught:
        afford.explore(stopping, out=tmp_path / "cut", **SMALL)
    assert caught.value.trial == 2 and [t["trial"] for t in caught.value.trials] == [0, 1]
    assert len((tmp_path / "cut" / "trials.jsonl").read_text().splitlines()) == 2
    stop_at[0] = None
    resumed = afford.explore(stopping, out=tmp_path / "cut", resume=True, **SMALL)
    assert resumed.summary["replayed"] == 2 and resumed.summary["trials"] == 4
    whole = afford.explore(stopping, out=tmp_path / "whole", **SMALL)
    for name in RESULT_FILES:
        assert (tmp_path / "cut" / name).read_bytes() == (tmp_path / "whole" / name).read_bytes(), name
    assert afford.explore(stopping, **SMALL).trials == whole.trials
    config = (tmp_path / "whole" / "config.toml").read_text()
    assert 'name = "python"' in config
    assert 'callable = "test_explore.test_a_python_strategy_writes_a_run_folder_that_resumes' \
        '_from_python.<locals>.stopping"' in config
    # Another callable, or a different config, is refused naming the key.
    with pytest.raises(afford.Error, match="differs at key 'strategy.callable'"):
        afford.explore(greedy_with_noise, out=tmp_path / "whole", resume=True, **SMALL)
    before = {p.name: p.read_bytes() for p in (tmp_path / "whole").iterdir()}
    refused = subprocess.run(
        [str(afford_bin), "explore", "--strategy", "greedy", "--resume", "--out", str(tmp_path / "whole")],
        capture_output=True, text=True,
    )
    assert refused.returncode == 2 and refused.stdout == ""
    assert len(refused.stderr.strip().splitlines()) == 1
    assert "records Python strategies" in refused.stderr and "resume it from Python" in refused.stderr
    assert {p.name: p.read_bytes() for p in (tmp_path / "whole").iterdir()} == before
