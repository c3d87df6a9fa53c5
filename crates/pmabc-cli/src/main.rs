//! `pmabc`: run the paper's quadcopter scenarios and inspect scenario files.
//!
//! ```text
//! pmabc run SCENARIO [--out DIR] [--controller pmabc|pid|se3] [--preset NAME] [--dt S]
//!           [--duration S] [--log-every N]
//! pmabc scenario list
//! pmabc scenario print SCENARIO [--explicit] [overrides]
//! pmabc scenario check SCENARIO [overrides]
//! pmabc reproduce [--out DIR] [--presets LIST] [--dt S] [--quick] [--jobs N]
//! pmabc sweep SWEEP.toml --out DIR [--jobs N] [--runs N] [--resume]
//! pmabc margin MARGIN.toml --out DIR [--jobs N] [--refine N]
//! ```
//!
//! `SCENARIO` is a TOML file or the name of a built-in (`S0`…`S6`, case-insensitive); an
//! existing file of that name wins.
//!
//! Exit codes: 0 success; 1 the flight failed (a non-ok exit status) or the outputs could not
//! be written; 2 invalid input (a bad scenario, a bad flag), in which case nothing is written.
#![deny(missing_docs)]

use clap::{Args, Parser, Subcommand};
use pmabc_core::control::Preset;
use pmabc_sim::config::ControllerConfig;
use pmabc_sim::output::{run_to_dir, OutputError};
use pmabc_sim::scenario::schema::ControllerKind;
use pmabc_sim::scenario::{builtin, builtin_names, load, Loaded, Overrides, PrintStyle, BUILTINS};
use std::path::PathBuf;
use std::process::ExitCode;

/// `println!` that ends the program quietly when standard output is a closed pipe
/// (`pmabc run S1 … | head -1`), as Unix filters do, instead of panicking. Every file a
/// command writes is complete (written and renamed into place) before it prints about it.
macro_rules! say {
    ($($t:tt)*) => {
        $crate::say_fmt(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// Write to standard output; a closed pipe exits with status 0, any other error with 1.
fn say_fmt(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to standard output: {e}");
        std::process::exit(1);
    }
}

mod margin;
mod reproduce;
mod sweep;

/// Projection-modification robust adaptive backstepping (PMABC) quadcopter simulator.
#[derive(Parser, Debug)]
#[command(name = "pmabc", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scenario and write DIR/timeseries.csv and DIR/summary.json.
    #[command(
        after_help = "Exit codes: 0 the flight completed; 1 the flight stopped early (its \
exit status is in summary.json) or the outputs could not be written; 2 invalid input (nothing \
is written)."
    )]
    Run {
        /// Scenario file (TOML) or built-in name (S0-S6).
        scenario: String,
        /// Output directory (created if needed) [default: out/NAME, NAME the built-in's name or
        /// the file's name without .toml].
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        #[command(flatten)]
        overrides: OverrideArgs,
    },
    /// List, print or check scenarios.
    #[command(subcommand)]
    Scenario(ScenarioCommand),
    /// Reproduce the paper's simulation study (S0-S4): figures 3-11, claims.json and report.md
    /// in DIR; then, beyond the paper, PMABC (practical), ABC, PID and SE(3) on S5 and S6
    /// (comparison.csv, beyond_s5/beyond_s6, a section of report.md).
    Reproduce(reproduce::ReproduceArgs),
    /// Monte Carlo sweep over a base scenario: DIR/runs.csv (one row per run, appended as runs
    /// finish) and DIR/summary.json.
    Sweep(sweep::SweepArgs),
    /// Failure margins: how far one scenario field can be pushed before each controller
    /// fails, by multisection on every core: DIR/margin.csv (every flight) and
    /// DIR/summary.json (the bracket per controller).
    Margin(margin::MarginArgs),
}

#[derive(Subcommand, Debug)]
enum ScenarioCommand {
    /// List the built-in scenarios with one-line descriptions.
    List,
    /// Print a scenario as a complete, commented TOML file that `pmabc run` accepts.
    Print {
        /// Scenario file (TOML) or built-in name (S0-S6).
        scenario: String,
        /// Write every inherited value (vehicle fields, switches, gains) explicitly instead of
        /// as commented-out lines; the file then no longer follows `set` or `preset`.
        #[arg(long)]
        explicit: bool,
        #[command(flatten)]
        overrides: OverrideArgs,
    },
    /// Parse, resolve and validate a scenario without running it.
    Check {
        /// Scenario file (TOML) or built-in name (S0-S6).
        scenario: String,
        #[command(flatten)]
        overrides: OverrideArgs,
    },
}

/// Values that replace the scenario's.
#[derive(Args, Debug, Default)]
// The field docs are clap's --help text, which prints them verbatim (no Markdown): their
// units stay `[s]`, which rustdoc reads as links.
#[allow(rustdoc::broken_intra_doc_links)]
struct OverrideArgs {
    /// Controller preset (pmabc only): literal, faithful, corrected, practical, abc. Also sets
    /// the plant's ÿ sign that follows the preset, unless the file sets plant.y_accel.
    #[arg(long, value_name = "NAME", value_parser = parse_preset)]
    preset: Option<Preset>,
    /// Control law: pmabc, pid (PX4-style cascade) or se3 (Lee 2010). Replaces the file's
    /// controller.kind; the file's settings for another kind are dropped (with a note),
    /// controller.model is kept. --preset applies to pmabc only.
    #[arg(long, value_name = "KIND", value_parser = parse_controller)]
    controller: Option<ControllerKind>,
    /// Integration step [s], in (0, 0.01].
    // Negative numbers are values here, so that `--dt -1` reaches the scenario's validation
    // (which names the field, the value and the allowed range) instead of clap's "unexpected
    // argument".
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    dt: Option<f64>,
    /// Simulated time [s]; events after the new end are dropped (with a note).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Log every N steps (>= 1).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = parse_log_every)]
    log_every: Option<u64>,
}

impl OverrideArgs {
    fn overrides(&self) -> Overrides {
        Overrides {
            preset: self.preset,
            controller: self.controller,
            dt: self.dt,
            duration: self.duration,
            log_every: self.log_every,
        }
    }
}

fn parse_preset(s: &str) -> Result<Preset, String> {
    Preset::from_name(&s.to_ascii_lowercase()).ok_or_else(|| {
        let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
        format!("unknown preset `{s}` (allowed: {})", names.join(", "))
    })
}

/// `--log-every`: an integer >= 1; 0 passes through to the scenario's validation, which names
/// the field and the allowed range with the others (a negative value cannot be a `u64`, so it is
/// named here, in the same words).
fn parse_log_every(s: &str) -> Result<u64, String> {
    match s.trim().parse::<i128>() {
        Ok(n) if n < 0 => Err(format!("log_every = {n} is not allowed (must be >= 1)")),
        Ok(n) => u64::try_from(n).map_err(|_| format!("log_every = {n} is too large")),
        Err(_) => Err(format!(
            "log_every = {s} is not allowed (must be an integer >= 1)"
        )),
    }
}

/// `pmabc run`'s output directory when `--out` is not given: `out/NAME`, NAME the built-in's
/// name (`S6`) or the scenario file's name without its extension (`circle` for
/// `examples/scenarios/circle.toml`).
fn default_out(scenario: &str) -> PathBuf {
    let path = std::path::Path::new(scenario);
    let name = if path.is_file() {
        path.file_stem()
            .map_or_else(|| "run".into(), |n| n.to_string_lossy().into_owned())
    } else {
        builtin(scenario).map_or_else(|| "run".into(), |b| b.name.to_owned())
    };
    PathBuf::from("out").join(name)
}

fn parse_controller(s: &str) -> Result<ControllerKind, String> {
    ControllerKind::parse_selectable(s)
}

/// Why the command failed, which decides the exit code.
enum Failure {
    /// Invalid input: exit code 2, nothing written.
    Input(String),
    /// The run or the output failed: exit code 1.
    Run(anyhow::Error),
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Run(e)
    }
}

/// A scenario's text and where it came from.
struct Source {
    text: String,
    origin: String,
}

fn read_scenario(arg: &str) -> Result<Source, Failure> {
    let path = PathBuf::from(arg);
    if path.is_file() {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| Failure::Input(format!("cannot read {arg}: {e}")))?;
        return Ok(Source {
            text,
            origin: arg.to_owned(),
        });
    }
    if let Some(b) = builtin(arg) {
        return Ok(Source {
            text: b.source.to_owned(),
            origin: format!("built-in {}", b.name),
        });
    }
    if arg.contains('/') || arg.contains(std::path::MAIN_SEPARATOR) || arg.ends_with(".toml") {
        return Err(Failure::Input(format!("cannot read {arg}: no such file")));
    }
    let names: Vec<&str> = builtin_names().collect();
    Err(Failure::Input(format!(
        "`{arg}` is neither a scenario file nor a built-in scenario (built-ins: {})",
        names.join(", ")
    )))
}

fn load_scenario(arg: &str, o: &OverrideArgs) -> Result<Loaded, Failure> {
    let src = read_scenario(arg)?;
    let loaded =
        load(&src.text, &src.origin, &o.overrides()).map_err(|e| Failure::Input(e.to_string()))?;
    for n in &loaded.notes {
        eprintln!("note: {n}");
    }
    Ok(loaded)
}

/// `pmabc/<preset>`, `backstepping`, `pid` or `se3`.
fn controller_label(l: &Loaded) -> String {
    match &l.config.controller {
        ControllerConfig::Pmabc(_) => format!("pmabc/{}", l.scenario.preset().name()),
        ControllerConfig::Backstepping(_) => "backstepping".to_owned(),
        ControllerConfig::Pid(_) => "pid".to_owned(),
        ControllerConfig::Se3(_) => "se3".to_owned(),
    }
}

fn run(cli: Cli) -> Result<ExitCode, Failure> {
    match cli.command {
        Command::Reproduce(a) => reproduce::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Margin(a) => margin::run(a),
        Command::Run {
            scenario,
            out,
            overrides,
        } => {
            // Everything is parsed and validated before anything is created on disk.
            let loaded = load_scenario(&scenario, &overrides)?;
            let out = out.unwrap_or_else(|| default_out(&scenario));
            let cfg = &loaded.config;
            let summary = run_to_dir(cfg, &out).map_err(|e| match e {
                OutputError::Settings(msg) => Failure::Input(msg),
                // The I/O error once: OutputError's message already holds it, and as a
                // `source` anyhow's `{:#}` would print it a second time.
                OutputError::Io { path, source } => {
                    Failure::Run(anyhow::anyhow!("writing {}: {source}", path.display()))
                }
            })?;
            let r = &summary.result;
            say!(
                "{}: {} ({}), {} steps of {} s to t = {} s in {:.2} s wall",
                summary.scenario,
                summary.status,
                controller_label(&loaded),
                r.steps,
                cfg.dt,
                r.t_end,
                r.wall_s
            );
            say!(
                "wrote {} and {}",
                out.join("timeseries.csv").display(),
                out.join("summary.json").display()
            );
            if summary.status.is_ok() {
                Ok(ExitCode::SUCCESS)
            } else {
                eprintln!("error: the flight did not complete: {}", summary.status);
                if let Some(c) = &summary.step_check {
                    eprintln!("note: {}", c.note());
                }
                Ok(ExitCode::from(1))
            }
        }
        Command::Scenario(ScenarioCommand::List) => {
            let width = BUILTINS.iter().map(|b| b.name.len()).max().unwrap_or(0);
            for b in &BUILTINS {
                say!("{:width$}  {}", b.name, b.description());
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Scenario(ScenarioCommand::Print {
            scenario,
            explicit,
            overrides,
        }) => {
            let loaded = load_scenario(&scenario, &overrides)?;
            let style = if explicit {
                PrintStyle::Explicit
            } else {
                PrintStyle::Inherit
            };
            say_fmt(format_args!("{}", loaded.scenario.to_commented_toml(style)));
            Ok(ExitCode::SUCCESS)
        }
        Command::Scenario(ScenarioCommand::Check {
            scenario,
            overrides,
        }) => {
            let loaded = load_scenario(&scenario, &overrides)?;
            let c = &loaded.config;
            say!(
                "{}: ok ({}, T = {} s, dt = {} s, {} steps, log every {})",
                c.name,
                controller_label(&loaded),
                c.duration,
                c.dt,
                (c.duration / c.dt).round(),
                c.log_every
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(Failure::Input(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn preset_names_parse_case_insensitively_and_unknown_ones_list_the_allowed() {
        assert_eq!(parse_preset("ABC"), Ok(Preset::Abc));
        let e = parse_preset("fast").unwrap_err();
        assert!(
            e.contains("literal, faithful, corrected, practical, abc"),
            "{e}"
        );
    }

    /// Every `pmabc …` (or `cargo run --release -- …`) command line in inline code and in code
    /// blocks of `text`, cut at the first shell operator.
    fn documented_commands(text: &str) -> Vec<String> {
        let mut spans = Vec::new();
        let mut prose = String::new();
        let mut fenced = false;
        for line in text.lines() {
            if line.trim_start().starts_with("```") {
                fenced = !fenced;
                continue;
            }
            if fenced {
                spans.push(line.trim().to_string());
            } else {
                prose.push_str(line);
                prose.push(' ');
            }
        }
        // Inline code: the odd pieces between backticks (a span may wrap over lines).
        spans.extend(prose.split('`').skip(1).step_by(2).map(str::to_string));
        spans
            .into_iter()
            .filter_map(|s| {
                let s = s.trim();
                let rest = s
                    .strip_prefix("cargo run --release -- ")
                    .or_else(|| s.strip_prefix("pmabc "))?;
                let cut = [" > ", " | ", " && ", " < ", ";"]
                    .iter()
                    .filter_map(|op| rest.find(op))
                    .min()
                    .unwrap_or(rest.len());
                Some(format!(
                    "pmabc {}",
                    rest[..cut].trim_end_matches('\\').trim()
                ))
            })
            .collect()
    }

    #[test]
    fn every_documented_command_line_parses() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut files = vec![root.join("README.md")];
        let mut docs: Vec<_> = std::fs::read_dir(root.join("docs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "md"))
            .collect();
        docs.sort();
        files.extend(docs);
        // Names of commands, not invocations (`pmabc run`, `pmabc scenario print` in prose).
        let names = [
            "run",
            "scenario",
            "print",
            "check",
            "list",
            "reproduce",
            "sweep",
            "margin",
        ];
        let mut checked = 0;
        for f in &files {
            let text = std::fs::read_to_string(f).unwrap();
            for cmd in documented_commands(&text) {
                // Synopses with optional parts (`[--jobs N]`) or alternatives (`NAME|FILE`).
                if cmd.contains('[') || cmd.contains('|') || cmd.contains("...") {
                    continue;
                }
                let words: Vec<&str> = cmd.split_whitespace().collect();
                match Cli::try_parse_from(&words) {
                    Ok(_) => checked += 1,
                    Err(_) if words[1..].iter().all(|w| names.contains(w)) => {}
                    Err(e) => panic!("{}: `{cmd}` does not parse:\n{e}", f.display()),
                }
            }
        }
        // The README alone shows a dozen; an extractor that found none would prove nothing.
        assert!(checked >= 12, "only {checked} command lines found");
    }

    #[test]
    fn the_extractor_finds_inline_wrapped_and_fenced_commands() {
        let md = "Run `pmabc run S1 --out\nout/S1` or\n```sh\ncargo run --release -- reproduce --quick && cp a b\n```\nand `pmabc scenario print S1 > my.toml`.";
        assert_eq!(
            documented_commands(md),
            [
                "pmabc reproduce --quick",
                "pmabc run S1 --out out/S1",
                "pmabc scenario print S1"
            ]
        );
    }

    #[test]
    fn run_without_out_defaults_to_out_slash_the_name() {
        assert_eq!(default_out("s6"), PathBuf::from("out/S6"));
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/scenarios/circle.toml");
        assert_eq!(
            default_out(p.to_str().unwrap()),
            PathBuf::from("out/circle")
        );
    }

    #[test]
    fn negative_log_every_is_named_with_the_allowed_range() {
        assert_eq!(
            parse_log_every("-1"),
            Err("log_every = -1 is not allowed (must be >= 1)".into())
        );
        assert_eq!(parse_log_every("10"), Ok(10));
        assert_eq!(parse_log_every("0"), Ok(0)); // rejected by the scenario's validation
    }

    #[test]
    fn unknown_scenario_names_list_the_builtins() {
        let Err(Failure::Input(msg)) = read_scenario("S9-does-not-exist") else {
            panic!()
        };
        assert!(msg.contains("S0, S1, S2, S3, S4"), "{msg}");
    }
}
