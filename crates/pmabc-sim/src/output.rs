//! Writing a run to a directory: `timeseries.csv` and `summary.json`, each written under a
//! temporary name and renamed when complete, so an interrupted run never leaves a half file
//! under the final name.

use crate::config::{ControllerConfig, SimConfig};
use crate::log::ThreadedCsvLog;
use crate::metrics::{Metrics, RunMetrics};
use crate::runner::{run, ExitStatus, Observer, RunResult};
use crate::step_check::{check_step, StepCheck};
use serde_json::json;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// What went wrong while writing a run.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The controller settings were rejected.
    #[error("invalid controller settings: {0}")]
    Settings(String),
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// The summary of a run (what `summary.json` holds).
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Controller description (`pmabc/corrected`-like).
    pub controller: String,
    /// Why the run ended.
    pub status: ExitStatus,
    /// The runner's result.
    pub result: RunResult,
    /// Metrics of spec §5.
    pub metrics: RunMetrics,
    /// Step \[s\].
    pub dt: f64,
    /// Requested duration \[s\].
    pub duration: f64,
    /// For a stopped fixed-step run: the same flight at a quarter of the step, and whether
    /// the stop was the step's ([`crate::step_check`]).
    pub step_check: Option<StepCheck>,
}

impl RunSummary {
    /// The summary of a run of `cfg`; a stopped run is checked at a quarter of its step
    /// ([`check_step`]), which flies again up to a little past the stop.
    pub fn new(cfg: &SimConfig, result: RunResult, metrics: RunMetrics) -> Self {
        RunSummary {
            scenario: cfg.name.clone(),
            controller: controller_label(cfg),
            status: result.status.clone(),
            step_check: check_step(cfg, &result.status),
            result,
            metrics,
            dt: cfg.dt,
            duration: cfg.duration,
        }
    }

    /// The summary as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        let flags: Vec<&str> = self.result.flags.names().collect();
        json!({
            "scenario": self.scenario,
            "controller": self.controller,
            "status": {
                "kind": self.status.kind(),
                "ok": self.status.is_ok(),
                "message": self.status.to_string(),
                "t": self.status.time(),
                "step_check": self.step_check.as_ref().map(StepCheck::to_json),
            },
            "duration": self.duration,
            "dt": self.dt,
            "steps": self.result.steps,
            "t_end": self.result.t_end,
            "wall_time_s": self.result.wall_s,
            "steps_per_s": if self.result.wall_s > 0.0 { self.result.steps as f64 / self.result.wall_s } else { 0.0 },
            "flags": flags,
            "metrics": self.metrics.to_json(),
        })
    }
}

/// A short description of the controller of a configuration: `pmabc/<preset>` when the
/// switches are exactly a preset's, `pmabc/custom` otherwise, `backstepping`, `pid` or `se3`.
pub fn controller_label(cfg: &SimConfig) -> String {
    match &cfg.controller {
        ControllerConfig::Pmabc(s) => {
            let name = pmabc_core::control::Preset::ALL
                .into_iter()
                .find(|p| p.switches() == s.switches)
                .map_or("custom", |p| p.name());
            format!("pmabc/{name}")
        }
        ControllerConfig::Backstepping(_) => "backstepping".to_string(),
        ControllerConfig::Pid(_) => "pid".to_string(),
        ControllerConfig::Se3(_) => "se3".to_string(),
    }
}

/// Write `bytes` to `path` atomically: a sibling temporary file, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let tmp = tmp_name(path);
    let io = |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut f = fs::File::create(&tmp).map_err(io)?;
    f.write_all(bytes).map_err(io)?;
    f.sync_all().map_err(io)?;
    fs::rename(&tmp, path).map_err(io)
}

fn tmp_name(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".partial");
    path.with_file_name(name)
}

/// Run a configuration and write `dir/timeseries.csv` and `dir/summary.json`.
pub fn run_to_dir(cfg: &SimConfig, dir: &Path) -> Result<RunSummary, OutputError> {
    // Validate before anything is created, so rejected settings leave no trace on disk.
    crate::runner::AnyLaw::build(cfg).map_err(|e| OutputError::Settings(e.to_string()))?;
    fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let csv_path = dir.join("timeseries.csv");
    let tmp = tmp_name(&csv_path);
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| OutputError::Io { path: p, source }
    };
    let file = fs::File::create(&tmp).map_err(io(&csv_path))?;
    // Rows are formatted and written on a writer thread (crate::log::writer); `finish`
    // joins it, so the run's wall time includes the writing.
    let mut log = ThreadedCsvLog::new(
        BufWriter::with_capacity(1 << 20, file),
        cfg.log_every,
        cfg.controller_q(),
    );
    let mut metrics = Metrics::new(cfg);
    let result = {
        let mut obs: [&mut dyn Observer; 2] = [&mut log, &mut metrics];
        run(cfg, &mut obs).map_err(|e| OutputError::Settings(e.to_string()))?
    };
    let w = log.into_inner().map_err(io(&csv_path))?;
    let file = w.into_inner().map_err(|e| OutputError::Io {
        path: csv_path.clone(),
        source: e.into_error(),
    })?;
    file.sync_all().map_err(io(&csv_path))?;
    fs::rename(&tmp, &csv_path).map_err(io(&csv_path))?;
    let summary = RunSummary::new(cfg, result, metrics.into_result());
    let json = serde_json::to_vec_pretty(&summary.to_json()).expect("summary serialises");
    write_atomic(&dir.join("summary.json"), &json)?;
    Ok(summary)
}
