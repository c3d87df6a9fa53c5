//! Failure margins: how far one scenario field (a recoil's severity, a payload's mass, a sensor
//! latency, a model error, a gust's speed) can be pushed before a controller no longer
//! survives the flight, for several controllers side by side.
//!
//! A grid over the field answers "does it survive at x?" at every grid point; a margin search
//! asks only where the answer changes. It flies the two ends of a range [lo, hi], which must
//! differ (lo survives and hi fails: the margin is the largest disturbance taken; or lo fails
//! and hi survives: the smallest rate, limit or margin needed), then, round after round,
//! `points` values evenly inside the current bracket, all at once on every core, and keeps the
//! bracket around the change of outcome nearest the surviving end. Each round divides the bracket by
//! `points + 1`, so a range narrowed 1000-fold takes ⌈log₄ 1000⌉ = 5 rounds of 3 flights (17
//! flights with the ends), where a grid as fine takes 1000:
//!
//! ```toml
//! base = "S1"
//! key = "disturbances.recoil[0].severity"
//! lo = 0.0                # survives (checked)
//! hi = 256.0              # fails (checked)
//! tol = 0.5               # stop when the bracket is this narrow [unit of the key]
//! controllers = ["corrected", "practical", "abc", "pid", "se3"]
//! [[fixed]]
//! key = "duration"
//! value = 6.0
//! ```
//!
//! **Survival** is the sweep's success ([`Criterion::Bounded`], the default): the flight
//! completes (no limit of `[limits]` stopped it) and stays bounded in the sense of spec §5 M1
//! (|φ|, |θ| < 0.5 rad, |z − z_d| < 0.5 m, U₁ > 0); [`Criterion::Completed`] asks only that no
//! limit stopped it. Every flight keeps the base scenario's `seed`, so with noisy sensors or
//! turbulence all the values are flown in the same realisation (common random numbers) and
//! the answer changes with the field alone.
//!
//! **What the result means.** `survived` is a value flown and survived, `failed` a value
//! flown and failed, and no value between them was flown: the margin lies between the two if
//! the outcome changes once over the range. A search cannot prove that (a flight may fail at
//! 20 and survive at 30, e.g. when a larger kick puts the state on another side of a limit);
//! every value that survived on the failing side of the change kept is listed in
//! `non_monotone`, and the change kept is the one nearest the surviving end, the conservative
//! one: with lo surviving the first failure above lo (no smaller failure was flown), with hi
//! surviving the last failure below hi (no larger failure was flown).
//! A failure the step caused (its step check says `step_size`, see [`crate::step_check`])
//! is counted in `step_caused`: such a margin is the integrator's, not the controller's, and
//! `refine` (as in sweeps) flies those values again at a finer step first.
//!
//! The values flown depend only on the file (lo, hi, tol, points), never on the number of
//! threads, so a search gives the same `margin.csv` on one core or many.
//!
//! **Campaigns.** With `runs` ≥ 1 (and a sweep's `[[param]]`, `seed`) the search is made in
//! every run of a Monte Carlo campaign, run i drawing what run i of a sweep with the same seed
//! draws ([`crate::sweep::SweepSpec::sample`]), so the answer is a distribution of margins
//! ([`CampaignStats`]: verdict counts and quantiles, with the runs beyond the range ranked at
//! its ends). [`MarginSpec::campaign_runs`] computes any subset of runs as exact text and
//! [`write_campaign`] writes the outputs from all of them, so a campaign split across
//! machines (Ray tasks) writes the same files as one computed here.

use crate::claims::bounded;
use crate::config::SimConfig;
use crate::scenario::{Overrides, Scenario};
use crate::sweep::{
    apply_fixed, build_params, check_refine, csv_value, fingerprint_of, fly, get, in_pool, invalid,
    load_base, parse_path, run_seed, sample_params, set, set_run, write_out, FixedSpec, Mode,
    Param, ParamSpec, Seg, SweepError,
};
use pmabc_core::control::Preset;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fs;
use std::io::Write;
use std::path::Path;
use toml::Value;

/// What a flight must do to count as survived.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    /// Completed and bounded (spec §5 M1), the sweep's success. Default.
    #[default]
    Bounded,
    /// Completed: no limit of `[limits]` stopped the flight.
    Completed,
}

impl Criterion {
    /// The name used in files.
    pub const fn name(self) -> &'static str {
        match self {
            Criterion::Bounded => "bounded",
            Criterion::Completed => "completed",
        }
    }
}

/// The margin file.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MarginFile {
    /// Name (default: the file stem or "margin").
    #[serde(default)]
    pub name: Option<String>,
    /// Base scenario: a built-in name or a path relative to the margin file.
    pub base: String,
    /// The scenario key path searched, e.g. `disturbances.recoil[0].severity`.
    pub key: String,
    /// How a searched value is applied to the base value (default `set`; `scale` searches a
    /// factor of it, `add` an offset).
    #[serde(default)]
    pub mode: Mode,
    /// Low end of the range \[unit of the key, or 1 for `scale`\].
    pub lo: f64,
    /// High end of the range; one end must survive and the other fail (else the verdict says
    /// which of the two the whole range does).
    pub hi: f64,
    /// Bracket width at which the search stops \[unit of the key\] (> 0; default
    /// (hi − lo)/1000; with `integer`, 1).
    #[serde(default)]
    pub tol: Option<f64>,
    /// Values flown per round, at once \[1\] (1..=64, default 3: a round divides the bracket
    /// by 4).
    #[serde(default = "default_points")]
    pub points: u32,
    /// The key takes whole numbers (e.g. `sensors.latency`): values are rounded, written as
    /// TOML integers, and `tol` is a whole number ≥ 1 (rounded down; 1, the default, stops
    /// at neighbours).
    #[serde(default)]
    pub integer: bool,
    /// What survival means (default `bounded`).
    #[serde(default)]
    pub criterion: Criterion,
    /// Step refinements \[1\] of a stopped flight whose stop the step caused, as in sweeps
    /// (0..=4, default 0).
    #[serde(default)]
    pub refine: u32,
    /// Controllers searched side by side: `pmabc` presets (`corrected`, `practical`, `abc`,
    /// `faithful`, `literal`) and the `pid` and `se3` baselines. Default: the base scenario's.
    #[serde(default)]
    pub controllers: Vec<String>,
    /// Fixed overrides of the base scenario (e.g. a shorter `duration`).
    #[serde(default)]
    pub fixed: Vec<FixedSpec>,
    /// Monte Carlo campaign \[1\]: with `runs` ≥ 1 the search is made once per run, on the
    /// base scenario with run i's draws of `param` and run i's seed (as a sweep's run i), so
    /// the result is a distribution of margins over randomised flights. Default 0: one search
    /// on the base scenario itself (its own seed).
    #[serde(default)]
    pub runs: u64,
    /// Master seed of a campaign (default 0): run i's draws and seed depend only on
    /// (seed, i), as in sweeps.
    #[serde(default)]
    pub seed: u64,
    /// Randomised fields of a campaign, as a sweep's `[[param]]` (distributions `uniform`,
    /// `normal`, `choice`; modes `set`, `scale`, `add`). Needs `runs` ≥ 1.
    #[serde(default)]
    pub param: Vec<ParamSpec>,
}

fn default_points() -> u32 {
    3
}

/// A mode as the file spells it (messages).
fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Set => "set",
        Mode::Scale => "scale",
        Mode::Add => "add",
    }
}

/// Most values a round may fly at once: more than the cores of any one machine this runs
/// on; beyond it a round costs more flights than the bits it gains are worth.
pub const MAX_POINTS: u32 = 64;

/// One controller of a search: its label and how it replaces the base scenario's.
#[derive(Clone, Debug)]
struct Choice {
    label: String,
    overrides: Overrides,
    /// The key's value in the base scenario under this controller (what `scale` multiplies
    /// and `add` shifts): a controller's own settings differ from the base scenario's.
    base_value: Option<f64>,
}

/// A loaded, validated margin search.
#[derive(Clone, Debug)]
pub struct MarginSpec {
    /// Name.
    pub name: String,
    /// The file as parsed.
    pub file: MarginFile,
    /// The base scenario with the file's `[[fixed]]` overrides (what a worker elsewhere
    /// rebuilds the search from with [`MarginSpec::new`], without the base file).
    pub base: Scenario,
    sparse: Value,
    path: Vec<Seg>,
    tol: f64,
    choices: Vec<Choice>,
    params: Vec<Param>,
}

/// How a search ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// One end survived and the other failed, and the bracket between the two outcomes is
    /// narrower than `tol`. With lo surviving the margin is a largest value (a disturbance
    /// the controller takes); with hi surviving, a smallest one (a sample rate or a limit it
    /// needs).
    Bracketed,
    /// Both ends survived: no change of outcome was seen in the range.
    SurvivesRange,
    /// Both ends failed.
    FailsRange,
}

/// The outcome of [`multisection`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Search {
    /// How it ended.
    pub verdict: Verdict,
    /// The surviving side of the final bracket (`None` when both ends failed; hi when both
    /// survived).
    pub survived: Option<f64>,
    /// The failing side of the final bracket (`None` when both ends survived; lo when both
    /// failed).
    pub failed: Option<f64>,
    /// Rounds after the two ends.
    pub rounds: u32,
    /// Values flown, the ends included.
    pub evaluations: u32,
    /// Values that survived although they lay on the failing side of the change kept (seen
    /// in the round that flew them: above the failure with lo surviving, below it with hi
    /// surviving): survival is not monotone there.
    pub non_monotone: Vec<f64>,
}

/// The values of a round: `points` evenly inside (a, b), a + (b − a)·j/(points + 1), rounded
/// and deduplicated for whole-number keys. Only values strictly inside count: once the
/// bracket is a few ulps wide (or 1 for whole numbers) none is left and the search ends.
fn interior(a: f64, b: f64, points: u32, integer: bool) -> Vec<f64> {
    let n = f64::from(points + 1);
    let mut xs: Vec<f64> = (1..=points)
        .map(|j| {
            let x = a + (b - a) * (f64::from(j) / n);
            if integer {
                x.round()
            } else {
                x
            }
        })
        .filter(|&x| x > a && x < b)
        .collect();
    xs.dedup();
    if integer && xs.is_empty() && b - a >= 2.0 {
        // Fewer points than whole numbers between: the midpoint's floor is strictly inside.
        xs.push(((a + b) / 2.0).floor());
    }
    xs
}

/// Multisection of [lo, hi] for the value where the outcome changes, from survival to
/// failure or from failure to survival.
///
/// `survives(round, values)` flies `values` (round 0: the two ends) and says which survived;
/// it is called once per round, so it may fly them in parallel. Each round keeps the change
/// of outcome nearest the surviving end (the first failure counted from lo when lo survives,
/// the last one when hi survives), so with several changes no failure flown in that round
/// lies on the surviving side of the bracket. The search stops when the bracket is at most
/// `tol` wide (at least 1 for `integer`) or no value is left strictly inside it.
pub fn multisection(
    lo: f64,
    hi: f64,
    tol: f64,
    points: u32,
    integer: bool,
    mut survives: impl FnMut(u32, &[f64]) -> Vec<bool>,
) -> Search {
    let ends = survives(0, &[lo, hi]);
    let mut search = Search {
        verdict: Verdict::Bracketed,
        survived: None,
        failed: None,
        rounds: 0,
        evaluations: 2,
        non_monotone: Vec::new(),
    };
    let first = ends[0];
    if ends[1] == first {
        (search.verdict, search.survived, search.failed) = if first {
            (Verdict::SurvivesRange, Some(hi), None)
        } else {
            (Verdict::FailsRange, None, Some(lo))
        };
        return search;
    }
    // a keeps lo's outcome, b the other one.
    let (mut a, mut b) = (lo, hi);
    // Whole numbers: a bracket of neighbours (width 1) has nothing inside, whatever tol.
    let width_done = if integer { tol.max(1.0) } else { tol };
    while b - a > width_done {
        let xs = interior(a, b, points, integer);
        if xs.is_empty() {
            break;
        }
        search.rounds += 1;
        let ok = survives(search.rounds, &xs);
        search.evaluations += xs.len() as u32;
        if first {
            // lo survives: keep the first failure counted from lo; a survival above it is
            // not monotone.
            match ok.iter().position(|&s| !s) {
                Some(f) => {
                    search.non_monotone.extend(
                        xs[f + 1..]
                            .iter()
                            .zip(&ok[f + 1..])
                            .filter(|(_, &s)| s)
                            .map(|(x, _)| *x),
                    );
                    if f > 0 {
                        a = xs[f - 1];
                    }
                    b = xs[f];
                }
                None => a = *xs.last().expect("not empty"),
            }
        } else {
            // hi survives: keep the last failure counted from lo (the first counted from
            // hi), so that no failure flown lies above the reported smallest value; a
            // survival below it is not monotone.
            match ok.iter().rposition(|&s| !s) {
                Some(f) => {
                    search.non_monotone.extend(
                        xs[..f]
                            .iter()
                            .zip(&ok[..f])
                            .filter(|(_, &s)| s)
                            .map(|(x, _)| *x),
                    );
                    a = xs[f];
                    if f + 1 < xs.len() {
                        b = xs[f + 1];
                    }
                }
                None => b = xs[0],
            }
        }
    }
    (search.survived, search.failed) = if first {
        (Some(a), Some(b))
    } else {
        (Some(b), Some(a))
    };
    search
}

/// One flight of a search (a row of `margin.csv`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// Controller label (a campaign's writer prefixes the run, [`CampaignRun`]).
    pub controller: String,
    /// Round (0: the two ends).
    pub round: u32,
    /// The searched value (before `mode`).
    pub value: f64,
    /// Survived under the file's criterion.
    pub survived: bool,
    /// Exit status kind (`ok`, `attitude_limit`, …; `invalid` when the value makes the
    /// scenario invalid).
    pub status: String,
    /// When the flight ended \[s\].
    pub t_end: f64,
    /// Completed and bounded (spec §5 M1).
    pub bounded: bool,
    /// The step check's verdict of a stopped flight (empty when it completed).
    pub step_check: String,
    /// Times flown again at a quarter of the step.
    pub refinements: u32,
    /// The step of the flight counted \[s\].
    pub dt_flown: f64,
}

/// The margin of one controller (an entry of `summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ControllerMargin {
    /// Controller label.
    pub controller: String,
    /// The search.
    #[serde(flatten)]
    pub search: Search,
    /// Failures whose step check says `step_size`: the step stopped them, not the controller.
    pub step_caused: u32,
}

/// What a search returns (also written as `summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MarginSummary {
    /// Name.
    pub name: String,
    /// The key searched.
    pub key: String,
    /// Range and stopping width.
    pub lo: f64,
    /// High end.
    pub hi: f64,
    /// Stopping width.
    pub tol: f64,
    /// What survival meant.
    pub criterion: Criterion,
    /// One entry per controller, in the file's order (a search on the base scenario; empty
    /// in a campaign, whose per-run margins are in `margins.csv`).
    pub controllers: Vec<ControllerMargin>,
    /// A campaign's distribution of margins per controller (`runs` ≥ 1 only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub campaign: Option<CampaignSummary>,
    /// Wall time \[s\].
    pub wall_s: f64,
}

/// The margins of a Monte Carlo campaign (`runs` ≥ 1), per controller.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CampaignSummary {
    /// Runs.
    pub runs: u64,
    /// Master seed.
    pub seed: u64,
    /// The sampled keys (the columns of `margins.csv` after `run` and `seed`).
    pub params: Vec<String>,
    /// One entry per controller, in the file's order.
    pub controllers: Vec<CampaignStats>,
}

/// Which way a margin points, from the runs whose search bracketed a change.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// lo survives: the margin is the largest value taken (a disturbance); larger is better.
    LargestSurvived,
    /// hi survives: the margin is the smallest value needed (a rate, a limit); smaller is
    /// better.
    SmallestNeeded,
    /// Runs bracketed in both directions: no one distribution of margins.
    Mixed,
    /// No run bracketed a change.
    Unknown,
}

/// How a quantile of a campaign's margins is known.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// A run's margin: the surviving side of its bracket (within `tol` of the change).
    Exact,
    /// Below the range: the quantile is at most `lo` (its run's search never left lo's side).
    AtMost,
    /// Above the range: the quantile is at least `hi`.
    AtLeast,
}

/// One quantile of a campaign's margins.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Quantile {
    /// Probability \[1\].
    pub p: f64,
    /// The margin \[unit of the key\], or the end of the range it lies beyond.
    pub value: f64,
    /// Whether `value` is a margin or a bound on one.
    pub bound: Bound,
}

/// A campaign's margins of one controller.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CampaignStats {
    /// Controller label.
    pub controller: String,
    /// Runs whose flights were valid scenarios (an invalid draw is left out).
    pub runs: u64,
    /// Runs whose search bracketed a change of outcome.
    pub bracketed: u64,
    /// Runs that survived the whole range.
    pub survives_range: u64,
    /// Runs that failed the whole range.
    pub fails_range: u64,
    /// Runs whose draws made an invalid scenario (every flight `invalid`).
    pub invalid: u64,
    /// Which way the margins point.
    pub direction: Direction,
    /// Runs with a survival on the failing side of the change kept.
    pub non_monotone_runs: u64,
    /// Failures the step caused, summed over the runs.
    pub step_caused: u64,
    /// Quantiles of the margin over the valid runs (p = 0.05, 0.25, 0.5, 0.75, 0.95; the
    /// nearest-rank definition: the ⌈p·n⌉-th smallest), with the runs beyond the range
    /// ranked at its ends; empty when `direction` is `mixed` or `unknown`.
    pub quantiles: Vec<Quantile>,
}

/// The probabilities of [`CampaignStats::quantiles`].
pub const QUANTILES: [f64; 5] = [0.05, 0.25, 0.5, 0.75, 0.95];

/// One row of a campaign's `margins.csv` after `run`, `seed` and the sampled values: one
/// controller's search in one run ([`MARGINS_COLUMNS`]).
#[derive(Clone, Debug, PartialEq)]
pub struct MarginRow {
    /// Controller label.
    pub controller: String,
    /// How the search ended (`None`: the run's draws made an invalid scenario, nothing flown).
    pub verdict: Option<Verdict>,
    /// The surviving side of the bracket.
    pub survived: Option<f64>,
    /// The failing side of the bracket.
    pub failed: Option<f64>,
    /// Rounds after the two ends.
    pub rounds: u32,
    /// Values flown.
    pub evaluations: u32,
    /// Survivals on the failing side of the change kept ([`Search::non_monotone`]).
    pub non_monotone: u32,
    /// Failures the step caused.
    pub step_caused: u32,
}

impl MarginRow {
    /// The row of a search (`None`: an invalid run).
    pub fn new(controller: &str, m: Option<&ControllerMargin>) -> Self {
        Self {
            controller: controller.to_string(),
            verdict: m.map(|m| m.search.verdict),
            survived: m.and_then(|m| m.search.survived),
            failed: m.and_then(|m| m.search.failed),
            rounds: m.map_or(0, |m| m.search.rounds),
            evaluations: m.map_or(0, |m| m.search.evaluations),
            non_monotone: m.map_or(0, |m| m.search.non_monotone.len() as u32),
            step_caused: m.map_or(0, |m| m.step_caused),
        }
    }

    /// As CSV cells ([`MARGINS_COLUMNS`]); numbers in Rust's shortest round-trip form, so
    /// [`MarginRow::parse`] gives the same row back.
    pub fn to_csv(&self) -> String {
        let opt = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
        match self.verdict {
            None => format!("{},invalid,,,,,,", self.controller),
            Some(v) => format!(
                "{},{},{},{},{},{},{},{}",
                self.controller,
                verdict_name(v),
                opt(self.survived),
                opt(self.failed),
                self.rounds,
                self.evaluations,
                self.non_monotone,
                self.step_caused
            ),
        }
    }

    /// Parse [`MarginRow::to_csv`]'s cells.
    pub fn parse(cells: &str) -> Result<Self, String> {
        let f: Vec<&str> = cells.split(',').collect();
        let bad = || format!("not a margins.csv row: {cells:?}");
        if f.len() != 8 {
            return Err(bad());
        }
        let verdict = match f[1] {
            "invalid" => None,
            "bracketed" => Some(Verdict::Bracketed),
            "survives_range" => Some(Verdict::SurvivesRange),
            "fails_range" => Some(Verdict::FailsRange),
            _ => return Err(bad()),
        };
        let num = |c: &str| -> Result<Option<f64>, String> {
            if c.is_empty() {
                Ok(None)
            } else {
                c.parse().map(Some).map_err(|_| bad())
            }
        };
        let int = |c: &str| -> Result<u32, String> {
            if c.is_empty() && verdict.is_none() {
                Ok(0)
            } else {
                c.parse().map_err(|_| bad())
            }
        };
        Ok(Self {
            controller: f[0].to_string(),
            verdict,
            survived: num(f[2])?,
            failed: num(f[3])?,
            rounds: int(f[4])?,
            evaluations: int(f[5])?,
            non_monotone: int(f[6])?,
            step_caused: int(f[7])?,
        })
    }
}

/// A campaign's statistics of one controller from its runs' rows. With lo surviving a run
/// that fails the whole range has a margin below lo and one that survives it a margin above
/// hi; with hi surviving (a smallest value needed) the reverse. Ranked so, the runs beyond
/// the range keep their place in the distribution, and a quantile that falls on one is
/// reported as a bound on the range's end.
pub fn campaign_stats(controller: &str, lo: f64, hi: f64, runs: &[&MarginRow]) -> CampaignStats {
    let mut st = CampaignStats {
        controller: controller.to_string(),
        runs: 0,
        bracketed: 0,
        survives_range: 0,
        fails_range: 0,
        invalid: 0,
        direction: Direction::Unknown,
        non_monotone_runs: 0,
        step_caused: 0,
        quantiles: Vec::new(),
    };
    let (mut up, mut down) = (false, false);
    let valid: Vec<(&MarginRow, Verdict)> = runs
        .iter()
        .filter_map(|m| m.verdict.map(|v| (*m, v)))
        .collect();
    st.invalid = (runs.len() - valid.len()) as u64;
    for &(m, v) in &valid {
        st.runs += 1;
        st.step_caused += u64::from(m.step_caused);
        st.non_monotone_runs += u64::from(m.non_monotone > 0);
        match v {
            Verdict::Bracketed => {
                st.bracketed += 1;
                match (m.survived, m.failed) {
                    (Some(ok), Some(bad)) if ok < bad => up = true,
                    _ => down = true,
                }
            }
            Verdict::SurvivesRange => st.survives_range += 1,
            Verdict::FailsRange => st.fails_range += 1,
        }
    }
    st.direction = match (up, down) {
        (true, false) => Direction::LargestSurvived,
        (false, true) => Direction::SmallestNeeded,
        (true, true) => Direction::Mixed,
        (false, false) => Direction::Unknown,
    };
    let below_is_survival = match st.direction {
        Direction::LargestSurvived => false,
        Direction::SmallestNeeded => true,
        _ => return st,
    };
    let mut ranked: Vec<(f64, Bound)> = valid
        .iter()
        .map(|&(m, v)| match v {
            Verdict::Bracketed => (m.survived.unwrap_or(f64::NAN), Bound::Exact),
            v => {
                if (v == Verdict::SurvivesRange) == below_is_survival {
                    (lo, Bound::AtMost)
                } else {
                    (hi, Bound::AtLeast)
                }
            }
        })
        .collect();
    // Below the range first, above it last, whatever lo and hi are numerically.
    let rank = |b: Bound| match b {
        Bound::AtMost => 0,
        Bound::Exact => 1,
        Bound::AtLeast => 2,
    };
    ranked.sort_by(|a, b| rank(a.1).cmp(&rank(b.1)).then(a.0.total_cmp(&b.0)));
    let n = ranked.len();
    if n == 0 {
        return st;
    }
    st.quantiles = QUANTILES
        .iter()
        .map(|&p| {
            // Nearest rank: the ⌈p·n⌉-th smallest (1-based), at least the first.
            let k = ((p * n as f64).ceil() as usize).clamp(1, n) - 1;
            Quantile {
                p,
                value: ranked[k].0,
                bound: ranked[k].1,
            }
        })
        .collect();
    st
}

/// One run of a campaign as text: its [`MarginRow`]s (one per controller, in the file's
/// order, as [`MarginRow::to_csv`]) and its flights' `margin.csv` lines (by controller,
/// round, value). Text, so that a run computed elsewhere (a Ray worker) is written exactly
/// as a local one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignRun {
    /// Run id.
    pub run: u64,
    /// One row per controller.
    pub margins: Vec<String>,
    /// Every flight of the run.
    pub flights: Vec<String>,
}

/// A controller as it flies: the preset's name for PMABC, else the kind's (`pid`, `se3`).
fn controller_label(s: &Scenario) -> String {
    match s.controller.kind {
        crate::scenario::schema::ControllerKind::Pmabc => s.preset().name().to_string(),
        k => k.name().to_string(),
    }
}

/// A numeric value at `path` of a scenario's explicit tree.
fn numeric(explicit: &Value, path: &[Seg]) -> Option<f64> {
    get(explicit, path).and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
}

impl MarginSpec {
    /// Load a margin search from its text; `origin` is the file path (messages, and the
    /// directory of a relative base scenario) or `"<string>"`.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, SweepError> {
        let file: MarginFile = toml::from_str(text).map_err(|e| invalid(origin, e.to_string()))?;
        Self::load(file, origin)
    }

    /// Build from a parsed file, resolving its base scenario.
    pub fn load(file: MarginFile, origin: &str) -> Result<Self, SweepError> {
        let base = load_base(&file.base, origin)?;
        Self::new(file, base, origin)
    }

    /// Build from a parsed file and a base scenario, and check that both ends of the range
    /// give a valid scenario for every controller (nothing is flown).
    pub fn new(file: MarginFile, base: Scenario, origin: &str) -> Result<Self, SweepError> {
        let bad = |m: String| invalid(origin, m);
        let (lo, hi) = (file.lo, file.hi);
        // A finite width too: the rounds' values a + (b − a)·j/(points + 1) need it.
        if !(lo.is_finite() && hi.is_finite() && lo < hi && (hi - lo).is_finite()) {
            return Err(bad(format!(
                "lo = {lo}, hi = {hi}: the range needs finite lo < hi (and a finite hi − lo)"
            )));
        }
        if file.integer && (lo.fract() != 0.0 || hi.fract() != 0.0) {
            return Err(bad(format!(
                "lo = {lo}, hi = {hi}: with integer = true both ends must be whole numbers"
            )));
        }
        if file.integer && file.mode != Mode::Set {
            return Err(bad(format!(
                "mode = {:?} is not allowed with integer = true (a scaled or shifted whole number is not whole; use mode = \"set\")",
                mode_name(file.mode)
            )));
        }
        let tol = match (file.tol, file.integer) {
            (Some(t), _) if !(t.is_finite() && t > 0.0) => {
                return Err(bad(format!(
                    "tol = {t} is not allowed (must be finite and > 0)"
                )))
            }
            (Some(t), false) => t,
            (Some(t), true) if t < 1.0 => {
                return Err(bad(format!(
                    "tol = {t} is not allowed with integer = true (whole numbers: at least 1)"
                )))
            }
            (Some(t), true) => t.floor(),
            (None, false) => (hi - lo) / 1000.0,
            (None, true) => 1.0,
        };
        if !(1..=MAX_POINTS).contains(&file.points) {
            return Err(bad(format!(
                "points = {} is not allowed (must be 1..={MAX_POINTS})",
                file.points
            )));
        }
        check_refine(file.refine, origin)?;
        if file.key == "seed" {
            return Err(bad(
                "key = \"seed\" is not a magnitude: every flight of a search keeps the base scenario's seed".into(),
            ));
        }
        let path = parse_path(&file.key).ok_or_else(|| {
            bad(format!(
                "key = {:?}: not a key path like a.b[0].c",
                file.key
            ))
        })?;
        let (sparse, base) = apply_fixed(&base, &file.fixed, origin)?;
        let explicit_of = |s: &Scenario| {
            Value::try_from(s.explicit()).map_err(|e| bad(format!("base scenario: {e}")))
        };
        let explicit = explicit_of(&base)?;
        // A campaign's draws: checked as a sweep checks its own.
        if !file.param.is_empty() && file.runs == 0 {
            return Err(bad(format!(
                "param: {} randomised field(s) need runs >= 1 (a campaign of runs; runs = 0 is one search on the base scenario)",
                file.param.len()
            )));
        }
        let params = build_params(&file.param, &explicit, origin)?;
        if let Some(n) = file.param.iter().position(|p| p.key == file.key) {
            return Err(bad(format!(
                "param[{n}] (key = {:?}): the searched key cannot also be sampled",
                file.key
            )));
        }
        if !file.controllers.is_empty() {
            if let Some(n) = file
                .param
                .iter()
                .position(|p| matches!(p.key.as_str(), "controller.kind" | "controller.preset"))
            {
                return Err(bad(format!(
                    "param[{n}] (key = {:?}): every run is searched under each of `controllers`, which replace the controller (sample its settings, or list the controllers)",
                    file.param[n].key
                )));
            }
        }
        let mut choices = Vec::new();
        // What each label flies, to refuse one controller under two labels.
        let mut flown: Vec<(String, String)> = Vec::new();
        for (n, c) in file.controllers.iter().enumerate() {
            let name = c.to_ascii_lowercase();
            let overrides = if let Some(p) = Preset::from_name(&name) {
                Overrides {
                    controller: Some(crate::scenario::schema::ControllerKind::Pmabc),
                    preset: Some(p),
                    ..Default::default()
                }
            } else if let Ok(k) = crate::scenario::schema::ControllerKind::parse_selectable(&name) {
                Overrides {
                    controller: Some(k),
                    ..Default::default()
                }
            } else {
                let presets: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
                return Err(bad(format!(
                    "controllers[{n}] = {c:?} is not a controller (allowed: the pmabc presets {}, and pmabc, pid, se3)",
                    presets.join(", ")
                )));
            };
            if choices.iter().any(|d: &Choice| d.label == name) {
                return Err(bad(format!("controllers[{n}] = {c:?} is listed twice")));
            }
            let mut s = base.clone();
            s.apply_overrides(&overrides)
                .map_err(|e| bad(format!("controllers[{n}] = {c:?}: {e}")))?;
            let what = controller_label(&s);
            if let Some((other, _)) = flown.iter().find(|(_, w)| *w == what) {
                return Err(bad(format!(
                    "controllers[{n}] = {c:?} flies the same controller as {other:?} ({what}): list it once"
                )));
            }
            flown.push((name.clone(), what));
            choices.push(Choice {
                label: name,
                overrides,
                base_value: numeric(&explicit_of(&s)?, &path),
            });
        }
        if choices.is_empty() {
            choices.push(Choice {
                label: controller_label(&base),
                overrides: Overrides::default(),
                base_value: numeric(&explicit, &path),
            });
        }
        for c in &choices {
            if file.mode != Mode::Set && c.base_value.is_none() {
                return Err(bad(format!(
                    "key = {:?}: mode = {:?} needs a numeric base value, and the base scenario has none at this key (under controller {:?})",
                    file.key,
                    mode_name(file.mode),
                    c.label
                )));
            }
            if file.mode == Mode::Scale && c.base_value == Some(0.0) {
                return Err(bad(format!(
                    "key = {:?}: mode = \"scale\" of the base value 0 (under controller {:?}) gives 0 at every value of [lo, hi] (use mode = \"set\" or \"add\")",
                    file.key, c.label
                )));
            }
        }
        let name = file.name.clone().unwrap_or_else(|| {
            Path::new(origin)
                .file_stem()
                .and_then(|s| s.to_str())
                .filter(|s| !s.starts_with('<'))
                .unwrap_or("margin")
                .to_string()
        });
        let spec = Self {
            name,
            file,
            base,
            sparse,
            path,
            tol,
            choices,
            params,
        };
        // Both ends under every controller must give a valid scenario. In a campaign one
        // unlucky draw need not (it becomes a run whose flights are all `invalid`, as in
        // sweeps): the first of the first 16 runs whose ends all resolve is the check.
        let check = |run: Option<u64>| -> Result<(), SweepError> {
            for c in &spec.choices {
                for (end, x) in [("lo", lo), ("hi", hi)] {
                    spec.config(c, run, x).map_err(|e| {
                        // serde names the type it wanted; a search flies floats unless told.
                        let hint = if !spec.file.integer && e.contains("floating point") {
                            " (the key takes whole numbers: set integer = true)"
                        } else {
                            ""
                        };
                        let at = run.map_or(String::new(), |i| format!(" in run {i}"));
                        bad(format!(
                            "{end} = {x} under controller {:?} gives an invalid scenario{at}: {e}{hint}",
                            c.label
                        ))
                    })?;
                }
            }
            Ok(())
        };
        if spec.file.runs == 0 {
            check(None)?;
        } else {
            let probe = spec.file.runs.min(16);
            if !(0..probe).any(|i| check(Some(i)).is_ok()) {
                check(Some(0))?;
            }
        }
        Ok(spec)
    }

    /// The stopping width actually used.
    pub fn tol(&self) -> f64 {
        self.tol
    }

    /// The controllers' labels, in order.
    pub fn controllers(&self) -> Vec<String> {
        self.choices.iter().map(|c| c.label.clone()).collect()
    }

    /// An upper bound on the flights of the whole search (a progress bar's length): the two
    /// ends and `points` per round, each round dividing the bracket by `points + 1`.
    pub fn max_evaluations(&self) -> u64 {
        let f = &self.file;
        let width = self.tol;
        let (mut w, mut rounds) = (f.hi - f.lo, 0u64);
        while w > width && rounds < 1100 {
            // 1100 rounds of halving take any finite width below any positive one.
            w /= f64::from(f.points + 1);
            rounds += 1;
        }
        let per = 2 + rounds * u64::from(f.points);
        per * self.choices.len() as u64 * self.file.runs.max(1)
    }

    /// A campaign's number of runs (0: one search on the base scenario).
    pub fn runs(&self) -> u64 {
        self.file.runs
    }

    /// The sampled values of campaign run `i`, in `param` order (as a sweep's run i).
    pub fn sample(&self, i: u64) -> Vec<Value> {
        sample_params(&self.params, self.file.seed, i)
    }

    /// The resolved configuration of controller `label` at value `x` (before `mode`).
    pub fn config_for(&self, label: &str, x: f64) -> Result<SimConfig, String> {
        self.config_for_run(label, None, x)
    }

    /// The same in campaign run `run` (its draws and its seed; `None`: the base scenario).
    pub fn config_for_run(
        &self,
        label: &str,
        run: Option<u64>,
        x: f64,
    ) -> Result<SimConfig, String> {
        let c = self
            .choices
            .iter()
            .find(|c| c.label == label)
            .ok_or_else(|| format!("no controller {label:?} in this search"))?;
        self.config(c, run, x)
    }

    fn config(&self, c: &Choice, run: Option<u64>, x: f64) -> Result<SimConfig, String> {
        let v = match self.file.mode {
            Mode::Set => x,
            Mode::Scale => c.base_value.unwrap_or(0.0) * x,
            Mode::Add => c.base_value.unwrap_or(0.0) + x,
        };
        let value = if self.file.integer {
            Value::Integer(v as i64)
        } else {
            Value::Float(v)
        };
        let mut tree = self.sparse.clone();
        if let Some(i) = run {
            set_run(&mut tree, &self.params, &self.sample(i), self.file.seed, i)?;
        }
        set(&mut tree, &self.path, value).map_err(|e| format!("{}: {e}", self.file.key))?;
        let mut s: Scenario = tree
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string())?;
        s.apply_overrides(&c.overrides).map_err(|e| e.to_string())?;
        let mut cfg = s.resolve().map_err(|e| e.to_string())?;
        cfg.name = match run {
            None => format!("{}:{}@{x}", self.name, c.label),
            Some(i) => format!("{}#{i}:{}@{x}", self.name, c.label),
        };
        Ok(cfg)
    }

    fn evaluate(&self, c: &Choice, run: Option<u64>, round: u32, x: f64) -> Evaluation {
        let mut e = Evaluation {
            controller: c.label.clone(),
            round,
            value: x,
            survived: false,
            status: "invalid".into(),
            t_end: 0.0,
            bounded: false,
            step_check: String::new(),
            refinements: 0,
            dt_flown: 0.0,
        };
        // Both ends were checked at load; a value between them that makes the scenario
        // invalid (a constraint that is not an interval) counts as a failure.
        if let Ok(cfg) = self.config(c, run, x) {
            let fl = fly(&cfg, self.file.refine);
            let o = &fl.outcome;
            e.bounded = bounded(o);
            e.survived = match self.file.criterion {
                Criterion::Bounded => e.bounded,
                Criterion::Completed => o.status.is_ok(),
            };
            e.status = o.status.kind().to_string();
            e.t_end = o.metrics.t_end;
            e.step_check = fl.check.map_or("", |k| k.verdict.name()).to_string();
            e.refinements = fl.refinements;
            e.dt_flown = fl.dt;
        }
        e
    }

    /// The search of one controller, with its flights.
    fn search(
        &self,
        c: &Choice,
        run: Option<u64>,
        progress: &(dyn Fn() + Sync),
    ) -> (ControllerMargin, Vec<Evaluation>) {
        let f = &self.file;
        let mut rows = Vec::new();
        let search = multisection(f.lo, f.hi, self.tol, f.points, f.integer, |round, xs| {
            let evals: Vec<Evaluation> = xs
                .par_iter()
                .map(|&x| {
                    let e = self.evaluate(c, run, round, x);
                    progress();
                    e
                })
                .collect();
            let ok = evals.iter().map(|e| e.survived).collect();
            rows.extend(evals);
            ok
        });
        let step_caused = rows
            .iter()
            .filter(|e| {
                !e.survived && e.step_check == crate::step_check::StepVerdict::StepSize.name()
            })
            .count() as u32;
        (
            ControllerMargin {
                controller: c.label.clone(),
                search,
                step_caused,
            },
            rows,
        )
    }
}

/// The header of `margin.csv` (a campaign's adds a first column, `run`).
pub const CSV_HEADER: &str =
    "controller,round,value,survived,status,t_end,bounded,step_check,refinements,dt_flown";

/// The columns of a campaign's `margins.csv` after `run`, `seed` and the sampled keys.
pub const MARGINS_COLUMNS: &str =
    "controller,verdict,survived,failed,rounds,evaluations,non_monotone,step_caused";

fn verdict_name(v: Verdict) -> &'static str {
    match v {
        Verdict::Bracketed => "bracketed",
        Verdict::SurvivesRange => "survives_range",
        Verdict::FailsRange => "fails_range",
    }
}

fn csv_row(e: &Evaluation) -> String {
    format!(
        "{},{},{},{},{},{},{},{},{},{}",
        e.controller,
        e.round,
        e.value,
        e.survived as u8,
        e.status,
        e.t_end,
        e.bounded as u8,
        e.step_check,
        e.refinements,
        e.dt_flown
    )
}

impl MarginSpec {
    /// The runs `ids` of a campaign, each searched under every controller (all at once on
    /// the current rayon pool; `progress()` after each flight). Deterministic in the file and
    /// the ids: a run's text is the same wherever and with whatever others it is computed.
    /// A run whose draws make an invalid scenario flies nothing (its rows say `invalid`).
    pub fn campaign_runs(&self, ids: &[u64], progress: &(dyn Fn() + Sync)) -> Vec<CampaignRun> {
        let tasks: Vec<(u64, usize)> = ids
            .iter()
            .flat_map(|&i| (0..self.choices.len()).map(move |c| (i, c)))
            .collect();
        let results: Vec<Option<(ControllerMargin, Vec<Evaluation>)>> = tasks
            .par_iter()
            .map(|&(i, c)| {
                let c = &self.choices[c];
                // A campaign's unlucky draw: both ends checked as at load.
                let valid = [self.file.lo, self.file.hi]
                    .iter()
                    .all(|&x| self.config(c, Some(i), x).is_ok());
                valid.then(|| self.search(c, Some(i), progress))
            })
            .collect();
        let n = self.choices.len();
        ids.iter()
            .zip(results.chunks(n))
            .map(|(&run, per)| {
                let mut out = CampaignRun {
                    run,
                    margins: Vec::with_capacity(n),
                    flights: Vec::new(),
                };
                for (c, r) in self.choices.iter().zip(per) {
                    out.margins
                        .push(MarginRow::new(&c.label, r.as_ref().map(|(m, _)| m)).to_csv());
                    if let Some((_, rows)) = r {
                        out.flights.extend(sorted_rows(rows));
                    }
                }
                out
            })
            .collect()
    }
}

/// A search's flights as `margin.csv` lines, by round and value.
fn sorted_rows(rows: &[Evaluation]) -> Vec<String> {
    let mut rows: Vec<&Evaluation> = rows.iter().collect();
    rows.sort_by(|a, b| a.round.cmp(&b.round).then(a.value.total_cmp(&b.value)));
    rows.into_iter().map(csv_row).collect()
}

/// The summary's common fields.
fn summary_of(spec: &MarginSpec) -> MarginSummary {
    MarginSummary {
        name: spec.name.clone(),
        key: spec.file.key.clone(),
        lo: spec.file.lo,
        hi: spec.file.hi,
        tol: spec.tol,
        criterion: spec.file.criterion,
        controllers: Vec::new(),
        campaign: None,
        wall_s: 0.0,
    }
}

/// Remove the outputs of an earlier search in `out` (creating `out`), so that none outlives
/// this one, even if it is interrupted. A campaign's record of finished runs
/// ([`CAMPAIGN_RUNS_FILE`]) is removed by [`run_margin_with`] unless it resumes.
fn clear_out(out: &Path) -> Result<(), SweepError> {
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| SweepError::Io { path: p, source }
    };
    fs::create_dir_all(out).map_err(io(out))?;
    for stale in ["margin.csv", "margins.csv", "summary.json"].map(|f| out.join(f)) {
        match fs::remove_file(&stale) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io(&stale)(e)),
        }
    }
    Ok(())
}

fn write_summary(out: &Path, summary: &MarginSummary) -> Result<(), SweepError> {
    let json = serde_json::to_vec_pretty(summary).expect("serialisable");
    write_out(&out.join("summary.json"), &json)
}

/// Write a campaign's outputs into `out` from its runs (every run id of the file once, in
/// any order; computed here or elsewhere by [`MarginSpec::campaign_runs`]): `margin.csv`
/// (a first column `run`, by run), `margins.csv` (run, seed, the sampled values and the
/// [`MarginRow`] per run and controller) and `summary.json` with the campaign's statistics
/// (`wall_s` as given). Nothing is written if the runs are not exactly the file's.
pub fn write_campaign(
    spec: &MarginSpec,
    out: &Path,
    runs: &[CampaignRun],
    wall_s: f64,
) -> Result<MarginSummary, SweepError> {
    let n = spec.choices.len();
    let mut by_id: Vec<&CampaignRun> = runs.iter().collect();
    by_id.sort_by_key(|r| r.run);
    let complete = by_id.len() as u64 == spec.file.runs
        && by_id
            .iter()
            .enumerate()
            .all(|(k, r)| r.run == k as u64 && r.margins.len() == n);
    if !complete {
        return Err(invalid(
            &spec.name,
            format!(
                "the campaign's results are not its runs 0..{} once each, with {n} controllers each",
                spec.file.runs
            ),
        ));
    }
    let rows: Vec<Vec<MarginRow>> = by_id
        .iter()
        .map(|r| r.margins.iter().map(|m| MarginRow::parse(m)).collect())
        .collect::<Result<_, _>>()
        .map_err(|e| invalid(&spec.name, e))?;
    clear_out(out)?;
    let mut csv = format!("run,{CSV_HEADER}\n");
    for r in &by_id {
        for line in &r.flights {
            csv.push_str(&format!("{},{line}\n", r.run));
        }
    }
    write_out(&out.join("margin.csv"), csv.as_bytes())?;
    let keys: Vec<String> = spec.file.param.iter().map(|p| p.key.clone()).collect();
    let mut table = String::from("run,seed");
    for k in &keys {
        table.push(',');
        table.push_str(k);
    }
    table.push(',');
    table.push_str(MARGINS_COLUMNS);
    table.push('\n');
    for r in &by_id {
        let mut head = format!("{},{}", r.run, run_seed(spec.file.seed, r.run));
        for v in spec.sample(r.run) {
            head.push(',');
            head.push_str(&csv_value(&v));
        }
        for m in &r.margins {
            table.push_str(&format!("{head},{m}\n"));
        }
    }
    write_out(&out.join("margins.csv"), table.as_bytes())?;
    let controllers = spec
        .choices
        .iter()
        .enumerate()
        .map(|(c, choice)| {
            let runs: Vec<&MarginRow> = rows.iter().map(|r| &r[c]).collect();
            campaign_stats(&choice.label, spec.file.lo, spec.file.hi, &runs)
        })
        .collect();
    let mut summary = summary_of(spec);
    summary.campaign = Some(CampaignSummary {
        runs: spec.file.runs,
        seed: spec.file.seed,
        params: keys,
        controllers,
    });
    summary.wall_s = wall_s;
    write_summary(out, &summary)?;
    Ok(summary)
}

/// Run a margin search into `out`: `margin.csv` (every flight: controller, round, value, how
/// it ended; by controller, round and value) and `summary.json`, each written under a
/// temporary name and renamed when complete. `jobs` threads (default every core) fly the
/// controllers and each round's values at once; `progress()` is called after each flight.
///
/// A campaign (`runs` ≥ 1) makes the search once per run and controller, all at once
/// ([`MarginSpec::campaign_runs`]), and writes as [`write_campaign`] does; see
/// [`run_margin_with`] for the record of finished runs and `resume`.
pub fn run_margin(
    spec: &MarginSpec,
    out: &Path,
    jobs: Option<usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<MarginSummary, SweepError> {
    run_margin_with(
        spec,
        out,
        &MarginOptions {
            jobs,
            resume: false,
        },
        progress,
    )
}

/// How [`run_margin_with`] runs.
#[derive(Clone, Debug, Default)]
pub struct MarginOptions {
    /// Worker threads (default: every core).
    pub jobs: Option<usize>,
    /// A campaign continues from the runs its [`CAMPAIGN_RUNS_FILE`] holds (those of the
    /// same file, see [`campaign_fingerprint`]) instead of starting again.
    pub resume: bool,
}

/// The record of a campaign's finished runs in its output directory: a first line with the
/// campaign's [`campaign_fingerprint`], then one JSON line per finished run (its
/// [`CampaignRun`] text), appended and synced in chunks as runs finish, so that an
/// interrupted campaign keeps them and `resume` completes it without flying them again. It is
/// kept after the campaign completes (the outputs are written from it).
pub const CAMPAIGN_RUNS_FILE: &str = "campaign.jsonl";

/// What a campaign's results depend on: the file (without `runs`, so that a campaign can be
/// extended by raising it) and its base scenario, hashed (FNV-1a, 64 bits, hex).
pub fn campaign_fingerprint(spec: &MarginSpec) -> String {
    let mut file = spec.file.clone();
    file.runs = 0;
    fingerprint_of(&file, &spec.base)
}

#[derive(Serialize, Deserialize)]
struct RunsHead {
    fingerprint: String,
}

/// The finished runs of an earlier campaign in `path` (ids below `runs`, each once), after
/// checking that it is this campaign's; the file is cut after its last complete line (a
/// line cut by a kill is dropped, its run flown again).
fn read_runs(path: &Path, spec: &MarginSpec) -> Result<Vec<CampaignRun>, SweepError> {
    let origin = path.to_string_lossy();
    let io = |source| SweepError::Io {
        path: path.to_path_buf(),
        source,
    };
    let text = fs::read_to_string(path).map_err(io)?;
    let mut lines = text.split_inclusive('\n');
    let head: Option<RunsHead> = lines
        .next()
        .filter(|l| l.ends_with('\n'))
        .and_then(|l| serde_json::from_str(l).ok());
    let want = campaign_fingerprint(spec);
    match head {
        Some(h) if h.fingerprint == want => {}
        Some(h) => {
            return Err(invalid(
                &origin,
                format!(
                    "holds the runs of another campaign (fingerprint {}, this file's is {want}): run without --resume to replace it",
                    h.fingerprint
                ),
            ))
        }
        None => {
            return Err(invalid(
                &origin,
                "is not a campaign's record of runs (no fingerprint line): run without --resume to replace it",
            ))
        }
    }
    let mut good = text.find('\n').map_or(0, |k| k + 1);
    let mut runs: Vec<CampaignRun> = Vec::new();
    let n = spec.choices.len();
    for l in lines {
        let parsed = l
            .ends_with('\n')
            .then(|| serde_json::from_str::<CampaignRun>(l).ok())
            .flatten()
            .filter(|r| r.margins.len() == n);
        let Some(r) = parsed else { break };
        good += l.len();
        if r.run < spec.file.runs && !runs.iter().any(|d| d.run == r.run) {
            runs.push(r);
        }
    }
    if good < text.len() {
        let f = fs::OpenOptions::new().write(true).open(path).map_err(io)?;
        f.set_len(good as u64).map_err(io)?;
    }
    Ok(runs)
}

/// [`run_margin`] with options: a campaign records its finished runs in
/// [`CAMPAIGN_RUNS_FILE`] as they finish (in chunks of four runs per thread), and with
/// `resume` flies only the runs that file does not hold. The outputs are the same either way.
pub fn run_margin_with(
    spec: &MarginSpec,
    out: &Path,
    opts: &MarginOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<MarginSummary, SweepError> {
    let start = std::time::Instant::now();
    let jobs = opts.jobs;
    if opts.resume && spec.file.runs == 0 {
        return Err(invalid(
            &spec.name,
            "resume needs a campaign (runs >= 1): a single search keeps no record of runs",
        ));
    }
    let record = out.join(CAMPAIGN_RUNS_FILE);
    // A record cut before its first line (a kill right after it was created) holds nothing.
    let resumable = opts.resume && record.metadata().is_ok_and(|m| m.len() > 0);
    let mut done = Vec::new();
    if resumable {
        done = read_runs(&record, spec)?;
    }
    clear_out(out)?;
    if spec.file.runs > 0 {
        let io = |source| SweepError::Io {
            path: record.clone(),
            source,
        };
        let fresh = !resumable;
        let mut file = fs::OpenOptions::new()
            .create(true)
            .append(true)
            .truncate(false)
            .open(&record)
            .map_err(io)?;
        if fresh {
            file.set_len(0).map_err(io)?;
            let head = RunsHead {
                fingerprint: campaign_fingerprint(spec),
            };
            let line = serde_json::to_string(&head).expect("serialisable") + "\n";
            file.write_all(line.as_bytes()).map_err(io)?;
        }
        let missing: Vec<u64> = (0..spec.file.runs)
            .filter(|i| !done.iter().any(|d: &CampaignRun| d.run == *i))
            .collect();
        let threads = jobs.unwrap_or_else(rayon::current_num_threads).max(1);
        let new_runs = in_pool(jobs, || -> std::io::Result<Vec<CampaignRun>> {
            let mut all = Vec::new();
            for ids in missing.chunks(4 * threads) {
                let runs = spec.campaign_runs(ids, progress);
                let mut text = String::new();
                for r in &runs {
                    text.push_str(&serde_json::to_string(r).expect("serialisable"));
                    text.push('\n');
                }
                // Synced per chunk: a kill loses at most the chunk in flight.
                file.write_all(text.as_bytes())?;
                file.sync_data()?;
                all.extend(runs);
            }
            Ok(all)
        })?
        .map_err(io)?;
        done.extend(new_runs);
        return write_campaign(spec, out, &done, start.elapsed().as_secs_f64());
    }
    // A search on the base leaves no campaign's record behind either.
    match fs::remove_file(&record) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(source) => {
            return Err(SweepError::Io {
                path: record,
                source,
            })
        }
    }
    let results: Vec<(ControllerMargin, Vec<Evaluation>)> = in_pool(jobs, || {
        spec.choices
            .par_iter()
            .map(|c| spec.search(c, None, progress))
            .collect()
    })?;
    let mut csv = format!("{CSV_HEADER}\n");
    for (_, rows) in &results {
        for line in sorted_rows(rows) {
            csv.push_str(&line);
            csv.push('\n');
        }
    }
    write_out(&out.join("margin.csv"), csv.as_bytes())?;
    let mut summary = summary_of(spec);
    summary.controllers = results.into_iter().map(|(m, _)| m).collect();
    summary.wall_s = start.elapsed().as_secs_f64();
    write_summary(out, &summary)?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interior_points_are_even_and_strictly_inside() {
        assert_eq!(interior(0.0, 4.0, 3, false), vec![1.0, 2.0, 3.0]);
        // Whole numbers: 10/4 = 2.5 rounds to 3 (half away from zero), 5, 7.5 → 8.
        assert_eq!(interior(0.0, 10.0, 3, true), vec![3.0, 5.0, 8.0]);
        // Fewer whole numbers than points: duplicates go, only the inside remains.
        assert_eq!(interior(4.0, 6.0, 3, true), vec![5.0]);
        assert!(interior(4.0, 5.0, 3, true).is_empty());
        // A bracket one ulp wide has no inside left.
        let a = 1.0_f64;
        assert!(interior(a, f64::from_bits(a.to_bits() + 1), 3, false).is_empty());
    }
}
