"""Typed options: afford.explore and afford.compare take keywords of their own, checked by the
study library as the config files are, and raise afford's exception classes."""

import pytest

import afford


def test_the_exception_classes_sit_under_afford_error():
    assert issubclass(afford.ConfigError, afford.Error) and issubclass(afford.ConfigError, ValueError)
    assert issubclass(afford.FileError, afford.Error) and issubclass(afford.FileError, OSError)
    assert issubclass(afford.ExploreError, afford.Error)


def test_an_unknown_keyword_is_a_type_error_naming_it():
    with pytest.raises(TypeError, match="colour"):
        afford.explore("greedy", trials=1, colour="red")
    with pytest.raises(TypeError, match="colour"):
        afford.compare(out="runs/never", colour="red")


def test_a_wrong_type_is_a_type_error_naming_the_option(tmp_path):
    with pytest.raises(TypeError, match="trials"):
        afford.explore("greedy", trials="ten")
    with pytest.raises(TypeError, match="noise_aware"):
        afford.explore("greedy", trials=1, noise_aware="yes")
    with pytest.raises(TypeError, match="seeds"):
        afford.compare(out=tmp_path / "cmp", seeds="two")


def test_a_bad_value_is_a_config_error_with_the_cli_line(tmp_path):
    with pytest.raises(afford.ConfigError, match=r"candidates.yaws: 0 is not in 1..=16"):
        afford.explore("greedy", trials=1, yaws=0)
    with pytest.raises(afford.ConfigError, match="--model forest: unknown model"):
        afford.explore("greedy", trials=1, model="forest")
    with pytest.raises(afford.ConfigError, match="--noise -1: the control noise must be >= 0"):
        afford.explore("greedy", trials=1, noise=-1.0)
    with pytest.raises(afford.ConfigError, match=r"--jobs 0: must be in \[1, 256\]"):
        afford.compare(out=tmp_path / "cmp", jobs=0)
    with pytest.raises(afford.ConfigError, match="--seeds -1: must not be negative"):
        afford.compare(out=tmp_path / "cmp", seeds=-1)
    assert not (tmp_path / "cmp").exists()


def test_a_missing_file_is_a_file_error(tmp_path):
    missing = tmp_path / "missing.toml"
    with pytest.raises(afford.FileError, match="missing.toml: cannot read") as caught:
        afford.explore("greedy", trials=1, config=missing)
    assert isinstance(caught.value, OSError)
    with pytest.raises(afford.FileError, match="missing.toml: cannot read"):
        afford.compare(config=missing, out=tmp_path / "cmp")


def test_the_typed_options_reach_the_run():
    run = afford.explore("greedy", trials=2, seed=1, objects=["ball"], stride=8,
                         channels=["saturation", "depth"], model="bayes-logistic")
    assert len(run.trials) == 2
    assert isinstance(run.model, afford.BayesLogistic)
    assert {t["object"] for t in run.trials} == {"ball"}
