#!/usr/bin/env python3
"""Collects criterion results and Pinocchio figures into the tables of benches/README.md.

  collect.py snapshot <criterion-dir> <out.json>
      One run: for every bench in <criterion-dir> (target/criterion), the median of its
      per-iteration sample times and the inter-quartile range of the samples, in ns.
  collect.py table <run1.json> [<run2.json> ...] [--pinocchio <pin1.txt> ...]
      Markdown: per bench, the median over runs of the per-run medians and the spread
      (min-max of the per-run medians); with Pinocchio outputs (run.sh's stdout), the
      phorce/Pinocchio ratios for the Panda: of the medians, and of the fastest samples
      (the least disturbed estimate on a shared machine: criterion's fastest sample vs
      Pinocchio's fastest repetition).
"""
import json
import pathlib
import statistics
import sys

# phorce bench (panda, const) -> Pinocchio case, in run.sh's output.
PINOCCHIO = [
    ("forward_kinematics_joints", "forwardKinematics(q)"),
    ("frame_jacobian", "computeJointJacobians(q)+getFrameJacobian(LWA)"),
    ("rnea", "rnea(q,qd,qdd)"),
    ("gravity", "computeGeneralizedGravity(q)"),
    ("nonlinear_effects", "nonLinearEffects(q,qd)"),
    ("crba", "crba(q)+symmetrize"),
    ("coriolis_matrix", "computeCoriolisMatrix(q,qd)"),
    ("aba", "aba(q,qd,tau)"),
    ("impedance_tick", "impedance tick (FK+frames+J+crba+LLT+Lambda+g)"),
]
FUSED = "impedance tick fused (crbaWORLD+J+LLT+Lambda+g)"
# Extra cases of the extended copy of bench.cpp (see README): the same work as phorce's call.
EXTENDED = [
    ("forward_kinematics", "forwardKinematics(q)+updateFramePlacements"),
    ("crba", "crba(q,WORLD)+symmetrize"),
]


def snapshot(crit_dir, out):
    rows = {}
    for bench in pathlib.Path(crit_dir).glob("**/new/benchmark.json"):
        meta = json.loads(bench.read_text())
        sample = json.loads((bench.parent / "sample.json").read_text())
        per_iter = sorted(t / n for t, n in zip(sample["times"], sample["iters"]))
        q = statistics.quantiles(per_iter, n=4)
        rows[meta["full_id"]] = {
            "median_ns": statistics.median(per_iter),
            "min_ns": per_iter[0],
            "q1_ns": q[0],
            "q3_ns": q[2],
            "samples": len(per_iter),
        }
    pathlib.Path(out).write_text(json.dumps(rows, indent=1, sort_keys=True))
    print(f"{len(rows)} benches -> {out}")


def fmt(ns):
    if ns >= 1e6:
        return f"{ns / 1e6:.2f} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.2f} µs"
    return f"{ns:.0f} ns"


def parse_pinocchio(path, column=1):
    """{case: ns} from run.sh's table; column 1 = median, 2 = min over its repetitions."""
    out = {}
    for line in pathlib.Path(path).read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        parts = line.rsplit(None, 3)
        if len(parts) == 4:
            try:
                out[parts[0].strip()] = float(parts[column])
            except ValueError:
                pass
    return out


def table(runs, pins):
    data = [json.loads(pathlib.Path(r).read_text()) for r in runs]
    ids = sorted(set().union(*data))
    print(f"| bench | median | spread over {len(data)} runs (min–max of run medians) | IQR within a run |")
    print("|---|---:|---|---|")
    med = {}
    best = {}
    for i in ids:
        ms = [d[i]["median_ns"] for d in data if i in d]
        best[i] = min(d[i].get("min_ns", d[i]["median_ns"]) for d in data if i in d)
        iqr = [(d[i]["q3_ns"] - d[i]["q1_ns"]) / d[i]["median_ns"] for d in data if i in d]
        med[i] = statistics.median(ms)
        print(
            f"| `{i}` | {fmt(med[i])} | {fmt(min(ms))} – {fmt(max(ms))} "
            f"| ±{100 * statistics.median(iqr) / 2:.1f} % |"
        )
    if not pins:
        return
    p = [parse_pinocchio(x) for x in pins]
    p_min = [parse_pinocchio(x, 2) for x in pins]
    print()
    print(
        f"| algorithm (Panda) | phorce `const` | phorce `dyn` | Pinocchio (median of {len(p)} runs; min–max) "
        "| const / Pinocchio | dyn / Pinocchio | const / Pinocchio, fastest samples |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|")
    for ours, theirs in PINOCCHIO + [("impedance_tick", FUSED)] + EXTENDED:
        vals = [x[theirs] for x in p if theirs in x]
        if not vals:
            continue
        pin = statistics.median(vals)
        c = med.get(f"dynamics/{ours}/panda/const")
        d = med.get(f"dynamics/{ours}/panda/dyn")
        label = {
            FUSED: "impedance_tick (vs Pinocchio's fused tick)",
            EXTENDED[0][1]: "forward_kinematics (vs Pinocchio FK + updateFramePlacements)",
            EXTENDED[1][1]: "crba (vs Pinocchio crba, WORLD convention)",
        }.get(theirs, ours)
        cb = best.get(f"dynamics/{ours}/panda/const")
        pin_best = min(x[theirs] for x in p_min if theirs in x)
        print(
            f"| {label} | {fmt(c)} | {fmt(d)} | {pin:.0f} ns ({min(vals):.0f}–{max(vals):.0f}) "
            f"| **{c / pin:.2f}** | {d / pin:.2f} | {cb / pin_best:.2f} ({fmt(cb)} / {pin_best:.0f} ns) |"
        )


def main(argv):
    if len(argv) >= 3 and argv[0] == "snapshot":
        snapshot(argv[1], argv[2])
    elif len(argv) >= 2 and argv[0] == "table":
        args = argv[1:]
        pins = []
        if "--pinocchio" in args:
            k = args.index("--pinocchio")
            args, pins = args[:k], args[k + 1 :]
        table(args, pins)
    else:
        print(__doc__)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
