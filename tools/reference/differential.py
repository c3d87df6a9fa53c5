#!/usr/bin/env python3
"""Differential campaign: pmabc against the independent reference on sampled sweep runs.

The golden cases of `pmabc_ref.py` fly nominal values. This tool takes the runs a sweep
samples (`pmabc sweep examples/sweeps/paper.toml --runs K --out DIR`; DIR/runs.csv holds every
sampled value per run) and flies each of them twice for a short horizon:

(a) pmabc, on a scenario file written here: S1 (crates/pmabc-sim/scenarios/s1.toml) with the
    sampled values and the sweep's [[fixed]] dt, checked with `pmabc scenario print
    --explicit` (the explicit file is parsed only to check the values derived here, never
    to build the reference's case);
(b) the reference, built from the sampled values only: `pmabc_ref.Scenario` and
    `pmabc_ref.preset`, flown by `SampledClosedLoop`, a subclass of `pmabc_ref.ClosedLoop`
    that adds what the paper sweep varies and the reference lacks (see below);

and compares the two logs column by column, each column scaled by its max |value| over the run,
as compare.py does. Every run is also flown by the reference a second time with the RK4 sum
re-associated (roundoff.py's `reassociated`), which measures the run's own round-off
amplification: the yardstick for the agreement.

What SampledClosedLoop adds (written from docs/scenarios.md "[controller.model] is the
controller's nominal model of the vehicle", the doc comment of `PmabcSettings::model` in
crates/pmabc-core/src/control/settings.rs — "m_o, g, k, b, l, Ω_max (for Ω_Φ), the inertias and
I_m (for the projection radii, boxes and nominal priors), h_g, m_b, m_g (for Q)" — and of
`Truth` in control/mod.rs — the oracle's truth is the physical vehicle's β and the payload m_p,
"β_z2 = m_p/Δ_z" — and errata N4/N12; no Rust code body was read for it):

* per-axis (45) amplitudes A_φ, A_θ, A_ψ: `pmabc_ref.Scenario` has one amplitude for all three
  axes; the reference flies A_ψ there and the roll and pitch differences (A_ψ − A_φ)·sin ωt,
  (A_ψ − A_θ)·sin ωt are added to the recoil torque terms d_φ, d_θ the plant subtracts
  (`pmabc_ref.recoil` is wrapped for that, in this process only), so the plant's φ̈ and θ̈, and
  with them the oracle accelerations of the DI terms, carry A_φ·sin ωt and A_θ·sin ωt (to one
  rounding of the sum);
* the controller's model (ix, iy, iz, m_o) apart from the plant's (Table 1): the projection
  radii β_M = 1.5‖β_model‖, the nominal priors β_nom = prior·β_model (the `practical` DI sign)
  and the e-modification's β_nom come from the model; the oracle signs keep the physical β.
  The model's m_o enters the law ((39), the composite law's ε, y_f(0) = m_o·g of N4): the
  reference's vehicle carries the model's m_o and the plant's true mass is restored through
  the payload the plant flies (m_p + m_o,true − m_o,model); the oracle mass sign of
  `corrected` is then re-evaluated against the true payload, sgn(m_p/Δ_z − β̂_z2) (`Truth`),
  by recomputing the corrected mass law (42) [C] below (`mass_truth = "payload"`), or kept
  against the whole mass error (m_p + Δm_o)/Δ_z (`mass_truth = "total"`, the other reading);
* the initial attitude φ(0), θ(0) (rates 0; the filters of the measured rates start at 0 = the
  first measurement, N18).

Usage (from the repository root; the release pmabc in $CARGO_TARGET_DIR or target/):

    tools/reference/.venv/bin/python tools/reference/differential.py \\
        --runs-csv DIR/runs.csv --out OUT [--horizon 1.5] [--payload-inside ID,ID,…]
        [--only ID,…] [--jobs 2]

writes OUT/run_<i>/{scenario.toml, timeseries.csv (pmabc), ref.csv, ref_reassoc.csv} and
OUT/summary.csv (one line per run), and prints the table. The frozen golden cases
(`DIFF_CASES`): `--golden NAME OUT.csv [OUT.toml]` (make_golden.sh; OUT.csv "-": the scenario
only), `--case NAME OUT.csv LOG_EVERY` (the full log), `--roundoff [NAME…]` (the case against
itself, RK4 re-associated), `--sensitivity [NAME…]` (the other readings, `READINGS`);
`--selftest` (with a nominal model SampledClosedLoop flies ClosedLoop bit for bit).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
from multiprocessing import Pool

import numpy as np

import compare as compare_py
import pmabc_ref as R
from roundoff import reassociated

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SWEEP = os.path.join(ROOT, "examples", "sweeps", "paper.toml")

# the paper sweep's sampled keys (examples/sweeps/paper.toml), as runs.csv names them
K_MASS = "events.payload[0].mass"
K_T_UP = "events.payload[0].t"
K_T_DROP = "events.payload[1].t"
K_AMP = ["disturbances.sinusoid.amplitude[0]", "disturbances.sinusoid.amplitude[1]",
         "disturbances.sinusoid.amplitude[2]"]
K_OMEGA = "disturbances.sinusoid.omega"
K_SEV = "disturbances.recoil[0].severity"
K_T0 = "disturbances.recoil[0].t0"
K_MODEL = {f: "controller.model." + f for f in ("ix", "iy", "iz", "m_o")}
K_PHI0, K_THETA0 = "initial.phi", "initial.theta"
K_PRESET = "controller.preset"
# runs.csv holds the value each run flies (for `mode = "scale"` the base value times the draw:
# controller.model.ix ≈ 0.0085, and the sampled ω reaches 2.0026 > the draw's upper bound 2.0)
PLANT = R.Vehicle()  # Table 1, the true vehicle of S1


# ---------------------------------------------------------------------------------------------
# The reference side
# ---------------------------------------------------------------------------------------------

_recoil = R.recoil


def _recoil_with_axis_amplitudes(veh, sc, t):
    """pmabc_ref.recoil plus the per-axis (45) amplitude differences (module docstring)."""
    d_phi, d_th = _recoil(veh, sc, t)
    amps = getattr(sc, "amps", None)
    if amps is None:
        return d_phi, d_th
    s = math.sin(sc.dist_omega * t)
    return d_phi + (sc.dist_amp - amps[0]) * s, d_th + (sc.dist_amp - amps[1]) * s


R.recoil = _recoil_with_axis_amplitudes  # the reference's rhs looks `recoil` up at call time


class SampledClosedLoop(R.ClosedLoop):
    """pmabc_ref.ClosedLoop with a controller model apart from the plant and an initial
    attitude (module docstring). `model` = dict(ix, iy, iz, m_o) of the controller."""

    def __init__(self, sc, sw, model, initial=(0.0, 0.0), mass_truth="payload",
                 model_sets="model", event_rule="ceil", yf0="model"):
        super().__init__(sc, sw, R.Vehicle(m_o=model["m_o"]))
        if event_rule == "round":
            # the rule before N12 (a sensitivity experiment): an event at step round(t/dt)
            self.events = sorted((int(round(t / sc.dt)), m) for t, m in sc.payload)
        self.yf0 = yf0
        if model_sets == "plant":
            # the other reading (a sensitivity experiment): radii and priors of the plant's β
            model = dict(model, ix=PLANT.ix, iy=PLANT.iy, iz=PLANT.iz)
        self.dm = PLANT.m_o - model["m_o"]  # the plant's mass beyond the model's [kg]
        self.mass_truth = mass_truth
        self.initial = initial
        self._mp_true = 0.0
        mv = R.Vehicle(ix=model["ix"], iy=model["iy"], iz=model["iz"])
        b_phi = [mv.ix, mv.iy - mv.iz, mv.i_m]
        b_th = [mv.iy, mv.iz - mv.ix, self.gyro_sign * mv.i_m]
        b_psi = [mv.iz, mv.ix - mv.iy]
        rm = self.gn.rho_m
        self.bm_phi = rm * math.sqrt(sum(b * b for b in b_phi))
        self.bm_theta = rm * math.sqrt(sum(b * b for b in b_th))
        self.bm_psi = rm * math.sqrt(sum(b * b for b in b_psi))
        ps = sw.prior_scale
        self.nom_phi = [ps * b for b in b_phi]
        self.nom_theta = [ps * b for b in b_th]
        self.nom_psi = [ps * b for b in b_psi]
        if sw.sign == "nominal":
            self.sign_phi, self.sign_theta, self.sign_psi = (self.nom_phi, self.nom_theta,
                                                             self.nom_psi)
        # the oracle signs (self.beta_*) keep the plant's β, set by ClosedLoop from Table 1's
        # inertias (the shared vehicle differs from Table 1 only in m_o)
        self.oracle_mass = sw.mass_di == "lyapunov" and sw.mass_sign == "oracle"
        if self.oracle_mass:
            assert (sw.alt_structure, sw.alt_update_sign, sw.mass_law) == (
                "paper_split", "corrected", "gradient"), "mass law recomputed for [C] only"

    def payload_at_step(self, k):
        self._mp_true = super().payload_at_step(k)
        return self._mp_true + self.dm

    def initial_state(self):
        x = super().initial_state()
        x[6], x[8] = self.initial
        if self.yf0 == "plant" and self.mf is not None:
            # the other reading of N4 (a sensitivity experiment): y_f(0) = the true m·g
            x[R.NPLANT + self.mf] = (PLANT.m_o + self.sc.payload_initial) * self.veh.g
        return x

    def rhs(self, t, x, m_p, out=None):
        d = super().rhs(t, x, m_p, out)
        if self.oracle_mass and self.mass_truth == "payload":
            # (42) [C] with E25: β̂̇_z2 = γ_z1[−z₈(g + α̇₄) + S_zD_z], D_z = kd|z̈ − z⃛_d| +
            # ki|ż − z̈_d|, here with S_z = sgn(m_p/Δ_z − β̂_z2) for the true payload m_p (the
            # same expressions, in the same order, as pmabc_ref's: with Δm_o = 0 the result
            # is bit-identical, checked by `selftest`)
            v, gn, sw = self.veh, self.gn, self.sw
            x5, x6, x7, x9 = x[4], x[5], x[6], x[8]
            zd, zdd, zddd = R.refs_s1(t)[0]
            dz = math.cos(x9) * math.cos(x7)
            z7 = x5 - zd
            a4 = -gn.c_z1 * z7 + zdd
            z8 = x6 - a4
            _, a4dot = R.alpha_dots(sw.alpha_dot, gn.c_z1, x6, zdd, zddd)
            dzi = gn.kd_z1 * abs(d[5] - zddd) + gn.ki_z1 * abs(x6 - zdd)
            bz = x[R.NPLANT + R.BZ]
            s_z = R.sgn(self._mp_true / dz - bz)
            rz = gn.gamma_z1 * (-z8 * (v.g + a4dot) + s_z * dzi)
            d[R.NPLANT + R.BZ] = R.project_mass(sw, bz, rz)
        return d

    def log_row(self, t, x, m_p, out):
        row = super().log_row(t, x, m_p, out)
        row["m_p"] = self._mp_true
        return row


def ref_case(p, horizon, log_every, payload):
    """(Scenario, Switches, model, initial) of one sampled run `p` (runs.csv's values)."""
    amps = [p[k] for k in K_AMP]
    sc = R.Scenario(duration=horizon, dt=p["dt"], log_every=log_every, dist_amp=amps[2],
                    dist_omega=p[K_OMEGA], recoil_t0=p[K_T0],
                    recoil_severity=p[K_SEV], payload=payload)
    sc.amps = amps
    model = {f: p[k] for f, k in K_MODEL.items()}
    return sc, R.preset(p[K_PRESET]), model, (p[K_PHI0], p[K_THETA0])


def fly_reference(p, horizon, log_every, payload, combine=None, **readings):
    sc, sw, model, init = ref_case(p, horizon, log_every, payload)
    return SampledClosedLoop(sc, sw, model, init, **readings).run(combine)


# ---------------------------------------------------------------------------------------------
# The pmabc side
# ---------------------------------------------------------------------------------------------


def pmabc_toml(i, p, horizon, log_every, payload):
    """S1 with run i's sampled values, the sweep's dt, the horizon and the payload events
    inside it (the sampled ones lie beyond a short horizon and are left out)."""
    f = repr
    ev = "".join(f"\n[[events.payload]]\nt = {f(t)}\nmass = {f(m)}\n" for t, m in payload)
    amps = ", ".join(f(p[k]) for k in K_AMP)
    return f"""# Differential run {i} of examples/sweeps/paper.toml (tools/reference/differential.py):
# S1 with the run's sampled values, the sweep's fixed dt and a {horizon} s horizon.
name = "diff_run{i}"
description = "S1 with sweep run {i}'s sampled values, {horizon} s"
duration = {f(horizon)}
dt = {f(p['dt'])}
integrator = "rk4"
log_every = {log_every}
seed = 0

[vehicle]
set = "table1"

[plant]
actuator = "ideal"
omega_phi_def = "net_spin_plus_z"

[initial]
phi = {f(p[K_PHI0])}      # [rad]
theta = {f(p[K_THETA0])}    # [rad]

[disturbances.sinusoid]
amplitude = [{amps}]   # [rad/s²]
omega = {f(p[K_OMEGA])}    # [rad/s] (S1: 8π/25)
phase = 0.0

[[disturbances.recoil]]
t0 = {f(p[K_T0])}          # [s]
width = 0.01
severity = {f(p[K_SEV])}
axes = "both"
translational = false

[events]
payload_initial = 0.0
{ev}
[references]
z = {{ kind = "quintic", steps = [{{ from = 0.0, to = 2.0, t0 = 0.0, duration = 1.5 }}] }}
phi = {{ kind = "sine", amplitude = 0.2, omega = 3.141592653589793 }}
theta = {{ kind = "sine", amplitude = 0.2, omega = 2.5132741228718345 }}
psi = {{ kind = "sine", amplitude = 0.3, omega = 2.0943951023931953 }}

[controller]
kind = "pmabc"
preset = "{p[K_PRESET]}"

[controller.model]
ix = {f(p[K_MODEL['ix']])}   # [kg m²] (Table 1: 0.0085136)
iy = {f(p[K_MODEL['iy']])}
iz = {f(p[K_MODEL['iz']])}
m_o = {f(p[K_MODEL['m_o']])}   # [kg] (Table 1: 1.5)
"""


def pmabc_bin():
    b = os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")),
                     "release", "pmabc")
    if not os.access(b, os.X_OK):
        sys.exit("build it first: cargo build --release -p pmabc-cli")
    return b


def explicit_values(toml_path):
    """`pmabc scenario print FILE --explicit`, parsed for the values this tool derives."""
    txt = subprocess.run([pmabc_bin(), "scenario", "print", toml_path, "--explicit"],
                         check=True, capture_output=True, text=True).stdout
    sect, vals = "", {}
    for line in txt.splitlines():
        s = line.split("#", 1)[0].strip()
        m = re.match(r"^\[\[?([^\]]+)\]\]?$", s)
        if m:
            sect = m.group(1)
            continue
        m = re.match(r"^(\w+)\s*=\s*(.+)$", s)
        if m:
            vals.setdefault(f"{sect}.{m.group(1)}", []).append(m.group(2))
    return vals


def check_explicit(toml_path, sc, model, init):
    """The explicit file's values equal the reference's derived parameters (exactly)."""
    v = explicit_values(toml_path)

    def num(key, idx=0):
        return float(v[key][idx])
    problems = []

    def same(name, a, b):
        if a != b:
            problems.append(f"{name}: pmabc {a!r}, reference {b!r}")
    same("dt", num(".dt"), sc.dt)
    same("duration", num(".duration"), sc.duration)
    amp = [float(a) for a in v["disturbances.sinusoid.amplitude"][0].strip("[]").split(",")]
    same("amplitude", amp, list(sc.amps))
    same("omega", num("disturbances.sinusoid.omega"), sc.dist_omega)
    same("recoil t0", num("disturbances.recoil.t0"), sc.recoil_t0)
    same("recoil severity", num("disturbances.recoil.severity"), sc.recoil_severity)
    pay = list(zip((float(t) for t in v.get("events.payload.t", [])),
                   (float(m) for m in v.get("events.payload.mass", []))))
    same("payload", pay, [tuple(map(float, e)) for e in sc.payload])
    for f in ("ix", "iy", "iz", "m_o"):
        same("model " + f, num("controller.model." + f), model[f])
    same("initial phi", num("initial.phi"), init[0])
    same("initial theta", num("initial.theta"), init[1])
    for f in ("ix", "iy", "iz", "m_o"):
        same("vehicle " + f, num("vehicle." + f), getattr(PLANT, f))
    return problems


# ---------------------------------------------------------------------------------------------
# Comparison
# ---------------------------------------------------------------------------------------------

PLANT_COLS = ["x", "vx", "y", "vy", "z", "vz", "phi", "dphi", "theta", "dtheta", "psi", "dpsi"]
U_COLS = ["u1", "u2", "u3", "u4", "omega_phi"]
EST_COLS = ["beta_phi1_hat", "beta_phi2_hat", "beta_phi3_hat", "beta_theta1_hat",
            "beta_theta2_hat", "beta_theta3_hat", "beta_psi1_hat", "beta_psi2_hat",
            "rho_phi_hat", "rho_theta_hat", "rho_psi_hat", "chi_phi_hat", "chi_theta_hat",
            "beta_z2_hat"]
COLS = PLANT_COLS + U_COLS + EST_COLS + ["m_p"]


def load_csv(path):
    """A CSV (header line, then numbers) as {column: array}, read by compare.py's `load`."""
    head, data = compare_py.load(path)
    return {c: data[:, i] for i, c in enumerate(head)}


def rows_to_cols(rows):
    return {c: np.array([r[c] for r in rows]) for c in rows[0]}


def compare(a, b, cols=COLS):
    """max|Δ|/max|column of a| per column (compare.py's measure; a column identically 0 in a
    is compared against the absolute scale 1); returns {column: (rel, abs, t_at)}."""
    n = min(len(a["t"]), len(b["t"]))
    assert np.allclose(a["t"][:n], b["t"][:n], atol=1e-9), "time grids differ"
    res = {}
    for c in cols:
        d = np.abs(a[c][:n] - b[c][:n])
        scale = np.max(np.abs(a[c][:n]))
        scale = scale if scale > 0.0 else 1.0
        i = int(np.argmax(d))
        res[c] = (d[i] / scale, d[i], a["t"][i])
    return res, n


def worst(res, cols=None):
    cols = cols or list(res)
    return max((res[c][0], c) for c in cols)


def first_exceed(a, b, level, cols=COLS):
    """First time at which some column's |Δ|/max|column| exceeds `level` (None if never)."""
    n = min(len(a["t"]), len(b["t"]))
    hit = np.zeros(n, dtype=bool)
    for c in cols:
        scale = np.max(np.abs(a[c][:n])) or 1.0
        hit |= np.abs(a[c][:n] - b[c][:n]) / scale > level
    idx = np.nonzero(hit)[0]
    return float(a["t"][idx[0]]) if len(idx) else None


# ---------------------------------------------------------------------------------------------
# Campaign
# ---------------------------------------------------------------------------------------------


def read_runs(path):
    """runs.csv → list of dicts of every sampled parameter (floats; the preset a string)."""
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for r in rows:
        p = {}
        for k in [K_MASS, K_T_UP, K_T_DROP, K_OMEGA, K_SEV, K_T0, K_PHI0, K_THETA0] + K_AMP \
                + list(K_MODEL.values()):
            p[k] = float(r[k])
        p[K_PRESET] = r[K_PRESET].strip().strip('"')
        p["run"] = int(r.get("run", r.get("run_id", len(out))))
        out.append(p)
    return out


def payload_events(p, horizon, inside):
    """The sampled payload events inside the horizon; with `inside`, the sampled times first
    scaled into the campaign's 1.5 s (t·0.24 ∈ [0.384, 0.6] s for the pickup, t·0.25 ∈
    [1.125, 1.375] s for the drop: off the step grid), with the sampled mass."""
    ev = [(p[K_T_UP], p[K_MASS]), (p[K_T_DROP], 0.0)]
    if inside:
        ev = [(p[K_T_UP] * 1.5 / 6.25, p[K_MASS]), (p[K_T_DROP] * 1.5 / 6.0, 0.0)]
    return [(t, m) for t, m in ev if t <= horizon]


def one_run(job):
    """Fly one sampled run on both sides and compare (a worker of the process pool)."""
    p, horizon, log_every, inside, out = job
    d = os.path.join(out, f"run_{p['run']}")
    os.makedirs(d, exist_ok=True)
    payload = payload_events(p, horizon, inside)
    toml = os.path.join(d, "scenario.toml")
    with open(toml, "w") as fh:
        fh.write(pmabc_toml(p["run"], p, horizon, log_every, payload))
    sc, sw, model, init = ref_case(p, horizon, log_every, payload)
    problems = check_explicit(toml, sc, model, init)
    r = subprocess.run([pmabc_bin(), "run", toml, "--out", d], capture_output=True, text=True)
    status = json.load(open(os.path.join(d, "summary.json")))["status"]["message"] \
        if r.returncode == 0 else "exit %d: %s" % (r.returncode, r.stderr.strip()[-200:])
    ref = fly_reference(p, horizon, log_every, payload)
    R.write_csv(os.path.join(d, "ref.csv"), ref)
    alt = fly_reference(p, horizon, log_every, payload, combine=reassociated)
    R.write_csv(os.path.join(d, "ref_reassoc.csv"), alt)
    rs = load_csv(os.path.join(d, "timeseries.csv"))
    a, b = rows_to_cols(ref), rows_to_cols(alt)
    res, n = compare(rs, a)
    drift, _ = compare(a, b)
    return dict(run=p["run"], preset=p[K_PRESET], payload_inside=bool(payload), rows=n,
                worst=worst(res), worst_plant=worst(res, PLANT_COLS), worst_u=worst(res, U_COLS),
                worst_est=worst(res, EST_COLS), drift=worst(drift), problems=problems,
                status=status, t_exceed=first_exceed(rs, a, 1e-6))


def selftest(duration=0.05):
    """With the nominal values (model = plant, equal amplitudes, level start) SampledClosedLoop
    must fly pmabc_ref.ClosedLoop bit for bit, under each preset the sweep samples and with a
    payload step inside: the recomputed mass law and the amplitude split change nothing then."""
    nominal = dict(ix=PLANT.ix, iy=PLANT.iy, iz=PLANT.iz, m_o=PLANT.m_o)
    for pre in ("corrected", "practical", "abc"):
        kw = dict(duration=duration, dt=2e-5, log_every=10, payload=[(0.0123457, 0.7)],
                  recoil_t0=0.02, recoil_severity=0.6)
        a = R.ClosedLoop(R.Scenario(**kw), R.preset(pre)).run()
        sc = R.Scenario(**kw)
        sc.amps = [1.0, 1.0, 1.0]
        b = SampledClosedLoop(sc, R.preset(pre), nominal).run()
        bad = [c for c in COLS if any(r[c] != q[c] for r, q in zip(a, b))]
        print(f"selftest {pre}: {len(a)} rows, {'bit-identical' if not bad else bad}")
        assert not bad and len(a) == len(b)


# ---------------------------------------------------------------------------------------------
# Golden cases: sampled runs frozen (crates/pmabc-sim/tests/golden/diff_*.{toml,csv})
# ---------------------------------------------------------------------------------------------

# name: (run id of `pmabc sweep examples/sweeps/paper.toml` (seed 2025), horizon [s], payload
# events moved inside the horizon, the run's values as its runs.csv printed them). Chosen from
# the campaign of README "Differential pass (sampled sweep runs)".
DIFF_CASES = {
    "diff_abc_payload": (20, 1.5, True, {
        "events.payload[0].mass": 1.1483149930929006,
        "events.payload[0].t": 1.8567333213599597,
        "events.payload[1].t": 4.757403518819766,
        "disturbances.sinusoid.amplitude[0]": 1.7782670527841224,
        "disturbances.sinusoid.amplitude[1]": 0.4023092062077751,
        "disturbances.sinusoid.amplitude[2]": 1.3842334955542919,
        "disturbances.sinusoid.omega": 0.9366924128725169,
        "disturbances.recoil[0].severity": 0.5450528886389076,
        "disturbances.recoil[0].t0": 0.7428933339891148,
        "controller.model.ix": 0.008278002741198776,
        "controller.model.iy": 0.008644312530923143,
        "controller.model.iz": 0.00849268957167296,
        "controller.model.m_o": 1.5555315171050954,
        "initial.phi": -0.02767779097734606,
        "initial.theta": -0.0724729831192958,
        "controller.preset": 'abc',
    }),
    "diff_practical_payload": (22, 1.5, True, {
        "events.payload[0].mass": 0.5899917873604532,
        "events.payload[0].t": 2.1447382597626947,
        "events.payload[1].t": 4.546964256623297,
        "disturbances.sinusoid.amplitude[0]": 0.32348914583760036,
        "disturbances.sinusoid.amplitude[1]": 0.6249808697131751,
        "disturbances.sinusoid.amplitude[2]": 0.6676570994924578,
        "disturbances.sinusoid.omega": 0.8577021824194028,
        "disturbances.recoil[0].severity": 0.2079531758529224,
        "disturbances.recoil[0].t0": 1.1529465680339974,
        "controller.model.ix": 0.0083418332341549,
        "controller.model.iy": 0.008374261245165876,
        "controller.model.iz": 0.00885845233215601,
        "controller.model.m_o": 1.5125687165392243,
        "initial.phi": -0.025605012212658568,
        "initial.theta": -0.06964063202096743,
        "controller.preset": 'practical',
    }),
    "diff_practical": (13, 1.5, False, {
        "events.payload[0].mass": 1.0166960241562026,
        "events.payload[0].t": 1.8485106977641172,
        "events.payload[1].t": 5.325178294401473,
        "disturbances.sinusoid.amplitude[0]": 0.6089143398560599,
        "disturbances.sinusoid.amplitude[1]": 0.5653366986427835,
        "disturbances.sinusoid.amplitude[2]": 0.08914953853479779,
        "disturbances.sinusoid.omega": 0.8297404483453562,
        "disturbances.recoil[0].severity": 0.3526952799249361,
        "disturbances.recoil[0].t0": 0.7480296279519927,
        "controller.model.ix": 0.008893468137029695,
        "controller.model.iy": 0.00854308593245777,
        "controller.model.iz": 0.008599130245973252,
        "controller.model.m_o": 1.5321920847313093,
        "initial.phi": 0.08642311184889803,
        "initial.theta": -0.0759219774890325,
        "controller.preset": 'practical',
    }),
    "diff_corrected": (25, 1.5, False, {
        "events.payload[0].mass": 0.5046010955036943,
        "events.payload[0].t": 2.3361656181520942,
        "events.payload[1].t": 5.342072803145896,
        "disturbances.sinusoid.amplitude[0]": 0.5770394939247598,
        "disturbances.sinusoid.amplitude[1]": 0.6570370445209568,
        "disturbances.sinusoid.amplitude[2]": 1.2677761696614558,
        "disturbances.sinusoid.omega": 1.393802726455156,
        "disturbances.recoil[0].severity": 0.9513848463327057,
        "disturbances.recoil[0].t0": 0.6867682387553178,
        "controller.model.ix": 0.008388060733282108,
        "controller.model.iy": 0.007987033356078482,
        "controller.model.iz": 0.008637625680829217,
        "controller.model.m_o": 1.4314256673222974,
        "initial.phi": -0.06964498598390512,
        "initial.theta": 0.08789063263249786,
        "controller.preset": 'corrected',
    }),
    "diff_corrected_payload": (16, 1.28, True, {
        "events.payload[0].mass": 0.6734862011332834,
        "events.payload[0].t": 2.486864349654782,
        "events.payload[1].t": 4.8188266991512645,
        "disturbances.sinusoid.amplitude[0]": 0.9543495651293987,
        "disturbances.sinusoid.amplitude[1]": 0.28083625142725865,
        "disturbances.sinusoid.amplitude[2]": 1.5382413036178748,
        "disturbances.sinusoid.omega": 1.0861152918762198,
        "disturbances.recoil[0].severity": 0.8593627401973545,
        "disturbances.recoil[0].t0": 0.5652887165280702,
        "controller.model.ix": 0.008130921246354733,
        "controller.model.iy": 0.008787454809364477,
        "controller.model.iz": 0.00857167783662307,
        "controller.model.m_o": 1.55805017897591,
        "initial.phi": -0.016609046053390725,
        "initial.theta": 0.03978010804240642,
        "controller.preset": 'corrected',
    }),
}
GOLDEN_EVERY = 250  # a golden row every 250 steps = 5 ms at the sweep's dt = 2e-5 s


def golden_case(name):
    run, horizon, inside, values = DIFF_CASES[name]
    p = dict(values, run=run, dt=2e-5)
    return p, payload_events(p, horizon, inside)


def write_golden_case(name, out_csv, out_toml=None):
    """The golden CSV of a frozen case (and, with out_toml, its pmabc scenario; out_csv "-":
    the scenario only)."""
    p, payload = golden_case(name)
    horizon, inside = DIFF_CASES[name][1:3]
    if out_toml:
        with open(out_toml, "w") as fh:
            fh.write(f"# Golden case {name} (crates/pmabc-sim/tests/golden.rs), written by\n"
                     f"# `differential.py --golden`; {name}.csv is the reference's output.\n"
                     + pmabc_toml(p["run"], p, horizon, GOLDEN_EVERY, payload)
                     .replace(f'name = "diff_run{p["run"]}"', f'name = "golden_{name}"'))
    if out_csv == "-":
        return
    sc, sw, model, init = ref_case(p, horizon, GOLDEN_EVERY, payload)
    loop = SampledClosedLoop(sc, sw, model, init)
    R.write_golden(out_csv, sc, loop.run, R.golden_columns(sc, sw), [
        f"golden data of case {name}: paper sweep run {p['run']} (preset {p[K_PRESET]})"
        + (", payload events moved inside" if inside else "")
        + ", written by tools/reference/differential.py",
        "(the independent reference pmabc_ref.py with SampledClosedLoop; regenerate with "
        "tools/reference/make_golden.sh)",
    ])


READINGS = [("mass_truth", "total"), ("model_sets", "plant"), ("event_rule", "round"),
            ("yf0", "plant")]


def sensitivity(name, readings=READINGS):
    """How far each other reading moves a frozen case (the reference against itself, max over
    the golden columns of |Δ|/max|column| on the golden file's 1 ms scale grid)."""
    p, payload = golden_case(name)
    h = DIFF_CASES[name][1]
    base = rows_to_cols(fly_reference(p, h, 50, payload))
    for k, v in readings:
        alt = rows_to_cols(fly_reference(p, h, 50, payload, **{k: v}))
        res, _ = compare(base, alt)
        print(f"{name}: {k} = {v!r}: {worst(res)[0]:.2e} ({worst(res)[1]})")


def main(argv=None):
    args = sys.argv[1:] if argv is None else argv
    if args == ["--selftest"]:
        selftest()
        return
    if args and args[0] == "--roundoff":
        # --roundoff NAME…: a frozen case against itself with the RK4 sum re-associated
        for name in args[1:] or sorted(DIFF_CASES):
            p, payload = golden_case(name)
            h = DIFF_CASES[name][1]
            a = rows_to_cols(fly_reference(p, h, 50, payload))
            b = rows_to_cols(fly_reference(p, h, 50, payload, combine=reassociated))
            print(f"{name}: re-associated RK4 vs as written: {worst(compare(a, b)[0])}")
        return
    if args and args[0] == "--sensitivity":
        for name in args[1:] or sorted(DIFF_CASES):
            sensitivity(name)
        return
    if args and args[0] == "--case":
        # --case NAME OUT.csv LOG_EVERY: a frozen case's full log (make_golden.sh --compare)
        name, out, every = args[1:]
        p, payload = golden_case(name)
        R.write_csv(out, fly_reference(p, DIFF_CASES[name][1], int(every), payload))
        return
    if args and args[0] == "--golden":
        # --golden NAME OUT.csv [OUT.toml]
        write_golden_case(*args[1:])
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs-csv", required=True, help="a sweep's runs.csv")
    ap.add_argument("--out", required=True)
    ap.add_argument("--horizon", type=float, default=1.5, help="[s]")
    ap.add_argument("--log-every", type=int, default=50, help="[steps]")
    ap.add_argument("--payload-inside", default="",
                    help="comma-separated run ids whose payload events are moved inside")
    ap.add_argument("--only", default="", help="comma-separated run ids (default: all)")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args(argv)
    runs = read_runs(a.runs_csv)
    fixed_dt = float(re.search(r'key = "dt"\s*\nvalue = ([0-9.eE+-]+)', open(SWEEP).read())[1])
    for p in runs:
        p["dt"] = fixed_dt
    only = {int(s) for s in a.only.split(",") if s}
    inside = {int(s) for s in a.payload_inside.split(",") if s}
    jobs = [(p, a.horizon, a.log_every, p["run"] in inside, a.out) for p in runs
            if not only or p["run"] in only]
    os.makedirs(a.out, exist_ok=True)
    with Pool(a.jobs) as pool:
        results = pool.map(one_run, jobs, chunksize=1)
    with open(os.path.join(a.out, "summary.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "preset", "payload_inside", "rows", "worst", "worst_col",
                    "plant", "u", "estimates", "drift", "drift_col", "t_exceed_1e-6",
                    "status", "problems"])
        for r in results:
            w.writerow([r["run"], r["preset"], int(r["payload_inside"]), r["rows"],
                        "%.2e" % r["worst"][0], r["worst"][1], "%.2e" % r["worst_plant"][0],
                        "%.2e" % r["worst_u"][0], "%.2e" % r["worst_est"][0],
                        "%.2e" % r["drift"][0], r["drift"][1], r["t_exceed"], r["status"],
                        "; ".join(r["problems"])])
    print(f"{'run':>4s} {'preset':10s} {'pay':3s} {'worst':>9s} {'column':16s} {'drift':>9s} "
          f"{'column':16s} {'t>1e-6':>7s} status / problems")
    for r in results:
        te = "-" if r["t_exceed"] is None else f"{r['t_exceed']:.3f}"
        print(f"{r['run']:4d} {r['preset']:10s} {'in' if r['payload_inside'] else '':3s} "
              f"{r['worst'][0]:9.2e} {r['worst'][1]:16s} {r['drift'][0]:9.2e} "
              f"{r['drift'][1]:16s} {te:>7s} {r['status']} {'; '.join(r['problems'])}")


if __name__ == "__main__":
    main()
