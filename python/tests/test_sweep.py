"""phorce.sweep: the local path writes the table `phorce sweep` writes, and a local Ray
cluster (a head and a worker node on 127.0.0.1, started and stopped here) writes the same."""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

import phorce
from conftest import ROOT, run_cli

SWEEP = f"""
name = "py-small"
base = "{ROOT / 'scenarios' / 'paper-sim-a.toml'}"
seed = 5
samples = 2

[[parameters]]
kind = "list"
key = "environment.stiffness"
values = [250.0, 1e4]

[[parameters]]
kind = "uniform"
key = "controller.force.kp"
low = 5.0
high = 15.0

[[parameters]]
kind = "list"
key = "phases[0].duration"
values = [0.03]

[collect]
figures = ["duration_s", "regulated", "books.controller_passive", "tank.min_j"]
require = ["books.controller_passive"]
"""


@pytest.fixture()
def sweep_file(tmp_path: Path) -> Path:
    f = tmp_path / "py-small.toml"
    f.write_text(SWEEP)
    return f


def cli_table(sweep_file: Path, out: Path) -> str:
    r = run_cli("sweep", str(sweep_file), "--jobs", "1", "--out", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    return (out / "py-small" / "results.csv").read_text()


def test_the_local_path_writes_the_table_of_the_cli(sweep_file: Path, tmp_path: Path):
    result = phorce.sweep(sweep_file, tmp_path / "py", jobs=2)
    assert (result.passed, result.failed, result.errors, result.tasks) == (4, 0, 0, 0)
    assert Path(result.table).read_text() == cli_table(sweep_file, tmp_path / "cli")
    rows = result.rows()
    assert [r["index"] for r in rows] == ["0", "1", "2", "3"]
    assert all(5.0 <= float(r["controller.force.kp"]) < 15.0 for r in rows)
    # Resuming a finished sweep runs nothing and keeps the table.
    again = phorce.sweep(sweep_file, tmp_path / "py", jobs=2)
    assert Path(again.table).read_text() == Path(result.table).read_text()


def test_a_bad_sweep_file_raises_the_cli_message(tmp_path: Path):
    f = tmp_path / "bad.toml"
    f.write_text(SWEEP.replace('kind = "uniform"', 'kind = "uniformm"'))
    with pytest.raises(phorce.BadInputError, match="unknown variant `uniformm`"):
        phorce.sweep(f, tmp_path / "out")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_local_ray_cluster_writes_the_same_table(sweep_file: Path, tmp_path: Path, monkeypatch):
    ray = pytest.importorskip("ray")
    ray_cmd = shutil.which("ray", path=str(Path(sys.executable).parent)) or "ray"
    # Ray's token authentication, with a token of this test's own (every node and the driver
    # read it from the same file).
    token = tmp_path / "ray-token"
    token.write_text(secrets.token_hex(32))
    monkeypatch.setenv("RAY_AUTH_TOKEN_PATH", str(token))
    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
    env = dict(os.environ)
    port = free_port()
    address = f"127.0.0.1:{port}"

    def ray_cli(*args: str) -> None:
        r = subprocess.run([ray_cmd, *args], env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr

    try:
        ray_cli(
            "start", "--head", "--port", str(port), "--node-ip-address", "127.0.0.1",
            "--num-cpus", "1", "--include-dashboard", "false", "--disable-usage-stats",
        )
        ray_cli("start", "--address", address, "--node-ip-address", "127.0.0.1", "--num-cpus", "1")
        result = phorce.sweep(sweep_file, tmp_path / "ray", address=address, batch_size=1)
        assert result.tasks == 4
        assert (result.passed, result.failed, result.errors) == (4, 0, 0)
        assert Path(result.table).read_text() == cli_table(sweep_file, tmp_path / "cli")
    finally:
        ray.shutdown()
        subprocess.run([ray_cmd, "stop"], env=env, capture_output=True, timeout=300)
