#!/usr/bin/env python3
"""roundoff.py for the baseline cases of pmabc_ref_baselines.py: the case run as written and
with its RK4 sum re-associated (~1 ulp per step), max |Δ| / max|column| over the golden
columns on the 1 ms grid. That is the closed loop's own round-off amplification, the floor of
any point-by-point comparison. With --set FIELD=VALUE a gain of the law is changed in the
second run instead (a sensitivity experiment; no re-association then).

    tools/reference/.venv/bin/python tools/reference/roundoff_baselines.py CASE [--set k_x=16.016]
"""
import sys

import numpy as np

import pmabc_ref_baselines as B
import roundoff


def main(case, *args):
    a = B.make(case)
    a.sc.log_every = 10
    ra = a.run()
    b = B.make(case)
    b.sc.log_every = 10
    if args and args[0] == "--set":
        k, val = args[1].split("=")
        gains = b.pg if b.law == "pid" else b.sg
        setattr(gains, k, float(val))
        rb = b.run()
        what = f"{k} = {val}"
    else:
        rb = b.run(combine=roundoff.reassociated)
        what = "re-associated RK4"
    n = min(len(ra), len(rb))
    worst = []
    for c in B.GOLDEN_COLUMNS[1:]:
        va = np.array([r[c] for r in ra[:n]])
        vb = np.array([r[c] for r in rb[:n]])
        s = np.max(np.abs(va))
        # a column below 1e-15 is round-off only (ψ of se3_s6_start: 0 in exact arithmetic)
        worst.append((np.max(np.abs(va - vb)) / s if s > 1e-15 else 0.0, c, s))
    worst.sort(reverse=True)
    print(f"case {case}: {what} vs as written, {n} rows; worst columns (rel, scale):")
    for r, c, s in worst[:4]:
        print(f"  {c:10s} {r:9.2e}  (max|col| {s:9.2e})")


if __name__ == "__main__":
    main(*sys.argv[1:])
