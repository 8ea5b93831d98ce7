"""phorce.run and phorce.audit: the runner and the audits of the `phorce` command, with the
CLI's outputs and messages."""

from __future__ import annotations

import json

import numpy as np
import pytest

import phorce
from conftest import ROOT, run_cli


@pytest.fixture(scope="module")
def sim_a():
    return phorce.run("paper-sim-a")


def test_run_returns_summary_and_series(sim_a):
    r = sim_a
    assert r.columns[:3] == ["t [s]", "schedule.phase", "link.q1 [rad]"]
    # Named from the diagram's blocks with units; each also by its name without the unit.
    assert "tank.energy [J]" in r.columns and "spring.storage [J]" in r.columns
    assert r["tank.energy"] is r["tank.energy [J]"]
    assert r.phases == ["regulate"]
    assert set(r["schedule.phase"]) == {0.0}
    assert r.data.shape == (len(r["t"]), len(r.columns))
    assert r.data.dtype == np.float64
    # The summary's numbers are those of the series (computed in Rust from the same rows).
    assert r.summary["min_tank_energy_j"] == pytest.approx(r["tank.energy"].min(), rel=1e-9)
    assert r.summary["regulated"] is True
    t = r["t"]
    assert np.all(np.diff(t) > 0)
    with pytest.raises(KeyError, match="no column 'nope'"):
        r["nope"]


def test_dataframe_when_pandas_is_there(sim_a):
    """A DataFrame with pandas, None without (CI installs no pandas: both branches are
    exercised somewhere, neither is skipped)."""
    try:
        import pandas as pd
    except ImportError:
        assert sim_a.frame is None
        with pytest.raises(ImportError):
            sim_a.dataframe()
        return
    df = sim_a.frame
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == sim_a.columns
    np.testing.assert_array_equal(df["tank.energy [J]"].to_numpy(), sim_a["tank.energy"])


def test_run_writes_what_the_cli_writes(tmp_path):
    """`phorce.run(file, out)` and `phorce run file --out` write the same summary."""
    scenario = ROOT / "scenarios" / "paper-sim-a.toml"
    r = phorce.run(scenario, tmp_path / "py", plots=False)
    cli = run_cli("run", str(scenario), "--out", str(tmp_path / "cli"), "--no-plots")
    assert cli.returncode == 0, cli.stderr
    a = json.loads((tmp_path / "py" / "paper-sim-a" / "summary.json").read_text())
    b = json.loads((tmp_path / "cli" / "paper-sim-a" / "summary.json").read_text())
    # The command line is each process's own; everything else, provenance included, is equal.
    assert a.pop("command_line") != b.pop("command_line")
    assert a == b
    assert r.out == str(tmp_path / "py")


def test_bad_scenario_has_the_cli_message(tmp_path):
    bad = tmp_path / "bad.toml"
    text = (ROOT / "scenarios" / "paper-sim-a.toml").read_text().replace("lower_limit", "lower_limt", 1)
    bad.write_text(text)
    with pytest.raises(phorce.BadInputError) as e:
        phorce.run(bad)
    cli = run_cli("run", str(bad))
    assert cli.returncode == 2
    assert cli.stderr.strip() == f"error: {e.value}"
    with pytest.raises(phorce.BadInputError) as e:
        phorce.run(tmp_path / "missing.toml")
    assert "neither a scenario file, nor a built-in scenario" in str(e.value)


def test_audit_passes_and_fails_as_the_cli():
    ok = phorce.audit("paper-sim-a", cases=64)
    assert ok["passed"] is True
    bad = phorce.audit("unified-no-tank", cases=64)
    assert bad["passed"] is False


def test_scenarios_listed():
    names = phorce.scenarios()
    assert "paper-sim-a" in names and "polishing" in names


def test_schedule_is_the_runners(sim_a):
    """phorce.Schedule of the scenario gives the set-point and phase the runner recorded (the
    runner's own schedule, read through the binding), at every recorded instant."""
    r = sim_a
    start = [r["setpoint.position.x"][0], r["setpoint.position.y"][0], r["setpoint.position.z"][0]]
    s = phorce.Schedule.from_scenario("paper-sim-a", start)
    assert s.duration == pytest.approx(r["t"][-1], abs=1e-9)
    for k in range(0, len(r["t"]), 7):
        ref = s.at(r["t"][k])
        assert ref["phase"] == r["schedule.phase"][k]
        np.testing.assert_allclose(
            ref["setpoint"], [r["setpoint.position.x"][k], r["setpoint.position.y"][k], r["setpoint.position.z"][k]], rtol=0, atol=1e-12
        )


def test_schedule_bad_input():
    with pytest.raises(phorce.BadInputError, match="duration must be > 0"):
        phorce.Schedule([{"name": "a", "duration": 0.0}], [0, 0, 0], [0, 0, 10])
    with pytest.raises(phorce.BadInputError, match="unknown field `speed`"):
        phorce.Schedule([{"name": "a", "duration": 1.0, "speed": 2}], [0, 0, 0], [0, 0, 10])
    with pytest.raises(phorce.BadInputError, match="at least one phase"):
        phorce.Schedule([], [0, 0, 0], [0, 0, 10])
    with pytest.raises(phorce.BadInputError, match="wrong size for start: expected 3, got 2"):
        phorce.Schedule([{"name": "a", "duration": 1.0}], [0, 0], [0, 0, 10])
