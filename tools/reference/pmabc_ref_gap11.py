#!/usr/bin/env python3
"""Independent reference, golden11 pass: the last deterministic combinations no case had.

Written, like the other parts, ONLY from docs/scenarios.md, docs/errata.md and doc comments
(`//!`, `///` lines, never a code body): `[events] fire_hold` ("optional, ≥ 0: … hold its
parameter estimates from each shot's start until `fire_hold` after its pulse ends") and
`[[events.payload]]`; disturbance.rs (`PayloadSchedule`: m(t_k) at the left end of each step,
k_e = ⌈t_e/dt⌉; `HoldSchedule`: the windows `[t_r, t_r + T_r + hold]`, asked at the step
times; `Recoil::force`: the kick −s_r·J·p(t) [N]); closed_loop.rs (`m_p` and `hold`, both "set
by the runner at each step start"); control/mod.rs (`Probe::hold_adaptation`: the spec §6.6
freeze set, mass estimate included); pid.rs (module doc step 2: "∫e_v stops at ±L,
L = acc_xy_max/K_i,xy on x, y", i.e. one limit per axis); docs/scenarios.md "Actuators" and
"Wind and sensors". It imports pmabc_ref.py, pmabc_ref_env.py, pmabc_ref_baselines.py and
pmabc_ref_gap9.py, whose models are unchanged, and adds only cases, counters and two other
readings for the sensitivity experiments:

  1. shots that start on the step of a payload event (the hold and the new mass set at the
     same step start; the translational kick divided by the new total mass), and a
     `fire_hold` of 0: by the docs' sentence the hold then covers the pulse itself, every step
     whose start lies in [t_r, t_r + T_r] (neither empty nor one step);
  2. PID's y velocity integrator at its limit, x and y at their limits at once, and z at its
     limit while the vertical thrust saturates (the limits per axis, pid.rs step 2;
     READINGS_G11["xy_limit"] = "norm" limits the vector (∫e_v,x, ∫e_v,y) to the disc of
     radius L instead, for the sensitivity experiment);
  3. the baselines with `rotor_dynamics` and the thrust-priority allocation, with wind and
     rotor lag together, and with quadratic drag.

    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap11.py --case NAME \\
        --out F.csv [--golden] [--log-every N] [--count]
    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap11.py --drift CASE \\
        [READING=VALUE …]    # the case's own round-off drift, or another reading
"""

from __future__ import annotations

import collections
import math

import pmabc_ref as R
import pmabc_ref_baselines as B
import pmabc_ref_env as E
import pmabc_ref_gap9 as G
from pmabc_ref import NPLANT

# What each case exercises: held steps, held steps that start with a payload event, RK stages
# where an allocation changed U, stages where a velocity integrator was stopped at its limit
COUNT = collections.Counter()

# Readings for the sensitivity experiments (the docs' ones are the defaults):
# "hold0": how a fire_hold of 0 is read: "pulse" (the docs: [t_r, t_r + T_r]), "none" (no
#   hold at all), "one_step" (only the first step whose start is at or after t_r);
# "xy_limit": PID's horizontal velocity-integrator limits "per_axis" (pid.rs step 2) or "norm"
#   (the vector (∫e_v,x, ∫e_v,y) in the disc of radius L: the outward radial part of its rate
#   removed on or beyond the circle, the vector scaled back onto it after every step);
# "kick_mass": the mass the translational kick is divided by at a pick-up or drop step:
#   "current" (m_o + m_p(t_k) of the step, docs: "m the current total mass") or "previous"
#   (the mass before the event, a stale mass)
# "tp_rounding": the thrust-priority factors as computed ("as_written", pmabc_ref._lam_max) or
#   one ulp smaller ("ulp": λ·(1 − 2⁻⁵²) whenever λ < 1): how far an ulp in the allocation moves
#   a case whose rotors saturate (a drift estimate for the thrust-priority cases beside the
#   re-associated RK4 sum; with Ω_min = 0 an equivalent formula such as bound/d − b/d gives
#   the same bits, since the binding bound is then −b/d)
# "hold_start": a hold window's start "closed" (t_k ≥ t_r holds, the docs' [t_r, …]) or
#   "open" (t_k > t_r);
# "hold_mass": the mass estimate "held" with the rest of the spec §6.6 set (Probe docs) or
#   "free" (β̂_z2 adapting through the hold);
# "allocation", "actuator", "drag_kind", "wind": None (the case as defined) or another value
#   of the case's Env field (e.g. allocation=clamp, actuator=ideal, drag_kind=linear,
#   wind=False): how far the feature moves the case
READINGS_G11 = dict(hold0="pulse", xy_limit="per_axis", kick_mass="current",
                    tp_rounding="as_written", hold_start="closed", hold_mass="held",
                    allocation=None, actuator=None, drag_kind=None, wind=None)

_LAM_MAX = R._lam_max


def _lam_max(base, dirs, lo, hi):
    """pmabc_ref._lam_max, or its factor one ulp smaller (READINGS_G11["tp_rounding"])."""
    lam = _LAM_MAX(base, dirs, lo, hi)
    if READINGS_G11["tp_rounding"] == "ulp" and lam is not None and lam < 1.0:
        lam *= 1.0 - 2.0 ** -52
    return lam


R._lam_max = _lam_max  # pmabc_ref.thrust_priority looks it up at each call

_ALLOCATE = E.allocate


def _allocate(v, env, u1, u2, u3, u4):
    """pmabc_ref_env.allocate, counting the rotors that a thrust-priority factor puts on
    Ω_min = 0 only up to round-off (Ω² in (0, 1e-6] rad²/s²: their Ω = √(residue), up to
    ~1e-4 rad/s, the square root of a few ulps of Ω² ~ 1e7 rad²/s²)."""
    w, sat = _ALLOCATE(v, env, u1, u2, u3, u4)
    if sat:
        COUNT["allocated rotors with 0 < Ω² ≤ 1e-6 rad²/s² (√ of round-off)"] += sum(
            0.0 < x <= 1e-6 for x in w)
        COUNT["allocated rotors with Ω² = 0 exactly"] += sum(x == 0.0 for x in w)
    return w, sat


E.allocate = _allocate  # EnvClosedLoop.actuate looks it up at each call


class Gap11Shots(G.ShotsClosedLoop):
    """pmabc_ref_gap9's shots, with the counters and the fire_hold-0 readings."""

    def before_step(self, k, t, x, m_p):
        super().before_step(k, t, x, m_p)
        fh = self.sc.fire_hold
        if fh == 0.0 and READINGS_G11["hold0"] != "pulse":
            if READINGS_G11["hold0"] == "none":
                self.hold = False
            else:  # one step: the first step start at or after each t_r
                dt = self.sc.dt
                self.hold = any(sh.recoil_t0 <= t < sh.recoil_t0 + dt for sh in self.shots)
        if READINGS_G11["hold_start"] == "open" and self.hold:
            self.hold = any(sh.recoil_t0 < t <= sh.recoil_t0 + sh.recoil_width + fh
                            for sh in self.shots)
        self.m_prev = self.payload_at_step(k - 1) if k > 0 else m_p
        if self.hold and k < int(round(self.sc.duration / self.sc.dt)):
            COUNT["held steps"] += 1
            if any(ke == k for ke, _ in self.events):
                COUNT["held steps starting with a payload event"] += 1

    def adapt(self, law, xm, c, cdot, pd, m_p, saturated):
        if not (self.hold and READINGS_G11["hold_mass"] == "free"):
            return super().adapt(law, xm, c, cdot, pd, m_p, saturated)
        # the hold without the mass estimate: adapt unheld, then zero all but β̂_z2
        self.hold = False
        super().adapt(law, xm, c, cdot, pd, m_p, saturated)
        self.hold = True
        for i in range(R.BZ):
            cdot[i] = 0.0
        if self.ld is not None:
            cdot[self.ld:self.ld + 3] = [0.0, 0.0, 0.0]

    def plant_rhs(self, t, p, m_p, u, om):
        if READINGS_G11["kick_mass"] == "previous":
            # the plant with the new mass, the kick with the old one (the stale-mass reading)
            pd, d_phi, d_th = R.ClosedLoop.plant_rhs(self, t, p, m_p, u, om)
            for sh in self.shots:
                dp, dq = R.recoil(self.veh, sh, t)
                pd[7] -= dp
                pd[9] -= dq
                d_phi += dp
                d_th += dq
                if sh.recoil_translational:
                    kx, ky = R.recoil_kick(self.veh, sh, t, p[10], self.veh.m_o + self.m_prev)
                    pd[1] += kx
                    pd[3] += ky
            return pd, d_phi, d_th
        return super().plant_rhs(t, p, m_p, u, om)


class Gap11Baseline(B.BaselineClosedLoop):
    """pmabc_ref_baselines' closed loop with the counters and the norm reading of the
    horizontal velocity-integrator limit."""

    def actuate(self, cmd, om, c, cdot):
        res = super().actuate(cmd, om, c, cdot)
        if res[2]:
            COUNT[f"allocation ({self.env.allocation}) changed U (RK stages)"] += 1
        return res

    def vel_int_stop(self, c, cdot, axes):
        lims = self.vel_int_limits()
        before = [cdot[B.VEL_INT + i] for i in range(3)]
        if READINGS_G11["xy_limit"] == "norm" and B.READINGS["vel_int"] == "state" \
                and 0 in axes:
            # the disc: remove the outward radial part of the rate on or beyond the circle
            sx, sy = c[B.VEL_INT], c[B.VEL_INT + 1]
            rx, ry = cdot[B.VEL_INT], cdot[B.VEL_INT + 1]
            n2 = sx * sx + sy * sy
            if n2 >= lims[0] ** 2 and sx * rx + sy * ry > 0.0 and n2 > 0.0:
                f = (sx * rx + sy * ry) / n2
                cdot[B.VEL_INT] = rx - f * sx
                cdot[B.VEL_INT + 1] = ry - f * sy
                COUNT["(x, y) integrator stopped on its circle"] += 1
            super().vel_int_stop(c, cdot, [i for i in axes if i == 2])
        else:
            super().vel_int_stop(c, cdot, axes)
        # at the limit with the rate already 0 (the vertical clamping stopped it first)
        if 2 in axes and abs(c[B.VEL_INT + 2]) >= lims[2] and before[2] == 0.0:
            COUNT["integral e_v,z at its limit, already stopped by the thrust clamping"] += 1
        stopped = [i for i in axes if before[i] != 0.0 and cdot[B.VEL_INT + i] == 0.0]
        for i in stopped:
            COUNT[f"integral e_v,{'xyz'[i]} stopped at its limit (RK stages)"] += 1
        if 0 in stopped and 1 in stopped:
            COUNT["integral e_v,x and e_v,y stopped at the same stage"] += 1

    def after_step(self, x):
        if READINGS_G11["xy_limit"] == "norm" and self.law == "pid" \
                and B.READINGS["vel_int"] == "state":
            lim = self.vel_int_limits()[0]
            sx, sy = x[NPLANT + B.VEL_INT], x[NPLANT + B.VEL_INT + 1]
            n = math.hypot(sx, sy)
            if n > lim:
                x[NPLANT + B.VEL_INT] = sx * lim / n
                x[NPLANT + B.VEL_INT + 1] = sy * lim / n
        return super().after_step(x)


# ---------------------------------------------------------------------------------------------
# 1. Shots on a payload event's step; fire_hold = 0
# ---------------------------------------------------------------------------------------------

S1_1S = dict(R.SHORT, duration=1.0)
SHOT_CASES = {
    # the pick-up and a single-gun shot (azimuth 0.5 rad, translational kick) both at 0.2 s, a
    # grid time (step 2000: 2000·1e-4 == 0.2 in binary64, and k_e = 2000 by N12's tolerance),
    # so the hold, the new mass and the pulse all start at the start of step 2000; the kick
    # is divided by the new total mass m_o + 1 kg. fire_hold = 0.05002 s puts the window's end
    # 0.26002 s off the grid. The drop at 0.5 s
    "gap11_shot_pickup": (dict(S1_1S, fire_hold=0.05002), "corrected", [
        G.Shot(0.2, axes=("single_gun", 0.5), translational=True)]),
    # the drop and a full shot both at 0.50003 s (off the grid): the drop acts from step
    # k_e = ⌈5000.3⌉ = 5001 and the hold from the first step start ≥ 0.50003 s, step 5001, to
    # 0.56003 s; the pulse starts inside step 5000 (its stages at 0.50005 and 0.5001 s, mass
    # still 1 kg) and goes on with the mass dropped. The pick-up at 0.2 s
    "gap11_shot_drop": (dict(S1_1S, fire_hold=0.05, payload=[(0.2, 1.0), (0.50003, 0.0)]),
                        "corrected", [G.Shot(0.50003, translational=True)]),
    # fire_hold = 0: held over [t_r, t_r + T_r] = [0.40003, 0.41003] s, steps 4001 … 4100
    # (100 steps); payload at 0.2 / 0.5 s
    "gap11_fire_hold0": (dict(S1_1S, fire_hold=0.0), "corrected", [G.Shot(0.40003)]),
}

# ---------------------------------------------------------------------------------------------
# 2. PID's horizontal velocity integrators at their limits: y alone, x and y at once
# ---------------------------------------------------------------------------------------------

# gap10_pid_vel_int_lim_x mirrored onto +y: +4.5 N on y from 0.00003 s and another +4.5 N on
# [2.70003, 3.70007) s while the quintic (0,0,0) → (0,6,0) m on [2.5, 5.5] s accelerates
# towards +y; vel_i_xy = 4 1/s² (L = 1.25 m). The y channel goes through φ_sp = asin d₂
# (x through θ_sp = atan2(d₁, d₃)) and through the plant's ÿ sign
INJ_Y = [(0.00003, None, (0.0, 4.5, 0.0), (0.0, 0.0, 0.0)),
         (2.70003, 3.70007, (0.0, 4.5, 0.0), (0.0, 0.0, 0.0))]
QUINTIC_Y = dict(traj=E.Trajectory(E.Quintic3([0.0, 0.0, 0.0], [0.0, 6.0, 0.0], 2.5, 3.0)))
# both at once: the force (−4.5, +4.5) N from 0.00003 s and again on [2.70003, 3.70007) s, the
# quintic to (−6, 6, 0) m on [2.5, 5.5] s: each axis needs 6 m/s² of its integrator, which
# per axis may give 5 m/s² (x at −L, y at +L: the vector at √2·L, outside the disc a norm
# limit would allow)
INJ_XY = [(0.00003, None, (-4.5, 4.5, 0.0), (0.0, 0.0, 0.0)),
          (2.70003, 3.70007, (-4.5, 4.5, 0.0), (0.0, 0.0, 0.0))]
QUINTIC_XY = dict(traj=E.Trajectory(E.Quintic3([0.0, 0.0, 0.0], [-6.0, 6.0, 0.0], 2.5, 3.0)))
POS_5S = dict(duration=5.0, payload=[], log_every=50, recoil_severity=0.0)

# ---------------------------------------------------------------------------------------------
# 3. The baselines: rotor lag with thrust priority; wind with rotor lag; quadratic drag
# ---------------------------------------------------------------------------------------------

ROTOR_TP = dict(G.ROTOR, allocation="thrust_priority")
# s2_wind_quadratic's wind (mean, sine, one gust, quadratic drag C = (0.2, 0.3, 0.4), r_cp)
WIND_QUAD = dict(G.WIND, drag=(0.2, 0.3, 0.4), drag_kind="quadratic")

BASELINE_CASES = {
    "gap11_pid_vel_int_lim_y": (POS_5S, "pid", dict(QUINTIC_Y), None, dict(vel_i_xy=4.0),
                                dict(injections=INJ_Y)),
    "gap11_pid_vel_int_lim_xy": (POS_5S, "pid", dict(QUINTIC_XY), None, dict(vel_i_xy=4.0),
                                 dict(injections=INJ_XY)),
    "gap11_pid_rotor_thrust_priority": (B.S2_LIKE, "pid", dict(B.QUINTIC, **ROTOR_TP)),
    # SE(3) does not saturate the rotors on the quintic move: S1's attitude-only mode (0.6 s,
    # payload at 0.2 / 0.5 s) with the recoil at severity 0.3 instead (1 215 RK stages
    # allocated by thrust priority; 0.1: none, 0.5: 4 182 with |θ| up to 0.60 rad)
    "gap11_se3_rotor_thrust_priority": (dict(R.SHORT, recoil_severity=0.3), "se3",
                                        dict(ROTOR_TP)),
    "gap11_pid_wind_rotor": (B.S2_LIKE, "pid", dict(B.QUINTIC, **G.WIND, **G.ROTOR)),
    "gap11_se3_wind_rotor": (B.S2_LIKE, "se3", dict(B.QUINTIC, **G.WIND, **G.ROTOR)),
    "gap11_pid_quadratic_drag": (B.S2_LIKE, "pid", dict(B.QUINTIC, **WIND_QUAD)),
    "gap11_se3_quadratic_drag": (B.S2_LIKE, "se3", dict(B.QUINTIC, **WIND_QUAD)),
}

# the velocity limit together with the thrust saturation ("Not covered (after golden10)"):
# gap10_pid_vel_int_lim_z (−20 N on z on [0.10003, 3.00007) s: K_i,z∫e_v,z reaches g at 2.38 s)
# with another −25 N on [2.60003, 2.90007) s: F_z = m_o(g + a_z) then exceeds thrust_max while
# the integrator sits at g, so the vertical clamping (rate 0 while F_z saturates and e_v,z
# pushes further) and the stop at the limit act at the same stages. (−25 N throughout instead
# saturates the thrust only at 0.45–0.7 s, long before the limit; −15 N extra never saturates)
INJ_Z_THRUST = [(0.10003, 3.00007, (0.0, 0.0, -20.0), (0.0, 0.0, 0.0)),
                (2.60003, 2.90007, (0.0, 0.0, -25.0), (0.0, 0.0, 0.0))]
BASELINE_CASES["gap11_pid_vel_int_lim_z_thrust"] = (
    dict(R.SHORT, duration=4.0, recoil_severity=0.0, injections=INJ_Z_THRUST), "pid", {})

CASES = sorted(SHOT_CASES) + sorted(BASELINE_CASES)


def make(case):
    if case in SHOT_CASES:
        kw, pre, shots = SHOT_CASES[case]
        return Gap11Shots(R.Scenario(**kw), R.preset(pre), shots)
    kw, law, ekw, *rest = BASELINE_CASES[case]
    kw = dict(kw, **(rest[2] if len(rest) > 2 else {}))
    veh = R.Vehicle(**rest[0]) if rest and rest[0] else None
    ekw = dict(ekw)
    for k in ("allocation", "actuator", "drag_kind", "wind"):
        if READINGS_G11[k] is not None:
            ekw[k] = READINGS_G11[k]
    cl = Gap11Baseline(R.Scenario(**kw), E.Env(**ekw), law, veh)
    if len(rest) > 1 and rest[1]:
        for k, val in rest[1].items():
            setattr(cl.pg, k, val)
    return cl


# Gap11Shots is a pmabc_ref_gap9 ShotsClosedLoop: the same golden columns.
columns = G.columns


def about(c):
    return G.describe(c, SHOT_CASES, BASELINE_CASES, "pmabc_ref_gap11.py")


def set_readings(readings, tables=()):
    for kv in readings:
        k, val = kv.split("=", 1)
        table = next((t for t in tables if k in t),
                     READINGS_G11 if k in READINGS_G11 else B.READINGS)
        table[k] = {"True": True, "False": False}.get(val, val)


def drift(case, *readings, make_case=None, golden_columns=None, tables=()):
    """The case as written against its RK4 sum re-associated (its own round-off drift), or,
    with READING=VALUE arguments (READINGS_G11 or pmabc_ref_baselines.READINGS, or one of the
    extra dicts `tables`), against another reading; max |Δ|/max|column| over the golden
    columns on the 1 ms grid. `make_case` and `golden_columns` (default: this file's `make`
    and `columns`) let a later pass (pmabc_ref_gap12.py) measure its own cases."""
    import roundoff
    make_case = make_case or make
    golden_columns = golden_columns or columns
    saved, saved_b = dict(READINGS_G11), dict(B.READINGS)
    saved_t = [dict(t) for t in tables]
    a = make_case(case)
    a.sc.log_every = 10
    ra = a.run()
    set_readings(readings, tables)
    b = make_case(case)
    b.sc.log_every = 10
    rb = b.run() if readings else b.run(combine=roundoff.reassociated)
    READINGS_G11.update(saved)
    B.READINGS.update(saved_b)
    for t, s in zip(tables, saved_t):
        t.update(s)
    cols = [c for c in golden_columns(a)[1:] if c in rb[0]]  # e.g. no rotor columns under ideal
    m, c = roundoff.worst_drift(ra, rb, cols)
    what = ", ".join(readings) if readings else "re-associated RK4"
    print(f"case {case}: {what} vs as written: max rel {m:9.2e} ({c})")


def count(case):
    print(f"{case}: {dict(COUNT) or 'nothing counted'}; limits (pmabc_ref_baselines.ACTIVE): "
          f"{dict(B.ACTIVE) or 'none'}")


def pass_main(argv, doc, cases, make_case, golden_columns, about_case, count_case, tables=()):
    """A later pass's command line (pmabc_ref_gap12.py …): `--drift CASE [READING=VALUE …]`
    measures the pass's own cases with `drift` (its readings in `tables`), anything else is
    pmabc_ref.case_main's (--case, --golden, --out, …)."""
    import sys
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--drift"]:
        return drift(*args[1:], make_case=make_case, golden_columns=golden_columns,
                     tables=tables)
    R.case_main(argv, doc, cases, make_case, golden_columns, about_case, count=count_case)


def main(argv=None):
    import sys
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--drift"]:
        return drift(*args[1:])
    R.case_main(argv, __doc__, CASES, make, columns, about, count=count)


if __name__ == "__main__":
    main()
