//! The robustness property shared by the cargo-fuzz target (`fuzz/fuzz_targets/scenario.rs`)
//! and its bounded proptest twin (`tests/robustness.rs`): any bytes, read as a scenario file,
//! are either rejected with located, non-empty messages, or resolve to a configuration that
//! prints back to itself and runs (at most [`MAX_STEPS`] steps) to a typed exit status, with
//! every number of the CSV log and of the summary finite. Nothing may panic or hang.
//!
//! A broken property panics with a message naming what broke (libFuzzer and proptest both
//! report panics, with the input).

use pmabc_sim::config::{IntegratorConfig, SimConfig};
use pmabc_sim::log::{CsvLog, COLUMNS};
use pmabc_sim::metrics::Metrics;
use pmabc_sim::output::RunSummary;
use pmabc_sim::runner::{run, ExitStatus, Observer};
use pmabc_sim::scenario::{load, Overrides, PrintStyle, Scenario, ScenarioErrors};

/// Most steps simulated per case (RK4; [`MAX_DOPRI_STEPS`] for Dormand–Prince, whose substeps
/// are bounded by `runner::DOPRI_MIN_STEP`), so that a case costs milliseconds.
pub const MAX_STEPS: u64 = 300;
/// Most output steps for Dormand–Prince cases.
pub const MAX_DOPRI_STEPS: u64 = 3;

/// What happened to an input.
#[derive(Debug)]
pub enum Outcome {
    /// Not UTF-8: not a TOML file at all.
    NotText,
    /// Rejected with this many errors.
    Rejected(usize),
    /// Accepted and run to this status.
    Ran(ExitStatus),
}

/// Check the property for one input (panics when it does not hold).
pub fn check(data: &[u8]) -> Outcome {
    let Ok(text) = std::str::from_utf8(data) else {
        return Outcome::NotText;
    };
    match load(text, "fuzz.toml", &Overrides::default()) {
        Err(e) => {
            check_errors(text, &e);
            Outcome::Rejected(e.errors.len())
        }
        Ok(l) => {
            check_printed(&l.scenario, &l.config);
            Outcome::Ran(check_run(l.config))
        }
    }
}

fn check_errors(text: &str, e: &ScenarioErrors) {
    assert!(!e.errors.is_empty(), "rejected without an error");
    let n_lines = text.split('\n').count();
    for err in &e.errors {
        assert!(!err.message.trim().is_empty(), "empty message: {err:?}");
        if let Some((l, c)) = err.line_col {
            assert!(
                l >= 1 && l <= n_lines && c >= 1,
                "bad location {l}:{c} in {n_lines} lines: {err:?}"
            );
        }
        if let Some(s) = &err.span {
            assert!(
                s.start <= text.len(),
                "span {s:?} beyond the text ({} bytes)",
                text.len()
            );
        }
    }
    let shown = e.to_string();
    assert!(!shown.is_empty());
}

/// Both printed forms read back to the same configuration (the printer's contract).
fn check_printed(s: &Scenario, want: &SimConfig) {
    for style in [PrintStyle::Inherit, PrintStyle::Explicit] {
        let printed = s.to_commented_toml(style);
        let back = Scenario::from_toml(&printed)
            .unwrap_or_else(|e| panic!("{style:?} print does not parse: {e}\n{printed}"));
        let cfg = back
            .resolve()
            .unwrap_or_else(|e| panic!("{style:?} print does not resolve: {e}\n{printed}"));
        assert!(
            cfg == *want,
            "{style:?} print resolves differently:\n{printed}"
        );
    }
}

fn check_run(mut cfg: SimConfig) -> ExitStatus {
    let cap = match cfg.integrator {
        IntegratorConfig::Rk4 => MAX_STEPS,
        IntegratorConfig::Dopri5 { .. } => MAX_DOPRI_STEPS,
    };
    cfg.duration = cfg.duration.min(cap as f64 * cfg.dt);
    let n = (cfg.duration / cfg.dt).round() as u64;
    let mut log = CsvLog::new(Vec::new(), cfg.log_every, cfg.controller_q());
    let mut metrics = Metrics::new(&cfg);
    let result = {
        let mut obs: [&mut dyn Observer; 2] = [&mut log, &mut metrics];
        run(&cfg, &mut obs)
            .unwrap_or_else(|e| panic!("validated settings rejected by the law: {e}"))
    };
    assert!(result.steps <= n, "{} steps of {n}", result.steps);
    assert!(result.t_end.is_finite());
    let message = result.status.to_string();
    for bad in ["NaN", "inf"] {
        assert!(
            !message.contains(bad),
            "status message with {bad}: {message}"
        );
    }
    if let Some(t) = result.status.time() {
        assert!(
            t.is_finite() && t <= cfg.duration + cfg.dt,
            "status time {t}"
        );
    }

    let csv = String::from_utf8(log.into_inner().expect("in-memory log")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(COLUMNS.join(",").as_str()));
    let has_xy = cfg.references.position.is_some();
    let mut rows = 0;
    for line in lines {
        rows += 1;
        let vals: Vec<&str> = line.split(',').collect();
        assert_eq!(vals.len(), COLUMNS.len(), "row {rows}: {line}");
        for (name, v) in COLUMNS.iter().zip(&vals) {
            let x: f64 = v
                .parse()
                .unwrap_or_else(|_| panic!("{name} = `{v}` is not a number"));
            let optional = !has_xy && (*name == "x_ref" || *name == "y_ref");
            assert!(
                x.is_finite() || (optional && x.is_nan()),
                "row {rows}: {name} = {v}"
            );
        }
    }
    assert!(rows >= 1, "no row logged");

    let summary = RunSummary::new(&cfg, result.clone(), metrics.into_result());
    // Windows the run did not reach or did not fly to their end (cut at the duration), from
    // the windows' definitions (spec §5 as scaled in metrics.rs: M2 on [T − 2, T], M3 at 0.1 s, M4 on
    // [1, T], M9 on [T/2, T], a payload event's to the next event and to t + 1 s, a shot's
    // [t, t + 1.6 s]) and the time the run reached: only their values may be null.
    let m = &summary.metrics;
    let t_end_ok = |end: f64| m.t_end >= end.min(cfg.duration) - 0.5 * cfg.dt - 1e-12;
    let mut unreached = Vec::new();
    for (missed, keys) in [
        (!t_end_ok(cfg.duration), &["rms_att", "rho_rms"][..]),
        // M4's window starts at 1 s: a shorter run has none.
        (
            !t_end_ok(cfg.duration) || cfg.duration < 1.0,
            &["param_error"][..],
        ),
        // M3 is an instant, not a window: not cut at the duration.
        (
            m.t_end < 0.1 - 0.5 * cfg.dt - 1e-12,
            &["params_converged", "params_converged_each"][..],
        ),
    ] {
        if missed {
            unreached.extend(keys.iter().map(|k| format!("summary.metrics.{k}")));
        }
    }
    let mut events: Vec<f64> = m.mass_events.iter().map(|e| e.t).collect();
    events.push(f64::INFINITY);
    for (i, e) in m.mass_events.iter().enumerate() {
        let next = events[i + 1];
        if m.t_end < e.t - 1e-12 || !t_end_ok(next.max(e.t + 1.0)) {
            for k in ["overshoot", "max_abs_ez"] {
                unreached.push(format!("summary.metrics.mass_events[{i}].{k}"));
            }
        }
    }
    for (i, e) in m.recoil_events.iter().enumerate() {
        if m.t_end < e.t - 1e-12 || !t_end_ok(e.t + 1.6) {
            for k in ["peak_phi", "peak_theta", "residual"] {
                unreached.push(format!("summary.metrics.recoil_events[{i}].{k}"));
            }
        }
    }
    // A stopped fixed-step run is flown again at dt/4 (pmabc_sim::step_check); a completed
    // or adaptive-step run is not, and only then is `status.step_check` null.
    let rk4 = matches!(cfg.integrator, pmabc_sim::config::IntegratorConfig::Rk4);
    assert_eq!(
        summary.step_check.is_some(),
        !result.status.is_ok() && rk4,
        "{:?}",
        summary.step_check
    );
    match &summary.step_check {
        None => unreached.push("summary.status.step_check".to_string()),
        // Not flown (sensors defined per step): the check has no exit status.
        Some(c) if c.status.is_none() => {
            assert_eq!(c.verdict, pmabc_sim::step_check::StepVerdict::NotComparable);
            unreached.push("summary.status.step_check.status".to_string());
        }
        Some(_) => {}
    }
    no_null(&summary.to_json(), "summary", &unreached);
    result.status
}

/// serde_json writes a non-finite f64 as `null`: only the optional fields, and the values of
/// windows the run did not reach (`unreached`, full paths), may be null.
fn no_null(v: &serde_json::Value, path: &str, unreached: &[String]) {
    const OPTIONAL: [&str; 3] = ["t90", "settle", "max_abs_exy"];
    match v {
        serde_json::Value::Null => {
            let leaf = path.rsplit('.').next().unwrap_or(path);
            assert!(
                OPTIONAL.contains(&leaf)
                    || path == "summary.status.t"
                    || unreached.iter().any(|u| u == path),
                "summary: {path} is null (non-finite, or a window the run reached)"
            );
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                no_null(x, &format!("{path}[{i}]"), unreached);
            }
        }
        serde_json::Value::Object(o) => {
            for (k, x) in o {
                no_null(x, &format!("{path}.{k}"), unreached);
            }
        }
        _ => {}
    }
}
