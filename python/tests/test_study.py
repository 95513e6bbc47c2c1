"""Studies from Python: afford.compare with Python entries beside built-in ones, its run
folders, the CLI's refusal to resume it, a resume from Python, and load_metrics."""

import builtins
import subprocess

import numpy as np
import pytest

import afford

# 2 seeds × 4 trials of one built-in and one Python entry; two tiny batteries.
TINY = {
    "seeds": 2,
    "trials": 4,
    "checkpoints": [0, 2, 4],
    "strategies": [{"name": "ucb-k1", "kind": "ucb", "kappa": 1.0}],
    "battery": [
        {"name": "novel", "objects": ["ball"], "poses": 1, "candidates_per_scene": 3, "truth_samples": 3},
        {"name": "known", "objects": ["mug"], "poses": 1, "candidates_per_scene": 3, "truth_samples": 3},
    ],
    "analysis": {"bootstrap_resamples": 50, "baseline": "ucb-k1"},
    "explore": {"refit": {"first": 3}, "learner": {"restarts": 0, "max_iter": 20}},
}
RUN_FILES = ["config.toml", "trials.jsonl", "train.csv", "metrics.csv", "model.json", "checkpoints.csv"]
STOP = {"at trial 2": False}


def noisy_greedy(posteriors, candidates, trial, rng):
    if STOP["at trial 2"] and trial == 2:
        raise RuntimeError("stopped")
    return int(np.argmax(posteriors.mean + 1e-3 * rng.random(len(posteriors.mean))))


def tree(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("study")
    result = afford.compare(TINY, out=root / "py", strategies={"mine": noisy_greedy}, cache=root / "cache")
    return root, result


def test_a_comparison_with_a_python_entry_runs_the_cli_job(study, cli, tmp_path):
    root, result = study
    assert "mine" in result.summary and "ucb-k1" in result.summary
    config = (root / "py" / "config.toml").read_text()
    assert 'kind = "python"' in config and 'callable = "test_study.noisy_greedy"' in config
    for seed in (0, 1):
        run = root / "py" / "runs" / f"mine__{seed}"
        assert 'name = "python"' in (run / "config.toml").read_text()
        assert all(line.count('"strategy":"python"') for line in (run / "trials.jsonl").read_text().splitlines())
    # The built-in entry's runs are the CLI's, byte for byte.
    toml = tmp_path / "tiny.toml"
    toml.write_text(
        'seeds = 2\ntrials = 4\ncheckpoints = [0, 2, 4]\n'
        '[[strategies]]\nname = "ucb-k1"\nkind = "ucb"\nkappa = 1.0\n'
        '[[battery]]\nname = "novel"\nobjects = ["ball"]\nposes = 1\ncandidates_per_scene = 3\ntruth_samples = 3\n'
        '[[battery]]\nname = "known"\nobjects = ["mug"]\nposes = 1\ncandidates_per_scene = 3\ntruth_samples = 3\n'
        '[analysis]\nbootstrap_resamples = 50\nbaseline = "ucb-k1"\n'
        '[explore.refit]\nfirst = 3\n[explore.learner]\nrestarts = 0\nmax_iter = 20\n'
    )
    cli("compare", "--config", toml, "--cache", root / "cache", "--out", tmp_path / "cli")
    for seed in (0, 1):
        for name in RUN_FILES:
            a = root / "py" / "runs" / f"ucb-k1__{seed}" / name
            b = tmp_path / "cli" / "runs" / f"ucb-k1__{seed}" / name
            assert a.read_bytes() == b.read_bytes(), (seed, name)


def test_the_cli_refuses_to_resume_it_or_to_run_a_python_entry(study, afford_bin, tmp_path):
    root, _ = study
    before = tree(root / "py")
    args = [str(afford_bin), "compare", "--cache", str(root / "cache"), "--resume"]
    for extra in ([], ["--config", str(root / "py" / "config.toml")]):
        done = subprocess.run(args + extra + ["--out", str(root / "py")], capture_output=True, text=True)
        assert done.returncode == 2 and done.stdout == ""
        assert len(done.stderr.strip().splitlines()) == 1, done.stderr
        assert "records Python strategies (test_study.noisy_greedy)" in done.stderr
        assert "resume it from Python" in done.stderr
    assert tree(root / "py") == before
    done = subprocess.run(
        [str(afford_bin), "compare", "--config", str(root / "py" / "config.toml"), "--cache",
         str(root / "cache"), "--out", str(tmp_path / "new")],
        capture_output=True, text=True,
    )
    assert done.returncode == 2 and "is a Python strategy" in done.stderr, done.stderr
    assert not (tmp_path / "new").exists()


def test_a_failed_python_entry_resumes_from_python_to_the_same_files(study, tmp_path):
    root, _ = study
    out = tmp_path / "cut"
    STOP["at trial 2"] = True
    try:
        with pytest.raises(afford.Error, match=r"run mine__\d: .*at trial 2: RuntimeError: stopped") as e:
            afford.compare(TINY, out=out, strategies={"mine": noisy_greedy}, cache=root / "cache", jobs=1)
        assert isinstance(e.value.__cause__, RuntimeError)
    finally:
        STOP["at trial 2"] = False
    logs = sorted(out.glob("runs/mine__*/trials.jsonl"))
    assert logs and all(len(log.read_text().splitlines()) <= 2 for log in logs)
    afford.compare(TINY, out=out, strategies={"mine": noisy_greedy}, cache=root / "cache", resume=True)
    whole, cut = tree(root / "py"), tree(out)
    assert set(whole) == set(cut)
    for name in whole:
        if name.name != "meta.json":
            assert whole[name] == cut[name], name


def test_load_metrics_gives_arrays_without_pandas_and_a_dataframe_with_it(study, monkeypatch):
    root, _ = study
    real_import = builtins.__import__

    def no_pandas(name, *args, **kwargs):
        if name == "pandas":
            raise ImportError("no pandas")
        return real_import(name, *args, **kwargs)

    with monkeypatch.context() as patch:
        patch.setattr(builtins, "__import__", no_pandas)
        columns = afford.load_metrics(root / "py")
    assert list(columns) == ["strategy", "seed", "trials", "metric", "value"]
    assert columns["seed"].dtype == np.int64 and columns["value"].dtype == np.float64
    assert set(columns["strategy"]) == {"mine", "ucb-k1"}
    assert "eval/novel/greedy_p" in set(columns["metric"])
    lines = (root / "py" / "metrics.csv").read_text().splitlines()
    assert len(columns["value"]) == len(lines) - 1
    run = afford.load_metrics(root / "py" / "runs" / "mine__0")
    try:
        import pandas  # noqa: F401
    except ImportError:
        assert list(run) == ["trials", "metric", "value"]
        return
    frame = afford.load_metrics(root / "py")
    assert list(frame.columns) == list(columns)
    assert np.array_equal(frame["value"].to_numpy(), columns["value"])
