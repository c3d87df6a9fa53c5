//! `claims.json` and `report.md` from a [`Study`].
//!
//! Every measured number comes from the study: the claims (values, thresholds, verdicts) from
//! [`pmabc_sim::claims`] exactly as the study computed them, the rest from the runs' metrics
//! and traces, the M9 paragraph's estimator time constants 2c₂/(γ_ϱ·I) from the preset's
//! gains ([`rho_time_constants`]). The explanatory paragraphs also quote a few figures that are
//! not measured: S1's disturbance period (6.25 s), the lasting offset ϱ̂_φ ≈ −0.2 seen in Fig. 8,
//! and the spec's prototype values. Both files are written to a temporary name and renamed into
//! place.

use crate::plot::Saved;
use pmabc_core::model::VehicleParams;
use pmabc_sim::claims::{Claim, M11_MAX, M11_METRIC, M8_MAX, M9_MAX};
use pmabc_sim::metrics::param_within_tolerance;
use pmabc_sim::study::Study;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How the study was produced (for the report's header).
#[derive(Clone, Debug, PartialEq)]
pub struct Meta {
    /// The command line that produced it.
    pub command: String,
    /// Integration step of the paper's study \[s\].
    pub dt: f64,
    /// Log decimation of the study's traces \[steps\].
    pub log_every: u64,
    /// Integration step of the comparison beyond the paper (its scenarios' own, which `--dt`
    /// does not change) \[s\]; `None` when it was not run.
    pub comparison_dt: Option<f64>,
    /// The PMABC presets, the gated one first (ABC is always run beside them).
    pub presets: Vec<String>,
    /// `--quick`.
    pub quick: bool,
    /// Wall time of the study (all runs) \[s\].
    pub study_wall_s: f64,
    /// Wall time of the figures \[s\].
    pub figures_wall_s: f64,
    /// Cores of the machine.
    pub cores: usize,
    /// Worker threads used.
    pub jobs: usize,
}

/// The claim that `--quick` does not measure (M11 needs the dt/2 run), reported as not run so
/// that claims.json always lists M1-M13.
pub fn m11_not_run(preset: &str) -> Claim {
    Claim {
        id: "M11",
        claim: "Numerical convergence",
        metric: M11_METRIC,
        preset: preset.into(),
        value: Value::Null,
        threshold: format!("< {M11_MAX} (not measured: --quick skips the dt/2 run)"),
        pass: false,
        gate: false,
    }
}

/// The claims to publish: the study's, plus [`m11_not_run`] when the study skipped M11.
pub fn claims(study: &Study, meta: &Meta) -> Vec<Claim> {
    let mut v = study.claims.clone();
    if !v.iter().any(|c| c.id == "M11") {
        let gated = meta.presets.first().map_or("corrected", String::as_str);
        let at = v.iter().position(|c| c.id == "M12").unwrap_or(v.len());
        v.insert(at, m11_not_run(gated));
    }
    v
}

/// PASS / FAIL for gated claims; REPORTED (holds / does not hold) for the others; NOT RUN for
/// a claim without a value.
pub fn verdict(c: &Claim) -> &'static str {
    match (c.gate, c.pass, c.value.is_null()) {
        (_, _, true) => "NOT RUN",
        (true, true, _) => "PASS",
        (true, false, _) => "FAIL",
        (false, true, _) => "REPORTED: holds",
        (false, false, _) => "REPORTED: does not hold",
    }
}

/// The preset a claim is about (`corrected` in `corrected vs abc`).
pub fn claim_preset(c: &Claim) -> &str {
    c.preset.split(" vs ").next().unwrap_or(&c.preset)
}

/// A number with about three significant digits (scientific below 1e-3).
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "n/a".into()
        } else {
            "∞".into()
        };
    }
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{x:.2e}")
    } else if a >= 100.0 {
        format!("{x:.0}")
    } else if a >= 10.0 {
        format!("{x:.1}")
    } else if a >= 1.0 {
        format!("{x:.2}")
    } else {
        let d = (-a.log10().floor()) as usize + 2;
        format!("{x:.d$}")
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn join_nums(v: &Value, unit: &str) -> String {
    match v.as_array() {
        Some(a) => {
            let s: Vec<String> = a
                .iter()
                .map(|x| {
                    if x.is_null() {
                        "never".into()
                    } else {
                        num(f(x))
                    }
                })
                .collect();
            format!("{}{unit}", s.join(" / "))
        }
        None => num(f(v)) + unit,
    }
}

/// A step or interval \[s\] without round-off digits (10 × 1e-4 → 0.001).
fn short(x: f64) -> String {
    format!("{}", (x * 1e9).round() / 1e9)
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

/// The measurement of a claim in words and numbers, from its JSON value.
pub fn measurement(c: &Claim) -> String {
    let p = claim_preset(c);
    let v = &c.value;
    let both = |g: &dyn Fn(&Value) -> String| -> String {
        // A run that did not complete carries `stopped at t = … s (kind)` instead of numbers.
        let show = |x: &Value| x.as_str().map_or_else(|| g(x), str::to_string);
        match (v.get(p), v.get("abc")) {
            (Some(a), Some(b)) if p != "abc" => format!("{p}: {}; abc: {}", show(a), show(b)),
            _ => show(v),
        }
    };
    match c.id {
        _ if v.is_null() => "not measured in this run".into(),
        "M1" => both(&|x: &Value| {
            let u = &x["u1_range"];
            format!(
                "{}, max|φ| {} rad, max|θ| {} rad, max|z − z_d| {} m, U₁ ∈ [{}, {}] N",
                x["status"].as_str().unwrap_or("?"),
                num(f(&x["max_abs_phi"])),
                num(f(&x["max_abs_theta"])),
                num(f(&x["max_abs_ez"])),
                num(f(&u[0])),
                num(f(&u[1]))
            )
        }),
        "M2" => format!("RMS e_φ / e_θ / e_ψ (rad): {}", both(&|x| join_nums(x, ""))),
        "M3" => both(&|x| format!("{}/8", x)),
        "M4" => both(&|x| num(f(x))),
        "M5" => format!(
            "t90 pick-up / drop; overshoot — {}",
            both(&|x| format!(
                "{} s, {}",
                join_nums(&x["t90"], ""),
                pct(f(&x["overshoot"]))
            ))
        ),
        "M6" => format!(
            "max|z − z_d| after pick-up / drop — {}",
            both(&|x| join_nums(x, " m"))
        ),
        "M7" => format!(
            "peak |e|, settle — {}",
            both(&|x| {
                x.as_array()
                    .map(|a| {
                        a.iter()
                            .map(|e| {
                                let settle = if e["settle"].is_null() {
                                    format!("never (residual {} rad)", num(f(&e["residual"])))
                                } else {
                                    format!("{} s", num(f(&e["settle"])))
                                };
                                format!("{} rad, {settle}", num(f(&e["peak"])))
                            })
                            .collect::<Vec<_>>()
                            .join("; ")
                    })
                    .unwrap_or_default()
            })
        ),
        "M8" => format!(
            "max f(β̂) roll / pitch / yaw, mass-interval violation — {}",
            both(&|x| format!("{}, {}", join_nums(&x["f"], ""), num(f(&x["mass"]))))
        ),
        "M9" => format!("RMS(ϱ̂_φ − ϱ_φ) (rad/s²): {}", both(&|x| num(f(x)))),
        "M10" => format!(
            "max relative V increase: attitude {}, altitude {}",
            join_nums(&v["attitude"], ""),
            num(f(&v["altitude"]))
        ),
        "M11" => format!(
            "max relative change {} ({})",
            pct(f(&v["max_relative_change"])),
            v["worst"].as_str().unwrap_or("?")
        ),
        "M12" => v
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|r| {
                        let st = |k: &str| {
                            let s = r[k]["status"].as_str().unwrap_or("?");
                            let s = s.split(':').next().unwrap_or(s).to_string();
                            if r[k]["bounded"].as_bool() == Some(true) {
                                "bounded".to_string()
                            } else {
                                format!("not bounded ({s})")
                            }
                        };
                        format!(
                            "s_r = {}: {p} {}, abc {}",
                            short(f(&r["severity"])),
                            st(p),
                            st("abc")
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            })
            .unwrap_or_default(),
        "M13" => format!(
            "max|x − x_d| {} m, max|y − y_d| {} m",
            num(f(&v[0])),
            num(f(&v[1]))
        ),
        _ => v.to_string(),
    }
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn table(out: &mut String, claims: &[&Claim]) {
    out.push_str("| ID | Paper's claim | Preset | Measured | Threshold | Verdict |\n");
    out.push_str("|---|---|---|---|---|---|\n");
    for c in claims {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | **{}** |",
            c.id,
            cell(c.claim),
            cell(&c.preset),
            cell(&measurement(c)),
            cell(&c.threshold),
            verdict(c)
        );
    }
}

/// The claims of the gated preset (M1-M13) and those of the extra presets (`extra`: their
/// names), in the study's order.
pub fn split_claims<'a>(claims: &'a [Claim], extra: &[String]) -> (Vec<&'a Claim>, Vec<&'a Claim>) {
    claims
        .iter()
        .partition(|c| !extra.iter().any(|p| p == claim_preset(c)))
}

/// The paper's claim in a few words, for [`readme_table`].
fn paper_words(id: &str) -> &'static str {
    match id {
        "M1" => "bounded signals, U₁ > 0",
        "M2" => "asymptotic attitude tracking (Figs. 9–11)",
        "M3" => "parameters converge in < 0.1 s (Figs. 5–7)",
        "M4" => "accurate parameter estimates",
        "M5" => "faster mass estimate (Fig. 4)",
        "M6" => "smaller altitude deviation at payload change (Fig. 3)",
        "M7" => "recoil at 0.4 s damped",
        "M8" => "estimates stay in the convex set",
        "M9" => "disturbances traced (Fig. 8)",
        "M10" => "Lyapunov derivation",
        "M11" => "numerical convergence",
        "M12" => "drift prevented under saturation",
        "M13" => "position loop (not in the paper)",
        _ => "",
    }
}

/// The README's short verdict.
fn short_verdict(c: &Claim) -> &'static str {
    match verdict(c) {
        "PASS" => "PASS",
        "FAIL" => "FAIL",
        "REPORTED: holds" => "holds (reported)",
        "REPORTED: does not hold" => "does not hold (reported)",
        _ => "not run",
    }
}

/// The README's condensed claims table (`| Claim | Paper | Measured | Verdict |`) of the gated
/// preset against ABC, from the claims exactly as `claims.json` holds them. `pmabc reproduce`
/// writes it to `readme_claims.md`; the README carries it between the `claims-table` markers,
/// and the reproduce test compares the two row by row.
pub fn readme_table(claims: &[Claim], meta: &Meta) -> String {
    let gated = meta.presets.first().map_or("corrected", String::as_str);
    let mut s =
        format!("| Claim | Paper | Measured (`{gated}` vs `abc`) | Verdict |\n|---|---|---|---|\n");
    let (g, _) = split_claims(claims, meta.presets.get(1..).unwrap_or(&[]));
    for c in g {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            c.id,
            paper_words(c.id),
            cell(&readme_measured(c, gated)),
            short_verdict(c)
        );
    }
    s
}

/// A value, or the `stopped at …` text of a run that did not complete.
fn shown(v: &Value, g: impl Fn(&Value) -> String) -> String {
    v.as_str().map_or_else(|| g(v), str::to_string)
}

fn max_of(v: &Value) -> f64 {
    v.as_array().map_or(f64::NAN, |a| {
        a.iter().map(f).fold(f64::NEG_INFINITY, f64::max)
    })
}

fn readme_measured(c: &Claim, p: &str) -> String {
    let v = &c.value;
    if v.is_null() {
        return "not measured (`--quick`)".into();
    }
    let (a, b) = (&v[p], &v["abc"]);
    let vs = |g: &dyn Fn(&Value) -> String| format!("{} vs {}", shown(a, g), shown(b, g));
    match c.id {
        "M1" => {
            let u = |x: &Value| {
                format!(
                    "[{}, {}] N",
                    num(f(&x["u1_range"][0])),
                    num(f(&x["u1_range"][1]))
                )
            };
            format!(
                "{}; U₁ ∈ {}",
                if c.pass {
                    "both bounded"
                } else {
                    "not both bounded"
                },
                vs(&u)
            )
        }
        "M2" => format!(
            "RMS e on [8, 10] s, worst axis: {} rad",
            vs(&|x| num(max_of(x)))
        ),
        "M3" => format!("{} within 10 % at 0.1 s", vs(&|x| format!("{x}/8"))),
        "M4" => format!("mean normalised error {}", vs(&|x| num(f(x)))),
        "M5" => format!(
            "t90 {}; overshoot {}",
            vs(&|x| join_nums(&x["t90"], " s")),
            vs(&|x| pct(f(&x["overshoot"])))
        ),
        "M6" => vs(&|x| join_nums(x, " m")),
        "M7" => {
            let first = |x: &Value| x.get(0).cloned().unwrap_or(Value::Null);
            let settle = |e: &Value| {
                if e["settle"].is_null() {
                    "never resettles".to_string()
                } else {
                    format!("settled in {} s", num(f(&e["settle"])))
                }
            };
            let pm = shown(a, |x| {
                let e = first(x);
                format!("peak {} rad, {}", num(f(&e["peak"])), settle(&e))
            });
            let abc = shown(b, |x| settle(&first(x)));
            format!("{pm} (ABC {abc}) — ideal actuators only")
        }
        "M8" => {
            let g = |x: &Value| num(max_of(&x["f"]).max(f(&x["mass"])));
            format!("max f(β̂) = {} (ABC {})", shown(a, g), shown(b, g))
        }
        "M9" => format!("RMS(ϱ̂_φ − ϱ_φ) {} (threshold {M9_MAX})", vs(&|x| num(f(x)))),
        "M10" => {
            let all_negative = max_of(&v["attitude"]) < 0.0 && f(&v["altitude"]) < 0.0;
            format!(
                "max relative V increase: attitude {}, altitude {}{}",
                join_nums(&v["attitude"], ""),
                num(f(&v["altitude"])),
                if all_negative {
                    " (all < 0: V decreases strictly)"
                } else {
                    ""
                }
            )
        }
        "M11" => format!("{} change at dt/2", pct(f(&v["max_relative_change"]))),
        "M12" => {
            let at = |k: &str| {
                let s: Vec<String> = v
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter(|r| r[k]["bounded"].as_bool() == Some(true))
                    .map(|r| short(f(&r["severity"])))
                    .collect();
                if s.is_empty() {
                    "none".to_string()
                } else {
                    s.join(", ")
                }
            };
            format!("bounded at s_r = {} vs {}", at(p), at("abc"))
        }
        "M13" => format!("max |e_x| {} m, |e_y| {} m", num(f(&v[0])), num(f(&v[1]))),
        _ => v.to_string(),
    }
}

/// The markdown claims table of the gated preset, as report.md prints it.
pub fn gated_table(claims: &[Claim], meta: &Meta) -> String {
    let mut s = String::new();
    let (g, _) = split_claims(claims, meta.presets.get(1..).unwrap_or(&[]));
    table(&mut s, &g);
    s
}

fn claim<'a>(claims: &'a [Claim], id: &str, preset: &str) -> Option<&'a Claim> {
    claims
        .iter()
        .find(|c| c.id == id && claim_preset(c) == preset)
}

/// The paragraphs on the claims that do not hold (spec §5), with this study's numbers.
pub fn not_holding(study: &Study, claims: &[Claim], meta: &Meta) -> String {
    let mut s = String::new();
    let gated = meta.presets.first().map_or("corrected", String::as_str);
    let presets: Vec<&str> = meta.presets.iter().map(String::as_str).collect();

    // M9.
    let mut m9 = Vec::new();
    let (mut traced, mut not_traced, mut stopped) = (Vec::new(), Vec::new(), Vec::new());
    for c in presets.iter().filter_map(|p| claim(claims, "M9", p)) {
        let p = claim_preset(c).to_string();
        let mut who = vec![p.clone()];
        if p == gated {
            who.push("abc".into());
        }
        for w in who {
            let x = &c.value[&w];
            if let Some(st) = x.as_str() {
                m9.push(format!("{w} {st}"));
                stopped.push(format!("`{w}`"));
            } else {
                m9.push(format!("{w} {}", num(f(x))));
                if f(x) < M9_MAX {
                    traced.push(format!("`{w}`"));
                } else {
                    not_traced.push(format!("`{w}`"));
                }
            }
        }
    }
    let mut verdict_text = if traced.is_empty() && stopped.is_empty() {
        "It does not hold for any variant measured here".to_string()
    } else {
        let mut parts = Vec::new();
        if !not_traced.is_empty() {
            parts.push(format!("It does not hold for {}", not_traced.join(", ")));
        }
        if !traced.is_empty() {
            parts.push(format!("it holds for {}", traced.join(", ")));
        }
        if !stopped.is_empty() {
            parts.push(format!(
                "{} stopped before the window, so it cannot hold there",
                stopped.join(", ")
            ));
        }
        parts.join("; ")
    };
    verdict_text.push_str(". M9 is reported, not gated (spec §5, §2.2, §6.5).");
    let tau = rho_time_constants(gated);
    let _ = writeln!(
        s,
        "### M9: the disturbances are not traced (Fig. 8)\n\n\
         RMS(ϱ̂_φ − ϱ_φ) on [5, 10] s: {} (threshold < {M9_MAX}; ϱ̂ ≡ 0 would score 0.707). \
         With the Table 2 gains the disturbance estimator's time constant is 2c₂/(γ_ϱ·I) ≈ {} s \
         (roll), {} s (pitch) and {} s (yaw), against a disturbance period of 6.25 s, and the \
         recoil at 0.4 s leaves a lasting offset (ϱ̂_φ ≈ −0.2, visible in Fig. 8). Raising γ_ϱ \
         about 1000× exposes the bilinear β̂₁ϱ̂ ill-conditioning instead (ϱ̂ absorbs the recoil \
         while β̂_φ1 → 0). {verdict_text}\n",
        m9.join(", "),
        num(tau[0]),
        num(tau[1]),
        num(tau[2])
    );

    // M3/M5/M6 for presets whose DI is as printed.
    for p in presets.iter().skip(1) {
        let failing: Vec<&Claim> = claims
            .iter()
            .filter(|c| claim_preset(c) == *p && c.id != "M9" && !c.pass)
            .collect();
        if failing.is_empty() {
            continue;
        }
        let ids: Vec<&str> = failing.iter().map(|c| c.id).collect();
        let _ = writeln!(s, "### {} do not hold for `{p}`\n", ids.join(", "));
        for c in &failing {
            let _ = writeln!(s, "- **{}** ({}): {}.", c.id, c.claim, measurement(c));
        }
        let why = if *p == "faithful" {
            "Spec §5 expects M3, M5 and M6 to fail here (its prototype also gave M4 = 0.31 > 0.25). \
             `faithful` keeps the derivative-integral (DI) term as printed in (29)/(42), inside the \
             z₂ bracket. That law does not give the paper's own inequalities (30)/(43), and it \
             makes the mass estimate slower than ABC's (spec §0, erratum E16). The claims hold \
             only for the Lyapunov-consistent DI β̂̇ = γ(τ + S·D) with the oracle sign \
             (`corrected`) or, for the mass, with an implementable law (`practical`: composite \
             adaptation, N5)."
        } else {
            "See spec §5: M3, M5 and M6 hold only for the Lyapunov-consistent DI with the oracle \
             sign, or with an implementable sign/composite law for the mass."
        };
        let _ = writeln!(s, "\n{why}\n");
    }

    // M7: ideal actuators.
    let v = VehicleParams::table1();
    let u2_avail = v.l * v.k * v.omega_max * v.omega_max;
    let peak_u2 = study
        .runs
        .get(&format!("S1/{gated}"))
        .map(|r| r.outcome.metrics.bounded.max_abs_torque[0]);
    let m7 = claim(claims, "M7", gated)
        .map(measurement)
        .unwrap_or_default();
    let gated_completed = study
        .runs
        .get(&format!("S1/{gated}"))
        .is_some_and(|r| r.outcome.status.is_ok());
    let _ = write!(
        s,
        "### M7: \"successfully damped\" only with ideal actuators\n\n{m7}. "
    );
    if gated_completed {
        let _ = write!(
            s,
            "The claim holds in S1, whose actuators are ideal: the peak commanded roll torque is \
             {} N·m, against l·k·Ω_max² = {} N·m that the rotors can give (spec §4.3: the 10 ms \
             pulse needs about 30 N·m). ",
            peak_u2.map_or("n/a".into(), num),
            num(u2_avail)
        );
    } else {
        let _ = write!(
            s,
            "The S1 run of `{gated}` stopped early, so M7 was not measured. "
        );
    }
    if let Some(r) = study.runs.get(&format!("S3-sr1/{gated}")) {
        let m12 = claim(claims, "M12", gated).is_some_and(|c| c.pass);
        let _ = write!(
            s,
            "With rotor limits (S3) at full recoil severity `{gated}` ends with `{}`; at s_r = 0 and \
             0.1 it {} (M12). ",
            r.outcome.status,
            if m12 { "stays bounded" } else { "does not stay bounded" }
        );
    }
    let _ = writeln!(s, "{}\n", abc_recoil(claims, gated));

    // GAS vs UUB.
    let _ = writeln!(
        s,
        "### \"Globally asymptotically stable\" is only uniformly ultimately bounded\n\n\
         With the corrected estimators V̇ = −c₁z_a² − c₂z_r² + 2β₁(ϱ̃ϱ̇/γ_ϱ + χ̃χ̇/γ_χ) + (DI and \
         projection terms): the disturbance term is sign-indefinite whenever ϱ varies, so (27)'s \
         δ > 0 and the result is ultimate boundedness (erratum E14). There is nothing numerical \
         to gate; M10 checks the sign structure where it is exact (S0: no disturbance, V never \
         increases).\n"
    );

    // Estimates do not stay converged (measured on a completed run only).
    if let Some(r) = study
        .runs
        .get(&format!("S1/{gated}"))
        .filter(|r| r.outcome.status.is_ok())
    {
        let m = &r.outcome.metrics;
        let stay = stay_converged(r.trace.as_ref());
        let _ = writeln!(
            s,
            "### The estimates do not stay converged\n\n\
             `{gated}`: {}/8 attitude parameters are within tolerance at 0.1 s (M3), {} at the end \
             of the run; the mean normalised error over [1, 10] s is {} (M4){}. The DI term is \
             proportional to the tracking errors, so it vanishes as they do, and the gradient \
             term then drifts under the unmodelled ϱ (Figs. 5-7, spec §5).\n",
            m.params_converged,
            stay.as_ref()
                .map_or("n/a".to_string(), |s| format!("{}/8", s.at_end)),
            num(m.param_error),
            stay.map_or(String::new(), |s| format!(
                ", and the worst parameter is off by {} of ‖β‖ at some time in [1, 10] s",
                pct(s.worst)
            ))
        );
    }
    let _ = writeln!(
        s,
        "Every resolution of the paper's errata, with the code that implements it and the option \
         that switches back to the printed form, is listed in `docs/errata.md` of the repository.\n"
    );
    s
}

/// The sentence on ABC at the recoil, from its M7 and M8 values.
fn abc_recoil(claims: &[Claim], gated: &str) -> String {
    let m7 = claim(claims, "M7", gated).map(|c| &c.value["abc"]);
    let m8 = claim(claims, "M8", gated).map(|c| &c.value["abc"]);
    if let Some(st) = m7.and_then(Value::as_str) {
        return format!("ABC {st}.");
    }
    let settle = m7
        .and_then(|v| v.get(0))
        .map(|e| {
            if e["settle"].is_null() {
                "it never settles back to 1e-3 rad within 1.6 s".to_string()
            } else {
                format!("it settles back to 1e-3 rad in {} s", num(f(&e["settle"])))
            }
        })
        .unwrap_or_else(|| "it has no recoil event".into());
    let outside = m8.is_some_and(|v| {
        let fmax = v["f"].as_array().map_or(f64::NAN, |a| {
            a.iter().map(f).fold(f64::NEG_INFINITY, f64::max)
        });
        fmax.max(f(&v["mass"])) > M8_MAX
    });
    format!(
        "ABC's peak comes with estimates that burst at the recoil (Figs. 5-7): {settle}, and its \
         estimates {} the convex set (M8).",
        if outside { "leave" } else { "stay in" }
    )
}

/// The disturbance estimators' time constants 2c₂/(γ_ϱ·I) \[s\] (roll, pitch, yaw) of `preset`
/// on S1: with z_r ≈ 0 the estimate follows ϱ̂̇ ≈ −(γ_ϱ·I/(2c₂))·ϱ̃ (spec §2.2); NaN when the
/// preset has no disturbance estimator.
pub fn rho_time_constants(preset: &str) -> [f64; 3] {
    let settings = pmabc_core::control::Preset::from_name(preset).and_then(|p| {
        let b = pmabc_sim::scenario::builtin("S1")?;
        let cfg = b.scenario().resolve().ok()?.with_preset(p);
        match cfg.controller {
            pmabc_sim::config::ControllerConfig::Pmabc(s) => Some(s),
            _ => None,
        }
    });
    let Some(s) = settings else {
        return [f64::NAN; 3];
    };
    let tau = |g: &pmabc_core::control::settings::AttitudeGains, i: f64| {
        if g.gamma_rho > 0.0 && i > 0.0 {
            2.0 * g.c2 / (g.gamma_rho * i)
        } else {
            f64::NAN
        }
    };
    [
        tau(&s.roll, s.model.ix),
        tau(&s.pitch, s.model.iy),
        tau(&s.yaw, s.model.iz),
    ]
}

/// The S4 section (spec §4.4, §7 `PlausibleK`): S1 with k = 1.4865e-5 and Ω_max = 908 rad/s,
/// M3, M4 and the peak commanded roll torque of the gated preset and ABC; empty when the study
/// did not fly S4 (`--quick`).
pub fn s4_section(study: &Study, gated: &str) -> String {
    let rows: Vec<(&str, &pmabc_sim::study::StudyRun)> = [gated, "abc"]
        .into_iter()
        .filter_map(|p| study.runs.get(&format!("S4/{p}")).map(|r| (p, r)))
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "## S4: plausible rotor constant (report only)\n\n\
         S1 with k = 1.4865e-5 and Ω_max = 908 rad/s (spec §4.4). k enters only through Ω_Φ and \
         the rotor limits, and S4's actuators are ideal, so spec §7 expects the same conclusions \
         as S1 (its prototype: `corrected` M3 7/8, M4 0.07; ABC M4 7.8, |U₂| up to 28 N·m).\n\n\
         | Preset | Status | M3: parameters within tolerance at 0.1 s | M4: mean normalised error | max \\|U₂\\| [N·m] |\n\
         |---|---|---:|---:|---:|\n",
    );
    for (p, r) in rows {
        let m = &r.outcome.metrics;
        let (m3, m4) = match pmabc_sim::claims::stopped(&r.outcome.status) {
            Some(st) => (st.clone(), st),
            None => (format!("{}/8", m.params_converged), num(m.param_error)),
        };
        let _ = writeln!(
            s,
            "| {p} | {} | {m3} | {m4} | {} |",
            r.outcome.status.kind(),
            num(m.bounded.max_abs_torque[0])
        );
    }
    s.push('\n');
    s
}

struct Stay {
    at_end: usize,
    worst: f64,
}

const PARAMS: [(&str, usize); 8] = [
    ("beta_phi1", 0),
    ("beta_phi2", 0),
    ("beta_phi3", 0),
    ("beta_theta1", 1),
    ("beta_theta2", 1),
    ("beta_theta3", 1),
    ("beta_psi1", 2),
    ("beta_psi2", 2),
];

fn stay_converged(tr: Option<&pmabc_sim::log::Trace>) -> Option<Stay> {
    let tr = tr?;
    let t = tr.column("t");
    let last = tr.rows.len().checked_sub(1)?;
    let truth: Vec<Vec<f64>> = PARAMS.iter().map(|(c, _)| tr.column(c)).collect();
    let hat: Vec<Vec<f64>> = PARAMS
        .iter()
        .map(|(c, _)| tr.column(&format!("{c}_hat")))
        .collect();
    let norm = |k: usize, ch: usize| -> f64 {
        PARAMS
            .iter()
            .enumerate()
            .filter(|(_, (_, c))| *c == ch)
            .map(|(j, _)| truth[j][k] * truth[j][k])
            .sum::<f64>()
            .sqrt()
    };
    let mut at_end = 0;
    let mut worst = 0.0f64;
    for (j, &(_, ch)) in PARAMS.iter().enumerate() {
        if param_within_tolerance(hat[j][last], truth[j][last], norm(last, ch)) {
            at_end += 1;
        }
        for k in 0..=last {
            if t[k] >= 1.0 {
                worst = worst.max((hat[j][k] - truth[j][k]).abs() / norm(k, ch));
            }
        }
    }
    Some(Stay { at_end, worst })
}

/// report.md.
pub fn markdown(study: &Study, claims: &[Claim], meta: &Meta, figures: &[Saved]) -> String {
    let mut s = String::new();
    let gated = meta.presets.first().map_or("corrected", String::as_str);
    let _ = writeln!(
        s,
        "# pmabc reproduce: the paper's simulation study\n\n\
         Projection-modification robust adaptive backstepping (PMABC) for a quadcopter with payload \
         and gun recoil, reproduced against the implementation spec's acceptance metrics (spec §5). \
         PMABC is the `{gated}` preset; ABC is the baseline.\n"
    );
    let _ = writeln!(s, "## How this was produced\n");
    let _ = writeln!(s, "- Command: `{}`", meta.command);
    let _ = writeln!(
        s,
        "- Integration: fixed-step RK4, dt = {} s{}; traces logged every {} steps ({} s); peaks at \
         full step resolution",
        meta.dt,
        if meta.quick {
            " (`--quick`: the dt/2 run of M11 and the informational S3 s_r = 1 and S4 runs are skipped)"
        } else {
            ""
        },
        meta.log_every,
        short(meta.log_every as f64 * meta.dt)
    );
    if let Some(cdt) = meta.comparison_dt {
        let _ = writeln!(
            s,
            "- the presets above apply to the paper's study (S0-S4); the comparison beyond the \
             paper flies S5 and S6 at dt = {} s with its fixed controllers",
            short(cdt)
        );
    }
    let mut all = meta.presets.clone();
    all.push("abc".into());
    let _ = writeln!(
        s,
        "- Presets: {} (claims gated on `{gated}`; the others are reported)",
        all.iter()
            .map(|p| format!("`{p}`"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let cpu: f64 = study.runs.values().map(|r| r.wall_s).sum();
    let _ = writeln!(
        s,
        "- Wall time: {:.1} s for the study ({} runs and the two Lyapunov checks of M10, {:.1} s of \
         run time in total) and {:.1} s for the figures, on {} core(s) with {} worker thread(s)",
        meta.study_wall_s,
        study.runs.len(),
        cpu,
        meta.figures_wall_s,
        meta.cores,
        meta.jobs
    );
    let verdict_line = if study.gated_pass() {
        "**every gated claim passes**"
    } else {
        "**a gated claim FAILS**"
    };
    let _ = writeln!(
        s,
        "- Result: {verdict_line} (PASS/FAIL are gated claims; REPORTED ones are measured \
         and compared with the threshold but do not fail the run)\n"
    );

    let _ = writeln!(s, "## Claims (`{gated}` vs `abc`)\n");
    let (g, extra) = split_claims(claims, meta.presets.get(1..).unwrap_or(&[]));
    table(&mut s, &g);
    if !extra.is_empty() {
        let _ = writeln!(s, "\n### Extra presets (reported, not gated)\n");
        table(&mut s, &extra);
    }
    s.push('\n');

    let _ = writeln!(s, "## Figures\n");
    let _ = writeln!(
        s,
        "Scenario S1 (spec §4.1): recoil at 0.4 s, 1 kg payload picked up at 2 s and dropped at \
         5 s, the disturbance sin(8πt/25) on all three axes. Each figure is also available as SVG.\n"
    );
    for fig in figures {
        let png = file_name(&fig.png);
        let svg = file_name(&fig.svg);
        let _ = writeln!(
            s,
            "### {}\n\n![{}]({png})\n\n[SVG]({svg})\n",
            fig.title, fig.title
        );
    }

    let _ = writeln!(s, "## Claims that do not hold, and why\n");
    s.push_str(&not_holding(study, claims, meta));

    s.push_str(&s4_section(study, gated));

    let _ = writeln!(s, "## Runs\n");
    let _ = writeln!(
        s,
        "| Run | Status | At dt/4 | Steps | Wall (s) |\n|---|---|---|---|---|"
    );
    for (k, r) in &study.runs {
        let _ = writeln!(
            s,
            "| {k} | {} | {} | {} | {:.2} |",
            cell(&r.outcome.status.to_string()),
            r.step_check.as_ref().map_or("", |c| c.verdict.name()),
            r.steps,
            r.wall_s
        );
    }
    let _ = writeln!(
        s,
        "| S0/lyapunov (attitude, altitude) | see M10 | | | |\n\n\
         A run that stops early shows its exit status (`thrust_nonpositive`: the commanded U₁ ≤ 0, \
         Remark 1). Under rotor limits (S3) spec §5 (M12) and §7 expect ABC to lose control at \
         every severity, and both controllers at full recoil severity (s_r = 1). Each stopped \
         run was flown again at a quarter of its step to a little past its stop (\"At dt/4\"; \
         docs/scenarios.md, \"Was it the step?\"): `converged` means it stopped the same way \
         at the same time, so the stop is the closed loop's; `step_size` means it flew past, \
         so the step stopped it, not the controller."
    );
    s
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The files written by [`write()`].
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// claims.json.
    pub claims_json: PathBuf,
    /// report.md.
    pub report_md: PathBuf,
    /// readme_claims.md: [`readme_table`], for the README.
    pub readme_claims_md: PathBuf,
}

/// Write `dir/claims.json`, `dir/report.md` and `dir/readme_claims.md` (atomically); `extra` (markdown, e.g. the
/// [`crate::beyond`] section) is appended to the report.
pub fn write(
    dir: &Path,
    study: &Study,
    meta: &Meta,
    figures: &[Saved],
    extra: &str,
) -> Result<Written, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let cl = claims(study, meta);
    let json = serde_json::to_string_pretty(&cl).map_err(|e| e.to_string())? + "\n";
    let claims_json = dir.join("claims.json");
    pmabc_sim::output::write_atomic(&claims_json, json.as_bytes()).map_err(|e| e.to_string())?;
    let md = markdown(study, &cl, meta, figures) + extra;
    let report_md = dir.join("report.md");
    pmabc_sim::output::write_atomic(&report_md, md.as_bytes()).map_err(|e| e.to_string())?;
    let readme_claims_md = dir.join("readme_claims.md");
    pmabc_sim::output::write_atomic(&readme_claims_md, readme_table(&cl, meta).as_bytes())
        .map_err(|e| e.to_string())?;
    Ok(Written {
        claims_json,
        report_md,
        readme_claims_md,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(num(6.6e-5), "6.60e-5");
        assert_eq!(num(0.0367), "0.0367");
        assert_eq!(num(0.11361), "0.114");
        assert_eq!(num(11.26), "11.3");
        assert_eq!(num(0.0), "0");
    }

    #[test]
    fn s4_section_lists_the_measured_s4_runs_and_is_absent_without_them() {
        use pmabc_sim::claims::Outcome;
        use pmabc_sim::study::StudyRun;
        let run = |converged: u32, err: f64, u2: f64| {
            let mut metrics = pmabc_sim::metrics::RunMetrics {
                params_converged: converged,
                param_error: err,
                ..Default::default()
            };
            metrics.bounded.max_abs_torque = [u2, 0.0, 0.0];
            StudyRun {
                scenario: "S4".into(),
                preset: String::new(),
                step_check: None,
                outcome: Outcome {
                    status: pmabc_sim::runner::ExitStatus::Ok,
                    metrics,
                },
                trace: None,
                wall_s: 0.0,
                steps: 0,
            }
        };
        let mut study = Study {
            runs: Default::default(),
            claims: Vec::new(),
            lyapunov: Default::default(),
            lyapunov_status: (
                pmabc_sim::runner::ExitStatus::Ok,
                pmabc_sim::runner::ExitStatus::Ok,
            ),
        };
        assert_eq!(s4_section(&study, "corrected"), "");
        study
            .runs
            .insert("S4/corrected".into(), run(7, 0.0702, 29.5));
        study.runs.insert("S4/abc".into(), run(1, 7.75, 48.6));
        let s = s4_section(&study, "corrected");
        assert!(
            s.contains("| corrected | ok | 7/8 | 0.0702 | 29.5 |"),
            "{s}"
        );
        assert!(s.contains("| abc | ok | 1/8 | 7.75 | 48.6 |"), "{s}");
    }

    #[test]
    fn m9_time_constants_are_those_of_table_2() {
        // Table 2: c₂ = 4.776 / 5.98 / 2.8 and γ_ϱ = 10 / 1.2 / 10 (roll / pitch / yaw), with
        // Table 1's inertias; the report audit computed 2c₂/(γ_ϱ·I) by hand: 112.2, 1170.7 and
        // 65.8 s (to the 0.1 s it printed).
        let t = rho_time_constants("corrected");
        for (got, want) in t.iter().zip([112.2, 1170.7, 65.8]) {
            assert!((got - want).abs() < 0.06, "{t:?}");
        }
    }

    #[test]
    fn verdicts() {
        let mut c = m11_not_run("corrected");
        assert_eq!(verdict(&c), "NOT RUN");
        c.value = Value::from(1.0);
        c.gate = true;
        c.pass = true;
        assert_eq!(verdict(&c), "PASS");
        c.pass = false;
        assert_eq!(verdict(&c), "FAIL");
        c.gate = false;
        assert_eq!(verdict(&c), "REPORTED: does not hold");
    }
}
