"""phorce: passivity-based robot interaction control as typed port-Hamiltonian blocks.

The Python face of the Rust workspace (https://example.invalid/phorce), NumPy arrays in and
out:

- :class:`Model` -- a robot from a URDF: forward kinematics, Jacobians, ``M``, ``C``, ``g``,
  RNEA, ABA;
- :class:`Controller` -- the unified force/impedance controller with energy tank of
  Schindlbeck & Haddadin (ICRA 2015, eq. (17)), built from a scenario file or keyword
  arguments, one :meth:`Controller.tick` per controller period;
- :class:`Schedule` -- the runner's phase schedule (set-point and desired wrench over time),
  for closing the loop around another simulator;
- :func:`run` -- a scenario run by phorce's own runner: the summary and the time series;
- :func:`audit` -- the passivity audits of ``phorce audit``;
- :func:`sweep` -- a parameter sweep (``phorce sweep``) on local cores or a Ray cluster.

Errors are the exceptions of :mod:`phorce.errors`, with the CLI's messages.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import errors
from ._native import Controller, Model, Schedule, __version__
from ._native import audit_json as _audit_json
from ._native import run_json as _run_json
from ._native import scenario_names as _scenario_names
from .errors import BadInputError, InternalError, PhorceError, RunFailedError
from .sweep import SweepResult, sweep

__all__ = [
    "Model",
    "Controller",
    "Schedule",
    "Result",
    "run",
    "audit",
    "sweep",
    "SweepResult",
    "scenarios",
    "errors",
    "PhorceError",
    "BadInputError",
    "RunFailedError",
    "InternalError",
    "__version__",
]


def scenarios() -> list[str]:
    """The names of the scenarios shipped inside phorce (``phorce list`` and the extras)."""
    return list(_scenario_names())


@dataclass
class Result:
    """The outcome of :func:`run`.

    ``summary`` is the scenario's summary (the entry of ``out/summary.json``), ``columns``
    the names of the recorded signals with their units (the CSV header: ``block.port [unit]``,
    e.g. ``tank.energy [J]``, ``link.q1 [rad]``), ``data`` the main run's time series (rows,
    columns) in SI units, ``phases`` the phase names (the ``schedule.phase`` column holds
    indices into them; the CSV holds the names).
    """

    summary: dict[str, Any]
    columns: list[str]
    data: np.ndarray
    out: str | None = None
    phases: list[str] = field(default_factory=list)
    series: dict[str, np.ndarray] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.series = {c: self.data[:, i] for i, c in enumerate(self.columns)}
        # Each signal also by its name without the unit (``result["tank.energy"]``).
        for c in self.columns:
            self.series.setdefault(c.split(" [", 1)[0], self.series[c])

    def __getitem__(self, column: str) -> np.ndarray:
        """One recorded signal by its header or its name without the unit, e.g.
        ``result["tank.energy [J]"]`` or ``result["tank.energy"]``."""
        try:
            return self.series[column]
        except KeyError:
            raise KeyError(f"no column {column!r}; columns: {', '.join(self.columns)}") from None

    def dataframe(self):
        """The time series as a pandas DataFrame (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.data, columns=self.columns)

    @property
    def frame(self):
        """The time series as a pandas DataFrame when pandas is installed, else ``None``."""
        try:
            return self.dataframe()
        except ImportError:
            return None


def run(scenario: str | os.PathLike, out: str | os.PathLike | None = None, *, plots: bool = True) -> Result:
    """Runs a scenario (a TOML file or the name of a shipped scenario) with phorce's runner.

    With ``out`` the outputs are written as ``phorce run FILE --out OUT`` writes them
    (``out/<name>/``: CSV, plots unless ``plots=False``, summaries); without, nothing is
    written. Raises :class:`BadInputError` for an unreadable or invalid scenario (the CLI's
    message, with line and column), :class:`RunFailedError` when a run cannot be set up.
    """
    text, columns, phases, data = _run_json(os.fspath(scenario), None if out is None else os.fspath(out), plots)
    return Result(json.loads(text), list(columns), data, None if out is None else os.fspath(out), list(phases))


def audit(
    scenario: str | os.PathLike,
    out: str | os.PathLike | None = None,
    *,
    cases: int = 256,
    seed: int = 0x5EED,
) -> dict[str, Any]:
    """The passivity audits of ``phorce audit`` on a scenario: the audit report (the content
    of ``out/<name>/audit.json``) with ``passed`` set. A failed audit is an outcome
    (``passed`` false), not an exception. Without ``out`` a temporary directory is used."""
    if out is None:
        with tempfile.TemporaryDirectory(prefix="phorce-audit-") as tmp:
            return audit(scenario, tmp, cases=cases, seed=seed)
    passed, text = _audit_json(os.fspath(scenario), os.fspath(out), cases, seed)
    report = json.loads(text)
    if isinstance(report, dict):
        report["passed"] = bool(passed)
    else:
        report = {"report": report, "passed": bool(passed)}
    return report
