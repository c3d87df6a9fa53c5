#!/usr/bin/env python3
"""How far another reading moves the golden6 cases (the reference against itself): max over
the golden columns of |Δ| / max|column| on the 1 ms grid. Each reading the case must tell
apart from the documented one (README "golden6 pass") should move it far above the golden
tolerance (1e-9 of each column's scale).

    tools/reference/.venv/bin/python tools/reference/sensitivity_golden6.py [EXPERIMENT …]
"""
import sys

import pmabc_ref as R
import pmabc_ref_baselines as B
import roundoff


def pm(case, **kw):
    """A pmabc_ref.py case with scenario fields changed."""
    sc_kw, pre = R.CASES[case]
    cl = R.ClosedLoop(R.Scenario(**dict(sc_kw, **kw)), R.preset(pre))
    cl.sc.log_every = 10
    return cl


def bl(case):
    cl = B.make(case)
    cl.sc.log_every = 10
    return cl


class HoldHalfOpen(R.ClosedLoop):
    """The hold window read as [t_r, t_r + T_r + hold) (the last step not held)."""

    def before_step(self, k, t, x, m_p):
        sc = self.sc
        self.hold = sc.recoil_t0 <= t < sc.recoil_t0 + sc.recoil_width + sc.fire_hold


class HoldStages(R.ClosedLoop):
    """The hold decided at every RK stage time instead of once per step."""

    def rhs(self, t, x, m_p, out=None):
        sc = self.sc
        self.hold = sc.recoil_t0 <= t <= sc.recoil_t0 + sc.recoil_width + sc.fire_hold
        return super().rhs(t, x, m_p, out)

    def before_step(self, k, t, x, m_p):
        pass


class InjectionAtStepStart(R.ClosedLoop):
    """The injections evaluated once per step at t_k (held over the stages)."""

    def before_step(self, k, t, x, m_p):
        super().before_step(k, t, x, m_p)
        self.t_k = t

    def external_wrench(self, t, p):
        return super().external_wrench(self.t_k, p)


class InjectionTorqueInertial(R.ClosedLoop):
    """The injected torque read in the inertial frame (rotated into the body frame)."""

    def external_wrench(self, t, p):
        w = super().external_wrench(t, p)
        if w is None:
            return None
        import pmabc_ref_env as E
        Rm = E.rot_zyx(p[6], p[8], p[10])
        tb = [sum(Rm[j][i] * w[1][j] for j in range(3)) for i in range(3)]
        return w[0], tb


def variant(cls, case, **kw):
    sc_kw, pre = R.CASES[case]
    cl = cls(R.Scenario(**dict(sc_kw, **kw)), R.preset(pre))
    cl.sc.log_every = 10
    return cl


def env_changed(case, **ekw):
    """A baseline case with some environment (actuator, sensor) fields changed."""
    kw, law, e = B.CASES[case]
    cl = B.BaselineClosedLoop(R.Scenario(**kw), B.E.Env(**dict(e, **ekw)), law)
    cl.sc.log_every = 10
    return cl


def filter_true(case):
    """PID's derivative low-pass started at the true rates instead of the measured ones."""
    cl = bl(case)
    init = cl.initial_state

    def initial_state():
        x = init()
        for i, j in enumerate((7, 9, 11)):
            x[R.NPLANT + B.RATE_FILT + i] = x[j]
        return x
    cl.initial_state = initial_state
    return cl


def ulp_flag(case):
    """The reference's first saturation flag of the thrust-priority allocation: U₁ counted as
    changed when 4k·(U₁/(4k)) ≠ U₁ (an ulp), so unsaturated stages froze PID's integrators
    (README golden6 pass, G1)."""
    cl = bl(case)
    actuate = cl.actuate

    def act(cmd, om, c, cdot):
        u, om_p, sat = actuate(cmd, om, c, cdot)
        u1 = cmd[0] if cl.cmd_hold is None else cl.cmd_hold[0]
        return u, om_p, sat or 4.0 * cl.veh.k * (u1 / (4.0 * cl.veh.k)) != u1
    cl.actuate = act
    return cl


def no_freeze(case):
    cl = bl(case)
    cl.adapt = lambda *a: None  # PID's rate integrators not frozen under saturation
    return cl


EXPERIMENTS = {
    "hold_off": ("s1_fire_hold", lambda: pm("s1_fire_hold", fire_hold=None)),
    "hold_half_open": ("s1_fire_hold", lambda: variant(HoldHalfOpen, "s1_fire_hold")),
    "hold_stages": ("s1_fire_hold", lambda: variant(HoldStages, "s1_fire_hold")),
    "hold_0.0501": ("s1_fire_hold", lambda: pm("s1_fire_hold", fire_hold=0.0501)),
    "injection_off": ("s1_injection", lambda: pm("s1_injection", injections=[])),
    "injection_step_start": ("s1_injection", lambda: variant(InjectionAtStepStart,
                                                             "s1_injection")),
    "injection_torque_inertial": ("s1_injection", lambda: variant(InjectionTorqueInertial,
                                                                  "s1_injection")),
    "pid_no_freeze": ("pid_s1_rotor", lambda: no_freeze("pid_s1_rotor")),
    "pid_ideal": ("pid_s1_rotor", lambda: bl("pid_s1_recoil")),
    "se3_ideal": ("se3_s1_rotor", lambda: env_changed("se3_s1_rotor", actuator="ideal")),
    "pid_latency_1": ("pid_quintic_sensors", lambda: env_changed("pid_quintic_sensors",
                                                                 latency=1)),
    "se3_latency_1": ("se3_quintic_sensors", lambda: env_changed("se3_quintic_sensors",
                                                                 latency=1)),
    "pid_no_bias": ("pid_quintic_sensors", lambda: env_changed("pid_quintic_sensors", bias={})),
    "se3_no_bias": ("se3_quintic_sensors", lambda: env_changed("se3_quintic_sensors", bias={})),
    "pid_filter_at_true_rate": ("pid_quintic_sensors",
                                lambda: filter_true("pid_quintic_sensors")),
    "pid_tp_clamp": ("pid_s1_thrust_priority", lambda: env_changed("pid_s1_thrust_priority",
                                                                   allocation="clamp")),
    "pid_tp_ulp_flag": ("pid_s1_thrust_priority", lambda: ulp_flag("pid_s1_thrust_priority")),
    "pid_tp_no_freeze": ("pid_s1_thrust_priority", lambda: no_freeze("pid_s1_thrust_priority")),
    "se3_rate_continuous": ("se3_quintic_rate", lambda: env_changed("se3_quintic_rate",
                                                                    rate_steps=None)),
    "se3_rate_latency_0": ("se3_quintic_rate", lambda: env_changed("se3_quintic_rate",
                                                                   latency=0)),
}


def golden_cols(case, cl):
    if case in R.CASES:
        return R.golden_columns(cl.sc, cl.sw)
    return B.golden_columns(cl)


def main(names):
    for name in names or EXPERIMENTS:
        case, mk = EXPERIMENTS[name]
        a = pm(case) if case in R.CASES else bl(case)
        ra = a.run()
        rb = mk().run()
        cols = [c for c in golden_cols(case, a) if c != "t" and c in rb[0]]
        worst = roundoff.worst_drift(ra, rb, cols)
        print(f"{name:28s} {case:14s} max rel {worst[0]:9.2e} ({worst[1]})")


if __name__ == "__main__":
    main(sys.argv[1:])
