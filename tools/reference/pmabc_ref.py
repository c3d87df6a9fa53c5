#!/usr/bin/env python3
"""Independent reference implementation of the pmabc closed loop.

Written ONLY from the implementation spec (/work/shared/spec/pmabc-spec.md, "spec §n"), the
paper (equation numbers "(n)") and the project's recorded resolutions docs/errata.md (N-entries),
without reading the Rust sources. Its purpose is golden data: the Rust simulator and this file
integrate the same ODE with the same fixed-step RK4, so they must agree to round-off growth.

Covered:
  * plant, spec §1.2 (paper (1), (3) with erratum E1: ÿ uses −S_φC_ψ), Table 1 (spec §1.4);
  * mixer (2) with E2, Ω_Φ = Ω₁ − Ω₂ + Ω₃ − Ω₄ evaluated from (U₁, U₄) (spec §1.5 gap 4);
  * PMABC attitude channels (13)-(34) in the spec §2.2 template, roll §2.5, pitch §2.6, yaw §2.7;
    DI term (29) (spec §2.3: Lyapunov-consistent or as printed), projection (32) (spec §2.4:
    standard, or as printed, N1), discrete re-projection, disturbance estimators (26) [C];
  * altitude (35)-(43) in the paper's split U₁ = U_o + U_p (spec §2.8);
  * position loop (44) with the command filter (spec §2.9), for S2;
  * the ABC baseline (spec §3);
  * disturbances (45) (spec §4.2), recoil (spec §4.3), payload (spec §4.4, event at step
    ceil(t/dt), N12), references (spec §4.6);
  * fixed-step RK4 at dt on the joint plant + controller state, the controller evaluated at
    every stage (spec §4.7), evaluation order spec §2.10.

numpy is used only for the state arrays; the right-hand side is scalar Python (faster for a
30-dimensional state than array operations).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

# ---------------------------------------------------------------------------------------------
# Table 1 (spec §1.4) and the gaps of spec §1.5
# ---------------------------------------------------------------------------------------------


@dataclass
class Vehicle:
    ix: float = 0.0085136  # [kg m²]
    iy: float = 0.0085136
    iz: float = 0.0085136
    m_o: float = 1.5  # [kg]
    k: float = 1.4865e-7  # [N s²]
    b: float = 1.27513e-7  # [N m s²]
    i_m: float = 8.5e-4  # [kg m²]
    l: float = 0.225  # [m] gap 1 [A]
    omega_min: float = 0.0  # [rad/s] gap 2 [A]
    omega_max: float = 9077.0  # [rad/s] gap 2 [A]
    g: float = 9.8  # [m/s²]
    h_g: float = 0.12192  # [m]
    m_b: float = 0.00635029  # [kg]
    m_g: float = 0.907185  # [kg]
    v_g: float = 1.88976  # [m/s]

    # spec §1.2 coefficients
    @property
    def a1(self):
        return (self.iy - self.iz) / self.ix

    @property
    def a2(self):
        return self.i_m / self.ix

    @property
    def a3(self):
        return (self.iz - self.ix) / self.iy

    @property
    def a4(self):
        return self.i_m / self.iy

    @property
    def a5(self):
        return (self.ix - self.iy) / self.iz

    q_def: str = "eq3"  # "eq3" | "text_with_ix" (spec §1.5 gap 5, E5)
    omega_phi_def: str = "net_spin_plus_z"  # | "bouabdallah" (spec §1.5 gap 3, E4)

    @property
    def q(self):
        # spec §1.5 gap 5, QDef::Eq3: Q = h_g m_b / m_g; TextWithIx: Q = h_g m_b/(I_g m_g)
        # with I_g := I_x (0.10024)
        if self.q_def == "text_with_ix":
            return self.h_g * self.m_b / (self.ix * self.m_g)
        return self.h_g * self.m_b / self.m_g


def plausible_k() -> "Vehicle":
    """spec §1.6 ParamSet::PlausibleK (S4): k = 1.4865e-5, Ω_max = 908 rad/s."""
    return Vehicle(k=1.4865e-5, omega_max=908.0)


def sgn(v: float) -> float:
    """spec §2.3 implementation notes: sgn(0) = 0."""
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


def omega_phi_from_u1u4(veh: Vehicle, u1: float, u4: float) -> float:
    """spec §1.5 gap 4, OmegaPhiEval::FromU1U4 with OmegaPhiDef::NetSpinPlusZ (E4).

    Inverse mixer (2) at U₂ = U₃ = 0: Ω₁² = Ω₃² = U₁/(4k) − U₄/(4b) (rotors about +z_b),
    Ω₂² = Ω₄² = U₁/(4k) + U₄/(4b); each speed saturated to [Ω_min, Ω_max].
    """

    def sat(w):
        return min(max(w, veh.omega_min), veh.omega_max)

    oa = sat(math.sqrt(max(0.0, u1 / (4.0 * veh.k) - u4 / (4.0 * veh.b))))
    ob = sat(math.sqrt(max(0.0, u1 / (4.0 * veh.k) + u4 / (4.0 * veh.b))))
    if veh.omega_phi_def == "bouabdallah":
        # spec §1.5 gap 3 [O]: Ω_r = Ω₂ + Ω₄ − Ω₁ − Ω₃, the opposite sign
        return 2.0 * (ob - oa)
    return 2.0 * (oa - ob)


def omega_phi_from_all(veh: Vehicle, u1: float, u2: float, u3: float, u4: float) -> float:
    """spec §1.5 gap 4 [O] FixedPoint: Ω_Φ from all four U through the inverse mixer (spec
    §1.3), each speed sat(√max(0, Ωᵢ²)) to [Ω_min, Ω_max]."""

    def sat(w):
        return min(max(w, veh.omega_min), veh.omega_max)

    a, b2, b3, c = u1 / (4.0 * veh.k), u2 / (2.0 * veh.l * veh.k), u3 / (2.0 * veh.l * veh.k), \
        u4 / (4.0 * veh.b)
    w = [sat(math.sqrt(max(0.0, x))) for x in (a + b3 - c, a - b2 + c, a - b3 - c, a + b2 + c)]
    net = w[0] - w[1] + w[2] - w[3]
    return -net if veh.omega_phi_def == "bouabdallah" else net


def _lam_max(base, dirs, lo, hi):
    """Largest λ ∈ [0, 1] with lo ≤ baseᵢ + λ·dirᵢ ≤ hi for every i, or None if no λ in
    [0, 1] is feasible (each constraint is linear in λ, so the feasible λ form an interval)."""
    lam_lo, lam_hi = 0.0, 1.0
    for b, d in zip(base, dirs):
        if d > 0.0:
            lam_hi = min(lam_hi, (hi - b) / d)
            lam_lo = max(lam_lo, (lo - b) / d)
        elif d < 0.0:
            lam_hi = min(lam_hi, (lo - b) / d)
            lam_lo = max(lam_lo, (hi - b) / d)
        elif b < lo or b > hi:
            return None
    if lam_lo > lam_hi:
        return None
    return lam_hi


def thrust_priority(veh: Vehicle, u1: float, u2: float, u3: float, u4: float):
    """spec §6.6 thrust-priority allocation with N15: keep U₁ (clamped to [4kΩ_min², 4kΩ_max²]
    only if infeasible alone), scale U₄ by the largest feasible λ₄ ∈ [0, 1]; if U₄ = 0 is still
    infeasible, λ₄ = 0 and (U₂, U₃) are scaled by the largest feasible common λ ∈ [0, 1].
    Returns the applied (U₁, …, U₄) and whether anything was changed."""
    lo, hi = veh.omega_min ** 2, veh.omega_max ** 2
    a0 = u1 / (4.0 * veh.k)
    a = min(max(a0, lo), hi)
    u1a = 4.0 * veh.k * a
    p2, p3, c = u2 / (2.0 * veh.l * veh.k), u3 / (2.0 * veh.l * veh.k), u4 / (4.0 * veh.b)
    base = [a + p3, a - p2, a - p3, a + p2]  # Ω₁² … Ω₄² without U₄
    dirs4 = [-c, c, -c, c]
    lam4 = _lam_max(base, dirs4, lo, hi)
    lam = 1.0
    if lam4 is None:
        lam4 = 0.0
        lam = _lam_max([a] * 4, [p3, -p2, -p3, p2], lo, hi)
        lam = 0.0 if lam is None else lam
    # "changed": U₁ clamped, or a factor below 1. Not `u1a != u1`: 4k·(U₁/(4k)) is U₁ only up
    # to an ulp, which flagged unsaturated stages as saturated (README golden6 pass, G1)
    changed = a != a0 or lam4 != 1.0 or lam != 1.0
    return u1a, lam * u2, lam * u3, lam4 * u4, changed


def rotor_limited(veh: Vehicle, u1: float, u2: float, u3: float, u4: float):
    """spec §1.7 RotorLimited: inverse mixer (spec §1.3), Ωᵢ² clamped, forward mixer (2)."""
    a, b2, b3, c = u1 / (4.0 * veh.k), u2 / (2.0 * veh.l * veh.k), u3 / (2.0 * veh.l * veh.k), \
        u4 / (4.0 * veh.b)
    lo, hi = veh.omega_min ** 2, veh.omega_max ** 2
    w = [a + b3 - c, a - b2 + c, a - b3 - c, a + b2 + c]  # Ω₁² … Ω₄²
    sat = any(x < lo or x > hi for x in w)
    w = [min(max(x, lo), hi) for x in w]
    return (veh.k * (w[0] + w[1] + w[2] + w[3]),
            veh.l * veh.k * (w[3] - w[1]),
            veh.l * veh.k * (w[0] - w[2]),
            veh.b * (-w[0] + w[1] - w[2] + w[3]), sat)


# ---------------------------------------------------------------------------------------------
# References (spec §4.6) and disturbances (spec §4.2, §4.3)
# ---------------------------------------------------------------------------------------------


def quintic(t: float, frm: float, to: float, t0: float, dur: float):
    """from + (to − from)·s((t − t0)/dur), s(τ) = 10τ³ − 15τ⁴ + 6τ⁵; value, rate, acceleration."""
    if t <= t0:
        return frm, 0.0, 0.0
    if t >= t0 + dur:
        return to, 0.0, 0.0
    tau = (t - t0) / dur
    h = to - frm
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    sd = 30.0 * tau * tau * (1.0 - 2.0 * tau + tau * tau)
    sdd = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau * tau)
    return frm + h * s, h * sd / dur, h * sdd / (dur * dur)


def sine(t: float, amp: float, om: float):
    return amp * math.sin(om * t), amp * om * math.cos(om * t), -amp * om * om * math.sin(om * t)


@dataclass
class Scenario:
    duration: float = 0.6
    dt: float = 1e-4
    log_every: int = 10
    # eq. (45): ϱ = A·sin(ω t) on all three axes
    dist_amp: float = 1.0
    dist_omega: float = 8.0 * math.pi / 25.0
    # recoil, spec §4.3
    recoil_t0: float = 0.4
    recoil_width: float = 0.01
    recoil_severity: float = 1.0
    # spec §4.3 [O]: axes "both" (w_φ = w_θ = 1) or ("single_gun", az): w_φ = sin az,
    # w_θ = cos az; translational: −(J/m)·pulse on ẍ, ÿ along the barrel (N13)
    recoil_axes: object = "both"
    recoil_translational: bool = False
    # spec §1.2 E1: "standard" (−S_φC_ψ) | "paper" (+S_φC_ψ; the `literal` preset)
    y_accel: str = "standard"
    vehicle: str = "table1"  # "table1" | "plausible_k" (S4)
    att_ref_scale: float = 1.0  # the S1 attitude sines' amplitudes scaled by this factor
    omega_phi_def: str = "net_spin_plus_z"  # | "bouabdallah" (plant and controller, E4)
    # payload events, spec §4.4: list of (t, mass)
    payload: list = field(default_factory=lambda: [(2.0, 1.0), (5.0, 0.0)])
    payload_initial: float = 0.0
    # golden6 pass (docs/scenarios.md "[[disturbances.injection]]"): constant force [N,
    # inertial] and torque [N·m, body] windows (t_start, t_end or None, force[3], torque[3]),
    # acting at the RK stage times t with t_start ≤ t < t_end (t_end None: until the end)
    injections: list = field(default_factory=list)
    # docs/scenarios.md `[events] fire_hold` [s] (docs/errata.md N6): the estimates held from
    # the shot's start t_r until fire_hold after its pulse ends, i.e. over every step whose
    # start t_k lies in [t_r, t_r + T_r + fire_hold] (disturbance.rs doc: the windows
    # `[t_r, t_r + T_r + hold]`, asked at the step times); None: no hold (the paper)
    fire_hold: float | None = None
    # S2: position references on (spec §4.6 S2), psi_d = 0
    position: bool = False
    # spec §1.7 actuator: "ideal" | "rotor_limited" (each Ωᵢ² clamped to [Ω_min², Ω_max²])
    actuator: str = "ideal"
    allocation: str = "clamp"  # "clamp" | "thrust_priority" (spec §6.6, N15)


def refs_s1(t: float):
    """spec §4.6: z_d quintic 0 → 2 m on [0, 1.5] s; φ_d, θ_d, ψ_d sines."""
    z = quintic(t, 0.0, 2.0, 0.0, 1.5)
    phi = sine(t, 0.2, math.pi)
    theta = sine(t, 0.2, 0.8 * math.pi)
    psi = sine(t, 0.3, 2.0 * math.pi / 3.0)
    return z, phi, theta, psi


def refs_s2(t: float):
    """spec §4.6 S2: z_d as S1, ψ_d = 0, x_d: 0 → 1 m on [0.5, 3.5], y_d: 0 → −1 m on [1, 4]."""
    z = quintic(t, 0.0, 2.0, 0.0, 1.5)
    x = quintic(t, 0.0, 1.0, 0.5, 3.0)
    y = quintic(t, 0.0, -1.0, 1.0, 3.0)
    return z, (0.0, 0.0, 0.0), x, y


def recoil(veh: Vehicle, sc: Scenario, t: float):
    """spec §4.3: d_axis(t) = s_r·w·(πΔω/(2T_r))·sin(π(t − t_r)/T_r) on [t_r, t_r + T_r].

    Δω = h_g m_g v_g / I_axis, w_φ = w_θ = 1 ("both"). Returns (d_φ, d_θ).
    """
    tr, T = sc.recoil_t0, sc.recoil_width
    if sc.recoil_severity == 0.0 or t < tr or t > tr + T:
        return 0.0, 0.0
    sh = math.sin(math.pi * (t - tr) / T)
    j = veh.h_g * veh.m_g * veh.v_g
    w_phi, w_th = 1.0, 1.0
    if sc.recoil_axes != "both":
        az = sc.recoil_axes[1]  # ("single_gun", azimuth)
        w_phi, w_th = math.sin(az), math.cos(az)
    dphi = sc.recoil_severity * w_phi * (math.pi * (j / veh.ix) / (2.0 * T)) * sh
    dth = sc.recoil_severity * w_th * (math.pi * (j / veh.iy) / (2.0 * T)) * sh
    return dphi, dth


def recoil_kick(veh: Vehicle, sc: Scenario, t: float, psi: float, m: float):
    """spec §4.3 recoil_translational: −(J/m)·pulse along the barrel, J = m_g v_g, the pulse
    s_r·(π/(2T_r))·sin(π(t − t_r)/T_r) (its integral s_r), direction N13:
    −(cos(ψ − az), sin(ψ − az), 0) (az = 0 for "both"). Returns (ẍ, ÿ) contributions."""
    tr, T = sc.recoil_t0, sc.recoil_width
    if not sc.recoil_translational or sc.recoil_severity == 0.0 or t < tr or t > tr + T:
        return 0.0, 0.0
    az = 0.0 if sc.recoil_axes == "both" else sc.recoil_axes[1]
    a = sc.recoil_severity * (math.pi / (2.0 * T)) * math.sin(math.pi * (t - tr) / T) \
        * veh.m_g * veh.v_g / m
    return -a * math.cos(psi - az), -a * math.sin(psi - az)


def event_step(t_e: float, dt: float) -> int:
    """N12: an event at t_e acts from step k_e = ceil(t_e/dt), with relative tolerance 1e-12 so
    that a grid time written in decimal is its grid point."""
    q = t_e / dt
    r = round(q)
    if abs(q - r) <= 1e-12 * max(1.0, abs(q)):
        return int(r)
    return int(math.ceil(q))


# ---------------------------------------------------------------------------------------------
# Controller settings: Table 2 (spec §4.5) and the preset switches (spec §8)
# ---------------------------------------------------------------------------------------------


@dataclass
class Gains:
    # roll, pitch: gammas for β̂₁..β̂₃; yaw: β̂₁, β̂₂ (spec §4.5)
    roll: dict = field(default_factory=lambda: dict(
        c1=20.0, c2=4.776, gamma=[0.28, 4.98, 1.03], g_rho=10.0, g_chi=1.32,
        kd=[0.045, 0.45, 0.35], ki=[0.1, 0.01, 0.01]))
    pitch: dict = field(default_factory=lambda: dict(
        c1=20.0, c2=5.98, gamma=[1.98, 4.82, 1.03], g_rho=1.2, g_chi=1.32,
        kd=[0.21, 0.41, 0.35], ki=[1e-5, 0.001, 0.01]))
    yaw: dict = field(default_factory=lambda: dict(
        c1=20.0, c2=2.8, gamma=[12.98, 0.28], g_rho=10.0, g_chi=0.0,
        kd=[0.2, 0.99], ki=[0.1, 0.5]))
    # altitude (Z5/E29: kd_z1, ki_z1)
    c_z1: float = 4.9
    c_z2: float = 2.0
    gamma_z1: float = 1.1
    kd_z1: float = 4.8
    ki_z1: float = 1.1
    # position (S2 only, spec §2.9, T6/T7)
    c_x1: float = 0.48
    c_x2: float = 5.0
    c_y1: float = 0.48
    c_y2: float = 5.0
    tilt_max: float = 0.5
    filter_wn: float = 50.0
    filter_zeta: float = 1.0
    rho_m: float = 1.5  # β_M = 1.5‖β‖ (spec §2.4 [A])
    m_p_max: float = 2.0


@dataclass
class Switches:
    di: str = "lyapunov"  # "off" | "lyapunov" | "paper"          (spec §2.3 DiForm)
    mass_di: str = "lyapunov"  # same, for β̂_z2
    mass_sign: str = "oracle"  # "oracle" | "estimate"         (SignSource for mass)
    dist: str = "corrected"  # "corrected" | "paper_pitch_yaw"  (DistEstLaw, oracle sign)
    projection: str = "standard"  # "off" | "standard" | "paper_literal" (ProjectionMode)
    reproject: bool = True
    mass_bounds: tuple | None = (0.0, 2.0)
    pitch_gyro: str = "corrected"  # "corrected" | "paper" (E23)
    # spec §6 practical variants (preset `practical`, spec §8):
    sign: str = "oracle"  # "oracle" | "nominal"  (attitude SignSource, spec §2.3, §6.1)
    prior_scale: float = 0.95  # β_nom = prior_scale·β_true (spec §7 column "prior 0.95", N5)
    accel: str = "oracle"  # "oracle" | "dirty"  (AccelSource, spec §2.3, §6.3)
    tau_f: float = 0.005  # [s] dirty-derivative time constant (spec §6.3)
    eps: float = 0.1  # smooth-projection layer ε (spec §6.4)
    mass_law: str = "gradient"  # "gradient" | "composite" (spec §6.2, MassLaw)
    kappa: float = 1.0  # composite weight κ (spec §6.2)
    tau_m: float = 0.05  # [s] composite-law filter time constant τ_m (spec §6.2)
    # the mass interval [0, m_p,max] under the smooth projection: the component-wise box
    # version of spec §6.4 (True; N16: the mass interval follows the projection mode, also
    # when `smooth` is set on another preset), or the hard interval rule (False)
    mass_smooth: bool = True
    freeze_on_saturation: bool = False  # spec §6.6 anti-windup (off in every preset)
    q_def: str = "eq3"  # "eq3" | "text_with_ix" (spec §1.5 gap 5; a controller setting)
    # third pass (spec §8 switches on S1; README "third pass"):
    alpha_dot: str = "corrected"  # | "paper_plus" | "paper_minus" | "paper_mixed" (§2.1, E9)
    sigma: float = 10.0  # e-modification σ (di = "emod", spec §2.3, §6.1)
    gamma_d: float = 50.0  # lumped-disturbance rate γ_d (dist = "lumped", spec §6.5)
    weighted: bool = False  # Standard{weighted}: Γ-weighted projection (spec §2.4, E21)
    # convex set of the attitude estimates: "ball" | ("box", b1, b2, b3), each (lo, hi) in
    # multiples of the channel's inertia (β₁, β₂) and of I_m (β₃) (spec §2.4 ProjectionSet)
    set: object = "ball"
    alt_structure: str = "paper_split"  # | "split_outside" | "unified" (spec §2.8 Z3, E27)
    alt_update_sign: str = "corrected"  # | "paper_literal" (spec §2.8 Z1, E25)
    omega_phi_eval: object = "from_u1u4"  # | ("fixed_point", iters) (spec §1.5 gap 4)
    # a box that does not contain the initial estimate 0: "clamp" it into the box at t = 0, or
    # "none" (start at 0; the first re-projection clamps it after step 1)
    box_initial: str = "clamp"
    # paper_mixed in the altitude (39)/(42) and position (44) control laws: "plus" (the form
    # (37)–(42) and (44) print, spec §2.1 "printed forms"; pmabc's reading) or "minus" (the
    # table's "PaperMinus in control laws" read as every control law; README disagreement 9)
    mixed_altitude: str = "plus"
    # Lumped: keep the χ̂ estimator (True, the spec's text read literally) or not (False:
    # DistEstLaw replaces both estimators, pmabc's reading; README disagreement 7)
    lumped_chi: bool = False
    # AltUpdateSign::PaperLiteral with the Lyapunov-consistent mass DI: flip the whole rate
    # ("all") or (42)'s printed gradient term only ("printed", pmabc's reading)
    alt_paper_flip: str = "printed"
    # the discrete clamp of the mass interval after each step: with the re-projection only
    # ("with_reproject", pmabc's reading, README disagreement 11) or "always"
    mass_clamp: str = "with_reproject"
    # (44) inversion, spec §2.9 X4: "corrected" | "paper" (printed, ψ ignored) |
    # "paper_mirrored" (the corrected inversion with u_y's sign mirrored)
    pos_to_angle: str = "corrected"
    dist_oracle: bool = True  # PaperPitchYaw / Paper26 `oracle_sign` (False: S = +1)


def preset(name) -> Switches:
    """spec §8 switch table (only the switches that differ between these presets).

    `name` may be (preset, {field: value}): that preset with some switches overridden, as a
    scenario's `[controller.switches]` does."""
    if isinstance(name, tuple):
        sw = preset(name[0])
        for k, val in name[1].items():
            getattr(sw, k)  # an unknown field is an error
            setattr(sw, k, val)
        return sw
    if name == "corrected":
        return Switches()
    if name == "abc":
        # spec §3: the corrected controller with DI off, projection off, no re-projection,
        # no mass bounds; disturbance estimators kept with the same law.
        return Switches(di="off", mass_di="off", projection="off", reproject=False,
                        mass_bounds=None)
    if name == "faithful":
        return Switches(di="paper", mass_di="paper", mass_sign="estimate",
                        dist="paper_pitch_yaw", projection="standard", reproject=True,
                        mass_bounds=(0.0, 2.0), pitch_gyro="paper")
    if name == "practical":
        # spec §8 column `Practical` with N5: nominal-prior attitude DI sign (0.95), dirty
        # derivative 5 ms, composite mass law (κ = 1, no mass DI), smooth projection ε = 0.1,
        # re-projection, mass bounds [0, 2]; α̇, estimators, gyro sign as `corrected`.
        return Switches(sign="nominal", accel="dirty", projection="smooth", mass_law="composite",
                        mass_di="off", mass_smooth=True)
    if name == "corrected_freeze":
        # `corrected` with freeze_on_saturation (spec §6.6), for the rotor-limited case
        return Switches(freeze_on_saturation=True)
    if name == "literal":
        # spec §8 column Literal: paper α̇ (mixed), printed DI (29)/(42) with the oracle sign
        # (mass: sgn(β̂_z2)), PaperPitchYaw estimators (oracle), printed projection rule, no
        # re-projection, mass bounds [−2, 2], the printed mass update sign, printed pitch gyro
        # sign (truth −I_m); the paper's ÿ is a plant switch (Scenario.y_accel = "paper")
        return Switches(alpha_dot="paper_mixed", di="paper", mass_di="paper",
                        mass_sign="estimate", dist="paper_pitch_yaw", projection="paper_literal",
                        reproject=False, mass_bounds=(-2.0, 2.0), alt_update_sign="paper_literal",
                        pitch_gyro="paper")
    if name == "corrected_paper_projection":
        # `Corrected` with the projection rule as printed (N1)
        return Switches(projection="paper_literal")
    raise ValueError(name)


# controller-state layout (spec §4.7): 14 adaptive states (+4 command-filter states for S2)
BR = slice(0, 3)  # β̂_φ1..3
BP = slice(3, 6)  # β̂_θ1..3
BY = slice(6, 8)  # β̂_ψ1..2
RHO = 8  # ϱ̂_φ, ϱ̂_θ, ϱ̂_ψ at 8, 9, 10
CHI = 11  # χ̂_φ, χ̂_θ at 11, 12
BZ = 13  # β̂_z2
FLT = 14  # command filters: φ_r, φ̇_r, θ_r, θ̇_r at 14..17
NPLANT = 12


# ---------------------------------------------------------------------------------------------
# The spec §2.2 generic attitude channel
# ---------------------------------------------------------------------------------------------


def alpha_dots(form, c1, xr, rd, rdd):
    """α̇ of spec §2.1 (E9) for the control law and for the update laws.

    corrected: −c₁(ẋ − ṙ) + r̈; paper_plus: (−c₁ + r̈)(ẋ − ṙ); paper_minus: (−c₁ − r̈)(ẋ − ṙ);
    paper_mixed: paper_plus in the update laws, paper_minus in the control laws."""
    e = xr - rd
    if form == "corrected":
        a = -c1 * e + rdd
        return a, a
    plus, minus = (-c1 + rdd) * e, (-c1 - rdd) * e
    if form == "paper_plus":
        return plus, plus
    if form == "paper_minus":
        return minus, minus
    if form == "paper_mixed":
        return minus, plus
    raise ValueError(form)


def channel_law(xa, xr, r, rd, rdd, c1, c2, bh, Y, rho_h, chi_h, q, form="corrected",
                dhat=None):
    """(14), (28) with α̇ [C]: returns U, z_r, rate error, Y′ (regressors of the τ functions).

    z_a = x_a − r, α = −c₁z_a + ṙ, z_r = x_r − α, α̇ = −c₁(x_r − ṙ) + r̈ (E9)
    U = −s₁z_a − c₂z_r − Σ_{j≥2} β̂ⱼYⱼ − β̂₁(ϱ̂ − Qχ̂ − α̇)   (s₁ = +1)
    Lumped (spec §6.5, dhat given): −d̂ replaces −β̂₁ϱ̂ and τ₁ has no ϱ̂:
    U = −z_a − c₂z_r − Σ β̂ⱼYⱼ − d̂ − β̂₁(−Qχ̂ − α̇), τ₁ = z_r(−Qχ̂ − α̇).
    """
    za = xa - r
    alpha = -c1 * za + rd
    zr = xr - alpha
    ad_u, ad_tau = alpha_dots(form, c1, xr, rd, rdd)
    if dhat is None:
        y1_u = rho_h - q * chi_h - ad_u
        y1 = rho_h - q * chi_h - ad_tau
        u = -za - c2 * zr - bh[0] * y1_u
    else:
        y1_u = -q * chi_h - ad_u
        y1 = -q * chi_h - ad_tau
        u = -za - c2 * zr - dhat - bh[0] * y1_u
    for j in range(1, len(bh)):
        u -= bh[j] * Y[j - 1]
    return u, zr, [y1] + list(Y)


BOUNDARY_TOL = 1e-12


def project_box(bh, rate, lo, hi, mode):
    """spec §2.4 ProjectionSet::Box under Standard (weighted or not: Γ is diagonal, so the
    two coincide on a box): a component's rate is removed when that component is on or
    beyond a bound and its rate points outwards; Off: unchanged."""
    if mode == "off":
        return rate
    out = []
    if mode != "standard" and mode[0] == "smooth":
        # spec §6.4 "a box version applies component-wise": s = (β̂ − c)/w per component,
        # f_ε = ((1+ε)s² − 1)/ε ≤ 1 (N2), the outward rate scaled by 1 − f_ε when f_ε > 0
        eps = mode[1]
        for b, r, l_, h_ in zip(bh, rate, lo, hi):
            cc, ww = 0.5 * (l_ + h_), 0.5 * (h_ - l_)
            ss = (b - cc) / ww
            fe = min(((1.0 + eps) * ss * ss - 1.0) / eps, 1.0)
            if fe > 0.0 and ss * r > 0.0:
                r = r - fe * r
            out.append(r)
        return out
    if mode != "standard":
        raise ValueError(mode)
    for b, r, l_, h_ in zip(bh, rate, lo, hi):
        if (b >= h_ and r > 0.0) or (b <= l_ and r < 0.0):
            r = 0.0
        out.append(r)
    return out


def project_ball(bh, rate, beta_m, mode, gammas=None):
    """(32), spec §2.4: f = ‖β̂‖² − β_M², ∇f = 2β̂.

    standard (E20): remove the ∇f component of β̂̇ if f ≥ 0 and ∇fᵀβ̂̇ > 0 (unweighted).
    paper_literal (N1): remove it whenever β̂ᵀ∇f > 0, i.e. for every β̂ ≠ 0.
    """
    if mode == "off":
        return rate
    n2 = sum(b * b for b in bh)
    if n2 <= 0.0:
        return rate
    dot = sum(b * r for b, r in zip(bh, rate))
    if mode == "standard":
        # "On the boundary": after the discrete re-projection β̂ lies on the sphere exactly in
        # real arithmetic (f = 0, so the rule must act), but in floating point f is ±1 ulp of
        # β_M² (±3e-20): a bare f ≥ 0 test would flip a coin at every step that starts on the
        # sphere. The relative tolerance 1e-12 is far above that rounding (2e-16) and far below
        # any physical distance from the sphere.
        active = (n2 - beta_m * beta_m) >= -BOUNDARY_TOL * beta_m * beta_m and dot > 0.0
    elif mode == "paper_literal":
        active = True  # β̂ᵀ∇f = 2‖β̂‖² > 0
    elif mode[0] == "smooth":
        # spec §6.4 (Lavretsky & Gibson 2011): f_ε = ((1+ε)‖θ‖² − θ_max²)/(ε θ_max²), the
        # radial component scaled by f_ε on the layer θ_max/√(1+ε) ≤ ‖θ‖ ≤ θ_max; N2: f_ε
        # clamped to ≤ 1 (beyond the outer sphere the standard rule).
        eps = mode[1]
        fe = ((1.0 + eps) * n2 - beta_m * beta_m) / (eps * beta_m * beta_m)
        fe = min(fe, 1.0)
        if fe > 0.0 and dot > 0.0:
            return [r - dot / n2 * fe * b for b, r in zip(bh, rate)]
        return rate
    else:
        raise ValueError(mode)
    if not active:
        return rate
    if gammas is not None and mode == "standard":
        # Γ-weighted (KKK Lemma E.1, spec §2.4): y − Γ∇f∇fᵀy/(∇fᵀΓ∇f), ∇f = 2β̂
        wn = sum(g * b * b for g, b in zip(gammas, bh))
        return [r - g * b * dot / wn for g, b, r in zip(gammas, bh, rate)]
    return [r - dot / n2 * b for b, r in zip(bh, rate)]


def adapt_channel(sw, gains, bh, truth, zr, yp, third_gyro, acc_err, rate_err, beta_m,
                  nominal=None, box=None):
    """β̂̇ = Proj(Γ(τ + DI)), spec §2.2-§2.4.

    τⱼ = z_r Y′ⱼ (23); D = kd|ẋ_r − r̈| + ki|x_r − ṙ| (spec §2.3, E15); Sⱼ = sgn(βⱼ − β̂ⱼ) (oracle).
    lyapunov [C] (E16): γⱼ(τⱼ + SⱼDⱼ); paper (29): γⱼz_r[Y′ⱼ − SⱼDⱼ], with the 3rd law of roll and
    pitch printed as −γ₃z_r[Ω_Φx − S₃D₃] = γ₃z_r[Y₃ + S₃D₃] (Y₃ = −Ω_Φx).
    """
    rates = []
    for j in range(len(bh)):
        g = gains["gamma"][j]
        tau = zr * yp[j]
        if sw.di == "off":
            rates.append(g * tau)
            continue
        d = gains["kd"][j] * abs(acc_err) + gains["ki"][j] * abs(rate_err)
        # SignSource: Oracle / Nominal sgn(β − β̂) (truth = the true or the nominal β), or
        # Estimate sgn(β̂) (spec §2.3)
        s = sgn(bh[j]) if sw.sign == "estimate" else sgn(truth[j] - bh[j])
        if sw.di == "lyapunov":
            rates.append(g * (tau + s * d))
        elif sw.di == "emod":
            # spec §2.3 EModification: γⱼ(τⱼ − σDⱼ(β̂ⱼ − β_nom,ⱼ)), β_nom = prior·β (§6.1)
            rates.append(g * (tau - sw.sigma * d * (bh[j] - nominal[j])))
        elif sw.di == "paper":
            if j == 2 and third_gyro:
                rates.append(g * zr * (yp[j] + s * d))
            else:
                rates.append(g * zr * (yp[j] - s * d))
        else:
            raise ValueError(sw.di)
    mode = ("smooth", sw.eps) if sw.projection == "smooth" else sw.projection
    if box is not None:
        return project_box(bh, rates, box[0], box[1], mode)
    gammas = gains["gamma"][:len(bh)] if sw.weighted else None
    return project_ball(bh, rates, beta_m, mode, gammas)


def dist_rates(sw, g_rho, g_chi, zr, q, truth1, bh1):
    """Disturbance estimators, spec §2.2 [C] (E13): ϱ̂̇ = (γ_ϱ/2)z_r, χ̂̇ = −(γ_χ/2)Qz_r.
    paper_pitch_yaw: ϱ̂̇ = (γ_ϱ/2)Sz_r, χ̂̇ = +(γ_χ/2)SQz_r, S = sgn(β̃₁) (oracle)."""
    if sw.dist == "corrected":
        return 0.5 * g_rho * zr, -0.5 * g_chi * q * zr
    if sw.dist == "lumped":
        # spec §6.5: ϱ̂ is not estimated (d̂ replaces β̂₁ϱ̂); χ̂ keeps the [C] law unless
        # lumped_chi = False (d̂ then lumps the recoil too; README disagreement 7)
        return 0.0, (-0.5 * g_chi * q * zr if sw.lumped_chi else 0.0)
    # S = sgn(β̃₁) with oracle_sign, else +1 (spec §2.2 DistEstLaw table)
    s = sgn(truth1 - bh1) if sw.dist_oracle else 1.0
    if sw.dist == "paper_pitch_yaw":
        return 0.5 * g_rho * s * zr, 0.5 * g_chi * s * q * zr
    if sw.dist == "paper26":
        # ϱ̂̇ = −(γ_ϱ/2)Sz_r, χ̂̇ = −(γ_χ/2)SQz_r
        return -0.5 * g_rho * s * zr, -0.5 * g_chi * s * q * zr
    if sw.dist == "off":
        return 0.0, 0.0
    raise ValueError(sw.dist)


# ---------------------------------------------------------------------------------------------
# Closed loop
# ---------------------------------------------------------------------------------------------


def project_mass(sw, bz, rz):
    """β̂̇_z2 kept in the mass interval `sw.mass_bounds` (none: unchanged). Under the smooth
    projection spec §6.4's "a box version applies component-wise": f_ε of the normalised
    coordinate s = (β̂ − c)/w (c the centre, w the half-width, θ_max = 1), the outward rate
    scaled by 1 − f_ε; f_ε ≤ 1 (N2; README, disagreement 4). Otherwise the boundary rule."""
    if sw.mass_bounds is None:
        return rz
    lo, hi = sw.mass_bounds
    if sw.projection == "smooth" and sw.mass_smooth:
        cc, ww = 0.5 * (lo + hi), 0.5 * (hi - lo)
        ss = (bz - cc) / ww
        fe = min(((1.0 + sw.eps) * ss * ss - 1.0) / sw.eps, 1.0)
        if fe > 0.0 and ss * rz > 0.0:
            rz = rz - fe * rz
    elif (bz >= hi and rz > 0.0) or (bz <= lo and rz < 0.0):
        rz = 0.0
    return rz


class ClosedLoop:
    def __init__(self, sc: Scenario, sw: Switches, veh: Vehicle | None = None,
                 gains: Gains | None = None):
        self.sc, self.sw = sc, sw
        self.veh = veh or (plausible_k() if sc.vehicle == "plausible_k" else Vehicle())
        self.veh.q_def = sw.q_def
        self.veh.omega_phi_def = sc.omega_phi_def
        self.gn = gains or Gains()
        v = self.veh
        self.q = v.q
        gyro_sign = -1.0 if sw.pitch_gyro == "paper" else 1.0
        # true parameter vectors (spec §2.5-§2.7); E23 Paper: pitch truth −I_m
        self.beta_phi = [v.ix, v.iy - v.iz, v.i_m]
        self.beta_theta = [v.iy, v.iz - v.ix, gyro_sign * v.i_m]
        self.beta_psi = [v.iz, v.ix - v.iy]
        self.gyro_sign = gyro_sign
        rm = self.gn.rho_m
        self.bm_phi = rm * math.sqrt(sum(b * b for b in self.beta_phi))
        self.bm_theta = rm * math.sqrt(sum(b * b for b in self.beta_theta))
        self.bm_psi = rm * math.sqrt(sum(b * b for b in self.beta_psi))
        self.nc = 18 if sc.position else 14
        # spec §6.1: the DI sign reads a nominal prior instead of the truth
        ps = sw.prior_scale
        if sw.sign == "nominal":
            self.sign_phi = [ps * b for b in self.beta_phi]
            self.sign_theta = [ps * b for b in self.beta_theta]
            self.sign_psi = [ps * b for b in self.beta_psi]
        else:
            self.sign_phi, self.sign_theta, self.sign_psi = (self.beta_phi, self.beta_theta,
                                                             self.beta_psi)
        # e-modification's β_nom = prior_scale·β (spec §2.3, §6.1)
        self.nom_phi = [ps * b for b in self.beta_phi]
        self.nom_theta = [ps * b for b in self.beta_theta]
        self.nom_psi = [ps * b for b in self.beta_psi]
        # ProjectionSet::Box: (lo, hi) per component, multiples of the channel's inertia for
        # β₁, β₂ and of I_m for β₃ (the scenario's `set = { kind = "box", … }`)
        self.box_phi = self.box_theta = self.box_psi = None
        if sw.set != "ball":
            _, b1, b2, b3 = sw.set

            def mk(inertia, n):
                sc_ = [inertia, inertia, v.i_m][:n]
                bb = [b1, b2, b3][:n]
                return [x[0] * f for x, f in zip(bb, sc_)], [x[1] * f for x, f in zip(bb, sc_)]
            self.box_phi, self.box_theta, self.box_psi = mk(v.ix, 3), mk(v.iy, 3), mk(v.iz, 2)
        # extra filter states, appended after the adaptive (and command-filter) states
        self.dd = None
        if sw.accel == "dirty":
            self.dd = self.nc  # w_φ, w_θ, w_ψ of the dirty derivatives (spec §2.3, §6.3)
            self.nc += 3
        self.mf = None
        if sw.mass_law == "composite" or sw.mass_sign == "prediction_error":
            self.mf = self.nc  # y_f = F[U₁Δ_z], w = F[ż] (spec §6.2)
            self.nc += 2
        self.ld = None
        if sw.dist == "lumped":
            self.ld = self.nc  # d̂_φ, d̂_θ, d̂_ψ (spec §6.5)
            self.nc += 3
        self.events = sorted((event_step(t, sc.dt), m) for t, m in sc.payload)
        self.hold = False  # the fire-control hold over the current step (before_step)

    def payload_at_step(self, k: int) -> float:
        m = self.sc.payload_initial
        for ke, mass in self.events:
            if ke <= k:
                m = mass
        return m

    # -- the joint right-hand side ------------------------------------------------------------
    # One right-hand side for every closed loop of the reference, in the spec §2.10 order:
    # measurement → control law (steps 1–6) → actuator (step 7) → plant (step 8) → adaptation
    # (steps 9–10). pmabc_ref_env.py (sensors, actuators, wind, trajectories) and
    # pmabc_ref_baselines.py (PID, SE(3)) override the hooks below, never `rhs` itself:
    # `measurement`, `law_references`, `law_omega_phi`, `actuate`, `external_wrench`, `report`
    # (the environment) and `control`, `adapt` (the baselines' laws).
    def rhs(self, t: float, x, m_p: float, out: dict | None = None):
        """One evaluation of the joint plant + controller ODE (spec §2.10 order)."""
        p = x[:NPLANT]
        c = x[NPLANT:]
        cdot = [0.0] * self.nc
        xm = self.measurement(p)
        law = self.control(t, xm, c, cdot, out)
        applied, om_plant, saturated = self.actuate(law.cmd, law.om, c, cdot)
        pd, d_phi, d_th = self.plant_rhs(t, p, m_p, applied, om_plant)
        self.adapt(law, xm, c, cdot, pd, m_p, saturated)
        if out is not None:
            self.report(out, law, applied, d_phi, d_th, c)
        return pd + cdot

    def measurement(self, p):
        """The plant state the law reads: here the stage's true state (no sensors)."""
        return p

    def law_references(self, t):
        """(z, φ, θ, ψ, x, y) references, each (value, rate, acceleration), or None where the
        scenario has none: S1's attitude sines (spec §4.6), or S2's position moves (the
        attitude references then come from the position loop (44))."""
        if self.sc.position:
            zr_, psi_r, xr_, yr_ = refs_s2(t)
            return zr_, None, None, psi_r, xr_, yr_
        zr_, phi_r, th_r, psi_r = refs_s1(t)
        if self.sc.att_ref_scale != 1.0:
            k_ = self.sc.att_ref_scale
            phi_r, th_r, psi_r = (tuple(k_ * v_ for v_ in r_) for r_ in (phi_r, th_r, psi_r))
        return zr_, phi_r, th_r, psi_r, None, None

    def law_omega_phi(self, u1, u4, c):
        """The controller's Ω_Φ: from (U₁, U₄), spec §1.5 gap 4."""
        return omega_phi_from_u1u4(self.veh, u1, u4)

    def control(self, t, xm, c, cdot, out=None):
        """spec §2.10 steps 1–6, PMABC on the measured state `xm`: the command U₁ … U₄, the
        controller's Ω_Φ, the command filters' derivatives (into `cdot`), and what the update
        laws (`adapt`) and the log need."""
        v, gn, sw, sc = self.veh, self.gn, self.sw, self.sc
        x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, x12 = xm
        q = self.q

        # 1. references
        zr_, phi_r, th_r, psi_r, xr_, yr_ = self.law_references(t)

        # 2. altitude (35)-(42), spec §2.8: split U₁ = U_o + U_p, sign(β_z) = +1 (E26)
        cphi, sphi = math.cos(x7), math.sin(x7)
        cth, sth = math.cos(x9), math.sin(x9)
        cpsi, spsi = math.cos(x11), math.sin(x11)
        dz = cth * cphi  # Δ_z (Remark 2)
        zd, zdd, zddd = zr_
        z7 = x5 - zd
        a4 = -gn.c_z1 * z7 + zdd
        z8 = x6 - a4
        # α̇₄ for the control law and for the update law (they differ only under paper_mixed)
        a4dot_u, a4dot = alpha_dots(sw.alpha_dot, gn.c_z1, x6, zdd, zddd)
        if sw.alpha_dot == "paper_mixed" and sw.mixed_altitude == "plus":
            a4dot_u = a4dot  # (39)/(42) print the PaperPlus form in the altitude control law
        bz = c[BZ]
        if sw.alt_structure == "unified":
            # spec §2.8 Z3 [O] Unified: U₁ = [−z₇ − c_z2z₈ + (m_o + m̂_p)(g + α̇₄)]/Δ_z, the
            # state is m̂_p itself (truth m_p)
            u1 = (-z7 - gn.c_z2 * z8 + (v.m_o + bz) * (v.g + a4dot_u)) / dz
        else:
            u_o = -z7 + (v.m_o / dz) * (v.g + a4dot_u) - gn.c_z2 * z8  # (39)
            if sw.alt_structure == "split_outside":
                u_p = -z7 + bz * (v.g + a4dot_u) - gn.c_z2 * z8  # c_z2 outside in both parts
            else:
                u_p = -z7 + bz * (v.g + a4dot_u - gn.c_z2 * z8)  # (42), c_z2 inside (E27)
            u1 = u_o + u_p

        # 3. position loop (44), spec §2.9 (S2 and the trajectories only)
        if sc.position:
            # under paper_mixed, (44) as printed (PaperPlus) unless mixed_altitude = "minus"
            pos_form = 1 if sw.alpha_dot == "paper_mixed" and sw.mixed_altitude == "plus" else 0
            xd, xdd, xddd = xr_
            yd, ydd, yddd = yr_
            z9 = x1 - xd
            a5 = -gn.c_x1 * z9 + xdd
            z10 = x2 - a5
            a5dot = alpha_dots(sw.alpha_dot, gn.c_x1, x2, xdd, xddd)[pos_form]
            z11 = x3 - yd
            a6 = -gn.c_y1 * z11 + ydd
            z12 = x4 - a6
            a6dot = alpha_dots(sw.alpha_dot, gn.c_y1, x4, ydd, yddd)[pos_form]
            m_hat = v.m_o + (bz if sw.alt_structure == "unified" else bz * dz)  # X3: β̂ = m̂/U₁
            beta_hat = m_hat / u1 if u1 != 0.0 else 0.0
            smax = math.sin(gn.tilt_max)
            ux = min(max(-z9 + beta_hat * a5dot - gn.c_x2 * z10, -smax), smax)
            uy = min(max(-z11 + beta_hat * a6dot - gn.c_y2 * z12, -smax), smax)
            if sw.pos_to_angle == "corrected":
                s_phi = ux * spsi - uy * cpsi  # X1/X4: the y channel drives roll
                phi_c = math.asin(min(max(s_phi, -1.0), 1.0))
                cpc = math.cos(phi_c)
                s_th = (ux * cpsi + uy * spsi) / cpc
            elif sw.pos_to_angle == "paper":
                # X4 [O] as printed (ψ ignored, E31): θ_d = asin(u_x), φ_d = asin(+u_y)
                phi_c = math.asin(min(max(uy, -1.0), 1.0))
                s_th = ux
            else:  # "paper_mirrored": the [C] inversion with the sign of u_y mirrored
                phi_c = math.asin(min(max(ux * spsi + uy * cpsi, -1.0), 1.0))
                s_th = (ux * cpsi - uy * spsi) / math.cos(phi_c)
            th_c = math.asin(min(max(s_th, -1.0), 1.0))
            wn, ze = gn.filter_wn, gn.filter_zeta
            fr, frd, ftr, ftrd = c[FLT], c[FLT + 1], c[FLT + 2], c[FLT + 3]
            frdd = wn * wn * (phi_c - fr) - 2.0 * ze * wn * frd
            ftrdd = wn * wn * (th_c - ftr) - 2.0 * ze * wn * ftrd
            cdot[FLT], cdot[FLT + 1], cdot[FLT + 2], cdot[FLT + 3] = frd, frdd, ftrd, ftrdd
            phi_r = (fr, frd, frdd)
            th_r = (ftr, ftrd, ftrdd)

        # 4. yaw, spec §2.7: Y₂ = x₈x₁₀
        bpsi = c[BY]
        lump = self.ld is not None
        u4, zr_psi, yp_psi = channel_law(x11, x12, *psi_r, gn.yaw["c1"], gn.yaw["c2"], bpsi,
                                         [x8 * x10], c[RHO + 2], 0.0, q, sw.alpha_dot,
                                         c[self.ld + 2] if lump else None)

        # 5. Ω_Φ (spec §1.5 gap 4)
        om = self.law_omega_phi(u1, u4, c)
        if sw.omega_phi_eval != "from_u1u4":
            # FixedPoint{iters}: starting from the FromU1U4 value, iters times: U₂, U₃ with
            # the current Ω_Φ, then Ω_Φ from all four U; U₂, U₃ of step 6 use the last Ω_Φ
            for _ in range(sw.omega_phi_eval[1]):
                u2_, _, _ = channel_law(x7, x8, *phi_r, gn.roll["c1"], gn.roll["c2"], c[BR],
                                        [x10 * x12, -om * x10], c[RHO], c[CHI], q,
                                        sw.alpha_dot, c[self.ld] if lump else None)
                u3_, _, _ = channel_law(x9, x10, *th_r, gn.pitch["c1"], gn.pitch["c2"], c[BP],
                                        [x8 * x12, self.gyro_sign * om * x8], c[RHO + 1],
                                        c[CHI + 1], q, sw.alpha_dot,
                                        c[self.ld + 1] if lump else None)
                om = omega_phi_from_all(v, u1, u2_, u3_, u4)

        # 6. roll (spec §2.5): Y₂ = x₁₀x₁₂, Y₃ = −Ω_Φx₁₀;  pitch (spec §2.6): Y₂ = x₈x₁₂,
        #    Y₃ = +Ω_Φx₈ [C] (E23 Paper: −Ω_Φx₈)
        bphi = c[BR]
        u2, zr_phi, yp_phi = channel_law(x7, x8, *phi_r, gn.roll["c1"], gn.roll["c2"], bphi,
                                         [x10 * x12, -om * x10], c[RHO], c[CHI], q,
                                         sw.alpha_dot, c[self.ld] if lump else None)
        bth = c[BP]
        u3, zr_th, yp_th = channel_law(x9, x10, *th_r, gn.pitch["c1"], gn.pitch["c2"], bth,
                                       [x8 * x12, self.gyro_sign * om * x8], c[RHO + 1],
                                       c[CHI + 1], q, sw.alpha_dot,
                                       c[self.ld + 1] if lump else None)
        log = dict(z_d=zd, phi_d=phi_r[0], theta_d=th_r[0], psi_d=psi_r[0],
                   x_d=xr_[0] if sc.position else 0.0, y_d=yr_[0] if sc.position else 0.0)
        return SimpleNamespace(
            cmd=(u1, u2, u3, u4), om=om, log=log, phi_r=phi_r, th_r=th_r, psi_r=psi_r,
            zr_phi=zr_phi, yp_phi=yp_phi, zr_th=zr_th, yp_th=yp_th, zr_psi=zr_psi,
            yp_psi=yp_psi, dz=dz, z8=z8, a4dot=a4dot, zdd=zdd, zddd=zddd)

    def actuate(self, cmd, om, c, cdot):
        """spec §2.10 step 7, the actuator (spec §1.7): Ideal applies U; RotorLimited clamps
        each Ωᵢ² of the inverse mixer (spec §1.3) to [Ω_min², Ω_max²] and recomputes U with the
        forward mixer (2) (or the thrust-priority allocation, spec §6.6, N15). Returns the
        applied U, the plant's Ω_Φ (the controller's, spec §2.10 step 7) and whether the
        allocation changed U."""
        u1, u2, u3, u4 = cmd
        saturated = False
        if self.sc.actuator == "rotor_limited":
            if self.sc.allocation == "thrust_priority":
                u1, u2, u3, u4, saturated = thrust_priority(self.veh, u1, u2, u3, u4)
            else:
                u1, u2, u3, u4, saturated = rotor_limited(self.veh, u1, u2, u3, u4)
        return (u1, u2, u3, u4), om, saturated

    def external_wrench(self, t, p):
        """An external force (world frame) and torque (body frame) on the plant, or None:
        the sum of the injections active at the stage time t (t_start ≤ t < t_end)."""
        act = [(f, tq) for t0, t1, f, tq in self.sc.injections
               if t0 <= t and (t1 is None or t < t1)]
        if not act:
            return None
        return ([sum(f[i] for f, _ in act) for i in range(3)],
                [sum(tq[i] for _, tq in act) for i in range(3)])

    def plant_rhs(self, t, p, m_p, u, om):
        """spec §2.10 step 8, the plant (spec §1.2) on its true state `p` with the applied U
        and Ω_Φ; returns its derivative and the recoil torques (d_φ, d_θ)."""
        v, sc = self.veh, self.sc
        u1, u2, u3, u4 = u
        x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, x12 = p
        cphi, sphi = math.cos(x7), math.sin(x7)
        cth, sth = math.cos(x9), math.sin(x9)
        cpsi, spsi = math.cos(x11), math.sin(x11)
        m = v.m_o + m_p
        rho = sc.dist_amp * math.sin(sc.dist_omega * t)  # (45)
        d_phi, d_th = recoil(v, sc, t)
        pd = [0.0] * NPLANT
        pd[0] = x2
        pd[1] = (u1 / m) * (sth * cphi * cpsi + sphi * spsi)
        pd[2] = x4
        ysg = 1.0 if sc.y_accel == "paper" else -1.0  # E1: −S_φC_ψ [C], + as printed
        pd[3] = (u1 / m) * (sth * cphi * spsi + ysg * sphi * cpsi)
        pd[4] = x6
        pd[5] = (u1 / m) * cth * cphi - v.g
        pd[6] = x8
        pd[7] = v.a1 * x10 * x12 - v.a2 * om * x10 + u2 / v.ix + rho - d_phi
        pd[8] = x10
        pd[9] = v.a3 * x8 * x12 + v.a4 * om * x8 + u3 / v.iy + rho - d_th
        pd[10] = x12
        pd[11] = v.a5 * x8 * x10 + u4 / v.iz + rho
        wrench = self.external_wrench(t, p)
        if wrench is not None:
            (fx, fy, fz), (tx, ty, tz) = wrench
            pd[1] += fx / m
            pd[3] += fy / m
            pd[5] += fz / m
            pd[7] += tx / v.ix
            pd[9] += ty / v.iy
            pd[11] += tz / v.iz
        if sc.recoil_translational:
            kx, ky = recoil_kick(v, sc, t, x11, m)
            pd[1] += kx
            pd[3] += ky
        return pd, d_phi, d_th

    def adapt(self, law, xm, c, cdot, pd, m_p, saturated):
        """spec §2.10 steps 9–10: the DI accelerations and every update law (into `cdot`)."""
        v, gn, sw = self.veh, self.gn, self.sw
        x6, x8, x10, x12 = xm[5], xm[7], xm[9], xm[11]
        phi_r, th_r, psi_r = law.phi_r, law.th_r, law.psi_r
        bphi, bth, bpsi, bz = c[BR], c[BP], c[BY], c[BZ]
        q = self.q
        # 9. DI accelerations: Oracle = the plant's ẋ₈, ẋ₁₀, ẋ₁₂ of step 8; DirtyDerivative
        #    (spec §2.3): â = (x_r − w)/τ_f, ẇ = (x_r − w)/τ_f, i.e. s/(τ_f s + 1) of the rate
        if self.dd is None:
            acc = (pd[7], pd[9], pd[11])
        else:
            tf = sw.tau_f
            acc = tuple((xr - c[self.dd + i]) / tf for i, xr in enumerate((x8, x10, x12)))
            for i in range(3):
                cdot[self.dd + i] = acc[i]
        # 10. adaptive derivatives
        third = True  # 3rd law printed with the leading minus (roll; pitch as printed)
        r_phi = adapt_channel(sw, gn.roll, bphi, self.sign_phi, law.zr_phi, law.yp_phi, third,
                              acc[0] - phi_r[2], x8 - phi_r[1], self.bm_phi, self.nom_phi,
                              self.box_phi)
        r_th = adapt_channel(sw, gn.pitch, bth, self.sign_theta, law.zr_th, law.yp_th, third,
                             acc[1] - th_r[2], x10 - th_r[1], self.bm_theta, self.nom_theta,
                             self.box_theta)
        r_psi = adapt_channel(sw, gn.yaw, bpsi, self.sign_psi, law.zr_psi, law.yp_psi, False,
                              acc[2] - psi_r[2], x12 - psi_r[1], self.bm_psi, self.nom_psi,
                              self.box_psi)
        if self.ld is not None:
            # spec §6.5: d̂̇ = γ_d z_r per channel
            cdot[self.ld], cdot[self.ld + 1], cdot[self.ld + 2] = (
                sw.gamma_d * law.zr_phi, sw.gamma_d * law.zr_th, sw.gamma_d * law.zr_psi)
        cdot[0:3] = r_phi
        cdot[3:6] = r_th
        cdot[6:8] = r_psi
        cdot[RHO], cdot[CHI] = dist_rates(sw, gn.roll["g_rho"], gn.roll["g_chi"], law.zr_phi, q,
                                          self.beta_phi[0], bphi[0])
        cdot[RHO + 1], cdot[CHI + 1] = dist_rates(sw, gn.pitch["g_rho"], gn.pitch["g_chi"],
                                                  law.zr_th, q, self.beta_theta[0], bth[0])
        cdot[RHO + 2], _ = dist_rates(sw, gn.yaw["g_rho"], 0.0, law.zr_psi, q,
                                      self.beta_psi[0], bpsi[0])

        # altitude update (42) [C] (E25): β̂̇_z2 = γ_z1[−z₈(g + α̇₄) + S_z D_z]; the oracle
        # acceleration z̈ is the plant's
        dz, z8, zdd, zddd = law.dz, law.z8, law.zdd, law.zddd
        dzi = gn.kd_z1 * abs(pd[5] - zddd) + gn.ki_z1 * abs(x6 - zdd)
        unified = sw.alt_structure == "unified"
        if sw.mass_sign == "oracle":
            # true β_z2 = m_p/Δ_z; under Unified the state is m̂_p, truth m_p
            s_z = sgn((m_p if unified else m_p / dz) - bz)
        elif sw.mass_sign == "prediction_error":
            # spec §6.2: S_z = sgn(−ε), ε = (m_o + m̂_p)φ_f − y_f, m̂_p = β̂_z2Δ_z
            yf, wz = c[self.mf], c[self.mf + 1]
            phi_f = (x6 - wz) / sw.tau_m + v.g
            s_z = sgn(-((v.m_o + (bz if unified else bz * dz)) * phi_f - yf))
        else:
            s_z = sgn(bz)  # Z4/E28 as printed: sgn(β̂_z2)
        reg = v.g + law.a4dot
        if sw.mass_di == "off":
            rz = gn.gamma_z1 * (-z8 * reg)
        elif sw.mass_di == "lyapunov":
            rz = gn.gamma_z1 * (-z8 * reg + s_z * dzi)
        elif sw.mass_di == "paper":
            # (42) with β̃̇ read as β̂̇: −γ z₈[(g + α̇₄) − sgn·D]
            rz = -gn.gamma_z1 * z8 * (reg - s_z * dzi)
        else:
            raise ValueError(sw.mass_di)
        if sw.alt_update_sign == "paper_literal" and (
                sw.alt_paper_flip == "all" or sw.mass_di != "lyapunov"):
            # spec §2.8 Z1 [O]: (42) read literally as a β̃̇ law, β̂̇ = −β̃̇ (with the printed
            # DI, which sits inside (42)'s bracket, that negates the DI as well)
            rz = -rz
        elif sw.alt_update_sign == "paper_literal":
            # "printed" (pmabc's reading, README disagreement 10): the sign of (42)'s printed
            # gradient term only, β̂̇ = γ[+z₈(g + α̇₄) + S_zD_z]; the Lyapunov-consistent DI is
            # not part of (42) and keeps its sign
            rz += 2.0 * gn.gamma_z1 * z8 * reg
        if self.mf is not None:
            # the filters of spec §6.2, F = 1/(τ_m s + 1): y_f = F[U₁Δ_z] of the controller's
            # own command U₁ (not the allocated one), w = F[ż]
            tm = sw.tau_m
            yf, wz = c[self.mf], c[self.mf + 1]
            cdot[self.mf] = (law.cmd[0] * dz - yf) / tm
            cdot[self.mf + 1] = (x6 - wz) / tm
            if sw.mass_law == "composite":
                # composite adaptation, spec §6.2 (Slotine & Li 1989): φ_f = F[z̈] + g =
                # (ż − w)/τ_m + g, ε = (m_o + m̂_p)φ_f − y_f with m̂_p = β̂_z2Δ_z (spec §2.8:
                # m̂ = m_o + β̂_z2Δ_z), β̂̇_z2 = γ_z1[−z₈(g + α̇₄) − κφ_f ε] + the DI term (off
                # in `practical`)
                phi_f = (x6 - wz) / tm + v.g
                eps_pred = (v.m_o + bz * dz) * phi_f - yf
                rz -= gn.gamma_z1 * sw.kappa * phi_f * eps_pred
        cdot[BZ] = project_mass(sw, bz, rz)

        if self.hold:
            # docs/errata.md N6, Probe::hold_adaptation doc: the spec §6.6 freeze set (every
            # β̂, ϱ̂, χ̂, d̂ and the mass estimate) held over the step; filters keep running
            for i in range(BZ + 1):
                cdot[i] = 0.0
            if self.ld is not None:
                cdot[self.ld:self.ld + 3] = [0.0, 0.0, 0.0]
        if saturated and sw.freeze_on_saturation:
            # spec §6.6: adaptation frozen (every β̂, ϱ̂, χ̂ and the mass estimate) while any
            # rotor saturates, decided at each RK stage; the filters keep running
            for i in range(BZ + 1):
                cdot[i] = 0.0

    def report(self, out, law, applied, d_phi, d_th, c):
        """The logged signals of one evaluation (the command, the applied U, Ω_Φ, the
        disturbance torques, the references)."""
        out.update(u1_applied=applied[0], u2_applied=applied[1], u3_applied=applied[2],
                   u4_applied=applied[3])
        u1, u2, u3, u4 = law.cmd
        out.update(u1=u1, u2=u2, u3=u3, u4=u4, omega_phi=law.om, d_phi=d_phi, d_theta=d_th,
                   command=law.cmd)
        out.update(law.log)

    def after_step(self, x):
        """spec §2.4 discrete re-projection and the mass interval clamp (spec §2.10 step 11)."""
        sw = self.sw
        if sw.reproject and sw.set != "ball":
            for sl, (lo, hi) in ((BR, self.box_phi), (BP, self.box_theta), (BY, self.box_psi)):
                for i, (l_, h_) in enumerate(zip(lo, hi)):
                    x[NPLANT + sl.start + i] = min(max(x[NPLANT + sl.start + i], l_), h_)
        elif sw.reproject:
            for sl, bm in ((BR, self.bm_phi), (BP, self.bm_theta), (BY, self.bm_psi)):
                s = slice(sl.start + NPLANT, sl.stop + NPLANT)
                n = math.sqrt(sum(b * b for b in x[s]))
                if n > bm:
                    x[s] = [b * bm / n for b in x[s]]
        if sw.mass_bounds is not None and (sw.reproject or sw.mass_clamp == "always"):
            lo, hi = sw.mass_bounds
            x[NPLANT + BZ] = min(max(x[NPLANT + BZ], lo), hi)
        return x

    def initial_state(self):
        x = [0.0] * (NPLANT + self.nc)
        # dirty-derivative states start at the initial rates (0: â(0) = 0); N4: the composite
        # law's y_f starts in steady hover, y_f(0) = (m_o + m_p(0))·g; w(0) = ż(0) = 0
        if self.mf is not None:
            x[NPLANT + self.mf] = (self.veh.m_o + self.sc.payload_initial) * self.veh.g
        if self.sw.set != "ball" and self.sw.box_initial == "clamp":
            # the estimates start at 0 (spec §4.5 T6), which is outside a box with β₁ ≥ 0.5·I:
            # project the initial estimate into the set (its invariance, spec §2.4, needs a
            # start inside; README third pass, disagreement 8: pmabc's reading)
            x = self.after_step(x)
        return x

    @staticmethod
    def rk4_combine(a, b1, b2, b3, b4, dt):
        """The classical RK4 update x + dt/6·(k1 + 2k2 + 2k3 + k4) of one component."""
        return a + dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)

    def rk4_step(self, t, x, m_p, dt, combine):
        """One classical RK4 step of the joint state from t, the law evaluated at every stage
        (spec §4.7), the payload held at m_p; `combine` forms each component's update."""
        k1 = self.rhs(t, x, m_p)
        xa = [a + 0.5 * dt * b for a, b in zip(x, k1)]
        k2 = self.rhs(t + 0.5 * dt, xa, m_p)
        xb = [a + 0.5 * dt * b for a, b in zip(x, k2)]
        k3 = self.rhs(t + 0.5 * dt, xb, m_p)
        xc = [a + dt * b for a, b in zip(x, k3)]
        k4 = self.rhs(t + dt, xc, m_p)
        return [combine(a, b1, b2, b3, b4, dt) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]

    def advance(self, k, t, x, m_p, dt, combine):
        """The joint state at (k + 1)·dt from x at t = k·dt: here one classical RK4 step
        (pmabc_ref_dopri5.py integrates the interval adaptively instead). None stops the run
        (the override says why)."""
        return self.rk4_step(t, x, m_p, dt, combine)

    def run(self, combine=None):
        """Fixed-step classical RK4 (spec §4.7; each step by `advance`); log every log_every
        steps.

        `combine(a, k1, k2, k3, k4, dt)` forms each component's update (default
        `rk4_combine`); roundoff.py passes a re-associated form of the same sum."""
        combine = combine or self.rk4_combine
        sc = self.sc
        dt = sc.dt
        n = int(round(sc.duration / dt))
        x = self.initial_state()
        rows = []
        for k in range(n + 1):
            t = k * dt
            m_p = self.payload_at_step(k)
            self.before_step(k, t, x, m_p)
            if k % sc.log_every == 0:
                out = {}
                self.rhs(t, x, m_p, out)
                rows.append(self.log_row(t, x, m_p, out))
            if k == n:
                break
            x_next = self.advance(k, t, x, m_p, dt, combine)
            if x_next is None:
                break
            x = self.after_step(x_next)
            if not all(math.isfinite(v) for v in x):
                print(f"non-finite state at t = {t + dt}", file=sys.stderr)
                break
        return rows

    def before_step(self, k, t, x, m_p):
        """What happens once per step k at t = k·dt before it is logged and integrated (here
        pmabc_ref_env.py adds the wind sample, the sensors' measurement and the held command):
        the fire-control hold of the step, t_k ∈ [t_r, t_r + T_r + fire_hold]."""
        sc = self.sc
        self.hold = (sc.fire_hold is not None and sc.recoil_severity != 0.0
                     and sc.recoil_t0 <= t <= sc.recoil_t0 + sc.recoil_width + sc.fire_hold)

    def log_row(self, t, x, m_p, out):
        p, c = x[:NPLANT], x[NPLANT:]
        # column names as in pmabc's timeseries.csv
        names = ["x", "vx", "y", "vy", "z", "vz", "phi", "dphi", "theta", "dtheta", "psi",
                 "dpsi"]
        row = {"t": t}
        row.update(zip(names, p))
        row.update({k: out[k] for k in ("u1", "u2", "u3", "u4", "omega_phi")})
        row.update({f"u{i}_applied": out[f"u{i}_applied"] for i in range(1, 5)})
        row.update({k + "_ref": out[k + "_d"] for k in ("z", "phi", "theta", "psi")})
        est = ["beta_phi1", "beta_phi2", "beta_phi3", "beta_theta1", "beta_theta2",
               "beta_theta3", "beta_psi1", "beta_psi2", "rho_phi", "rho_theta", "rho_psi",
               "chi_phi", "chi_theta", "beta_z2"]
        row.update({k + "_hat": c[i] for i, k in enumerate(est)})
        for i, k in enumerate(("d_phi_hat", "d_theta_hat", "d_psi_hat")):
            row[k] = c[self.ld + i] if self.ld is not None else 0.0
        row["m_p"] = m_p
        return row


# The golden cases: (scenario, preset). Each has a pmabc scenario file with the same settings,
# crates/pmabc-sim/tests/golden/<name>.toml (payload events moved to 0.2 / 0.5 s in the short
# S1 cases so that the pickup, the recoil at 0.4 s and the drop all fall inside 0.6 s).
SHORT = dict(duration=0.6, payload=[(0.2, 1.0), (0.5, 0.0)], log_every=50)
CASES = {
    "s1_corrected": (SHORT, "corrected"),
    "s1_abc": (SHORT, "abc"),
    "s1_faithful": (SHORT, "faithful"),
    "s2_corrected": (dict(duration=2.5, position=True, log_every=100), "corrected"),
    "s1_corrected_10s": (dict(duration=10.0, log_every=500), "corrected"),
    "s1_practical": (SHORT, "practical"),
    "s3_corrected": (dict(SHORT, actuator="rotor_limited", recoil_severity=0.1), "corrected"),
    "s3_freeze": (dict(SHORT, actuator="rotor_limited", recoil_severity=0.1),
                  "corrected_freeze"),
    "s3_thrust_priority": (dict(SHORT, actuator="rotor_limited", allocation="thrust_priority",
                                recoil_severity=0.1), "corrected"),
}

# Third pass: the spec §8 switches on the 0.6 s S1 case under `corrected`, one switch per case
# (pmabc's scenario: s1_corrected.toml with that switch set; README "third pass").
SWITCH_CASES = {
    # recoil severity 0.3: at full severity the e-modification's closed loop amplifies
    # round-off by ~1e7 in the recoil (README third pass), at 0.3 it does not
    "s1_emod": (dict(SHORT, recoil_severity=0.3),
                ("corrected", dict(di="emod", sigma=10.0, prior_scale=0.95))),
    "s1_lumped": (SHORT, ("corrected", dict(dist="lumped", gamma_d=50.0))),
    "s1_pred_error": (SHORT, ("corrected", dict(mass_sign="prediction_error"))),
    "s1_weighted": (SHORT, ("corrected", dict(weighted=True))),
    "s1_box": (SHORT, ("corrected", dict(set=("box", (0.5, 2.0), (-1.0, 1.0), (0.0, 5.0))))),
    "s1_unified": (SHORT, ("corrected", dict(alt_structure="unified"))),
    "s1_split_outside": (SHORT, ("corrected", dict(alt_structure="split_outside"))),
    "s1_paper_plus": (SHORT, ("corrected", dict(alpha_dot="paper_plus"))),
    "s1_paper_minus": (SHORT, ("corrected", dict(alpha_dot="paper_minus"))),
    "s1_paper_mixed": (SHORT, ("corrected", dict(alpha_dot="paper_mixed"))),
    # attitude sines at 1/4 amplitude and no recoil: every rotor stays inside (0, Ω_max), where
    # the fixed-point map is smooth (README third pass: with S1's own start and recoil the
    # rotor commands cross 0 and the run amplifies round-off by ~1e10 within 10 ms)
    "s1_fixed_point": (dict(SHORT, att_ref_scale=0.25, recoil_severity=0.0),
                       ("corrected", dict(omega_phi_eval=("fixed_point", 3)))),
    "s1_bouabdallah": (dict(SHORT, omega_phi_def="bouabdallah"), "corrected"),
    "s1_q_text": (SHORT, ("corrected", dict(q_def="text_with_ix"))),
    "s1_single_gun": (dict(SHORT, recoil_axes=("single_gun", 0.5), recoil_translational=True),
                      "corrected"),
    # spec §4.6 S0 (ϱ ≡ 0, no recoil, no payload, `abc`), 0.6 s
    "s0_abc": (dict(duration=0.6, payload=[], dist_amp=0.0, recoil_severity=0.0, log_every=50),
               "abc"),
    # spec §4.6 S4 (plausible_k): at dt = 1e-4 its first ~6 ms amplify round-off by ~1e10
    # (README observations), so point by point only the first 2 ms at dt = 1e-4, and the 0.6 s
    # case at dt = 2.5e-5, where the same start is smooth
    "s4_start": (dict(duration=0.002, payload=[], vehicle="plausible_k", log_every=1),
                 "corrected"),
    "s4_dt25": (dict(SHORT, vehicle="plausible_k", dt=2.5e-5, log_every=200), "corrected"),
    # the `literal` preset (spec §8) up to its overflow at the sixth step (docs/errata.md): the
    # first 5 steps, every step logged
    "literal_start": (dict(duration=0.0005, payload=[], y_accel="paper", log_every=1),
                      "literal"),
}
# Fourth group (beyond the brief's list): the remaining DistEstLaw variants, the `estimate`
# attitude sign, the printed mass update sign, no re-projection (`mass_bounds = "none"` was
# tried and dropped: in this case the interval acts only on β̂_z2 ≈ −5e-11 kg at the start, so
# the case would not see the switch)
SWITCH_CASES.update({
    "s1_paper26": (SHORT, ("corrected", dict(dist="paper26"))),
    "s1_ppy_plus_one": (SHORT, ("corrected", dict(dist="paper_pitch_yaw", dist_oracle=False))),
    "s1_dist_off": (SHORT, ("corrected", dict(dist="off"))),
    # 0.2 s and no events: sgn(β̂ⱼ) of the estimates of the zero β₂ chatters, and the run
    # amplifies round-off by 1e4 by 0.4 s and to O(1) in the recoil (README observations)
    "s1_sign_estimate": (dict(duration=0.2, payload=[], log_every=50),
                         ("corrected", dict(sign="estimate"))),
    "s1_alt_paper_sign": (SHORT, ("corrected", dict(alt_update_sign="paper_literal"))),
    "s1_no_reproject": (SHORT, ("corrected", dict(reproject=False))),
    # the smooth operator (ε = 0.1) on the box set (spec §6.4 "a box version applies
    # component-wise"), `corrected` otherwise
    "s1_box_smooth": (SHORT, ("corrected", dict(set=("box", (0.5, 2.0), (-1.0, 1.0), (0.0, 5.0)),
                                                projection="smooth", eps=0.1))),
    # the printed pair ÿ (E1) and (44) inversion (X4) on S2, cut to 1.5 s (README observations)
    "s2_paper": (dict(duration=1.5, position=True, log_every=100, y_accel="paper"),
                 ("corrected", dict(pos_to_angle="paper"))),
})
CASES.update(SWITCH_CASES)
# golden6 pass (README "golden6 pass"): the fire-control hold and the injections, 1 s of S1
# with the SHORT events. The injection edges lie between RK stage times (≥ 1e-5 s from every
# k·dt and k·dt + dt/2), so that no stage time is within round-off of an edge.
INJECTIONS = [(0.15003, 0.35007, (0.5, -0.3, 1.0), (0.01, -0.02, 0.005)),
              (0.55002, None, (-0.2, 0.4, -0.5), (-0.005, 0.01, 0.002))]
CASES.update({
    "s1_fire_hold": (dict(SHORT, duration=1.0, fire_hold=0.05), "corrected"),
    "s1_injection": (dict(SHORT, duration=1.0, injections=INJECTIONS), "corrected"),
})

# Extra comparison cases (not golden): N1's printed projection rule, which is ill-posed under
# round-off (see README.md), and the full-length ABC and Faithful runs.
EXTRA = {
    "s1_corrected_paper_projection": (dict(SHORT, log_every=10), "corrected_paper_projection"),
    "s1_abc_10s": (dict(duration=10.0, log_every=10), "abc"),
    "s1_faithful_10s": (dict(duration=10.0, log_every=10), "faithful"),
    "s1_practical_10s": (dict(duration=10.0, log_every=10), "practical"),
    "s3_corrected_10s": (dict(duration=10.0, log_every=10, actuator="rotor_limited",
                              recoil_severity=0.1), "corrected"),
    "s2_practical": (dict(duration=2.5, position=True, log_every=10), "practical"),
    # third pass: (44) under PaperMixed (pmabc's scenario: s2_corrected.toml with
    # alpha_dot = "paper_mixed"), and the alternative reading
    "s2_paper_mixed": (dict(duration=2.5, position=True, log_every=10),
                       ("corrected", dict(alpha_dot="paper_mixed"))),
    # `abc` with mass bounds [0, 2] kg, 10 s (pmabc's scenario: s1_abc.toml with duration 10,
    # the payload at 2 / 5 s and mass_bounds = { kind = "interval", lo = 0.0, hi = 2.0 }):
    # README disagreement 14, pmabc does not enforce the bounds with the projection off
    "s1_abc_mass_bounds_10s": (dict(duration=10.0, log_every=500),
                               ("abc", dict(mass_bounds=(0.0, 2.0)))),
    "s3_thrust_priority_10s": (dict(duration=10.0, log_every=10, actuator="rotor_limited",
                                    allocation="thrust_priority", recoil_severity=0.1),
                               "corrected"),
}

# Columns written to a golden file (names as in pmabc's timeseries.csv).
GOLDEN_COLUMNS = [
    "t", "x", "vx", "y", "vy", "z", "vz", "phi", "dphi", "theta", "dtheta", "psi", "dpsi",
    "z_ref", "phi_ref", "theta_ref", "psi_ref", "u1", "u2", "u3", "u4", "omega_phi",
    "beta_phi1_hat", "beta_phi2_hat", "beta_phi3_hat", "beta_theta1_hat", "beta_theta2_hat",
    "beta_theta3_hat", "beta_psi1_hat", "beta_psi2_hat", "rho_phi_hat", "rho_theta_hat",
    "rho_psi_hat", "chi_phi_hat", "chi_theta_hat", "beta_z2_hat", "m_p",
]


def golden_columns(sc: Scenario, sw: Switches | None = None):
    """GOLDEN_COLUMNS, and with rotor limits the applied U after the allocation (spec §1.7),
    and with the lumped disturbance law the three d̂ (spec §6.5)."""
    cols = list(GOLDEN_COLUMNS)
    if sc.actuator == "rotor_limited":
        cols += [f"u{i}_applied" for i in range(1, 5)]
    if sw is not None and sw.dist == "lumped":
        cols += ["d_phi_hat", "d_theta_hat", "d_psi_hat"]
    return cols


def write_csv(path, rows, columns=None, comment=None, scale=None):
    columns = columns or list(rows[0].keys())
    with open(path, "w", newline="") as fh:
        if comment:
            for line in comment:
                fh.write("# " + line + "\n")
        if scale is not None:
            # repr: the shortest decimal that round-trips
            fh.write("#max," + ",".join(repr(float(scale[c])) for c in columns[1:]) + "\n")
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            # repr: the shortest decimal that round-trips, so no precision is lost
            w.writerow([repr(float(r[c])) for c in columns])


def write_golden(out, sc, run, cols, about):
    """A golden file: every `sc.log_every`-th step of `run()` (which flies the case at
    `sc.log_every`), with the comment lines `about` and the scale line "#max,…" = max|column|
    over the whole run on the 1 ms grid, the scale of the agreement test (a coarse row grid
    alone misses the peaks of short transients and would understate the scale)."""
    every = sc.log_every
    fine_every = min(10, every)  # every step for the cases logged at every step
    sc.log_every = fine_every
    fine = run()
    scale = {c: max(abs(r[c]) for r in fine) for c in cols}
    rows = [r for i, r in enumerate(fine) if (i * fine_every) % every == 0]
    comment = list(about) + [
        f"duration {sc.duration} s, dt {sc.dt} s, a row every {every} steps; the #max line: "
        + ("max|column| on the 1 ms grid" if fine_every == 10 and sc.dt == 1e-4 else
           f"max|column| on the grid of every {fine_every} steps"),
    ]
    write_csv(out, rows, cols, comment, scale)


def case_main(argv, doc, names, make, columns, about, count=None):
    """The command line of pmabc_ref_env.py and pmabc_ref_baselines.py: `--case NAME --out F
    [--golden] [--log-every N]` (and `--count` when `count` is given: called with the case's
    name after a plain run). `make(name)` builds the closed loop, `columns(cl)` the golden
    columns, `about(name)` the golden file's comment lines."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--case", choices=names, required=True)
    ap.add_argument("--log-every", type=int, help="log interval [steps] (default: the case's)")
    ap.add_argument("--golden", action="store_true", help="golden file (#max line, columns)")
    ap.add_argument("--out", required=True)
    if count is not None:
        ap.add_argument("--count", action="store_true", help="print how often each limit acted")
    a = ap.parse_args(argv)
    cl = make(a.case)
    if a.log_every:
        cl.sc.log_every = a.log_every
    if not a.golden:
        write_csv(a.out, cl.run())
        if count is not None and a.count:
            count(a.case)
        return
    write_golden(a.out, cl.sc, cl.run, columns(cl), about(a.case))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=sorted(CASES) + sorted(EXTRA), help="a named case")
    ap.add_argument("--preset", default="corrected",
                    help="without --case: corrected | abc | faithful | corrected_paper_projection")
    ap.add_argument("--duration", type=float, default=0.6)
    ap.add_argument("--position", action="store_true", help="S2 references (position loop)")
    ap.add_argument("--payload", default="2.0:1.0,5.0:0.0", help="t:mass,...")
    ap.add_argument("--log-every", type=int, help="log interval [steps] (default: the case's)")
    ap.add_argument("--golden", action="store_true", help="write only GOLDEN_COLUMNS")
    ap.add_argument("--out", required=True, help="CSV output")
    ap.add_argument("--duration-override", type=float, dest="dur", help="shorter run [s]")
    ap.add_argument("--set", action="append", default=[],
                    help="override a Switches field, e.g. --set projection=standard "
                         "(experiments only)")
    a = ap.parse_args(argv)
    if a.case:
        kw, pre = (CASES | EXTRA)[a.case]
        sc = Scenario(**kw)
    else:
        pay = [tuple(float(v) for v in e.split(":")) for e in a.payload.split(",") if e]
        sc = Scenario(duration=a.duration, position=a.position, payload=pay)
        pre = a.preset
    if a.log_every:
        sc.log_every = a.log_every
    if a.dur:
        sc.duration = a.dur
    sw = preset(pre)
    for kv in a.set:
        k, val = kv.split("=", 1)
        old = getattr(sw, k)
        if isinstance(old, bool):
            val = val.lower() in ("1", "true", "yes")
        elif isinstance(old, (int, float)):
            val = type(old)(val)
        setattr(sw, k, val)
    if not a.golden:
        write_csv(a.out, ClosedLoop(sc, sw).run())
        return
    write_golden(a.out, sc, ClosedLoop(sc, sw).run, golden_columns(sc, sw), [
        f"golden data of case {a.case or 'custom'} (preset {pre}), written by "
        "tools/reference/pmabc_ref.py",
        "(an independent implementation written from the spec; regenerate with "
        "tools/reference/make_golden.sh)",
    ])

if __name__ == "__main__":
    main()
