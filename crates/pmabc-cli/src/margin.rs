//! `pmabc margin`: how far one scenario field can be pushed before each controller fails,
//! found by multisection on every core (`pmabc_sim::margin`): `DIR/margin.csv` (every flight)
//! and `DIR/summary.json` (the bracket per controller), and a table on standard output. A
//! campaign file (`runs` ≥ 1, `[[param]]`) searches every run of a Monte Carlo sweep and adds
//! `DIR/margins.csv` (one bracket per run and controller) and the distribution of margins.
//!
//! Exit codes: 0 the search ran (whatever the margins: they are data); 1 an output could not
//! be written; 2 invalid input (nothing is written).

use crate::Failure;
use anyhow::anyhow;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pmabc_sim::margin::{
    run_margin_with, Bound, Direction, MarginFile, MarginOptions, MarginSpec, Verdict,
};
use pmabc_sim::sweep::SweepError;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `pmabc margin`.
#[derive(Args, Debug)]
pub struct MarginArgs {
    /// Margin file (TOML): base scenario, key, lo, hi, tol, controllers.
    margin: PathBuf,
    /// Output directory (created if needed).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Worker threads (default: every core).
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Fly a stopped flight again at a quarter of its step when its stop was the step's,
    /// up to N times (overrides the file's `refine`; 0..=4).
    #[arg(long, value_name = "N")]
    refine: Option<u32>,
    /// Continue a campaign (`runs` >= 1) from the runs DIR/campaign.jsonl holds: an
    /// interrupted campaign keeps every finished chunk of runs and flies only the others.
    #[arg(long)]
    resume: bool,
}

/// Run `pmabc margin`.
pub fn run(a: MarginArgs) -> Result<ExitCode, Failure> {
    if a.jobs == Some(0) {
        return Err(Failure::Input(
            "--jobs 0 is not allowed (must be >= 1)".into(),
        ));
    }
    let text = std::fs::read_to_string(&a.margin)
        .map_err(|e| Failure::Input(format!("{}: {e}", a.margin.display())))?;
    let origin = a.margin.to_string_lossy();
    let mut file: MarginFile =
        toml::from_str(&text).map_err(|e| Failure::Input(format!("{origin}: {e}")))?;
    // Validated with the file's own value (sweep::check_refine, via MarginSpec::load).
    if let Some(k) = a.refine {
        file.refine = k;
    }
    let spec = MarginSpec::load(file, &origin).map_err(|e| Failure::Input(e.to_string()))?;
    let bar = ProgressBar::new(spec.max_evaluations());
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos} flights (at most {len})  {elapsed}")
            .expect("valid template"),
    );
    let opts = MarginOptions {
        jobs: a.jobs,
        resume: a.resume,
    };
    let s = run_margin_with(&spec, &a.out, &opts, &|| bar.inc(1)).map_err(|e| match e {
        SweepError::Invalid { .. } => Failure::Input(e.to_string()),
        SweepError::Io { .. } => Failure::Run(anyhow!(e)),
    })?;
    bar.finish_and_clear();
    say!(
        "{}: {} in [{}, {}], survival = {}, stop at a bracket of {} ({:.1} s)",
        s.name,
        s.key,
        s.lo,
        s.hi,
        s.criterion.name(),
        s.tol,
        s.wall_s
    );
    if let Some(c) = &s.campaign {
        say!(
            "campaign of {} runs (seed {}), sampled: {}",
            c.runs,
            c.seed,
            if c.params.is_empty() {
                "only the seed".to_string()
            } else {
                c.params.join(", ")
            }
        );
        say!(
            "{:<12} {:>9} {:>9} {:>9} {:>9}  {:<16} quantiles of the margin (p5 p25 p50 p75 p95)",
            "controller",
            "bracketed",
            "survives",
            "fails",
            "invalid",
            "direction"
        );
        for st in &c.controllers {
            let q: Vec<String> = st
                .quantiles
                .iter()
                .map(|q| match q.bound {
                    Bound::Exact => format!("{}", q.value),
                    Bound::AtMost => format!("<={}", q.value),
                    Bound::AtLeast => format!(">={}", q.value),
                })
                .collect();
            let direction = match st.direction {
                Direction::LargestSurvived => "largest taken",
                Direction::SmallestNeeded => "smallest needed",
                Direction::Mixed => "mixed",
                Direction::Unknown => "unknown",
            };
            let mut note = Vec::new();
            if st.non_monotone_runs > 0 {
                note.push(format!("{} run(s) not monotone", st.non_monotone_runs));
            }
            if st.step_caused > 0 {
                note.push(format!(
                    "{} failure(s) the step caused: raise --refine",
                    st.step_caused
                ));
            }
            say!(
                "{:<12} {:>9} {:>9} {:>9} {:>9}  {:<16} {}{}",
                st.controller,
                st.bracketed,
                st.survives_range,
                st.fails_range,
                st.invalid,
                direction,
                if q.is_empty() {
                    "-".to_string()
                } else {
                    q.join(" ")
                },
                if note.is_empty() {
                    String::new()
                } else {
                    format!("  ({})", note.join("; "))
                }
            );
        }
        say!(
            "wrote {}, {} and {}",
            a.out.join("margin.csv").display(),
            a.out.join("margins.csv").display(),
            a.out.join("summary.json").display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    say!(
        "{:<12} {:<15} {:>14} {:>14} {:>8}  note",
        "controller",
        "verdict",
        "survives at",
        "fails at",
        "flights"
    );
    let show = |x: Option<f64>| x.map_or_else(|| "-".to_string(), |v| format!("{v}"));
    for m in &s.controllers {
        let verdict = match m.search.verdict {
            Verdict::Bracketed => "bracketed",
            Verdict::SurvivesRange => "survives range",
            Verdict::FailsRange => "fails range",
        };
        let mut note = Vec::new();
        if !m.search.non_monotone.is_empty() {
            // The change kept is the one nearest the surviving end (pmabc_sim::margin).
            let lo_survives = match (m.search.survived, m.search.failed) {
                (Some(ok), Some(bad)) => ok < bad,
                _ => true,
            };
            let (side, kept) = if lo_survives {
                ("above", "lowest")
            } else {
                ("below", "highest")
            };
            note.push(format!(
                "survives {side} a failure at {:?} (not monotone; the {kept} failure is shown)",
                m.search.non_monotone
            ));
        }
        if m.step_caused > 0 {
            note.push(format!(
                "{} failure(s) the step caused (step_check = step_size): raise --refine",
                m.step_caused
            ));
        }
        say!(
            "{:<12} {:<15} {:>14} {:>14} {:>8}  {}",
            m.controller,
            verdict,
            show(m.search.survived),
            show(m.search.failed),
            m.search.evaluations,
            note.join("; ")
        );
    }
    say!(
        "wrote {} and {}",
        a.out.join("margin.csv").display(),
        a.out.join("summary.json").display()
    );
    Ok(ExitCode::SUCCESS)
}
