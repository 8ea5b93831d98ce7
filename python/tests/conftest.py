"""Shared fixtures: the repository's files and the `phorce` command built from it."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PANDA = ROOT / "models" / "panda.urdf"
LWR3 = ROOT / "models" / "lwr3.urdf"


def phorce_bin() -> Path:
    """The `phorce` command (the Rust CLI): $PHORCE_BIN, else target/release or target/debug
    of this checkout (CI builds target/release before the Python tests)."""
    env = os.environ.get("PHORCE_BIN")
    candidates = [Path(env)] if env else []
    candidates += [ROOT / "target" / "release" / "phorce", ROOT / "target" / "debug" / "phorce"]
    for c in candidates:
        if c.is_file():
            return c
    found = shutil.which("phorce")
    if found:
        return Path(found)
    raise RuntimeError(
        "the phorce command is needed as the Rust reference: run `cargo build --release` "
        "or set PHORCE_BIN"
    )


@pytest.fixture(scope="session")
def cli() -> Path:
    return phorce_bin()


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(phorce_bin()), *args], capture_output=True, text=True, cwd=ROOT)
