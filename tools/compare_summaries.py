#!/usr/bin/env python3
"""Compare the `summary.json` files of two output trees (before and after a change).

Usage: tools/compare_summaries.py BEFORE_DIR AFTER_DIR [--rtol 1e-9] [--atol 1e-12]

Every `summary.json` under BEFORE_DIR (found recursively, e.g. `out/paper-sim-a/summary.json`,
`out/table-ii/free-motion/force/summary.json`) is matched with the file at the same relative
path under AFTER_DIR. Numbers are compared leaf by leaf: equal when
`|a - b| <= atol + rtol * max(|a|, |b|)`; strings, booleans and nulls must be identical (these
carry the verdicts: `regulated`, `controller_passive`, `within_bound`, divergence). The script
prints every leaf that moved, with both values and the relative change, groups them per file,
and exits 1 if any verdict (non-numeric leaf) differs or a file is missing, 0 otherwise (moved
numbers are reported, not judged: each one needs its documented reason).

Run by hand, no dependencies beyond the standard library.
"""

import argparse
import json
import math
import pathlib
import sys


def leaves(value, path=""):
    """Yields (path, leaf) for every leaf of a JSON value."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from leaves(v, f"{path}[{i}]")
    else:
        yield path, value


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def compare(before, after, rtol, atol):
    """Returns (moved numbers, changed verdicts) between two summaries."""
    a = dict(leaves(before))
    b = dict(leaves(after))
    moved, verdicts = [], []
    for key in sorted(set(a) | set(b)):
        if key not in a or key not in b:
            verdicts.append((key, a.get(key, "<absent>"), b.get(key, "<absent>")))
            continue
        x, y = a[key], b[key]
        if is_number(x) and is_number(y):
            if math.isnan(x) and math.isnan(y):
                continue
            scale = max(abs(x), abs(y))
            if abs(x - y) > atol + rtol * scale:
                rel = abs(x - y) / scale if scale > 0 else math.inf
                moved.append((key, x, y, rel))
        elif x != y:
            verdicts.append((key, x, y))
    return moved, verdicts


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before", type=pathlib.Path)
    p.add_argument("after", type=pathlib.Path)
    p.add_argument("--rtol", type=float, default=1e-9)
    p.add_argument("--atol", type=float, default=1e-12)
    args = p.parse_args()
    files = sorted(args.before.rglob("summary.json"))
    if not files:
        print(f"no summary.json under {args.before}", file=sys.stderr)
        return 1
    bad = False
    total_moved = 0
    for f in files:
        rel = f.relative_to(args.before)
        g = args.after / rel
        if not g.exists():
            print(f"{rel}: MISSING in {args.after}")
            bad = True
            continue
        moved, verdicts = compare(
            json.loads(f.read_text()), json.loads(g.read_text()), args.rtol, args.atol
        )
        total_moved += len(moved)
        status = "equal" if not moved and not verdicts else f"{len(moved)} moved"
        if verdicts:
            status += f", {len(verdicts)} VERDICTS/STRINGS CHANGED"
            bad = True
        print(f"{rel}: {status}")
        for key, x, y in verdicts:
            print(f"    ! {key}: {x!r} -> {y!r}")
        for key, x, y, r in moved:
            print(f"    ~ {key}: {x!r} -> {y!r}  (rel {r:.2e})")
    print(f"{len(files)} summaries, {total_moved} numbers moved beyond rtol {args.rtol:g}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
