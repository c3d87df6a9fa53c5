//! Soak (issue 7): `examples/scenarios/soak.toml`, one hour at dt = 1e-4 s (36 M steps) with
//! a payload picked and dropped every 20 s and a recoil shot every 30 s, flown at full step
//! resolution. It must complete with bounded states, every estimate inside its set at every
//! step (M8), and no drift of the estimation-error envelope: max |β̂ⱼ − βⱼ| over the last
//! 10 minutes no larger than over the first 10 minutes after the initial convergence.
//!
//! Ignored by default (one to four minutes in release):
//! `cargo test --release -p pmabc-sim --test soak -- --ignored --nocapture`;
//! `PMABC_SOAK_SCENARIO=file.toml` flies another one-hour file through the same checks.
//!
//! Result (issue 7, `corrected`, 583 s wall on a loaded 2-core machine): passes. Bounded
//! (every state quantity flat from window to window), M8 at every step (max f = 0), and flat
//! envelopes: β̂_θ1 within 3.63e-4 (first window) … 3.70e-4 (last) of I_y, β̂_φ1 within
//! 1.72e-4, every estimate at its true value to 3 digits at the end; `practical` alike
//! (PMABC_SOAK_SCENARIO with preset = "practical": β̂_θ1 4.52e-4 → 4.52e-4). This needs the
//! file's `events.fire_hold = 0.3`, the flight stack's hold of the adaptive estimates around
//! each shot (docs/errata.md N6). Without it the check fails on β̂_θ1, whose error envelope
//! grows from 6.3e-3 to 1.19e-2 towards the projection radius β_M = 1.28e-2: the recoil
//! pulses wind ϱ̂ up and its unwinding drags β̂₁ along the unidentifiable β₁ϱ direction.

// Index loops mirror the estimate and state subscripts.
#![allow(clippy::needless_range_loop)]

use pmabc_core::model::idx;
use pmabc_sim::claims::M8_MAX;
use pmabc_sim::log::CsvLog;
use pmabc_sim::metrics::Metrics;
use pmabc_sim::runner::{run, Observer, RunResult, StepView};
use pmabc_sim::scenario::{load, Overrides};
use std::io::Write;

/// Windows of 10 minutes [s].
const WINDOW: f64 = 600.0;
/// The initial convergence (β̂ starts at 0, i.e. 100 % error), excluded from the first window.
const SETTLE: f64 = 10.0;

/// Names of the tracked estimates, in [`Envelope`] order.
const NAMES: [&str; 9] = [
    "beta_phi1",
    "beta_phi2",
    "beta_phi3",
    "beta_theta1",
    "beta_theta2",
    "beta_theta3",
    "beta_psi1",
    "beta_psi2",
    "beta_z2",
];

/// Names of the tracked state quantities, in [`Envelope`] order.
const STATES: [&str; 5] = ["|phi|", "|theta|", "max body rate", "|e_z|", "|e_xy|"];

/// Per 10-minute window (and over the first window after [`SETTLE`]): max |β̂ − β| per
/// estimate, and the largest attitude, body rate and tracking errors.
#[derive(Default)]
struct Envelope {
    windows: Vec<[f64; 9]>,
    first: [f64; 9],
    state_windows: Vec<[f64; 5]>,
    state_first: [f64; 5],
    max_f: f64,
    min_u1: Option<f64>,
}

impl Observer for Envelope {
    fn observe(&mut self, v: &StepView<'_>) {
        let (e, tr) = (v.est, v.truth);
        let hat = [
            e.beta_phi[0],
            e.beta_phi[1],
            e.beta_phi[2],
            e.beta_theta[0],
            e.beta_theta[1],
            e.beta_theta[2],
            e.beta_psi[0],
            e.beta_psi[1],
            e.beta_z2,
        ];
        let tru = [
            tr.beta_phi[0],
            tr.beta_phi[1],
            tr.beta_phi[2],
            tr.beta_theta[0],
            tr.beta_theta[1],
            tr.beta_theta[2],
            tr.beta_psi[0],
            tr.beta_psi[1],
            tr.beta_z2,
        ];
        let x = v.x;
        let r = &v.cap.reference;
        let exy = r.xy.map_or(0.0, |[rx, ry]| {
            (x[idx::X] - rx.r).abs().max((x[idx::Y] - ry.r).abs())
        });
        let st = [
            x[idx::PHI].abs(),
            x[idx::THETA].abs(),
            x[idx::DPHI]
                .abs()
                .max(x[idx::DTHETA].abs())
                .max(x[idx::DPSI].abs()),
            (x[idx::Z] - r.z.r).abs(),
            exy,
        ];
        let w = ((v.t / WINDOW) as usize).min(5);
        if self.windows.len() <= w {
            self.windows.resize(w + 1, [0.0; 9]);
            self.state_windows.resize(w + 1, [0.0; 5]);
        }
        let first = (SETTLE..SETTLE + WINDOW).contains(&v.t);
        for j in 0..9 {
            let d = (hat[j] - tru[j]).abs();
            self.windows[w][j] = self.windows[w][j].max(d);
            if first {
                self.first[j] = self.first[j].max(d);
            }
        }
        for j in 0..5 {
            self.state_windows[w][j] = self.state_windows[w][j].max(st[j]);
            if first {
                self.state_first[j] = self.state_first[j].max(st[j]);
            }
        }
        self.max_f = self.max_f.max(e.f[0]).max(e.f[1]).max(e.f[2]).max(e.f_mass);
        let u1 = v.cap.cmd.u[0];
        self.min_u1 = Some(self.min_u1.map_or(u1, |m| m.min(u1)));
    }
    fn finish(&mut self, _r: &RunResult) {}
}

/// One table row: the first window after convergence, then every 10-minute window.
fn table_row(name: &str, first: f64, windows: impl Iterator<Item = f64>) -> String {
    let w: String = windows.map(|x| format!("{x:>12.4e}")).collect();
    format!("{name:>14} {first:>12.4e}{w}")
}

/// Counts the bytes of the CSV log without keeping them.
#[derive(Default)]
struct Counter(u64);

impl Write for Counter {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0 += b.len() as u64;
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
#[ignore = "one simulated hour: cargo test --release -p pmabc-sim --test soak -- --ignored"]
fn soak_one_hour_bounded_inside_the_sets_and_without_drift() {
    // PMABC_SOAK_SCENARIO flies another file through the same checks (for experiments).
    let path = std::env::var("PMABC_SOAK_SCENARIO").unwrap_or_else(|_| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/scenarios/soak.toml"
        )
        .to_owned()
    });
    let text = std::fs::read_to_string(&path).unwrap();
    let cfg = load(&text, &path, &Overrides::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .config;
    assert_eq!((cfg.duration, cfg.dt), (3600.0, 1e-4));
    if std::env::var_os("PMABC_SOAK_SCENARIO").is_none() {
        assert_eq!(
            cfg.disturbances.payload.len(),
            360,
            "a pick-up and a drop every 20 s"
        );
        assert_eq!(cfg.disturbances.recoil.len(), 120, "a shot every 30 s");
    }

    let mut env = Envelope::default();
    let mut metrics = Metrics::new(&cfg);
    let mut csv = CsvLog::new(Counter::default(), cfg.log_every, cfg.controller_q());
    let r = {
        let mut obs: [&mut dyn Observer; 3] = [&mut env, &mut metrics, &mut csv];
        run(&cfg, &mut obs).unwrap()
    };
    let csv_bytes = csv.into_inner().unwrap().0;
    let m = metrics.into_result();
    println!(
        "soak: {} in {:.1} s wall ({} steps, {:.2} M steps/s); CSV {:.1} MB",
        r.status,
        r.wall_s,
        r.steps,
        r.steps as f64 / r.wall_s / 1e6,
        csv_bytes as f64 / 1e6
    );
    let head: String = (0..env.windows.len())
        .map(|w| format!("{:>12}", format!("[{}, {})", w * 600, (w + 1) * 600)))
        .collect();
    println!(
        "per 10-minute window (first = [{SETTLE}, {}) s); max f = {:.3e}, min U1 = {:.3} N",
        SETTLE + WINDOW,
        env.max_f,
        env.min_u1.unwrap_or(f64::NAN)
    );
    println!("{:>14} {:>12}{head}", "max", "first");
    for j in 0..5 {
        let row = table_row(
            STATES[j],
            env.state_first[j],
            env.state_windows.iter().map(|w| w[j]),
        );
        println!("{row}");
    }
    println!("{:>14} {:>12}{head}", "|b_hat - b|", "first");
    for j in 0..9 {
        let row = table_row(NAMES[j], env.first[j], env.windows.iter().map(|w| w[j]));
        println!("{row}");
    }

    println!(
        "final beta_hat (phi1..3, theta1..3, psi1..2): {:?}",
        m.final_beta
    );
    assert!(r.status.is_ok(), "{}", r.status);
    assert_eq!(r.steps, 36_000_000);
    assert!(csv_bytes < 50_000_000, "CSV {csv_bytes} bytes");
    // Bounded and not growing: every state quantity of the last 10 minutes within 10 % of
    // the first 10 minutes after convergence (the same events recur every 60 s), and the
    // attitude well inside the model's validity (|φ|, |θ| < π/2, Remark 2).
    let last = env.state_windows.last().unwrap();
    for j in 0..5 {
        assert!(
            last[j] <= 1.1 * env.state_first[j] + 1e-9,
            "{}: grew from {:.4e} to {:.4e}",
            STATES[j],
            env.state_first[j],
            last[j]
        );
    }
    let att = env
        .state_windows
        .iter()
        .map(|w| w[0].max(w[1]))
        .fold(0.0, f64::max);
    assert!(att < 1.0, "max attitude {att} rad");
    assert!(env.min_u1.unwrap() > 0.0, "U1 stays positive");
    // M8 at every step of the hour.
    assert!(env.max_f <= M8_MAX, "max f = {:e}", env.max_f);
    assert!(m.max_f.iter().all(|f| *f <= M8_MAX) && m.max_f_mass <= M8_MAX);
    // No drift: the last 10 minutes' envelope is within 10 % (plus a floor of 1e-6, for the
    // estimates that converge to round-off) of the first 10 minutes after convergence.
    let last = env.windows.last().unwrap();
    for j in 0..9 {
        assert!(
            last[j] <= 1.1 * env.first[j] + 1e-6,
            "{}: envelope grew from {:.3e} to {:.3e}",
            NAMES[j],
            env.first[j],
            last[j]
        );
    }
}
