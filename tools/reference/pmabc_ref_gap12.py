#!/usr/bin/env python3
"""Independent reference, golden12 pass: the last deterministic gaps golden11 left.

Written, like the other parts, ONLY from docs/scenarios.md ("Actuators": `efficiency`, the
thrust-priority `allocation`; `[vehicle]`: any `VehicleParams` field, `omega_min` among them;
`[[disturbances.recoil]]`: one table per shot; `[events] fire_hold`: "hold … from each shot's
start until `fire_hold` after its pulse ends"), docs/errata.md (N6, N13, N15) and doc comments
(`//!`, `///`, never a code body): actuator.rs (the efficiency fault "enters only the
plant-side forward mix"; `Allocation::ThrustPriority`: U₁ clamped into [4kΩ_min², 4kΩ_max²]
only if infeasible alone, then λ₄, then the common (U₂, U₃) factor; the saturation flag "the
command had to be modified to respect the speed limits"), disturbance.rs (`HoldSchedule`: the
windows `[t_r, t_r + T_r + hold]` of every shot, merged where they overlap). It imports
pmabc_ref.py, pmabc_ref_env.py, pmabc_ref_baselines.py, pmabc_ref_gap9.py and
pmabc_ref_gap11.py, whose models are unchanged, and adds only cases, counters and the
sensitivity readings:

  1. recoil shots whose pulses overlap: three shots overlapping pairwise (all three at once on
     a common interval) and a fourth nested inside two of them, one of them a single gun with
     its translational kick, with and without `fire_hold` (the plant sums every shot's torques
     and kicks, gap9's ShotsClosedLoop);
  2. `fire_hold = 0` with several shots: two close together (their pulse windows overlap and
     merge), one a few steps after the merged end (the steps between are not held), and an
     earlier single-gun shot;
  3. PID and SE(3) with per-rotor efficiencies ηᵢ (the allocation does not know them; the
     applied U is the forward mix of ηᵢΩᵢ², pmabc_ref_env.forward_mix), under `rotor_limited`
     (clamp) and under `rotor_dynamics`;
  4. the thrust-priority allocation with Ω_min > 0 (`[vehicle] omega_min`), where the lower
     rotor bound binds: PMABC `corrected` (S3-like, at the start and in the recoil) and PID
     (pid_steps' set-points, F_z at thrust_min), the latter also under rotor lag.

    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap12.py --case NAME \\
        --out F.csv [--golden] [--log-every N] [--count]
    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap12.py --drift CASE \\
        [READING=VALUE …]    # the case's own round-off drift, or another reading
"""

from __future__ import annotations

import collections

import pmabc_ref as R
import pmabc_ref_baselines as B
import pmabc_ref_env as E
import pmabc_ref_gap9 as G
import pmabc_ref_gap11 as G11

# What the cases exercise (besides pmabc_ref_gap11.COUNT's held steps and allocation stages):
# RK-stage evaluations where a shot's pulse is nonzero, by the number of pulses at once; where
# an allocated rotor sits on Ω_min² or Ω_max² (within 1e-9·Ω_max²), U₁ was clamped, λ₄ < 1 or
# the (U₂, U₃) factor acted
COUNT = collections.Counter()

# Readings for the sensitivity experiments (the case as defined is the default):
# "efficiency": "case" (the case's ηᵢ) or "nominal" (every ηᵢ = 1: how far the fault moves it);
# "omega_min": "case" or a number [rad/s] replacing the vehicle's Ω_min (e.g. omega_min=0);
# "shots": "all", or "first" (only the first shot of the case: how far the overlap moves it)
READINGS_G12 = dict(efficiency="case", omega_min="case", shots="all")

_ALLOCATE = E.allocate  # pmabc_ref_gap11's counting wrapper of pmabc_ref_env.allocate


def _allocate(v, env, u1, u2, u3, u4):
    """pmabc_ref_env.allocate, counting the stages where a rotor bound binds."""
    w, sat = _ALLOCATE(v, env, u1, u2, u3, u4)
    lo, hi = v.omega_min ** 2, v.omega_max ** 2
    tol = 1e-9 * hi
    on_lo = sum(abs(x - lo) <= tol for x in w)
    on_hi = sum(abs(x - hi) <= tol for x in w)
    if v.omega_min > 0.0 and on_lo:
        COUNT["allocations with a rotor on Ω_min² > 0"] += 1
        COUNT["rotors on Ω_min²"] += on_lo
    if on_hi:
        COUNT["allocations with a rotor on Ω_max²"] += 1
    if sat and env.allocation == "thrust_priority":
        a1, a2, a3, a4, _ = R.thrust_priority(v, u1, u2, u3, u4)
        if a1 != u1 and abs(a1 - u1) > 1e-12 * abs(u1):
            COUNT["thrust priority: U₁ clamped"] += 1
        if u4 != 0.0 and a4 != u4:
            COUNT["thrust priority: λ₄ < 1"] += 1
        if (a2, a3) != (u2, u3):
            lam = a2 / u2 if u2 != 0.0 else a3 / u3
            COUNT["thrust priority: (U₂, U₃) scaled, 0 < λ < 1" if lam > 0.0 else
                  "thrust priority: (U₂, U₃) scaled, λ = 0"] += 1
    return w, sat


E.allocate = _allocate  # EnvClosedLoop.actuate looks it up at each call


class Gap12Shots(G11.Gap11Shots):
    """pmabc_ref_gap11's shots (gap9's model with the held-step counter), counting the stage
    evaluations where two or more pulses act at once."""

    def plant_rhs(self, t, p, m_p, u, om):
        n = sum(1 for sh in self.shots
                if sh.recoil_t0 < t < sh.recoil_t0 + sh.recoil_width)
        if n:
            COUNT[f"evaluations with {n} pulse(s) at once"] += 1
        return super().plant_rhs(t, p, m_p, u, om)


# ---------------------------------------------------------------------------------------------
# 1. Overlapping pulses, with and without fire_hold; 2. fire_hold = 0 with several shots
# ---------------------------------------------------------------------------------------------

# S1 (`corrected`), 0.6 s, payload at 0.2 / 0.5 s (R.SHORT). All shot times off the step grid
# (≥ 2e-5 s from every step start and RK stage time).
# A [0.40003, 0.41503], B [0.40503, 0.41703], C [0.41003, 0.42003]: pairwise overlapping, all
# three on [0.41003, 0.41503]; D [0.40703, 0.40903] nested inside A ∩ B. B is a single gun
# (azimuth 0.5 rad) with its translational kick, so the shots differ in axes and kick too.
# Severities below 1 each, so that the summed pulses leave the loop in its comparable regime
# (its own re-associated RK4 drift 1.7e-12, with the hold 1.2e-11). In the order of their t0 (pmabc requires the shots sorted by time; the plant sums them in
# this order)
OVERLAP_SHOTS = [
    G.Shot(0.40003, width=0.015, severity=0.6),
    G.Shot(0.40503, width=0.012, severity=0.4, axes=("single_gun", 0.5), translational=True),
    G.Shot(0.40703, width=0.002, severity=0.1),
    G.Shot(0.41003, width=0.01, severity=0.4),
]
# fire_hold = 0: an early single gun at 0.25003 s (held [0.25003, 0.26003]: steps 2501 … 2600);
# two shots 8 ms apart whose windows [0.40003, 0.41003] and [0.40803, 0.41803] overlap (held
# steps 4001 … 4180, merged); one at 0.42503 s, 7 steps after the merged end (steps 4181 … 4250
# not held; held 4251 … 4350)
HOLD0_SHOTS = [
    G.Shot(0.25003, severity=0.3, axes=("single_gun", -0.4), translational=True),
    G.Shot(0.40003, severity=1.0),
    G.Shot(0.40803, severity=0.5),
    G.Shot(0.42503, severity=0.3),
]
SHOT_CASES = {
    "gap12_pulses_overlap": (dict(R.SHORT), "corrected", OVERLAP_SHOTS),
    "gap12_pulses_overlap_hold": (dict(R.SHORT, fire_hold=0.05), "corrected", OVERLAP_SHOTS),
    "gap12_fire_hold0_shots": (dict(R.SHORT, fire_hold=0.0), "corrected", HOLD0_SHOTS),
}

# ---------------------------------------------------------------------------------------------
# 3. The baselines with rotor efficiencies; 4. thrust priority with Ω_min > 0
# ---------------------------------------------------------------------------------------------

# S2-like in 0.6 s: S2's sinusoid (45), no recoil, the pickup at 0.3 s, and a quintic move
# (0,0,0) → (0.1, −0.08, 0.3) m on [0.05, 0.55] s, gentle enough that no rotor limit is
# reached (0 allocation stages, --count), so the efficiency is the only actuator effect
# (pid_quintic's move (0.2, −0.15, 0.6) m in 0.5 s saturates both laws at thousands of stages)
S2_06 = dict(duration=0.6, payload=[(0.3, 1.0)], log_every=50, recoil_severity=0.0)
QUINTIC_06 = dict(traj=E.Trajectory(E.Quintic3([0.0, 0.0, 0.0], [0.1, -0.08, 0.3], 0.05, 0.5)))
# every rotor a different loss (roll, pitch and yaw all see the fault)
EFF = dict(efficiency=(0.95, 1.0, 0.9, 0.8))
LIMITED_EFF = dict(actuator="rotor_limited", **EFF)
ROTOR_EFF = dict(G.ROTOR, **EFF)

# Ω_min = 2000 rad/s on Table 1 (hover Ω ≈ 4973 rad/s; Ω_min² = 4e6 against the hover
# Ω² ≈ 2.47e7 rad²/s²; 4kΩ_min² = 2.38 N). PMABC on S3: the lower bound binds at the start
# (U₂(0) = 3 N·m wants Ω₂² < 0) and in the recoil (320 allocations, --count). (Ω_min = 2500:
# 395, but the case's own round-off drift grows to 1.0e-10; 3000: the loop leaves the
# comparable regime, the re-associated run differs by 2.0.) PID: in S1's attitude-only mode it
# climbs with U₁ ≈ 29.5 N, so there the upper bound binds first; on pid_steps' set-points
# ((1, 0, −3) m at 0.1 s, (1, 0.5, 0) m at 0.5 s) F_z sits at thrust_min = 1.47 N, below
# 4kΩ_min², so U₁ is clamped up to 4kΩ_min² (every rotor then on Ω_min², λ = 0), and with F_z
# just above it the (U₂, U₃) factor is set by a rotor on Ω_min²
OMEGA_MIN = dict(omega_min=2000.0)
TP = dict(actuator="rotor_limited", allocation="thrust_priority")

BASELINE_CASES = {
    "gap12_pid_efficiency": (S2_06, "pid", dict(QUINTIC_06, **LIMITED_EFF)),
    "gap12_se3_efficiency": (S2_06, "se3", dict(QUINTIC_06, **LIMITED_EFF)),
    "gap12_pid_rotor_efficiency": (S2_06, "pid", dict(QUINTIC_06, **ROTOR_EFF)),
    "gap12_se3_rotor_efficiency": (S2_06, "se3", dict(QUINTIC_06, **ROTOR_EFF)),
    # PID on pid_steps' set-points (S2-like: S2's sinusoid, no recoil), 0.6 s, no payload
    "gap12_pid_tp_omega_min": (dict(S2_06, payload=[]), "pid", dict(B.STEPS, **TP),
                               OMEGA_MIN),
    # the same with rotor lag (gap9's τ_m = 20, 20, 30, 20 ms) allocated by thrust priority: a
    # rotor on its lower bound is commanded √(Ω_min² + a few ulps), smooth in the residue, where
    # with Ω_min = 0 it got the square root of the residue itself (golden11's D1; this case at
    # Ω_min = 0: 1 756 allocated rotors with 0 < Ω² ≤ 1e-6 rad²/s², own drift 6.6e-9)
    "gap12_pid_rotor_tp_omega_min": (dict(S2_06, payload=[]), "pid", dict(
        B.STEPS, **G.ROTOR, allocation="thrust_priority"), OMEGA_MIN),
}
# PMABC `corrected` on S3 (S1, recoil severity 0.1, 0.6 s, payload at 0.2 / 0.5 s)
ENV_CASES = {
    "gap12_tp_omega_min": (dict(R.SHORT, recoil_severity=0.1), "corrected", dict(TP), OMEGA_MIN),
}

CASES = sorted(SHOT_CASES) + sorted(BASELINE_CASES) + sorted(ENV_CASES)


def _env_and_vehicle(ekw, vkw):
    ekw = dict(ekw)
    if READINGS_G12["efficiency"] == "nominal":
        ekw.pop("efficiency", None)
    vkw = dict(vkw or {})
    if READINGS_G12["omega_min"] != "case":
        vkw["omega_min"] = float(READINGS_G12["omega_min"])
    return E.Env(**ekw), (R.Vehicle(**vkw) if vkw else None)


def make(case):
    if case in SHOT_CASES:
        kw, pre, shots = SHOT_CASES[case]
        if READINGS_G12["shots"] == "first":
            shots = shots[:1]
        return Gap12Shots(R.Scenario(**kw), R.preset(pre), shots)
    if case in ENV_CASES:
        kw, pre, ekw, vkw = ENV_CASES[case]
        env, veh = _env_and_vehicle(ekw, vkw)
        return E.EnvClosedLoop(R.Scenario(**kw), R.preset(pre), env, veh)
    kw, law, ekw, *rest = BASELINE_CASES[case]
    env, veh = _env_and_vehicle(ekw, rest[0] if rest else None)
    return G11.Gap11Baseline(R.Scenario(**kw), env, law, veh)


def columns(cl):
    if isinstance(cl, G.ShotsClosedLoop):
        return G.columns(cl)
    if isinstance(cl, B.BaselineClosedLoop):
        return B.golden_columns(cl)
    return E.golden_columns(cl)


def about(c):
    shots = SHOT_CASES | {k: (v[0], v[1], None) for k, v in ENV_CASES.items()}
    return G.describe(c, shots, BASELINE_CASES, "pmabc_ref_gap12.py")


def count(case):
    print(f"{case}: {dict(COUNT) or 'nothing counted'}; pmabc_ref_gap11.COUNT: "
          f"{dict(G11.COUNT) or 'nothing'}; limits (pmabc_ref_baselines.ACTIVE): "
          f"{dict(B.ACTIVE) or 'none'}")


def main(argv=None):
    return G11.pass_main(argv, __doc__, CASES, make, columns, about, count,
                         tables=(READINGS_G12,))


if __name__ == "__main__":
    main()
