#!/usr/bin/env python3
"""Independent reference, part 2: the simulator's environment beyond the paper.

Extends pmabc_ref.py (the closed loop written from the spec, the paper and docs/errata.md)
with the features of docs/scenarios.md "Actuators", "Wind and sensors" and "Trajectories",
written ONLY from docs/scenarios.md, the spec (§1.5 gap 4, §1.7, §6.6), docs/errata.md (N7,
N9, N15) and the doc comments (`//!`, `///` lines, never the code) of
crates/pmabc-sim/src/{wind,sensors,trajectory}.rs, which docs/scenarios.md names as the
place of the formulas. No Rust code was read while writing it.

  * actuators: `rotor_dynamics` (first-order lag Ω̇ᵢ = (Ω_cmd,ᵢ − Ωᵢ)/τ_m,ᵢ, rotor speeds as
    closed-loop states starting at the hover speed of (m_o + payload_initial)·g, Ω_cmd the
    allocated speeds, applied U the forward mix of the actual Ωᵢ, the plant's Ω_Φ from the
    actual rotors), `efficiency` ηᵢ (rotor i gives ηᵢ of its thrust and drag torque; the
    allocation does not know it), `omega_phi_eval = "measured"` (the controller's Ω_Φ from the
    rotor states), allocations `clamp` and `thrust_priority` (pmabc_ref.py);
  * deterministic wind (wind.rs docs): w = mean + A sin(ωt + phase) + Σ (A/2)(1 − cos(2πτ/T)),
    evaluated at the step time t_k and held over the RK stages; linear drag F = −D ⊙ (v − w)
    (inertial, from each stage's velocity) and the torque r_cp × Rᵀ F about the body axes;
  * trajectories (trajectory.rs docs): quintic, circle, figure-eight (with the quintic ramp of
    the phase rate), min-jerk spline (a quintic per segment, C⁴ at the knots, rest at both
    ends: 6N linear equations per axis), yaw constant or along the velocity;
  * sensors without noise (sensors.rs docs): constant biases y = x + b₀, latency of N samples
    (ring buffer; before N samples exist y₀), and sample-and-hold at `rate_hz` (the command of
    the evaluation at the sample step held over the period, the controller state integrated at
    dt with the measurement held);
  * quadratic drag −C ⊙ ‖v_r‖ v_r, set-point steps, Bouabdallah's Ω_Φ (spec §1.5 gap 3).

The closed-loop right-hand side of pmabc_ref.py is one function, so EnvClosedLoop.rhs below
is a copy of it (same order, same expressions), split into what the controller sees (the
measurement) and what the plant integrates (the true state), with the hooks above added. The
controller formulas are pmabc_ref.py's (the presets `corrected`, `abc` and `practical` are
exercised here). Readings, cases, measured agreement and the disagreements E1, E2 are in
README.md ("Environment pass").
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field

import numpy as np

import pmabc_ref as R
from pmabc_ref import BP, BR, BY, BZ, CHI, FLT, NPLANT, RHO, sgn

# ---------------------------------------------------------------------------------------------
# Trajectories (trajectory.rs module docs; docs/scenarios.md "Trajectories")
# ---------------------------------------------------------------------------------------------


def s_quintic(u):
    """s(u) = 10u³ − 15u⁴ + 6u⁵ and s′, s″ (clamped: 0 before, 1 after)."""
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0, 0.0
    return (u**3 * (10.0 - 15.0 * u + 6.0 * u * u), 30.0 * u * u * (1.0 - 2.0 * u + u * u),
            60.0 * u * (1.0 - 3.0 * u + 2.0 * u * u))



def rot_zyx(phi, th, psi):
    """R = R_z(ψ)R_y(θ)R_x(φ), body to inertial (ZYX Euler angles, spec §1.1)."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(th), math.sin(th),
                              math.cos(psi), math.sin(psi))
    return [[cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
            [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
            [-st, ct * sf, ct * cf]]

class Phase:
    """The ramped phase angle: Θ̇ = ω s(t/T_r); Θ = ωT_r S(t/T_r) on [0, T_r] with
    S(u) = 5u⁴/2 − 3u⁵ + u⁶, Θ = ω(t − T_r/2) after; Θ = 0 for t ≤ 0; T_r = 0: Θ = ωt."""

    def __init__(self, period, ramp):
        self.w = 2.0 * math.pi / period
        self.tr = ramp

    def eval(self, t):
        w, tr = self.w, self.tr
        if t <= 0.0:
            return 0.0, (w if tr == 0.0 else 0.0), 0.0
        if tr == 0.0 or t >= tr:
            return w * (t - 0.5 * tr), w, 0.0
        u = t / tr
        S = u**4 * (2.5 - 3.0 * u + u * u)
        s, sd, _ = s_quintic(u)
        return w * tr * S, w * s, w * sd / tr


class Quintic3:
    """Rest-to-rest from + (to − from)·s((t − t0)/T) per axis; yaw "velocity": atan2(Δy, Δx)."""

    def __init__(self, frm, to, t0, duration):
        self.frm, self.to, self.t0, self.T = frm, to, t0, duration

    def eval(self, t):
        out = [R.quintic(t, self.frm[i], self.to[i], self.t0, self.T) for i in range(3)]
        return [o[0] for o in out], [o[1] for o in out], [o[2] for o in out]

    def heading(self, t):
        return math.atan2(self.to[1] - self.frm[1], self.to[0] - self.frm[0]), 0.0, 0.0


class Circle:
    """center + R(cos θ, sin θ, 0), θ = phase + σΘ(t), σ = +1 counter-clockwise."""

    def __init__(self, center, radius, period, phase=0.0, clockwise=False, ramp=0.0):
        self.c, self.r, self.ph = center, radius, phase
        self.sig = -1.0 if clockwise else 1.0
        self.Th = Phase(period, ramp)

    def eval(self, t):
        T, Td, Tdd = self.Th.eval(t)
        th, thd, thdd = self.ph + self.sig * T, self.sig * Td, self.sig * Tdd
        c, s, r = math.cos(th), math.sin(th), self.r
        pos = [self.c[0] + r * c, self.c[1] + r * s, self.c[2]]
        vel = [-r * s * thd, r * c * thd, 0.0]
        acc = [-r * s * thdd - r * c * thd * thd, r * c * thdd - r * s * thd * thd, 0.0]
        return pos, vel, acc

    def heading(self, t):
        # the tangent θ + σπ/2
        T, Td, Tdd = self.Th.eval(t)
        return self.ph + self.sig * T + self.sig * 0.5 * math.pi, self.sig * Td, self.sig * Tdd


class Figure8:
    """x = cx + a sin Θ, y = cy + (b/2) sin 2Θ, z = cz."""

    def __init__(self, center, a, b, period, ramp=0.0):
        self.c, self.a, self.b = center, a, b
        self.Th = Phase(period, ramp)

    def eval(self, t):
        T, Td, Tdd = self.Th.eval(t)
        a, b = self.a, self.b
        s1, c1, s2, c2 = math.sin(T), math.cos(T), math.sin(2 * T), math.cos(2 * T)
        pos = [self.c[0] + a * s1, self.c[1] + 0.5 * b * s2, self.c[2]]
        vel = [a * c1 * Td, b * c2 * Td, 0.0]
        acc = [-a * s1 * Td * Td + a * c1 * Tdd, -2.0 * b * s2 * Td * Td + b * c2 * Tdd, 0.0]
        return pos, vel, acc

    def heading(self, t):
        """h(Θ) = atan2(b cos 2Θ, a cos Θ), unwrapped: the branch in (−2π, −π) for cos Θ < 0
        and b cos 2Θ > 0; ψ_d = h, ψ̇_d = h′Θ̇, ψ̈_d = h″Θ̇² + h′Θ̈."""
        T, Td, Tdd = self.Th.eval(t)
        a, b = self.a, self.b
        N, D = b * math.cos(2 * T), a * math.cos(T)
        Np, Dp = -2.0 * b * math.sin(2 * T), -a * math.sin(T)
        Npp, Dpp = -4.0 * b * math.cos(2 * T), -a * math.cos(T)
        h = math.atan2(N, D)
        if D < 0.0 and N > 0.0:
            h -= 2.0 * math.pi
        den = N * N + D * D
        num = D * Np - N * Dp
        hp = num / den
        nump = D * Npp - N * Dpp
        denp = 2.0 * (N * Np + D * Dp)
        hpp = (nump * den - num * denp) / (den * den)
        return h, hp * Td, hpp * Td * Td + hp * Tdd


class MinJerk:
    """The minimum-jerk spline through waypoints at times (rest at both ends, C⁴ at the knots):
    per axis and segment i a quintic in u = (t − tᵢ)/hᵢ; the 6N coefficients solve 2N position
    conditions, ẋ = ẍ = 0 at both ends and continuity of the 1st to 4th derivatives at the
    N − 1 interior knots. Held before the first and after the last time."""

    def __init__(self, waypoints, times):
        self.w = [list(map(float, p)) for p in waypoints]
        self.t = list(map(float, times))
        n = len(self.t) - 1
        self.h = [self.t[i + 1] - self.t[i] for i in range(n)]
        self.coef = [self._solve([p[ax] for p in self.w]) for ax in range(3)]

    @staticmethod
    def _drow(m, u):
        """Row of d^m/du^m of Σ c_j u^j at u (j = 0..5)."""
        row = [0.0] * 6
        for j in range(m, 6):
            f = 1.0
            for q in range(m):
                f *= j - q
            row[j] = f * u ** (j - m)
        return row

    def _solve(self, xs):
        n = len(self.h)
        A = np.zeros((6 * n, 6 * n))
        rhs = np.zeros(6 * n)
        r = 0
        for i in range(n):
            A[r, 6 * i:6 * i + 6] = self._drow(0, 0.0)
            rhs[r] = xs[i]
            r += 1
            A[r, 6 * i:6 * i + 6] = self._drow(0, 1.0)
            rhs[r] = xs[i + 1]
            r += 1
        for m in (1, 2):
            A[r, 0:6] = self._drow(m, 0.0)
            r += 1
            A[r, 6 * (n - 1):6 * n] = self._drow(m, 1.0)
            r += 1
        for i in range(n - 1):
            # d^m x/dt^m = (1/h^m) d^m/du^m: continuity at knot i+1
            for m in (1, 2, 3, 4):
                A[r, 6 * i:6 * i + 6] = np.array(self._drow(m, 1.0)) / self.h[i] ** m
                A[r, 6 * (i + 1):6 * (i + 1) + 6] = -np.array(self._drow(m, 0.0)) / \
                    self.h[i + 1] ** m
                r += 1
        assert r == 6 * n
        c = np.linalg.solve(A, rhs)
        return [list(c[6 * i:6 * i + 6]) for i in range(n)]

    def eval(self, t):
        if t <= self.t[0]:
            return list(self.w[0]), [0.0] * 3, [0.0] * 3
        if t >= self.t[-1]:
            return list(self.w[-1]), [0.0] * 3, [0.0] * 3
        i = 0
        while i + 1 < len(self.h) and t >= self.t[i + 1]:
            i += 1
        h = self.h[i]
        u = (t - self.t[i]) / h
        pos, vel, acc = [], [], []
        for ax in range(3):
            c = self.coef[ax][i]
            pos.append(sum(c[j] * u**j for j in range(6)))
            vel.append(sum(j * c[j] * u ** (j - 1) for j in range(1, 6)) / h)
            acc.append(sum(j * (j - 1) * c[j] * u ** (j - 2) for j in range(2, 6)) / (h * h))
        return pos, vel, acc


class Steps:
    """Set-point i from t_i on (the first before it); all derivatives 0."""

    def __init__(self, steps):
        self.steps = [(float(t), list(map(float, p))) for t, p in steps]

    def eval(self, t):
        pos = self.steps[0][1]
        for ti, p in self.steps:
            if t >= ti:
                pos = p
        return list(pos), [0.0] * 3, [0.0] * 3


class Trajectory:
    def __init__(self, shape, yaw=0.0):
        """yaw: a constant ψ_d [rad] or "velocity"."""
        self.shape, self.yaw = shape, yaw

    def refs(self, t):
        """(z, ψ, x, y) references, each (value, rate, acceleration)."""
        pos, vel, acc = self.shape.eval(t)
        if self.yaw == "velocity":
            psi = self.shape.heading(t)
        else:
            psi = (float(self.yaw), 0.0, 0.0)
        return (pos[2], vel[2], acc[2]), psi, (pos[0], vel[0], acc[0]), (pos[1], vel[1], acc[1])


# ---------------------------------------------------------------------------------------------
# Environment options
# ---------------------------------------------------------------------------------------------


@dataclass
class Env:
    # actuator (docs/scenarios.md "Actuators")
    actuator: str = "ideal"  # "ideal" | "rotor_limited" | "rotor_dynamics"
    allocation: str = "clamp"  # "clamp" | "thrust_priority"
    efficiency: tuple = (1.0, 1.0, 1.0, 1.0)
    tau_m: tuple = (0.02, 0.02, 0.02, 0.02)  # [s] per rotor (rotor_dynamics)
    omega_phi_eval: str = "from_u1u4"  # "from_u1u4" | "measured" (controller switch)
    # wind (wind.rs docs)
    wind: bool = False
    mean: tuple = (0.0, 0.0, 0.0)
    sine: tuple | None = None  # (amplitude[3], omega, phase)
    gusts: list = field(default_factory=list)  # [(t_start, duration, amplitude[3])]
    drag: tuple = (0.3, 0.3, 0.5)  # linear D [N·s/m] or quadratic C [N·s²/m²]
    drag_kind: str = "linear"  # "linear": F = −D ⊙ v_r; "quadratic": F = −C ⊙ |v_r| v_r
    # Ω_Φ definition (spec §1.5 gap 3), the same in the plant and the controller
    omega_phi_def: str = "net_spin_plus_z"  # or "bouabdallah": Ω₂ + Ω₄ − Ω₁ − Ω₃
    r_cp: tuple = (0.0, 0.0, 0.0)  # [m] body
    # trajectory (replaces the S1/S2 references) and initial plant state
    traj: Trajectory | None = None
    initial: dict = field(default_factory=dict)
    # sensors (no noise): latency [samples], controller period M [steps] (rate_hz) or None
    latency: int = 0
    rate_steps: int | None = None
    # constant sensor biases b₀ per group (no noise, no bias walk): {"position": b, ...}
    bias: dict = field(default_factory=dict)


PLANT_NAMES = ["x", "vx", "y", "vy", "z", "vz", "phi", "dphi", "theta", "dtheta", "psi", "dpsi"]


def inverse_mix(v, u1, u2, u3, u4):
    """Ω₁² … Ω₄² of the inverse mixer (spec §1.3; as pmabc_ref.rotor_limited)."""
    a, b2, b3, c = u1 / (4.0 * v.k), u2 / (2.0 * v.l * v.k), u3 / (2.0 * v.l * v.k), \
        u4 / (4.0 * v.b)
    return [a + b3 - c, a - b2 + c, a - b3 - c, a + b2 + c]


def forward_mix(v, w, eta):
    """U of the forward mixer (2) from Ωᵢ² = w, rotor i producing ηᵢ of its thrust and drag."""
    e = [eta[i] * w[i] for i in range(4)]
    return (v.k * (e[0] + e[1] + e[2] + e[3]), v.l * v.k * (e[3] - e[1]),
            v.l * v.k * (e[0] - e[2]), v.b * (-e[0] + e[1] - e[2] + e[3]))


def allocate(v, env, u1, u2, u3, u4):
    """The allocated squared speeds Ωᵢ² (clamp or thrust priority) and the saturation flag."""
    lo, hi = v.omega_min ** 2, v.omega_max ** 2
    if env.allocation == "thrust_priority":
        a1, a2, a3, a4, sat = R.thrust_priority(v, u1, u2, u3, u4)
        w = [min(max(x, lo), hi) for x in inverse_mix(v, a1, a2, a3, a4)]
        return w, sat
    w = inverse_mix(v, u1, u2, u3, u4)
    sat = any(x < lo or x > hi for x in w)
    return [min(max(x, lo), hi) for x in w], sat


class EnvClosedLoop(R.ClosedLoop):
    def __init__(self, sc: R.Scenario, sw: R.Switches, env: Env, veh=None, gains=None):
        if env.traj is not None:
            sc.position = True
        super().__init__(sc, sw, veh, gains)
        self.env = env
        self.rot = None
        if env.actuator == "rotor_dynamics":
            self.rot = self.nc  # Ω₁ … Ω₄, appended after the controller states
            self.nc += 4
        self.w_hold = (0.0, 0.0, 0.0)
        self.meas = None  # held measurement (12 plant states) or None: the stage's true state
        self.cmd_hold = None  # held command (U₁ … U₄) under sample-and-hold
        # sensors.rs groups: position (x, y, z), velocity, attitude (φ, θ, ψ), rates
        groups = {"position": (0, 2, 4), "velocity": (1, 3, 5), "attitude": (6, 8, 10),
                  "rate": (7, 9, 11)}
        self.bias_vec = None
        if env.bias:
            self.bias_vec = [0.0] * NPLANT
            for g, b in env.bias.items():
                for i in groups[g]:
                    self.bias_vec[i] = b

    # -- wind --------------------------------------------------------------------------------
    def wind_at(self, t):
        e = self.env
        w = list(e.mean)
        if e.sine is not None:
            amp, om, ph = e.sine
            s = math.sin(om * t + ph)
            w = [w[i] + amp[i] * s for i in range(3)]
        for ts, T, amp in e.gusts:
            tau = t - ts
            if 0.0 <= tau <= T:
                f = 0.5 * (1.0 - math.cos(2.0 * math.pi * tau / T))
                w = [w[i] + amp[i] * f for i in range(3)]
        return tuple(w)

    def wind_force_torque(self, p):
        e = self.env
        wv = self.w_hold
        vel = (p[1], p[3], p[5])
        vr = [vel[i] - wv[i] for i in range(3)]
        if e.drag_kind == "quadratic":
            # |v_r| read as the Euclidean norm of v_r (RotorPy's parasitic drag −c‖v‖v)
            nv = math.sqrt(vr[0] * vr[0] + vr[1] * vr[1] + vr[2] * vr[2])
            F = [-e.drag[i] * nv * vr[i] for i in range(3)]
        else:
            F = [-e.drag[i] * vr[i] for i in range(3)]
        # F_body = Rᵀ F
        Rm = rot_zyx(p[6], p[8], p[10])
        Fb = [sum(Rm[j][i] * F[j] for j in range(3)) for i in range(3)]
        r = e.r_cp
        tq = [r[1] * Fb[2] - r[2] * Fb[1], r[2] * Fb[0] - r[0] * Fb[2], r[0] * Fb[1] - r[1] * Fb[0]]
        return F, tq

    # -- the joint right-hand side ----------------------------------------------------------
    def rhs(self, t: float, x, m_p: float, out: dict | None = None):
        v, gn, sw, sc, env = self.veh, self.gn, self.sw, self.sc, self.env
        p = x[:NPLANT]
        c = x[NPLANT:]
        if self.meas is not None:
            xm = self.meas  # the held (delayed or sampled) measurement
        elif self.bias_vec is not None:
            # no latency, no sample-and-hold: the bias is an offset on each stage's true state
            xm = [p[i] + self.bias_vec[i] for i in range(NPLANT)]
        else:
            xm = p
        x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, x12 = xm
        q = self.q
        cdot = [0.0] * self.nc

        # 1. references
        if env.traj is not None:
            zr_, psi_r, xr_, yr_ = env.traj.refs(t)
        elif sc.position:
            zr_, psi_r, xr_, yr_ = R.refs_s2(t)
        else:
            zr_, phi_r, th_r, psi_r = R.refs_s1(t)

        # 2. altitude (pmabc_ref.py)
        cphi, sphi = math.cos(x7), math.sin(x7)
        cth, sth = math.cos(x9), math.sin(x9)
        cpsi, spsi = math.cos(x11), math.sin(x11)
        dz = cth * cphi
        zd, zdd, zddd = zr_
        z7 = x5 - zd
        a4 = -gn.c_z1 * z7 + zdd
        z8 = x6 - a4
        a4dot = -gn.c_z1 * (x6 - zdd) + zddd
        bz = c[BZ]
        u_o = -z7 + (v.m_o / dz) * (v.g + a4dot) - gn.c_z2 * z8
        u_p = -z7 + bz * (v.g + a4dot - gn.c_z2 * z8)
        u1 = u_o + u_p

        # 3. position loop (44)
        if sc.position:
            xd, xdd, xddd = xr_
            yd, ydd, yddd = yr_
            z9 = x1 - xd
            a5 = -gn.c_x1 * z9 + xdd
            z10 = x2 - a5
            a5dot = -gn.c_x1 * (x2 - xdd) + xddd
            z11 = x3 - yd
            a6 = -gn.c_y1 * z11 + ydd
            z12 = x4 - a6
            a6dot = -gn.c_y1 * (x4 - ydd) + yddd
            m_hat = v.m_o + bz * dz
            beta_hat = m_hat / u1 if u1 != 0.0 else 0.0
            smax = math.sin(gn.tilt_max)
            ux = min(max(-z9 + beta_hat * a5dot - gn.c_x2 * z10, -smax), smax)
            uy = min(max(-z11 + beta_hat * a6dot - gn.c_y2 * z12, -smax), smax)
            s_phi = ux * spsi - uy * cpsi
            phi_c = math.asin(min(max(s_phi, -1.0), 1.0))
            cpc = math.cos(phi_c)
            s_th = (ux * cpsi + uy * spsi) / cpc
            th_c = math.asin(min(max(s_th, -1.0), 1.0))
            wn, ze = gn.filter_wn, gn.filter_zeta
            fr, frd, ftr, ftrd = c[FLT], c[FLT + 1], c[FLT + 2], c[FLT + 3]
            frdd = wn * wn * (phi_c - fr) - 2.0 * ze * wn * frd
            ftrdd = wn * wn * (th_c - ftr) - 2.0 * ze * wn * ftrd
            cdot[FLT], cdot[FLT + 1], cdot[FLT + 2], cdot[FLT + 3] = frd, frdd, ftrd, ftrdd
            phi_r = (fr, frd, frdd)
            th_r = (ftr, ftrd, ftrdd)

        # 4. yaw
        bpsi = c[BY]
        u4, zr_psi, yp_psi = R.channel_law(x11, x12, *psi_r, gn.yaw["c1"], gn.yaw["c2"], bpsi,
                                           [x8 * x10], c[RHO + 2], 0.0, q)

        # 5. the controller's Ω_Φ: from (U₁, U₄) (spec §1.5 gap 4), or under
        #    omega_phi_eval = "measured" Ω₁ − Ω₂ + Ω₃ − Ω₄ of the rotor states (errata N7)
        dsign = -1.0 if env.omega_phi_def == "bouabdallah" else 1.0
        if self.rot is not None:
            om_rot = dsign * (c[self.rot] - c[self.rot + 1] + c[self.rot + 2] - c[self.rot + 3])
        if env.omega_phi_eval == "measured" and self.rot is not None:
            om = om_rot
        else:
            om = dsign * R.omega_phi_from_u1u4(v, u1, u4)

        # 6. roll, pitch
        bphi = c[BR]
        u2, zr_phi, yp_phi = R.channel_law(x7, x8, *phi_r, gn.roll["c1"], gn.roll["c2"], bphi,
                                           [x10 * x12, -om * x10], c[RHO], c[CHI], q)
        bth = c[BP]
        u3, zr_th, yp_th = R.channel_law(x9, x10, *th_r, gn.pitch["c1"], gn.pitch["c2"], bth,
                                         [x8 * x12, self.gyro_sign * om * x8], c[RHO + 1],
                                         c[CHI + 1], q)

        # 7. actuator. Under sample-and-hold the plant gets the held command.
        cmd = (u1, u2, u3, u4)
        if self.cmd_hold is not None:
            u1, u2, u3, u4 = self.cmd_hold
        saturated = False
        om_plant = dsign * R.omega_phi_from_u1u4(v, u1, u4) if self.cmd_hold is not None else om
        if env.actuator == "rotor_limited":
            w2, saturated = allocate(v, env, u1, u2, u3, u4)
            u1, u2, u3, u4 = forward_mix(v, w2, env.efficiency)
        elif env.actuator == "rotor_dynamics":
            w2, saturated = allocate(v, env, u1, u2, u3, u4)
            for i in range(4):
                cdot[self.rot + i] = (math.sqrt(w2[i]) - c[self.rot + i]) / env.tau_m[i]
            ws = [c[self.rot + i] ** 2 for i in range(4)]
            u1, u2, u3, u4 = forward_mix(v, ws, env.efficiency)
            om_plant = om_rot
        elif env.efficiency != (1.0, 1.0, 1.0, 1.0):
            raise ValueError("efficiency needs rotor_limited or rotor_dynamics")

        # 8. plant (true state)
        y1, y2, y3, y4, y5, y6, y7, y8, y9, y10, y11, y12 = p
        pc, ps = math.cos(y7), math.sin(y7)
        tc, ts = math.cos(y9), math.sin(y9)
        qc, qs = math.cos(y11), math.sin(y11)
        m = v.m_o + m_p
        rho = sc.dist_amp * math.sin(sc.dist_omega * t)
        d_phi, d_th = R.recoil(v, sc, t)
        if env.wind:
            F, tq = self.wind_force_torque(p)
        else:
            F, tq = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        pd = [0.0] * NPLANT
        pd[0] = y2
        pd[1] = (u1 / m) * (ts * pc * qc + ps * qs) + F[0] / m
        pd[2] = y4
        pd[3] = (u1 / m) * (ts * pc * qs - ps * qc) + F[1] / m
        pd[4] = y6
        pd[5] = (u1 / m) * tc * pc - v.g + F[2] / m
        pd[6] = y8
        pd[7] = v.a1 * y10 * y12 - v.a2 * om_plant * y10 + u2 / v.ix + rho - d_phi + tq[0] / v.ix
        pd[8] = y10
        pd[9] = v.a3 * y8 * y12 + v.a4 * om_plant * y8 + u3 / v.iy + rho - d_th + tq[1] / v.iy
        pd[10] = y12
        pd[11] = v.a5 * y8 * y10 + u4 / v.iz + rho + tq[2] / v.iz

        # 9. DI accelerations: the oracle reads the plant's (true) accelerations
        if self.dd is None:
            acc = (pd[7], pd[9], pd[11])
        else:
            tf = sw.tau_f
            acc = tuple((xr - c[self.dd + i]) / tf for i, xr in enumerate((x8, x10, x12)))
            for i in range(3):
                cdot[self.dd + i] = acc[i]
        # 10. adaptive derivatives (pmabc_ref.py)
        r_phi = R.adapt_channel(sw, gn.roll, bphi, self.sign_phi, zr_phi, yp_phi, True,
                                acc[0] - phi_r[2], x8 - phi_r[1], self.bm_phi)
        r_th = R.adapt_channel(sw, gn.pitch, bth, self.sign_theta, zr_th, yp_th, True,
                               acc[1] - th_r[2], x10 - th_r[1], self.bm_theta)
        r_psi = R.adapt_channel(sw, gn.yaw, bpsi, self.sign_psi, zr_psi, yp_psi, False,
                                acc[2] - psi_r[2], x12 - psi_r[1], self.bm_psi)
        cdot[0:3] = r_phi
        cdot[3:6] = r_th
        cdot[6:8] = r_psi
        cdot[RHO], cdot[CHI] = R.dist_rates(sw, gn.roll["g_rho"], gn.roll["g_chi"], zr_phi, q,
                                            self.beta_phi[0], bphi[0])
        cdot[RHO + 1], cdot[CHI + 1] = R.dist_rates(sw, gn.pitch["g_rho"], gn.pitch["g_chi"],
                                                    zr_th, q, self.beta_theta[0], bth[0])
        cdot[RHO + 2], _ = R.dist_rates(sw, gn.yaw["g_rho"], 0.0, zr_psi, q, self.beta_psi[0],
                                        bpsi[0])
        # altitude update (42) [C]; the oracle acceleration z̈ is the plant's
        dzi = gn.kd_z1 * abs(pd[5] - zddd) + gn.ki_z1 * abs(x6 - zdd)
        if sw.mass_sign == "oracle":
            s_z = sgn(m_p / dz - bz)
        else:
            s_z = sgn(bz)
        reg = v.g + a4dot
        if sw.mass_di == "off":
            rz = gn.gamma_z1 * (-z8 * reg)
        elif sw.mass_di == "lyapunov":
            rz = gn.gamma_z1 * (-z8 * reg + s_z * dzi)
        elif sw.mass_di == "paper":
            rz = -gn.gamma_z1 * z8 * (reg - s_z * dzi)
        else:
            raise ValueError(sw.mass_di)
        if self.mf is not None:
            tm = sw.tau_m
            yf, wz = c[self.mf], c[self.mf + 1]
            phi_f = (x6 - wz) / tm + v.g
            eps_pred = (v.m_o + bz * dz) * phi_f - yf
            rz -= gn.gamma_z1 * sw.kappa * phi_f * eps_pred
            cdot[self.mf] = (cmd[0] * dz - yf) / tm
            cdot[self.mf + 1] = (x6 - wz) / tm
        cdot[BZ] = R.project_mass(sw, bz, rz)
        if saturated and sw.freeze_on_saturation:
            for i in range(BZ + 1):
                cdot[i] = 0.0
        if out is not None:
            out.update(u1_applied=u1, u2_applied=u2, u3_applied=u3, u4_applied=u4)
            lu = self.cmd_hold if self.cmd_hold is not None else cmd
            out.update(u1=lu[0], u2=lu[1], u3=lu[2], u4=lu[3], omega_phi=om, d_phi=d_phi,
                       d_theta=d_th, z_d=zd, phi_d=phi_r[0], theta_d=th_r[0], psi_d=psi_r[0],
                       x_d=xr_[0] if sc.position else 0.0, y_d=yr_[0] if sc.position else 0.0,
                       command=cmd)
            if self.rot is not None:
                out.update({f"omega{i + 1}": c[self.rot + i] for i in range(4)})
        return pd + cdot

    def initial_state(self):
        x = super().initial_state()
        for i, name in enumerate(PLANT_NAMES):
            x[i] = float(self.env.initial.get(name, 0.0))
        # the filter states that start "at the initial value" of what they filter (â(0) = 0:
        # the dirty derivatives' w at the measured rates; the composite law's w at the measured
        # ż), which differs from the true initial state only by a sensor bias
        y0 = self.sample(x)
        if self.dd is not None:
            for i, j in enumerate((7, 9, 11)):
                x[NPLANT + self.dd + i] = y0[j]
        if self.mf is not None:
            x[NPLANT + self.mf + 1] = y0[5]
        if self.rot is not None:
            # the hover speed of (m_o + payload_initial)·g
            wh = math.sqrt((self.veh.m_o + self.sc.payload_initial) * self.veh.g / (4 * self.veh.k))
            for i in range(4):
                x[NPLANT + self.rot + i] = wh
        return x

    def run(self, combine=None):
        """RK4 as pmabc_ref.ClosedLoop.run, with the per-step environment: the wind held over
        the step, the sensors' held measurement, the sample-and-hold command."""
        combine = combine or self.rk4_combine
        sc, env = self.sc, self.env
        dt = sc.dt
        n = int(round(sc.duration / dt))
        x = self.initial_state()
        rows = []
        samples = []  # the measurements y_j (true plant states, no noise)
        M = env.rate_steps
        for k in range(n + 1):
            t = k * dt
            m_p = self.payload_at_step(k)
            if env.wind:
                self.w_hold = self.wind_at(t)
            if M is None:
                if env.latency > 0:
                    samples.append(self.sample(x))
                    self.meas = samples[max(0, len(samples) - 1 - env.latency)]
            elif k % M == 0:
                samples.append(self.sample(x))
                self.meas = samples[max(0, len(samples) - 1 - env.latency)]
                self.cmd_hold = None
                o = {}
                self.rhs(t, x, m_p, o)
                self.cmd_hold = o["command"]
            if k % sc.log_every == 0:
                out = {}
                self.rhs(t, x, m_p, out)
                rows.append(self.log_row(t, x, m_p, out))
            if k == n:
                break
            x = self.after_step(self.rk4_step(t, x, m_p, dt, combine))
            if not all(math.isfinite(v) for v in x):
                print(f"non-finite state at t = {t + dt}", file=sys.stderr)
                break
        return rows

    def sample(self, x):
        """y = x + b (no noise)."""
        if self.bias_vec is None:
            return list(x[:NPLANT])
        return [x[i] + self.bias_vec[i] for i in range(NPLANT)]

    def log_row(self, t, x, m_p, out):
        row = super().log_row(t, x, m_p, out)
        if self.rot is not None:
            row.update({f"omega{i}": out[f"omega{i}"] for i in range(1, 5)})
        if self.sc.position:
            row.update(x_ref=out["x_d"], y_ref=out["y_d"])
        return row


# ---------------------------------------------------------------------------------------------
# Cases: (Scenario keywords, preset, Env keywords). Each golden case has a pmabc scenario file
# crates/pmabc-sim/tests/golden/<name>.toml with the same settings.
# ---------------------------------------------------------------------------------------------

PLAUSIBLE_K = dict(k=1.4865e-5, omega_max=908.0)  # spec §1.6 ParamSet::PlausibleK
S3 = dict(R.SHORT, recoil_severity=0.1)
# S2's disturbances and position moves cut to 1 s, the payload picked up at 0.7 s
S2_1S = dict(duration=1.0, payload=[(0.7, 1.0)], log_every=50)

# S2 without the recoil, 1 s: the rotor-dynamics cases (with the recoil, or with S1's attitude
# sines, whose rate references jump at t = 0, the lagging rotors saturate and the loop amplifies
# round-off by ~1e10 within 0.1 s; README)
S2_CALM = dict(S2_1S, position=True, recoil_severity=0.0)

CASES = {
    "s2_rotor_dynamics": (S2_CALM, "corrected", dict(actuator="rotor_dynamics")),
    "s2_rotor_dynamics_measured": (S2_CALM, "corrected", dict(
        actuator="rotor_dynamics", allocation="thrust_priority", tau_m=(0.02, 0.02, 0.03, 0.02),
        efficiency=(1.0, 1.0, 1.0, 0.8), omega_phi_eval="measured"),
        dict(PLAUSIBLE_K, omega_max=700.0)),
    "s2_efficiency": (S2_CALM, "corrected", dict(actuator="rotor_limited",
                                                 efficiency=(1.0, 1.0, 1.0, 0.8)), PLAUSIBLE_K),
    "s2_wind": (dict(S2_1S, position=True), "corrected", dict(
        wind=True, mean=(1.0, -0.5, 0.0), sine=((0.5, 0.3, 0.2), 5.0, 0.3),
        gusts=[(0.3, 0.4, (1.5, 0.0, -0.5))], drag=(0.3, 0.3, 0.5), r_cp=(0.01, -0.02, 0.05))),
    "traj_quintic": (S2_1S, "abc", dict(traj=Trajectory(
        Quintic3([0.0, 0.0, 0.0], [0.2, -0.15, 0.6], 0.1, 0.8)))),
    "traj_circle": (S2_1S, "abc", dict(traj=Trajectory(
        Circle([0.0, -0.5, 0.5], 0.5, 2.0, phase=0.5 * math.pi, clockwise=True, ramp=0.5),
        yaw="velocity"), initial=dict(z=0.5))),
    "traj_figure_eight": (S2_1S, "abc", dict(traj=Trajectory(
        Figure8([0.0, 0.0, 0.3], 0.3, 0.2, 4.0, ramp=0.5), yaw="velocity"),
        initial=dict(z=0.3, psi=math.atan2(0.2, 0.3)))),
    # 2 s, long enough to reach the unwrapped branch of the heading (cos Θ < 0 < cos 2Θ,
    # Θ > 3π/4) at 1.75 s
    "traj_figure_eight_2s": (dict(S2_1S, duration=2.0), "abc", dict(traj=Trajectory(
        Figure8([0.0, 0.0, 0.3], 0.2, 0.3, 4.0, ramp=0.5), yaw="velocity"),
        initial=dict(z=0.3, psi=math.atan2(0.3, 0.2)))),
    "traj_min_jerk": (S2_1S, "abc", dict(traj=Trajectory(MinJerk(
        [[0.0, 0.0, 0.0], [0.08, 0.05, 0.2], [0.15, -0.03, 0.4], [0.05, -0.1, 0.5]],
        [0.05, 0.35, 0.65, 0.95])))),
    "s1_latency": (R.SHORT, "corrected", dict(latency=2)),
    "s1_rate": (R.SHORT, "corrected", dict(rate_steps=5)),
    "s1_rate_latency": (R.SHORT, "corrected", dict(rate_steps=5, latency=1)),
    "s1_rate_practical": (R.SHORT, "practical", dict(rate_steps=5)),
    "s1_bias_practical": (R.SHORT, "practical", dict(bias=dict(position=0.01, attitude=0.002))),
    "s1_bias_latency_practical": (R.SHORT, "practical", dict(latency=2, bias=dict(
        position=0.01, velocity=-0.02, attitude=0.002, rate=-0.005))),
    "s2_rotor_dynamics_rate": (dict(S2_CALM, payload_initial=0.5), "corrected", dict(
        actuator="rotor_dynamics", omega_phi_eval="measured", rate_steps=5)),
    "s2_rotor_dynamics_latency": (S2_CALM, "corrected", dict(
        actuator="rotor_dynamics", omega_phi_eval="measured", latency=3)),
    "s2_wind_quadratic": (dict(S2_1S, position=True), "corrected", dict(
        wind=True, mean=(1.0, -0.5, 0.0), sine=((0.5, 0.3, 0.2), 5.0, 0.3),
        gusts=[(0.3, 0.4, (1.5, 0.0, -0.5))], drag=(0.2, 0.3, 0.4), drag_kind="quadratic",
        r_cp=(0.01, -0.02, 0.05))),
    "s2_rotor_dynamics_bouabdallah": (S2_CALM, "corrected", dict(
        actuator="rotor_dynamics", omega_phi_def="bouabdallah", omega_phi_eval="measured")),
    "traj_steps": (S2_1S, "abc", dict(traj=Trajectory(Steps(
        [(0.0, [0.0, 0.0, 0.0]), (0.2, [0.05, 0.0, 0.1]), (0.6, [0.05, -0.05, 0.2])])))),
    "s2_rotor_dynamics_practical": (S2_CALM, "practical", dict(
        actuator="rotor_dynamics", allocation="thrust_priority", tau_m=(0.02, 0.02, 0.03, 0.02),
        efficiency=(1.0, 1.0, 1.0, 0.8), omega_phi_eval="measured"),
        dict(PLAUSIBLE_K, omega_max=700.0)),
}

# Not golden: the closed loop itself amplifies round-off ~1e10 in 0.1 s (README)
EXTRA = {
    "s3_rotor_dynamics": (S3, "corrected", dict(actuator="rotor_dynamics")),
    "s3_efficiency": (S3, "corrected", dict(actuator="rotor_limited",
                                            efficiency=(1.0, 1.0, 1.0, 0.8))),
}

ENV_COLUMNS = {
    "rotor": [f"u{i}_applied" for i in range(1, 5)],
    "rotor_dynamics": [f"u{i}_applied" for i in range(1, 5)] + [f"omega{i}" for i in range(1, 5)],
    "position": ["x_ref", "y_ref"],
}


def make(case, cases=None):
    kw, pre, ekw, *vkw = (cases or (CASES | EXTRA))[case]
    env = Env(**ekw)
    veh = R.Vehicle(**vkw[0]) if vkw else None
    return EnvClosedLoop(R.Scenario(**kw), R.preset(pre), env, veh)


def golden_columns(cl):
    cols = list(R.GOLDEN_COLUMNS)
    if cl.env.actuator == "rotor_dynamics":
        cols += ENV_COLUMNS["rotor_dynamics"]
    elif cl.env.actuator == "rotor_limited":
        cols += ENV_COLUMNS["rotor"]
    if cl.sc.position:
        cols += ENV_COLUMNS["position"]
    return cols


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=sorted(CASES) + sorted(EXTRA), required=True)
    ap.add_argument("--log-every", type=int, help="log interval [steps] (default: the case's)")
    ap.add_argument("--golden", action="store_true", help="golden file (#max line, columns)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    cl = make(a.case)
    if a.log_every:
        cl.sc.log_every = a.log_every
    if not a.golden:
        R.write_csv(a.out, cl.run())
        return
    R.write_golden(a.out, cl.sc, cl.run, golden_columns(cl), [
        f"golden data of case {a.case} (preset {(CASES | EXTRA)[a.case][1]}), written by "
        "tools/reference/pmabc_ref_env.py",
        "(an independent implementation written from the spec and docs; regenerate with "
        "tools/reference/make_golden.sh)",
    ])


if __name__ == "__main__":
    main()
