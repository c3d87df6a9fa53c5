//! Beyond the paper: PMABC against the controllers users fly today, on the same scenarios.
//!
//! [`compare`] runs every (scenario, [`Contender`]) pair in parallel (rayon) and measures, per
//! run, at every integration step:
//!
//! * **position RMS** \[m\]: √(mean ‖e_p‖²) over the whole run, with e_p = p − p_d in 3-D when
//!   the scenario has position references, else e_p = z − z_d only (with the attitude
//!   commanded directly, x and y drift by design, spec §4.1);
//! * **attitude RMS** \[rad\]: √(mean (e_φ² + e_θ² + e_ψ²)) against the attitude references
//!   each law tracks (the references themselves, or the law's own command from the position
//!   loop), ψ error wrapped to (−π, π];
//! * **max position error within 1 s after each payload event** \[m\]
//!   ([`PAYLOAD_WINDOW`]; an event less than 1 s before the end gets the part that was flown,
//!   an event after a failure none);
//! * **success**: the run completed (exit status `ok`) and ‖e_p‖ stayed below
//!   [`SUCCESS_ERROR`] = 1 m at every step. 1 m is a tenth of the default fly-away limit
//!   (100 m) and about twice the F450-class frame's diameter: beyond it a real flight would
//!   be called lost even though the simulation carries on;
//! * **control effort**: RMS of the applied U₁ \[N\] and of the applied ‖(U₂, U₃, U₄)‖ [N·m] (after
//!   allocation and rotor limits; two numbers, since
//!   thrust and torques have different units; ∫ΣUᵢ²dt would add newtons to newton-metres).
//!
//! The contenders are applied to the scenario files exactly as `pmabc run NAME --controller
//! K [--preset P]` does ([`Overrides`]), so the results are reproducible from the CLI.

use crate::config::SimConfig;
use crate::runner::{run, ExitStatus, Observer, StepView};
use crate::scenario::schema::ControllerKind;
use crate::scenario::{Overrides, Scenario, ScenarioErrors};
use crate::step_check::{check_step, StepCheck};
use pmabc_core::control::settings::SettingsError;
use pmabc_core::control::Preset;
use rayon::prelude::*;

/// Window after a payload event in which the maximum position error is taken \[s\].
pub const PAYLOAD_WINDOW: f64 = 1.0;
/// Interval of the kept trace \[s\]: 50 Hz shows every transient of these scenarios (the
/// fastest, a recoil, settles in ≈ 0.2 s) and keeps a 20 s flight at 1,001 points, few enough
/// to draw a path plot point by point.
pub const TRACE_INTERVAL: f64 = 0.02;
/// Largest position error of a successful run \[m\] (see the module docs).
pub const SUCCESS_ERROR: f64 = 1.0;

/// A controller in the comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contender {
    /// PMABC under the `practical` preset (flyable: no oracle).
    PmabcPractical,
    /// The paper's ABC baseline (PMABC under the `abc` preset).
    PmabcAbc,
    /// Cascaded PID as in PX4.
    Pid,
    /// Geometric tracking on SE(3) (Lee 2010).
    Se3,
}

impl Contender {
    /// All four, in table order.
    pub const ALL: [Contender; 4] = [
        Contender::PmabcPractical,
        Contender::PmabcAbc,
        Contender::Pid,
        Contender::Se3,
    ];

    /// Label in tables: `pmabc/practical`, `pmabc/abc`, `pid`, `se3`.
    pub fn label(self) -> &'static str {
        match self {
            Contender::PmabcPractical => "pmabc/practical",
            Contender::PmabcAbc => "pmabc/abc",
            Contender::Pid => "pid",
            Contender::Se3 => "se3",
        }
    }

    /// The command-line overrides that select this controller.
    pub fn overrides(self) -> Overrides {
        let (controller, preset) = match self {
            Contender::PmabcPractical => (ControllerKind::Pmabc, Some(Preset::Practical)),
            Contender::PmabcAbc => (ControllerKind::Pmabc, Some(Preset::Abc)),
            Contender::Pid => (ControllerKind::Pid, None),
            Contender::Se3 => (ControllerKind::Se3, None),
        };
        Overrides {
            controller: Some(controller),
            preset,
            ..Default::default()
        }
    }
}

/// The maximum position error after one payload event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadResponse {
    /// Event time \[s\].
    pub t: f64,
    /// Largest ‖e_p‖ on [t, t + 1 s] \[m\].
    pub max_error: f64,
}

/// The measurements of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct ComparisonRow {
    /// Scenario name.
    pub scenario: String,
    /// Controller.
    pub contender: Contender,
    /// Why the run ended.
    pub status: ExitStatus,
    /// For a stopped RK4 run: what flying it at a quarter of the step showed
    /// ([`crate::step_check`]), so that a stop the step caused is not read as the controller's.
    pub step_check: Option<StepCheck>,
    /// Position RMS \[m\].
    pub pos_rms: f64,
    /// Largest position error over the run \[m\].
    pub pos_max: f64,
    /// Attitude RMS \[rad\].
    pub att_rms: f64,
    /// One entry per payload event the run reached.
    pub payload: Vec<PayloadResponse>,
    /// Completed, and ‖e_p‖ < [`SUCCESS_ERROR`] throughout.
    pub success: bool,
    /// RMS of U₁ \[N\].
    pub thrust_rms: f64,
    /// RMS of ‖(U₂, U₃, U₄)‖ [N·m].
    pub torque_rms: f64,
    /// The flight every [`TRACE_INTERVAL`] (for figures).
    pub trace: Vec<TracePoint>,
    /// The run's master seed (wind and sensor realisations).
    pub seed: u64,
}

/// One (scenario, contender) cell of a Monte Carlo comparison: the runs over every seed.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Controller.
    pub contender: Contender,
    /// Number of runs (seeds).
    pub runs: usize,
    /// Fraction of successful runs \[1\].
    pub success_rate: f64,
    /// Mean over the runs of the position RMS \[m\].
    pub pos_rms: f64,
    /// Largest position error of any run \[m\].
    pub pos_max: f64,
    /// Mean over the runs of the attitude RMS \[rad\].
    pub att_rms: f64,
    /// Largest error 1 s after any payload event of any run \[m\] (None: no event reached).
    pub payload_max: Option<f64>,
    /// Mean RMS of U₁ \[N\].
    pub thrust_rms: f64,
    /// Mean RMS of ‖(U₂, U₃, U₄)‖ [N·m].
    pub torque_rms: f64,
    /// Exit statuses other than `ok`, with their counts.
    pub failures: Vec<(&'static str, usize)>,
    /// The step-check verdicts of the stopped runs ([`crate::step_check`]), with their counts.
    pub step_checks: Vec<(&'static str, usize)>,
}

/// Add one to `name`'s count, keeping first-appearance order.
fn count(counts: &mut Vec<(&'static str, usize)>, name: &'static str) {
    match counts.iter_mut().find(|(k, _)| *k == name) {
        Some(f) => f.1 += 1,
        None => counts.push((name, 1)),
    }
}

/// Whether a scenario draws random numbers (Dryden turbulence or sensor noise), i.e. whether
/// its seed matters.
pub fn is_random(s: &Scenario) -> bool {
    s.sensors.is_some()
        || s.disturbances
            .wind
            .as_ref()
            .is_some_and(|w| w.dryden.is_some())
}

/// Copies of a scenario with seeds `0..n` (distinct wind and sensor realisations); a
/// scenario without randomness ([`is_random`]) gives one run, since its seeds would repeat
/// the same flight.
pub fn seeded(scenario: &Scenario, n: u64) -> Vec<Scenario> {
    let n = if is_random(scenario) { n } else { n.min(1) };
    (0..n)
        .map(|seed| Scenario {
            seed,
            ..scenario.clone()
        })
        .collect()
}

/// One sample of a compared flight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    /// Time \[s\].
    pub t: f64,
    /// Position (x, y, z) \[m\].
    pub pos: [f64; 3],
    /// Reference (x_d, y_d, z_d) \[m\] (x_d = x, y_d = y without position references).
    pub pos_ref: [f64; 3],
    /// ‖e_p‖ as in the position RMS \[m\].
    pub err: f64,
}

/// The results of a comparison, one row per (scenario, contender), scenarios outermost.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ComparisonTable {
    /// The rows.
    pub rows: Vec<ComparisonRow>,
}

/// Why a comparison could not run.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A scenario did not resolve under a contender's overrides.
    #[error("{scenario} with {contender}: {source}")]
    Scenario {
        /// Scenario name.
        scenario: String,
        /// Contender label.
        contender: &'static str,
        /// The errors.
        source: ScenarioErrors,
    },
    /// A law rejected its settings.
    #[error("{scenario} with {contender}: {error}")]
    Settings {
        /// Scenario name.
        scenario: String,
        /// Contender label.
        contender: &'static str,
        /// The error.
        error: SettingsError,
    },
}

#[derive(Default)]
struct Acc {
    events: Vec<f64>,
    pos2: f64,
    pos_max: f64,
    att2: f64,
    u1_2: f64,
    tau2: f64,
    n: u64,
    payload: Vec<f64>,
    trace_every: u64,
    trace: Vec<TracePoint>,
}

fn wrap_pi(a: f64) -> f64 {
    let r =
        (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

impl Observer for Acc {
    fn observe(&mut self, v: &StepView<'_>) {
        let x = v.x;
        let r = &v.cap.reference;
        let ez = x[4] - r.z.r;
        let ep2 = match r.xy {
            Some([rx, ry]) => {
                let (ex, ey) = (x[0] - rx.r, x[2] - ry.r);
                ex * ex + ey * ey + ez * ez
            }
            None => ez * ez,
        };
        let ep = ep2.sqrt();
        let a = &v.cap.att_ref;
        let e = [x[6] - a[0].r, x[8] - a[1].r, wrap_pi(x[10] - a[2].r)];
        // Effort is what the actuators delivered (after allocation and rotor limits), not the
        // command: a saturated command costs no more than the rotors can give.
        let u = v.cap.u_applied;
        // A non-finite state ends the run; do not let its last step poison the sums.
        if !(ep.is_finite() && e.iter().all(|v| v.is_finite()) && u.iter().all(|v| v.is_finite())) {
            return;
        }
        if self.trace_every > 0 && v.k.is_multiple_of(self.trace_every) {
            let (xd, yd) = r.xy.map_or((x[0], x[2]), |[rx, ry]| (rx.r, ry.r));
            self.trace.push(TracePoint {
                t: v.t,
                pos: [x[0], x[2], x[4]],
                pos_ref: [xd, yd, r.z.r],
                err: ep,
            });
        }
        self.pos2 += ep2;
        self.pos_max = self.pos_max.max(ep);
        self.att2 += e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        self.u1_2 += u[0] * u[0];
        self.tau2 += u[1] * u[1] + u[2] * u[2] + u[3] * u[3];
        self.n += 1;
        for (i, &t0) in self.events.iter().enumerate() {
            if v.t >= t0 && v.t <= t0 + PAYLOAD_WINDOW {
                self.payload[i] = self.payload[i].max(ep);
            }
        }
    }
}

/// Run one scenario with one contender.
pub fn compare_one(scenario: &Scenario, who: Contender) -> Result<ComparisonRow, CompareError> {
    let cfg = configure(scenario, who)?;
    measure(&cfg, who)
}

/// The scenario under a contender's overrides, resolved.
pub fn configure(scenario: &Scenario, who: Contender) -> Result<SimConfig, CompareError> {
    let mut s = scenario.clone();
    let err = |source| CompareError::Scenario {
        scenario: scenario.name.clone(),
        contender: who.label(),
        source,
    };
    s.apply_overrides(&who.overrides()).map_err(err)?;
    s.resolve().map_err(err)
}

fn measure(cfg: &SimConfig, who: Contender) -> Result<ComparisonRow, CompareError> {
    let events: Vec<f64> = cfg
        .disturbances
        .payload
        .iter()
        .map(|e| e.t)
        .filter(|t| *t < cfg.duration)
        .collect();
    let mut acc = Acc {
        payload: vec![0.0; events.len()],
        events,
        trace_every: ((TRACE_INTERVAL / cfg.dt).round() as u64).max(1),
        ..Default::default()
    };
    let result = {
        let mut o: [&mut dyn Observer; 1] = [&mut acc];
        run(cfg, &mut o).map_err(|error| CompareError::Settings {
            scenario: cfg.name.clone(),
            contender: who.label(),
            error,
        })?
    };
    let n = acc.n.max(1) as f64;
    let success = result.status.is_ok() && acc.pos_max < SUCCESS_ERROR;
    let step_check = check_step(cfg, &result.status);
    Ok(ComparisonRow {
        scenario: cfg.name.clone(),
        contender: who,
        status: result.status,
        step_check,
        pos_rms: (acc.pos2 / n).sqrt(),
        pos_max: acc.pos_max,
        att_rms: (acc.att2 / n).sqrt(),
        // Only the events the run reached (a stopped run has no response to later ones).
        payload: acc
            .events
            .iter()
            .zip(&acc.payload)
            .filter(|(&t, _)| t <= result.t_end)
            .map(|(&t, &max_error)| PayloadResponse { t, max_error })
            .collect(),
        success,
        thrust_rms: (acc.u1_2 / n).sqrt(),
        torque_rms: (acc.tau2 / n).sqrt(),
        trace: acc.trace,
        seed: cfg.seed,
    })
}

/// Run every (scenario, contender) pair in parallel; rows in input order (scenarios
/// outermost). The first error (in that order) is returned.
pub fn compare(
    scenarios: &[Scenario],
    contenders: &[Contender],
) -> Result<ComparisonTable, CompareError> {
    let pairs: Vec<(&Scenario, Contender)> = scenarios
        .iter()
        .flat_map(|s| contenders.iter().map(move |c| (s, *c)))
        .collect();
    let rows: Vec<Result<ComparisonRow, CompareError>> =
        pairs.par_iter().map(|(s, c)| compare_one(s, *c)).collect();
    Ok(ComparisonTable {
        rows: rows.into_iter().collect::<Result<_, _>>()?,
    })
}

impl ComparisonTable {
    /// A markdown table: one line per run, payload-event errors as `t: e` pairs.
    pub fn to_markdown(&self) -> String {
        let mut s = String::from(
            "| scenario | controller | status | success | pos RMS [m] | pos max [m] | att RMS [rad] | max error 1 s after payload events [m] | U₁ RMS [N] | torque RMS [N·m] |\n\
             |---|---|---|---|---:|---:|---:|---|---:|---:|\n",
        );
        for r in &self.rows {
            let ev = if r.payload.is_empty() {
                "–".to_owned()
            } else {
                r.payload
                    .iter()
                    .map(|p| format!("t = {} s: {:.4}", p.t, p.max_error))
                    .collect::<Vec<_>>()
                    .join("; ")
            };
            let status = match &r.step_check {
                Some(c) => format!("{} (at dt/4: {})", r.status.kind(), c.verdict.name()),
                None => r.status.kind().to_owned(),
            };
            s.push_str(&format!(
                "| {} | {} | {} | {} | {:.4} | {:.4} | {:.4} | {} | {:.3} | {:.4} |\n",
                r.scenario,
                r.contender.label(),
                status,
                if r.success { "yes" } else { "no" },
                r.pos_rms,
                r.pos_max,
                r.att_rms,
                ev,
                r.thrust_rms,
                r.torque_rms
            ));
        }
        s
    }

    /// One [`Summary`] per (scenario, contender), in first-appearance order.
    pub fn summary(&self) -> Vec<Summary> {
        let mut keys: Vec<(String, Contender)> = Vec::new();
        for r in &self.rows {
            let k = (r.scenario.clone(), r.contender);
            if !keys.contains(&k) {
                keys.push(k);
            }
        }
        keys.into_iter()
            .map(|(scenario, contender)| {
                let rs: Vec<&ComparisonRow> = self
                    .rows
                    .iter()
                    .filter(|r| r.scenario == scenario && r.contender == contender)
                    .collect();
                let n = rs.len() as f64;
                let mean = |f: fn(&ComparisonRow) -> f64| rs.iter().map(|r| f(r)).sum::<f64>() / n;
                let (mut failures, mut step_checks) = (Vec::new(), Vec::new());
                for r in rs.iter().filter(|r| !r.status.is_ok()) {
                    count(&mut failures, r.status.kind());
                    if let Some(c) = &r.step_check {
                        count(&mut step_checks, c.verdict.name());
                    }
                }
                Summary {
                    runs: rs.len(),
                    success_rate: rs.iter().filter(|r| r.success).count() as f64 / n,
                    pos_rms: mean(|r| r.pos_rms),
                    pos_max: rs.iter().map(|r| r.pos_max).fold(0.0, f64::max),
                    att_rms: mean(|r| r.att_rms),
                    payload_max: rs
                        .iter()
                        .flat_map(|r| r.payload.iter().map(|p| p.max_error))
                        .reduce(f64::max),
                    thrust_rms: mean(|r| r.thrust_rms),
                    torque_rms: mean(|r| r.torque_rms),
                    failures,
                    step_checks,
                    scenario,
                    contender,
                }
            })
            .collect()
    }

    /// The [`summary`](Self::summary) as a markdown table.
    pub fn summary_markdown(&self) -> String {
        let mut s = String::from(
            "| scenario | controller | runs | success | pos RMS [m] | pos max [m] | att RMS [rad] | max error 1 s after payload events [m] | U₁ RMS [N] | torque RMS [N·m] | failures |\n\
             |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
        );
        for c in self.summary() {
            let list = |v: &[(&str, usize)]| {
                v.iter()
                    .map(|(k, n)| format!("{k} ×{n}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let fails = if c.failures.is_empty() {
                "–".to_owned()
            } else if c.step_checks.is_empty() {
                list(&c.failures)
            } else {
                format!("{} (at dt/4: {})", list(&c.failures), list(&c.step_checks))
            };
            s.push_str(&format!(
                "| {} | {} | {} | {:.0} % | {:.4} | {:.4} | {:.4} | {} | {:.3} | {:.4} | {} |\n",
                c.scenario,
                c.contender.label(),
                c.runs,
                100.0 * c.success_rate,
                c.pos_rms,
                c.pos_max,
                c.att_rms,
                c.payload_max.map_or("–".to_owned(), |e| format!("{e:.4}")),
                c.thrust_rms,
                c.torque_rms,
                fails
            ));
        }
        s
    }

    /// Fraction of successful runs of a contender \[1\] (0 when it has no runs).
    pub fn success_rate(&self, who: Contender) -> f64 {
        let runs: Vec<&ComparisonRow> = self.rows.iter().filter(|r| r.contender == who).collect();
        if runs.is_empty() {
            return 0.0;
        }
        runs.iter().filter(|r| r.success).count() as f64 / runs.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::step_check::StepVerdict;

    fn row(seed: u64, who: Contender, pos_rms: f64, ok: bool, payload: &[f64]) -> ComparisonRow {
        ComparisonRow {
            scenario: "S9".into(),
            contender: who,
            status: if ok {
                ExitStatus::Ok
            } else {
                ExitStatus::AttitudeLimit {
                    var: "phi",
                    value: 1.5,
                    limit: 1.5,
                    t: 1.0,
                }
            },
            step_check: (!ok).then_some(StepCheck {
                dt_run: 1e-4,
                horizon: 1.05,
                status: None,
                verdict: StepVerdict::Converged,
            }),
            pos_rms,
            pos_max: 2.0 * pos_rms,
            att_rms: 0.1 * pos_rms,
            payload: payload
                .iter()
                .map(|&e| PayloadResponse {
                    t: 1.0,
                    max_error: e,
                })
                .collect(),
            success: ok,
            thrust_rms: 10.0,
            torque_rms: 1.0,
            trace: Vec::new(),
            seed,
        }
    }

    #[test]
    fn the_summary_averages_over_seeds_and_counts_failures_by_kind() {
        // GIVEN three seeds of PID (one failed) and one of SE(3).
        let t = ComparisonTable {
            rows: vec![
                row(0, Contender::Pid, 0.1, true, &[0.3]),
                row(0, Contender::Se3, 0.5, true, &[]),
                row(1, Contender::Pid, 0.2, false, &[0.9, 0.4]),
                row(2, Contender::Pid, 0.6, true, &[0.2]),
            ],
        };
        let s = t.summary();
        // THEN one cell per contender in first-appearance order,
        assert_eq!(s.len(), 2);
        let pid = &s[0];
        assert_eq!((pid.contender, pid.runs), (Contender::Pid, 3));
        // the success rate is 2 of 3, the RMS the mean (0.1 + 0.2 + 0.6)/3 = 0.3, the
        // extremes the worst run's,
        assert!((pid.success_rate - 2.0 / 3.0).abs() < 1e-15);
        assert!((pid.pos_rms - 0.3).abs() < 1e-15);
        assert_eq!(pid.pos_max, 1.2);
        assert_eq!(pid.payload_max, Some(0.9));
        assert_eq!(pid.failures, vec![("attitude_limit", 1)]);
        // and a contender without payload events has none.
        assert_eq!(
            (s[1].runs, s[1].payload_max, s[1].success_rate),
            (1, None, 1.0)
        );
        let md = t.summary_markdown();
        assert!(md.contains("| S9 | pid | 3 | 67 % |"), "{md}");
        // The failed run's step check is beside its status, in the summary and per run.
        assert!(
            md.contains("attitude_limit ×1 (at dt/4: converged ×1)"),
            "{md}"
        );
        assert_eq!(pid.step_checks, vec![("converged", 1)]);
        let runs = t.to_markdown();
        assert!(
            runs.contains("| attitude_limit (at dt/4: converged) | no |"),
            "{runs}"
        );
    }

    #[test]
    fn seeded_copies_differ_only_in_the_seed() {
        let base = crate::scenario::builtin("S5").unwrap().scenario();
        let v = seeded(&base, 3);
        assert_eq!(v.iter().map(|s| s.seed).collect::<Vec<_>>(), [0, 1, 2]);
        assert!(v.iter().all(|s| Scenario {
            seed: base.seed,
            ..s.clone()
        } == base));
    }
}
