#!/usr/bin/env python3
"""MuJoCo in the loop: phorce's unified controller polishes a table with the Panda.

The situation of Fig. 9 of Schindlbeck & Haddadin (ICRA 2015) and of phorce's scenario
``polishing``, on another robot and another simulator: MuJoCo integrates the Panda that
phorce ships (``models/panda.urdf``, compiled by MuJoCo's URDF import, with a table and a
spherical tool added through ``MjSpec``), and phorce's unified controller with energy tank
(eq. (17)) computes the joint torques at 1 kHz from MuJoCo's joint state and contact wrench.

The controller is the scenario's, built by ``phorce.Controller.from_scenario("polishing",
urdf=..., ee_frame="panda_hand_tcp")``: Table I's experiment gains (K_x = 1500 N/m,
K_r = 200 N·m/rad, K_p = 1, K_i = 2.5, K_d = 0), critical damping, ρ on, T(0) = T_l, for the
rigid-joint robot (the Panda of MuJoCo is rigid). The phases are the scenario's, placed
relative to the Panda's start (the ready pose, hand down) with the runner's schedule
(``phorce.Schedule``):

1. impedance only, set-point moved to 2 cm above the table (the table is 5.6 cm below
   the start, as in ``scenarios/polishing.toml``);
2. impedance only, set-point 5 mm into the table: contact;
3. force control on, F_d = 10 N (ramped over 0.5 s);
4a. circles of 5 cm radius, 3 s per revolution, in the table plane.

As in the runner, F_ext reaches the controller through a 10 Hz first-order low-pass (the
paper's observer), and while the force loop is open the controller sees F_ext = F_d = 0.

Run:  python examples/python/mujoco_polishing.py [--out out/mujoco-polishing] [--short]
Writes ``timeseries.csv``, ``summary.json`` and (with matplotlib) ``polishing.png``, the
panels of the runner's polishing plot: force, tank energy, path in the table plane.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import mujoco
import phorce
from phorce import mujoco as pmj

ROOT = Path(__file__).resolve().parents[2]
PANDA = ROOT / "models" / "panda.urdf"
#: phorce's runner on the same situation and robot (the Panda, rigid, with Menagerie's armature
#: in its plant and in its controller's inertia), for ``--compare-runner``.
RUNNER_SCENARIO = ROOT / "scenarios" / "robots" / "panda-polishing.toml"

#: The table's distance below the start, the approach height and the press depth, from
#: scenarios/polishing.toml (start 0.656 m, table 0.60 m, set-points 0.62 m and 0.595 m).
TABLE_BELOW_START = 0.056
APPROACH_ABOVE_TABLE = 0.02
PRESS_INTO_TABLE = 0.005


def phases(p0: np.ndarray, table: float, short: bool) -> list[dict]:
    """The polishing phases (scenarios/polishing.toml) relative to the start ``p0``; the short
    form (for CI) keeps every phase, the approach shorter, the force hold as long (the
    PI force loop needs its 3 s to settle) and one full circle."""
    d = [1.0, 1.0, 3.0, 3.0] if short else [1.5, 1.5, 3.0, 4.5]
    x, y = float(p0[0]), float(p0[1])
    return [
        {"name": "1", "duration": d[0], "setpoint_to": [x, y, table + APPROACH_ABOVE_TABLE]},
        {"name": "2", "duration": d[1], "setpoint_to": [x, y, table - PRESS_INTO_TABLE]},
        {"name": "3", "duration": d[2], "force": True},
        {"name": "4a", "duration": d[3], "force": True, "circle": {"radius": 0.05, "period": 3.0}},
    ]


COLUMNS = [
    "t", "phase", "x", "y", "z", "setpoint_x", "setpoint_y", "setpoint_z",
    "f_ext_x", "f_ext_y", "f_ext_z", "f_meas_z", "f_d_z", "force_error_z",
    "tank_energy", "rho_t", "alpha", "in_contact",
] + [f"q{i}" for i in range(1, 8)] + [f"tau{i}" for i in range(1, 8)]


def simulate(
    short: bool = False,
    armature: float = 0.0,
    timestep: float = 0.5e-3,
    stiff_contact: bool = False,
    friction: float = 0.2,
) -> dict:
    """Runs the loop; returns the recorded rows, the schedule, the controller and timings.
    ``stiff_contact`` keeps MuJoCo's default contact impedance instead of the compliant pad
    (:data:`phorce.mujoco.COMPLIANT_PAD`)."""
    model = pmj.panda_model(PANDA)
    q0 = pmj.PANDA_READY.copy()
    p0, r0 = model.fk(q0)
    table = float(p0[2]) - TABLE_BELOW_START
    scene = pmj.load_panda(
        table,
        urdf=PANDA,
        armature=armature,
        timestep=timestep,
        friction=friction,
        solimp=None if stiff_contact else pmj.COMPLIANT_PAD,
    )
    m, d = scene.model, scene.data
    ctrl = phorce.Controller.from_scenario("polishing", urdf=PANDA, ee_frame=pmj.PANDA_EE)
    sched = phorce.Schedule(phases(p0, table, short), p0, [0.0, 0.0, 10.0], force_ramp=0.5)
    h = ctrl.period
    substeps = max(1, round(h / m.opt.timestep))
    gain = pmj.lowpass_gain(10.0, h)

    d.qpos[:] = q0
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    ticks = round(sched.duration / h)
    rows = np.zeros((ticks + 1, len(COLUMNS)))
    filtered = np.zeros(6)
    zeros6 = np.zeros(6)
    tau = np.zeros(7)
    wall = time.perf_counter()
    tick_time = 0.0
    for k in range(ticks + 1):
        t = k * h
        ref = sched.at(t)
        mujoco.mj_forward(m, d)  # contacts and positions of the current state
        w = pmj.contact_wrench(scene)
        filtered += gain * (w - filtered)
        force = ref["force"]
        ctrl.set_reference(
            position=ref["setpoint"],
            rotation=r0,
            wrench=ref["wrench"] if force else zeros6,
            wrench_rate=ref["wrench_rate"] if force else zeros6,
        )
        t0 = time.perf_counter()
        ctrl.tick(d.qpos, d.qvel, filtered if force else zeros6, out=tau)
        tick_time += time.perf_counter() - t0
        st = ctrl.status
        p = pmj.ee_position(scene)
        rows[k] = [
            t, ref["phase"], *p, *ref["setpoint"], *w[:3], filtered[2], ref["wrench"][2],
            filtered[2] - ref["wrench"][2], ctrl.tank_energy, st["rho_t"], st["alpha"],
            float(d.ncon > 0), *d.qpos, *tau,
        ]
        if not np.all(np.isfinite(tau)) or not np.all(np.isfinite(d.qpos)):
            rows = rows[: k + 1]
            break
        d.qfrc_applied[:] = tau
        for _ in range(substeps):
            mujoco.mj_step(m, d)
    wall = time.perf_counter() - wall
    return {
        "rows": rows,
        "schedule": sched,
        "table_height_m": table,
        "p0_m": p0.tolist(),
        "controller": ctrl,
        "wall_s": wall,
        "tick_s": tick_time / len(rows),
        "substeps": substeps,
        "timestep_s": m.opt.timestep,
    }


def metrics(series: dict, sched, table_height: float, books: dict | None) -> dict:
    """The runner's metrics (src/runner/metrics.rs) on a run's ``series`` (column name ->
    array, the runner's column names): the RMS force error per force phase (the force error
    is the runner's, measured (filtered) minus desired), regulation over the final second of
    force control (within 2 % of |f_d|), the tracking error in the table plane while
    polishing, the tank's use, the drop below the table. ``books`` is the tank ledger
    (``Controller.books``, or the runner summary's ``tank``)."""
    phase = series["phase"]
    t = series["t"]
    err = series["force_error_z"]
    out = {"rms_force_error_by_phase_n": {}, "mean_force_error_by_phase_n": {}}
    for i, name in enumerate(sched.names):
        sel = phase == i
        if sched.span(i)[2] and sel.any():
            out["rms_force_error_by_phase_n"][name] = float(np.sqrt(np.mean(err[sel] ** 2)))
            out["mean_force_error_by_phase_n"][name] = float(np.mean(err[sel]))
    end = max(sched.span(i)[1] for i in range(len(sched.names)) if sched.span(i)[2])
    last = (t >= end - 1.0 - 1e-9) & (t <= end + 1e-9)
    out["max_force_error_final_second_n"] = float(np.abs(err[last]).max())
    out["final_force_error_n"] = float(err[last][-1])
    out["regulated"] = bool(np.abs(err[last]).max() <= 0.02 * 10.0)
    polish = phase == len(sched.names) - 1
    dxy = np.stack([series["x"] - series["setpoint_x"], series["y"] - series["setpoint_y"]], axis=1)[polish]
    out["tracking_error_in_plane_rms_m"] = float(np.sqrt(np.mean(np.sum(dxy**2, axis=1))))
    out["tracking_error_in_plane_max_m"] = float(np.max(np.linalg.norm(dxy, axis=1)))
    tank = series["tank_energy"]
    out["tank"] = {"initial_j": float(tank[0]), "final_j": float(tank[-1]), "min_j": float(tank.min()), "max_j": float(tank.max())}
    if books is not None:
        get = lambda *keys: next(float(books[k]) for k in keys if k in books)  # noqa: E731
        out["tank"].update(
            {
                "from_dissipation_j": get("from_dissipation", "from_dissipation_j"),
                "to_force_part_j": get("to_force_part", "to_force_part_j"),
                "returned_by_force_part_j": get("returned_by_force_part", "returned_by_force_part_j"),
                "depleted_ticks": int(get("depleted_ticks")),
                "ledger_residual_j": get("balance", "ledger_residual_j"),
            }
        )
        out["tank"]["net_drain_by_force_part_j"] = out["tank"]["to_force_part_j"] - out["tank"]["returned_by_force_part_j"]
    out["max_drop_below_table_m"] = float(max(0.0, table_height - series["z"].min()))
    out["duration_s"] = float(t[-1])
    return out


def mujoco_metrics(run: dict) -> dict:
    """:func:`metrics` of the MuJoCo run, with the contact force's own error (unfiltered)."""
    rows = run["rows"]
    series = {n: rows[:, i] for i, n in enumerate(COLUMNS)}
    ctrl = run["controller"]
    out = metrics(series, run["schedule"], run["table_height_m"], ctrl.books)
    contact_err = series["f_ext_z"] - series["f_d_z"]
    out["rms_contact_force_error_by_phase_n"] = {
        name: float(np.sqrt(np.mean(contact_err[series["phase"] == i] ** 2)))
        for i, name in enumerate(run["schedule"].names)
        if run["schedule"].span(i)[2]
    }
    contact = series["in_contact"] > 0
    out["first_contact_s"] = float(series["t"][np.argmax(contact)]) if contact.any() else None
    out["controller_faults"] = int(sum(ctrl.faults.values()))
    out["completed"] = bool(len(rows) == round(run["schedule"].duration / ctrl.period) + 1)
    return out


#: This example's column names -> the runner's (``timeseries.csv``: ``block.port [unit]``,
#: looked up without the unit).
RUNNER_COLUMNS = {
    "t": "t",
    "phase": "schedule.phase",
    "x": "ee.position.x",
    "y": "ee.position.y",
    "z": "ee.position.z",
    "setpoint_x": "setpoint.position.x",
    "setpoint_y": "setpoint.position.y",
    "setpoint_z": "setpoint.position.z",
    "f_ext_z": "ee.external_wrench.f.z",
    "f_meas_z": "sensor.wrench.f.z",
    "f_d_z": "controller.f_d.z",
    "force_error_z": "sensor.force_error.z",
    "tank_energy": "tank.energy",
    "in_contact": "environment.in_contact",
}


def runner_metrics() -> dict:
    """The same metrics of phorce's own runner on ``scenarios/robots/panda-polishing.toml``:
    the same Panda (``models/panda.urdf``, rigid) on phorce's own plant, with the same
    controller gains, tank, sensor and phases; its table (a spring-damper with Coulomb and
    viscous friction) and the armature of its drives are the scenario's."""
    import tomllib  # Python 3.11 (the package supports 3.10; --compare-runner is run by hand)

    scenario = str(RUNNER_SCENARIO)
    result = phorce.run(scenario)
    sched = phorce.Schedule.from_scenario(scenario, result.summary["p0_m"])
    tank = result.summary["runs"]["panda-polishing"]["tank"]
    table = tomllib.loads(RUNNER_SCENARIO.read_text())["environment"]["height"]
    r = {ours: result[theirs] for ours, theirs in RUNNER_COLUMNS.items()}
    out = metrics(r, sched, table, tank)
    out["rms_contact_force_error_by_phase_n"] = {
        name: float(np.sqrt(np.mean((r["f_ext_z"] - r["f_d_z"])[r["phase"] == i] ** 2)))
        for i, name in enumerate(sched.names)
        if sched.span(i)[2]
    }
    contact = r["in_contact"] > 0
    out["first_contact_s"] = float(r["t"][np.argmax(contact)]) if contact.any() else None
    return out, r


def _pyplot():
    """matplotlib's pyplot on the Agg backend, or None without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    return plt


def plot(run: dict, path: Path) -> bool:
    plt = _pyplot()
    if plt is None:
        return False
    rows = run["rows"]
    c = {n: i for i, n in enumerate(COLUMNS)}
    t = rows[:, 0]
    fig, ax = plt.subplots(3, 1, figsize=(8, 9))
    ax[0].plot(t, rows[:, c["f_ext_z"]], label="F_ext,z (MuJoCo contact)")
    ax[0].plot(t, rows[:, c["f_meas_z"]], label="measured (10 Hz low-pass)")
    ax[0].plot(t, rows[:, c["f_d_z"]], "--", label="F_d,z")
    ax[0].set_ylabel("force [N]")
    ax[0].legend(loc="lower right")
    ax[1].plot(t, rows[:, c["tank_energy"]])
    ax[1].set_ylabel("tank energy T [J]")
    ax[1].set_xlabel("t [s]")
    sched = run["schedule"]
    for i in range(len(sched.names)):
        for a in ax[:2]:
            a.axvline(sched.span(i)[0], color="0.8", lw=0.8)
    polish = rows[:, c["phase"]] >= len(sched.names) - 1
    ax[2].plot(rows[polish, c["setpoint_x"]], rows[polish, c["setpoint_y"]], "--", label="set-point")
    ax[2].plot(rows[polish, c["x"]], rows[polish, c["y"]], label="TCP")
    ax[2].set_aspect("equal")
    ax[2].set_xlabel("x [m]")
    ax[2].set_ylabel("y [m]")
    ax[2].legend()
    fig.suptitle("Panda in MuJoCo, phorce's unified controller at 1 kHz: polishing (Fig. 9)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def plot_comparison(run: dict, runner, path: Path) -> bool:
    """Force and tank energy of the MuJoCo run beside phorce's runner, both on the Panda."""
    plt = _pyplot()
    if plt is None:
        return False
    rows = run["rows"]
    c = {n: i for i, n in enumerate(COLUMNS)}
    fig, ax = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    for col, (title, t, fz, fd, tank) in enumerate(
        [
            ("MuJoCo: Panda (rigid), phorce's controller", rows[:, 0], rows[:, c["f_meas_z"]], rows[:, c["f_d_z"]], rows[:, c["tank_energy"]]),
            ("phorce's runner: Panda (rigid), own plant (robots/panda-polishing)", runner["t"], runner["f_meas_z"], runner["f_d_z"], runner["tank_energy"]),
        ]
    ):
        ax[0, col].plot(t, fz, label="measured F_z (10 Hz low-pass)")
        ax[0, col].plot(t, fd, "--", label="F_d,z")
        ax[0, col].set_title(title, fontsize=10)
        ax[0, col].set_ylim(-1, 14)
        ax[1, col].plot(t, tank)
        ax[1, col].set_xlabel("t [s]")
    ax[0, 0].set_ylabel("force [N]")
    ax[1, 0].set_ylabel("tank energy T [J]")
    ax[0, 0].legend(loc="lower right")
    fig.suptitle("Polishing (Fig. 9) on the Panda: the same controller and phases on two simulators")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "mujoco-polishing")
    ap.add_argument("--short", action="store_true", help="the short form run in CI")
    ap.add_argument("--armature", type=float, default=0.0, help="MuJoCo joint armature [kg m^2]")
    ap.add_argument("--friction", type=float, default=0.2, help="Coulomb friction of the table")
    ap.add_argument(
        "--stiff-contact",
        action="store_true",
        help="MuJoCo's default contact impedance instead of the compliant pad",
    )
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument(
        "--compare-runner",
        action="store_true",
        help="also run phorce's runner on scenarios/robots/panda-polishing.toml (the same Panda) "
        "and write comparison.json and comparison.png",
    )
    args = ap.parse_args(argv)
    run = simulate(
        short=args.short,
        armature=args.armature,
        stiff_contact=args.stiff_contact,
        friction=args.friction,
    )
    summary = mujoco_metrics(run)
    summary.update(
        {
            "robot": "Franka Panda (models/panda.urdf), rigid, in MuJoCo " + mujoco.__version__,
            "controller": "phorce unified controller with tank (scenario polishing's gains)",
            "controller_rate_hz": 1.0 / run["controller"].period,
            "mujoco_timestep_s": run["timestep_s"],
            "mujoco_substeps_per_tick": run["substeps"],
            "armature_kg_m2": args.armature,
            "friction": args.friction,
            "contact": "mujoco-default" if args.stiff_contact else "compliant-pad",
            "table_height_m": run["table_height_m"],
            "p0_m": run["p0_m"],
            "short": args.short,
            "wall_s": run["wall_s"],
            "python_tick_us": run["tick_s"] * 1e6,
        }
    )
    args.out.mkdir(parents=True, exist_ok=True)
    np.savetxt(args.out / "timeseries.csv", run["rows"], delimiter=",", header=",".join(COLUMNS), comments="")
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if not args.no_plots:
        plot(run, args.out / "polishing.png")
    if args.compare_runner:
        theirs, runner = runner_metrics()
        if not args.no_plots:
            plot_comparison(run, runner, args.out / "comparison.png")
        (args.out / "comparison.json").write_text(json.dumps({"mujoco_panda": summary, "phorce_runner_panda": theirs}, indent=2) + "\n")
    print(json.dumps({k: summary[k] for k in ("rms_force_error_by_phase_n", "max_force_error_final_second_n", "regulated", "tracking_error_in_plane_rms_m", "tank")}, indent=2))
    print(f"wrote {args.out}")
    return 0 if summary["completed"] else 1


if __name__ == "__main__":
    sys.exit(main())
