//! Monte Carlo sweeps: N runs around a base scenario with randomised fields, on every core,
//! streamed to disk so that memory stays flat and an interrupted sweep loses nothing.
//!
//! A sweep file names a base scenario (a built-in such as `S1`, or a scenario file relative to
//! the sweep file), the number of runs, a master seed, and distributions over any scenario
//! key path (`events.payload[0].mass`, `controller.model.ix`, `controller.preset`, …):
//!
//! ```toml
//! base = "S1"
//! runs = 1000
//! seed = 42
//! [[param]]
//! key = "disturbances.recoil[0].severity"
//! dist = { kind = "uniform", lo = 0.0, hi = 1.0 }
//! [[param]]
//! key = "controller.model.ix"        # a 5 % inertia error of the controller's model
//! mode = "scale"                      # multiply the base value (also: "set", "add")
//! dist = { kind = "normal", mean = 1.0, std = 0.05 }
//! [[param]]
//! key = "controller.preset"
//! dist = { kind = "choice", values = ["corrected", "practical", "abc"] }
//! ```
//!
//! Run i's parameter k draws from a ChaCha8 stream seeded with
//! splitmix64(splitmix64(seed ⊕ splitmix64(i)) ⊕ FNV-1a(key_k)), so every result depends only on
//! (seed, i): not on the thread count or on the order runs finish in, and not on the other
//! parameters' distributions. The `seed` column of runs.csv is the run's *scenario* seed,
//! [`run_seed`]`(seed, i)` (the wind and sensor streams of the flight), not a sampling seed.
//!
//! A run that stops is flown again at a quarter of its step, to a little past the stop
//! ([`crate::step_check`]); the `step_check` column says what that showed (`step_size`: the
//! stop was the step's, not the controller's; `converged`: the stop is the closed loop's;
//! `inconclusive`; `not_comparable` when the sensors or the Dryden turbulence are drawn per
//! step, i.e. without their `rate_hz`; empty for a completed run), and summary.json counts the verdicts. A stop the step
//! caused would otherwise count against the controller's success rate.
//!
//! With `refine = K` (or `pmabc sweep --refine K`) a run whose check says `step_size` is flown
//! again from the start at a quarter of its step, with its metrics, up to K times (dt/4ᴷ); the
//! row then holds that flight (`refinements` = how many times, `dt_flown` = its step). So a
//! campaign can fly at a coarse `dt` and pay the fine step only for the runs that need it:
//! ```toml
//! refine = 2       # re-fly step_size stops at dt/4, then at dt/16
//! [[fixed]]
//! key = "dt"
//! value = 1e-4
//! ```
//!
//! A new (not `--resume`d) sweep removes the directory's `runs.csv`, `summary.json` and
//! `runs.parquet` before its first run, so no file of an earlier sweep outlives it.

use crate::claims::bounded;
use crate::claims::Outcome;
use crate::config::SimConfig;
use crate::metrics::{Metrics, RunMetrics};
use crate::runner::{run, ExitStatus, Observer};
use crate::scenario::{self, Scenario, MAX_STEPS};
use crate::step_check::{check_step, StepCheck, StepVerdict};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::SQRT_2;
use std::fs::{self, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use toml::Value;

/// A distribution over a scenario field.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Dist {
    /// Uniform on [lo, hi].
    Uniform {
        /// Lower bound.
        lo: f64,
        /// Upper bound (> lo).
        hi: f64,
    },
    /// Normal(mean, std²), optionally truncated to [lo, hi] by rejection.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        std: f64,
        /// Optional lower truncation.
        #[serde(default)]
        lo: Option<f64>,
        /// Optional upper truncation.
        #[serde(default)]
        hi: Option<f64>,
    },
    /// One of the values with equal probability (any TOML value: numbers, strings).
    Choice {
        /// The values (non-empty).
        values: Vec<Value>,
    },
}

/// How a sampled number is applied to the base value.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Replace the value. Default.
    #[default]
    Set,
    /// Multiply the base value (relative errors).
    Scale,
    /// Add to the base value (offsets).
    Add,
}

/// One randomised field.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParamSpec {
    /// Scenario key path, e.g. `events.payload[0].mass`.
    pub key: String,
    /// How the sample is applied (default `set`).
    #[serde(default)]
    pub mode: Mode,
    /// The distribution.
    pub dist: Dist,
}

/// The sweep file.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Sweep name (default: the file stem or "sweep").
    #[serde(default)]
    pub name: Option<String>,
    /// Base scenario: a built-in name or a path relative to the sweep file.
    pub base: String,
    /// Number of runs (default 100).
    #[serde(default = "default_runs")]
    pub runs: u64,
    /// Master seed (default 0).
    #[serde(default)]
    pub seed: u64,
    /// Fixed overrides of the base scenario, applied before sampling (e.g. a finer `dt`).
    #[serde(default)]
    pub fixed: Vec<FixedSpec>,
    /// Randomised fields.
    #[serde(default)]
    pub param: Vec<ParamSpec>,
    /// Step refinements \[1\] (default 0, at most [`MAX_REFINE`]): a run whose stop the step
    /// caused (step check `step_size`) is flown again at a quarter of its step, up to this
    /// many times. Left out of the file's serialised form at 0, so sweeps without it keep
    /// their fingerprint.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub refine: u32,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// Most refinements a sweep may ask for: dt/4⁴ = dt/256, a 256-fold cost for the runs that
/// need all four. Beyond it a stop that keeps moving with the step is no longer a step-size
/// artefact worth chasing but a solution that depends on the step (chattering sign terms),
/// which the `inconclusive` verdict reports.
pub const MAX_REFINE: u32 = 4;

impl SweepFile {
    /// Parse a sweep file's text (`origin` names it in messages).
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, SweepError> {
        toml::from_str(text).map_err(|e| invalid(origin, e.to_string()))
    }

    /// Set the fixed override `key` to `value`, replacing an earlier override of the same key
    /// (a command line's `--dt` over the file's `[[fixed]] key = "dt"`) in its place, so that
    /// setting a key to the value the file already gives leaves the file (and its
    /// [`fingerprint`]) as it was; a new key goes last.
    pub fn set_fixed(&mut self, key: &str, value: Value) {
        match self.fixed.iter().position(|f| f.key == key) {
            Some(first) => {
                self.fixed[first].value = value;
                // Later duplicates would override the value just set.
                let mut n = 0;
                self.fixed.retain(|f| {
                    n += 1;
                    n - 1 == first || f.key != key
                });
            }
            None => self.fixed.push(FixedSpec {
                key: key.to_string(),
                value,
            }),
        }
    }
}

/// One fixed override of the base scenario.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FixedSpec {
    /// Scenario key path.
    pub key: String,
    /// The value (any TOML value).
    pub value: Value,
}

fn default_runs() -> u64 {
    100
}

/// A sweep that could not be loaded or run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The sweep file is invalid.
    #[error("{origin}: {message}")]
    Invalid {
        /// File or `"<string>"`.
        origin: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// An output file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Seg {
    Key(String),
    Index(usize),
}

pub(crate) fn parse_path(key: &str) -> Option<Vec<Seg>> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() {
            return None;
        }
        out.push(Seg::Key(name.to_string()));
        let mut r = rest;
        while !r.is_empty() {
            let close = r.find(']')?;
            if !r.starts_with('[') {
                return None;
            }
            out.push(Seg::Index(r[1..close].parse().ok()?));
            r = &r[close + 1..];
        }
    }
    Some(out)
}

pub(crate) fn get<'a>(v: &'a Value, path: &[Seg]) -> Option<&'a Value> {
    let mut cur = v;
    for s in path {
        cur = match s {
            Seg::Key(k) => cur.as_table()?.get(k)?,
            Seg::Index(i) => cur.as_array()?.get(*i)?,
        };
    }
    Some(cur)
}

/// Set a value, creating missing tables (not array elements) along the way.
pub(crate) fn set(v: &mut Value, path: &[Seg], new: Value) -> Result<(), String> {
    let mut cur = v;
    for (n, s) in path.iter().enumerate() {
        let last = n + 1 == path.len();
        match s {
            Seg::Key(k) => {
                let t = cur
                    .as_table_mut()
                    .ok_or_else(|| format!("'{k}' is not inside a table"))?;
                if last {
                    t.insert(k.clone(), new);
                    return Ok(());
                }
                let next_is_index = matches!(path[n + 1], Seg::Index(_));
                cur = t.entry(k.clone()).or_insert_with(|| {
                    if next_is_index {
                        Value::Array(vec![])
                    } else {
                        Value::Table(Default::default())
                    }
                });
            }
            Seg::Index(i) => {
                let a = cur
                    .as_array_mut()
                    .ok_or("indexing something that is not an array")?;
                let len = a.len();
                let e = a.get_mut(*i).ok_or_else(|| {
                    format!("index {i} out of range (the base has {len} elements)")
                })?;
                if last {
                    *e = new;
                    return Ok(());
                }
                cur = e;
            }
        }
    }
    Ok(())
}

/// splitmix64 (Steele, Lea & Flood 2014): a bijective 64-bit mixer, used to derive run i's
/// seed from (seed, i) so that neighbouring runs get unrelated streams.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of run `i` of a sweep with master seed `seed`: 63 bits, so that it fits a TOML
/// integer (i64) as the run's scenario `seed`.
pub fn run_seed(seed: u64, i: u64) -> u64 {
    splitmix64(seed ^ splitmix64(i)) >> 1
}

#[derive(Clone, Debug)]
pub(crate) struct Param {
    pub(crate) spec: ParamSpec,
    pub(crate) path: Vec<Seg>,
    pub(crate) base: Option<f64>,
}

/// The columns of `runs.csv` after the run id, seed and sampled keys: how the run ended.
const STATUS_COLUMNS: [&str; 6] = [
    "status",
    "t_end",
    "bounded",
    "step_check",
    "refinements",
    "dt_flown",
];

/// The whole-run metric columns, before the per-event ones.
const RUN_METRIC_COLUMNS: [&str; 10] = [
    "max_abs_phi",
    "max_abs_theta",
    "max_abs_ez",
    "min_u1",
    "max_u1",
    "rms_phi",
    "rms_theta",
    "rms_psi",
    "params_converged",
    "param_error",
];

/// The metric columns after the per-event ones.
const TAIL_COLUMNS: [&str; 7] = [
    "max_f_phi",
    "max_f_theta",
    "max_f_psi",
    "max_f_mass",
    "rho_rms",
    "max_abs_ex",
    "max_abs_ey",
];

/// A loaded, validated sweep.
#[derive(Clone, Debug)]
pub struct SweepSpec {
    /// Name.
    pub name: String,
    /// The sweep file as parsed.
    pub file: SweepFile,
    /// The base scenario.
    pub base: Scenario,
    sparse: Value,
    params: Vec<Param>,
    n_mass: usize,
    n_recoil: usize,
}

pub(crate) fn invalid(origin: &str, message: impl Into<String>) -> SweepError {
    SweepError::Invalid {
        origin: origin.to_string(),
        message: message.into(),
    }
}

/// [`crate::output::write_atomic`] for a sweep's or a search's outputs: its failure is an
/// output error ([`SweepError::Io`]: the CLI's exit code 1), not an invalid input.
pub(crate) fn write_out(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    crate::output::write_atomic(path, bytes).map_err(|e| match e {
        crate::output::OutputError::Io { path, source } => SweepError::Io { path, source },
        other => invalid(&path.to_string_lossy(), other.to_string()),
    })
}

/// A file's `refine` must be at most [`MAX_REFINE`].
pub(crate) fn check_refine(refine: u32, origin: &str) -> Result<(), SweepError> {
    if refine > MAX_REFINE {
        return Err(invalid(
            origin,
            format!(
                "refine = {refine} is not allowed (must be 0..={MAX_REFINE}: dt/4^{MAX_REFINE} at most)"
            ),
        ));
    }
    Ok(())
}

/// The base scenario a sweep (or a margin search) names: a built-in such as `S1`, or a
/// scenario file relative to the file `origin`.
pub(crate) fn load_base(base: &str, origin: &str) -> Result<Scenario, SweepError> {
    if let Some(b) = scenario::builtin(base) {
        return Ok(b.scenario());
    }
    let dir = Path::new(origin).parent().unwrap_or(Path::new("."));
    let p = dir.join(base);
    let t = fs::read_to_string(&p).map_err(|e| {
        invalid(
            origin,
            format!(
                "base = {base:?}: not a built-in scenario and not readable as {}: {e}",
                p.display()
            ),
        )
    })?;
    Scenario::from_toml(&t).map_err(|e| invalid(origin, format!("base = {base:?}: {e}")))
}

/// The base scenario with a file's `[[fixed]]` overrides: as a sparse TOML tree (the keys the
/// runs then set go into it) and as the scenario it parses to.
pub(crate) fn apply_fixed(
    base: &Scenario,
    fixed: &[FixedSpec],
    origin: &str,
) -> Result<(Value, Scenario), SweepError> {
    let mut sparse =
        Value::try_from(base).map_err(|e| invalid(origin, format!("base scenario: {e}")))?;
    for (n, f) in fixed.iter().enumerate() {
        let key = format!("fixed[{n}] (key = {:?})", f.key);
        let path = parse_path(&f.key)
            .ok_or_else(|| invalid(origin, format!("{key}: not a key path like a.b[0].c")))?;
        set(&mut sparse, &path, f.value.clone())
            .map_err(|e| invalid(origin, format!("{key}: {e}")))?;
    }
    let base: Scenario = sparse
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| invalid(origin, format!("fixed overrides: {e}")))?;
    Ok((sparse, base))
}

/// The randomised fields of a file (a sweep's, or a margin campaign's) checked against the
/// base scenario's explicit form: each key once, a path, a valid distribution, and a numeric
/// base value where `mode` needs one.
pub(crate) fn build_params(
    param: &[ParamSpec],
    explicit: &Value,
    origin: &str,
) -> Result<Vec<Param>, SweepError> {
    let mut params = Vec::new();
    let mut keys = std::collections::BTreeSet::new();
    for (n, p) in param.iter().enumerate() {
        let key = format!("param[{n}] (key = {:?})", p.key);
        if !keys.insert(p.key.as_str()) {
            return Err(invalid(origin, format!("{key}: the key is sampled twice (two columns of one name, and only the last would apply)")));
        }
        if p.key == "seed" {
            return Err(invalid(origin, format!("{key}: a run's seed is derived from the sweep's `seed` and the run id, it cannot be sampled")));
        }
        let path = parse_path(&p.key)
            .ok_or_else(|| invalid(origin, format!("{key}: not a key path like a.b[0].c")))?;
        match &p.dist {
            Dist::Uniform { lo, hi } => {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(invalid(
                        origin,
                        format!(
                            "{key}: dist uniform needs finite lo < hi, got lo = {lo}, hi = {hi}"
                        ),
                    ));
                }
            }
            Dist::Normal { mean, std, lo, hi } => {
                if !(mean.is_finite() && std.is_finite() && *std > 0.0) {
                    return Err(invalid(origin, format!("{key}: dist normal needs a finite mean and std > 0, got mean = {mean}, std = {std}")));
                }
                for (name, b) in [("lo", lo), ("hi", hi)] {
                    if let Some(b) = b {
                        if b.is_nan() {
                            return Err(invalid(
                                origin,
                                format!(
                                    "{key}: dist normal truncation {name} = NaN is not a bound"
                                ),
                            ));
                        }
                    }
                }
                if let (Some(l), Some(h)) = (lo, hi) {
                    if l >= h {
                        return Err(invalid(
                            origin,
                            format!("{key}: dist normal truncation needs lo < hi, got {l} >= {h}"),
                        ));
                    }
                }
                // The draw is by rejection (exact), with a clamp after 1000 misses; a
                // truncation that keeps < 5 % of the mass would end on the clamp too often
                // (P(1000 misses) > 1e-22 from there on) and pile samples on a bound.
                let cdf = |x: f64| 0.5 * (1.0 + libm::erf((x - mean) / (std * SQRT_2)));
                let kept = cdf(hi.unwrap_or(f64::INFINITY)) - cdf(lo.unwrap_or(f64::NEG_INFINITY));
                if kept.is_nan() || kept < 0.05 {
                    return Err(invalid(
                        origin,
                        format!("{key}: dist normal truncation to [{}, {}] keeps {:.3} % of N({mean}, {std}²); at least 5 % is needed (widen the bounds or move the mean)", lo.unwrap_or(f64::NEG_INFINITY), hi.unwrap_or(f64::INFINITY), 100.0 * kept),
                    ));
                }
            }
            Dist::Choice { values } => {
                if values.is_empty() {
                    return Err(invalid(
                        origin,
                        format!("{key}: dist choice needs at least one value"),
                    ));
                }
                if p.mode != Mode::Set {
                    return Err(invalid(
                        origin,
                        format!("{key}: mode must be \"set\" for a choice"),
                    ));
                }
            }
        }
        let base_val = get(explicit, &path)
            .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)));
        if p.mode != Mode::Set && base_val.is_none() {
            return Err(invalid(origin, format!("{key}: mode {:?} needs a numeric base value, and the base scenario has none at this key", p.mode)));
        }
        params.push(Param {
            spec: p.clone(),
            path,
            base: base_val,
        });
    }
    Ok(params)
}

/// Run `i`'s values of `params` under the master `seed` (see [`SweepSpec::sample`]).
pub(crate) fn sample_params(params: &[Param], seed: u64, i: u64) -> Vec<Value> {
    let run = splitmix64(seed ^ splitmix64(i));
    params
        .iter()
        .map(|p| {
            let mut rng = ChaCha8Rng::seed_from_u64(splitmix64(run ^ fnv1a(&p.spec.key)));
            let x = match &p.spec.dist {
                Dist::Uniform { lo, hi } => lo + (hi - lo) * rng.random::<f64>(),
                Dist::Normal { mean, std, lo, hi } => {
                    let n = Normal::new(*mean, *std).expect("validated");
                    // Rejection keeps the truncated normal exact; give up after 1000 draws
                    // (only for truncations far in the tails) and clamp.
                    let mut v = n.sample(&mut rng);
                    let mut tries = 0;
                    while (lo.is_some_and(|l| v < l) || hi.is_some_and(|h| v > h)) && tries < 1000 {
                        v = n.sample(&mut rng);
                        tries += 1;
                    }
                    v.clamp(lo.unwrap_or(f64::NEG_INFINITY), hi.unwrap_or(f64::INFINITY))
                }
                Dist::Choice { values } => {
                    let k = rng.random_range(0..values.len());
                    return values[k].clone();
                }
            };
            let v = match p.spec.mode {
                Mode::Set => x,
                Mode::Scale => p.base.unwrap_or(0.0) * x,
                Mode::Add => p.base.unwrap_or(0.0) + x,
            };
            Value::Float(v)
        })
        .collect()
}

/// Write run `i`'s sampled `values` of `params` and its seed (derived from the master `seed`
/// and `i`, [`run_seed`]) into a scenario tree.
pub(crate) fn set_run(
    tree: &mut Value,
    params: &[Param],
    values: &[Value],
    seed: u64,
    i: u64,
) -> Result<(), String> {
    for (p, v) in params.iter().zip(values) {
        set(tree, &p.path, v.clone()).map_err(|e| format!("{}: {e}", p.spec.key))?;
    }
    if let Some(t) = tree.as_table_mut() {
        t.insert("seed".into(), Value::Integer(run_seed(seed, i) as i64));
    }
    Ok(())
}

impl SweepSpec {
    /// Load a sweep from its text; `origin` is the file path (used for messages and to resolve
    /// a relative base scenario path) or `"<string>"`.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, SweepError> {
        Self::load(SweepFile::from_toml(text, origin)?, origin)
    }

    /// Build from a parsed sweep file (e.g. one whose fields a command line overrode),
    /// resolving its base scenario as [`SweepSpec::from_toml`] does.
    pub fn load(file: SweepFile, origin: &str) -> Result<Self, SweepError> {
        let base = load_base(&file.base, origin)?;
        Self::new(file, base, origin)
    }

    /// Build from a parsed sweep file and a base scenario.
    pub fn new(file: SweepFile, base: Scenario, origin: &str) -> Result<Self, SweepError> {
        if file.runs == 0 {
            return Err(invalid(origin, "runs = 0 is not allowed (must be >= 1)"));
        }
        check_refine(file.refine, origin)?;
        let (sparse, base) = apply_fixed(&base, &file.fixed, origin)?;
        let explicit = Value::try_from(base.explicit())
            .map_err(|e| invalid(origin, format!("base scenario: {e}")))?;
        let params = build_params(&file.param, &explicit, origin)?;
        let name = file.name.clone().unwrap_or_else(|| {
            Path::new(origin)
                .file_stem()
                .and_then(|s| s.to_str())
                .filter(|s| !s.starts_with('<'))
                .unwrap_or("sweep")
                .to_string()
        });
        let mut spec = Self {
            name,
            n_mass: 0,
            n_recoil: 0,
            file,
            base,
            sparse,
            params,
        };
        // Every key must exist and the samples must be able to give a valid scenario: a typo
        // makes every run invalid, so it fails here before any run starts. One unlucky draw
        // does not: the first of the first 16 runs that resolves is the check (any other
        // invalid sample becomes an `invalid` row, whatever its run id). (The base alone need
        // not be valid: a fixed `duration` may only become consistent once the event times
        // are sampled.) The event counts, which fix the CSV columns, are those of that run;
        // sampling never changes them.
        let probe = spec.file.runs.clamp(1, 16);
        let cfg0 = (0..probe)
            .find_map(|i| spec.config(i).ok())
            .ok_or_else(|| {
                let m = spec.config(0).err().unwrap_or_default();
                invalid(
                    origin,
                    format!("the first {probe} runs are all invalid; run 0: {m}"),
                )
            })?;
        // Only a stopped RK4 run has a step check, so with a fixed adaptive integrator
        // `refine` could never fly a run again (unless the integrator itself is sampled).
        let integrator_sampled = spec
            .params
            .iter()
            .any(|p| p.spec.key.starts_with("integrator"));
        if spec.file.refine > 0
            && !integrator_sampled
            && !matches!(cfg0.integrator, crate::config::IntegratorConfig::Rk4)
        {
            return Err(invalid(
                origin,
                format!(
                    "refine = {} is not allowed with integrator = dopri5: its step is \
                     error-controlled, its runs have no step check, and none would be flown \
                     again (drop refine, or fly rk4)",
                    spec.file.refine
                ),
            ));
        }
        spec.n_mass = cfg0.disturbances.payload.len();
        spec.n_recoil = cfg0.disturbances.recoil.len();
        Ok(spec)
    }

    /// Number of runs.
    pub fn runs(&self) -> u64 {
        self.file.runs
    }

    /// The sampled values of run `i`, in parameter order.
    ///
    /// Each parameter draws from its own stream, seeded by (seed, i, its key): changing,
    /// adding or removing one parameter's distribution leaves every other parameter's values
    /// of every run as they were, so two sweeps that differ in one factor are paired run by
    /// run (common random numbers).
    pub fn sample(&self, i: u64) -> Vec<Value> {
        sample_params(&self.params, self.file.seed, i)
    }

    /// The resolved configuration of run `i`, and its sampled values.
    pub fn config(&self, i: u64) -> Result<SimConfig, String> {
        self.config_with(&self.sample(i), i)
    }

    fn config_with(&self, values: &[Value], i: u64) -> Result<SimConfig, String> {
        let mut tree = self.sparse.clone();
        set_run(&mut tree, &self.params, values, self.file.seed, i)?;
        let s: Scenario = tree
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string())?;
        let mut cfg = s.resolve().map_err(|e| e.to_string())?;
        cfg.name = format!("{}#{i}", self.name);
        Ok(cfg)
    }

    /// The header of `runs.csv`.
    pub fn csv_header(&self) -> String {
        let mut h = vec!["run".to_string(), "seed".to_string()];
        h.extend(self.params.iter().map(|p| p.spec.key.clone()));
        h.extend(STATUS_COLUMNS.map(String::from));
        h.extend(RUN_METRIC_COLUMNS.map(String::from));
        for k in 0..self.n_mass {
            h.extend([
                format!("t90_{k}"),
                format!("overshoot_{k}"),
                format!("max_abs_ez_{k}"),
            ]);
        }
        for k in 0..self.n_recoil {
            h.extend([format!("recoil_peak_{k}"), format!("recoil_settle_{k}")]);
        }
        h.extend(TAIL_COLUMNS.map(String::from));
        h.join(",")
    }

    /// The `runs.csv` line (without newline) of run `i`: deterministic in (seed, i).
    pub fn run_row(&self, i: u64) -> String {
        let values = self.sample(i);
        let mut f: Vec<String> = vec![i.to_string(), run_seed(self.file.seed, i).to_string()];
        f.extend(values.iter().map(csv_value));
        match self.config_with(&values, i) {
            Err(_) => {
                // A sample that makes the scenario invalid (e.g. a drop drawn before the
                // pick-up) is a run too: status "invalid", metric columns empty.
                // `SweepSpec::config(i)` gives the reason.
                f.push("invalid".into());
                let n = self.csv_header().split(',').count();
                while f.len() < n {
                    f.push(String::new());
                }
            }
            Ok(cfg) => {
                let fl = fly(&cfg, self.file.refine);
                let o = &fl.outcome;
                f.push(o.status.kind().to_string());
                f.push(fmt(o.metrics.t_end));
                f.push((bounded(o) as u8).to_string());
                f.push(fl.check.map_or("", |c| c.verdict.name()).to_string());
                f.push(fl.refinements.to_string());
                f.push(fmt(fl.dt));
                f.extend(metric_fields(&o.metrics, self.n_mass, self.n_recoil));
            }
        }
        f.join(",")
    }

    /// Rows for a set of run ids (for distributed execution, e.g. as Ray tasks).
    pub fn run_rows(&self, ids: &[u64]) -> Vec<(u64, String)> {
        ids.iter().map(|&i| (i, self.run_row(i))).collect()
    }
}

/// One run as a sweep flies it: the flight whose metrics its row holds.
#[derive(Clone, Debug)]
pub struct Flight {
    /// Exit status and metrics of that flight.
    pub outcome: Outcome,
    /// Its step check (`None` when it completed, or flew with the adaptive integrator).
    pub check: Option<StepCheck>,
    /// How many times the run was flown again at a quarter of its step.
    pub refinements: u32,
    /// The step of that flight \[s\].
    pub dt: f64,
}

/// Fly `cfg` with its metrics; while the flight stops and its step check says
/// [`StepVerdict::StepSize`], fly it again from the start at the check's step (dt/4), at most
/// `refine` times. Every other verdict ends it: `converged` (the stop is the closed loop's,
/// a finer step would only find it again), `inconclusive` and `not_comparable` (a finer step
/// is not shown to help, or is another system).
///
/// The check's own flight (to a little past the stop, without observers) is not reused as the
/// refined flight: that one must carry the metrics from t = 0, and for the stops this is for
/// (within milliseconds of the start) the check costs a few steps.
///
/// A refined flight obeys the scenario's limit of [`MAX_STEPS`] steps like any flight (a guard
/// against runs of days: four refinements multiply the steps by 256): a run whose next
/// refinement would take more stays as it is, with its `step_size` verdict.
pub fn fly(cfg: &SimConfig, refine: u32) -> Flight {
    let mut c = cfg.clone();
    let mut refinements = 0;
    loop {
        let outcome = run_metrics(&c);
        let check = check_step(&c, &outcome.status);
        let again = refinements < refine
            && check.as_ref().is_some_and(|k| {
                k.verdict == StepVerdict::StepSize && c.duration / k.dt() <= MAX_STEPS
            });
        if !again {
            return Flight {
                outcome,
                check,
                refinements,
                dt: c.dt,
            };
        }
        c.dt = check.expect("checked above").dt();
        refinements += 1;
    }
}

fn run_metrics(cfg: &SimConfig) -> Outcome {
    let mut m = Metrics::new(cfg);
    let status = {
        let mut o: [&mut dyn Observer; 1] = [&mut m];
        match run(cfg, &mut o) {
            Ok(r) => r.status,
            Err(_) => ExitStatus::IntegratorFailure { t: 0.0 },
        }
    };
    Outcome {
        status,
        metrics: m.into_result(),
    }
}

fn fmt(x: f64) -> String {
    format!("{x}")
}

pub(crate) fn csv_value(v: &Value) -> String {
    match v {
        Value::Float(x) => fmt(*x),
        Value::Integer(i) => i.to_string(),
        Value::String(s) => s.replace([',', '\n', '"'], "_"),
        other => other.to_string().replace([',', '\n', '"'], "_"),
    }
}

fn opt(x: Option<f64>) -> String {
    x.map(fmt).unwrap_or_default()
}

/// The per-run metric columns. A metric whose window or event the run never reached (it
/// stopped early, or the window lies beyond its duration: [`crate::metrics::Reached`]) is an
/// empty cell, not 0, so a short or failed run never looks perfect (as `t90` and `settle`
/// already were).
fn metric_fields(m: &RunMetrics, n_mass: usize, n_recoil: usize) -> Vec<String> {
    let b = &m.bounded;
    let r = &m.reached;
    let when = |reached: bool, x: f64| if reached { fmt(x) } else { String::new() };
    let mut f: Vec<String> = [
        b.max_abs_phi,
        b.max_abs_theta,
        b.max_abs_ez,
        b.min_u1,
        b.max_u1,
    ]
    .iter()
    .map(|x| fmt(*x))
    .collect();
    for i in 0..3 {
        f.push(when(r.m2, m.rms_att[i]));
    }
    f.push(if r.m3 {
        m.params_converged.to_string()
    } else {
        String::new()
    });
    f.push(when(r.m4, m.param_error));
    for k in 0..n_mass {
        match m.mass_events.get(k) {
            Some(e) => {
                let ok = r.mass.get(k).copied().unwrap_or(false);
                f.extend([opt(e.t90), when(ok, e.overshoot), when(ok, e.max_abs_ez)])
            }
            None => f.extend([String::new(), String::new(), String::new()]),
        }
    }
    for k in 0..n_recoil {
        match m.recoil_events.get(k) {
            Some(e) => {
                let ok = r.recoil.get(k).copied().unwrap_or(false);
                f.extend([when(ok, e.peak_phi.max(e.peak_theta)), opt(e.settle)])
            }
            None => f.extend([String::new(), String::new()]),
        }
    }
    f.extend(
        [m.max_f[0], m.max_f[1], m.max_f[2], m.max_f_mass]
            .iter()
            .map(|x| fmt(*x)),
    );
    f.push(when(r.m9, m.rho_rms));
    let exy = m.max_abs_exy;
    f.push(opt(exy.map(|e| e[0])));
    f.push(opt(exy.map(|e| e[1])));
    f
}

/// Options of a sweep run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SweepOptions {
    /// Worker threads (default: every core).
    pub jobs: Option<usize>,
    /// Override the file's number of runs.
    pub runs: Option<u64>,
    /// Keep the finished runs of an earlier, interrupted sweep in the same directory and run
    /// only the missing ones.
    pub resume: bool,
}

/// What a sweep returns (also written as `summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepSummary {
    /// Sweep name.
    pub name: String,
    /// Runs requested.
    pub runs: u64,
    /// Runs already present when resuming.
    pub resumed: u64,
    /// Runs executed now.
    pub executed: u64,
    /// Runs per exit-status kind.
    pub status: std::collections::BTreeMap<String, u64>,
    /// Stopped runs per verdict of their check at a quarter of the step
    /// ([`crate::step_check`]): `step_size` runs stopped because of the step, not the
    /// controller; fly the sweep at a smaller `dt` before reading them as failures.
    pub step_check: std::collections::BTreeMap<String, u64>,
    /// Runs flown again at a finer step (`refine`), by number of refinements (1 = dt/4, …).
    pub refined: std::collections::BTreeMap<u32, u64>,
    /// Fraction of the sweep's runs 0..runs (each counted once) that completed and stayed
    /// bounded (spec §5 M1); an `invalid` sample counts as a failure.
    pub success_rate: f64,
    /// Percentiles (p5, p50, p95, max) of the main metrics: nearest rank, the sorted value at
    /// round(p·(n − 1)), over the runs with status `ok` whose cell is not empty (so `t90_0`
    /// only over the runs whose mass estimate reached 90 %: compare its n with `status`).
    pub percentiles: std::collections::BTreeMap<String, [f64; 4]>,
    /// Wall time of this invocation \[s\].
    pub wall_s: f64,
}

/// 64-bit FNV-1a of a string (stream keys and fingerprints; not a security measure).
fn fnv1a(text: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// What identifies a sweep's rows: the sweep file (all but its run count, which `--runs`
/// may change between a run and its resume) and the base scenario, as JSON, hashed with
/// 64-bit FNV-1a (a fingerprint, not a security measure).
pub fn fingerprint(spec: &SweepSpec) -> String {
    let mut file = spec.file.clone();
    file.runs = 0;
    fingerprint_of(&file, &spec.base)
}

/// `f` on a pool of `jobs` threads (default: the global pool, every core); a pool that cannot
/// be built is an invalid `--jobs`.
pub(crate) fn in_pool<R: Send>(
    jobs: Option<usize>,
    f: impl FnOnce() -> R + Send,
) -> Result<R, SweepError> {
    Ok(match jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(j.max(1))
            .build()
            .map_err(|e| invalid("--jobs", e.to_string()))?
            .install(f),
        None => f(),
    })
}

/// FNV-1a (64 bits, hex) of a file (its `runs` already cleared by the caller) and its base
/// scenario, as JSON: what a sweep's or a margin campaign's results depend on.
pub(crate) fn fingerprint_of(file: &impl Serialize, base: &Scenario) -> String {
    let text = format!(
        "{}\n{}",
        serde_json::to_string(file).expect("serialisable"),
        serde_json::to_string(base).expect("serialisable")
    );
    format!("{:016x}", fnv1a(&text))
}

/// Name of the file beside `runs.csv` that holds the sweep's [`fingerprint`].
pub const FINGERPRINT_FILE: &str = "sweep.fingerprint";

/// Why a `runs.csv` with header `old` cannot be resumed by a sweep writing `new`: an earlier
/// version of pmabc (its columns are a subset of this version's, and only columns every sweep
/// writes are missing) or another sweep (other sampled keys or event counts).
fn header_mismatch(old: &str, new: &str) -> String {
    let old: Vec<&str> = old.split(',').collect();
    let new: Vec<&str> = new.split(',').collect();
    let missing: Vec<&str> = new.iter().filter(|c| !old.contains(c)).copied().collect();
    let extra = old.iter().any(|c| !new.contains(c));
    // A header lacking a column that only some sweeps write (a sampled key, a per-event
    // metric) is another sweep's (e.g. one sampling a key fewer), not an earlier version's.
    let every_sweeps = |c: &&str| {
        [&STATUS_COLUMNS[..], &RUN_METRIC_COLUMNS, &TAIL_COLUMNS]
            .iter()
            .any(|cols| cols.contains(c))
    };
    let sweeps_own = !missing.iter().all(every_sweeps);
    if !extra && !sweeps_own && !missing.is_empty() {
        format!(
            "it was written by an earlier version of pmabc: its header lacks the column(s) {} \
             that this version writes, so its rows cannot be completed consistently (run the \
             sweep again without --resume, into another --out or after deleting it)",
            missing.join(", ")
        )
    } else {
        "its header differs from this sweep's: it belongs to another sweep (use another --out, or delete it)".into()
    }
}

fn read_done(
    path: &Path,
    header: &str,
) -> Result<(std::collections::BTreeSet<u64>, u64), SweepError> {
    let io = |source| SweepError::Io {
        path: path.to_path_buf(),
        source,
    };
    let f = match fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((Default::default(), 0)),
        Err(e) => return Err(io(e)),
    };
    let mut done = std::collections::BTreeSet::new();
    let mut good_len = 0u64;
    let mut r = BufReader::new(f);
    let mut line = String::new();
    let mut first = true;
    loop {
        line.clear();
        let n = r.read_line(&mut line).map_err(io)?;
        if n == 0 || !line.ends_with('\n') {
            break; // EOF, or a row cut short by a kill: dropped (and truncated below)
        }
        if first {
            if line.trim_end() != header {
                return Err(SweepError::Invalid {
                    origin: path.display().to_string(),
                    message: header_mismatch(line.trim_end(), header),
                });
            }
            first = false;
        } else if let Some(id) = line.split(',').next().and_then(|s| s.parse::<u64>().ok()) {
            done.insert(id);
        }
        good_len += n as u64;
    }
    Ok((done, good_len))
}

/// Run a sweep into `out`: `runs.csv` (one row per run, appended as runs finish) and
/// `summary.json`. `progress(done, total)` is called after each run.
pub fn run_sweep(
    spec: &SweepSpec,
    out: &Path,
    opts: &SweepOptions,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<SweepSummary, SweepError> {
    let start = std::time::Instant::now();
    let n = opts.runs.unwrap_or(spec.runs());
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| SweepError::Io { path: p, source }
    };
    fs::create_dir_all(out).map_err(io(out))?;
    let csv = out.join("runs.csv");
    let header = spec.csv_header();
    let id_path = out.join(FINGERPRINT_FILE);
    let id = fingerprint(spec);
    let (done, good_len) = if opts.resume {
        let d = read_done(&csv, &header)?;
        // The header only names the sampled keys; the fingerprint also covers the seed, the
        // distributions and the base scenario. A directory from before fingerprints (none
        // written) is resumed on its header alone.
        match fs::read_to_string(&id_path) {
            Ok(old) if d.1 > 0 && old.trim() != id => {
                return Err(SweepError::Invalid {
                    origin: csv.display().to_string(),
                    message: format!(
                        "it belongs to another sweep: {} holds {}, this sweep is {id}: its seed, distributions, fixed values (--dt), refine or base scenario differ (use another --out, or delete it)",
                        id_path.display(),
                        old.trim()
                    ),
                })
            }
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io(&id_path)(e)),
        }
        d
    } else {
        (Default::default(), 0)
    };
    write_out(&id_path, format!("{id}\n").as_bytes())?;
    if !opts.resume {
        for stale in [
            csv.clone(),
            out.join("summary.json"),
            out.join("runs.parquet"),
        ] {
            match fs::remove_file(&stale) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(io(&stale)(e)),
            }
        }
    }
    let mut file = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&csv)
        .map_err(io(&csv))?;
    if good_len == 0 {
        file.set_len(0).map_err(io(&csv))?;
        writeln!(file, "{header}").map_err(io(&csv))?;
    } else {
        // Drop a partial last row left by a kill.
        file.set_len(good_len).map_err(io(&csv))?;
    }
    let todo: Vec<u64> = (0..n).filter(|i| !done.contains(i)).collect();
    let resumed = n - todo.len() as u64;
    let writer = Mutex::new(file);
    let counter = std::sync::atomic::AtomicU64::new(resumed);
    let work = || {
        todo.par_iter().try_for_each(|&i| {
            let mut row = spec.run_row(i);
            row.push('\n');
            // One write per row: rows never interleave, and a kill can cut at most the row
            // being written, which `--resume` drops.
            writer
                .lock()
                .expect("writer")
                .write_all(row.as_bytes())
                .map_err(io(&csv))?;
            let d = counter.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            progress(d, n);
            Ok::<(), SweepError>(())
        })
    };
    in_pool(opts.jobs, work)??;
    writer
        .lock()
        .expect("writer")
        .sync_all()
        .map_err(io(&csv))?;
    // From the complete CSV (after a resume too), under a temporary name then renamed.
    #[cfg(feature = "parquet")]
    crate::parquet_out::write_runs_parquet(&csv, &out.join("runs.parquet"))
        .map_err(|e| invalid("runs.parquet", e))?;
    let summary = summarize(
        spec,
        &csv,
        n,
        resumed,
        todo.len() as u64,
        start.elapsed().as_secs_f64(),
    )?;
    let json = serde_json::to_vec_pretty(&summary).expect("serialisable");
    write_out(&out.join("summary.json"), &json)?;
    Ok(summary)
}

fn summarize(
    spec: &SweepSpec,
    csv: &Path,
    n: u64,
    resumed: u64,
    executed: u64,
    wall_s: f64,
) -> Result<SweepSummary, SweepError> {
    let text = fs::read_to_string(csv).map_err(|source| SweepError::Io {
        path: csv.to_path_buf(),
        source,
    })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (st, bd) = (col("status").unwrap_or(0), col("bounded").unwrap_or(0));
    let (sc, rf) = (col("step_check"), col("refinements"));
    let mut status = std::collections::BTreeMap::new();
    let mut step_check = std::collections::BTreeMap::new();
    let mut refined = std::collections::BTreeMap::new();
    let mut ok = 0u64;
    let keys = [
        "rms_phi",
        "param_error",
        "max_abs_ez",
        "max_abs_phi",
        "t90_0",
        "max_abs_ez_0",
        "recoil_peak_0",
    ];
    let mut samples: Vec<Vec<f64>> = vec![Vec::new(); keys.len()];
    let mut rows = 0u64;
    // The sweep's runs 0..n, each once: rows of a larger earlier run count (kept by a
    // `--resume --runs` with fewer runs) and repeated ids are not this sweep's.
    let mut seen = std::collections::BTreeSet::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        match f.first().and_then(|s| s.parse::<u64>().ok()) {
            Some(id) if id < n && seen.insert(id) => {}
            _ => continue,
        }
        rows += 1;
        *status
            .entry(f.get(st).unwrap_or(&"").to_string())
            .or_insert(0) += 1;
        if f.get(bd) == Some(&"1") {
            ok += 1;
        }
        if let Some(v) = sc.and_then(|c| f.get(c)).filter(|v| !v.is_empty()) {
            *step_check.entry(v.to_string()).or_insert(0) += 1;
        }
        if let Some(k) = rf
            .and_then(|c| f.get(c))
            .and_then(|v| v.parse::<u32>().ok())
            .filter(|&k| k > 0)
        {
            *refined.entry(k).or_insert(0) += 1;
        }
        if f.get(st) == Some(&"ok") {
            for (k, key) in keys.iter().enumerate() {
                if let Some(v) = col(key)
                    .and_then(|c| f.get(c))
                    .and_then(|s| s.parse::<f64>().ok())
                {
                    samples[k].push(v);
                }
            }
        }
    }
    let mut percentiles = std::collections::BTreeMap::new();
    for (k, key) in keys.iter().enumerate() {
        let v = &mut samples[k];
        if v.is_empty() {
            continue;
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((p * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
        percentiles.insert(key.to_string(), [q(0.05), q(0.5), q(0.95), v[v.len() - 1]]);
    }
    Ok(SweepSummary {
        name: spec.name.clone(),
        runs: n,
        resumed,
        executed,
        status,
        step_check,
        refined,
        success_rate: if rows > 0 {
            ok as f64 / rows as f64
        } else {
            0.0
        },
        percentiles,
        wall_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_paths_parse_and_set() {
        assert_eq!(
            parse_path("a.b[2].c"),
            Some(vec![
                Seg::Key("a".into()),
                Seg::Key("b".into()),
                Seg::Index(2),
                Seg::Key("c".into())
            ])
        );
        assert_eq!(parse_path("a..b"), None);
        let mut v: Value = toml::from_str("x = [{ y = 1.0 }]").unwrap();
        set(&mut v, &parse_path("x[0].y").unwrap(), Value::Float(2.0)).unwrap();
        set(&mut v, &parse_path("new.deep").unwrap(), Value::Float(3.0)).unwrap();
        assert_eq!(
            get(&v, &parse_path("x[0].y").unwrap()),
            Some(&Value::Float(2.0))
        );
        assert_eq!(
            get(&v, &parse_path("new.deep").unwrap()),
            Some(&Value::Float(3.0))
        );
        assert!(set(&mut v, &parse_path("x[5].y").unwrap(), Value::Float(1.0)).is_err());
    }

    #[test]
    fn run_seeds_differ_and_are_stable() {
        assert_ne!(run_seed(0, 0), run_seed(0, 1));
        assert_ne!(run_seed(0, 1), run_seed(1, 0));
        // splitmix64 reference value (Vigna's C implementation, state 0 → first output).
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }
}
