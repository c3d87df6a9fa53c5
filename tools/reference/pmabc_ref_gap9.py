#!/usr/bin/env python3
"""Independent reference, golden9 pass: the gaps the golden6 pass left ("Not covered").

Written, like the other parts, ONLY from docs/scenarios.md, docs/errata.md and doc comments
(`//!`, `///` lines, never a code body) — here of crates/pmabc-sim/src/disturbance.rs
(`HoldSchedule`: "the fire-control hold windows `[t_r, t_r + T_r + hold]` of every shot,
merged where they overlap", asked at increasing step times) and
crates/pmabc-core/src/control/pid.rs (the `rate_int_lim` doc) — and PX4's RateControl for the
one reading the pid.rs doc left open. It imports pmabc_ref.py, pmabc_ref_env.py and
pmabc_ref_baselines.py and adds:

  1. several recoil shots per scenario (docs/scenarios.md `[[disturbances.recoil]]`: "one table
     per shot", each with its own t0, width, severity, axes, translational): the plant takes
     the sum of every shot's torques (and kicks), each shot the one-shot formulas of
     pmabc_ref.recoil / recoil_kick; and the fire-control hold over every step whose start
     t_k lies in a window [t_r, t_r + T_r + fire_hold] of ANY shot, a severity-0 shot included
     (docs/scenarios.md `[events] fire_hold`: "from each shot's start until fire_hold after its
     pulse ends"; HoldSchedule: "every shot"). The merge of overlapping windows changes
     nothing in the union of closed intervals that decides a step, so the reference tests
     membership in any window, which is what a correct merge must reproduce;
  2. PID with a small `rate_int_lim` driven into it by torque injections (the limit's reading
     is READINGS["rate_int"] in pmabc_ref_baselines.py);
  3. the baselines with `rotor_dynamics` (rotor slots after the law's own, pmabc_ref_baselines)
     and with the deterministic wind of pmabc_ref_env.py.

    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap9.py --case NAME \\
        --out F.csv [--golden] [--log-every N] [--count]
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import pmabc_ref as R
import pmabc_ref_baselines as B
import pmabc_ref_env as E


@dataclass
class Shot:
    """One `[[disturbances.recoil]]` table (spec §4.3)."""

    t0: float  # [s]
    width: float = 0.01  # [s]
    severity: float = 1.0
    axes: object = "both"
    translational: bool = False


class ShotsClosedLoop(R.ClosedLoop):
    """pmabc_ref.ClosedLoop with a list of shots in place of its one recoil."""

    def __init__(self, sc: R.Scenario, sw: R.Switches, shots):
        sc.recoil_severity = 0.0  # the scenario's own single recoil off; the shots below
        super().__init__(sc, sw)
        # each shot as a one-recoil scenario, for pmabc_ref.recoil / recoil_kick
        self.shots = [dataclasses.replace(sc, recoil_t0=s.t0, recoil_width=s.width,
                                          recoil_severity=s.severity, recoil_axes=s.axes,
                                          recoil_translational=s.translational)
                      for s in shots]

    def plant_rhs(self, t, p, m_p, u, om):
        """The plant with every shot's torques d_φ, d_θ subtracted (and kicks added)."""
        pd, d_phi, d_th = super().plant_rhs(t, p, m_p, u, om)
        for sh in self.shots:
            dp, dq = R.recoil(self.veh, sh, t)
            pd[7] -= dp
            pd[9] -= dq
            d_phi += dp
            d_th += dq
            if sh.recoil_translational:
                kx, ky = R.recoil_kick(self.veh, sh, t, p[10], self.veh.m_o + m_p)
                pd[1] += kx
                pd[3] += ky
        return pd, d_phi, d_th

    def before_step(self, k, t, x, m_p):
        """The hold of the step: t_k in the window of any shot, whatever its severity."""
        super().before_step(k, t, x, m_p)
        fh = self.sc.fire_hold
        self.hold = fh is not None and any(
            sh.recoil_t0 <= t <= sh.recoil_t0 + sh.recoil_width + fh for sh in self.shots)


# ---------------------------------------------------------------------------------------------
# Cases
# ---------------------------------------------------------------------------------------------

# S1 (`corrected`), 1 s, payload at 0.2 / 0.5 s, fire_hold = 0.05 s: the golden6 case
# s1_fire_hold with more shots. Off-grid shot times (≥ 3e-5 s from every step time k·dt), so no
# window edge is within round-off of a step start.
S1_1S = dict(R.SHORT, duration=1.0, fire_hold=0.05)

SHOT_CASES = {
    # two shots whose windows overlap: [0.4, 0.46] and [0.43005, 0.49005] → [0.4, 0.49005]
    "gap9_hold_overlap": (S1_1S, "corrected", [Shot(0.4), Shot(0.43005, severity=0.5)]),
    # a window inside another ([0.40503, 0.45703] ⊂ [0.4, 0.46]) and a third after a gap
    # ([0.47003, 0.53003]): held [0.4, 0.46] ∪ [0.47003, 0.53003]; a merge that kept the later
    # window's end would release at 0.45703. The third shot is a single gun at azimuth 0.5 rad
    # with the translational kick (spec §4.3, N13), so the shots differ in their axes too
    "gap9_hold_nested": (S1_1S, "corrected", [
        Shot(0.4), Shot(0.40503, width=0.002, severity=0.3),
        Shot(0.47003, severity=0.5, axes=("single_gun", 0.5), translational=True)]),
    # a severity-0 shot (no pulse) at 0.25005 s still holds [0.25005, 0.31005]; a real shot at
    # 0.6 s holds [0.6, 0.66]
    "gap9_hold_severity0": (S1_1S, "corrected", [Shot(0.25005, severity=0.0), Shot(0.6)]),
}

# PID's rate-integrator limit: S1's attitude-only mode (pid_s1_recoil without the recoil),
# 1 s, rate_int_lim = 1 rad/s² (the default is 97.1), and body torques that need more: 9.4,
# −7.0, 3.5 rad/s² on [0.10003, 0.45007) s, then −4.7, 5.9, −2.3 rad/s² from 0.60002 s
INJ_RATE = [(0.10003, 0.45007, (0.0, 0.0, 0.0), (0.08, -0.06, 0.03)),
            (0.60002, None, (0.0, 0.0, 0.0), (-0.04, 0.05, -0.02))]
PID_RATE = dict(R.SHORT, duration=1.0, recoil_severity=0.0, injections=INJ_RATE)

# the baselines with first-order rotor lag: the quintic move of pid_quintic / se3_quintic
# (S2-like: S2's sinusoid, no recoil, pickup at 0.7 s), τ_m = 20 ms (rotor 3: 30 ms)
ROTOR = dict(actuator="rotor_dynamics", tau_m=(0.02, 0.02, 0.03, 0.02))
# the deterministic wind of s2_wind (mean, sine, one gust, linear drag, r_cp) on the quintic move
WIND = dict(wind=True, mean=(1.0, -0.5, 0.0), sine=((0.5, 0.3, 0.2), 5.0, 0.3),
            gusts=[(0.3, 0.4, (1.5, 0.0, -0.5))], drag=(0.3, 0.3, 0.5),
            r_cp=(0.01, -0.02, 0.05))

BASELINE_CASES = {
    "gap9_pid_rate_int_lim": (PID_RATE, "pid", {}, None, dict(rate_int_lim=1.0)),
    "gap9_pid_rotor_dynamics": (B.S2_LIKE, "pid", dict(B.QUINTIC, **ROTOR)),
    "gap9_se3_rotor_dynamics": (B.S2_LIKE, "se3", dict(B.QUINTIC, **ROTOR)),
    "gap9_se3_wind": (B.S2_LIKE, "se3", dict(B.QUINTIC, **WIND)),
}

# Not golden (experiments)
EXTRA = {
    "gap9_pid_wind": (B.S2_LIKE, "pid", dict(B.QUINTIC, **WIND)),
}

ALL = sorted(SHOT_CASES) + sorted(BASELINE_CASES) + sorted(EXTRA)


def make(case):
    if case in SHOT_CASES:
        kw, pre, shots = SHOT_CASES[case]
        return ShotsClosedLoop(R.Scenario(**kw), R.preset(pre), shots)
    return B.make(case, BASELINE_CASES | EXTRA)


def columns(cl):
    if isinstance(cl, ShotsClosedLoop):
        return R.golden_columns(cl.sc, cl.sw)
    return B.golden_columns(cl)


def describe(c, shot_cases, baseline_cases, script):
    """The golden file's comment lines for case `c` of a shots-and-baselines pass (this one's
    and pmabc_ref_gap11's): its preset or controller, and the script that wrote it."""
    what = (f"preset {shot_cases[c][1]}" if c in shot_cases
            else f"controller {baseline_cases[c][1]}")
    return [f"golden data of case {c} ({what}), written by tools/reference/{script}",
            "(an independent implementation written from the docs; regenerate with "
            "tools/reference/make_golden.sh)"]


def about(c):
    return describe(c, SHOT_CASES, BASELINE_CASES | EXTRA, "pmabc_ref_gap9.py")


def main(argv=None):
    R.case_main(argv, __doc__, ALL, make, columns, about,
                count=lambda c: print(f"{c}: RK stages where a limit acted: "
                                      f"{dict(B.ACTIVE) or 'none'}"))


if __name__ == "__main__":
    main()
