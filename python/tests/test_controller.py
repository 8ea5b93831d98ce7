"""phorce.Controller: a tick from Python equals the Rust tick (to 1e-12; they are the same
law), the torque matches closed forms where one exists, the books balance, and bad data is
handled as the Rust controller documents."""

from __future__ import annotations

import numpy as np
import pytest

import phorce
from conftest import PANDA, ROOT

RNG = np.random.default_rng(17)


def trajectory(n: int, nv: int, q0: np.ndarray):
    """A smooth joint trajectory near q0 with a contact-like wrench (deterministic)."""
    t = np.arange(n) * 1e-3
    w = 2 * np.pi * np.array([0.5, 0.7, 0.3, 0.9, 1.1, 0.4, 0.8])[:nv]
    q = q0 + 0.05 * np.sin(np.outer(t, w))
    qd = 0.05 * w * np.cos(np.outer(t, w))
    f = np.zeros((n, 6))
    f[:, 2] = 8.0 + 2.0 * np.sin(2 * np.pi * 2 * t)
    f[:, 0] = 0.5 * np.cos(2 * np.pi * t)
    return q, qd, f


def panda_controller(**kw) -> phorce.Controller:
    return phorce.Controller(PANDA, "panda_hand_tcp", **kw)


Q0 = np.array([0.0, -0.4, 0.0, -2.2, 0.0, 1.9, 0.785])


@pytest.mark.parametrize("variant", ["unified", "unified-no-tank", "impedance", "force"])
def test_python_tick_equals_rust_tick(variant):
    """The same ticks, once called from Python tick by tick and once by the Rust loop of
    `replay` (no Python between ticks): equal to 1e-12 N·m (in fact bit for bit: it is one
    law over one state, and the binding only copies)."""
    q, qd, f = trajectory(400, 7, Q0)
    a = panda_controller(variant=variant, tank_initial=0.5)
    b = panda_controller(variant=variant, tank_initial=0.5)
    p0, r0 = phorce.Model.from_urdf(PANDA, "panda_hand_tcp").fk(Q0)
    for c in (a, b):
        c.set_reference(position=p0 + [0, 0, -0.01], rotation=r0, wrench=[0, 0, 10, 0, 0, 0])
    taus = np.array([a.tick(q[k], qd[k], f[k]) for k in range(len(q))])
    ref = b.replay(q, qd, f)
    np.testing.assert_allclose(taus, ref, rtol=0, atol=1e-12)
    assert np.array_equal(taus, ref)
    if variant == "unified":
        assert a.tank_energy == b.tank_energy
        assert a.books == b.books


def test_flexible_scenario_controller_python_equals_rust():
    """The LWR-III flexible-joint controller of the paper's simulation (scenario
    paper-sim-a) reads the motor state."""
    q0 = np.radians([0, 30, 0, -60, 0, 90, 0])
    q, qd, f = trajectory(300, 7, q0)
    th, thd = q + 1e-3, qd
    a = phorce.Controller.from_scenario("paper-sim-a")
    b = phorce.Controller.from_scenario("paper-sim-a")
    assert a.flexible and a.variant == "unified"
    taus = np.array([a.tick(q[k], qd[k], f[k], theta=th[k], theta_d=thd[k]) for k in range(len(q))])
    np.testing.assert_allclose(taus, b.replay(q, qd, f, theta=th, theta_d=thd), rtol=0, atol=1e-12)
    with pytest.raises(phorce.BadInputError, match="pass theta= and theta_d="):
        a.tick(q[0], qd[0], f[0])


@pytest.mark.parametrize(
    "scenario, nv, flexible",
    [("robots/ur5-fig7", 6, False), ("robots/panda-fig7", 7, False), ("paper-sim-a", 7, True)],
)
def test_from_scenario_drives_the_scenario_s_own_robot(scenario, nv, flexible):
    """A scenario whose [robot] names a URDF gets a controller for that robot (the UR5 has
    six joints, the LWR-III seven), rigid or flexible as the scenario says; the default
    [robot] stays the flexible LWR-III."""
    path = ROOT / "scenarios" / f"{scenario}.toml"
    c = phorce.Controller.from_scenario(str(path))
    assert (c.nv, c.flexible) == (nv, flexible)
    # A tick reads and writes the scenario robot's size (at q = 0 the UR5 is stretched out,
    # near-singular: the controller's documented safe path still gives a finite torque).
    if not flexible:
        tau = c.tick(np.zeros(nv), np.zeros(nv), np.zeros(6))
        assert tau.shape == (nv,) and np.all(np.isfinite(tau))


def test_at_rest_on_the_setpoint_the_torque_is_gravity():
    """Impedance only, at rest on its set-point: τ = g(q) (eq. (5)'s spring and damping are
    zero there), with g from phorce.Model (another code path)."""
    model = phorce.Model.from_urdf(PANDA, "panda_hand_tcp")
    c = panda_controller(variant="impedance")
    tau = c.tick(Q0, np.zeros(7), np.zeros(6))
    np.testing.assert_allclose(tau, model.g(Q0), atol=1e-12)


def test_displaced_setpoint_gives_the_spring_torque():
    """Impedance only, at rest, set-point displaced by Δp with the same orientation:
    τ − g = J_vᵀ K_t Δp exactly (eq. (5), the translational spring; the rotational one is
    zero at equal orientation)."""
    model = phorce.Model.from_urdf(PANDA, "panda_hand_tcp")
    k = np.array([1500.0, 1000.0, 500.0])
    c = panda_controller(variant="impedance", translational_stiffness=list(k))
    p, r = model.fk(Q0)
    dp = np.array([0.01, -0.02, 0.005])
    c.set_reference(position=p + dp, rotation=r)
    tau = c.tick(Q0, np.zeros(7), np.zeros(6))
    jv = model.jacobian(Q0)[:3]
    np.testing.assert_allclose(tau - model.g(Q0), jv.T @ (k * dp), atol=1e-9)
    assert c.status["impedance_storage"] == pytest.approx(0.5 * dp @ (k * dp), rel=1e-12)


def test_tank_books_balance_and_status():
    q, qd, f = trajectory(1000, 7, Q0)
    c = panda_controller(tank_initial=1.0, tank_upper=20.0)
    c.set_reference(wrench=[0, 0, 10, 0, 0, 0])
    for k in range(len(q)):
        c.tick(q[k], qd[k], f[k])
    b = c.books
    assert b["ticks"] == 1000 == c.ticks
    assert b["initial_energy"] == 1.0
    # The ledger's identity T = T(0) + in − out − refused, to round-off of the sums.
    assert abs(b["balance"]) <= 1e-12 * (1 + b["total_in"] + b["total_out"])
    assert c.tank_energy == b["energy"] == c.status["tank_energy"]
    assert c.status["tank_status"] in {"nominal", "full", "limited", "depleted"}
    assert 1e-3 <= c.tank_energy <= 20.0
    assert panda_controller(variant="impedance").books is None


def test_the_derivative_work_is_the_derivative_share_of_the_drain():
    """Open loop (the same measured trajectory for every controller), each PID term depends on
    its own gain only, so with a tank that never rations the force part's drain splits by
    terms: the derivative's work that the full controller books equals the whole drain of a
    controller with the derivative term alone (the tank's own books, a second method)."""
    q, qd, f = trajectory(600, 7, Q0)

    def run(**gains):
        c = panda_controller(tank_initial=500.0, tank_upper=1000.0, **gains)
        c.set_reference(wrench=[0, 0, 10, 0, 0, 0])
        for k in range(len(q)):
            c.tick(q[k], qd[k], f[k])
        return c.books

    full = run(kp=10.0, kd=1.0, ki=40.0)
    d_only = run(kp=0.0, kd=1.0, ki=0.0)
    drain = d_only["to_force_part"] - d_only["returned_by_force_part"]
    assert abs(full["derivative_work"]) > 1e-6
    assert full["derivative_work"] == pytest.approx(drain, rel=1e-9, abs=1e-12)
    assert run(kp=10.0, kd=0.0, ki=40.0)["derivative_work"] == 0.0


def test_bad_measurement_takes_the_safe_path():
    """A NaN wrench disables the force part for that tick (the torque is the impedance-only
    one, finite), a NaN position holds the last impedance-only torque: counted, never an
    exception (the control path must not stop)."""
    c = panda_controller()
    c.set_reference(wrench=[0, 0, 10, 0, 0, 0])
    good = c.tick(Q0, np.zeros(7), np.array([0, 0, 5.0, 0, 0, 0]))
    tau = c.tick(Q0, np.zeros(7), np.array([np.nan, 0, 5.0, 0, 0, 0]))
    assert np.all(np.isfinite(tau))
    assert c.faults["measurement"] == 1
    assert c.status["fault"] == "non-finite measurement"
    imp = panda_controller(variant="impedance")
    imp.tick(Q0, np.zeros(7), np.zeros(6))
    np.testing.assert_allclose(tau, imp.tick(Q0, np.zeros(7), np.zeros(6)), atol=1e-9)
    held = c.tick(np.full(7, np.nan), np.zeros(7), np.zeros(6))
    assert np.all(np.isfinite(held))
    assert c.faults["state"] + c.faults["kinematics"] >= 1
    assert good.shape == (7,)


def test_shapes_out_and_errors():
    c = panda_controller()
    with pytest.raises(phorce.BadInputError, match="wrong size for q: expected nq = 7, got 6"):
        c.tick(np.zeros(6), np.zeros(7), np.zeros(6))
    with pytest.raises(phorce.BadInputError, match="wrong size for wrench: expected 6, got 3"):
        c.tick(Q0, np.zeros(7), np.zeros(3))
    with pytest.raises(phorce.BadInputError, match="for a flexible-joint robot"):
        c.tick(Q0, np.zeros(7), np.zeros(6), theta=Q0, theta_d=np.zeros(7))
    out = np.zeros(7)
    r = c.tick(Q0, np.zeros(7), np.zeros(6), out=out)
    assert r is out and np.any(out != 0)
    with pytest.raises(phorce.BadInputError, match="wrong size for out"):
        c.tick(Q0, np.zeros(7), np.zeros(6), out=np.zeros(3))
    with pytest.raises(phorce.BadInputError, match="rotation must be a rotation matrix"):
        c.set_reference(position=[0, 0, 0], rotation=2 * np.eye(3))
    with pytest.raises(phorce.BadInputError, match="unknown variant `pid`"):
        panda_controller(variant="pid")
    with pytest.raises(phorce.BadInputError, match="controller: "):
        panda_controller(tank_lower=5.0, tank_upper=1.0)
    with pytest.raises(phorce.BadInputError, match="unknown frame `hand`"):
        phorce.Controller(PANDA, "hand")
    with pytest.raises(phorce.BadInputError, match="neither a scenario file, nor a built-in scenario"):
        phorce.Controller.from_scenario("no-such-scenario")


def test_reset_replays_identically():
    q, qd, f = trajectory(50, 7, Q0)
    c = panda_controller()
    first = c.replay(q, qd, f)
    c.reset()
    assert c.ticks == 0
    np.testing.assert_array_equal(c.replay(q, qd, f), first)
