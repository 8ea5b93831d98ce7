"""Type stubs of phorce.sweep."""

import os
from typing import Any

class SweepResult:
    directory: str
    table: str
    passed: int
    failed: int
    errors: int
    tasks: int
    def rows(self) -> list[dict[str, str]]: ...
    def dataframe(self) -> Any: ...

def sweep(
    file: str | os.PathLike[str],
    out: str | os.PathLike[str] = "out",
    *,
    address: str | None = None,
    jobs: int | None = None,
    batch_size: int | None = None,
    ray_init: dict[str, Any] | None = None,
) -> SweepResult: ...
