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

The closed-loop right-hand side is pmabc_ref.ClosedLoop.rhs (one function for every
closed loop of the reference): EnvClosedLoop overrides only its hooks, what the controller sees
(`measurement`: the held, delayed or biased state), the references (`law_references`: a
trajectory), the controller's Ω_Φ (`law_omega_phi`), the actuator (`actuate`: sample-and-hold,
allocation, efficiencies, rotor lags) and the wind (`external_wrench`); the plant integrates
the true state. The controller formulas are pmabc_ref.py's (the presets `corrected`, `abc` and
`practical` are exercised here). Readings, cases, measured agreement and the disagreements E1,
E2 are in README.md ("Environment pass").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

import pmabc_ref as R
from pmabc_ref import NPLANT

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

    # -- the hooks of pmabc_ref.ClosedLoop.rhs (its one right-hand side) -----------------------
    def measurement(self, p):
        """The held (delayed or sampled) measurement, or with a bias alone the stage's true
        state plus the bias (no latency, no sample-and-hold), else the true state."""
        if self.meas is not None:
            return self.meas
        if self.bias_vec is not None:
            return [p[i] + self.bias_vec[i] for i in range(NPLANT)]
        return p

    def law_references(self, t):
        """A trajectory's (z, ψ, x, y) references (the position loop flies it), else S1's / S2's."""
        if self.env.traj is not None:
            zr_, psi_r, xr_, yr_ = self.env.traj.refs(t)
            return zr_, None, None, psi_r, xr_, yr_
        return super().law_references(t)

    def dsign(self):
        """+1 for Ω_Φ = Ω₁ − Ω₂ + Ω₃ − Ω₄, −1 for Bouabdallah's Ω₂ + Ω₄ − Ω₁ − Ω₃."""
        return -1.0 if self.env.omega_phi_def == "bouabdallah" else 1.0

    def rotor_omega_phi(self, c):
        """Ω_Φ of the rotor states (rotor_dynamics)."""
        r = self.rot
        return self.dsign() * (c[r] - c[r + 1] + c[r + 2] - c[r + 3])

    def law_omega_phi(self, u1, u4, c):
        """The controller's Ω_Φ: from (U₁, U₄) (spec §1.5 gap 4), or under omega_phi_eval =
        "measured" Ω₁ − Ω₂ + Ω₃ − Ω₄ of the rotor states (errata N7)."""
        if self.env.omega_phi_eval == "measured" and self.rot is not None:
            return self.rotor_omega_phi(c)
        return self.dsign() * R.omega_phi_from_u1u4(self.veh, u1, u4)

    def actuate(self, cmd, om, c, cdot):
        """The actuator. Under sample-and-hold the plant gets the held command (and Ω_Φ of
        it); rotor_limited: the allocation, then the forward mixer with the efficiencies;
        rotor_dynamics: each rotor's first-order lag towards its allocated speed, the plant's
        U and Ω_Φ from the rotor states."""
        v, env = self.veh, self.env
        u1, u2, u3, u4 = cmd if self.cmd_hold is None else self.cmd_hold
        saturated = False
        om_plant = (self.dsign() * R.omega_phi_from_u1u4(v, u1, u4)
                    if self.cmd_hold is not None else om)
        if env.actuator == "rotor_limited":
            w2, saturated = allocate(v, env, u1, u2, u3, u4)
            u1, u2, u3, u4 = forward_mix(v, w2, env.efficiency)
        elif env.actuator == "rotor_dynamics":
            w2, saturated = allocate(v, env, u1, u2, u3, u4)
            for i in range(4):
                cdot[self.rot + i] = (math.sqrt(w2[i]) - c[self.rot + i]) / env.tau_m[i]
            ws = [c[self.rot + i] ** 2 for i in range(4)]
            u1, u2, u3, u4 = forward_mix(v, ws, env.efficiency)
            om_plant = self.rotor_omega_phi(c)
        elif env.efficiency != (1.0, 1.0, 1.0, 1.0):
            raise ValueError("efficiency needs rotor_limited or rotor_dynamics")
        return (u1, u2, u3, u4), om_plant, saturated

    def external_wrench(self, t, p):
        """The wind's drag force and its torque about the centre of mass (wind.rs docs), and
        the scenario's injections (pmabc_ref.py)."""
        inj = super().external_wrench(t, p)
        if not self.env.wind:
            return inj
        F, tq = self.wind_force_torque(p)
        if inj is None:
            return F, tq
        return ([F[i] + inj[0][i] for i in range(3)], [tq[i] + inj[1][i] for i in range(3)])

    def report(self, out, law, applied, d_phi, d_th, c):
        """The logged command is the held one under sample-and-hold; the rotor speeds."""
        super().report(out, law, applied, d_phi, d_th, c)
        if self.cmd_hold is not None:
            # Ω_Φ of the held command too (the law's at the sample, from (U₁, U₄) or from
            # the measured rotor speeds), not that of the law evaluation made for the log
            # between two samples, which the controller never makes (golden15's disagreement
            # D1; it showed only where a controller period does not divide the 1 ms log grid)
            h = self.cmd_hold
            out.update(u1=h[0], u2=h[1], u3=h[2], u4=h[3], omega_phi=self.om_hold)
        if self.rot is not None:
            out.update({f"omega{i + 1}": c[self.rot + i] for i in range(4)})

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

    def before_step(self, k, t, x, m_p):
        """The per-step environment of pmabc_ref.ClosedLoop.run: the wind sampled at t_k and
        held over the step, the sensors' held measurement (y_j = the true plant state at the
        sample steps, no noise; the one `latency` samples back) and the sample-and-hold
        command (the law's command at each sample step)."""
        super().before_step(k, t, x, m_p)
        env = self.env
        if k == 0:
            self.samples, self.meas, self.cmd_hold = [], None, None
        if env.wind:
            self.w_hold = self.wind_at(t)
        M = env.rate_steps
        if M is None:
            if env.latency > 0:
                self.samples.append(self.sample(x))
                self.meas = self.samples[max(0, len(self.samples) - 1 - env.latency)]
        elif k % M == 0:
            self.samples.append(self.sample(x))
            self.meas = self.samples[max(0, len(self.samples) - 1 - env.latency)]
            self.cmd_hold = None
            o = {}
            self.rhs(t, x, m_p, o)
            self.cmd_hold, self.om_hold = o["command"], o["omega_phi"]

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
    R.case_main(argv, __doc__, sorted(CASES) + sorted(EXTRA), make, golden_columns, lambda c: [
        f"golden data of case {c} (preset {(CASES | EXTRA)[c][1]}), written by "
        "tools/reference/pmabc_ref_env.py",
        "(an independent implementation written from the spec and docs; regenerate with "
        "tools/reference/make_golden.sh)",
    ])


if __name__ == "__main__":
    main()
