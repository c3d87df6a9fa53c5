//! `pmabc sweep`: a Monte Carlo campaign over a base scenario on every core, streamed to
//! `DIR/runs.csv` as runs finish, with `DIR/summary.json` at the end; `--resume` completes an
//! interrupted sweep without redoing or duplicating any run.
//!
//! Exit codes: 0 the sweep ran (whatever the flights' outcomes: they are data); 1 an output
//! could not be written; 2 invalid input.

use crate::Failure;
use anyhow::anyhow;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pmabc_sim::step_check::StepVerdict;
use pmabc_sim::sweep::{run_sweep, SweepError, SweepFile, SweepOptions, SweepSpec};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `pmabc sweep`.
#[derive(Args, Debug)]
// The field docs are clap's --help text, which prints them verbatim (no Markdown): their
// units stay `[s]`, which rustdoc reads as links.
#[allow(rustdoc::broken_intra_doc_links)]
pub struct SweepArgs {
    /// Sweep file (TOML): base scenario, runs, seed, `[[param]]` distributions.
    sweep: PathBuf,
    /// Output directory (created if needed).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Worker threads [default: every core].
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Number of runs (overrides the file's `runs`).
    #[arg(long, value_name = "N")]
    runs: Option<u64>,
    /// Keep the finished runs in DIR/runs.csv and run only the missing ones.
    #[arg(long)]
    resume: bool,
    /// Integration step [s] of every run (overrides the file's `[[fixed]] key = "dt"`;
    /// refused when the file samples dt).
    #[arg(long, value_name = "SECONDS")]
    dt: Option<f64>,
    /// Fly a run again at a quarter of its step when its stop was the step's (step check
    /// `step_size`), up to N times (overrides the file's `refine`; 0..=4).
    #[arg(long, value_name = "N")]
    refine: Option<u32>,
}

/// Run `pmabc sweep`.
pub fn run(a: SweepArgs) -> Result<ExitCode, Failure> {
    if a.jobs == Some(0) {
        return Err(Failure::Input(
            "--jobs 0 is not allowed (must be >= 1)".into(),
        ));
    }
    if a.runs == Some(0) {
        return Err(Failure::Input(
            "--runs 0 is not allowed (must be >= 1)".into(),
        ));
    }
    let text = std::fs::read_to_string(&a.sweep)
        .map_err(|e| Failure::Input(format!("{}: {e}", a.sweep.display())))?;
    let origin = a.sweep.to_string_lossy();
    let mut file =
        SweepFile::from_toml(&text, &origin).map_err(|e| Failure::Input(e.to_string()))?;
    if let Some(dt) = a.dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Failure::Input(format!(
                "--dt {dt} is not allowed (must be a finite step > 0 s)"
            )));
        }
        // The sampled values are applied after the fixed ones: a fixed dt under a sampled
        // one would be silently ignored.
        if file.param.iter().any(|p| p.key == "dt") {
            return Err(Failure::Input(format!(
                "--dt {dt} is not allowed: the sweep file samples dt ([[param]] key = \"dt\"), \
                 which would override it in every run (drop the flag, or the [[param]])"
            )));
        }
        file.set_fixed("dt", toml::Value::Float(dt));
    }
    if let Some(k) = a.refine {
        file.refine = k;
    }
    // The overrides are part of the sweep (its fingerprint): a --resume must repeat them.
    let spec = SweepSpec::load(file, &origin).map_err(|e| Failure::Input(e.to_string()))?;
    let total = a.runs.unwrap_or(spec.runs());
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {per_sec}  ETA {eta}")
            .expect("valid template"),
    );
    let opts = SweepOptions {
        jobs: a.jobs,
        runs: a.runs,
        resume: a.resume,
    };
    let s = run_sweep(&spec, &a.out, &opts, &|d, _| bar.set_position(d)).map_err(|e| match e {
        SweepError::Invalid { .. } => Failure::Input(e.to_string()),
        SweepError::Io { .. } => Failure::Run(anyhow!(e)),
    })?;
    bar.finish_and_clear();
    say!(
        "{}: {} runs ({} resumed, {} run now) in {:.1} s; success rate {:.1} %; status {:?}",
        s.name,
        s.runs,
        s.resumed,
        s.executed,
        s.wall_s,
        100.0 * s.success_rate,
        s.status
    );
    let refined: u64 = s.refined.values().sum();
    if refined > 0 {
        say!(
            "{refined} runs stopped because of the step and were flown again at a finer step \
             (runs.csv columns refinements, dt_flown): {:?} by number of refinements",
            s.refined
        );
    }
    if let Some(&n) = s.step_check.get(StepVerdict::StepSize.name()) {
        let how = if spec.file.refine > 0 {
            format!(
                "after {} refinement(s); raise --refine (at most 4) or lower --dt",
                spec.file.refine
            )
        } else {
            "fly the sweep with --refine 1 (or a smaller --dt)".to_string()
        };
        say!(
            "note: {n} of the stopped runs fly past their stop at a quarter of the step \
             (runs.csv column step_check = step_size): the step size stopped them, not the \
             controller, {how} before reading them as failures"
        );
    }
    if let (true, Some(&n)) = (
        spec.file.refine > 0,
        s.step_check.get(StepVerdict::NotComparable.name()),
    ) {
        say!(
            "note: {n} of the stopped runs could not be refined (step_check = not_comparable): \
             their sensors or Dryden turbulence are drawn per integration step, so at another \
             step each would be another flight; put them on a clock (sensors.sample_hz or \
             sensors.rate_hz, disturbances.wind.dryden.rate_hz) to make them checkable"
        );
    }
    say!(
        "wrote {} and {}",
        a.out.join("runs.csv").display(),
        a.out.join("summary.json").display()
    );
    Ok(ExitCode::SUCCESS)
}
