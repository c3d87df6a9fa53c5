//! `pmabc reproduce`: the paper's simulation study (spec §4-§5) in one command: every run the
//! claims M1-M13 need, in parallel, then figures 3-11 (PNG and SVG), `claims.json` and
//! `report.md` in the output directory; then, beyond the paper, PMABC against ABC, PID and
//! SE(3) on the realism scenarios S5 and S6 (`comparison.csv`, figures `beyond_s5`/`beyond_s6`
//! and a section of `report.md`).
//!
//! `--dt` applies to every run (a convergence check of the whole output); `--presets` to the
//! paper's study (S0-S4): the comparison flies its fixed controllers (PMABC `practical`, which
//! needs no oracle, ABC, PID, SE(3)).
//!
//! Exit codes: 0 every gated claim passes; 1 a gated claim fails (or a file could not be
//! written; the output directory is checked before anything runs); 2 invalid input.

use crate::{parse_preset, Failure};
use anyhow::{anyhow, Context};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use pmabc_core::control::Preset;
use pmabc_report::report::{self, claim_preset, measurement, verdict, Meta};
use pmabc_sim::compare::{compare, seeded, ComparisonTable, Contender};
use pmabc_sim::scenario::{builtin, Scenario};
use pmabc_sim::study::{run_study, StudyOptions};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Default presets: the gated one first; ABC is always run beside them.
const DEFAULT_PRESETS: [Preset; 4] = [
    Preset::Corrected,
    Preset::Faithful,
    Preset::Practical,
    Preset::Abc,
];

/// The realism scenarios of the comparison beyond the paper.
const BEYOND: [&str; 2] = ["S5", "S6"];
/// Seeds per scenario and controller in the comparison (wind and sensor realisations); one
/// with `--quick`.
const BEYOND_SEEDS: u64 = 5;

/// Arguments of `pmabc reproduce`.
#[derive(Args, Debug)]
// The field docs are clap's --help text, which prints them verbatim (no Markdown): their
// units stay `[s]`, which rustdoc reads as links.
#[allow(rustdoc::broken_intra_doc_links)]
#[command(
    after_help = "Exit codes: 0 every gated claim passes; 1 a gated claim fails or a file cannot \
be written (DIR is checked before anything runs); 2 invalid input (nothing is written)."
)]
pub struct ReproduceArgs {
    /// Output directory (created if needed).
    #[arg(long, value_name = "DIR", default_value = "out/reproduce")]
    out: PathBuf,
    /// Comma-separated presets; the first PMABC preset is the one whose claims are gated, and
    /// abc is always run [default: corrected,faithful,practical,abc; with --quick: corrected].
    /// The S5/S6 comparison flies its fixed controllers whatever this says.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = parse_preset)]
    presets: Option<Vec<Preset>>,
    /// Integration step [s], in (0, 0.01], of the study (S0-S4) and of the S5/S6 comparison
    /// (whose scenarios validate it: e.g. their motor lag needs dt <= tau_m).
    #[arg(
        long,
        value_name = "S",
        default_value_t = 1e-4,
        allow_negative_numbers = true
    )]
    dt: f64,
    /// CI mode: only the gated preset (unless --presets is given), without the dt/2 run of M11
    /// and the informational S3 (s_r = 1) and S4 runs.
    #[arg(long)]
    quick: bool,
    /// Worker threads [default: all cores].
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
}

/// Run `pmabc reproduce`.
pub fn run(a: ReproduceArgs) -> Result<ExitCode, Failure> {
    // Validate everything before anything runs or is written.
    if !(a.dt > 0.0 && a.dt <= 0.01) {
        return Err(Failure::Input(format!(
            "--dt {} is not allowed (must be in (0, 0.01] s)",
            a.dt
        )));
    }
    if a.jobs == Some(0) {
        return Err(Failure::Input(
            "--jobs 0 is not allowed (must be >= 1)".into(),
        ));
    }
    let requested = a.presets.clone().unwrap_or_else(|| {
        if a.quick {
            vec![Preset::Corrected]
        } else {
            DEFAULT_PRESETS.to_vec()
        }
    });
    let mut presets: Vec<Preset> = Vec::new();
    for p in requested {
        if p != Preset::Abc && !presets.contains(&p) {
            presets.push(p);
        }
    }
    if presets.is_empty() {
        return Err(Failure::Input(
            "--presets needs at least one PMABC preset besides abc (abc is always run)".into(),
        ));
    }
    // The output directory must be writable before the study spends its seconds.
    check_writable(&a.out)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = a.jobs.unwrap_or(cores);
    let opts = StudyOptions {
        presets: presets.clone(),
        dt: a.dt,
        quick: a.quick,
        ..StudyOptions::default()
    };
    let names: Vec<String> = presets.iter().map(|p| p.name().to_string()).collect();

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| anyhow!("cannot start {jobs} worker threads: {e}"))?;
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {elapsed} {msg}")
            .map_err(|e| anyhow!("progress bar: {e}"))?
            .progress_chars("=> "),
    );
    bar.set_prefix("study");
    let t0 = Instant::now();
    let study = pool
        .install(|| {
            run_study(&opts, &|done, total, label| {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
                bar.set_message(label.to_string());
            })
        })
        .map_err(|e| anyhow!("the study failed: {e}"))?;
    let study_wall_s = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let t1 = Instant::now();
    let name_refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let figures = pool
        .install(|| pmabc_report::figures::write_all(&study, &name_refs, &a.out))
        .map_err(|e| anyhow!(e))
        .with_context(|| format!("writing the figures to {}", a.out.display()))?;
    let figures_wall_s = t1.elapsed().as_secs_f64();

    let command = std::iter::once("pmabc".to_string())
        .chain(std::env::args().skip(1))
        .collect::<Vec<_>>()
        .join(" ");
    let meta = Meta {
        command,
        dt: a.dt,
        log_every: opts.log_every,
        comparison_dt: None,
        presets: names.clone(),
        quick: a.quick,
        study_wall_s,
        figures_wall_s,
        cores,
        jobs,
    };
    // Beyond the paper: every controller on S5 and S6 over several seeds.
    let t2 = Instant::now();
    let seeds = if a.quick { 1 } else { BEYOND_SEEDS };
    let mut scenarios = Vec::new();
    for name in BEYOND {
        let b = builtin(name).ok_or_else(|| anyhow!("no built-in scenario {name}"))?;
        // `--dt` reaches the comparison too (its default is the scenarios' own 1e-4 s); the
        // scenarios' validation (at `compare`) rejects a dt their models cannot take.
        let base = Scenario {
            dt: a.dt,
            ..b.scenario()
        };
        scenarios.extend(seeded(&base, seeds));
    }
    let meta = Meta {
        comparison_dt: scenarios.first().map(|s| s.dt),
        ..meta
    };
    let table = pool
        .install(|| compare(&scenarios, &Contender::ALL))
        .map_err(|e| anyhow!("the comparison failed: {e}"))?;
    let beyond_figs = pmabc_report::beyond::write_figures(&table, &a.out)
        .map_err(|e| anyhow!(e))
        .with_context(|| format!("writing the comparison figures to {}", a.out.display()))?;
    let comparison_csv = a.out.join("comparison.csv");
    pmabc_sim::output::write_atomic(&comparison_csv, comparison_csv_text(&table).as_bytes())
        .with_context(|| format!("writing {}", comparison_csv.display()))?;
    let beyond_wall_s = t2.elapsed().as_secs_f64();
    let extra = pmabc_report::beyond::markdown(&table, &beyond_figs, seeds);
    let written = report::write(&a.out, &study, &meta, &figures, &extra)
        .map_err(|e| anyhow!(e))
        .with_context(|| format!("writing the report to {}", a.out.display()))?;

    let claims = report::claims(&study, &meta);
    say!(
        "pmabc reproduce: {} runs in {study_wall_s:.1} s, figures in {figures_wall_s:.1} s ({jobs} worker threads, {cores} cores, dt = {} s)",
        study.runs.len(),
        a.dt
    );
    for c in &claims {
        say!(
            "{:<4} {:<24} {:<24} {}",
            c.id,
            verdict(c),
            claim_preset(c),
            measurement(c)
        );
    }
    say!(
        "beyond the paper: {} runs (S5 × {seeds} seeds and S6, × 4 controllers) in {beyond_wall_s:.1} s",
        table.rows.len()
    );
    for c in table.summary() {
        say!(
            "  {:<4} {:<16} success {:>3.0} %  pos RMS {:.4} m  att RMS {:.4} rad",
            c.scenario,
            c.contender.label(),
            100.0 * c.success_rate,
            c.pos_rms,
            c.att_rms
        );
    }
    say!(
        "wrote {} figures (PNG and SVG), {}, {} and {} in {}",
        figures.len() + beyond_figs.len(),
        comparison_csv.display(),
        written.claims_json.display(),
        written.report_md.display(),
        a.out.display()
    );
    if study.gated_pass() {
        say!("every gated claim passes");
        Ok(ExitCode::SUCCESS)
    } else {
        let failed: Vec<String> = claims
            .iter()
            .filter(|c| c.gate && !c.pass)
            .map(|c| format!("{} ({})", c.id, c.preset))
            .collect();
        eprintln!("error: gated claims fail: {}", failed.join(", "));
        Ok(ExitCode::from(1))
    }
}

/// Create `dir` and write (then remove) a probe file in it, so that an unwritable output
/// directory fails at once, not after the study.
fn check_writable(dir: &std::path::Path) -> Result<(), Failure> {
    let probe = dir.join(".pmabc-write-probe");
    std::fs::create_dir_all(dir)
        .and_then(|()| std::fs::write(&probe, b""))
        .and_then(|()| std::fs::remove_file(&probe))
        .map_err(|e| Failure::Run(anyhow!("cannot write to {}: {e}", dir.display())))
}

/// One row per comparison run: scenario, controller, seed, exit status, success and the
/// metrics of [`pmabc_sim::compare`] (units in the header).
fn comparison_csv_text(t: &ComparisonTable) -> String {
    let mut s = String::from(
        "scenario,controller,seed,status,step_check,success,pos_rms_m,pos_max_m,att_rms_rad,payload_max_m,thrust_rms_n,torque_rms_nm\n",
    );
    for r in &t.rows {
        let payload = r
            .payload
            .iter()
            .map(|p| p.max_error)
            .reduce(f64::max)
            .map_or(String::new(), |e| format!("{e:e}"));
        s.push_str(&format!(
            "{},{},{},{},{},{},{:e},{:e},{:e},{},{:e},{:e}\n",
            r.scenario,
            r.contender.label(),
            r.seed,
            r.status.kind(),
            r.step_check.as_ref().map_or("", |c| c.verdict.name()),
            r.success,
            r.pos_rms,
            r.pos_max,
            r.att_rms,
            payload,
            r.thrust_rms,
            r.torque_rms
        ));
    }
    s
}
