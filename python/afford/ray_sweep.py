"""A comparison swept on Ray (``afford.sweep``, ``python -m afford.sweep``): the run units of
``afford compare`` as Ray tasks, on a cluster or on a local Ray started for the sweep, into
the folder ``afford compare`` writes.

``python -m afford.sweep --config compare.toml --out DIR [--address auto] [--resume]
[--cpus-per-task N] [--cache DIR]`` and ``afford.sweep(config, out, address=None,
resume=False, cpus_per_task=1, cache=None, strategies=None)`` (``config`` as
``afford.compare`` takes it; the same call after ``import afford.sweep``, whose module is
callable).
Ray is optional: ``pip install 'afford[ray]'`` (or ``ray==2.61.0``); it is imported here only.

No shared file system is needed: each task carries its inputs (the resolved configuration's
text, the bytes of every file it makes a world read: catalogue files, their meshes and material
libraries, read once by the driver; the batteries' bytes) and returns its result. Each battery
missing from the driver's cache is built once, as one task per scene whose results one more
task joins into the battery's bytes, shared through the object store; each run unit is one
task scored on its world's batteries; each task asks for ``cpus_per_task`` CPUs and runs on
that many threads. The driver alone writes DIR: it stores
each unit's files as they arrive, then writes ``metrics.csv`` and the report as ``afford
compare`` does, so DIR equals that folder (``meta.json`` aside). Progress goes to standard
error.

Faults: a task whose worker dies is retried (``max_retries``); a unit is stored once, whatever
the attempts. ``resume=True`` continues DIR after a killed driver and runs only the units not
already finished there. A task failing for a reason retrying cannot fix (a bad config, a
damaged battery) stops the sweep with an ``afford.Error`` carrying that unit's one-line
message (exit 2 from ``-m``).

``strategies={"mine": callable}`` adds Python entries as ``afford.compare`` does; each callable
goes to the tasks pickled by Ray's cloudpickle: by value when defined in the driver's script or
inside a function, by reference (its module must be importable on every node) otherwise.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import time
from pathlib import Path
from typing import Callable

from . import _native
from ._native import Error
from .study import Study, config_arguments, python_entries

MAX_RETRIES = 3
"""How many times a task whose worker died is run again."""

CRASH_ONCE_ENV = "AFFORD_SWEEP_TEST_CRASH_ONCE"
"""Test hook: a marker path; the first unit task to create it ends its own worker."""

KILL_AFTER_ENV = "AFFORD_SWEEP_TEST_KILL_AFTER"
"""Test hook: a count k; the driver kills itself (SIGKILL) once it has stored k units."""

DEFAULT_CACHE = Path("runs") / ".cache"


def sweep(
    config: dict | str | os.PathLike | None = None,
    out: str | os.PathLike | None = None,
    address: str | None = None,
    resume: bool = False,
    cpus_per_task: int = 1,
    cache: str | os.PathLike | None = None,
    strategies: dict[str, Callable] | None = None,
) -> Study:
    """Sweeps a comparison on Ray; see the module documentation. Joins the Ray of ``address``
    (``"auto"``: the cluster this machine belongs to), or uses the Ray already initialised in
    this process, or starts a local one with every CPU of the machine and stops it at the end."""
    if out is None:
        raise TypeError("sweep: out= (the comparison folder) is required")
    if int(cpus_per_task) < 1:
        raise Error(f"cpus_per_task {cpus_per_task}: must be at least 1")
    ray = import_ray()
    entries = python_entries(strategies)
    plan = _native.SweepPlan(**config_arguments(config), strategies=entries)
    folder = _native.SweepFolder(plan, os.fspath(out), bool(resume))
    started_here = not ray.is_initialized()
    if started_here:
        began = time.monotonic()
        if address is None:
            ray.init(
                num_cpus=os.cpu_count(), include_dashboard=False, logging_level=logging.WARNING
            )
        else:
            ray.init(address=address, logging_level=logging.WARNING)
        note(f"Ray started in {time.monotonic() - began:.1f} s")
    try:
        cache = Path(cache if cache is not None else DEFAULT_CACHE)
        summary = run_tasks(ray, plan, folder, cache, int(cpus_per_task), entries)
    finally:
        if started_here:
            ray.shutdown()
    return Study(Path(out), summary)


def import_ray():
    """The ``ray`` module, or an ``afford.Error`` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise Error("afford.sweep needs Ray: pip install 'afford[ray]' (or ray==2.61.0)") from None
    return ray


def build_scene(config: str, world: int, index: int, scene: int, threads: int, files) -> bytes:
    """Task: scene ``scene`` of a battery, for ``join_battery``."""
    return _native.sweep_battery_scenes(config, world, index, [scene], threads, files)


def join_battery(config: str, world: int, index: int, files, *scenes: bytes) -> bytes:
    """Task: a battery's cache-file bytes from its scenes (in order)."""
    return _native.sweep_battery(config, world, index, list(scenes), files)


def run_unit(config: str, unit: str, threads: int, entries, files, crash_marker,
             *batteries: bytes):
    """Task: one run unit's files, ``[(relative path, bytes)]``, with the Python entries
    ``entries``. With ``crash_marker`` (the test hook), the first task to create that file ends
    its worker instead."""
    if crash_marker:
        try:
            open(crash_marker, "x").close()
            os._exit(1)
        except FileExistsError:
            pass
    return _native.sweep_unit(config, unit, list(batteries), threads, entries, files)


def run_tasks(ray, plan, folder, cache: Path, cpus: int, entries: list) -> str:
    """Submits the battery and unit tasks, stores each unit's files as they arrive, then
    finishes the folder; returns its summary."""
    remote = ray.remote(max_retries=MAX_RETRIES, retry_exceptions=False)
    scene_task = remote(build_scene).options(num_cpus=cpus)
    join_task = remote(join_battery).options(num_cpus=1)
    unit_task = remote(run_unit).options(num_cpus=cpus)
    files_ref = ray.put(plan.file_bytes())
    batteries = {}
    for world, index, _name, _key, scenes in plan.batteries:
        cached = plan.cached(os.fspath(cache), world, index)
        if cached is not None:
            batteries[world, index] = ray.put(cached)
            continue
        parts = [scene_task.remote(plan.config, world, index, s, cpus, files_ref)
                 for s in range(scenes)]
        batteries[world, index] = join_task.remote(plan.config, world, index, files_ref, *parts)
    finished = set(folder.finished())
    entries_ref = ray.put(entries)
    crash_marker = os.environ.get(CRASH_ONCE_ENV)
    kill_after = int(os.environ.get(KILL_AFTER_ENV, "0"))
    tasks = {}
    for unit, world in plan.units:
        if unit in finished:
            continue
        inputs = [ref for (w, _), ref in batteries.items() if w == world]
        task = unit_task.remote(plan.config, unit, cpus, entries_ref, files_ref, crash_marker,
                                *inputs)
        tasks[task] = unit
    total, done, ran, began = len(plan.units), len(finished), 0, time.monotonic()
    first = None
    note(f"{total} units, {done} already done, {len(tasks)} to run in tasks of {cpus} CPU(s)")
    while tasks:
        ready, _ = ray.wait(list(tasks), num_returns=1)
        for ref in ready:
            unit = tasks.pop(ref)
            files = get(ray, ref, f"unit {unit}", tasks)
            folder.store(unit, files)
            done, ran = done + 1, ran + 1
            if ran == kill_after:
                os.kill(os.getpid(), signal.SIGKILL)
            now = time.monotonic() - began
            first = now if first is None else first
            per_unit = (now - first) / (ran - 1) if ran > 1 else None
            note(progress(done, total, len(tasks), now, per_unit))
    shipped = [get(ray, ref, "battery", tasks) for ref in batteries.values()]
    return folder.finish(shipped, os.fspath(cache), os.cpu_count() or 1, entries)


def get(ray, ref, what: str, pending: dict):
    """The value of task ``ref``, or (the other ``pending`` tasks cancelled) an ``afford.Error``
    with the task's one-line error."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayError as e:
        for other in pending:
            ray.cancel(other)
        raise Error(f"{what}: {one_line(e)}") from None


def one_line(e: Exception) -> str:
    """The message of a task's error: afford's own one line, or the first line of another."""
    cause = getattr(e, "cause", None)
    if isinstance(cause, Error):
        return str(cause)
    if cause is not None:
        e = cause
    lines = str(e).strip().splitlines()
    return f"{type(e).__name__}: {lines[0] if lines else ''}"


def progress(done: int, total: int, left: int, seconds: float, per_unit: float | None) -> str:
    """``units done / total`` with the time so far and the estimate of the rest, from the
    time between units since the first one finished (the first waits for the batteries)."""
    eta = "?" if per_unit is None else f"{per_unit * left:.0f} s"
    return f"{done}/{total} units done, {seconds:.1f} s elapsed, ETA {eta}"


def note(text: str) -> None:
    """A line of progress on standard error."""
    print(f"afford: sweep: {text}", file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    """``python -m afford.sweep``: exit 0, or 2 with ``afford: error: ...`` on bad input or a
    failed unit."""
    parser = argparse.ArgumentParser(
        prog="python -m afford.sweep",
        description="A comparison swept on Ray into the folder `afford compare` writes.",
    )
    parser.add_argument("--config", help="the comparison file (the embedded default without one)")
    parser.add_argument("--out", required=True, help="the comparison folder")
    parser.add_argument("--address", help="the Ray cluster to join ('auto': this machine's)")
    parser.add_argument("--resume", action="store_true", help="continue DIR")
    parser.add_argument("--cpus-per-task", type=int, default=1, help="CPUs (threads) per task")
    parser.add_argument("--cache", help=f"the driver's battery cache (default {DEFAULT_CACHE})")
    args = parser.parse_args(argv)
    try:
        study = sweep(
            args.config,
            args.out,
            address=args.address,
            resume=args.resume,
            cpus_per_task=args.cpus_per_task,
            cache=args.cache,
        )
    except Error as e:
        print(f"afford: error: {e}", file=sys.stderr)
        return 2
    sys.stdout.write(study.summary)
    return 0
