#!/usr/bin/env python3
"""What one controller tick costs through Python, against the Rust tick.

Times, on the Panda (rigid, `phorce.Controller` with phorce's defaults = Table I) along a
smooth 1 kHz trajectory with a contact wrench:

- ``python_tick``: ``ctrl.tick(q, qd, wrench, out=buf)`` called from Python (the binding
  reads the three arrays into preallocated buffers, runs the Rust tick, writes the torque);
- ``python_tick_new_array``: the same returning a new NumPy array (no ``out``);
- ``rust_loop``: ``ctrl.replay(...)`` divided by the ticks: the same ticks in one Rust loop
  (no Python between ticks; includes the row copies);
- ``call_overhead``: a native method that does nothing but return (``ctrl.nv``) and a
  ``tick`` whose argument check fails (the cost of crossing the boundary with arrays);
- optionally ``pinocchio_rnea`` / ``pinocchio_crba``: one Pinocchio call through its Python
  bindings (``pip install pin``), the cost of a dynamics call from Python in that library.

Blocks are short (200 ticks, about 1 ms) so that most of them run within one time slice of
a shared machine's scheduler (a 4 ms slice preempts a longer block and the median measures
the other processes). Each figure is the median over ``--repeats`` blocks of ``--ticks`` ticks (per-tick mean
inside a block); ``fastest_block_us`` has the fastest block of each (the least disturbed by
the other processes of a shared machine). Compare with ``control/unified_tick_rigid/panda/dyn`` of criterion
(``cargo bench -p phorce-benches --bench control -- unified_tick_rigid/panda/dyn``), run in
the same sitting: this machine is shared and noisy.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

import phorce

ROOT = Path(__file__).resolve().parents[2]
PANDA = ROOT / "models" / "panda.urdf"
Q0 = np.array([0.0, -0.4, 0.0, -2.2, 0.0, 1.9, 0.785])


def trajectory(n: int):
    t = np.arange(n) * 1e-3
    w = 2 * np.pi * np.array([0.5, 0.7, 0.3, 0.9, 1.1, 0.4, 0.8])
    q = Q0 + 0.05 * np.sin(np.outer(t, w))
    qd = 0.05 * w * np.cos(np.outer(t, w))
    f = np.zeros((n, 6))
    f[:, 2] = 8.0 + 2.0 * np.sin(2 * np.pi * 2 * t)
    return np.ascontiguousarray(q), np.ascontiguousarray(qd), f


BEST: dict[str, float] = {}


def per_tick(fn, ticks: int, repeats: int, name: str = "") -> float:
    """The median per-call time over ``repeats`` blocks; the fastest block goes to BEST."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append((time.perf_counter() - t0) / ticks)
    if name:
        BEST[name] = min(samples) * 1e6
    return statistics.median(samples)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--ticks", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=301)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    n = a.ticks
    q, qd, f = trajectory(n)
    rows_q = list(q)
    rows_qd = list(qd)
    rows_f = list(f)
    ctrl = phorce.Controller(PANDA, "panda_hand_tcp")
    ctrl.set_reference(wrench=[0, 0, 10, 0, 0, 0])
    ctrl.tick(q[0], qd[0], f[0])
    out = np.zeros(7)

    def py_out():
        tick = ctrl.tick
        for k in range(n):
            tick(rows_q[k], rows_qd[k], rows_f[k], out=out)

    def py_new():
        tick = ctrl.tick
        for k in range(n):
            tick(rows_q[k], rows_qd[k], rows_f[k])

    def rust_loop():
        ctrl.replay(q, qd, f)

    def getter():
        for _ in range(n):
            ctrl.nv

    bad = np.zeros(6)

    def failing():
        for _ in range(n):
            try:
                ctrl.tick(bad, bad, bad)
            except phorce.BadInputError:
                pass

    def empty():
        for k in range(n):
            pass

    res = {
        "python_tick_us": per_tick(py_out, n, a.repeats, "python_tick_us") * 1e6,
        "python_tick_new_array_us": per_tick(py_new, n, a.repeats, "python_tick_new_array_us") * 1e6,
        "rust_loop_us": per_tick(rust_loop, n, a.repeats, "rust_loop_us") * 1e6,
        "getter_call_us": per_tick(getter, n, a.repeats, "getter_call_us") * 1e6,
        "empty_loop_us": per_tick(empty, n, a.repeats, "empty_loop_us") * 1e6,
        "failing_tick_us": per_tick(failing, n, max(3, a.repeats // 3)) * 1e6,
    }
    try:
        import pinocchio as pin

        model = pin.buildModelFromUrdf(str(PANDA))
        data = model.createData()

        def rnea():
            for k in range(n):
                pin.rnea(model, data, rows_q[k], rows_qd[k], rows_qd[k])

        def crba():
            for k in range(n):
                pin.crba(model, data, rows_q[k])

        res["pinocchio_rnea_us"] = per_tick(rnea, n, a.repeats, "pinocchio_rnea_us") * 1e6
        res["pinocchio_crba_us"] = per_tick(crba, n, a.repeats, "pinocchio_crba_us") * 1e6
        res["pinocchio_version"] = pin.__version__
    except ImportError:
        res["pinocchio"] = "not installed (pip install pin)"
    res["overhead_us"] = res["python_tick_us"] - res["rust_loop_us"]
    res["fastest_block_us"] = BEST
    print(json.dumps(res, indent=2))
    if a.json:
        a.json.write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
