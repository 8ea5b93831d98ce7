"""MuJoCo as a second, independent implementation of the Panda's dynamics, and as the plant
of phorce's controller. `mujoco` must be importable: a missing MuJoCo is a failure here, not
a skip (CI installs it)."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import mujoco  # noqa: F401  (a failing import fails the module: never a silent skip)
import numpy as np
import pytest

from phorce import mujoco as pmj
from conftest import PANDA, ROOT

RNG = np.random.default_rng(4242)


def random_q(model, n):
    lim = model.limits
    for _ in range(n):
        yield RNG.uniform(lim[0], lim[1]), RNG.uniform(-2.0, 2.0, model.nv)


@pytest.fixture(scope="module")
def scene():
    return pmj.load_panda(None, urdf=PANDA)


def mujoco_terms(scene, q, qd):
    m, d = scene.model, scene.data
    d.qpos[:] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)  # MuJoCo 4: (model, data, dst)
    g = d.qfrc_bias.copy()
    d.qvel[:] = qd
    mujoco.mj_forward(m, d)
    return full, g, d.qfrc_bias - g


def test_mujoco_compiles_the_shipped_panda(scene):
    m = scene.model
    # Fixed bodies merged: world + 7 links (hand, TCP and fingers fused into link 7; the
    # base panda_link0 fused into the world, whose mass MuJoCo does not count).
    assert (m.nbody, m.nq, m.nv) == (8, 7, 7)
    assert m.body_mass[0] == 0.0
    # The moving mass is phorce's: 7 links + hand + fingers, 16.822132 kg.
    assert sum(m.body_mass) == pytest.approx(pmj.panda_model(PANDA).total_mass, abs=1e-12)


def test_M_g_c_agree_with_mujoco(scene):
    """phorce's M (CRBA), g and c = C(q, q̇)q̇ (RNEA) against MuJoCo's mj_fullM and
    qfrc_bias on 50 random configurations and velocities within the joint limits. The two
    models differ only by round-off: MuJoCo stores each inertia in its principal axes and
    merges the fixed bodies into link 7 itself; no armature, joint damping or friction on
    either side. Measured over 200 configurations: at most 5.3e-15 kg·m² for M, 3.6e-14 N·m
    for g and 2.8e-14 N·m for c (round-off); 1e-9 relative leaves room for MuJoCo's float64
    eigen-decomposition of the inertias on other machines, and would catch any real
    difference (a missing 15 g finger is ~1e-4)."""
    model = pmj.panda_model(PANDA)
    worst = {"M": 0.0, "g": 0.0, "c": 0.0}
    for q, qd in random_q(model, 50):
        mm, gm, cm = mujoco_terms(scene, q, qd)
        m = model.M(q)
        g = model.g(q)
        c = model.c(q, qd)
        worst["M"] = max(worst["M"], np.abs(m - mm).max() / np.abs(m).max())
        worst["g"] = max(worst["g"], np.abs(g - gm).max() / max(1.0, np.abs(g).max()))
        worst["c"] = max(worst["c"], np.abs(c - cm).max() / max(1.0, np.abs(c).max()))
    assert worst["M"] < 1e-9, worst
    assert worst["g"] < 1e-9, worst
    assert worst["c"] < 1e-9, worst


def test_armature_adds_exactly_to_the_diagonal():
    a = pmj.load_panda(None, urdf=PANDA, armature=0.1)
    b = pmj.load_panda(None, urdf=PANDA)
    q = np.array([0.1, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7])
    ma, _, _ = mujoco_terms(a, q, np.zeros(7))
    mb, _, _ = mujoco_terms(b, q, np.zeros(7))
    np.testing.assert_allclose(ma - mb, 0.1 * np.eye(7), atol=1e-12)


def test_tcp_matches_phorce_fk():
    """The tool is placed at phorce's TCP: MuJoCo's link-7 pose plus the offset is phorce's
    forward kinematics of panda_hand_tcp."""
    scene = pmj.load_panda(0.3, urdf=PANDA)
    model = pmj.panda_model(PANDA)
    for q, _ in random_q(model, 5):
        scene.data.qpos[:] = q
        mujoco.mj_kinematics(scene.model, scene.data)
        np.testing.assert_allclose(pmj.ee_position(scene), model.fk(q)[0], atol=1e-12)


def load_example():
    path = ROOT / "examples" / "python" / "mujoco_polishing.py"
    spec = importlib.util.spec_from_file_location("mujoco_polishing", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_polishing_in_mujoco_regulates_the_force(tmp_path):
    """The example's short form (every phase of Fig. 9, one circle): MuJoCo steps the Panda,
    phorce's controller closes the loop at 1 kHz. Tolerances: while holding (phase 3) the
    force error over the phase's last 0.5 s is within 0.2 N (2 % of f_d, the runner's
    regulation band); while polishing (4a) the RMS error is within 1 N (10 %: table friction
    and the circular motion disturb the 10 Hz-filtered loop, as in the paper's Fig. 9, where
    the error stays within a few newtons). The tank's ledger closes to round-off and the
    tank never runs dry while the force loop is closed."""
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "mujoco_polishing.py"), "--short", "--no-plots", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["completed"]
    rows = np.loadtxt(tmp_path / "timeseries.csv", delimiter=",", skiprows=1)
    cols = (tmp_path / "timeseries.csv").read_text().split("\n", 1)[0].split(",")
    c = {n: i for i, n in enumerate(cols)}
    hold = rows[rows[:, c["phase"]] == 2]
    tail = hold[hold[:, 0] >= hold[-1, 0] - 0.5]
    assert np.abs(tail[:, c["force_error_z"]]).max() <= 0.2, s
    assert s["rms_force_error_by_phase_n"]["4a"] <= 1.0, s
    # The tank starts at T_l (the scenario's T(0) = T_l: detached for the first ticks until
    # the approach's damping fills it); while the force loop is closed it never runs dry.
    forced = rows[rows[:, c["phase"]] >= 2]
    assert forced[:, c["tank_energy"]].min() > s["tank"]["initial_j"]
    assert abs(s["tank"]["ledger_residual_j"]) <= 1e-9
    assert s["controller_faults"] == 0
