"""phorce.Model: equal to the Rust values (`phorce model --samples`), consistent with
independent values (energies, finite differences, the algorithms against each other), and
bad input raised as exceptions with the CLI's messages."""

from __future__ import annotations

import json

import numpy as np
import pytest

import phorce
from conftest import LWR3, PANDA, ROOT, run_cli

RNG = np.random.default_rng(20261217)


def random_states(model: phorce.Model, n: int):
    lim = model.limits
    lo = np.where(np.isfinite(lim[0]), lim[0], -np.pi)
    hi = np.where(np.isfinite(lim[1]), lim[1], np.pi)
    for _ in range(n):
        yield (
            RNG.uniform(lo, hi),
            RNG.uniform(-2, 2, model.nv),
            RNG.uniform(-5, 5, model.nv),
            RNG.uniform(-20, 20, model.nv),
        )


@pytest.fixture(scope="module")
def panda() -> phorce.Model:
    return phorce.Model.from_urdf(PANDA, "panda_hand_tcp")


def test_panda_loads(panda):
    assert panda.nv == 7 and panda.nq == 7
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert panda.ee_frame == "panda_hand_tcp"
    # 7 link masses + the hand (0.73) + the fingers (2 x 0.015) of the URDF.
    masses = [4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522, 0.73, 0.015, 0.015]
    assert panda.total_mass == pytest.approx(sum(masses), abs=1e-9)


@pytest.mark.parametrize("urdf,frame", [(PANDA, "panda_hand_tcp"), (LWR3, "lwr3_ee")])
def test_equal_to_the_rust_cli(tmp_path, urdf, frame):
    """Every quantity equals what `phorce model --samples` (the Rust CLI, a separate process
    and a JSON round trip) prints: the binding adds nothing and loses nothing. JSON prints
    f64 in shortest round-trip form, so equality is exact; 1e-12 leaves room for nothing but
    a different summation order."""
    model = phorce.Model.from_urdf(urdf, frame)
    samples = [
        {"q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(), "tau": tau.tolist()}
        for q, qd, qdd, tau in random_states(model, 5)
    ]
    path = tmp_path / "samples.json"
    path.write_text(json.dumps(samples))
    r = run_cli("model", str(urdf), "--ee", frame, "--samples", str(path))
    assert r.returncode == 0, r.stderr
    ref = json.loads(r.stdout)
    for s, o in zip(samples, ref):
        q, qd, qdd, tau = (np.array(s[k]) for k in ("q", "qd", "qdd", "tau"))
        np.testing.assert_allclose(model.M(q), o["M"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.g(q), o["g"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.c(q, qd), o["c"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.C(q, qd), o["C"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.rnea(q, qd, qdd), o["tau"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.aba(q, qd, tau), o["qdd"], rtol=1e-12, atol=1e-12)
        p, rot = model.fk(q)
        np.testing.assert_allclose(p, o["p"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(rot, o["R"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.jacobian(q), o["J"], rtol=0, atol=1e-12)


def test_independent_identities(panda):
    """Values the algorithms must share with independent ones: ½q̇ᵀMq̇ against the kinetic
    energy summed over bodies, g against the gradient of the potential energy (central
    differences, error O(h²) ≈ 1e-10 N·m at h = 1e-5), the Jacobian against differences of
    FK, RNEA = M q̈ + c + g, ABA ∘ RNEA = identity, C q̇ = c and Ṁ = C + Cᵀ."""
    h = 1e-5
    for q, qd, qdd, _ in random_states(panda, 10):
        m = panda.M(q)
        assert panda.kinetic_energy(q, qd) == pytest.approx(0.5 * qd @ m @ qd, rel=1e-12)
        grad = np.array(
            [
                (panda.potential_energy(q + h * e) - panda.potential_energy(q - h * e)) / (2 * h)
                for e in np.eye(7)
            ]
        )
        np.testing.assert_allclose(panda.g(q), grad, atol=1e-7)
        jac = panda.jacobian(q)
        dp = np.array([(panda.fk(q + h * e)[0] - panda.fk(q - h * e)[0]) / (2 * h) for e in np.eye(7)]).T
        np.testing.assert_allclose(jac[:3], dp, atol=1e-8)
        tau = panda.rnea(q, qd, qdd)
        np.testing.assert_allclose(tau, m @ qdd + panda.c(q, qd) + panda.g(q), atol=1e-10)
        np.testing.assert_allclose(panda.aba(q, qd, tau), qdd, atol=1e-9)
        np.testing.assert_allclose(panda.C(q, qd) @ qd, panda.c(q, qd), atol=1e-10)
        mdot = (panda.M(q + h * qd) - panda.M(q - h * qd)) / (2 * h)
        cc = panda.C(q, qd)
        np.testing.assert_allclose(mdot, cc + cc.T, atol=1e-7)


def test_lists_and_other_dtypes_are_converted(panda):
    q = [0.1, -0.2, 0.3, -1.5, 0.2, 1.4, 0.5]
    np.testing.assert_array_equal(panda.g(q), panda.g(np.array(q)))
    np.testing.assert_array_equal(panda.g(np.zeros(7, dtype=np.int64)), panda.g(np.zeros(7)))
    # A strided view is read as its values.
    qq = np.zeros(14)
    qq[::2] = q
    np.testing.assert_array_equal(panda.g(qq[::2]), panda.g(np.array(q)))


def test_wrong_size_has_the_cli_message(panda, tmp_path):
    with pytest.raises(phorce.BadInputError) as e:
        panda.g(np.zeros(6))
    # The message of `phorce model --samples` for the same mistake (after its "sample k: ").
    path = tmp_path / "bad.json"
    path.write_text(json.dumps([{"q": [0.0] * 6, "qd": [0.0] * 7, "qdd": [0.0] * 7, "tau": [0.0] * 7}]))
    r = run_cli("model", str(PANDA), "--samples", str(path))
    assert r.returncode == 2
    assert str(e.value) in r.stderr
    assert str(e.value) == "wrong size for q: expected nq = 7, got 6"
    with pytest.raises(ValueError, match="wrong size for qd: expected nv = 7, got 8"):
        panda.c(np.zeros(7), np.zeros(8))


def test_wrong_shape_nan_and_junk(panda):
    with pytest.raises(phorce.BadInputError, match=r"wrong shape for q: expected a 1-D array of nq = 7, got shape \[7, 1\]"):
        panda.M(np.zeros((7, 1)))
    with pytest.raises(phorce.BadInputError, match=r"q\[3\] is not finite \(NaN\)"):
        panda.M(np.array([0, 0, 0, np.nan, 0, 0, 0.0]))
    with pytest.raises(phorce.BadInputError, match=r"tau\[0\] is not finite \(inf\)"):
        panda.aba(np.zeros(7), np.zeros(7), np.array([np.inf] + [0.0] * 6))
    with pytest.raises(phorce.BadInputError, match="q must be an array of 7 numbers"):
        panda.g(["a"] * 7)


def test_missing_file_and_unknown_frame_have_the_cli_messages(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(phorce.BadInputError) as e:
        phorce.Model.from_urdf(missing)
    r = run_cli("model", str(missing))
    assert r.returncode == 2
    assert r.stderr.strip() == f"error: {e.value}"
    with pytest.raises(phorce.BadInputError) as e:
        phorce.Model.from_urdf(PANDA, "no_such_frame")
    assert "unknown frame `no_such_frame`; valid frames:" in str(e.value)
    assert "panda_hand_tcp" in str(e.value)
    r = run_cli("model", str(PANDA), "--ee", "no_such_frame")
    # The same message, naming the argument as each interface spells it.
    assert r.stderr.strip() == f"error: {e.value}".replace("(ee_frame)", "(--ee)")


def test_malformed_urdf(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/><child link='b'/></joint></robot>")
    with pytest.raises(phorce.BadInputError) as e:
        phorce.Model.from_urdf(bad)
    r = run_cli("model", str(bad))
    assert r.stderr.strip() == f"error: {e.value}"


def test_embedded_panda_is_the_shipped_file():
    assert phorce._native.PANDA_URDF == PANDA.read_text()
    a = phorce.Model.from_urdf_string(phorce._native.PANDA_URDF, "panda_hand_tcp")
    b = phorce.Model.from_urdf(PANDA, "panda_hand_tcp")
    q = np.linspace(-1, 1, 7)
    np.testing.assert_array_equal(a.M(q), b.M(q))
