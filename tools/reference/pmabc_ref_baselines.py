#!/usr/bin/env python3
"""Independent reference, part 3: the PID and SE(3) baseline controllers.

Written ONLY from docs/scenarios.md ("[controller]": `kind = "pid"` / `"se3"`), the README's
"Beyond the paper" section, `pmabc scenario print S6 --controller pid|se3 --explicit` (every
gain) and the DOC COMMENTS (`//!`, `///` lines, never the code bodies) of
crates/pmabc-core/src/control/{pid,se3}.rs, which cite PX4's multicopter cascade and
T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on SE(3)",
IEEE CDC 2010 ("Lee (n)"). No Rust code body was read while it was written.

The plant, the references (S2's, or a trajectory of pmabc_ref_env.py), the disturbances, the
payload events and the fixed-step RK4 with the controller evaluated at every stage are those of
pmabc_ref.py / pmabc_ref_env.py (imported, unchanged); only the control law is new:

PID (pid.rs module docs; PX4 PositionControl / AttitudeControl / RateControl):
  1. v_sp = K_p (p_d − p) + ṗ_d;
  2. e_v = v_sp − v, a_sp = K_v e_v + K_i ∫e_v + p̈_d; the state ∫e_v has rate e_v
     (horizontally e_v − (a_xy − a_xy,sat)(2/K_v), PX4's tracking anti-windup with a_xy,sat
     the acceleration m_o⁻¹F_xy the limited force produces (PX4's acc_sp_xy_produced); vertically 0
     while F_z is saturated and e_v pushes further into the saturation), its contribution
     K_i∫e_v limited to ±acc_xy_max (x, y) and ±g (z) (golden10: the state ∫e_v limited to
     ±acc_xy_max/K_i,xy and ±g/K_i,z, stopped there, clamped after every step;
     READINGS["vel_int"]);
  3. a_xy limited to acc_xy_max (its norm); F_z = m_o(g + a_z) saturated to [thrust_min,
     thrust_max]; F_xy = m_o a_xy limited to F_z tan θ_max and to √(F_max² − F_z²);
     U₁ = |F|, d = F/|F|, d₁ = d_xC_ψ + d_yS_ψ, d₂ = d_xS_ψ − d_yC_ψ, d₃ = d_z (measured ψ),
     φ_sp = asin d₂, θ_sp = atan2(d₁, d₃);
  4. ω_sp = K_att (η_sp − η) + η̇_d (yaw error wrapped to (−π, π]), limited to ±rate_max;
     η̇_d = (0, 0, ψ̇_d) with position references (the set-points φ_sp, θ_sp have no rate);
  5. U_{2,3,4} = I (K_ω e_ω + K_ωi ∫e_ω − K_ωd ω̇_f), e_ω = ω_sp − ω, d/dt ∫e_ω =
     max(0, 1 − (e_ω/400°/s)²)·e_ω (PX4's i-factor); the state ∫e_ω limited to
     ±rate_int_lim/K_ωi (stopped there, clamped after every step; READINGS["rate_int"]); ω̇_f = (ω − w)/τ_d, ẇ = ω̇_f, w(0) = ω(0).
SE(3) (se3.rs module docs, z-up): e_x = x − x_d, e_v = v − ẋ_d,
  A = −m_o k_x e_x − m_o k_v e_v + m_o g e₃ + m_o ẍ_d, b₃d = A/‖A‖ (e₃ if ‖A‖ < 0.01 m_o g),
  φ_c = asin d₂, θ_c = atan2(d₁, b₃d,z) with d₁, d₂ at the heading ψ_d; φ_c, θ_c through the
  command filter r̈ = ω_n²(c − r) − 2ζω_n ṙ (starting at rest at 0), R_d = R(φ_d, θ_d, ψ_d) of
  the filtered angles and the yaw reference, Ω_d = (φ̇_d, θ̇_d, ψ̇_d), Ω̇_d likewise;
  f = A·Re₃ (R = R_z(ψ)R_y(θ)R_x(φ) of the measured angles), e_R = ½ vee(R_dᵀR − RᵀR_d),
  e_Ω = Ω − RᵀR_dΩ_d, M = −J k_R e_R − J k_Ω e_Ω + Ω × JΩ − J(Ω̂RᵀR_dΩ_d − RᵀR_dΩ̇_d)
  with Ω = (φ̇, θ̇, ψ̇), J = diag(I_x, I_y, I_z), (U₂, U₃, U₄) = M.
Both: Ω_Φ from (U₁, U₄) by the controller's mixer (spec §1.5 gap 4), as PMABC.

    tools/reference/.venv/bin/python tools/reference/pmabc_ref_baselines.py --case NAME \
        --out F.csv [--golden] [--log-every N]
    tools/reference/.venv/bin/python tools/reference/pmabc_ref_baselines.py --drift CASE \
        [READING=VALUE …]    # golden10: the case's own round-off drift, or another reading
"""

from __future__ import annotations

import collections
import math
from dataclasses import dataclass
from types import SimpleNamespace

import pmabc_ref as R
import pmabc_ref_env as E
from pmabc_ref import NPLANT

# ---------------------------------------------------------------------------------------------
# Gains (`pmabc scenario print S6 --controller pid|se3 --explicit`; pid.rs / se3.rs `///` docs)
# ---------------------------------------------------------------------------------------------


@dataclass
class PidGains:
    pos_p_xy: float = 0.95  # [1/s] MPC_XY_P
    pos_p_z: float = 1.0  # [1/s] MPC_Z_P
    vel_p_xy: float = 1.8  # [1/s] MPC_XY_VEL_P_ACC
    vel_i_xy: float = 0.4  # [1/s²] MPC_XY_VEL_I_ACC
    vel_p_z: float = 4.0  # [1/s] MPC_Z_VEL_P_ACC
    vel_i_z: float = 2.0  # [1/s²] MPC_Z_VEL_I_ACC
    acc_xy_max: float = 5.0  # [m/s²] MPC_ACC_HOR_MAX
    tilt_max: float = math.pi / 4.0  # [rad] MPC_TILTMAX_AIR 45°
    thrust_min: float | None = None  # [N] default 0.1·m_o·g
    thrust_max: float | None = None  # [N] default 4kΩ_max²
    att_p: float = 6.5  # [1/s] MC_ROLL_P
    att_p_yaw: float = 2.8  # [1/s] MC_YAW_P
    rate_max: float = math.radians(220.0)  # [rad/s] MC_ROLLRATE_MAX
    rate_max_yaw: float = math.radians(200.0)  # [rad/s] MC_YAWRATE_MAX
    rate_p: float = 26.0  # [1/s] 4·att_p
    rate_i: float = 26.0 * 4.0 / 3.0  # [1/s²] PX4 I/P = 4/3
    rate_d: float = 26.0 * 0.02  # [1] PX4 D/P = 0.02 s
    rate_p_yaw: float = 11.2  # [1/s] 4·att_p_yaw
    rate_i_yaw: float = 11.2 * 0.5  # [1/s²] PX4 I/P = 1/2
    rate_d_yaw: float = 0.0  # [1] MC_YAWRATE_D
    rate_int_lim: float | None = None  # [rad/s²] default 0.3·l·k·Ω_max²/I_x
    tau_d: float = 1.0 / (2.0 * math.pi * 30.0)  # [s] IMU_DGYRO_CUTOFF 30 Hz


@dataclass
class Se3Gains:
    k_x: float = 16.0  # [1/s²] per unit mass (Lee Section IV)
    k_v: float = 5.6  # [1/s] per unit mass
    k_r: float = 8.81 / 0.082  # [1/s²] per unit inertia
    k_omega: float = 2.54 / 0.082  # [1/s] per unit inertia
    filter_wn: float = 50.0  # [rad/s] spec §2.9
    filter_zeta: float = 1.0


I_FACTOR_RATE = math.radians(400.0)  # [rad/s] PX4 RateControl i-factor scale

# Readings (the docs' ones; the others only for the sensitivity experiments of the README):
# the heading of PID's thrust-to-attitude inversion ("measured" ψ, pid.rs step 3) and of
# SE(3)'s R_d ("desired" ψ_d, se3.rs "Desired attitude")
# PID's horizontal acceleration limit ("norm" of a_xy; "per_axis" each component), its
# anti-windup ("tracking" e_v − (a − a_sat)(2/K_v); "none") and the a_sat it reads
# ("produced": the horizontal force after every limit, acc_xy_max, the tilt and the thrust
# left, over m_o, PX4's `acc_sp_xy_produced`; "acc_limit": after acc_xy_max only, the first
# reading, README "Baselines pass", disagreement B1)
# PID's rate-integrator limit (golden9, README "Remaining gaps (golden9)"; the `rate_int_lim`
# doc of pid.rs as amended in golden9, after PX4 RateControl, which constrains the integrator
# state `_rate_int` itself after every update): "state": the state ∫e_ω stops at ±L,
# L = rate_int_lim/K_ωi (its rate 0 where it is at or beyond ±L and the rate points outwards)
# and is clamped into [−L, L] after every RK4 step; the contribution is K_ωi times the stage's
# state as it is (between steps a stage may lie beyond L by a chord). "state_clamped": the
# same, with the contribution of the clamped stage state (golden9's first reading, 2.9e-7 of
# U₂'s scale from pmabc in gap9_pid_rate_int_lim). "contribution": only the contribution
# clamped, the state winds on (the baselines pass's first reading, 7.9e-2 from pmabc).
# PID's velocity-integrator limits (golden10, README "PID velocity-integrator limits
# (golden10)"; the pid.rs docs as amended in golden10, after PX4 PositionControl, which
# constrains its vertical integrator state `_vel_int(2)` to ±g before every use): "state":
# like "rate_int" = "state", ∫e_v stops at ±L, L = acc_xy_max/K_i,xy (x, y) and g/K_i,z (z),
# and is clamped into [−L, L] after every RK4 step, the contribution K_i times the stage's
# state as it is. "state_clamped": the same with the contribution of the clamped stage state
# (the first golden10 version in the attitude-only mode, by an oversight: 6.8e-10 of ż's
# scale from pmabc in gap10_pid_vel_int_lim_z). "contribution": only the contribution
# clamped, the state winds on (the baselines pass's reading, until golden10).
READINGS = dict(pid_heading="measured", se3_heading="desired", acc_limit="norm",
                xy_antiwindup="tracking", xy_sat="produced", ifactor_floor=True,
                rate_int="state")
READINGS["vel_int"] = "state"

# How often (RK stages) each limit of the laws acts: which branches a case exercises
ACTIVE = collections.Counter()

# controller-state slots (this file's own layout)
VEL_INT = 0  # ∫e_v x, y, z [m]
RATE_INT = 3  # ∫e_ω φ̇, θ̇, ψ̇ [rad]
RATE_FILT = 6  # low-pass w of φ̇, θ̇, ψ̇ [rad/s]
N_PID = 9
CMD_PHI = 0  # SE(3) command filter φ, φ̇
CMD_THETA = 2  # θ, θ̇
N_SE3 = 4


def wrap_pi(a):
    """Wrap to (−π, π]."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def clamp(v, lo, hi):
    return min(max(v, lo), hi)


rot_zyx = E.rot_zyx  # R = R_z(ψ)R_y(θ)R_x(φ), body to inertial (rows)


def mat_tmul(a, b):
    """AᵀB."""
    return [[sum(a[k][i] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def mat_vec(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


# ---------------------------------------------------------------------------------------------
# The closed loop with a baseline law
# ---------------------------------------------------------------------------------------------


class BaselineClosedLoop(E.EnvClosedLoop):
    """pmabc_ref_env's closed loop (ideal actuators, no sensors) with PID or SE(3)."""

    def __init__(self, sc: R.Scenario, env: E.Env, law: str, veh=None):
        super().__init__(sc, R.preset("abc"), env, veh)
        self.law = law
        v = self.veh
        if law == "pid":
            g = PidGains()
            if g.thrust_min is None:
                g.thrust_min = 0.1 * v.m_o * v.g
            if g.thrust_max is None:
                g.thrust_max = 4.0 * v.k * v.omega_max ** 2
            if g.rate_int_lim is None:
                g.rate_int_lim = 0.3 * v.l * v.k * v.omega_max ** 2 / v.ix
            self.pg = g
            self.nc = N_PID
        elif law == "se3":
            self.sg = Se3Gains()
            self.nc = N_SE3
        else:
            raise ValueError(law)
        if env.actuator == "rotor_dynamics":
            # golden9: the rotor speeds Ω₁ … Ω₄ after the law's own slots (EnvClosedLoop's
            # `rot` pointed after PMABC's, which the baseline does not have)
            self.rot = self.nc
            self.nc += 4

    # -- references ------------------------------------------------------------------------
    def references(self, t):
        """(z, ψ, x, y) references, each (value, rate, acceleration)."""
        if self.env.traj is not None:
            return self.env.traj.refs(t)
        zr_, psi_r, xr_, yr_ = R.refs_s2(t)
        return zr_[:3], psi_r, xr_[:3], yr_[:3]

    def attitude_mode(self):
        """No position references (S0/S1): the attitude references are flown directly."""
        return self.env.traj is None and not self.sc.position

    # -- PID ---------------------------------------------------------------------------------
    def pid(self, t, xm, c, cdot, out):
        if self.attitude_mode():
            return self.pid_attitude(t, xm, c, cdot, out)
        v, g = self.veh, self.pg
        zr_, psi_r, xr_, yr_ = self.references(t)
        pos = (xm[0], xm[2], xm[4])
        vel = (xm[1], xm[3], xm[5])
        refs = (xr_, yr_, zr_)
        kp = (g.pos_p_xy, g.pos_p_xy, g.pos_p_z)
        kv = (g.vel_p_xy, g.vel_p_xy, g.vel_p_z)
        ki = (g.vel_i_xy, g.vel_i_xy, g.vel_i_z)
        ilim = (g.acc_xy_max, g.acc_xy_max, v.g)
        ev, a = [0.0] * 3, [0.0] * 3
        for i in range(3):
            vsp = kp[i] * (refs[i][0] - pos[i]) + refs[i][1]
            ev[i] = vsp - vel[i]
            icon = clamp(ki[i] * c[VEL_INT + i], -ilim[i], ilim[i])
            if READINGS["vel_int"] == "state":
                icon = ki[i] * c[VEL_INT + i]  # golden10: the stage's state as it is
            elif READINGS["vel_int"] == "state_clamped":
                lim_i = self.vel_int_limits()[i]
                icon = ki[i] * clamp(c[VEL_INT + i], -lim_i, lim_i)
            ACTIVE["vel_int_lim"] += abs(ki[i] * c[VEL_INT + i]) > ilim[i]
            a[i] = kv[i] * ev[i] + icon + refs[i][2]
        # 3. horizontal acceleration limit (norm), vertical thrust first
        axy = math.hypot(a[0], a[1])
        sat_xy = 1.0 if axy <= g.acc_xy_max else g.acc_xy_max / axy
        ACTIVE["acc_xy_max"] += axy > g.acc_xy_max
        ax, ay = a[0] * sat_xy, a[1] * sat_xy
        if READINGS["acc_limit"] == "per_axis":
            ax, ay = clamp(a[0], -g.acc_xy_max, g.acc_xy_max), clamp(a[1], -g.acc_xy_max,
                                                                     g.acc_xy_max)
        fz_raw = v.m_o * (v.g + a[2])
        fz = clamp(fz_raw, g.thrust_min, g.thrust_max)
        ACTIVE["thrust range"] += fz != fz_raw
        fx, fy = v.m_o * ax, v.m_o * ay
        fxy = math.hypot(fx, fy)
        fxy_max = min(fz * math.tan(g.tilt_max), math.sqrt(max(g.thrust_max ** 2 - fz ** 2, 0.0)))
        ACTIVE["tilt / thrust left"] += fxy > fxy_max
        if fxy > fxy_max and fxy > 0.0:
            fx, fy = fx * fxy_max / fxy, fy * fxy_max / fxy
        u1 = math.sqrt(fx * fx + fy * fy + fz * fz)
        dx, dy, dz_ = fx / u1, fy / u1, fz / u1
        hd = xm[10] if READINGS["pid_heading"] == "measured" else psi_r[0]
        cpsi, spsi = math.cos(hd), math.sin(hd)
        d1 = dx * cpsi + dy * spsi
        d2 = dx * spsi - dy * cpsi
        phi_sp = math.asin(clamp(d2, -1.0, 1.0))
        th_sp = math.atan2(d1, dz_)
        # velocity integrators: tracking anti-windup horizontally (a_sat the acceleration the
        # limited force produces, PX4's acc_sp_xy_produced; README disagreement B1), clamping
        # vertically
        axs = (ax, ay)
        if READINGS["xy_sat"] == "produced":
            axs = (fx / v.m_o, fy / v.m_o)
        # PX4 runs the anti-windup only while the set-point exceeds what is produced
        arw = a[0] * a[0] + a[1] * a[1] > axs[0] * axs[0] + axs[1] * axs[1]
        for i in range(2):
            cdot[VEL_INT + i] = ev[i] - (a[i] - axs[i]) * (2.0 / kv[i]) if arw else ev[i]
            if READINGS["xy_antiwindup"] == "none":
                cdot[VEL_INT + i] = ev[i]
        push_out = (fz_raw >= g.thrust_max and ev[2] > 0.0) or \
                   (fz_raw <= g.thrust_min and ev[2] < 0.0)
        cdot[VEL_INT + 2] = 0.0 if push_out else ev[2]
        self.vel_int_stop(c, cdot, range(3))
        # 4. attitude P
        e_att = (phi_sp - xm[6], th_sp - xm[8], wrap_pi(psi_r[0] - xm[10]))
        ff = (0.0, 0.0, psi_r[1])
        u = self.attitude_p(xm, c, cdot, e_att, ff)
        if out is not None:
            out.update(phi_d=phi_sp, theta_d=th_sp, z_d=zr_[0], psi_d=psi_r[0],
                       x_d=xr_[0], y_d=yr_[0])
        return u1, u[0], u[1], u[2]

    def attitude_p(self, xm, c, cdot, e_att, ff):
        """pid.rs step 4, attitude P: rate set-points K·e + feed-forward, limited to the rate
        limits; then the rate PID (step 5)."""
        g = self.pg
        katt = (g.att_p, g.att_p, g.att_p_yaw)
        rmax = (g.rate_max, g.rate_max, g.rate_max_yaw)
        wsp = [clamp(katt[i] * e_att[i] + ff[i], -rmax[i], rmax[i]) for i in range(3)]
        for i, nm in enumerate(("rate_max roll", "rate_max pitch", "rate_max_yaw")):
            ACTIVE[nm] += abs(katt[i] * e_att[i] + ff[i]) > rmax[i]
        return self.rate_pid(xm, c, cdot, wsp)

    def pid_attitude(self, t, xm, c, cdot, out):
        """pid.rs "Without position references": steps 1-3 for z only, the attitude
        set-points the references with their rates as feed-forward, U₁ = F_z/(C_θC_φ)
        saturated to thrust_max (no Δ_z guard here: |φ|, |θ| ≤ 0.51 rad in the cases)."""
        v, g = self.veh, self.pg
        zr_, phi_r, th_r, psi_r = R.refs_s1(t)
        vsp = g.pos_p_z * (zr_[0] - xm[4]) + zr_[1]
        ev = vsp - xm[5]
        icon = clamp(g.vel_i_z * c[VEL_INT + 2], -v.g, v.g)
        if READINGS["vel_int"] == "state":
            icon = g.vel_i_z * c[VEL_INT + 2]  # golden10: the stage's state as it is
        elif READINGS["vel_int"] == "state_clamped":
            lim_z = self.vel_int_limits()[2]
            icon = g.vel_i_z * clamp(c[VEL_INT + 2], -lim_z, lim_z)
        ACTIVE["vel_int_lim"] += abs(g.vel_i_z * c[VEL_INT + 2]) > v.g
        az = g.vel_p_z * ev + icon + zr_[2]
        fz_raw = v.m_o * (v.g + az)
        fz = clamp(fz_raw, g.thrust_min, g.thrust_max)
        ACTIVE["thrust range"] += fz != fz_raw
        push_out = (fz_raw >= g.thrust_max and ev > 0.0) or (fz_raw <= g.thrust_min and ev < 0.0)
        cdot[VEL_INT + 2] = 0.0 if push_out else ev
        self.vel_int_stop(c, cdot, (2,))
        dz = math.cos(xm[8]) * math.cos(xm[6])
        u1 = min(fz / dz, g.thrust_max)
        ACTIVE["U1 > thrust_max"] += fz / dz > g.thrust_max
        e_att = (phi_r[0] - xm[6], th_r[0] - xm[8], wrap_pi(psi_r[0] - xm[10]))
        ff = (phi_r[1], th_r[1], psi_r[1])
        u = self.attitude_p(xm, c, cdot, e_att, ff)
        if out is not None:
            out.update(phi_d=phi_r[0], theta_d=th_r[0], z_d=zr_[0], psi_d=psi_r[0],
                       x_d=0.0, y_d=0.0)
        return u1, u[0], u[1], u[2]

    def vel_int_limits(self):
        """golden10: the velocity integrators' state limits L = acc_xy_max/K_i,xy (x, y) and
        g/K_i,z (z) [m]; 0 for a zero gain (the integrator held at 0, pid.rs docs)."""
        v, g = self.veh, self.pg
        lim = lambda a, k: a / k if k > 0.0 else 0.0  # noqa: E731
        xy = lim(g.acc_xy_max, g.vel_i_xy)
        return (xy, xy, lim(v.g, g.vel_i_z))

    def vel_int_stop(self, c, cdot, axes):
        """golden10 (READINGS["vel_int"] "state", "state_clamped"): ∫e_v stops at ±L while its
        rate (after the anti-windup) points further out (at or beyond the limit, as the rate
        integrators)."""
        if READINGS["vel_int"] == "contribution":
            return
        lims = self.vel_int_limits()
        for i in axes:
            s_i, lim = c[VEL_INT + i], lims[i]
            if (s_i >= lim and cdot[VEL_INT + i] > 0.0) or \
                    (s_i <= -lim and cdot[VEL_INT + i] < 0.0):
                ACTIVE["velocity integrator stopped at its limit"] += 1
                cdot[VEL_INT + i] = 0.0

    def rate_pid(self, xm, c, cdot, wsp):
        """pid.rs step 5 (the rate integrators' states and the low-pass in `cdot`)."""
        v, g = self.veh, self.pg
        rates = (xm[7], xm[9], xm[11])
        inert = (v.ix, v.iy, v.iz)
        kw = (g.rate_p, g.rate_p, g.rate_p_yaw)
        kwi = (g.rate_i, g.rate_i, g.rate_i_yaw)
        kwd = (g.rate_d, g.rate_d, g.rate_d_yaw)
        u = [0.0] * 3
        for i in range(3):
            ew = wsp[i] - rates[i]
            wdot = (rates[i] - c[RATE_FILT + i]) / g.tau_d
            cdot[RATE_FILT + i] = wdot
            icon = clamp(kwi[i] * c[RATE_INT + i], -g.rate_int_lim, g.rate_int_lim)
            if READINGS["rate_int"] == "state":
                icon = kwi[i] * c[RATE_INT + i]
            ACTIVE["rate_int_lim"] += abs(kwi[i] * c[RATE_INT + i]) > g.rate_int_lim
            u[i] = inert[i] * (kw[i] * ew + icon - kwd[i] * wdot)
            ifac = 1.0 - (ew / I_FACTOR_RATE) ** 2
            if READINGS["ifactor_floor"]:
                ifac = max(0.0, ifac)
            ACTIVE["i-factor < 0.99"] += ifac < 0.99
            ACTIVE["i-factor 0"] += ifac == 0.0
            cdot[RATE_INT + i] = ifac * ew
            if READINGS["rate_int"] != "contribution" and kwi[i] > 0.0:
                # the state stops at its limit while the rate pushes further out (clamping)
                s_i, lim = c[RATE_INT + i], g.rate_int_lim / kwi[i]
                if (s_i >= lim and cdot[RATE_INT + i] > 0.0) or \
                        (s_i <= -lim and cdot[RATE_INT + i] < 0.0):
                    ACTIVE["rate integrator stopped at its limit"] += 1
                    cdot[RATE_INT + i] = 0.0
        return u

    # -- SE(3) -------------------------------------------------------------------------------
    def se3(self, t, xm, c, cdot, out):
        if self.attitude_mode():
            return self.se3_attitude(t, xm, out)
        v, g = self.veh, self.sg
        zr_, psi_r, xr_, yr_ = self.references(t)
        refs = (xr_, yr_, zr_)
        pos = (xm[0], xm[2], xm[4])
        vel = (xm[1], xm[3], xm[5])
        m = v.m_o
        A = [-m * g.k_x * (pos[i] - refs[i][0]) - m * g.k_v * (vel[i] - refs[i][1])
             + m * refs[i][2] for i in range(3)]
        A[2] += m * v.g
        na = math.sqrt(A[0] * A[0] + A[1] * A[1] + A[2] * A[2])
        ACTIVE["SE(3) |A| guard"] += na < 0.01 * m * v.g
        if na < 0.01 * m * v.g:
            b3 = (0.0, 0.0, 1.0)
        else:
            b3 = (A[0] / na, A[1] / na, A[2] / na)
        psi_d, dpsi_d, ddpsi_d = psi_r
        hd = psi_d if READINGS["se3_heading"] == "desired" else xm[10]
        cp, sp = math.cos(hd), math.sin(hd)
        d1 = b3[0] * cp + b3[1] * sp
        d2 = b3[0] * sp - b3[1] * cp
        phi_c = math.asin(clamp(d2, -1.0, 1.0))
        th_c = math.atan2(d1, b3[2])
        wn, ze = g.filter_wn, g.filter_zeta
        fr, frd, ftr, ftrd = c[CMD_PHI], c[CMD_PHI + 1], c[CMD_THETA], c[CMD_THETA + 1]
        frdd = wn * wn * (phi_c - fr) - 2.0 * ze * wn * frd
        ftrdd = wn * wn * (th_c - ftr) - 2.0 * ze * wn * ftrd
        cdot[CMD_PHI], cdot[CMD_PHI + 1] = frd, frdd
        cdot[CMD_THETA], cdot[CMD_THETA + 1] = ftrd, ftrdd
        Rm = rot_zyx(xm[6], xm[8], xm[10])
        re3 = (Rm[0][2], Rm[1][2], Rm[2][2])
        f = A[0] * re3[0] + A[1] * re3[1] + A[2] * re3[2]
        M = self.se3_moment(xm, Rm, (fr, frd, frdd), (ftr, ftrd, ftrdd), psi_r)
        if out is not None:
            out.update(phi_d=fr, theta_d=ftr, z_d=zr_[0], psi_d=psi_d, x_d=xr_[0], y_d=yr_[0])
        return f, M[0], M[1], M[2]

    def se3_attitude(self, t, xm, out):
        """se3.rs "Without position references": A_z only, R_d = R(φ_d, θ_d, ψ_d) of the
        references with their derivatives as Ω_d, Ω̇_d (no filter), f = A_z/(Re₃)_z (no Δ_z
        guard here: |φ|, |θ| ≤ 0.51 rad in the cases)."""
        v, g = self.veh, self.sg
        zr_, phi_r, th_r, psi_r = R.refs_s1(t)
        m = v.m_o
        az = -m * g.k_x * (xm[4] - zr_[0]) - m * g.k_v * (xm[5] - zr_[1]) + m * v.g \
            + m * zr_[2]
        Rm = rot_zyx(xm[6], xm[8], xm[10])
        f = az / Rm[2][2]
        M = self.se3_moment(xm, Rm, phi_r, th_r, psi_r)
        if out is not None:
            out.update(phi_d=phi_r[0], theta_d=th_r[0], z_d=zr_[0], psi_d=psi_r[0],
                       x_d=0.0, y_d=0.0)
        return f, M[0], M[1], M[2]

    def se3_moment(self, xm, Rm, phi_d, th_d, psi_d):
        """Lee (8), (9), (14) with R_d = R(φ_d, θ_d, ψ_d), Ω_d, Ω̇_d their rates, accelerations."""
        v, g = self.veh, self.sg
        fr, frd, frdd = phi_d
        ftr, ftrd, ftrdd = th_d
        psi_d, dpsi_d, ddpsi_d = psi_d
        Rd = rot_zyx(fr, ftr, psi_d)
        RdtR = mat_tmul(Rd, Rm)
        RtRd = mat_tmul(Rm, Rd)
        S = [[RdtR[i][j] - RtRd[i][j] for j in range(3)] for i in range(3)]
        e_r = [0.5 * S[2][1], 0.5 * S[0][2], 0.5 * S[1][0]]
        Om = [xm[7], xm[9], xm[11]]
        Om_d = [frd, ftrd, dpsi_d]
        dOm_d = [frdd, ftrdd, ddpsi_d]
        w_d = mat_vec(RtRd, Om_d)
        dw_d = mat_vec(RtRd, dOm_d)
        e_w = [Om[i] - w_d[i] for i in range(3)]
        J = (v.ix, v.iy, v.iz)
        JOm = [J[i] * Om[i] for i in range(3)]
        gyro = cross(Om, JOm)
        hat_w = cross(Om, w_d)  # Ω̂ RᵀR_dΩ_d
        return [-J[i] * g.k_r * e_r[i] - J[i] * g.k_omega * e_w[i] + gyro[i]
                - J[i] * (hat_w[i] - dw_d[i]) for i in range(3)]

    # -- the hooks of pmabc_ref.ClosedLoop.rhs (its one right-hand side): the baseline law
    #    in place of PMABC; the measurement, actuator and plant are pmabc_ref_env.py's ------
    def control(self, t, xm, c, cdot, out=None):
        """PID or SE(3) on the measured state (the law's own state derivatives into `cdot`);
        Ω_Φ from (U₁, U₄) by the controller's mixer (spec §1.5 gap 4), as PMABC."""
        law = self.pid if self.law == "pid" else self.se3
        cmd = tuple(law(t, xm, c, cdot, out))
        return SimpleNamespace(cmd=cmd, om=self.law_omega_phi(cmd[0], cmd[3], c), log={})

    def adapt(self, law, xm, c, cdot, pd, m_p, saturated):
        """No update laws beyond the law's own states (written by `control`), except PID's
        rate integrators, frozen while the actuators saturate (pid.rs step 5: the allocation
        changed U at this RK stage, as PMABC's freeze_on_saturation)."""
        if saturated and self.law == "pid":
            ACTIVE["rate integrators frozen (saturated)"] += 1
            cdot[RATE_INT:RATE_INT + 3] = [0.0, 0.0, 0.0]

    def initial_state(self):
        x = [0.0] * (NPLANT + self.nc)
        for i, name in enumerate(E.PLANT_NAMES):
            x[i] = float(self.env.initial.get(name, 0.0))
        if self.law == "pid":
            # the derivative low-pass starts at the measured rates (ω̇_f(0) = 0; with a rate
            # bias the measured rate is the true one plus the bias, sensors.rs docs)
            y0 = self.sample(x)
            for i, j in enumerate((7, 9, 11)):
                x[NPLANT + RATE_FILT + i] = y0[j]
        if self.rot is not None:
            # golden9: the rotors start at the hover speed of (m_o + payload_initial)·g, as
            # under PMABC (pmabc_ref_env.EnvClosedLoop.initial_state)
            wh = math.sqrt((self.veh.m_o + self.sc.payload_initial) * self.veh.g
                           / (4 * self.veh.k))
            for i in range(4):
                x[NPLANT + self.rot + i] = wh
        return x

    def after_step(self, x):
        if self.law == "pid" and READINGS["rate_int"] != "contribution":
            # golden9: the rate integrators clamped into ±rate_int_lim/K_ωi after every step
            g = self.pg
            kwi = (g.rate_i, g.rate_i, g.rate_i_yaw)
            for i in range(3):
                if kwi[i] > 0.0:
                    lim = g.rate_int_lim / kwi[i]
                    x[NPLANT + RATE_INT + i] = clamp(x[NPLANT + RATE_INT + i], -lim, lim)
        if self.law == "pid" and READINGS["vel_int"] != "contribution":
            # golden10: the velocity integrators clamped into ±L after every step
            for i, lim in enumerate(self.vel_int_limits()):
                x[NPLANT + VEL_INT + i] = clamp(x[NPLANT + VEL_INT + i], -lim, lim)
        return x

    def log_row(self, t, x, m_p, out):
        row = {"t": t}
        row.update(zip(E.PLANT_NAMES, x[:NPLANT]))
        row.update({k: out[k] for k in ("u1", "u2", "u3", "u4", "omega_phi")})
        row.update(z_ref=out["z_d"], psi_ref=out["psi_d"], x_ref=out["x_d"], y_ref=out["y_d"],
                   phi_sp=out["phi_d"], theta_sp=out["theta_d"], m_p=m_p)
        if self.attitude_mode():
            # the attitude references are the scenario's (pmabc's phi_ref, theta_ref columns)
            row.update(phi_ref=out["phi_d"], theta_ref=out["theta_d"])
        if self.env.actuator in ("rotor_limited", "rotor_dynamics"):
            row.update({f"u{i}_applied": out[f"u{i}_applied"] for i in range(1, 5)})
        if self.rot is not None:
            row.update({f"omega{i}": out[f"omega{i}"] for i in range(1, 5)})
        for i in range(self.nc):
            row[f"c{i}"] = x[NPLANT + i]
        return row


# ---------------------------------------------------------------------------------------------
# Cases: (Scenario keywords, law, Env keywords). pmabc scenario: tests/golden/<name>.toml
# ---------------------------------------------------------------------------------------------

# S2-like: S2's sinusoid (45), no recoil, the payload picked up at 0.7 s, 1 s; a quintic move
QUINTIC = dict(traj=E.Trajectory(E.Quintic3([0.0, 0.0, 0.0], [0.2, -0.15, 0.6], 0.1, 0.8)))
S2_LIKE = dict(duration=1.0, payload=[(0.7, 1.0)], log_every=50, recoil_severity=0.0)

# S6's trajectory start: the figure-eight about (0, 0, 2) m (a = 1.5 m, b = 1 m, period 10 s,
# ramp 2 s, yaw 0) on plausible_k, from rest at z = 2 m; no disturbances, no payload, 1.5 s
S6_TRAJ = dict(traj=E.Trajectory(E.Figure8([0.0, 0.0, 2.0], 1.5, 1.0, 10.0, ramp=2.0)),
               initial=dict(z=2.0))
S6_START = dict(duration=1.5, payload=[], log_every=50, dist_amp=0.0, recoil_severity=0.0,
                vehicle="plausible_k")

# traj_circle's trajectory with the heading along the velocity (ψ_d from 0 down to about
# −2.4 rad within 1 s, ψ̇_d → −π rad/s): the yaw paths (wrap, ψ̇_d feed-forward, the measured ψ
# of PID's inversion against SE(3)'s ψ_d); S2_LIKE otherwise
CIRCLE = dict(traj=E.Trajectory(E.Circle([0.0, -0.5, 0.5], 0.5, 2.0, phase=0.5 * math.pi,
                                         clockwise=True, ramp=0.5), yaw="velocity"),
              initial=dict(z=0.5))

# set-point steps that drive the PID into its limits: x by 1 m and z down by 3 m at 0.1 s
# (F_z = m_o(g + a_z) < thrust_min: the vertical clamping and the tilt limit on F_xy), and back
# up at 0.5 s; S2_LIKE otherwise
STEPS = dict(traj=E.Trajectory(E.Steps([(0.0, [0.0, 0.0, 0.0]), (0.1, [1.0, 0.0, -3.0]),
                                        (0.5, [1.0, 0.5, 0.0])])))

# up by 8 m and across by 2 m at 0.1 s: F_z = m_o(g + a_z) above thrust_max (the thrust
# ceiling, where the thrust left for F_xy is 0), then back at 0.5 s
STEPS_UP = dict(traj=E.Trajectory(E.Steps([(0.0, [0.0, 0.0, 0.0]), (0.1, [2.0, 0.0, 8.0]),
                                           (0.5, [0.0, 0.0, 0.0])])))

CASES = {
    "pid_steps": (S2_LIKE, "pid", STEPS),
    "pid_steps_up": (S2_LIKE, "pid", STEPS_UP),
    # S1 (no position references: the attitude-only mode of both laws), 0.6 s, payload at
    # 0.2 / 0.5 s, S1's sinusoid and the full recoil at 0.4 s (PID: the rate limits and the
    # i-factor's 0 act)
    "pid_s1_recoil": (dict(R.SHORT), "pid", {}),
    "se3_s1_recoil": (dict(R.SHORT), "se3", {}),
    "pid_circle": (S2_LIKE, "pid", CIRCLE),
    "se3_circle": (S2_LIKE, "se3", CIRCLE),
    "pid_quintic": (S2_LIKE, "pid", QUINTIC),
    "se3_quintic": (S2_LIKE, "se3", QUINTIC),
    "pid_s6_start": (S6_START, "pid", S6_TRAJ),
    "se3_s6_start": (S6_START, "se3", S6_TRAJ),
}

# golden6 pass (README "golden6 pass"): the baselines with rotor limits (S1 with its recoil,
# the clamp allocation) and with noise-free sensors (latency 2 samples and constant
# biases on every group, the quintic move)
SENSORS = dict(latency=2, bias=dict(position=0.01, velocity=-0.02, attitude=0.002, rate=-0.005))
CASES.update({
    "pid_s1_rotor": (dict(R.SHORT), "pid", dict(actuator="rotor_limited")),
    # SE(3) at recoil severity 0.5: the rotors saturate 0.405–0.426 s and the flight recovers
    # (at the full severity both implementations agree to 3e-14 until the vehicle tumbles,
    # |θ| > 1.5 rad at 0.54 s, which ends pmabc's run)
    "se3_s1_rotor": (dict(R.SHORT, recoil_severity=0.5), "se3", dict(actuator="rotor_limited")),
    "pid_quintic_sensors": (S2_LIKE, "pid", dict(QUINTIC, **SENSORS)),
    "se3_quintic_sensors": (S2_LIKE, "se3", dict(QUINTIC, **SENSORS)),
    # the thrust-priority allocation (docs/scenarios.md "Actuators", N15) under PID at recoil
    # severity 0.5 (the full recoil tumbles it on both sides, |θ| > 1.5 rad at 0.51 s), and
    # sample-and-hold at 2 kHz (every 5 steps) with a latency of 1 sample under SE(3)
    "pid_s1_thrust_priority": (dict(R.SHORT, recoil_severity=0.5), "pid", dict(
        actuator="rotor_limited", allocation="thrust_priority")),
    "se3_quintic_rate": (S2_LIKE, "se3", dict(QUINTIC, rate_steps=5, latency=1)),
})

# golden10 (README "PID velocity-integrator limits (golden10)"): the velocity integrators
# driven into their limits (READINGS["vel_int"]) by sustained force injections (inertial, N).
# Vertically: S1's attitude-only mode (pid_s1_recoil without the recoil), payload at
# 0.2 / 0.5 s, 4 s, −20 N on z on [0.10003, 3.00007) s (the golden9 experiment of README "Not
# covered (after golden9)", held 0.5 s longer): K_i,z∫e_v,z reaches g at 2.383 s, sits there
# (the thrust never saturates) and must unwind when the force ends.
INJ_Z = [(0.10003, 3.00007, (0.0, 0.0, -20.0), (0.0, 0.0, 0.0))]
# Horizontally the limit needs an opposing feed-forward acceleration: at K_i∫e_v,x = acc_xy_max
# with e_v,x > 0 and p̈_d = 0, a_x = K_v e_v,x + acc_xy_max exceeds |a_xy,sat| ≤ acc_xy_max, so
# the tracking anti-windup acts and the rate e_v,x − (a_x − a_sat,x)(2/K_v) ≤ −e_v,x is < 0:
# neither reading lets the state pass the limit there. So: S2-like (S2's sinusoid, no recoil,
# no payload), 5 s, K_i,xy = 4 1/s² (L = 1.25 m), −4.5 N on x from 0.00003 s (3 m/s² on m_o),
# another −4.5 N on [2.70003, 3.70007) s, while the quintic (0,0,0) → (−6,0,0) m on [2.5, 5.5] s
# accelerates towards −x: the force needs 6 m/s² of the integrator, the reference's p̈_d < 0
# leaves room below acc_xy_max, and ∫e_v,x sits at its limit with e_v,x > 0.
INJ_X = [(0.00003, None, (-4.5, 0.0, 0.0), (0.0, 0.0, 0.0)),
         (2.70003, 3.70007, (-4.5, 0.0, 0.0), (0.0, 0.0, 0.0))]
QUINTIC_X = dict(traj=E.Trajectory(E.Quintic3([0.0, 0.0, 0.0], [-6.0, 0.0, 0.0], 2.5, 3.0)))
GAP10_CASES = {
    "gap10_pid_vel_int_lim_z": (dict(R.SHORT, duration=4.0, recoil_severity=0.0,
                                     injections=INJ_Z), "pid", {}),
    "gap10_pid_vel_int_lim_x": (dict(duration=5.0, payload=[], log_every=50,
                                     recoil_severity=0.0, injections=INJ_X), "pid", QUINTIC_X,
                                None, dict(vel_i_xy=4.0)),
}
CASES.update(GAP10_CASES)


def drift(case, *readings):
    """golden10: roundoff_gap9.py for the cases of this file: the case as written against its
    RK4 sum re-associated (the closed loop's own round-off amplification), or, with
    READING=VALUE arguments, against another READINGS value (a sensitivity experiment); max
    |Δ|/max|column| over the golden columns on the 1 ms grid.

        pmabc_ref_baselines.py --drift CASE [READING=VALUE …]
    """
    import roundoff
    saved = dict(READINGS)
    a = make(case)
    a.sc.log_every = 10
    ra = a.run()
    for kv in readings:
        k, val = kv.split("=", 1)
        READINGS[k] = {"True": True, "False": False}.get(val, val)
    b = make(case)
    b.sc.log_every = 10
    rb = b.run() if readings else b.run(combine=roundoff.reassociated)
    READINGS.update(saved)
    m, c = roundoff.worst_drift(ra, rb, golden_columns(a)[1:])
    what = ", ".join(readings) if readings else "re-associated RK4"
    print(f"case {case}: {what} vs as written: max rel {m:9.2e} ({c})")


GOLDEN_COLUMNS = [
    "t", "x", "vx", "y", "vy", "z", "vz", "phi", "dphi", "theta", "dtheta", "psi", "dpsi",
    "z_ref", "psi_ref", "x_ref", "y_ref", "u1", "u2", "u3", "u4", "omega_phi", "m_p",
]


ATTITUDE_COLUMNS = [c for c in GOLDEN_COLUMNS if c not in ("x_ref", "y_ref")] + [
    "phi_ref", "theta_ref"]


def golden_columns(cl):
    cols = list(ATTITUDE_COLUMNS if cl.attitude_mode() else GOLDEN_COLUMNS)
    if cl.env.actuator == "rotor_limited":
        cols += [f"u{i}_applied" for i in range(1, 5)]  # the allocation's applied U
    elif cl.env.actuator == "rotor_dynamics":
        cols += E.ENV_COLUMNS["rotor_dynamics"]  # golden9: the lagging rotors' U and speeds
    return cols


def make(case, cases=None):
    """The closed loop of a case (kw, law, Env keywords[, vehicle keywords[, PID gains]])."""
    kw, law, ekw, *rest = (cases or CASES)[case]
    veh = R.Vehicle(**rest[0]) if rest and rest[0] else None
    cl = BaselineClosedLoop(R.Scenario(**kw), E.Env(**ekw), law, veh)
    if len(rest) > 1:
        for k, val in rest[1].items():
            setattr(cl.pg, k, val)
    return cl


def main(argv=None):
    import sys
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--drift"]:  # golden10
        return drift(*args[1:])
    R.case_main(argv, __doc__, sorted(CASES), make, golden_columns, lambda c: [
        f"golden data of case {c} (controller {CASES[c][1]}), written by "
        "tools/reference/pmabc_ref_baselines.py",
        "(an independent implementation written from the docs; regenerate with "
        "tools/reference/make_golden.sh)",
    ], count=lambda c: print(f"{c}: RK stages where a limit acted: {dict(ACTIVE) or 'none'}"))


if __name__ == "__main__":
    main()
