#!/usr/bin/env python3
"""How far another reading moves a golden9 case (the reference against itself, max |Δ| /
max|column| over the case's golden columns on the 1 ms grid): what each case can detect.

    tools/reference/.venv/bin/python tools/reference/sensitivity_gap9.py [EXPERIMENT …]
"""
import sys

import pmabc_ref_baselines as B
import pmabc_ref_gap9 as G
import roundoff


class FirstWindowOnly(G.ShotsClosedLoop):
    """The hold of the first shot's window only (a schedule that drops overlapping windows)."""

    def before_step(self, k, t, x, m_p):
        super().before_step(k, t, x, m_p)
        sh, fh = self.shots[0], self.sc.fire_hold
        self.hold = sh.recoil_t0 <= t <= sh.recoil_t0 + sh.recoil_width + fh


class LaterEnd(G.ShotsClosedLoop):
    """Overlapping windows merged with the later window's end instead of the larger end."""

    def before_step(self, k, t, x, m_p):
        super().before_step(k, t, x, m_p)
        fh, merged = self.sc.fire_hold, []
        for sh in self.shots:
            a, b = sh.recoil_t0, sh.recoil_t0 + sh.recoil_width + fh
            if merged and a <= merged[-1][1]:
                merged[-1][1] = b
            else:
                merged.append([a, b])
        self.hold = any(a <= t <= b for a, b in merged)


class NoHoldAtSeverity0(G.ShotsClosedLoop):
    """A severity-0 shot holds nothing (the reference's reading before golden9)."""

    def before_step(self, k, t, x, m_p):
        super().before_step(k, t, x, m_p)
        fh = self.sc.fire_hold
        self.hold = any(sh.recoil_t0 <= t <= sh.recoil_t0 + sh.recoil_width + fh
                        for sh in self.shots if sh.recoil_severity != 0.0)


def shots(case, cls):
    kw, pre, sh = G.SHOT_CASES[case]
    return lambda: cls(G.R.Scenario(**kw), G.R.preset(pre), sh)


def baseline(case, **env):
    kw, law, ekw, *rest = G.BASELINE_CASES[case]
    return lambda: B.make("x", {"x": (kw, law, dict(ekw, **env), *rest)})


def reading(case, **readings):
    def mk():
        B.READINGS.update(readings)
        return G.make(case)
    return mk


EXPERIMENTS = {
    "overlap_first_window_only": ("gap9_hold_overlap", shots("gap9_hold_overlap",
                                                              FirstWindowOnly)),
    "nested_later_end": ("gap9_hold_nested", shots("gap9_hold_nested", LaterEnd)),
    "nested_first_window_only": ("gap9_hold_nested", shots("gap9_hold_nested", FirstWindowOnly)),
    "severity0_no_hold": ("gap9_hold_severity0", shots("gap9_hold_severity0",
                                                        NoHoldAtSeverity0)),
    "rate_int_contribution": ("gap9_pid_rate_int_lim",
                              reading("gap9_pid_rate_int_lim", rate_int="contribution")),
    "rate_int_state_clamped": ("gap9_pid_rate_int_lim",
                               reading("gap9_pid_rate_int_lim", rate_int="state_clamped")),
    "pid_rotor_ideal": ("gap9_pid_rotor_dynamics",
                        baseline("gap9_pid_rotor_dynamics", actuator="ideal")),
    "pid_rotor_tau_equal": ("gap9_pid_rotor_dynamics",
                            baseline("gap9_pid_rotor_dynamics", tau_m=(0.02,) * 4)),
    "se3_rotor_ideal": ("gap9_se3_rotor_dynamics",
                        baseline("gap9_se3_rotor_dynamics", actuator="ideal")),
    "se3_rotor_tau_equal": ("gap9_se3_rotor_dynamics",
                            baseline("gap9_se3_rotor_dynamics", tau_m=(0.02,) * 4)),
    "se3_no_wind": ("gap9_se3_wind", baseline("gap9_se3_wind", wind=False)),
    "se3_no_r_cp": ("gap9_se3_wind", baseline("gap9_se3_wind", r_cp=(0.0, 0.0, 0.0))),
}


def main(names):
    saved = dict(B.READINGS)
    for name in names or EXPERIMENTS:
        case, mk = EXPERIMENTS[name]
        a = G.make(case)
        a.sc.log_every = 10
        ra = a.run()
        b = mk()
        b.sc.log_every = 10
        rb = b.run()
        B.READINGS.update(saved)
        # the columns both runs log (an ideal actuator logs no rotor speeds)
        m, c = roundoff.worst_drift(ra, rb, [c for c in G.columns(a)[1:] if c in rb[0]])
        print(f"{name:28s} {case:26s} {m:9.2e} ({c})")


if __name__ == "__main__":
    main(sys.argv[1:])
