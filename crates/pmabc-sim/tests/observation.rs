//! The observation path of the runner: the threaded CSV log against the synchronous one
//! (same bytes, same errors, same crash behaviour), and the finiteness check of what
//! observers are shown (the first non-finite group by name, and the run's status).

mod common;

use pmabc_core::control::{
    ControlLaw, CtrlState, Estimates, Measurement, Pmabc, Probe, Ref3, Reference, RhsOut,
    StatusFlags, Truth,
};
use pmabc_sim::closed_loop::Capture;
use pmabc_sim::config::{ControllerConfig, SimConfig};
use pmabc_sim::log::{CsvLog, ThreadedCsvLog};
use pmabc_sim::metrics::Metrics;
use pmabc_sim::runner::{
    non_finite_output, outputs_finite, run, run_law, ExitStatus, Observer, RunResult, StepView,
};
use std::cell::Cell;
use std::io::{self, Write};
use std::sync::{Arc, Mutex};

/// S1 cut to `duration` seconds.
fn s1(duration: f64) -> SimConfig {
    let mut cfg = common::config("S1");
    cfg.duration = duration;
    cfg
}

/// Run `cfg` with a log and the metrics (as `pmabc run` does) and return the log's bytes.
fn log_bytes(cfg: &SimConfig, log: &mut dyn Observer) -> RunResult {
    let mut metrics = Metrics::new(cfg);
    let mut obs: [&mut dyn Observer; 2] = [log, &mut metrics];
    run(cfg, &mut obs).expect("valid settings")
}

fn sync_bytes(cfg: &SimConfig) -> (Vec<u8>, RunResult) {
    let mut log = CsvLog::new(Vec::new(), cfg.log_every, cfg.controller_q());
    let r = log_bytes(cfg, &mut log);
    (log.into_inner().expect("Vec never fails"), r)
}

fn threaded_bytes(cfg: &SimConfig, rows: usize, queue: usize) -> (Vec<u8>, RunResult) {
    let mut log =
        ThreadedCsvLog::with_batch(Vec::new(), cfg.log_every, cfg.controller_q(), rows, queue);
    let r = log_bytes(cfg, &mut log);
    (log.into_inner().expect("Vec never fails"), r)
}

#[test]
fn threaded_log_writes_the_synchronous_bytes() {
    // A completed run: 0.25 s of S1 at a row every 3 steps (834 rows), in batches of 7 rows
    // behind a channel of 1 (the simulation waits on the writer), of 1 row, and the default.
    let mut cfg = s1(0.25);
    cfg.log_every = 3;
    let (want, r0) = sync_bytes(&cfg);
    assert!(r0.status.is_ok());
    let rows = want.iter().filter(|&&b| b == b'\n').count();
    assert_eq!(rows, 1 + 2500 / 3 + 1, "header + k = 0, 3, …, 2499");
    for (batch, queue) in [(7, 1), (1, 1), (256, 4)] {
        let (got, r) = threaded_bytes(&cfg, batch, queue);
        assert!(
            got == want,
            "batch {batch}, queue {queue}: the bytes differ"
        );
        assert_eq!(r.status, r0.status);
    }
    // A stopped run: an attitude limit S1 reaches at a step off the interval, whose row is
    // logged anyway (the failing step is always shown).
    let mut cfg = s1(1.0);
    cfg.log_every = 10;
    cfg.limits.attitude = 1e-3;
    let (want, r0) = sync_bytes(&cfg);
    assert_eq!(r0.status.kind(), "attitude_limit");
    assert_ne!(
        r0.steps % 10,
        0,
        "the failing step {} is off the interval",
        r0.steps
    );
    let (got, r) = threaded_bytes(&cfg, 5, 2);
    assert!(got == want, "stopped run: the bytes differ");
    assert_eq!(r.status, r0.status);
}

/// A writer that accepts `budget` bytes, then fails every write (a full disk), into a buffer
/// the test can read after the log is gone.
#[derive(Clone)]
struct Failing {
    buf: Arc<Mutex<Vec<u8>>>,
    budget: usize,
}

impl Write for Failing {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        let mut buf = self.buf.lock().unwrap();
        if buf.len() + b.len() > self.budget {
            return Err(io::Error::new(io::ErrorKind::StorageFull, "disk full"));
        }
        buf.extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

fn failing(budget: usize) -> (Failing, Arc<Mutex<Vec<u8>>>) {
    let buf = Arc::new(Mutex::new(Vec::new()));
    (
        Failing {
            buf: Arc::clone(&buf),
            budget,
        },
        buf,
    )
}

#[test]
fn threaded_log_reports_the_first_io_error_as_the_synchronous_one() {
    let mut cfg = s1(0.05);
    cfg.log_every = 1;
    // Budgets: the header fails; the 3rd row fails; the last row fails.
    let (full, _) = sync_bytes(&cfg);
    let header = full.iter().position(|&b| b == b'\n').unwrap() + 1;
    let row = full[header..].iter().position(|&b| b == b'\n').unwrap() + 1;
    for budget in [10, header + 2 * row + 5, full.len() - 1] {
        let (w, sync_buf) = failing(budget);
        let mut log = CsvLog::new(w, cfg.log_every, cfg.controller_q());
        let r_sync = log_bytes(&cfg, &mut log);
        let e_sync = log.into_inner().err().expect("the write failed");
        let (w, thr_buf) = failing(budget);
        let mut log = ThreadedCsvLog::with_batch(w, cfg.log_every, cfg.controller_q(), 4, 1);
        let r_thr = log_bytes(&cfg, &mut log);
        let e_thr = log.into_inner().err().expect("the write failed");
        assert_eq!(
            (e_thr.kind(), e_thr.to_string()),
            (e_sync.kind(), e_sync.to_string())
        );
        assert_eq!(e_thr.kind(), io::ErrorKind::StorageFull);
        // The run itself is unaffected by its log's failure.
        assert_eq!((r_thr.status, r_thr.steps), (r_sync.status, r_sync.steps));
        assert!(*thr_buf.lock().unwrap() == *sync_buf.lock().unwrap());
        assert!(thr_buf.lock().unwrap().len() <= budget);
    }
}

/// Panics at step `at` (after the observers before it in the list have seen the step).
struct PanicAt(u64);

impl Observer for PanicAt {
    fn observe(&mut self, v: &StepView<'_>) {
        if v.k == self.0 {
            panic!("observer panic at step {}", v.k);
        }
    }
}

#[test]
fn threaded_log_keeps_every_row_observed_before_a_panic() {
    let mut cfg = s1(0.1);
    cfg.log_every = 2;
    // What the synchronous log has written when the run panics at step 777 (rows 0..776).
    let shown = |threaded: bool| {
        let (w, buf) = failing(usize::MAX);
        let cfg = cfg.clone();
        let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
            let q = cfg.controller_q();
            let mut log: Box<dyn Observer> = if threaded {
                Box::new(ThreadedCsvLog::with_batch(w, cfg.log_every, q, 16, 1))
            } else {
                Box::new(CsvLog::new(w, cfg.log_every, q))
            };
            let mut p = PanicAt(777);
            let mut obs: [&mut dyn Observer; 2] = [log.as_mut(), &mut p];
            let _ = run(&cfg, &mut obs);
        }));
        assert!(res.is_err(), "the observer panicked");
        let bytes = buf.lock().unwrap().clone();
        bytes
    };
    let want = shown(false);
    // Header + k = 0, 2, …, 776.
    assert_eq!(want.iter().filter(|&&b| b == b'\n').count(), 1 + 389);
    assert!(shown(true) == want, "rows lost in the panic");
}

/// PMABC whose shown values turn non-finite from the `at`-th call of `estimates` on (one call
/// per observed step): `poison` edits the estimates and their true values.
struct Poisoned {
    inner: Pmabc,
    calls: Cell<u64>,
    at: u64,
    poison: fn(&mut Estimates, &mut Estimates),
    truth: Cell<Option<Estimates>>,
}

impl ControlLaw for Poisoned {
    fn initial_state(&self) -> CtrlState {
        self.inner.initial_state()
    }
    fn rhs<P: Probe>(
        &self,
        t: f64,
        meas: &Measurement,
        xc: &CtrlState,
        r: &Reference,
        probe: &mut P,
    ) -> RhsOut {
        self.inner.rhs(t, meas, xc, r, probe)
    }
    fn post_step(&self, xc: &mut CtrlState) -> StatusFlags {
        self.inner.post_step(xc)
    }
    fn estimates(&self, meas: &Measurement, xc: &CtrlState) -> Estimates {
        let n = self.calls.get();
        self.calls.set(n + 1);
        let mut e = self.inner.estimates(meas, xc);
        let mut t = Estimates::default();
        if n >= self.at {
            (self.poison)(&mut e, &mut t);
        }
        self.truth.set((n >= self.at).then_some(t));
        e
    }
    fn expected(&self, meas: &Measurement, truth: &Truth) -> Estimates {
        // The runner asks for the estimates first, then for their true values.
        let mut t = self.inner.expected(meas, truth);
        if let Some(p) = self.truth.get() {
            merge_poison(&mut t, &p);
        }
        t
    }
}

/// Copy the non-finite fields of `p` into `t`.
fn merge_poison(t: &mut Estimates, p: &Estimates) {
    let pairs: [(&mut [f64], &[f64]); 10] = [
        (&mut t.beta_phi, &p.beta_phi),
        (&mut t.beta_theta, &p.beta_theta),
        (&mut t.beta_psi, &p.beta_psi),
        (&mut t.rho, &p.rho),
        (&mut t.chi, &p.chi),
        (&mut t.d, &p.d),
        (
            std::slice::from_mut(&mut t.beta_z2),
            std::slice::from_ref(&p.beta_z2),
        ),
        (
            std::slice::from_mut(&mut t.m_p),
            std::slice::from_ref(&p.m_p),
        ),
        (&mut t.f, &p.f),
        (
            std::slice::from_mut(&mut t.f_mass),
            std::slice::from_ref(&p.f_mass),
        ),
    ];
    for (dst, src) in pairs {
        for (d, s) in dst.iter_mut().zip(src) {
            if !s.is_finite() {
                *d = *s;
            }
        }
    }
}

fn poisoned(cfg: &SimConfig, at: u64, poison: fn(&mut Estimates, &mut Estimates)) -> Poisoned {
    let ControllerConfig::Pmabc(s) = &cfg.controller else {
        panic!("S1 flies PMABC")
    };
    Poisoned {
        inner: Pmabc::new(*s).expect("valid"),
        calls: Cell::new(0),
        at,
        poison,
        truth: Cell::new(None),
    }
}

/// Counts the steps it is shown.
#[derive(Default)]
struct Seen(u64);

impl Observer for Seen {
    fn observe(&mut self, _v: &StepView<'_>) {
        self.0 += 1;
    }
}

#[test]
fn a_non_finite_shown_value_ends_the_run_naming_the_first_group() {
    let cfg = s1(0.01);
    let dt = cfg.dt;
    // From step 4 on, d̂_θ is NaN and the true f_φ infinite: d_hat comes first in the order
    // of the shown groups, so it is named; the run stops at t = 4·dt, before the step is
    // shown, and no observer ever sees the value.
    let law = poisoned(&cfg, 4, |e, t| {
        e.d[1] = f64::NAN;
        t.f[0] = f64::INFINITY;
    });
    let mut seen = Seen::default();
    let mut metrics = Metrics::new(&cfg);
    let r = {
        let mut obs: [&mut dyn Observer; 2] = [&mut seen, &mut metrics];
        run_law(&cfg, &law, &mut obs)
    };
    assert_eq!(
        r.status,
        ExitStatus::NonFinite {
            var: "d_hat".into(),
            t: 4.0 * dt
        }
    );
    assert_eq!((r.steps, seen.0), (4, 4));
    assert_eq!(metrics.result().t_end, 3.0 * dt);
    // The true f alone: named `f (truth)`.
    let law = poisoned(&cfg, 2, |_, t| t.f[2] = f64::NAN);
    let mut seen = Seen::default();
    let r = run_law(&cfg, &law, &mut [&mut seen as &mut dyn Observer]);
    assert_eq!(
        r.status,
        ExitStatus::NonFinite {
            var: "f (truth)".into(),
            t: 2.0 * dt
        }
    );
    // The check runs at every step, not only where an observer records: a log writing every
    // 10th step still ends the run at step 4 (its only row is k = 0).
    let law = poisoned(&cfg, 4, |e, _| e.f_mass = f64::NEG_INFINITY);
    let mut log = CsvLog::new(Vec::new(), 10, cfg.controller_q());
    let r = run_law(&cfg, &law, &mut [&mut log as &mut dyn Observer]);
    assert_eq!(
        r.status,
        ExitStatus::NonFinite {
            var: "f_mass".into(),
            t: 4.0 * dt
        }
    );
    let bytes = log.into_inner().unwrap();
    assert_eq!(bytes.iter().filter(|&&b| b == b'\n').count(), 2);
    // Not shown, so not examined: the true values' f_mass (no log column, no metric).
    let law = poisoned(&cfg, 4, |_, t| t.f_mass = f64::NAN);
    let mut seen = Seen::default();
    let r = run_law(&cfg, &law, &mut [&mut seen as &mut dyn Observer]);
    assert!(r.status.is_ok(), "{}", r.status);
    assert_eq!(seen.0, r.steps + 1);
}

/// Every shown value, by group, in the documented order of `non_finite_output` (the
/// references first): a setter making one value of the group non-finite.
type Poke = fn(&mut Capture, &mut Estimates, &mut Estimates, f64);

fn groups() -> Vec<(&'static str, Vec<Poke>)> {
    let mut g: Vec<(&'static str, Vec<Poke>)> = vec![(
        "reference",
        vec![
            |c, _, _, v| c.reference.z.rdd = v,
            |c, _, _, v| c.reference.psi.r = v,
            |c, _, _, v| {
                c.reference.xy = Some([
                    Ref3::hold(0.0),
                    Ref3 {
                        rd: v,
                        ..Ref3::hold(1.0)
                    },
                ])
            },
            |c, _, _, v| c.att_ref[2].rd = v,
        ],
    )];
    g.push(("u_applied", vec![|c, _, _, v| c.u_applied[3] = v]));
    g.push(("disturbance force", vec![|c, _, _, v| c.ext.force[0] = v]));
    g.push(("disturbance torque", vec![|c, _, _, v| c.ext.torque[2] = v]));
    g.push(("disturbance rho", vec![|c, _, _, v| c.ext.rho[1] = v]));
    g.push(("disturbance recoil", vec![|c, _, _, v| c.ext.recoil[1] = v]));
    g.push(("beta_phi_hat", vec![|_, e, _, v| e.beta_phi[2] = v]));
    g.push(("beta_theta_hat", vec![|_, e, _, v| e.beta_theta[0] = v]));
    g.push(("beta_psi_hat", vec![|_, e, _, v| e.beta_psi[1] = v]));
    g.push(("rho_hat", vec![|_, e, _, v| e.rho[2] = v]));
    g.push(("chi_hat", vec![|_, e, _, v| e.chi[0] = v]));
    g.push(("d_hat", vec![|_, e, _, v| e.d[1] = v]));
    g.push(("beta_z2_hat", vec![|_, e, _, v| e.beta_z2 = v]));
    g.push(("m_p_hat", vec![|_, e, _, v| e.m_p = v]));
    g.push(("mass_hat", vec![|_, e, _, v| e.mass = v]));
    g.push(("f", vec![|_, e, _, v| e.f[1] = v]));
    g.push(("f_mass", vec![|_, e, _, v| e.f_mass = v]));
    g.push(("beta_phi", vec![|_, _, t, v| t.beta_phi[0] = v]));
    g.push(("beta_theta", vec![|_, _, t, v| t.beta_theta[2] = v]));
    g.push(("beta_psi", vec![|_, _, t, v| t.beta_psi[0] = v]));
    g.push(("rho", vec![|_, _, t, v| t.rho[0] = v]));
    g.push(("chi", vec![|_, _, t, v| t.chi[1] = v]));
    g.push(("d", vec![|_, _, t, v| t.d[2] = v]));
    g.push(("beta_z2", vec![|_, _, t, v| t.beta_z2 = v]));
    g.push(("m_p", vec![|_, _, t, v| t.m_p = v]));
    g.push(("mass", vec![|_, _, t, v| t.mass = v]));
    g.push(("f (truth)", vec![|_, _, t, v| t.f[2] = v]));
    g
}

#[test]
fn the_first_non_finite_group_is_named_in_order_whatever_comes_after() {
    let g = groups();
    assert_eq!(g.len(), 27, "the references and the 26 groups");
    let base = || {
        (
            Capture::default(),
            Estimates::default(),
            Estimates::default(),
        )
    };
    let (c, e, t) = base();
    assert!(outputs_finite(&c, &e, &t));
    assert_eq!(non_finite_output(&c, &e, &t), None);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for (i, (name, pokes)) in g.iter().enumerate() {
            for poke in pokes {
                // The value alone, then with one bad value in every later group too.
                let (mut c, mut e, mut t) = base();
                poke(&mut c, &mut e, &mut t, bad);
                assert!(!outputs_finite(&c, &e, &t), "{name} {bad}");
                assert_eq!(non_finite_output(&c, &e, &t), Some(*name), "{bad}");
                for (_, later) in &g[i + 1..] {
                    later[0](&mut c, &mut e, &mut t, bad);
                }
                assert_eq!(non_finite_output(&c, &e, &t), Some(*name), "{bad} + later");
            }
        }
    }
    // Values no observer is shown are not examined: the state (checked on its own), the
    // rotor speeds, the command before the actuators, the true f_mass.
    let (mut c, e, mut t) = base();
    c.omega[0] = f64::NAN;
    c.plant_dot[3] = f64::NAN;
    t.f_mass = f64::NAN;
    assert!(outputs_finite(&c, &e, &t));
    assert_eq!(non_finite_output(&c, &e, &t), None);
}

/// `summary.json` writes the value of a window the run did not fly to its end as `null`, not
/// as the 0 it starts from nor a value over part of the window, both for a run shorter than
/// the windows and for a run that stops early; what it did fly stays a number.
#[test]
fn summary_json_writes_unreached_windows_as_null() {
    use pmabc_core::control::Preset;
    let metrics_of = |cfg: &SimConfig| {
        let dir = tempfile::tempdir().unwrap();
        let s = pmabc_sim::output::run_to_dir(cfg, dir.path()).unwrap();
        let text = std::fs::read_to_string(dir.path().join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        (s, v["metrics"].clone())
    };
    // 0.05 s of S1: M2's window is [max(0, T − 2), T] = [0, 0.05] and M9's [T/2, T], both
    // reached; M3 (0.1 s), M4 (from 1 s), the shot (0.4 s) and the payload events (2 s, 5 s)
    // are not.
    let (s, m) = metrics_of(&s1(0.05));
    assert!(s.status.is_ok());
    assert!(m["rms_att"][0].as_f64().unwrap() > 0.0, "{m}");
    assert!(m["rho_rms"].is_number(), "{m}");
    for k in ["params_converged", "params_converged_each", "param_error"] {
        assert!(m[k].is_null(), "{k}: {m}");
    }
    for k in ["peak_phi", "peak_theta", "residual"] {
        assert!(m["recoil_events"][0][k].is_null(), "{k}: {m}");
    }
    assert_eq!(m["mass_events"].as_array().unwrap().len(), 2);
    for e in m["mass_events"].as_array().unwrap() {
        assert!(e["overshoot"].is_null() && e["max_abs_ez"].is_null(), "{e}");
        assert!(e["t"].is_number(), "{e}");
    }
    // The whole 1 s: M3 and M4 (one sample at t = 1) and the shot are reached.
    let (_, m) = metrics_of(&s1(1.0));
    assert!(
        m["params_converged"].is_number() && m["param_error"].is_number(),
        "{m}"
    );
    assert!(
        m["recoil_events"][0]["peak_phi"].as_f64().unwrap() > 0.0,
        "{m}"
    );
    assert!(m["mass_events"][0]["overshoot"].is_null(), "{m}");
    // S3 at full recoil severity loses the vehicle at ≈ 0.81 s, inside the shot's window
    // [0.4, 2.0] s: its peak and residual there are values over part of the window, not M7.
    let mut s3 = common::config("S3");
    s3.disturbances.recoil[0].severity = 1.0;
    let (s, m) = metrics_of(&s3);
    let t_stop = s.status.time().expect("S3 at severity 1 stops");
    assert!(t_stop > 0.4 && t_stop < 2.0, "{:?}", s.status);
    for k in ["peak_phi", "peak_theta", "residual", "settle"] {
        assert!(m["recoil_events"][0][k].is_null(), "{k}: {m}");
    }
    assert!(
        m["params_converged"].is_number(),
        "M3 at 0.1 s was flown: {m}"
    );
    // `literal` stops within a millisecond (docs/errata.md): nothing after that is a number.
    let (s, m) = metrics_of(&common::config("S1").with_preset(Preset::Literal));
    assert!(!s.status.is_ok(), "{:?}", s.status);
    for k in ["params_converged", "param_error", "rho_rms", "rms_att"] {
        assert!(m[k].is_null(), "{k}: {m}");
    }
    assert!(m["bounded"]["max_abs_phi"].is_number(), "{m}");
}
