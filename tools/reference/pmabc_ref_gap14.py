#!/usr/bin/env python3
"""Independent reference, golden14 pass: the Levant differentiator for the DI accelerations.

Written, like the other parts, ONLY from docs/errata.md N19, the module doc (`//!` lines) of
crates/pmabc-core/src/control/differentiator.rs, the doc comment of `AccelSource::Levant` in
crates/pmabc-core/src/control/settings.rs, the spec §2.3 / §6.3 and `pmabc scenario print FILE
--explicit`; no Rust function body was read before every case was compared. The model
(`[controller.switches] accel = { kind = "levant", lipschitz = L }`):

  * one first-order differentiator per measured rate f ∈ (φ̇, θ̇, ψ̇, ż) (N19), in the
    homogeneous form of Levant 2003 eq. (8), n = 1:
        ż₀ = −λ₁L^{1/2}|z₀ − f|^{1/2}sgn(z₀ − f) + z₁,   ż₁ = −λ₀L sgn(z₀ − f),
    λ₀ = 1.1, λ₁ = 1.5 (N19), L [rad/s³, m/s³] the case's `lipschitz`;
  * the states z₀, z₁ are controller states integrated with the joint RK4 step, the right-hand
    side evaluated at every stage on the stage's measured rate f (as the dirty derivative's
    w is, pmabc_ref.py);
  * the DI term's accelerations (spec §2.3: D = kd|ẋ_r − r̈| + ki|x_r − ṙ|) are the states z₁
    (N19: "the estimate is the state z₁ … not ż₀"): φ̈, θ̈, ψ̈ in the three attitude channels
    and z̈ in the mass DI (42) (N19: one differentiator per rate including ż), in place of the
    oracle's plant accelerations;
  * z₀ starts at the first measurement f(0), z₁ at 0 (N19);
  * sgn(0) = 0 (spec §2.3 implementation notes, pmabc_ref.sgn), READINGS_G14["sgn0"].

It imports pmabc_ref.py and pmabc_ref_gap11.py (the drift method), whose models are
unchanged, and adds only the differentiator states (LevantClosedLoop), the cases and the
readings of the sensitivity experiments.

    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap14.py --case NAME \\
        --out F.csv [--golden] [--log-every N] [--count]
    tools/reference/.venv/bin/python tools/reference/pmabc_ref_gap14.py --drift CASE \\
        [READING=VALUE …]    # the case's own round-off drift, or another reading
"""

from __future__ import annotations

import collections
import math

import pmabc_ref as R
import pmabc_ref_gap11 as G11

LAMBDA0 = 1.1  # N19 (Levant's λ₀)
LAMBDA1 = 1.5  # N19 (Levant's λ₁)
RATES = (7, 9, 11, 5)  # φ̇, θ̇, ψ̇, ż in the plant state (x, ẋ, y, ẏ, z, ż, φ, φ̇, …)

# Evaluations where a differentiator's sign argument z₀ − f is exactly 0, or within 1e-12 of
# |f| + 1 (the round-off band, where two implementations may take different branches)
COUNT = collections.Counter()

# Readings for the sensitivity experiments (the docs' ones are the defaults):
# "sgn0": sgn(0) = "zero" (spec §2.3) or "one" (+1, as f64::signum(+0.0) would give);
# "z_accel": the mass DI's z̈ "levant" (N19: ż differentiated too) or "oracle" (the plant's z̈,
#   only the attitude rates differentiated);
# "estimate": the DI acceleration "z1" (N19) or "z0dot" (ż₀, with its square-root term);
# "lipschitz_scale": a factor on L (a 0.1 % change: 1.001)
READINGS_G14 = dict(sgn0="zero", z_accel="levant", estimate="z1", lipschitz_scale=1.0)


def sgn(v):
    if v == 0.0:
        return 1.0 if READINGS_G14["sgn0"] == "one" else 0.0
    return 1.0 if v > 0.0 else -1.0


def levant_rates(z0, z1, f, lip):
    """(ż₀, ż₁) of Levant 2003 eq. (8), n = 1, for the signal value f."""
    e = z0 - f
    s = sgn(e)
    if e == 0.0:
        COUNT["evaluations with z0 - f == 0"] += 1
    elif abs(e) <= 1e-12 * (abs(f) + 1.0):
        COUNT["evaluations with |z0 - f| <= 1e-12 (|f| + 1)"] += 1
    return -LAMBDA1 * math.sqrt(lip) * math.sqrt(abs(e)) * s + z1, -LAMBDA0 * lip * s


class LevantClosedLoop(R.ClosedLoop):
    """pmabc_ref's closed loop with the DI accelerations from four Levant differentiators:
    the states z₀ (4) then z₁ (4) appended after the other controller states."""

    def __init__(self, sc, sw, lipschitz, veh=None):
        super().__init__(sc, sw, veh)
        self.lip = lipschitz * float(READINGS_G14["lipschitz_scale"])
        self.lv = self.nc
        self.nc += 8

    def initial_state(self):
        x = super().initial_state()
        xm = self.measurement(x[:R.NPLANT])
        for i, j in enumerate(RATES):
            x[R.NPLANT + self.lv + i] = xm[j]  # z₀(0) = f(0)
            x[R.NPLANT + self.lv + 4 + i] = 0.0  # z₁(0) = 0
        return x

    def adapt(self, law, xm, c, cdot, pd, m_p, saturated):
        """The differentiators' rates, then pmabc_ref's update laws with the plant
        accelerations (the oracle's slot) replaced by the estimates."""
        acc = []
        for i, j in enumerate(RATES):
            z0, z1 = c[self.lv + i], c[self.lv + 4 + i]
            d0, d1 = levant_rates(z0, z1, xm[j], self.lip)
            cdot[self.lv + i], cdot[self.lv + 4 + i] = d0, d1
            acc.append(z1 if READINGS_G14["estimate"] == "z1" else d0)
        pd_est = list(pd)
        pd_est[7], pd_est[9], pd_est[11] = acc[0], acc[1], acc[2]
        if READINGS_G14["z_accel"] == "levant":
            pd_est[5] = acc[3]
        super().adapt(law, xm, c, cdot, pd_est, m_p, saturated)


# ---------------------------------------------------------------------------------------------
# Cases: (Scenario keywords, preset (with switch overrides), L)
# ---------------------------------------------------------------------------------------------
CASES = {
    # S1 under `corrected` with the Levant accelerations, L = 1000 (N19's measured choice)
    "gap14_s1_levant": (R.SHORT, "corrected", 1000.0),
    # the same under `practical` (nominal sign, composite mass law without mass DI, smooth
    # projection) with Levant in place of its dirty derivative
    "gap14_s1_levant_practical": (R.SHORT, "practical", 1000.0),
    # a larger L
    "gap14_s1_levant_1e4": (R.SHORT, "corrected", 1e4),
    # the first two at recoil severity 0.3 (as s1_emod)
    "gap14_s1_levant_sev03": (dict(R.SHORT, recoil_severity=0.3), "corrected", 1000.0),
    "gap14_s1_levant_practical_sev03": (dict(R.SHORT, recoil_severity=0.3), "practical",
                                        1000.0),
}


def make(case):
    kw, pre, lip = CASES[case]
    sw = R.preset(pre)
    sw.accel = "levant"  # not "dirty": no dirty-derivative states
    return LevantClosedLoop(R.Scenario(**kw), sw, lip)


def columns(cl):
    return R.golden_columns(cl.sc, cl.sw)


def about(c):
    kw, pre, lip = CASES[c]
    return [f"golden data of case {c} (preset {pre}, accel = levant, lipschitz = {lip}), "
            "written by tools/reference/pmabc_ref_gap14.py",
            "(an independent implementation written from the docs; regenerate with "
            "tools/reference/make_golden.sh)"]


def count(case):
    print(f"{case}: {dict(COUNT) or 'nothing counted'}")


def main(argv=None):
    return G11.pass_main(argv, __doc__, sorted(CASES), make, columns, about, count,
                         tables=(READINGS_G14,))


if __name__ == "__main__":
    main()
