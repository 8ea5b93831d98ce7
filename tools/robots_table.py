#!/usr/bin/env python3
"""Print the table of `docs/robots.md` ("What they give") from the runs' `summary.json`.

Usage: tools/robots_table.py [OUT_DIR]   (default `out/robots`)

OUT_DIR holds the four runs as `docs/robots.md`'s commands write them
(`cargo run --release -- run scenarios/robots/NAME.toml --out out/robots`): `lwr3-rigid-fig7`,
`panda-fig7`, `ur5-fig7`, `panda-polishing`. The Markdown table goes to stdout; paste it over
the one in the doc. Run by hand, no dependencies beyond the standard library.
"""

import json
import pathlib
import sys

NAMES = ["lwr3-rigid-fig7", "panda-fig7", "ur5-fig7", "panda-polishing"]


def sci(x):
    """Two significant digits in scientific notation, `e-5` not `e-05`, a true minus sign."""
    m, e = f"{x:.1e}".split("e")
    s = m if int(e) == 0 else f"{m}e{int(e)}"
    return s.replace("-", "−", 1) if s.startswith("-") else s


def signed(s):
    return s.replace("-", "−", 1) if s.startswith("-") else s


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/robots")
    runs = [json.loads((out / n / "summary.json").read_text()) for n in NAMES]

    def row(label, f):
        return f"| {label} | " + " | ".join(f(i, s) for i, s in enumerate(runs)) + " |"

    def err_end(_, s):
        x = s["final_force_error_n"]
        return sci(x) if abs(x) < 1e-2 else signed(f"{x:.2f}") + " (while circling)"

    def err_max(_, s):
        x = s["max_force_error_final_second_n"]
        return sci(x) if x < 1e-2 else f"{x:.2f}"

    def regulated(_, s):
        if s["regulated"]:
            return "yes"
        x = s["max_force_error_final_second_n"]
        return f"**no**: {x:.2f} N over the final second (band 0.2 N)"

    def sampling(_, s):
        b = s["books"]
        return f"{b['sampling_created_j']:#.3g} / {b['sampling_paid_j']:#.3g}"

    def plant(_, s):
        b = s["books"]
        return f"{sci(b['plant_residual_j'])} (of {b['plant_scale_j']:.0f})"

    def loop(_, s):
        p = s["physics_step"]
        return (
            f"{p['sampled_loop_spectral_radius']:.4f} / "
            f"{p['sampled_loop_discrete_damping']:.3f}"
        )

    lines = [
        "| figure | LWR-III rigid | Panda | UR5 | Panda polishing |",
        "|---|---|---|---|---|",
        row("regulated (final second within 2 % of `|f_d|`)", regulated),
        row("force error at the end [N]", err_end),
        row("max force error, final second [N]", err_max),
        row("first contact [s]", lambda _, s: f"{s['first_contact_s']:.3f}"),
        row("peak contact force [N]", lambda _, s: f"{s['peak_contact_force_n']:.1f}"),
        row(
            "max drop below the surface [m]",
            lambda _, s: f"{s['max_drop_below_surface_m']:.3f}",
        ),
        row(
            "minimum tank energy [J]",
            lambda i, s: sci(s["min_tank_energy_j"]).replace("1.0e", "1e")
            + (" (= `T_l`)" if i == 0 else ""),
        ),
        row(
            "controller books passive",
            lambda _, s: "yes" if s["books"]["controller_passive"] else "no",
        ),
        row("energy created by sampling, paid by the tank [J]", sampling),
        row("plant books residual [J] (of the plant's energy scale)", plant),
        row("sampled loop: spectral radius / discrete damping `D h/m`", loop),
    ]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
