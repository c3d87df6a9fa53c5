//! # pmabc-py
//!
//! The native half of the Python package `pmabc` (module `pmabc._pmabc`): thin, typed entry
//! points into `pmabc-sim` and `pmabc-core`. Everything user-facing (argument coercion,
//! dicts of numpy arrays, docstrings, the RotorPy adapter, Ray) lives in `python/pmabc/`; this
//! crate only moves numbers across the boundary and releases the GIL while Rust runs.
//!
//! Scenario files and controller settings cross the boundary as TOML or JSON text, so the
//! Rust schema (with its key-path error messages) stays the single source of truth.
#![deny(missing_docs)]

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pmabc_core::control::{
    ControlLaw, Discrete, FlightProbe, Measurement, Pmabc, PmabcSettings, Preset, Ref3, Reference,
    StatusFlags,
};
use pmabc_core::model::{
    plant, ExternalInputs, Mixer, OmegaPhiDef, PlantOptions, VehicleParams, YAccelSign, NX,
};
use pmabc_sim::log::{TraceRecorder, COLUMNS};
use pmabc_sim::margin::{
    run_margin_with, write_campaign, CampaignRun, MarginFile, MarginOptions, MarginSpec,
};
use pmabc_sim::metrics::Metrics;
use pmabc_sim::output::RunSummary;
use pmabc_sim::runner::{run, Observer};
use pmabc_sim::scenario::schema::ControllerKind;
use pmabc_sim::scenario::{
    builtin, builtin_names as sim_builtin_names, load, Overrides, PrintStyle, Scenario,
};
use pmabc_sim::sweep::{run_sweep, SweepFile, SweepOptions, SweepSpec};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::Path;

create_exception!(
    _pmabc,
    ScenarioError,
    PyValueError,
    "A scenario (or sweep) was rejected: the message names the key path, the value and what is allowed."
);

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The CSV columns of a run's time series, in order.
#[pyfunction]
fn columns() -> Vec<&'static str> {
    COLUMNS.to_vec()
}

/// The names of the built-in scenarios (`S0` …).
#[pyfunction]
fn builtin_names() -> Vec<&'static str> {
    sim_builtin_names().collect()
}

/// The TOML text of a built-in scenario (case-insensitive name), or None.
#[pyfunction]
fn builtin_source(name: &str) -> Option<&'static str> {
    builtin(name).map(|b| b.source)
}

/// Parse TOML text into JSON text (the Python side turns it into a dict).
#[pyfunction]
fn toml_to_json(text: &str) -> PyResult<String> {
    let v: toml::Value = toml::from_str(text).map_err(value_err)?;
    serde_json::to_string(&v).map_err(value_err)
}

/// Turn JSON text (a dict from Python) into TOML text. `null` values are rejected: TOML has
/// none.
#[pyfunction]
fn json_to_toml(text: &str) -> PyResult<String> {
    let v: serde_json::Value = serde_json::from_str(text).map_err(value_err)?;
    if !v.is_object() {
        return Err(PyValueError::new_err("a scenario must be a table (a dict)"));
    }
    let t: toml::Value = serde_json::from_value(v).map_err(|e| {
        PyValueError::new_err(format!(
            "cannot express the scenario as TOML ({e}); None values are not allowed"
        ))
    })?;
    toml::to_string(&t).map_err(value_err)
}

/// A scenario printed as a complete commented file; `explicit` writes every inherited value.
#[pyfunction]
#[pyo3(signature = (text, origin, explicit = false))]
fn print_scenario(text: &str, origin: &str, explicit: bool) -> PyResult<String> {
    let loaded = load(text, origin, &Overrides::default())
        .map_err(|e| ScenarioError::new_err(e.to_string()))?;
    let style = if explicit {
        PrintStyle::Explicit
    } else {
        PrintStyle::Inherit
    };
    Ok(loaded.scenario.to_commented_toml(style))
}

fn parse_preset(name: &str) -> PyResult<Preset> {
    Preset::from_name(&name.to_ascii_lowercase()).ok_or_else(|| {
        let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
        PyValueError::new_err(format!(
            "unknown preset `{name}` (allowed: {})",
            names.join(", ")
        ))
    })
}

/// Result of `simulate`: the time series as a (columns × rows) array, the summary JSON and
/// the loader's notes.
type SimOut<'py> = (Bound<'py, PyArray2<f64>>, String, Vec<String>);

/// Load, resolve and run a scenario exactly as `pmabc run` does, recording the time series in
/// memory instead of a CSV (same columns, same values). The GIL is released while Rust runs.
///
/// Returns a (len(COLUMNS) × rows) array, so that each row is one contiguous column, the
/// summary as JSON text (what `summary.json` holds) and the loader's notes.
#[pyfunction]
#[pyo3(signature = (text, origin, preset = None, dt = None, duration = None, log_every = None, controller = None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    text: &str,
    origin: &str,
    preset: Option<&str>,
    dt: Option<f64>,
    duration: Option<f64>,
    log_every: Option<u64>,
    controller: Option<&str>,
) -> PyResult<SimOut<'py>> {
    let overrides = Overrides {
        preset: preset.map(parse_preset).transpose()?,
        controller: controller
            .map(ControllerKind::parse_selectable)
            .transpose()
            .map_err(PyValueError::new_err)?,
        dt,
        duration,
        log_every,
    };
    let loaded =
        load(text, origin, &overrides).map_err(|e| ScenarioError::new_err(e.to_string()))?;
    let cfg = loaded.config;
    // Release the GIL (pyo3's `detach`, formerly `allow_threads`): other Python threads run
    // while the simulation does.
    let (rows, summary) = py
        .detach(|| -> Result<_, String> {
            let mut rec = TraceRecorder::new(cfg.log_every, cfg.controller_q());
            let mut metrics = Metrics::new(&cfg);
            let result = {
                let mut obs: [&mut dyn Observer; 2] = [&mut rec, &mut metrics];
                run(&cfg, &mut obs).map_err(|e| format!("invalid controller settings: {e}"))?
            };
            let summary = RunSummary::new(&cfg, result, metrics.into_result());
            Ok((rec.trace.rows, summary.to_json().to_string()))
        })
        .map_err(PyValueError::new_err)?;
    let (nc, nr) = (COLUMNS.len(), rows.len());
    let mut data = Vec::with_capacity(nc * nr);
    for c in 0..nc {
        data.extend(rows.iter().map(|r| r[c]));
    }
    let arr = Array2::from_shape_vec((nc, nr), data)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok((arr.into_pyarray(py), summary, loaded.notes))
}

/// The settings of a preset for a vehicle model, as JSON text (the starting point the Python
/// side merges keyword overrides into). `model_json` is a (partial) `VehicleParams` object;
/// missing fields take Table 1's values.
#[pyfunction]
#[pyo3(signature = (preset, model_json = None))]
fn preset_settings(preset: &str, model_json: Option<&str>) -> PyResult<String> {
    let p = parse_preset(preset)?;
    let model: VehicleParams = match model_json {
        Some(j) => serde_json::from_str(j).map_err(|e| value_err(format!("model: {e}")))?,
        None => VehicleParams::table1(),
    };
    serde_json::to_string(&PmabcSettings::preset(p, model)).map_err(value_err)
}

/// A (partial) vehicle as JSON with Table 1's values filled in and validated, as JSON.
#[pyfunction]
fn vehicle_params(params_json: &str) -> PyResult<String> {
    let p: VehicleParams = serde_json::from_str(params_json).map_err(value_err)?;
    p.validate().map_err(value_err)?;
    serde_json::to_string(&p).map_err(value_err)
}

fn ref3(v: &[f64], i: usize) -> Ref3 {
    Ref3 {
        r: v[3 * i],
        rd: v[3 * i + 1],
        rdd: v[3 * i + 2],
    }
}

/// The discrete PMABC controller of `pmabc-core` (`Discrete<Pmabc>`, built with
/// `Pmabc::for_flight`, so oracle settings are refused).
///
/// `update(t, x, reference, has_xy)` first advances the controller state over [t_prev, t]
/// with forward Euler in sub-steps of at most `max_step` seconds, holding the previous
/// measurement and reference (the controller's own ODE under a zero-order hold), then
/// evaluates the law at (t, x) and returns U₁…U₄.
#[pyclass(module = "pmabc._pmabc")]
struct Controller {
    ctl: Discrete<Pmabc>,
    max_step: f64,
    prev: Option<(f64, Measurement, Reference)>,
    last: Measurement,
    flags: StatusFlags,
    sticky: StatusFlags,
    saturated: bool,
    hold: bool,
}

fn reference_from(v: &[f64], has_xy: bool) -> PyResult<Reference> {
    if v.len() != 18 {
        return Err(PyValueError::new_err(
            "reference must have 18 entries (z, phi, theta, psi, x, y; value and 2 derivatives each)",
        ));
    }
    Ok(Reference {
        z: ref3(v, 0),
        phi: ref3(v, 1),
        theta: ref3(v, 2),
        psi: ref3(v, 3),
        xy: has_xy.then(|| [ref3(v, 4), ref3(v, 5)]),
    })
}

fn measurement_from(x: &[f64]) -> PyResult<Measurement> {
    let arr: [f64; NX] = x
        .try_into()
        .map_err(|_| PyValueError::new_err(format!("state must have {NX} entries")))?;
    Ok(Measurement::from_state(arr))
}

// The method docs are the Python docstrings (help(), the pytest doctests), which show them
// verbatim: their units stay `[s]`, which rustdoc reads as links.
#[allow(rustdoc::broken_intra_doc_links)]
#[pymethods]
impl Controller {
    /// Build from full `PmabcSettings` as JSON text; `max_step` [s] bounds the Euler sub-step.
    #[new]
    fn new(settings_json: &str, max_step: f64) -> PyResult<Self> {
        let settings: PmabcSettings =
            serde_json::from_str(settings_json).map_err(|e| value_err(format!("settings: {e}")))?;
        if !(max_step.is_finite() && max_step > 0.0) {
            return Err(PyValueError::new_err(format!(
                "max_step = {max_step} is not allowed (must be finite and > 0)"
            )));
        }
        let law = Pmabc::for_flight(settings).map_err(value_err)?;
        Ok(Self {
            ctl: Discrete::new(law),
            max_step,
            prev: None,
            last: Measurement::default(),
            flags: StatusFlags::NONE,
            sticky: StatusFlags::NONE,
            saturated: false,
            hold: false,
        })
    }

    /// Back to the initial controller state; the next `update` starts a new time base.
    fn reset(&mut self) {
        self.ctl.reset();
        self.prev = None;
        self.last = Measurement::default();
        self.flags = StatusFlags::NONE;
        self.sticky = StatusFlags::NONE;
    }

    /// Tell the law whether the actuators saturate (for adaptation freeze).
    fn set_saturated(&mut self, saturated: bool) {
        self.saturated = saturated;
        self.ctl.set_saturated(saturated);
    }

    /// Ask the law to hold its adaptive estimates (e.g. around a shot) or release them.
    fn set_hold_adaptation(&mut self, hold: bool) {
        self.hold = hold;
        self.ctl.set_hold_adaptation(hold);
    }

    /// One control instant: advance the controller state to `t` [s], evaluate at the state
    /// `x` (12 entries) and the reference (18 entries), return [U₁, U₂, U₃, U₄].
    fn update(
        &mut self,
        t: f64,
        x: Vec<f64>,
        reference: Vec<f64>,
        has_xy: bool,
    ) -> PyResult<[f64; 4]> {
        let meas = measurement_from(&x)?;
        let r = reference_from(&reference, has_xy)?;
        if !t.is_finite() {
            return Err(PyValueError::new_err(format!("t = {t} is not finite")));
        }
        let mut flags = StatusFlags::NONE;
        if let Some((t0, m0, r0)) = self.prev {
            let h = t - t0;
            if h < 0.0 {
                return Err(PyValueError::new_err(format!(
                    "time went backwards (t = {t} after {t0}); call reset() to restart"
                )));
            }
            if h > 0.0 {
                // Round-off in t − t_prev (0.03 − 0.02 = 0.009999999999999998) must not add a
                // sub-step: a relative slack of 1e-9 before rounding up.
                let n = (h / self.max_step * (1.0 - 1e-9)).ceil().max(1.0) as u64;
                let hs = h / n as f64;
                for _ in 0..n {
                    self.ctl.update(hs, &m0, &r0);
                    flags |= self.ctl.status().flags;
                }
            }
        }
        let mut probe = FlightProbe {
            saturated: self.saturated,
            hold_adaptation: self.hold,
        };
        let out = self
            .ctl
            .law()
            .rhs(t, &meas, self.ctl.state(), &r, &mut probe);
        flags |= out.flags;
        self.flags = flags;
        self.sticky |= flags;
        self.prev = Some((t, meas, r));
        self.last = meas;
        Ok(out.cmd.u)
    }

    /// Current estimates (at the last measurement) as JSON text.
    fn estimates(&self) -> String {
        let e = self.ctl.estimates(&self.last);
        serde_json::json!({
            "beta_phi": e.beta_phi,
            "beta_theta": e.beta_theta,
            "beta_psi": e.beta_psi,
            "rho": e.rho,
            "chi": e.chi,
            "d": e.d,
            "beta_z2": e.beta_z2,
            "m_p": e.m_p,
            "mass": e.mass,
            "f": e.f,
            "f_mass": e.f_mass,
        })
        .to_string()
    }

    /// Flags of the last update and of every update since the last reset, by name.
    fn status(&self) -> (Vec<&'static str>, Vec<&'static str>) {
        (self.flags.names().collect(), self.sticky.names().collect())
    }

    /// The controller state vector (length 32, layout of `pmabc_core::control::state`).
    fn state(&self) -> Vec<f64> {
        self.ctl.state().to_vec()
    }

    /// The settings in force, as JSON text.
    fn settings(&self) -> PyResult<String> {
        serde_json::to_string(self.ctl.law().settings()).map_err(value_err)
    }
}

/// The paper's plant, eq. (1)/(3) with erratum E1 corrected (`pmabc_core::model::plant`).
#[pyclass(module = "pmabc._pmabc", frozen)]
struct Plant {
    params: VehicleParams,
    opts: PlantOptions,
    m_p: f64,
    mixer: Mixer,
}

// The method docs are the Python docstrings (help(), the pytest doctests), which show them
// verbatim: their units stay `[s]`, which rustdoc reads as links.
#[allow(rustdoc::broken_intra_doc_links)]
#[pymethods]
impl Plant {
    /// `params_json`: a (partial) `VehicleParams` object; `m_p` [kg] the payload; `y_accel`
    /// `"standard"` or `"paper"`.
    #[new]
    fn new(params_json: &str, m_p: f64, y_accel: &str) -> PyResult<Self> {
        let params: VehicleParams = serde_json::from_str(params_json).map_err(value_err)?;
        params.validate().map_err(value_err)?;
        if !(m_p.is_finite() && m_p >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "m_p = {m_p} is not allowed (must be finite and >= 0)"
            )));
        }
        let y = match y_accel {
            "standard" => YAccelSign::Standard,
            "paper" => YAccelSign::Paper,
            other => {
                return Err(PyValueError::new_err(format!(
                    "y_accel = {other:?} is not allowed (must be \"standard\" or \"paper\")"
                )))
            }
        };
        Ok(Self {
            params,
            opts: PlantOptions { y_accel: y },
            m_p,
            mixer: Mixer::new(&params, OmegaPhiDef::NetSpinPlusZ),
        })
    }

    /// Ẋ = f(X, U) for the 12 states; `ext` = [ρ_φ, ρ_θ, ρ_ψ, d_φ, d_θ, F_x, F_y, F_z, τ_x,
    /// τ_y, τ_z]; `omega_phi` [rad/s] defaults to the simulator's rule, Ω_Φ from (U₁, U₄) with
    /// saturated rotors (spec §1.5 gap 4, `OmegaPhiEval::FromU1U4`).
    #[pyo3(signature = (x, u, ext, omega_phi = None))]
    fn derivative(
        &self,
        x: Vec<f64>,
        u: [f64; 4],
        ext: [f64; 11],
        omega_phi: Option<f64>,
    ) -> PyResult<Vec<f64>> {
        let m = measurement_from(&x)?;
        let ext = ExternalInputs {
            rho: [ext[0], ext[1], ext[2]],
            recoil: [ext[3], ext[4]],
            force: [ext[5], ext[6], ext[7]],
            torque: [ext[8], ext[9], ext[10]],
        };
        let om = omega_phi.unwrap_or_else(|| self.mixer.omega_phi_from_u1u4(u[0], u[3]));
        let d = plant::derivative(
            &self.params.coeffs(),
            &self.params,
            &self.opts,
            self.params.m_o + self.m_p,
            &m.x,
            &u,
            om,
            &ext,
        );
        Ok(d.to_vec())
    }

    /// Ω_Φ [rad/s] that `derivative` uses for U by default: from (U₁, U₄) as the simulator
    /// and the controllers evaluate it (spec §1.5 gap 4); U₂, U₃ enter Ω_Φ only at second
    /// order and are not read.
    fn omega_phi(&self, u: [f64; 4]) -> f64 {
        self.mixer.omega_phi_from_u1u4(u[0], u[3])
    }

    /// The vehicle parameters, as JSON text.
    fn params(&self) -> PyResult<String> {
        serde_json::to_string(&self.params).map_err(value_err)
    }

    /// Total mass m_o + m_p [kg].
    fn mass(&self) -> f64 {
        self.params.m_o + self.m_p
    }
}

fn sweep_err(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

/// Load a sweep (`pmabc_sim::sweep::SweepSpec::from_toml`; `origin` is its path, against
/// which a relative `base` resolves). Returns (name, runs, the `runs.csv` header, the base
/// scenario as TOML text), so that workers elsewhere can rebuild the same sweep with
/// [`sweep_rows`] without the base file.
#[pyfunction]
fn sweep_load(text: &str, origin: &str) -> PyResult<(String, u64, String, String)> {
    let spec = SweepSpec::from_toml(text, origin).map_err(sweep_err)?;
    let base = toml::to_string(&spec.base).map_err(value_err)?;
    Ok((spec.name.clone(), spec.runs(), spec.csv_header(), base))
}

/// The `runs.csv` rows of the given run ids (`SweepSpec::run_rows`), each deterministic in
/// (seed, id), for the sweep `text` over the base scenario `base_toml` (from [`sweep_load`]).
/// The GIL is released while the runs execute.
#[pyfunction]
fn sweep_rows(
    py: Python<'_>,
    text: &str,
    origin: &str,
    base_toml: &str,
    ids: Vec<u64>,
) -> PyResult<Vec<(u64, String)>> {
    let file = SweepFile::from_toml(text, origin).map_err(sweep_err)?;
    let base = Scenario::from_toml(base_toml).map_err(|e| sweep_err(format!("base: {e}")))?;
    let spec = SweepSpec::new(file, base, origin).map_err(sweep_err)?;
    Ok(py.detach(|| spec.run_rows(&ids)))
}

/// Run a sweep locally into `out_dir` (`runs.csv`, `summary.json`) as `pmabc sweep` does, on
/// `jobs` threads (default every core); returns the summary as JSON text. The GIL is released
/// while the runs execute.
#[pyfunction]
#[pyo3(signature = (text, origin, out_dir, jobs = None, runs = None, resume = false))]
fn sweep_run(
    py: Python<'_>,
    text: &str,
    origin: &str,
    out_dir: &str,
    jobs: Option<usize>,
    runs: Option<u64>,
    resume: bool,
) -> PyResult<String> {
    let spec = SweepSpec::from_toml(text, origin).map_err(sweep_err)?;
    let opts = SweepOptions { jobs, runs, resume };
    let summary = py
        .detach(|| run_sweep(&spec, Path::new(out_dir), &opts, &|_, _| {}))
        .map_err(sweep_err)?;
    serde_json::to_string(&summary).map_err(value_err)
}

/// A margin file's text parsed, with `refine` replacing the file's.
fn margin_file(text: &str, origin: &str, refine: Option<u32>) -> PyResult<MarginFile> {
    let mut file: MarginFile =
        toml::from_str(text).map_err(|e| sweep_err(format!("{origin}: {e}")))?;
    if let Some(k) = refine {
        file.refine = k;
    }
    Ok(file)
}

/// A margin search (`pmabc_sim::margin`) from its text, with `refine` replacing the file's.
fn margin_spec(text: &str, origin: &str, refine: Option<u32>) -> PyResult<MarginSpec> {
    MarginSpec::load(margin_file(text, origin, refine)?, origin).map_err(sweep_err)
}

/// The same over the base scenario `base_toml` (from [`margin_campaign_load`]), as a worker
/// without the base file rebuilds it.
fn margin_spec_over(
    text: &str,
    origin: &str,
    refine: Option<u32>,
    base_toml: &str,
) -> PyResult<MarginSpec> {
    let base = Scenario::from_toml(base_toml).map_err(|e| sweep_err(format!("base: {e}")))?;
    MarginSpec::new(margin_file(text, origin, refine)?, base, origin).map_err(sweep_err)
}

/// Check a margin campaign without flying it; returns (its number of runs, 0 for a search
/// on the base scenario, and the base scenario as TOML text for workers elsewhere).
#[pyfunction]
#[pyo3(signature = (text, origin, refine = None))]
fn margin_campaign_load(text: &str, origin: &str, refine: Option<u32>) -> PyResult<(u64, String)> {
    let spec = margin_spec(text, origin, refine)?;
    let base = toml::to_string(&spec.base).map_err(value_err)?;
    Ok((spec.runs(), base))
}

/// A campaign run as text: (run, its `margins.csv` cells per controller, its flights'
/// `margin.csv` lines).
type RunText = (u64, Vec<String>, Vec<String>);

/// The runs `ids` of a margin campaign (`MarginSpec::campaign_runs`), each as (run, its
/// `margins.csv` cells per controller, its flights' `margin.csv` lines), deterministic in the
/// file and the id. The GIL is released while the flights execute.
#[pyfunction]
#[pyo3(signature = (text, origin, base_toml, ids, refine = None))]
fn margin_campaign_runs(
    py: Python<'_>,
    text: &str,
    origin: &str,
    base_toml: &str,
    ids: Vec<u64>,
    refine: Option<u32>,
) -> PyResult<Vec<RunText>> {
    let spec = margin_spec_over(text, origin, refine, base_toml)?;
    let runs = py.detach(|| spec.campaign_runs(&ids, &|| {}));
    Ok(runs
        .into_iter()
        .map(|r| (r.run, r.margins, r.flights))
        .collect())
}

/// Write a margin campaign's outputs into `out_dir` from all its runs (as
/// [`margin_campaign_runs`] returns them, in any order; `pmabc_sim::margin::write_campaign`);
/// returns the summary as JSON text.
#[pyfunction]
#[pyo3(signature = (text, origin, base_toml, out_dir, runs, wall_s, refine = None))]
fn margin_campaign_write(
    text: &str,
    origin: &str,
    base_toml: &str,
    out_dir: &str,
    runs: Vec<RunText>,
    wall_s: f64,
    refine: Option<u32>,
) -> PyResult<String> {
    let spec = margin_spec_over(text, origin, refine, base_toml)?;
    let runs: Vec<CampaignRun> = runs
        .into_iter()
        .map(|(run, margins, flights)| CampaignRun {
            run,
            margins,
            flights,
        })
        .collect();
    let summary = write_campaign(&spec, Path::new(out_dir), &runs, wall_s).map_err(sweep_err)?;
    serde_json::to_string(&summary).map_err(value_err)
}

/// Check a margin search without flying it; returns (name, the controllers' labels).
#[pyfunction]
#[pyo3(signature = (text, origin, refine = None))]
fn margin_load(text: &str, origin: &str, refine: Option<u32>) -> PyResult<(String, Vec<String>)> {
    let spec = margin_spec(text, origin, refine)?;
    Ok((spec.name.clone(), spec.controllers()))
}

/// Run a margin search into `out_dir` (`margin.csv`, `summary.json`, and a campaign's
/// `margins.csv`) as `pmabc margin` does,
/// on `jobs` threads (default every core); returns the summary as JSON text. The GIL is
/// released while the flights execute.
#[pyfunction]
#[pyo3(signature = (text, origin, out_dir, jobs = None, refine = None, resume = false))]
fn margin_run(
    py: Python<'_>,
    text: &str,
    origin: &str,
    out_dir: &str,
    jobs: Option<usize>,
    refine: Option<u32>,
    resume: bool,
) -> PyResult<String> {
    let spec = margin_spec(text, origin, refine)?;
    let opts = MarginOptions { jobs, resume };
    let summary = py
        .detach(|| run_margin_with(&spec, Path::new(out_dir), &opts, &|| {}))
        .map_err(sweep_err)?;
    serde_json::to_string(&summary).map_err(value_err)
}

/// The native module `pmabc._pmabc`.
#[pymodule]
fn _pmabc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add_function(wrap_pyfunction!(columns, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_names, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_source, m)?)?;
    m.add_function(wrap_pyfunction!(toml_to_json, m)?)?;
    m.add_function(wrap_pyfunction!(json_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(print_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(preset_settings, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle_params, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_load, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_rows, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_run, m)?)?;
    m.add_function(wrap_pyfunction!(margin_load, m)?)?;
    m.add_function(wrap_pyfunction!(margin_run, m)?)?;
    m.add_function(wrap_pyfunction!(margin_campaign_load, m)?)?;
    m.add_function(wrap_pyfunction!(margin_campaign_runs, m)?)?;
    m.add_function(wrap_pyfunction!(margin_campaign_write, m)?)?;
    m.add_class::<Controller>()?;
    m.add_class::<Plant>()?;
    Ok(())
}
