"""Parameter sweeps from Python: on local cores, or distributed over a Ray cluster.

:func:`sweep` runs a sweep file (see ``scenarios/sweeps/`` and ``phorce sweep --help``)
and writes exactly what ``phorce sweep FILE --out OUT`` writes: ``OUT/<name>/results.csv``
(one row per run, the parameters and the figures), a record per run under ``runs/`` (an
interrupted sweep resumes), and the failing runs' scenario files under ``failing/``.

With ``address`` the runs are distributed by Ray (``ray`` from PyPI): the plan (the sweep
file resolved, base scenario included, so the workers need no files) is put in the object
store once, each task runs a batch of run indices in Rust (``_native.sweep_batch``), and
the driver writes each batch's records as it completes. Ray schedules the tasks; phorce has
no scheduler of its own. A run's result depends only on the sweep file and its index, so
the table is the same as the local path's, whatever the cluster and the batching.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from typing import Any

from ._native import sweep_batch as _sweep_batch
from ._native import sweep_finish as _sweep_finish
from ._native import sweep_open as _sweep_open
from ._native import sweep_plan as _sweep_plan
from ._native import sweep_store as _sweep_store

__all__ = ["SweepResult", "sweep"]


@dataclass
class SweepResult:
    """The outcome of :func:`sweep`: the sweep directory, the table's path, the counts of
    runs that passed, failed a requirement and did not run, and the tasks submitted (0 on
    the local path)."""

    directory: str
    table: str
    passed: int
    failed: int
    errors: int
    tasks: int = 0

    def rows(self) -> list[dict[str, str]]:
        """The results table's rows (the CSV's cells, as text)."""
        with open(self.table, newline="", encoding="utf-8") as f:
            return list(csv.DictReader(f))

    def dataframe(self):
        """The results table as a pandas DataFrame (needs pandas)."""
        import pandas as pd

        return pd.read_csv(self.table)


def _batches(indices: list[int], size: int) -> list[list[int]]:
    return [indices[i : i + size] for i in range(0, len(indices), size)]


def _run_batch(plan: str, indices: list[int]) -> list[str]:
    # Runs inside a Ray worker: one thread per task (Ray gives each task one CPU).
    from phorce._native import sweep_batch

    return sweep_batch(plan, indices, 1)


def sweep(
    file: str | os.PathLike,
    out: str | os.PathLike = "out",
    *,
    address: str | None = None,
    jobs: int | None = None,
    batch_size: int | None = None,
    ray_init: dict[str, Any] | None = None,
) -> SweepResult:
    """Runs the sweep file ``file`` into ``out/<name>/`` and returns its :class:`SweepResult`.

    - without ``address``: on ``jobs`` local threads (default every core), as
      ``phorce sweep``;
    - with ``address`` (``"127.0.0.1:6379"``, ``"auto"``): over the Ray cluster there, in
      tasks of ``batch_size`` runs (default: about four tasks per CPU of the cluster);
      ``ray_init`` are further keyword arguments of ``ray.init``.

    An existing ``out/<name>/`` of the same sweep is resumed (its records are kept); one of
    another sweep raises :class:`phorce.errors.BadInputError`, as does an invalid sweep file
    (the CLI's messages).
    """
    plan = _sweep_plan(os.fspath(file))
    directory, pending = _sweep_open(plan, os.fspath(out))
    directory = os.fspath(directory)
    tasks = 0
    if address is None:
        threads = jobs if jobs is not None else (os.cpu_count() or 1)
        if threads < 1:
            raise ValueError(f"jobs={threads}: at least one worker")
        _sweep_batch(plan, pending, threads, directory)
    elif pending:
        import ray

        if not ray.is_initialized():
            ray.init(address=address, **(ray_init or {}))
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        size = batch_size or max(1, -(-len(pending) // (4 * cpus)))
        if size < 1:
            raise ValueError(f"batch_size={size}: at least one run per task")
        task = ray.remote(num_cpus=1)(_run_batch)
        plan_ref = ray.put(plan)
        refs = [task.remote(plan_ref, b) for b in _batches(pending, size)]
        tasks = len(refs)
        while refs:
            done, refs = ray.wait(refs, num_returns=1)
            for r in done:
                _sweep_store(plan, directory, ray.get(r))
    passed, failed, errors, table = _sweep_finish(plan, directory, os.fspath(file))
    return SweepResult(directory, os.fspath(table), passed, failed, errors, tasks)
