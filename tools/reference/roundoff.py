#!/usr/bin/env python3
"""Round-off growth of the closed loop itself, without pmabc: run a golden case twice in this
reference, once as written and once with the RK4 update re-associated
(x + (dt/6)k1 + (dt/3)k2 + (dt/3)k3 + (dt/6)k4 instead of x + dt/6·(k1 + 2k2 + 2k3 + k4)),
which changes every step's result by ~1 ulp, and print how far the two runs drift apart
(max |Δ| / max|column| per group of columns, and per time window).

    tools/reference/.venv/bin/python tools/reference/roundoff.py s1_corrected_10s
"""
import sys

import numpy as np

import pmabc_ref as R


def reassociated(a, b1, b2, b3, b4, dt):
    """The RK4 update with its sum re-associated: the same value in exact arithmetic, about
    one ulp apart in floating point."""
    return a + (dt / 6.0) * b1 + (dt / 3.0) * b2 + (dt / 3.0) * b3 + (dt / 6.0) * b4


def column_drift(ra, rb, cols):
    """|Δ| / max|column of ra| per column over the rows both runs have (ra, rb: lists of row
    dicts): {column: array over rows}. The measure of every round-off and sensitivity script
    here (compare.py's, per column's scale)."""
    n = min(len(ra), len(rb))
    out = {}
    for c in cols:
        va = np.array([r[c] for r in ra[:n]])
        vb = np.array([r[c] for r in rb[:n]])
        out[c] = np.abs(va - vb) / max(np.max(np.abs(va)), 1e-300)
    return out


def worst_drift(ra, rb, cols):
    """The largest [`column_drift`] over rows and columns, with its column: (value, column);
    (0.0, "") for no column."""
    return max([(0.0, "")] + [(float(np.max(v)), c) for c, v in column_drift(ra, rb, cols).items()])


def main(case, log_every=10):
    kw, pre = (R.CASES | R.EXTRA)[case]
    kw = dict(kw, log_every=int(log_every))
    a = R.ClosedLoop(R.Scenario(**kw), R.preset(pre)).run()
    b = R.ClosedLoop(R.Scenario(**kw), R.preset(pre)).run(combine=reassociated)
    n = min(len(a), len(b))
    t = np.array([r["t"] for r in a[:n]])
    groups = {
        "plant states": ["x", "vx", "y", "vy", "z", "vz", "phi", "dphi", "theta", "dtheta",
                         "psi", "dpsi"],
        "U, Omega_Phi": ["u1", "u2", "u3", "u4", "omega_phi"],
        "estimates": [c for c in a[0] if c.endswith("_hat")],
    }
    rel = column_drift(a, b, [c for cols in groups.values() for c in cols])
    print(f"case {case}: re-associated RK4 vs as written, {n} rows")
    for g, cols in groups.items():
        m, c = max((np.max(rel[c]), c) for c in cols)
        print(f"  {g:14s} max rel {m:9.2e} ({c})")
    edges = [0.0, 0.4, 0.41, 1.0, 2.0, 3.0, 5.0, 6.0, 8.0, 10.01]
    for lo, hi in zip(edges[:-1], edges[1:]):
        w = (t >= lo) & (t < hi)
        if w.any():
            m, c = max((np.max(r[w]), c) for c, r in rel.items())
            print(f"  [{lo:5.2f}, {hi:5.2f}) {m:9.2e} ({c})")


if __name__ == "__main__":
    main(*sys.argv[1:])
