#!/usr/bin/env python3
"""Independent reference, Dormand–Prince part: `[integrator] kind = "dopri5"`.

Written from the specification text only: the module docs of crates/pmabc-sim/src/integrate.rs
("Dormand–Prince 5(4): the algorithm of Dopri5::integrate" and "How the runner drives it"),
docs/scenarios.md ("The `dopri5` integrator"), and the cited textbook (Hairer, Nørsett &
Wanner, Solving ODEs I, §II.4 (4.10)-(4.13) and Table 5.2, whose coefficients are typed here
from the table, as rationals). No Rust function body was consulted while writing it (README
"Dormand–Prince (golden8)" says how that separation was kept and where it is weaker).

The closed loop is pmabc_ref.ClosedLoop.rhs, unchanged: `Dopri5ClosedLoop` only replaces the
fixed-step RK4 of `run` by one adaptive Dormand–Prince integration per dt interval:

  * one integrator for the run, initial guess dt, smallest guess after a rejection 1e-4·dt;
  * per interval [k·dt, (k+1)·dt]: the payload of step k, the hold of t_k (`before_step`), the
    row logged at t_k, then the adaptive integration landing exactly on (k+1)·dt, then the
    discrete re-projection (`after_step`) on the interval's end state;
  * trial step h = min(guess, t₁ − t); it is the last step iff guess ≥ t₁ − t, then h = t₁ − t
    and the new time is t₁ itself;
  * err = √((1/48)·Σ (εᵢ/scᵢ)²) over pmabc's 48 closed-loop slots (the reference's slots are
    a subset; the others are 0 with derivative 0, so they add 0 to the sum but count in 48),
    scᵢ = atol + rtol·max(|xᵢ|, |x₅ᵢ|); a non-finite err counts as 1e10;
  * accept iff err ≤ 1; fac = 5 if err = 0 else min(5, max(0.2, 0.9·err^(−1/5)));
  * after an accepted step that is not the call's last, guess = h·fac; after an accepted last
    step the guess is unchanged; after a rejection guess = h·fac, and a guess below h_min is
    the failure (the run stops with integrator_failure at t_k);
  * k₁ evaluated afresh at every call, FSAL within a call.

    tools/reference/.venv/bin/python tools/reference/pmabc_ref_dopri5.py --case dopri5_s1_corrected --out f.csv [--golden]
    tools/reference/.venv/bin/python tools/reference/pmabc_ref_dopri5.py --roundoff dopri5_s1_corrected
    tools/reference/.venv/bin/python tools/reference/pmabc_ref_dopri5.py --margins dopri5_s1_corrected
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction as F

import pmabc_ref as R
import roundoff

# pmabc's closed-loop state length: 12 plant states, 32 controller slots, 4 rotor slots
# (integrate.rs module docs: "In the runner N = N_CL = 48").
N_NORM = 48
# runner: h_min = DOPRI_MIN_STEP·dt with DOPRI_MIN_STEP = 1e-4 (docs/scenarios.md: "a substep
# below 1e-4·dt" is the failure)
MIN_STEP = 1e-4

# HNW Table 5.2 (Dormand–Prince 5(4)), typed from the table as fractions; the floats are the
# correctly rounded values of the rationals.
_C = [F(0), F(1, 5), F(3, 10), F(4, 5), F(8, 9), F(1), F(1)]
_A = [
    [],
    [F(1, 5)],
    [F(3, 40), F(9, 40)],
    [F(44, 45), F(-56, 15), F(32, 9)],
    [F(19372, 6561), F(-25360, 2187), F(64448, 6561), F(-212, 729)],
    [F(9017, 3168), F(-355, 33), F(46732, 5247), F(49, 176), F(-5103, 18656)],
]
_B = [F(35, 384), F(0), F(500, 1113), F(125, 192), F(-2187, 6784), F(11, 84), F(0)]
_BHAT = [F(5179, 57600), F(0), F(7571, 16695), F(393, 640), F(-92097, 339200), F(187, 2100),
         F(1, 40)]
# consistency of the table (exact arithmetic): rows of A sum to c, both weight sets sum to 1
assert all(sum(r) == c for r, c in zip(_A, _C))
assert sum(_B) == 1 and sum(_BHAT) == 1
C = [float(c) for c in _C]
A = [[float(a) for a in r] for r in _A]
B = [float(b) for b in _B]
E = [float(b - bh) for b, bh in zip(_B, _BHAT)]  # e = b − b̂, exact then rounded once


def weighted(ks, ws):
    """Σⱼ wⱼ·kⱼ component by component, skipping the zero weights (left to right)."""
    n = len(ks[0])
    out = [0.0] * n
    for k, w in zip(ks, ws):
        if w != 0.0:
            for i in range(n):
                out[i] += w * k[i]
    return out


def weighted_reassociated(ks, ws):
    """The same sum right to left: equal in exact arithmetic, ~1 ulp apart in floats."""
    return weighted(ks[::-1], ws[::-1])


class DopriFailure(Exception):
    def __init__(self, t, h):
        super().__init__(f"step guess {h} below h_min at t = {t}")
        self.t, self.h = t, h


class Dopri5:
    """The integrator of the integrate.rs spec; `trace` collects one record per trial step
    (for the robustness margins): (t, h, err, last, accepted, guess before the step, t₁ − t)."""

    # the step controller's constants (integrate.rs module docs); class attributes so that
    # the sensitivity runs (`--sensitivity`) can change one of them
    SAFETY, EXPONENT, FAC_MIN, FAC_MAX = 0.9, 0.2, 0.2, 5.0
    NORM_DIM = N_NORM
    GUESS_FROM_LAST = False  # an accepted last step leaves the guess unchanged

    def __init__(self, rtol, atol, h0, h_min, wsum=weighted):
        self.rtol, self.atol, self.h, self.h_min = rtol, atol, h0, h_min
        self.accepted = self.rejected = 0
        self.wsum = wsum
        self.trace = []

    def integrate(self, f, t0, x0, t1):
        if not self.h > 0.0:  # a guess that could never advance (integrate.rs docs)
            raise DopriFailure(t0, self.h)
        t, x = t0, list(x0)
        k1 = f(t, x)
        n = len(x)
        while t < t1:
            rem = t1 - t
            last = self.h >= rem
            h = rem if last else self.h
            ks = [k1]
            for s in range(1, 6):
                inc = self.wsum(ks, A[s])
                ks.append(f(t + C[s] * h, [x[i] + h * inc[i] for i in range(n)]))
            inc = self.wsum(ks, B[:6])
            x5 = [x[i] + h * inc[i] for i in range(n)]
            t_new = t1 if last else t + h
            k7 = f(t_new, x5)
            eps = self.wsum(ks + [k7], E)
            acc = 0.0
            for i in range(n):
                sc = self.atol + self.rtol * max(abs(x[i]), abs(x5[i]))
                q = h * eps[i] / sc
                acc += q * q
            err = math.sqrt(acc / self.NORM_DIM)
            if not math.isfinite(err):
                err = 1e10
            fac = self.FAC_MAX if err == 0.0 else min(
                self.FAC_MAX, max(self.FAC_MIN, self.SAFETY * err ** -self.EXPONENT))
            ok = err <= 1.0
            self.trace.append((t, h, err, last, ok, self.h, rem))
            if ok:
                t, x, k1 = t_new, x5, k7
                self.accepted += 1
                if not last or self.GUESS_FROM_LAST:
                    self.h = h * fac
            else:
                self.rejected += 1
                self.h = h * fac
                if self.h < self.h_min:
                    raise DopriFailure(t, self.h)
        return x


class Dopri5ClosedLoop(R.ClosedLoop):
    """pmabc_ref.ClosedLoop with `run` flown by Dormand–Prince per dt interval (module doc)."""

    def __init__(self, sc, sw, rtol, atol, wsum=weighted):
        super().__init__(sc, sw)
        self.rtol, self.atol, self.wsum = rtol, atol, wsum
        self.dopri = None

    def run(self, combine=None):
        """pmabc_ref.ClosedLoop.run with one integrator for the whole run (its step guess
        carries over from interval to interval), first guess dt, h_min = MIN_STEP·dt."""
        dt = self.sc.dt
        self.dopri = Dopri5(self.rtol, self.atol, dt, MIN_STEP * dt, self.wsum)
        return super().run(combine)

    def advance(self, k, t, x, m_p, dt, combine):
        """The interval [k·dt, (k + 1)·dt] by Dormand–Prince, the payload held at m_p; a
        failure (a step below h_min) stops the run, reported at t_k as pmabc does."""
        t1 = (k + 1) * dt
        try:
            return self.dopri.integrate(lambda ts, xs: self.rhs(ts, xs, m_p), t, x, t1)
        except DopriFailure as e:
            print(f"integrator_failure at t = {t} ({e})", file=sys.stderr)
            return None


# The golden cases: (scenario, preset, rtol, atol). Their pmabc scenario files are
# crates/pmabc-sim/tests/golden/<name>.toml (the RK4 case's file with the integrator line).
DEFAULT_TOL = (1e-8, 1e-10)  # docs/scenarios.md defaults
CASES = {
    # S1 `abc`, 0.6 s, the SHORT events (pickup 0.2 s, recoil 0.4 s, drop 0.5 s), the default
    # tolerances: rejections in the first steps, then mostly one step of dt per interval
    "dopri5_s1_abc": (R.SHORT, "abc") + DEFAULT_TOL,
    # the recoil fired off the grid (t0 = 0.400037 s, inside an interval, so the pulse's kinks
    # fall inside substeps) and the payload events off the grid (0.20003 s, 0.50007 s: from
    # step ceil(t/dt)), rtol 1e-9, atol 1e-11: substeps in many intervals
    "dopri5_s1_abc_offgrid": (dict(R.SHORT, recoil_t0=0.400037,
                                   payload=[(0.20003, 1.0), (0.50007, 0.0)]),
                              "abc", 1e-9, 1e-11),
    # dt = 1 ms with the default tolerances: the step control works in every interval
    "dopri5_s1_abc_dt1ms": (dict(R.SHORT, dt=1e-3, log_every=5), "abc") + DEFAULT_TOL,
    # `practical` (smooth projection, nominal-prior DI sign, dirty derivatives, composite
    # mass law), 0.6 s, default tolerances
    "dopri5_s1_practical": (R.SHORT, "practical") + DEFAULT_TOL,
}


def make(name, wsum=weighted):
    kw, pre, rtol, atol = CASES[name]
    return Dopri5ClosedLoop(R.Scenario(**kw), R.preset(pre), rtol, atol, wsum)


def about(name):
    kw, pre, rtol, atol = CASES[name]
    return [f"golden data of case {name} (preset {pre}, integrator dopri5 rtol {rtol} atol "
            f"{atol}), written by tools/reference/pmabc_ref_dopri5.py",
            "(an independent implementation written from the integrate.rs module docs; "
            "regenerate with tools/reference/make_golden.sh)"]


def margins(name):
    """How far each decision of the step control is from its threshold: accept (err ≤ 1) and
    last (guess ≥ t₁ − t). Round-off moves err by ~1e-10 relative at most (README), so a
    margin well above that cannot flip."""
    cl = make(name)
    cl.run()
    d = cl.dopri
    tr = d.trace
    errs = [e for (_, _, e, _, _, _, _) in tr]
    near = min(tr, key=lambda r: abs(math.log(r[2])) if r[2] > 0 else math.inf)
    last_m = [abs(g - rem) / rem for (_, _, _, _, _, g, rem) in tr]
    print(f"{name}: {len(tr)} trial steps, {d.accepted} accepted, {d.rejected} rejected; "
          f"err in [{min(errs):.3e}, {max(errs):.3e}]")
    print(f"  closest to the accept threshold: err = {near[2]:.6f} at t = {near[0]:.6f} "
          f"(|ln err| = {abs(math.log(near[2])):.3e})")
    # a guess still exactly dt (never changed by arithmetic) against t₁ − t is decided on
    # the same bits by both sides ((k+1)·dt − k·dt, IEEE): no round-off tie; only guesses that
    # came from h·fac can tie
    moved = [j for j in range(len(tr)) if tr[j][5] != cl.sc.dt]
    ties = sum(1 for r in tr if r[5] == cl.sc.dt and r[5] < r[6])
    print(f"  guess exactly dt below t1 − t (then not the last step): {ties} trial steps")
    if moved:
        i = min(moved, key=lambda j: last_m[j])
        print(f"  closest 'last step' decision of a computed guess: |guess − (t1 − t)|/(t1 − t)"
              f" = {last_m[i]:.3e} at t = {tr[i][0]:.6f} ({len(moved)} such trial steps)")
    return d


def roundoff_main(name, every=10):
    """The reference against itself with every weighted sum of the tableau re-associated
    (right to left): the closed loop's round-off drift under Dormand–Prince, and whether the
    accepted-step sequence changed."""
    every = int(every)
    a_cl, b_cl = make(name), make(name, weighted_reassociated)
    a_cl.sc.log_every = b_cl.sc.log_every = every
    ra, rb = a_cl.run(), b_cl.run()
    cols = [c for c in R.golden_columns(a_cl.sc, a_cl.sw) if c != "t"]
    v, c = roundoff.worst_drift(ra, rb, cols)
    ta, tb = a_cl.dopri.trace, b_cl.dopri.trace
    # the decisions (last?, accepted?) of every trial step, in order
    same = [(r[3], r[4]) for r in ta] == [(r[3], r[4]) for r in tb]
    print(f"{name}: re-associated vs as written, worst {v:.3e} ({c}); trial steps "
          f"{len(ta)} vs {len(tb)}, accepted {a_cl.dopri.accepted} vs {b_cl.dopri.accepted}; "
          f"same decisions: {same}")
    if same:
        hs = max(abs(p[1] - q[1]) / p[1] for p, q in zip(ta, tb))
        near = [abs(p[2] - q[2]) / p[2] for p, q in zip(ta, tb) if 0.1 <= p[2] <= 10.0]
        print(f"  largest relative difference of a trial step {hs:.3e}; of err where "
              f"0.1 <= err <= 10 ({len(near)} trial steps): {max(near, default=0.0):.3e}")
        # per trial step: distance of err from the threshold in units of its round-off change
        ratio = min((abs(p[2] - 1.0) / max(abs(p[2] - q[2]), 1e-300), p[0], p[2])
                    for p, q in zip(ta, tb))
        print(f"  smallest |err − 1| / |Δerr| = {ratio[0]:.3e} (t = {ratio[1]:.6f}, "
              f"err = {ratio[2]:.6f})")


VARIANTS = {
    "safety 0.8": dict(SAFETY=0.8),
    "exponent 1/4": dict(EXPONENT=0.25),
    "facmax 10": dict(FAC_MAX=10.0),
    "facmin 0.1": dict(FAC_MIN=0.1),
    "norm over the used slots": "used",
    "guess updated by the last step": dict(GUESS_FROM_LAST=True),
}


def sensitivity_main(name, every=10):
    """The reference against itself with one rule of the step control read otherwise: how
    far each reading moves the case (max |Δ|/max|column|), i.e. what the golden test sees."""
    every = int(every)
    base = make(name)
    base.sc.log_every = every
    ra = base.run()
    cols = [c for c in R.golden_columns(base.sc, base.sw) if c != "t"]
    for label, v in VARIANTS.items():
        cl = make(name)
        cl.sc.log_every = every
        if v == "used":
            v = dict(NORM_DIM=NPLANT_USED(cl))
        saved = {k: getattr(Dopri5, k) for k in v}
        for k, val in v.items():
            setattr(Dopri5, k, val)
        try:
            rb = cl.run()
        finally:
            for k, val in saved.items():
                setattr(Dopri5, k, val)
        d, c = roundoff.worst_drift(ra, rb, cols)
        print(f"{name}: {label:32s} {d:.3e} ({c}); {cl.dopri.accepted} accepted, "
              f"{cl.dopri.rejected} rejected (as written {base.dopri.accepted}, "
              f"{base.dopri.rejected}); rows {len(rb)}/{len(ra)}")


def NPLANT_USED(cl):
    """The reference's own state length (12 plant states + the law's slots)."""
    return R.NPLANT + cl.nc


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--roundoff":
        return roundoff_main(*argv[1:])
    if argv and argv[0] == "--sensitivity":
        return sensitivity_main(*argv[1:])
    if argv and argv[0] == "--margins":
        return margins(argv[1])
    R.case_main(argv, __doc__, sorted(CASES), make,
                lambda cl: R.golden_columns(cl.sc, cl.sw), about)


if __name__ == "__main__":
    main()
