#!/usr/bin/env python3
"""How far the other readings of docs/scenarios.md move the environment golden cases: each
experiment runs a case of pmabc_ref_env.py as written and with one model detail changed, and
prints max |Δ| / max|column| over all columns (1 ms grid). The golden tolerance must be far
below these numbers and far above the round-off drift (roundoff_env, README).

    tools/reference/.venv/bin/python tools/reference/sensitivity_env.py [EXPERIMENT ...]
"""
import math
import sys

import numpy as np

import pmabc_ref as R
import pmabc_ref_env as E
import roundoff


PLANT_U = ["x", "vx", "y", "vy", "z", "vz", "phi", "dphi", "theta", "dtheta", "psi", "dpsi",
           "u1", "u2", "u3", "u4"]


def rel(a, b, cols=None):
    n = min(len(a), len(b))
    worst = roundoff.worst_drift(a, b, [c for c in cols or a[0] if c != "t"])
    return worst if n == len(a) else (math.inf, f"stopped at row {n}")


def run(case, patch=None):
    cl = E.make(case)
    cl.sc.log_every = 10
    if patch:
        patch(cl)
    return cl.run()


def hover_with_efficiency(cl):
    # rotors start at the speeds that hover with the efficiencies (Ωᵢ² /ηᵢ) instead of the
    # nominal hover speed
    base = cl.initial_state

    def init():
        x = base()
        for i in range(4):
            x[R.NPLANT + cl.rot + i] /= math.sqrt(cl.env.efficiency[i])
        return x
    cl.initial_state = init


def wind_at_stage(cl):
    # the wind evaluated at every RK stage's time instead of held at t_k
    rhs = cl.rhs

    def f(t, x, m_p, out=None):
        cl.w_hold = cl.wind_at(t)
        return rhs(t, x, m_p, out)
    cl.rhs = f


def torque_r_not_rt(cl):
    # r_cp × (R F) instead of r_cp × (Rᵀ F)
    def wft(p):
        e = cl.env
        vel = (p[1], p[3], p[5])
        F = [-e.drag[i] * (vel[i] - cl.w_hold[i]) for i in range(3)]
        Rm = E.rot_zyx(p[6], p[8], p[10])
        Fb = [sum(Rm[i][j] * F[j] for j in range(3)) for i in range(3)]
        r = e.r_cp
        return F, [r[1] * Fb[2] - r[2] * Fb[1], r[2] * Fb[0] - r[0] * Fb[2],
                   r[0] * Fb[1] - r[1] * Fb[0]]
    cl.wind_force_torque = wft


def no_torque(cl):
    cl.env.r_cp = (0.0, 0.0, 0.0)


def gust_off(cl):
    cl.env.gusts = []


def latency(n):
    def p(cl):
        cl.env.latency = n
    return p


def omega_from_u(cl):
    cl.env.omega_phi_eval = "from_u1u4"


def tau_all(cl):
    cl.env.tau_m = (0.02,) * 4


def eff_off(cl):
    cl.env.efficiency = (1.0,) * 4


def clamp_alloc(cl):
    cl.env.allocation = "clamp"


def ramp_shift(cl):
    # Θ = ω(t − T_r) after the ramp instead of ω(t − T_r/2): read literally, discontinuous
    ph = cl.env.traj.shape.Th
    ev = ph.eval

    def f(t):
        T, Td, Tdd = ev(t)
        if ph.tr > 0.0 and t >= ph.tr:
            T -= 0.5 * ph.w * ph.tr
        return T, Td, Tdd
    ph.eval = f


def minjerk_c2(cl):
    # another spline through the same waypoints: C² only, with the continuity of x⃛ and x⁽⁴⁾
    # at the inner knots replaced by x⃛ = 0 on both sides of each inner knot
    sh = cl.env.traj.shape
    n = len(sh.h)

    def solve(xs):
        A = np.zeros((6 * n, 6 * n))
        rhs = np.zeros(6 * n)
        r = 0
        for i in range(n):
            A[r, 6 * i:6 * i + 6] = sh._drow(0, 0.0); rhs[r] = xs[i]; r += 1
            A[r, 6 * i:6 * i + 6] = sh._drow(0, 1.0); rhs[r] = xs[i + 1]; r += 1
        for m in (1, 2):
            A[r, 0:6] = sh._drow(m, 0.0); r += 1
            A[r, 6 * (n - 1):6 * n] = sh._drow(m, 1.0); r += 1
        for i in range(n - 1):
            for m in (1, 2):
                A[r, 6 * i:6 * i + 6] = np.array(sh._drow(m, 1.0)) / sh.h[i] ** m
                A[r, 6 * (i + 1):6 * (i + 1) + 6] = -np.array(sh._drow(m, 0.0)) / sh.h[i + 1] ** m
                r += 1
            A[r, 6 * i:6 * i + 6] = np.array(sh._drow(3, 1.0)); r += 1
            A[r, 6 * (i + 1):6 * (i + 1) + 6] = np.array(sh._drow(3, 0.0)); r += 1
        c = np.linalg.solve(A, rhs)
        return [list(c[6 * i:6 * i + 6]) for i in range(n)]
    sh.coef = [solve([p[ax] for p in sh.w]) for ax in range(3)]


def rate_ref_at_sample(cl):
    # sample-and-hold: the controller's references at the sample time instead of the stage time
    rhs = cl.rhs
    state = {"ts": 0.0}

    def f(t, x, m_p, out=None):
        if cl.cmd_hold is None:
            state["ts"] = t  # the sample step's evaluation
        return rhs(t, x, m_p, out)
    cl.rhs = f
    # only the references move to the sample time; the plant's own time terms (the sinusoid,
    # the recoil) stay at the stage time (restored by main after the run)
    base_s1 = R._orig_s1
    E.R.refs_s1 = lambda t: base_s1(state["ts"])


def rate_every(m):
    def p(cl):
        cl.env.rate_steps = m
    return p


def scale_attr(attr, f):
    def p(cl):
        v = getattr(cl.env, attr)
        setattr(cl.env, attr, tuple(f * x for x in v))
    return p


def radius(f):
    def p(cl):
        cl.env.traj.shape.r *= f
    return p


def waypoint_mm(cl):
    sh = cl.env.traj.shape
    sh.w[1][0] += 1e-3
    sh.coef = [sh._solve([q[ax] for q in sh.w]) for ax in range(3)]


def quad_componentwise(cl):
    # F = −C ⊙ |v_r| ⊙ v_r with |v_r| per component instead of the norm
    base = cl.wind_force_torque

    def wft(p):
        F0, _ = base(p)
        e = cl.env
        vr = [(p[1], p[3], p[5])[i] - cl.w_hold[i] for i in range(3)]
        F = [-e.drag[i] * abs(vr[i]) * vr[i] for i in range(3)]
        # the torque from the changed force: scale r_cp × Rᵀ F by linearity
        e.drag_kind, dk = "linear", e.drag_kind
        d0 = e.drag
        e.drag = tuple(d0[i] * abs(vr[i]) for i in range(3))
        Fl, tq = base(p)
        e.drag, e.drag_kind = d0, dk
        return Fl, tq
    cl.wind_force_torque = wft


def bias_off(cl):
    cl.env.bias = {}
    cl.bias_vec = None


def filters_at_true_state(cl):
    # E2: the dirty-derivative and composite-law filters start at the true initial state
    # (pmabc) instead of the first measurement
    base = cl.initial_state

    def init():
        x = base()
        for i in range(3):
            x[R.NPLANT + cl.dd + i] = x[(7, 9, 11)[i]]
        x[R.NPLANT + cl.mf + 1] = x[5]
        return x
    cl.initial_state = init


EXPERIMENTS = {
    "bias_off": ("s1_bias_practical", bias_off),
    "filters_true_start": ("s1_bias_latency_practical", filters_at_true_state),
    "quad_componentwise": ("s2_wind_quadratic", quad_componentwise),
    "tau_m_0.1%": ("s2_rotor_dynamics", scale_attr("tau_m", 1.001)),
    "drag_0.1%": ("s2_wind", scale_attr("drag", 1.001)),
    "r_cp_0.1%": ("s2_wind", scale_attr("r_cp", 1.001)),
    "radius_0.1%": ("traj_circle", radius(1.001)),
    "waypoint_1mm": ("traj_min_jerk", waypoint_mm),
    "rd_hover_eff": ("s2_rotor_dynamics_measured", hover_with_efficiency),
    "rd_measured_off": ("s2_rotor_dynamics_measured", omega_from_u),
    "rd_tau_equal": ("s2_rotor_dynamics_measured", tau_all),
    "rd_eff_off": ("s2_rotor_dynamics_measured", eff_off),
    "rd_clamp": ("s2_rotor_dynamics_measured", clamp_alloc),
    "eff_off": ("s2_efficiency", eff_off),
    "wind_stage": ("s2_wind", wind_at_stage),
    "wind_torque_R": ("s2_wind", torque_r_not_rt),
    "wind_no_torque": ("s2_wind", no_torque),
    "wind_no_gust": ("s2_wind", gust_off),
    "circle_ramp_shift": ("traj_circle", ramp_shift),
    "fig8_ramp_shift": ("traj_figure_eight", ramp_shift),
    "minjerk_c2": ("traj_min_jerk", minjerk_c2),
    "latency_1": ("s1_latency", latency(1)),
    "latency_3": ("s1_latency", latency(3)),
    "rate_ref_at_sample": ("s1_rate", rate_ref_at_sample),
    "rate_4": ("s1_rate", rate_every(4)),
}


def main(names):
    for name in names or EXPERIMENTS:
        case, patch = EXPERIMENTS[name]
        a = run(case)
        try:
            b = run(case, patch)
        except (ValueError, OverflowError, ZeroDivisionError) as e:
            print(f"{name:20s} {case:28s}       inf (the changed run fails: {e})", flush=True)
            continue
        R.refs_s1 = R._orig_s1
        m, c = rel(a, b)
        mp, cp = rel(a, b, PLANT_U)
        print(f"{name:20s} {case:28s} {m:9.2e} ({c}); plant states and U {mp:9.2e} ({cp})",
              flush=True)


if __name__ == "__main__":
    R._orig_s1 = R.refs_s1
    main(sys.argv[1:])
