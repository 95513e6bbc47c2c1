"""The ``afford`` command line from the package: the console script ``afford`` (installed by
``pip install ./python``) runs the cargo binary's own code in this process, so ``afford
compare``, ``afford render``, … give the same bytes either way; and the catalogue, the default
configurations and the ground truth as calls, without a subprocess.

* ``objects(catalogue=None)``: the objects as ``afford objects --json`` lists them (dicts);
* ``default_config(command)`` and ``print_config(command)``: the default configuration of
  ``"compare"`` or ``"reproduce"`` (what ``afford compare --print-config`` prints), or of
  ``"explore"`` (a run's ``config.toml`` with the default strategy, greedy), as TOML;
* ``truth(object, pixel, yaw=0.0, samples=64, seed=0, noise=None, catalogue=None)``: ``afford
  truth --object ... --pixel U,V --yaw DEG --samples N --seed S`` as a dict (``p``, ``stderr``,
  ``samples``, ``invalid``, and ``yaw`` in radians when turned); ``yaw`` in degrees, [0, 180).
"""

from __future__ import annotations

import json
import os
import signal
import sys
from typing import Any

from . import _native


def main() -> int:
    """The console script: ``afford`` with this process's arguments; returns its exit code."""
    # Ctrl-C ends the command at once, as it ends the cargo binary, instead of waiting for
    # Python's handler, which runs only between native calls.
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    sys.stdout.flush()
    return _native.run_cli(["afford", *sys.argv[1:]])


def objects(catalogue: str | os.PathLike | None = None) -> list[dict[str, Any]]:
    """The objects of the catalogue in use; see the module documentation."""
    return json.loads(_native.objects_json(catalogue))


def default_config(command: str) -> str:
    """The default configuration of ``command`` as TOML; see the module documentation."""
    return _native.default_config(command)


def print_config(command: str) -> None:
    """Prints ``default_config(command)`` to standard output."""
    sys.stdout.write(default_config(command))


def truth(
    object: str,
    pixel: tuple[int, int],
    yaw: float = 0.0,
    samples: int = 64,
    seed: int = 0,
    noise: float | None = None,
    catalogue: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """The Monte-Carlo ground truth at a pixel; see the module documentation."""
    u, v = pixel
    return json.loads(_native.truth_json(object, (u, v), yaw, samples, seed, noise, catalogue))


if __name__ == "__main__":
    sys.exit(main())
