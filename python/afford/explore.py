"""Explorers from Python: afford's own exploration loop (observe, describe, choose, grasp,
add, refit), choosing with a built-in strategy or with a Python callable.

``explore(strategy, trials, seed, out=None, resume=False, model=None, progress=None, *,
objects=None, catalogue=None, kappa=None, epsilon=None, noise_aware=False, batch=None, noise=None,
stride=None, yaws=None, use_mask=False, channels=None, config=None)``: the options are
``afford explore``'s flags by their Python names and mean what the flags mean (``None`` leaves
the config file's value or the default); they go to the study library's typed
``ExploreOptions`` and are checked as a config file is, so a bad value raises
``afford.ConfigError`` with the CLI's line (a missing file ``afford.FileError``), a wrong type
or an unknown keyword a ``TypeError`` naming it. ``objects`` and ``channels`` take a list or
one comma-separated string; ``model="bayes-logistic"`` names the model family (the ``[learner]
model`` key). ``progress``: plain progress lines, see ``afford.progress``.

A strategy is a built-in name (``random``, ``greedy``, ``thompson``, ``ucb``, ``bayes-ucb``,
``max-variance``, ``epsilon-greedy``) or a callable ``(posteriors, candidates, trial, rng) ->
index``: ``posteriors`` an ``afford.Posteriors`` of (m,) arrays ``alpha, beta, mean, var``,
``candidates`` the (m, 2) int64 pixels ``(u, v)`` (with the hand's orientation as a choice,
``yaws = K > 1`` in the config's ``[candidates]``, the (m, 3) float64 rows ``(u, v, yaw)``, the
yaw in radians, each pixel at its K yaws), ``trial`` the trial's index and ``rng`` a fresh
``numpy.random.Generator`` seeded from that trial's branch of the run's seed tree, so the same
seed gives the same run. Its trial records carry the strategy name ``python``.

With ``out``, the run folder is the one ``afford explore --out`` writes, byte for byte apart
from ``meta.json``'s times, and ``resume=True`` continues it. A Python strategy's
``config.toml`` records ``[strategy] name = "python"`` with ``callable``, the callable's
qualified name (``module.function``): such a folder is resumed from Python with a callable of
the same name (the CLI refuses it), and since each trial's generator comes from the seed tree,
a resumed run gives the same files as an uninterrupted one.

``model`` (not a name): a model of your own in place of the smoothed Beta, any object with
``posterior(X) -> (alpha, beta)`` (X the (m, d) float64 raw descriptors of the candidates,
every feature of the perception; alpha and beta (m,) arrays of positive shapes),
``add(x, s, u)`` (one trial's (d,) descriptor at the pixel the hand reached, with 1.0/0.0
success and failure) and optionally ``refit()``, called at the run's refit schedule (the
number of points added, as the smoothed Beta's bandwidth fits) and, with ``final_fit``, at the
end. A built-in or a Python strategy chooses on its posteriors; the trial records carry them.
The run is in memory (``out=`` records the smoothed Beta's files) and not ``noise_aware``;
``Run.model`` is your object. A model that raises or returns bad shapes stops the run as a
failing strategy does.

A strategy that raises, returns a non-integer or an index out of range stops the run with an
``ExploreError`` naming the trial; its ``trials`` are the records of the trials before it (in
a run folder, its ``trials.jsonl``, from which ``resume=True`` continues).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from . import _native
from .learner import SmoothedBeta, load_model, wrap_native
from .progress import Lines, Progress
from .progress import sink as progress_sink


ExploreError = _native.ExploreError


def explore_error(message: str, trial: int, trials: list[dict]) -> ExploreError:
    """An ``ExploreError``: the run stopped at trial ``trial``; ``trials`` holds the records of
    the trials before it."""
    error = ExploreError(message)
    error.trial = trial
    error.trials = trials
    return error


@dataclass
class Run:
    """The result of ``explore``: the trial records (the lines of ``trials.jsonl``), the final
    model (a ``SmoothedBeta`` or a ``BayesLogistic``, or the ``model=`` object), and for a run folder its path and
    ``afford explore``'s summary."""

    trials: list[dict]
    model: Any
    dir: Path | None = None
    summary: dict = field(default_factory=dict)


def options(strategy: str, trials: int | None, seed: int | None, objects: str | Sequence[str] | None,
            channels: str | Sequence[str] | None, **rest: Any) -> _native.ExploreOptions:
    """The typed options of these arguments: lists joined by commas, the rest as given."""
    return _native.ExploreOptions(strategy=strategy, trials=trials, seed=seed,
                                  objects=_listed(objects), channels=_listed(channels), **rest)


def _listed(value: str | Sequence[str] | None) -> str | None:
    """A list option as one comma-separated string (a string as it is)."""
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, (list, tuple)):
        return ",".join(str(v) for v in value)
    raise TypeError(f"expected a str or a list of str, got {type(value).__name__}")


def explore(
    strategy: str | Callable = "greedy",
    trials: int | None = 100,
    seed: int | None = 0,
    out: str | os.PathLike | None = None,
    resume: bool = False,
    model: Any = None,
    progress: Progress = None,
    *,
    objects: str | Sequence[str] | None = None,
    catalogue: str | os.PathLike | None = None,
    kappa: float | None = None,
    epsilon: float | None = None,
    noise_aware: bool = False,
    batch: int | None = None,
    noise: float | None = None,
    stride: int | None = None,
    yaws: int | None = None,
    use_mask: bool = False,
    channels: str | Sequence[str] | None = None,
    config: str | os.PathLike | None = None,
) -> Run:
    """Runs one explorer; see the module documentation."""
    lines = progress_sink(progress)
    family = model if isinstance(model, str) else None
    model = None if isinstance(model, str) else model
    if not (callable(strategy) or isinstance(strategy, str)):
        raise TypeError(f"strategy: expected a name or a callable, got {type(strategy).__name__}")
    # A Python strategy replaces the configured one; `random` takes no parameters of its own.
    named = "random" if callable(strategy) else strategy
    python_strategy = strategy if callable(strategy) else None
    typed = options(named, trials, seed, objects, channels, catalogue=catalogue, kappa=kappa,
                    epsilon=epsilon, noise_aware=noise_aware, batch=batch, noise=noise, stride=stride,
                    yaws=yaws, use_mask=use_mask, model=family, config=config)
    if model is not None:
        return _with_model(typed, python_strategy, out, model, lines)
    if out is None:
        return _in_memory(_native.NativeExplorer(typed, python_strategy), lines)
    return _in_folder(typed, Path(out), resume, python_strategy, lines)


def qualified_name(function: Callable) -> str:
    """``module.qualname`` of a function, or of a callable object's class."""
    named = function if hasattr(function, "__qualname__") else type(function)
    return f"{getattr(named, '__module__', '?')}.{named.__qualname__}"


def _read_log(folder: Path) -> list[dict]:
    """The trial records of a run folder's log, each without the line's ``checksum`` (which
    the native reader checks on resume), so they equal the records of an in-memory run."""
    try:
        with open(folder / "trials.jsonl", encoding="utf-8") as log:
            records = [json.loads(line) for line in log if line.endswith("\n")]
    except FileNotFoundError:
        return []
    for record in records:
        record.pop("checksum", None)
    return records


def _in_folder(typed: _native.ExploreOptions, folder: Path, resume: bool,
               strategy: Callable | None, lines: Callable | None) -> Run:
    name = None if strategy is None else qualified_name(strategy)
    try:
        text = _native.explore_folder(typed, os.fspath(folder), bool(resume), strategy, name,
                                      lines)
    except _native.Error:
        raise
    except Exception as e:
        records = _read_log(folder)
        trial = len(records)
        raise explore_error(f"trial {trial}: {type(e).__name__}: {e}", trial, records) from e
    summary = json.loads(text)
    return Run(_read_log(folder), load_model(folder / "model.json"), folder, summary)


def _with_model(typed: _native.ExploreOptions, strategy: Callable | None, out, model,
                lines: Callable | None) -> Run:
    for method in ("posterior", "add"):
        if not callable(getattr(model, method, None)):
            raise TypeError(f"model: expected an object with posterior(X) and add(x, s, u); it has no {method}")
    if out is not None:
        raise ValueError("out: a run folder records the smoothed Beta model; run a Python model without out=")
    run = _in_memory(_native.NativeExplorer(typed, strategy, model), lines)
    return Run(run.trials, model)


def _in_memory(native: _native.NativeExplorer, lines: Callable | None) -> Run:
    records: list[dict] = []
    progress = Lines(lines, "explore", "trials", native.total_trials())
    while not native.is_done():
        trial = native.trials()
        try:
            records.append(json.loads(native.step()))
        except Exception as e:
            raise explore_error(f"trial {trial}: {type(e).__name__}: {e}", trial, records) from e
        progress.update(native.trials())
    progress.finish(native.trials())
    native.finish()
    return Run(records, wrap_native(native.model()))
