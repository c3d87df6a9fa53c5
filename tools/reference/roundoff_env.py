#!/usr/bin/env python3
"""roundoff.py for the environment cases of pmabc_ref_env.py: the case run as written and
with its RK4 sum re-associated (~1 ulp per step), max |Δ| / max|column| over every column on
the 1 ms grid, overall and per time window. That is the closed loop's own round-off
amplification, the floor of any point-by-point comparison.

    tools/reference/.venv/bin/python tools/reference/roundoff_env.py CASE [t0,t1,...]
"""
import sys

import numpy as np

import pmabc_ref_env as E
import roundoff


def main(case, edges="0,0.1,0.2,0.3,0.4,0.41,0.5,0.6,0.7,0.8,1.0"):
    edges = [float(v) for v in edges.split(",")]
    a = E.make(case)
    a.sc.log_every = 10
    ra = a.run()
    b = E.make(case)
    b.sc.log_every = 10
    rb = b.run(combine=roundoff.reassociated)
    n = min(len(ra), len(rb))
    t = np.array([r["t"] for r in ra[:n]])
    rel = roundoff.column_drift(ra, rb, [c for c in ra[0] if c != "t"])
    m, c = max((np.max(r), c) for c, r in rel.items())
    print(f"case {case}: re-associated RK4 vs as written, {n} rows: max rel {m:9.2e} ({c})")
    for lo, hi in zip(edges[:-1], edges[1:]):
        w = (t >= lo) & (t < hi)
        if w.any():
            m, c = max((np.max(r[w]), c) for c, r in rel.items())
            print(f"  [{lo:5.3f}, {hi:5.3f}) {m:9.2e} ({c})")


if __name__ == "__main__":
    main(*sys.argv[1:])
