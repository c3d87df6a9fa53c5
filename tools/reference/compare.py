#!/usr/bin/env python3
"""Compare pmabc's timeseries.csv with the reference's CSV on the common columns and times.

Prints, per column, the max |Δ| and max |Δ| / max|value| and the time of the max, and the
max scaled difference in time windows (to see the round-off growth)."""
import sys
import numpy as np


def load(path):
    with open(path) as fh:
        head = fh.readline().strip().split(",")
    data = np.genfromtxt(path, delimiter=",", skip_header=1)
    return head, np.atleast_2d(data)


def main(rs_path, py_path, windows=None):
    hr, dr = load(rs_path)
    hp, dp = load(py_path)
    tr, tp = dr[:, 0], dp[:, 0]
    n = min(len(tr), len(tp))
    assert np.allclose(tr[:n], tp[:n], atol=1e-9), "time grids differ"
    cols = [c for c in hp if c in hr and c != "t"]
    worst = []
    print(f"{'column':18s} {'max|d|':>10s} {'max|v|':>10s} {'rel':>10s} {'t_at':>7s}")
    for c in cols:
        a = dr[:n, hr.index(c)]
        b = dp[:n, hp.index(c)]
        d = np.abs(a - b)
        scale = max(np.max(np.abs(a)), 1e-300)
        i = int(np.argmax(d))
        print(f"{c:18s} {d[i]:10.3e} {scale:10.3e} {d[i] / scale:10.3e} {tr[i]:7.3f}")
        worst.append((d / scale, c))
    groups = {
        "plant states": ["x", "vx", "y", "vy", "z", "vz", "phi", "dphi", "theta", "dtheta",
                         "psi", "dpsi"],
        "U, Omega_Phi": ["u1", "u2", "u3", "u4", "omega_phi"],
        "estimates": [c for c in cols if c.endswith("_hat")],
    }
    print("per group: max |d|, max |d|/max|v| (column-wise scale)")
    for g, members in groups.items():
        members = [c for c in members if c in cols]
        if not members:
            continue
        ab = max(np.max(np.abs(dr[:n, hr.index(c)] - dp[:n, hp.index(c)])) for c in members)
        rel = max((np.max(r), c) for r, c in worst if c in members)
        print(f"  {g:14s} abs {ab:9.2e}  rel {rel[0]:9.2e} ({rel[1]})")
    if windows:
        edges = [float(w) for w in windows.split(",")]
        print("max over columns of |d|/max|v| per window:")
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = (tr[:n] >= lo) & (tr[:n] < hi)
            v = max((np.max(r[m]), c) for r, c in worst)
            print(f"  [{lo:.3f}, {hi:.3f}) {v[0]:10.3e} ({v[1]})")


if __name__ == "__main__":
    main(*sys.argv[1:])
