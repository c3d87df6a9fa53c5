#!/usr/bin/env python3
"""Independent reference, golden15 pass: sensor-group clocks beyond golden13, Levant beyond S1.

Written, like the other parts, ONLY from docs/scenarios.md ("Wind and sensors": the bullet "A
group on its own clock", the sample-and-hold controller `rate_hz`; "Controller: presets and
overrides": `accel = { kind = "levant", … }`), docs/errata.md N19, the module docs (`//!`
lines) of crates/pmabc-sim/src/sensors.rs and crates/pmabc-core/src/control/differentiator.rs,
the doc comments (`///`) of crates/pmabc-sim/src/scenario/env.rs `SensorSpec` / `ChannelSpec`
and `AccelSource::Levant`, and `pmabc scenario print FILE --explicit`; no Rust function body was
read before every case was compared. The models are golden13's (pmabc_ref_gap13.py: a group
sampled every M_g steps at the step starts, y_j = x(t_j) + b, held, N_g of its samples late;
under `rate_hz` each controller sample reads the group's latest delayed sample) and golden14's
(pmabc_ref_gap14.py: one Levant differentiator per measured rate φ̇, θ̇, ψ̇, ż, the state z₁ as
the DI acceleration, z₀(0) = f(0), z₁(0) = 0), unchanged. What is new here:

  * the two together (Gap15ClosedLoop): the differentiators are controller states of the
    closed loop with sensors, so the signal f they differentiate is the **measured** rate, what
    the controller sees (sensors.rs: "what the controller measures instead of the true state";
    N19: "one per differentiated rate"; differentiator.rs: "the accelerations of the DI term
    from the measured rates"), i.e. a clocked rate group's held (delayed) sample; z₀(0) is the
    first measurement y₀ = x(0) + b (N19: "z₀ starts at the first measurement");
  * Levant with pmabc_ref_env's actuators (`rotor_limited`), on S2's position loop (the
    differentiators feed the attitude and altitude DI terms only; (44) has no DI term) and
    under its sample-and-hold controller (`rate_hz`: the differentiators, controller states,
    integrated at dt with the measurement held; this last case was added after some Rust had
    been read, README "golden15");
  * cases golden13 left out: a group clock faster than the controller's `rate_hz` (several group
    samples per controller sample, only the latest read: sensors.rs "the controller reads, at
    each of its samples, the group's latest (delayed) sample"), a group latency under `rate_hz`
    (counted in the group's own samples, not the controller's), several groups on different
    clocks and latencies at once with constant biases, beside a group in the section's model
    (continuous, its bias an offset on each stage's true state);
  * counters of what acts (`--count`) and two readings for the sensitivity experiments.

It imports pmabc_ref.py, pmabc_ref_env.py, pmabc_ref_gap11.py (the drift method),
pmabc_ref_gap13.py and pmabc_ref_gap14.py, whose models are unchanged.

    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap15.py --case NAME \\
        --out F.csv [--golden] [--log-every N] [--count]
    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap15.py --drift CASE \\
        [READING=VALUE …]    # the case's own round-off drift, or another reading
"""

from __future__ import annotations

import collections

import pmabc_ref as R
import pmabc_ref_env as E
import pmabc_ref_gap11 as G11
import pmabc_ref_gap13 as G13
import pmabc_ref_gap14 as G14

# What the cases exercise beyond golden13's and golden14's counters (G13.COUNT, G14.COUNT):
# controller samples whose read group sample is older than the controller sample, group samples
# overwritten before any controller sample read them
COUNT = collections.Counter()

# Readings for the sensitivity experiments (the docs' ones are the defaults):
# "levant_input": what the differentiators differentiate: "measured" (the controller's
#   measurement, a clocked group's held sample included) or "true" (each stage's true rate,
#   as if the differentiator sat before the sensors)
# (golden13's READINGS_G13 — group_clock, group_latency, group_hold, rate_read, group_bias —
# and golden14's READINGS_G14 — sgn0, z_accel, estimate, lipschitz_scale — apply too)
READINGS_G15 = dict(levant_input="measured")


class Gap15ClosedLoop(G14.LevantClosedLoop, G13.Gap13ClosedLoop):
    """golden13's closed loop (pmabc_ref_env's, with sensor groups on their own clocks) with,
    for `lipschitz` not None, golden14's four Levant differentiators of the measured rates.

    The method resolution order is this class, LevantClosedLoop, Gap13ClosedLoop,
    EnvClosedLoop, ClosedLoop: LevantClosedLoop's `adapt` and `initial_state` wrap golden13's
    (the environment's) ones; only the constructor is written here (their constructors take
    different arguments)."""

    def __init__(self, sc, sw, env, clocks, lipschitz=None, veh=None):
        G13.Gap13ClosedLoop.__init__(self, sc, sw, env, clocks, veh=veh)
        self.levant = lipschitz is not None
        if self.levant:
            # LevantClosedLoop.__init__'s three lines: L, then z₀ (4) and z₁ (4) appended
            # after every other controller state
            self.lip = lipschitz * float(G14.READINGS_G14["lipschitz_scale"])
            self.lv = self.nc
            self.nc += 8
        self.unread = {}  # group → its latest sample not yet read by a controller sample
        self.last_tick = {}  # group → the step of its latest sample
        self.p_stage = None  # the stage's true plant state (READINGS_G15 "levant_input")

    def initial_state(self):
        if self.levant:
            return G14.LevantClosedLoop.initial_state(self)
        return G13.Gap13ClosedLoop.initial_state(self)

    def measurement(self, p):
        self.p_stage = p
        return super().measurement(p)

    def adapt(self, law, xm, c, cdot, pd, m_p, saturated):
        if not self.levant:
            return G13.Gap13ClosedLoop.adapt(self, law, xm, c, cdot, pd, m_p, saturated)
        if READINGS_G15["levant_input"] == "true":
            # the differentiators on the true rates, the update laws on the measurement
            f = list(xm)
            for j in G14.RATES:
                f[j] = self.p_stage[j]
            return self._adapt_levant_on(f, law, xm, c, cdot, pd, m_p, saturated)
        return G14.LevantClosedLoop.adapt(self, law, xm, c, cdot, pd, m_p, saturated)

    def _adapt_levant_on(self, f, law, xm, c, cdot, pd, m_p, saturated):
        """LevantClosedLoop.adapt with the differentiators fed `f` (a sensitivity reading)."""
        acc = []
        for i, j in enumerate(G14.RATES):
            d0, d1 = G14.levant_rates(c[self.lv + i], c[self.lv + 4 + i], f[j], self.lip)
            cdot[self.lv + i], cdot[self.lv + 4 + i] = d0, d1
            acc.append(c[self.lv + 4 + i])
        pd_est = list(pd)
        pd_est[7], pd_est[9], pd_est[11], pd_est[5] = acc
        G13.Gap13ClosedLoop.adapt(self, law, xm, c, cdot, pd_est, m_p, saturated)

    def before_step(self, k, t, x, m_p):
        """golden13's per-step sensors (unchanged), then the counters of what a clock faster
        than the controller does: a controller sample reading a group sample older than itself,
        a group sample overwritten before a controller sample read it."""
        super().before_step(k, t, x, m_p)
        if k == 0:
            self.unread, self.last_tick = {}, {}
        M = self.env.rate_steps
        for g, (m, _) in self.clocks.items():
            if k % m == 0:
                if self.unread.get(g) and M is not None:
                    COUNT[f"{g} samples never read by a controller sample"] += 1
                self.unread[g], self.last_tick[g] = True, k
        if M is not None and k % M == 0:
            for g in self.clocks:
                if self.last_tick[g] < k:
                    COUNT[f"controller samples reading an older {g} sample"] += 1
                self.unread[g] = False


# ---------------------------------------------------------------------------------------------
# Cases: (Scenario keywords, preset, Env keywords, group clocks {group: (M_g, N_g)}, L or None)
# dt = 1e-4 s everywhere: 50 Hz = 200 steps, 400 Hz = 25, 500 Hz = 20, 1 kHz = 10,
# 2 kHz = 5, 10 kHz = 1
# ---------------------------------------------------------------------------------------------

# S2 cut to 1.2 s (as golden13: the recoil at 0.4 s, the x move from 0.5 s, the y move from
# 1.0 s; the pickup at 2 s after the end)
S2_12 = G13.S2_12
# S3 (S1 with rotor limits, recoil severity 0.1; the payload at 0.2 / 0.5 s): the rotors
# saturate at the start and in the recoil (README, s3_corrected)
S3 = dict(R.SHORT, recoil_severity=0.1)
# the four biases of the several-groups cases [m, m/s, rad, rad/s] (as s1_bias_latency_practical)
BIASES = dict(position=0.01, velocity=-0.02, attitude=0.002, rate=-0.005)
# position 50 Hz one sample late (20 ms), attitude 500 Hz two samples late (4 ms), the rates on
# the step's clock (10 kHz = 1/dt, latency 0); the velocity in the section's model (no clock:
# its bias an offset on each stage's true velocity)
SEVERAL = dict(position=(200, 1), attitude=(20, 2), rate=(1, 0))

CASES = {
    # 1. a group clock faster than the sample-and-hold controller: the controller at 400 Hz
    # (every 25 steps), the rates at 1 kHz (every 10 steps): of each 5 rate samples (5 ms) 2 or
    # 3 fall between two controller samples, only the latest is read (at 25 the one of step 20,
    # at 50 the one of the same step, at 75 that of 70)
    "gap15_s1_group_faster_than_rate_hz": (R.SHORT, "corrected", dict(rate_steps=25),
                                           dict(rate=(10, 0)), None),
    # 2. a group latency under rate_hz, counted in the group's own samples: the controller at
    # 500 Hz (every 20 steps), the attitude at 1 kHz three of its samples (3 ms) late, not
    # three controller samples (6 ms); a row every 100 steps (10 ms, every 5th controller
    # sample: on the 5 ms grid every other row falls between two controller samples, where this
    # reference logs the Ω_Φ of a law evaluation the controller does not make, README golden15
    # D1)
    "gap15_s1_group_latency_rate_hz": (dict(R.SHORT, log_every=100), "corrected",
                                       dict(rate_steps=20), dict(attitude=(10, 3)), None),
    # 3. several groups on different clocks and latencies at once, with constant biases, on S2
    # under `practical` (a bias with the oracle accelerations is refused)
    "gap15_s2_groups_practical": (S2_12, "practical", dict(bias=BIASES), SEVERAL, None),
    # the same under `corrected` with the Levant accelerations (not the oracle: allowed with
    # biases), L = 1e4 (golden14: no round-off amplification in the full recoil; L = 1e3 has
    # ~1e-7, errata N19)
    "gap15_s2_groups_levant": (S2_12, "corrected", dict(bias=BIASES), SEVERAL, 1e4),
    # 4. Levant on S2's position loop, `corrected`, no sensors, L = 1e4, with a 1 kg pickup at
    # 0.7 s (as pmabc_ref_env's S2 cases): without a payload β̂_z2 only chatters about its true
    # value 0 (max |β̂_z2| 1.2e-4 kg over 1.2 s, the reference's own drift 1.5e-10 of that scale)
    "gap15_s2_levant": (dict(S2_12, payload=[(0.7, 1.0)]), "corrected", dict(), {}, 1e4),
    # Levant under rotor limits: S3 (clamp allocation, recoil severity 0.1), L = 1e3
    "gap15_s3_levant": (S3, "corrected", dict(actuator="rotor_limited"), {}, 1000.0),
    # Levant with a sensor group: the rates on a 2 kHz clock (every 5 steps) one sample
    # (0.5 ms) late, differentiated as held (a staircase); S1 `corrected`, L = 1e3, recoil 0.3
    # (as gap14_s1_levant_sev03)
    "gap15_s1_levant_rate_group": (dict(R.SHORT, recoil_severity=0.3), "corrected", dict(),
                                   dict(rate=(5, 1)), 1000.0),
    # Levant under a 1 kHz sample-and-hold controller (every 10 steps): the differentiators are
    # controller states, integrated at dt with the measurement held (sensors.rs: "the
    # controller's own state is integrated over the period in sub-steps of dt with the
    # measurement held"), as pmabc_ref_env's dirty derivative under `rate_hz` is
    # (s1_rate_practical); S1 `corrected`, L = 1e3, recoil 0.3
    "gap15_s1_levant_rate_hz": (dict(R.SHORT, recoil_severity=0.3), "corrected",
                                dict(rate_steps=10), {}, 1000.0),
}


def make(case):
    kw, pre, ekw, clocks, lip = CASES[case]
    sw = R.preset(pre)
    if lip is not None:
        sw.accel = "levant"  # not "dirty": no dirty-derivative states
    return Gap15ClosedLoop(R.Scenario(**kw), sw, E.Env(**ekw), clocks, lip)


def columns(cl):
    return E.golden_columns(cl)


def about(c):
    kw, pre, ekw, clocks, lip = CASES[c]
    acc = f", accel = levant, lipschitz = {lip}" if lip is not None else ""
    return [f"golden data of case {c} (preset {pre}{acc}), written by "
            "tools/reference/pmabc_ref_gap15.py",
            "(an independent implementation written from the docs; regenerate with "
            "tools/reference/make_golden.sh)"]


def count(case):
    print(f"{case}: {dict(G13.COUNT | COUNT) or 'nothing counted'}; "
          f"Levant: {dict(G14.COUNT) or 'nothing counted'}")


def main(argv=None):
    return G11.pass_main(argv, __doc__, sorted(CASES), make, columns, about, count,
                         tables=(READINGS_G15, G13.READINGS_G13, G14.READINGS_G14))


if __name__ == "__main__":
    main()
