//! The paper's simulation study as one job list (spec §4-§5): every run the claims M1-M13
//! need, executed in parallel on every core, with in-memory traces for the figures.
//!
//! Used by `pmabc reproduce`; the integration tests call the same claim functions on the same
//! scenarios, so the numbers agree by construction.

use crate::claims::{m10, m11, m12, m13, s1_claims, Claim, Outcome};
use crate::config::SimConfig;
use crate::log::{Trace, TraceRecorder};
use crate::lyapunov::{altitude_check, attitude_check, LyapunovReport};
use crate::metrics::Metrics;
use crate::runner::{run, ExitStatus, Observer};
use crate::scenario;
use pmabc_core::control::Preset;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyOptions {
    /// PMABC presets shown beside ABC (ABC is always run). The first one is the one whose
    /// claims are gated (spec: `corrected`).
    pub presets: Vec<Preset>,
    /// Integration step \[s\] (spec: 1e-4).
    pub dt: f64,
    /// Log decimation of the traces kept for figures (steps).
    pub log_every: u64,
    /// Skip the dt/2 convergence run (M11) and the informational runs (S3 at s_r = 1, S4).
    pub quick: bool,
}

impl Default for StudyOptions {
    fn default() -> Self {
        Self {
            presets: vec![Preset::Corrected, Preset::Faithful, Preset::Practical],
            dt: 1e-4,
            log_every: 10,
            quick: false,
        }
    }
}

/// One run of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyRun {
    /// Scenario name (S0…S4, with a suffix for variants).
    pub scenario: String,
    /// Preset name.
    pub preset: String,
    /// Status and metrics.
    pub outcome: Outcome,
    /// For a run that stopped: the same flight at a quarter of the step, and whether the stop
    /// was the step's ([`crate::step_check`]).
    pub step_check: Option<crate::step_check::StepCheck>,
    /// The logged trace (S1 and S2 runs only).
    pub trace: Option<Trace>,
    /// Wall time \[s\].
    pub wall_s: f64,
    /// Steps.
    pub steps: u64,
}

/// The study's results.
#[derive(Clone, Debug, PartialEq)]
pub struct Study {
    /// Runs by key `scenario/preset`.
    pub runs: BTreeMap<String, StudyRun>,
    /// The measured claims: first the gated preset's, then the others' (reported only).
    pub claims: Vec<Claim>,
    /// M10 reports (attitude, altitude).
    pub lyapunov: (LyapunovReport, LyapunovReport),
    /// Exit statuses of the two M10 runs (attitude, altitude).
    pub lyapunov_status: (ExitStatus, ExitStatus),
}

enum Job {
    Run {
        key: String,
        scenario: String,
        /// The preset's name, or its ABC baseline's (`abc`, `abc-faithful`, …).
        preset: String,
        cfg: Box<SimConfig>,
        trace: bool,
    },
    Lyapunov {
        cfg: Box<SimConfig>,
        altitude: bool,
    },
}

#[allow(clippy::large_enum_variant)]
enum JobResult {
    Run(String, StudyRun),
    Lyapunov(bool, ExitStatus, LyapunovReport),
}

/// The name of the ABC baseline a preset is compared with (spec §3: the same laws and
/// disturbance estimators as the compared variant, without DI and projection): `abc` when
/// that baseline is [`Preset::Abc`] (for `corrected` and `practical`), else `abc-<preset>`
/// (for `faithful` and `literal`, whose printed estimator laws and pitch gyro sign it keeps).
pub fn baseline_name(p: Preset) -> String {
    if p == Preset::Abc || p.switches().abc_baseline() == Preset::Abc.switches() {
        Preset::Abc.name().into()
    } else {
        format!("abc-{}", p.name())
    }
}

/// A configuration flying `p`'s ABC baseline ([`baseline_name`]): `p`'s settings and plant
/// with the switches of [`pmabc_core::control::settings::Switches::abc_baseline`].
fn with_baseline(c: SimConfig, p: Preset) -> SimConfig {
    let mut c = c.with_preset(p);
    if let crate::config::ControllerConfig::Pmabc(s) = &mut c.controller {
        s.switches = s.switches.abc_baseline();
    }
    c
}

fn builtin(name: &str) -> Result<SimConfig, String> {
    let b = scenario::builtin(name).ok_or_else(|| format!("no built-in scenario {name}"))?;
    b.scenario().resolve().map_err(|e| e.to_string())
}

impl Study {
    /// The outcome of a run.
    pub fn outcome(&self, scenario: &str, preset: &str) -> Option<&Outcome> {
        self.runs
            .get(&format!("{scenario}/{preset}"))
            .map(|r| &r.outcome)
    }

    /// True when every gated claim passes.
    pub fn gated_pass(&self) -> bool {
        self.claims.iter().all(|c| !c.gate || c.pass)
    }
}

/// Run the study. `progress(done, total, label)` is called after each job (from worker
/// threads).
pub fn run_study(
    opts: &StudyOptions,
    progress: &(dyn Fn(usize, usize, &str) + Sync),
) -> Result<Study, String> {
    let mut presets = opts.presets.clone();
    if presets.is_empty() {
        presets.push(Preset::Corrected);
    }
    if !presets.contains(&Preset::Abc) {
        presets.push(Preset::Abc);
    }
    let gated = presets[0];
    // A variant is a preset or a preset's ABC baseline (`base`), named as in the run keys.
    let set = |mut c: SimConfig, p: Preset, base: bool| {
        c.dt = opts.dt;
        c.log_every = opts.log_every;
        if base {
            with_baseline(c, p)
        } else {
            c.with_preset(p)
        }
    };
    let name = |p: Preset, base: bool| {
        if base {
            baseline_name(p)
        } else {
            p.name().to_string()
        }
    };
    let s1 = builtin("S1")?;
    let mut jobs = Vec::new();
    // Every preset, and each compared preset's own baseline where it is not `abc`.
    let mut s1_variants: Vec<(Preset, bool)> = presets.iter().map(|&p| (p, false)).collect();
    for &p in &presets {
        if p != Preset::Abc && baseline_name(p) != Preset::Abc.name() {
            s1_variants.push((p, true));
        }
    }
    for &(p, base) in &s1_variants {
        jobs.push(Job::Run {
            key: format!("S1/{}", name(p, base)),
            scenario: "S1".into(),
            preset: name(p, base),
            cfg: Box::new(set(s1.clone(), p, base)),
            trace: !base,
        });
    }
    for (p, base) in [(gated, false), (gated, true)] {
        jobs.push(Job::Run {
            key: format!("S2/{}", name(p, base)),
            scenario: "S2".into(),
            preset: name(p, base),
            cfg: Box::new(set(builtin("S2")?, p, base)),
            trace: true,
        });
        let severities: &[f64] = if opts.quick {
            &[0.0, 0.1]
        } else {
            &[0.0, 0.1, 1.0]
        };
        for &sev in severities {
            let mut c = set(builtin("S3")?, p, base);
            for r in &mut c.disturbances.recoil {
                r.severity = sev;
            }
            let scen = format!("S3-sr{sev}");
            jobs.push(Job::Run {
                key: format!("{scen}/{}", name(p, base)),
                scenario: scen,
                preset: name(p, base),
                cfg: Box::new(c),
                trace: false,
            });
        }
        if !opts.quick {
            jobs.push(Job::Run {
                key: format!("S4/{}", name(p, base)),
                scenario: "S4".into(),
                preset: name(p, base),
                cfg: Box::new(set(builtin("S4")?, p, base)),
                trace: false,
            });
        }
    }
    if !opts.quick {
        let mut fine = set(s1.clone(), gated, false);
        fine.dt = opts.dt / 2.0;
        fine.log_every = opts.log_every * 2;
        jobs.push(Job::Run {
            key: format!("S1-half-dt/{}", gated.name()),
            scenario: "S1-half-dt".into(),
            preset: gated.name().into(),
            cfg: Box::new(fine),
            trace: false,
        });
    }
    let mut s0 = builtin("S0")?;
    s0.dt = opts.dt;
    jobs.push(Job::Lyapunov {
        cfg: Box::new(s0.clone()),
        altitude: false,
    });
    jobs.push(Job::Lyapunov {
        cfg: Box::new(s0),
        altitude: true,
    });

    let total = jobs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<JobResult, String>> = jobs
        .into_par_iter()
        .map(|job| {
            let (label, r) = match job {
                Job::Run {
                    key,
                    scenario,
                    preset,
                    cfg,
                    trace,
                } => {
                    let mut m = Metrics::new(&cfg);
                    let mut rec = TraceRecorder::new(cfg.log_every, cfg.controller_q());
                    let res = {
                        let mut obs: Vec<&mut dyn Observer> = vec![&mut m];
                        if trace {
                            obs.push(&mut rec);
                        }
                        run(&cfg, &mut obs).map_err(|e| e.to_string())
                    };
                    let r = res.map(|res| {
                        JobResult::Run(
                            key.clone(),
                            StudyRun {
                                scenario,
                                preset,
                                step_check: crate::step_check::check_step(&cfg, &res.status),
                                outcome: Outcome {
                                    status: res.status,
                                    metrics: m.into_result(),
                                },
                                trace: trace.then_some(rec.trace),
                                wall_s: res.wall_s,
                                steps: res.steps,
                            },
                        )
                    });
                    (key, r)
                }
                Job::Lyapunov { cfg, altitude } => {
                    let f = if altitude {
                        altitude_check
                    } else {
                        attitude_check
                    };
                    let r = f(&cfg)
                        .map(|(st, rep)| JobResult::Lyapunov(altitude, st, rep))
                        .map_err(|e| e.to_string());
                    (
                        if altitude {
                            "S0/lyapunov-altitude"
                        } else {
                            "S0/lyapunov-attitude"
                        }
                        .to_string(),
                        r,
                    )
                }
            };
            let n = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            progress(n, total, &label);
            r
        })
        .collect();

    let mut runs = BTreeMap::new();
    let mut lyap = (LyapunovReport::default(), LyapunovReport::default());
    let mut lyap_status = (ExitStatus::Ok, ExitStatus::Ok);
    for r in results {
        match r? {
            JobResult::Run(k, run) => {
                runs.insert(k, run);
            }
            JobResult::Lyapunov(false, st, rep) => {
                lyap.0 = rep;
                lyap_status.0 = st;
            }
            JobResult::Lyapunov(true, st, rep) => {
                lyap.1 = rep;
                lyap_status.1 = st;
            }
        }
    }
    let get = |k: &str| {
        runs.get(k)
            .map(|r: &StudyRun| r.outcome.clone())
            .ok_or_else(|| format!("missing run {k}"))
    };
    let g = gated.name();
    let gb = baseline_name(gated);
    let abc = get(&format!("S1/{gb}"))?;
    let mut claims = s1_claims(g, &get(&format!("S1/{g}"))?, &abc, true);
    claims.push(m10((&lyap_status.0, &lyap.0), (&lyap_status.1, &lyap.1)));
    if !opts.quick {
        claims.push(m11(
            g,
            &get(&format!("S1/{g}"))?,
            &get(&format!("S1-half-dt/{g}"))?,
        ));
    }
    let m12_runs = [0.0, 0.1]
        .iter()
        .map(|&s| {
            Ok((
                s,
                get(&format!("S3-sr{s}/{g}"))?,
                get(&format!("S3-sr{s}/{gb}"))?,
            ))
        })
        .collect::<Result<Vec<_>, String>>()?;
    claims.push(m12(g, &m12_runs));
    claims.push(m13(g, &get(&format!("S2/{g}"))?));
    for &p in presets.iter().skip(1) {
        if p == Preset::Abc {
            continue;
        }
        claims.extend(s1_claims(
            p.name(),
            &get(&format!("S1/{}", p.name()))?,
            &get(&format!("S1/{}", baseline_name(p)))?,
            false,
        ));
    }
    Ok(Study {
        runs,
        claims,
        lyapunov: lyap,
        lyapunov_status: lyap_status,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ControllerConfig;
    use pmabc_core::control::settings::{DiForm, DistEstLaw, PitchGyroSign, ProjectionMode};
    use pmabc_core::model::YAccelSign;

    fn switches(c: &SimConfig) -> pmabc_core::control::settings::Switches {
        match &c.controller {
            ControllerConfig::Pmabc(s) => s.switches,
            _ => unreachable!("the study flies PMABC"),
        }
    }

    #[test]
    fn each_preset_is_compared_with_the_abc_of_its_own_laws() {
        // Spec §3: ABC keeps the compared variant's laws and disturbance estimators and drops
        // DI and PM. `corrected` and `practical` differ from `abc` only there; `faithful` and
        // `literal` print other estimator laws and the other pitch gyro sign.
        assert_eq!(baseline_name(Preset::Corrected), "abc");
        assert_eq!(baseline_name(Preset::Practical), "abc");
        assert_eq!(baseline_name(Preset::Abc), "abc");
        assert_eq!(baseline_name(Preset::Faithful), "abc-faithful");
        assert_eq!(baseline_name(Preset::Literal), "abc-literal");

        let s1 = builtin("S1").unwrap();
        let f = switches(&with_baseline(s1.clone(), Preset::Faithful));
        assert_eq!((f.di, f.mass_di), (DiForm::Off, DiForm::Off));
        assert_eq!(f.projection, ProjectionMode::Off);
        assert!(!f.reproject);
        assert_eq!(f.dist, DistEstLaw::PaperPitchYaw { oracle_sign: true });
        assert_eq!(f.pitch_gyro, PitchGyroSign::Paper);
        // `literal` also flies the printed ÿ sign, so its baseline must fly the same plant.
        let l = with_baseline(s1.clone(), Preset::Literal);
        assert_eq!(l.plant.y_accel, YAccelSign::Paper);
        assert_eq!(
            with_baseline(s1, Preset::Corrected).plant.y_accel,
            YAccelSign::Standard
        );
    }
}
