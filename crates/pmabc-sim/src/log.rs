//! The timeseries log: one CSV row every `log_every` steps (spec §4.7 "output").
//!
//! Columns (SI units, angles in rad): the plant state, references, commands, Ω_Φ, masses,
//! the true disturbances, every adaptive estimate beside its true value, the projection
//! functions, errors and flags, then the rotor speeds `omega1..omega4` [rad/s] (appended last
//! so earlier column positions are unchanged; the rotor states under rotor dynamics, else the
//! speeds the applied command implies, see `RotorResponse::omega`). `x_ref`/`y_ref` are NaN when the scenario has no position
//! reference. Numbers are written in Rust's shortest round-trip form (`format!("{v}")`, produced by
//! the faster [`crate::decimal::push_display`]), so a CSV re-read gives
//! the same `f64` bit for bit.
//!
//! [`CsvLog`] formats and writes on the simulation thread; [`ThreadedCsvLog`] (what
//! `pmabc run` uses, [`writer`]) hands the rows' raw numbers to a writer thread and writes the
//! same bytes.

use crate::runner::{Observer, RunResult, StepView};
use pmabc_core::model::idx;
use std::io::Write;

pub mod writer;
pub use writer::ThreadedCsvLog;

/// The CSV header, in column order.
pub const COLUMNS: &[&str] = &[
    "t",
    "x",
    "vx",
    "y",
    "vy",
    "z",
    "vz",
    "phi",
    "dphi",
    "theta",
    "dtheta",
    "psi",
    "dpsi",
    "x_ref",
    "y_ref",
    "z_ref",
    "phi_ref",
    "theta_ref",
    "psi_ref",
    "u1",
    "u2",
    "u3",
    "u4",
    "omega_phi",
    "mass",
    "mass_hat",
    "rho_phi",
    "rho_theta",
    "rho_psi",
    "recoil_phi",
    "recoil_theta",
    "beta_phi1_hat",
    "beta_phi1",
    "beta_phi2_hat",
    "beta_phi2",
    "beta_phi3_hat",
    "beta_phi3",
    "beta_theta1_hat",
    "beta_theta1",
    "beta_theta2_hat",
    "beta_theta2",
    "beta_theta3_hat",
    "beta_theta3",
    "beta_psi1_hat",
    "beta_psi1",
    "beta_psi2_hat",
    "beta_psi2",
    "beta_z2_hat",
    "beta_z2",
    "m_p_hat",
    "m_p",
    "rho_phi_hat",
    "rho_theta_hat",
    "rho_psi_hat",
    "chi_phi_hat",
    "chi_phi",
    "chi_theta_hat",
    "chi_theta",
    "d_phi_hat",
    "d_theta_hat",
    "d_psi_hat",
    "f_phi",
    "f_theta",
    "f_psi",
    "f_mass",
    "e_phi",
    "e_theta",
    "e_psi",
    "e_z",
    "u1_applied",
    "u2_applied",
    "u3_applied",
    "u4_applied",
    "saturated",
    "flags",
    "omega1",
    "omega2",
    "omega3",
    "omega4",
];

/// One log row (the values of [`COLUMNS`], in order) for an observed step; `q` is the
/// controller's recoil constant Q \[m\], used to report the true χ = d/Q beside χ̂.
pub fn fill_row(r: &mut Vec<f64>, v: &StepView<'_>, q: f64) {
    r.clear();
    push_row(r, v, q);
}

/// [`fill_row`] appended to `r` (what is already there stays): the writer thread's batches
/// hold their rows back to back ([`writer`]).
pub fn push_row(r: &mut Vec<f64>, v: &StepView<'_>, q: f64) {
    let x = v.x;
    let c = v.cap;
    let (e, tr) = (v.est, v.truth);
    let start = r.len();
    r.push(v.t);
    r.extend_from_slice(x);
    let (xr, yr) = c
        .reference
        .xy
        .map_or((f64::NAN, f64::NAN), |[a, b]| (a.r, b.r));
    r.extend_from_slice(&[
        xr,
        yr,
        c.reference.z.r,
        c.att_ref[0].r,
        c.att_ref[1].r,
        c.att_ref[2].r,
    ]);
    r.extend_from_slice(&c.cmd.u);
    r.push(c.cmd.omega_phi);
    r.push(v.cfg.vehicle.m_o + v.m_p);
    r.push(e.mass);
    r.extend_from_slice(&c.ext.rho);
    r.extend_from_slice(&c.ext.recoil);
    for j in 0..3 {
        r.extend_from_slice(&[e.beta_phi[j], tr.beta_phi[j]]);
    }
    for j in 0..3 {
        r.extend_from_slice(&[e.beta_theta[j], tr.beta_theta[j]]);
    }
    for j in 0..2 {
        r.extend_from_slice(&[e.beta_psi[j], tr.beta_psi[j]]);
    }
    r.extend_from_slice(&[e.beta_z2, tr.beta_z2, e.m_p, tr.m_p]);
    r.extend_from_slice(&e.rho);
    let chi = |d: f64| if q != 0.0 { d / q } else { 0.0 };
    r.extend_from_slice(&[
        e.chi[0],
        chi(c.ext.recoil[0]),
        e.chi[1],
        chi(c.ext.recoil[1]),
    ]);
    r.extend_from_slice(&e.d);
    r.extend_from_slice(&e.f);
    r.push(e.f_mass);
    r.extend_from_slice(&[
        x[idx::PHI] - c.att_ref[0].r,
        x[idx::THETA] - c.att_ref[1].r,
        x[idx::PSI] - c.att_ref[2].r,
        x[idx::Z] - c.reference.z.r,
    ]);
    r.extend_from_slice(&c.u_applied);
    r.push(c.saturated as u8 as f64);
    r.push(c.flags.0 as f64);
    r.extend_from_slice(&c.omega);
    debug_assert_eq!(r.len() - start, COLUMNS.len());
}

/// One row's CSV text, appended to `line`: the numbers separated by commas (each in Rust's
/// shortest round-trip form, [`crate::decimal::push_display`]) and a newline.
pub fn push_csv_line(line: &mut Vec<u8>, row: &[f64]) {
    for (i, &val) in row.iter().enumerate() {
        if i > 0 {
            line.push(b',');
        }
        crate::decimal::push_display(line, val);
    }
    line.push(b'\n');
}

/// The header line, `COLUMNS` joined by commas, with its newline.
pub(crate) fn write_header<W: Write>(out: &mut W) -> std::io::Result<()> {
    writeln!(out, "{}", COLUMNS.join(","))
}

/// CSV writer observer.
pub struct CsvLog<W: Write> {
    out: W,
    every: u64,
    q: f64,
    row: Vec<f64>,
    /// The row's text, written with one `write_all`.
    line: Vec<u8>,
    /// First I/O error, if any (observers cannot fail; the caller checks this at the end).
    pub error: Option<std::io::Error>,
}

impl<W: Write> CsvLog<W> {
    /// A log writing every `every` steps; `q` is the controller's recoil constant Q \[m\], used
    /// to report the true χ = d/Q beside χ̂.
    pub fn new(mut out: W, every: u64, q: f64) -> Self {
        let error = write_header(&mut out).err();
        Self {
            out,
            every: every.max(1),
            q,
            row: Vec::with_capacity(COLUMNS.len()),
            line: Vec::with_capacity(32 * COLUMNS.len()),
            error,
        }
    }

    /// Flush and return the writer.
    pub fn into_inner(mut self) -> std::io::Result<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()?;
        Ok(self.out)
    }

    fn write_row(&mut self, v: &StepView<'_>) -> std::io::Result<()> {
        fill_row(&mut self.row, v, self.q);
        self.line.clear();
        push_csv_line(&mut self.line, &self.row);
        self.out.write_all(&self.line)
    }
}

impl<W: Write> Observer for CsvLog<W> {
    fn observe(&mut self, v: &StepView<'_>) {
        // The failing step of a stopped run is always logged.
        if self.error.is_some() || !(v.k.is_multiple_of(self.every) || v.last) {
            return;
        }
        if let Err(e) = self.write_row(v) {
            self.error = Some(e);
        }
    }

    fn finish(&mut self, _r: &RunResult) {
        if self.error.is_none() {
            self.error = self.out.flush().err();
        }
    }
}

/// An in-memory log with the same columns as the CSV (for figures and the Python bindings).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// One row per logged step, values in [`COLUMNS`] order.
    pub rows: Vec<Vec<f64>>,
}

impl Trace {
    /// Index of a column.
    pub fn column_index(name: &str) -> Option<usize> {
        COLUMNS.iter().position(|c| *c == name)
    }

    /// One column as a vector (empty when the name is unknown).
    pub fn column(&self, name: &str) -> Vec<f64> {
        match Self::column_index(name) {
            Some(i) => self.rows.iter().map(|r| r[i]).collect(),
            None => Vec::new(),
        }
    }
}

/// Observer filling a [`Trace`] every `every` steps.
pub struct TraceRecorder {
    every: u64,
    q: f64,
    /// The trace so far.
    pub trace: Trace,
}

impl TraceRecorder {
    /// A recorder logging every `every` steps with recoil constant `q` (see [`fill_row`]).
    pub fn new(every: u64, q: f64) -> Self {
        Self {
            every: every.max(1),
            q,
            trace: Trace::default(),
        }
    }
}

impl Observer for TraceRecorder {
    fn observe(&mut self, v: &StepView<'_>) {
        if v.k.is_multiple_of(self.every) || v.last {
            let mut row = Vec::with_capacity(COLUMNS.len());
            fill_row(&mut row, v, self.q);
            self.trace.rows.push(row);
        }
    }
}
