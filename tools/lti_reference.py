#!/usr/bin/env python3
"""Reference positive-real verdicts and passivity indices for phorce-verify's LTI test.

Writes verify/tests/fixtures/lti_reference.json. CI never runs this script: the fixture is
committed, and verify/tests/lti_reference.rs compares phorce-verify's Hamiltonian level-set
test against it. See tools/README.md ("lti_reference.py").

Two independent methods, neither of which is the one phorce-verify uses:

1. A dense frequency sweep of nu(w) = 1/2 lambda_min(G(jw) + G(jw)^H) with numpy (200 001
   log-spaced frequencies in [1e-4, 1e4] * w_ref, plus w = 0 and w = inf), refined with
   scipy.optimize.minimize_scalar (bounded, around the best grid point). This gives the
   input-feedforward passivity index nu and the frequency where it is attained, and the
   verdict "positive real" = (A has no eigenvalue with Re > 1e-9) and (nu >= -1e-9).
2. python-control's LMI test control.ispassive (KYP LMI solved by cvxopt) and
   control.get_input_ff_index, recorded as a second opinion. Strict LMIs cannot certify
   lossless systems (imaginary-axis poles), so for those the LMI answer is recorded but the
   sweep verdict (with the analytic argument in the system's note) is the reference.
"""

import json
import math
import os
import sys

import numpy as np
import scipy
import scipy.optimize
import control
import cvxopt

OUT = os.path.join(os.path.dirname(__file__), "..", "verify", "tests", "fixtures", "lti_reference.json")


def systems():
    """The reference systems: (name, note, A, B, C, D), SI units."""
    m, c = 2.0, 0.5
    yield ("damped_mass",
           "force -> velocity of a 2 kg mass with 0.5 N s/m damping: G = 0.5/(s + 0.25), PR, nu = 0 at w -> inf",
           [[-c / m]], [[1.0]], [[1.0 / m]], [[0.0]])
    yield ("lossless_oscillator",
           "force -> velocity of 1 kg on 4 N/m, state (p, q): G = s/(s^2 + 4), lossless: PR with Re G(jw) = 0",
           [[0.0, -4.0], [1.0, 0.0]], [[1.0], [0.0]], [[1.0, 0.0]], [[0.0]])
    yield ("lag_with_feedthrough",
           "G = 1/((s + 1)(s + 2)) + 0.05: Re G(jw) < 0 for w^2 > about 2: not PR, nu < 0",
           [[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.05]])
    m1, m2, k, c1 = 1.0, 2.0, 10.0, 0.4
    a = [[-c1 / m1, 0.0, -k], [0.0, 0.0, k], [1.0 / m1, -1.0 / m2, 0.0]]
    yield ("collocated_two_mass",
           "two masses (1 kg, 2 kg) joined by 10 N/m, 0.4 N s/m damping on mass 1; forces -> velocities of the same masses (2x2, state p1, p2, q): PR",
           a, [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]], [[1.0 / m1, 0.0, 0.0], [0.0, 1.0 / m2, 0.0]], [[0.0, 0.0], [0.0, 0.0]])
    yield ("non_collocated_two_mass",
           "the same two masses; force on mass 1 -> velocity of mass 2 (non-collocated): not PR",
           a, [[1.0], [0.0], [0.0]], [[0.0, 1.0 / m2, 0.0]], [[0.0]])
    yield ("lag_plus_feedthrough_strict",
           "G = 1/(s + 1) + 0.3: strictly input passive, nu = 0.3 (w -> inf)",
           [[-1.0]], [[1.0]], [[1.0]], [[0.3]])


def half_min_eig(A, B, C, D, w):
    n = A.shape[0]
    if math.isinf(w):
        G = D.astype(complex)
    else:
        G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B) + D
    return 0.5 * np.linalg.eigvalsh(G + G.conj().T)[0]


def sweep(A, B, C, D):
    eig = np.linalg.eigvals(A)
    w_ref = max(1.0, max(abs(eig))) if len(eig) else 1.0
    grid = np.concatenate(([0.0], w_ref * np.logspace(-4, 4, 200001)))
    vals = np.array([half_min_eig(A, B, C, D, w) for w in grid])
    i = int(np.argmin(vals))
    best, best_w = float(vals[i]), float(grid[i])
    lo = grid[max(i - 1, 0)]
    hi = grid[min(i + 1, len(grid) - 1)]
    if hi > lo:
        r = scipy.optimize.minimize_scalar(lambda w: half_min_eig(A, B, C, D, w), bounds=(lo, hi),
                                           method="bounded", options={"xatol": 1e-12 * max(hi, 1.0)})
        if r.fun < best:
            best, best_w = float(r.fun), float(r.x)
    at_inf = float(half_min_eig(A, B, C, D, math.inf))
    if at_inf <= best:
        best, best_w = at_inf, math.inf
    return best, best_w, float(max(e.real for e in eig)), eig


def lmi_opinion(sysc):
    try:
        passive = bool(control.ispassive(sysc))
    except Exception as e:  # noqa: BLE001 - record any solver failure as such
        passive = "error: " + type(e).__name__
    try:
        ifp = float(control.get_input_ff_index(sysc))
    except Exception as e:  # noqa: BLE001
        ifp = "error: " + type(e).__name__
    return passive, ifp


def main():
    cvxopt.solvers.options["show_progress"] = False
    out = []
    for name, note, A, B, C, D in systems():
        An, Bn, Cn, Dn = (np.array(x, dtype=float) for x in (A, B, C, D))
        nu, w, alpha, eig = sweep(An, Bn, Cn, Dn)
        stable = alpha <= 1e-9
        passive = bool(stable and nu >= -1e-9)
        lmi_passive, lmi_ifp = lmi_opinion(control.ss(An, Bn, Cn, Dn))
        entry = {
            "name": name, "note": note, "A": A, "B": B, "C": C, "D": D,
            "positive_real": passive,
            "index": nu,
            "worst_frequency": None if math.isinf(w) else w,
            "spectral_abscissa": alpha,
            "lmi_ispassive": lmi_passive,
            "lmi_input_ff_index": lmi_ifp,
        }
        print(f"{name:28s} PR={passive!s:5s} nu={nu:+.9e} w={w:.6g} alpha={alpha:+.3e} "
              f"LMI ispassive={lmi_passive} ifp={lmi_ifp}", file=sys.stderr)
        out.append(entry)
    doc = {
        "generator": (f"tools/lti_reference.py: numpy {np.__version__} dense sweep + scipy {scipy.__version__} "
                      f"minimize_scalar; python-control {control.__version__} ispassive/get_input_ff_index with "
                      f"cvxopt {cvxopt.__version__}"),
        "index_definition": "nu = 1/2 inf_w lambda_min(G(jw) + G(jw)^H), w in [0, inf]",
        "systems": out,
    }
    with open(OUT, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
