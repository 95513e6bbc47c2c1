"""Studies from Python: ``afford compare``'s job, with strategies written in Python as entries
beside the built-in ones, and the long metrics table of a folder as a DataFrame.

``compare(config=None, out=..., strategies={"mine": callable}, resume=False, jobs=None,
cache="runs/.cache", progress=None, *, seeds=None, base_seed=None, trials=None,
catalogue=None)`` runs the comparison ``afford compare --config ... --out ...`` runs and
returns its one-screen summary with the folder. ``config`` is a dict of the comparison file's
keys (relative paths relative to the working directory), a path to such a TOML file, or
``None`` for the embedded default (on resume, the folder's own ``config.toml``). ``seeds``,
``base_seed``, ``trials`` and ``catalogue`` override the configuration as ``afford compare``'s
flags do; ``jobs`` is ``--jobs`` (worker threads, 1 to 256; results do not depend on it). The
options go to the study library's typed ``CompareOptions``: a bad value raises
``afford.ConfigError`` with the CLI's line, a missing file ``afford.FileError``. Each Python strategy is an
entry named by its key, after the configuration's entries (or completing the configuration's
entry of that name with ``kind = "python"``); ``config.toml`` records it as ``kind = "python"``
with ``callable``, its qualified name. Its runs call it as ``afford.explore`` does, with each
trial's generator from the run's seed tree. Progress: a bar on a terminal, else a plain line
every few seconds (``progress=``, see ``afford.progress``). Such a folder is resumed from Python
(``resume=True`` with callables of the same names); the CLI refuses to resume it.

``load_metrics(folder)``: the folder's ``metrics.csv`` (a comparison's ``strategy, seed,
trials, metric, value`` or a run's ``trials, metric, value``) as a pandas DataFrame when pandas
is importable, else a dict of NumPy arrays, one per column.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import _native
from .explore import qualified_name
from .progress import Progress
from .progress import sink as progress_sink

METRICS_FILE = "metrics.csv"
INTEGER_COLUMNS = ("seed", "trials")
NUMBER_COLUMNS = ("value",)


@dataclass
class Study:
    """The result of ``compare``: the comparison folder and the summary ``afford compare``
    prints."""

    dir: Path
    summary: str


def compare(
    config: dict | str | os.PathLike | None = None,
    out: str | os.PathLike | None = None,
    strategies: dict[str, Callable] | None = None,
    resume: bool = False,
    jobs: int | None = None,
    cache: str | os.PathLike | None = None,
    progress: Progress = None,
    *,
    seeds: int | None = None,
    base_seed: int | None = None,
    trials: int | None = None,
    catalogue: str | os.PathLike | None = None,
) -> Study:
    """Runs (or continues) a comparison; see the module documentation."""
    if out is None:
        raise TypeError("compare: out= (the comparison folder) is required")
    entries = python_entries(strategies)
    options = _native.CompareOptions(
        **config_arguments(config), seeds=seeds, base_seed=base_seed, trials=trials,
        catalogue=catalogue, out=out, cache=cache, jobs=jobs, resume=resume,
    )
    summary = _native.compare(options, strategies=entries, progress=progress_sink(progress))
    return Study(Path(out), summary)


def python_entries(strategies: dict[str, Callable] | None) -> list[tuple[str, str, Callable]]:
    """``(entry name, qualified name, callable)`` of each Python strategy."""
    entries = []
    for name, function in (strategies or {}).items():
        if not callable(function):
            raise TypeError(f"strategies['{name}']: expected a callable, got {type(function).__name__}")
        entries.append((str(name), qualified_name(function), function))
    return entries


def config_arguments(config: dict | str | os.PathLike | None) -> dict[str, Any]:
    """The native calls' keyword arguments for a configuration: ``config_json`` for a dict,
    ``config_path`` for a path, none for ``None`` (the embedded default)."""
    if isinstance(config, dict):
        return {"config_json": json.dumps(config)}
    if isinstance(config, (str, os.PathLike)):
        return {"config_path": os.fspath(config)}
    if config is not None:
        raise TypeError(f"config: expected a dict or a path, got {type(config).__name__}")
    return {}


def load_metrics(folder: str | os.PathLike):
    """The long metrics table of a comparison or run folder; see the module documentation."""
    path = Path(folder) / METRICS_FILE
    try:
        import pandas
    except ImportError:
        return read_columns(path)
    return pandas.read_csv(path)


def read_columns(path: Path) -> dict[str, np.ndarray]:
    """A metrics CSV as one NumPy array per column: integers for ``seed`` and ``trials``,
    float64 for ``value``, strings for the others."""
    with open(path, encoding="utf-8", newline="") as file:
        reader = csv.reader(file)
        header = next(reader)
        rows = list(reader)
    columns = list(zip(*rows)) if rows else [()] * len(header)
    out = {}
    for name, cells in zip(header, columns):
        if name in INTEGER_COLUMNS:
            out[name] = np.array(cells, dtype=np.int64)
        elif name in NUMBER_COLUMNS:
            out[name] = np.array(cells, dtype=np.float64)
        else:
            out[name] = np.array(cells, dtype=str)
    return out
