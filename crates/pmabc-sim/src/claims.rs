//! The paper's claims as measured acceptance criteria (spec §5, M1-M13): thresholds applied to
//! the metrics of one or more runs. Integration tests, `pmabc reproduce` and sweeps all judge
//! claims here, so a threshold lives in exactly one place.

use crate::lyapunov::LyapunovReport;
use crate::metrics::RunMetrics;
use crate::runner::ExitStatus;
use serde::Serialize;
use serde_json::{json, Value};

/// M2 threshold for PMABC \[rad\].
pub const M2_PMABC: f64 = 5e-4;
/// M2 threshold for ABC \[rad\].
pub const M2_ABC: f64 = 1e-2;
/// M3: parameters converged at 0.1 s, at least (of 8).
pub const M3_MIN: u32 = 7;
/// M4 threshold.
pub const M4_MAX: f64 = 0.25;
/// M5: t90 at most \[s\].
pub const M5_T90: f64 = 0.2;
/// M5: t90 at most this fraction of ABC's.
pub const M5_RATIO: f64 = 0.75;
/// M5: overshoot at most.
pub const M5_OVERSHOOT: f64 = 0.15;
/// M6: altitude deviation at most \[m\].
pub const M6_MAX: f64 = 0.05;
/// M6: at most this fraction of ABC's.
pub const M6_RATIO: f64 = 0.5;
/// M7: recoil peak at most \[rad\].
pub const M7_PEAK: f64 = 0.1;
/// M7: settle time at most \[s\].
pub const M7_SETTLE: f64 = 0.3;
/// M8: max f(β̂) at most.
pub const M8_MAX: f64 = 1e-12;
/// M9: RMS(ϱ̂ − ϱ) below (report only).
pub const M9_MAX: f64 = 0.3;
/// M10: relative per-sample V increase at most.
pub const M10_MAX: f64 = 1e-9;
/// M11: relative change of every metric when dt halves, below.
pub const M11_MAX: f64 = 0.05;
/// M13: position error below \[m\].
pub const M13_MAX: f64 = 0.05;
/// M1 bounds: |φ|, |θ| < 0.5 rad and |z − z_d| < 0.5 m.
pub const M1_ANGLE: f64 = 0.5;
/// M1 altitude-error bound \[m\].
pub const M1_EZ: f64 = 0.5;

/// One measured claim.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Claim {
    /// M1…M13.
    pub id: &'static str,
    /// The paper's claim, in words.
    pub claim: &'static str,
    /// What is measured.
    pub metric: &'static str,
    /// Preset (or presets) measured.
    pub preset: String,
    /// The measured value(s).
    pub value: Value,
    /// The threshold, in words.
    pub threshold: String,
    /// Whether the threshold is met.
    pub pass: bool,
    /// Whether a failure fails the reproduction (false: reported only, e.g. M9).
    pub gate: bool,
}

/// A finished run: its exit status and metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Exit status.
    pub status: ExitStatus,
    /// Metrics.
    pub metrics: RunMetrics,
}

/// M1 on one run: completed, bounded angles and altitude error, U₁ > 0.
pub fn bounded(o: &Outcome) -> bool {
    let b = &o.metrics.bounded;
    o.status.is_ok()
        && b.max_abs_phi < M1_ANGLE
        && b.max_abs_theta < M1_ANGLE
        && b.max_abs_ez < M1_EZ
        && b.min_u1 > 0.0
}

fn m1_value(o: &Outcome) -> Value {
    let b = &o.metrics.bounded;
    json!({"status": o.status.to_string(), "max_abs_phi": b.max_abs_phi, "max_abs_theta": b.max_abs_theta, "max_abs_ez": b.max_abs_ez, "u1_range": [b.min_u1, b.max_u1]})
}

fn max3(a: [f64; 3]) -> f64 {
    a[0].max(a[1]).max(a[2])
}

/// How a run that did not complete is shown in place of its metrics: `stopped at t = … s
/// (kind)`. Its windowed metrics (M2 on [T − 2, T], M4 on [1, T], M9 on [T/2, T], …) are
/// empty or partial and read as perfect (an empty RMS is 0), so a claim is never judged on
/// them.
pub fn stopped(status: &ExitStatus) -> Option<String> {
    if status.is_ok() {
        return None;
    }
    Some(match status.time() {
        Some(t) => format!("stopped at t = {t:.4} s ({})", status.kind()),
        None => format!("stopped ({})", status.kind()),
    })
}

/// A claim's value for one run: `v`, or the [`stopped`] text when the run did not complete.
fn or_stopped(o: &Outcome, v: Value) -> Value {
    stopped(&o.status).map_or(v, Value::from)
}

/// The claims that compare one PMABC preset's S1 run with ABC's.
pub fn s1_claims(preset: &str, pm: &Outcome, abc: &Outcome, gate: bool) -> Vec<Claim> {
    let p = &pm.metrics;
    let a = &abc.metrics;
    let both = format!("{preset} vs abc");
    let mut v = Vec::new();
    v.push(Claim {
        id: "M1",
        claim: "Bounded signals, U1 != 0 (Remark 1)",
        metric: "all states finite; |phi|,|theta| < 0.5 rad; |z - z_d| < 0.5 m; U1 > 0 over [0, T]",
        preset: both.clone(),
        value: json!({ preset: m1_value(pm), "abc": m1_value(abc) }),
        threshold: "both bounded".into(),
        pass: bounded(pm) && bounded(abc),
        gate,
    });
    v.push(Claim {
        id: "M2",
        claim: "Asymptotic attitude tracking, both very acceptable (Figs. 9-11)",
        metric: "max over axes of RMS(e_phi, e_theta, e_psi) on [T-2, T] (rad)",
        preset: both.clone(),
        value: json!({ preset: or_stopped(pm, json!(p.rms_att)), "abc": or_stopped(abc, json!(a.rms_att)) }),
        threshold: format!("{preset} < {M2_PMABC:e}; abc < {M2_ABC:e}"),
        pass: pm.status.is_ok()
            && abc.status.is_ok()
            && max3(p.rms_att) < M2_PMABC
            && max3(a.rms_att) < M2_ABC,
        gate,
    });
    v.push(Claim {
        id: "M3",
        claim: "Parameter estimates converge in < 0.1 s (Figs. 5-7)",
        metric: "attitude parameters (of 8) within tolerance at t = 0.1 s",
        preset: both.clone(),
        value: json!({ preset: or_stopped(pm, json!(p.params_converged)), "abc": or_stopped(abc, json!(a.params_converged)) }),
        threshold: format!("{preset} >= {M3_MIN}; abc reported (expected <= 2)"),
        pass: pm.status.is_ok() && p.params_converged >= M3_MIN,
        gate,
    });
    v.push(Claim {
        id: "M4",
        claim: "Effectively and accurately estimates all parameters",
        metric: "mean over parameters of mean over [1, T] of |beta_hat - beta|/||beta||",
        preset: both.clone(),
        value: json!({ preset: or_stopped(pm, json!(p.param_error)), "abc": or_stopped(abc, json!(a.param_error)) }),
        threshold: format!("{preset} < {M4_MAX}"),
        pass: pm.status.is_ok() && p.param_error < M4_MAX,
        gate,
    });
    let t90 = |m: &RunMetrics| m.mass_events.iter().map(|e| e.t90).collect::<Vec<_>>();
    let ov = |m: &RunMetrics| {
        m.mass_events
            .iter()
            .filter(|e| e.to > e.from)
            .map(|e| e.overshoot)
            .fold(0.0, f64::max)
    };
    let m5_pass = !p.mass_events.is_empty()
        && p.mass_events
            .iter()
            .zip(&a.mass_events)
            .all(|(pe, ae)| match (pe.t90, ae.t90) {
                (Some(tp), Some(ta)) => tp <= M5_T90 && tp <= M5_RATIO * ta,
                (Some(tp), None) => tp <= M5_T90,
                _ => false,
            })
        && ov(p) <= M5_OVERSHOOT;
    v.push(Claim {
        id: "M5",
        claim: "PMABC mass estimate faster than ABC's (Fig. 4)",
        metric: "t90 of the mass estimate after each payload event (s); overshoot after pick-up (fraction)",
        preset: both.clone(),
        value: json!({ preset: or_stopped(pm, json!({"t90": t90(p), "overshoot": ov(p)})), "abc": or_stopped(abc, json!({"t90": t90(a), "overshoot": ov(a)})) }),
        threshold: format!("{preset}: t90 <= {M5_T90} s and <= {M5_RATIO} x abc for every event, overshoot <= {M5_OVERSHOOT}; abc overshoot expected > 0.3"),
        pass: pm.status.is_ok() && m5_pass,
        gate,
    });
    let dev = |m: &RunMetrics| {
        m.mass_events
            .iter()
            .map(|e| e.max_abs_ez)
            .collect::<Vec<_>>()
    };
    let m6_pass = !p.mass_events.is_empty()
        && p.mass_events
            .iter()
            .zip(&a.mass_events)
            .all(|(pe, ae)| pe.max_abs_ez <= M6_MAX && pe.max_abs_ez <= M6_RATIO * ae.max_abs_ez);
    v.push(Claim {
        id: "M6",
        claim: "Smaller altitude deviation under PMABC at the payload change (Fig. 3)",
        metric: "max |z - z_d| on [t_e, t_e + 1] for each payload event (m)",
        preset: both.clone(),
        value: json!({ preset: or_stopped(pm, json!(dev(p))), "abc": or_stopped(abc, json!(dev(a))) }),
        threshold: format!("{preset} <= {M6_MAX} m and <= {M6_RATIO} x abc for every event"),
        pass: pm.status.is_ok() && m6_pass,
        gate,
    });
    let rec = |m: &RunMetrics| {
        m.recoil_events.iter().map(|e| json!({"t": e.t, "peak": e.peak_phi.max(e.peak_theta), "settle": e.settle, "residual": e.residual})).collect::<Vec<_>>()
    };
    let m7_pass = !p.recoil_events.is_empty()
        && p.recoil_events.iter().all(|e| {
            e.peak_phi.max(e.peak_theta) <= M7_PEAK && e.settle.is_some_and(|s| s <= M7_SETTLE)
        });
    v.push(Claim {
        id: "M7",
        claim: "Recoil at 0.4 s successfully damped",
        metric: "peak |e_phi|, |e_theta| on [t_r, t_r + 0.5] (rad); settle = last time |e| > 1e-3 rad on [t_r, t_r + 1.6] minus t_r (s)",
        preset: both.clone(),
        value: json!({ preset: or_stopped(pm, json!(rec(p))), "abc": or_stopped(abc, json!(rec(a))) }),
        threshold: format!("{preset}: peak <= {M7_PEAK} rad, settle <= {M7_SETTLE} s; abc reported (ideal actuators only)"),
        pass: pm.status.is_ok() && m7_pass,
        gate,
    });
    v.push(Claim {
        id: "M8",
        claim: "Estimates evolve inside the convex set",
        metric: "max over t of f(beta_hat) per channel, and of the mass-interval violation",
        preset: both.clone(),
        value: json!({ preset: or_stopped(pm, json!({"f": p.max_f, "mass": p.max_f_mass})), "abc": or_stopped(abc, json!({"f": a.max_f, "mass": a.max_f_mass})) }),
        threshold: format!("{preset} <= {M8_MAX:e}; abc reported"),
        pass: pm.status.is_ok() && max3(p.max_f) <= M8_MAX && p.max_f_mass <= M8_MAX,
        gate,
    });
    v.push(Claim {
        id: "M9",
        claim: "Disturbances are traced after the parameters converge (Fig. 8)",
        metric: "RMS(rho_hat_phi - rho_phi) on [T/2, T] (rad/s^2); rho_hat = 0 scores 0.707",
        preset: both,
        value: json!({ preset: or_stopped(pm, json!(p.rho_rms)), "abc": or_stopped(abc, json!(a.rho_rms)) }),
        threshold: format!(
            "< {M9_MAX} (report only: expected to fail with Table 2 gains, spec §5)"
        ),
        pass: pm.status.is_ok() && p.rho_rms < M9_MAX,
        gate: false,
    });
    v
}

/// M10 from Lyapunov monitors (attitude from S0, altitude from the unified-structure check),
/// each with the exit status of its run: a check that stopped early is judged on part of the
/// run only, so it cannot pass.
pub fn m10(
    attitude: (&ExitStatus, &LyapunovReport),
    altitude: (&ExitStatus, &LyapunovReport),
) -> Claim {
    let (att_status, attitude) = attitude;
    let (alt_status, altitude) = altitude;
    let att = attitude.max_rel_increase[0]
        .max(attitude.max_rel_increase[1])
        .max(attitude.max_rel_increase[2]);
    let alt = altitude.max_rel_increase[3];
    Claim {
        id: "M10",
        claim: "Lyapunov derivation (sign check; no paper figure)",
        metric: "S0: max per-sample increase of each attitude channel's V over V(0); altitude (unified, z0 = 0.5 m, m_p_hat(0) = 0.3 kg) likewise",
        preset: "abc (S0 settings) / unified altitude".into(),
        value: json!({
            "attitude": attitude.max_rel_increase[..3],
            "altitude": alt,
            "status": {"attitude": att_status.to_string(), "altitude": alt_status.to_string()},
        }),
        threshold: format!("<= {M10_MAX:e}, both runs completed"),
        pass: att_status.is_ok()
            && alt_status.is_ok()
            && att <= M10_MAX
            && altitude.altitude_monitored
            && alt <= M10_MAX,
        gate: true,
    }
}

/// The metrics compared by M11, with names.
pub fn convergence_metrics(m: &RunMetrics) -> Vec<(&'static str, f64)> {
    let b = &m.bounded;
    let mut v = vec![
        ("M1 max_abs_phi", b.max_abs_phi),
        ("M1 max_abs_theta", b.max_abs_theta),
        ("M1 max_abs_ez", b.max_abs_ez),
        ("M1 min_u1", b.min_u1),
        ("M1 max_u1", b.max_u1),
        ("M1 max_abs_u2", b.max_abs_torque[0]),
        ("M1 max_abs_u3", b.max_abs_torque[1]),
        ("M1 max_abs_u4", b.max_abs_torque[2]),
        ("M2 rms_phi", m.rms_att[0]),
        ("M2 rms_theta", m.rms_att[1]),
        ("M2 rms_psi", m.rms_att[2]),
        ("M3 converged", m.params_converged as f64),
        ("M4 param_error", m.param_error),
        ("M9 rho_rms", m.rho_rms),
    ];
    for e in &m.mass_events {
        v.push(("M5 t90", e.t90.unwrap_or(f64::NAN)));
        v.push(("M5 overshoot", e.overshoot));
        v.push(("M6 max_abs_ez", e.max_abs_ez));
    }
    for e in &m.recoil_events {
        v.push(("M7 peak", e.peak_phi.max(e.peak_theta)));
        v.push(("M7 settle", e.settle.unwrap_or(f64::NAN)));
    }
    v
}

/// What M11 compares: the S1 metrics of [`convergence_metrics`]. Not compared: M8's max f,
/// which is 0 or a round-off-sized negative under re-projection (a relative change of it means
/// nothing; its gate is absolute), and M10, M12, M13, which are other scenarios (S0, S3, S2).
pub const M11_METRIC: &str =
    "halve dt; max relative change of S1's M1-M7 and M9 metrics (M8 absolute; M10, M12, M13 are other scenarios)";

/// M11: relative change of every metric between a run at dt and one at dt/2.
pub fn m11(preset: &str, coarse: &Outcome, fine: &Outcome) -> Claim {
    let a = convergence_metrics(&coarse.metrics);
    let b = convergence_metrics(&fine.metrics);
    let mut worst = 0.0f64;
    let mut worst_name = "";
    let mut changes = serde_json::Map::new();
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        // Overshoots near 0 are compared absolutely (a relative change of 0 vs 1e-6 means
        // nothing); everything else relatively.
        let rel = if y.abs() < 1e-3 && name.contains("overshoot") {
            (x - y).abs()
        } else {
            (x - y).abs() / y.abs().max(1e-300)
        };
        let rel = if rel.is_nan() { f64::INFINITY } else { rel };
        changes.insert(format!("{name}#{}", changes.len()), json!(rel));
        if rel > worst {
            worst = rel;
            worst_name = name;
        }
    }
    Claim {
        id: "M11",
        claim: "Numerical convergence",
        metric: M11_METRIC,
        preset: preset.into(),
        value: json!({"max_relative_change": worst, "worst": worst_name, "changes": changes}),
        threshold: format!("< {M11_MAX}"),
        pass: coarse.status.is_ok() && fine.status.is_ok() && worst < M11_MAX,
        gate: true,
    }
}

/// M12: rotor-limited S3 at low recoil severities: PMABC stays bounded (ABC reported).
pub fn m12(preset: &str, runs: &[(f64, Outcome, Outcome)]) -> Claim {
    let value: Vec<Value> = runs
        .iter()
        .map(|(s, p, a)| json!({"severity": s, preset: {"bounded": bounded(p), "status": p.status.to_string()}, "abc": {"bounded": bounded(a), "status": a.status.to_string()}}))
        .collect();
    Claim {
        id: "M12",
        claim: "PM prevents drift under actuator saturation (informational in the paper)",
        metric: "S3 (rotor-limited) with recoil severity s_r: M1",
        preset: format!("{preset} vs abc"),
        value: json!(value),
        threshold: format!("{preset} bounded for every severity; abc reported"),
        pass: !runs.is_empty() && runs.iter().all(|(_, p, _)| bounded(p)),
        gate: true,
    }
}

/// M13: S2 position loop.
pub fn m13(preset: &str, s2: &Outcome) -> Claim {
    let e = s2.metrics.max_abs_exy.unwrap_or([f64::INFINITY; 2]);
    Claim {
        id: "M13",
        claim: "Position loop (44) tracks (not in the paper)",
        metric: "S2: max |x - x_d|, max |y - y_d| (m)",
        preset: preset.into(),
        value: json!(e),
        threshold: format!("< {M13_MAX} m"),
        pass: s2.status.is_ok() && e[0] < M13_MAX && e[1] < M13_MAX,
        gate: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(status: ExitStatus) -> Outcome {
        Outcome {
            status,
            metrics: RunMetrics::default(),
        }
    }

    fn stopped_early() -> Outcome {
        // `literal` under S1: |φ| past the limit after six steps.
        outcome(ExitStatus::AttitudeLimit {
            var: "phi",
            value: 1.3e5,
            limit: 1.5,
            t: 0.0006,
        })
    }

    #[test]
    fn a_run_that_stopped_before_its_windows_holds_no_claim() {
        // A run that ended at 0.6 ms has no sample in any claim's window (M2: [8, 10] s, M4:
        // [1, 10] s, M9: [5, 10] s, M3 at 0.1 s, the events at 0.4, 2 and 5 s), so none of the
        // paper's claims can hold for it, whatever its (empty, hence zero) metrics read.
        let abc = outcome(ExitStatus::Ok);
        for c in s1_claims("literal", &stopped_early(), &abc, false) {
            assert!(
                !c.pass,
                "{} passes for a run that stopped: {}",
                c.id, c.value
            );
            if c.id != "M1" {
                assert_eq!(
                    c.value["literal"], "stopped at t = 0.0006 s (attitude_limit)",
                    "{}",
                    c.id
                );
            }
        }
        // The control: the same empty metrics on a completed run read as perfect on M8 and M9,
        // so it is the exit status, not the numbers, that decides above.
        let ok = s1_claims("corrected", &abc, &abc, true);
        for id in ["M8", "M9"] {
            assert!(ok.iter().any(|c| c.id == id && c.pass), "{id}");
        }
    }

    #[test]
    fn m10_needs_both_lyapunov_runs_to_complete() {
        let rep = LyapunovReport {
            v0: [1.0; 4],
            max_rel_increase: [-1e-12; 4],
            altitude_monitored: true,
        };
        let ok = ExitStatus::Ok;
        assert!(m10((&ok, &rep), (&ok, &rep)).pass);
        // V decreased on every sample that was reached, but the run stopped: the sign check
        // covers part of the flight only.
        let st = stopped_early().status;
        assert!(!m10((&st, &rep), (&ok, &rep)).pass);
        assert!(!m10((&ok, &rep), (&st, &rep)).pass);
    }
}
