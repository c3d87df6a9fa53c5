#!/usr/bin/env python3
"""Independent reference, golden13 pass: a sensor group on its own clock.

Written, like the other parts, ONLY from docs/scenarios.md ("Wind and sensors", the bullet "A
group on its own clock", and the sensors' clock `sample_hz` of the section), the module doc
(`//!` lines) of crates/pmabc-sim/src/sensors.rs, the doc comments (`///`) of
crates/pmabc-sim/src/scenario/env.rs `SensorSpec` / `ChannelSpec` and `pmabc scenario print
FILE --explicit`; no Rust function body was read before every case was compared. The model,
deterministic part only (noise 0, bias walk 0, a constant bias b allowed):

  * a group g (`position` x, y, z; `velocity`; `attitude` φ, θ, ψ; `rate` φ̇, θ̇, ψ̇) with
    `sample_hz` is sampled every M_g = 1/(sample_hz·dt) steps, at the step starts
    t_j = j·M_g·dt: y_j = x(t_j) + b (the true state at the sample time, no stage value);
  * the controller sees that sample **held** until the next one (at every RK stage of every
    step in between: "the reading of a slow sensor, not a continuous state plus a held
    error"), `latency` N_g of the group's own samples late: y_{j−N_g}, y₀ before N_g samples
    exist (sensors.rs: "a ring buffer of N + 1 measurements"); default N_g = 0;
  * its states leave the section's model: `[sensors]`' clock (`sample_hz`, `rate_hz` or every
    step) and `latency` apply to the other groups only;
  * the section's own clock `sample_hz` (controller continuous): a sample every M_s steps,
    what was drawn held until the next; with latency N_s the delayed measurement y_{j−N_s}
    itself is held, with N_s = 0 the (zero) noise and the bias are an offset on each stage's
    true state (sensors.rs: "with no latency the noise and bias are an *offset*");
  * under a sample-and-hold controller (`rate_hz`, pmabc_ref_env's model) each controller
    sample reads the group's latest (delayed) sample, that of the same instant included when
    the two clocks tick together; between the controller's samples the group still ticks, and
    what it drew is seen at the controller's next sample (the controller's measurement,
    group values included, is held over its period).

It imports pmabc_ref.py, pmabc_ref_env.py and pmabc_ref_gap11.py (the drift method), whose
models are unchanged, and adds only the group clocks (Gap13ClosedLoop, a pmabc_ref_env
EnvClosedLoop whose `measurement` hook substitutes the groups' held samples), the section's
`sample_hz` with latency, the cases and the sensitivity readings:

  1. S2 (the position loop, 1.2 s: the recoil at 0.4 s, the x move from 0.5 s, the y move
     from 1.0 s) with a 200 Hz position fix one sample late, under `corrected`; and the same
     with a constant position bias under `practical` (a bias with the oracle accelerations is
     refused);
  2. S1 with `[sensors] sample_hz = 1000, latency = 1` and the attitude on its own 500 Hz
     clock, 2 samples late;
  3. S1 with a 1 kHz sample-and-hold controller and the rates on a 400 Hz clock (every other
     rate sample between two controller samples);
  4. S1 with the rates on the step's own clock (sample_hz = 1/dt = 10 kHz, latency 0): the
     sample at each step's start held over its RK stages.

    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap13.py --case NAME \\
        --out F.csv [--golden] [--log-every N] [--count]
    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap13.py --drift CASE \\
        [READING=VALUE …]    # the case's own round-off drift, or another reading
"""

from __future__ import annotations

import collections

import pmabc_ref as R
import pmabc_ref_env as E
import pmabc_ref_gap11 as G11

# sensors.rs: the state indices of each group in the plant state (x, ẋ, y, ẏ, z, ż, φ, φ̇, …)
GROUPS = {"position": (0, 2, 4), "velocity": (1, 3, 5), "attitude": (6, 8, 10),
          "rate": (7, 9, 11)}

# What the cases exercise: the groups' samples taken, the RK-stage evaluations where a group's
# held sample differs from the stage's true state + bias (the feature acting), the controller
# samples that read a group
COUNT = collections.Counter()

# Readings for the sensitivity experiments (the case as defined is the default):
# "group_clock": "case", or "ignored" (every group follows the section's model: its sample_hz
#   and latency dropped, its bias kept);
# "group_latency": "case" or an integer replacing every group's latency;
# "group_hold": "held" (the sample held) or "offset" (the stage's true state plus the error
#   drawn at the sample, i.e. with noise 0 the continuous state plus the bias);
# "rate_read": "latest" (a controller sample reads a group sample of the same instant) or
#   "previous" (only the samples before it);
# "group_bias": "case" or "0" (a clocked group's constant bias dropped from its samples)
READINGS_G13 = dict(group_clock="case", group_latency="case", group_hold="held",
                    rate_read="latest", group_bias="case")


class Gap13ClosedLoop(E.EnvClosedLoop):
    """pmabc_ref_env's closed loop with sensor groups on their own clocks.

    `clocks`: {group: (M_g [steps], N_g [its samples])}; `section_steps`: the section's
    `sample_hz` period M_s [steps] or None, with `section_latency` N_s [its samples] (the
    Env's own `latency` then stays 0: it counts steps or controller samples)."""

    def __init__(self, sc, sw, env, clocks, section_steps=None, section_latency=0, veh=None):
        super().__init__(sc, sw, env, veh)
        self.clocks = dict(clocks)
        if READINGS_G13["group_clock"] == "ignored":
            self.clocks = {}
        if READINGS_G13["group_latency"] != "case":
            self.clocks = {g: (m, int(READINGS_G13["group_latency"]))
                           for g, (m, _) in self.clocks.items()}
        self.section_steps = section_steps
        self.section_latency = section_latency
        if section_steps is not None and (env.rate_steps is not None or env.latency):
            raise ValueError("the section's sample_hz excludes rate_hz; its latency is "
                             "section_latency")
        self.rings = {}  # group → its samples y_0, y_1, … (the whole list: no noise to draw)
        self.gval = {}  # group → the (delayed) sample the controller sees now
        self.gread = {}  # under rate_hz: the group values read at the last controller sample

    def group_sample(self, g, x):
        """y_j = x(t_j) + b on the group's states (the group's constant bias)."""
        b = self.env.bias.get(g, 0.0) if READINGS_G13["group_bias"] == "case" else 0.0
        return [x[i] + b for i in GROUPS[g]]

    def before_step(self, k, t, x, m_p):
        """The groups tick first (a sample at every M_g-th step start; the one N_g samples
        back is what the controller sees), then the section's clock (sample_hz with latency),
        then pmabc_ref_env's per-step environment (the wind, the per-step latency, the
        sample-and-hold controller, which reads the groups' latest samples)."""
        if k == 0:
            self.rings = {g: [] for g in self.clocks}
            self.gval, self.gread = {}, {}
        M = self.env.rate_steps
        read = M is not None and k % M == 0
        if read and READINGS_G13["rate_read"] == "previous":
            self.gread = dict(self.gval)
        for g, (m, n) in self.clocks.items():
            if k % m == 0:
                ring = self.rings[g]
                ring.append(self.group_sample(g, x))
                COUNT[f"{g} samples"] += 1
                if M is not None and k % M != 0:
                    COUNT[f"{g} samples between two controller samples"] += 1
                self.gval[g] = ring[max(0, len(ring) - 1 - n)]
        if read and READINGS_G13["rate_read"] == "latest":
            self.gread = dict(self.gval)
        if read and self.clocks:
            COUNT["controller samples reading a group"] += 1
        super().before_step(k, t, x, m_p)
        if self.section_steps is not None:
            if k == 0:
                self.sec_samples = []
            if k % self.section_steps == 0:
                self.sec_samples.append(self.sample(x))
                if self.section_latency > 0:
                    n = self.section_latency
                    self.meas = self.sec_samples[max(0, len(self.sec_samples) - 1 - n)]

    def measurement(self, p):
        """The section's measurement (pmabc_ref_env: held, delayed or offset) with each clocked
        group's states replaced by its held (delayed) sample; under rate_hz the values read at
        the controller's last sample."""
        base = super().measurement(p)
        if not self.clocks:
            return base
        vals = self.gread if self.env.rate_steps is not None else self.gval
        y = list(base)
        for g, v in vals.items():
            idx = GROUPS[g]
            if READINGS_G13["group_hold"] == "offset":
                b = self.env.bias.get(g, 0.0)
                v = [p[i] + b for i in idx]
            for i, val in zip(idx, v):
                y[i] = val
            if any(val != p[i] + self.env.bias.get(g, 0.0) for i, val in zip(idx, v)):
                COUNT[f"evaluations with {g}'s held sample ≠ the stage's x + b"] += 1
        return y


# ---------------------------------------------------------------------------------------------
# Cases: (Scenario keywords, preset, Env keywords, group clocks, section clock)
# dt = 1e-4 s everywhere: 200 Hz = 50 steps, 250 Hz = 40, 500 Hz = 20, 1 kHz = 10, 10 kHz = 1
# ---------------------------------------------------------------------------------------------

# S2 (spec §4.6: the position loop; x quintic 0 → 1 m from 0.5 s, y 0 → −1 m from 1.0 s, both
# over 3 s; the recoil at 0.4 s), cut to 1.2 s; the pickup at 2 s is after the end (left out)
S2_12 = dict(duration=1.2, position=True, payload=[], log_every=50)

CASES = {
    # 1. a 200 Hz position fix, one sample (5 ms) late
    "gap13_s2_position_fix": (S2_12, "corrected", dict(), dict(position=(50, 1)), None),
    # the same with a constant 1 cm bias on the fix (practical: a bias with the oracle
    # accelerations of `corrected` is refused)
    "gap13_s2_position_fix_bias": (S2_12, "practical", dict(bias=dict(position=0.01)),
                                   dict(position=(50, 1)), None),
    # 2. the section's 1 kHz clock one sample late, the attitude on 500 Hz two samples late
    "gap13_s1_group_beside_clock": (R.SHORT, "corrected", dict(), dict(attitude=(20, 2)),
                                    (10, 1)),
    # 3. a 1 kHz sample-and-hold controller, the rates on a 400 Hz clock (every 25 steps: every
    # other rate sample falls between two controller samples and is read at the next one; at
    # 250 Hz, the brief's example, the held rates make `corrected` diverge at 48 ms, and its
    # samples would all coincide with controller samples)
    "gap13_s1_group_rate_hz": (R.SHORT, "corrected", dict(rate_steps=10), dict(rate=(25, 0)),
                               None),
    # 4. the rates on the step's own clock (10 kHz = 1/dt, latency 0)
    "gap13_s1_group_step_clock": (R.SHORT, "corrected", dict(), dict(rate=(1, 0)), None),
}


def make(case):
    kw, pre, ekw, clocks, section = CASES[case]
    steps, lat = section if section is not None else (None, 0)
    return Gap13ClosedLoop(R.Scenario(**kw), R.preset(pre), E.Env(**ekw), clocks, steps, lat)


def columns(cl):
    return E.golden_columns(cl)


def about(c):
    return [f"golden data of case {c} (preset {CASES[c][1]}), written by "
            "tools/reference/pmabc_ref_gap13.py",
            "(an independent implementation written from the docs; regenerate with "
            "tools/reference/make_golden.sh)"]


def count(case):
    print(f"{case}: {dict(COUNT) or 'nothing counted'}")


def main(argv=None):
    return G11.pass_main(argv, __doc__, sorted(CASES), make, columns, about, count,
                         tables=(READINGS_G13,))


if __name__ == "__main__":
    main()
