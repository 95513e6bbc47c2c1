"""Progress anywhere: plain lines when standard error is not a terminal (the CLI's and
Python's long calls), silenced by progress=False, handed to progress=callable."""

import re
import subprocess

import pytest

import afford
from test_study import TINY

LINE = r"afford: {what}: (\d+)/(\d+) {unit} done, \d+\.\d s elapsed, ETA (\d+ s|\?)"


def last_count(lines, what, unit):
    counts = [re.fullmatch(LINE.format(what=what, unit=unit), line) for line in lines]
    assert counts and all(counts), lines
    return counts[-1].group(1, 2)


def test_the_cli_prints_plain_lines_when_stderr_is_a_pipe(afford_bin, tmp_path):
    toml = tmp_path / "tiny.toml"
    toml.write_text(
        'seeds = 2\ntrials = 4\ncheckpoints = [0, 2, 4]\n'
        '[[battery]]\nname = "novel"\nobjects = ["ball"]\nposes = 1\ncandidates_per_scene = 3\ntruth_samples = 3\n'
        '[analysis]\nbootstrap_resamples = 50\n[explore.refit]\nfirst = 3\n'
        '[explore.learner]\nrestarts = 0\nmax_iter = 20\n')
    done = subprocess.run([str(afford_bin), "compare", "--config", toml,
                           "--strategies", "ucb,greedy", "--cache", tmp_path / "cache",
                           "--out", tmp_path / "cmp"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lines = [l for l in done.stderr.splitlines() if l.startswith("afford: compare: ")]
    assert last_count(lines, "compare", "runs") == ("4", "4")
    explore = [str(afford_bin), "explore", "--strategy", "greedy"]
    done = subprocess.run([*explore, "--trials", "6", "--out", tmp_path / "exp"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lines = [l for l in done.stderr.splitlines() if l.startswith("afford: explore: ")]
    assert last_count(lines, "explore", "trials") == ("6", "6")
    quiet = subprocess.run([*explore, "--quiet", "--trials", "2", "--out", tmp_path / "quiet"],
                           capture_output=True, text=True)
    assert "afford: explore: " not in quiet.stderr


def test_python_s_long_calls_hand_their_lines_to_a_callable(tmp_path):
    lines = []
    afford.compare(TINY, out=tmp_path / "cmp", cache=tmp_path / "cache", progress=lines.append)
    assert last_count(lines, "compare", "runs") == ("2", "2")
    lines.clear()
    afford.explore("greedy", trials=5, seed=1, progress=lines.append)
    assert last_count(lines, "explore", "trials") == ("5", "5")
    lines.clear()
    afford.explore("greedy", trials=3, seed=1, out=tmp_path / "exp", progress=lines.append)
    assert last_count(lines, "explore", "trials") == ("3", "3")


def test_by_default_lines_go_to_a_stderr_that_is_no_terminal_and_false_silences_them(capfd):
    afford.explore("greedy", trials=2, seed=0)
    assert "afford: explore: 2/2 trials done" in capfd.readouterr().err
    afford.explore("greedy", trials=2, seed=0, progress=False)
    assert "afford: explore:" not in capfd.readouterr().err
    with pytest.raises(TypeError, match="progress: expected"):
        afford.explore("greedy", trials=2, progress="yes")
