"""Type stubs of the phorce package."""

import os
from typing import Any

import numpy as np
import numpy.typing as npt

from . import errors as errors
from ._native import Controller as Controller
from ._native import Model as Model
from ._native import Schedule as Schedule
from ._native import __version__ as __version__
from .errors import BadInputError as BadInputError
from .errors import InternalError as InternalError
from .errors import PhorceError as PhorceError
from .errors import RunFailedError as RunFailedError

class Result:
    summary: dict[str, Any]
    columns: list[str]
    data: npt.NDArray[np.float64]
    out: str | None
    phases: list[str]
    series: dict[str, npt.NDArray[np.float64]]
    def __getitem__(self, column: str) -> npt.NDArray[np.float64]: ...
    def dataframe(self) -> Any: ...
    @property
    def frame(self) -> Any: ...

def scenarios() -> list[str]: ...
def run(scenario: str | os.PathLike[str], out: str | os.PathLike[str] | None = None, *, plots: bool = True) -> Result: ...
def audit(
    scenario: str | os.PathLike[str],
    out: str | os.PathLike[str] | None = None,
    *,
    cases: int = 256,
    seed: int = 0x5EED,
) -> dict[str, Any]: ...

from .sweep import SweepResult as SweepResult
from .sweep import sweep as sweep
