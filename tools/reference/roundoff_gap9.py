#!/usr/bin/env python3
"""roundoff.py for the golden9 cases of pmabc_ref_gap9.py: the case run as written and with
its RK4 sum re-associated (~1 ulp per step), max |Δ| / max|column| over the case's golden
columns on the 1 ms grid. That is the closed loop's own round-off amplification, the floor of
any point-by-point comparison. With READING=VALUE arguments (pmabc_ref_baselines.READINGS,
e.g. rate_int=contribution) the second run takes that reading instead and is not
re-associated: how far the other reading moves the case (a sensitivity experiment).

    tools/reference/.venv/bin/python tools/reference/roundoff_gap9.py CASE [READING=VALUE …]
"""
import sys

import pmabc_ref_baselines as B
import pmabc_ref_gap9 as G
import roundoff


def main(case, *readings):
    a = G.make(case)
    a.sc.log_every = 10
    ra = a.run()
    cols = G.columns(a)[1:]
    saved = dict(B.READINGS)
    for kv in readings:
        k, val = kv.split("=", 1)
        B.READINGS[k] = {"True": True, "False": False}.get(val, val)
    b = G.make(case)
    b.sc.log_every = 10
    rb = b.run() if readings else b.run(combine=roundoff.reassociated)
    B.READINGS.update(saved)
    m, c = roundoff.worst_drift(ra, rb, cols)
    what = ", ".join(readings) if readings else "re-associated RK4"
    print(f"case {case}: {what} vs as written: max rel {m:9.2e} ({c})")


if __name__ == "__main__":
    main(*sys.argv[1:])
