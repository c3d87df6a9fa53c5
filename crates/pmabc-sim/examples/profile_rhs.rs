//! A fixed workload for instruction counting of the controller alone (docs/performance.md):
//! `Pmabc::rhs` with S1's settings at the state, reference and probe of the criterion
//! benchmark `controller/pmabc_corrected_rhs` (benches/step.rs), called N times.
//!
//! `valgrind --tool=callgrind target/release/examples/profile_rhs 100000` minus
//! `... profile_rhs 0` (the setup), divided by N, is the instruction count per call.

use pmabc_core::control::{Command, ControlLaw, Measurement, PlantResponse, Pmabc, Probe, Truth};
use pmabc_sim::config::ControllerConfig;
use std::hint::black_box;

/// The benchmark's probe: fixed accelerations and truth, no trigonometry (as in flight).
struct FixedProbe(Truth);
impl Probe for FixedProbe {
    fn respond(&mut self, _cmd: &Command) -> PlantResponse {
        PlantResponse {
            accel: Some([1.0, -0.5, 0.2, 0.1]),
            saturated: false,
        }
    }
    fn truth(&self) -> Option<Truth> {
        Some(self.0)
    }
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let cfg = pmabc_sim::scenario::builtin("S1")
        .expect("built-in scenario")
        .scenario()
        .resolve()
        .expect("valid scenario");
    let pm = match cfg.controller {
        ControllerConfig::Pmabc(s) => Pmabc::new(s).expect("valid settings"),
        _ => unreachable!("S1 runs PMABC"),
    };
    // The benchmark's mid-flight state: tilted, rotating, estimates off the truth.
    let mut x = [0.0; 12];
    x[4] = 2.0;
    x[6] = 0.1;
    x[7] = 0.3;
    x[8] = -0.05;
    x[9] = 0.2;
    x[10] = 0.2;
    x[11] = -0.1;
    let mut xc = pm.initial_state();
    xc[0] = 0.008;
    xc[5] = 0.009;
    xc[13] = 0.5;
    let meas = Measurement::from_state(x);
    let reference = cfg.references.eval(1.234);
    let truth = Truth::from_vehicle(&cfg.vehicle, 1.0);
    let mut acc = 0.0;
    for _ in 0..n {
        let out = pm.rhs(
            1.234,
            black_box(&meas),
            black_box(&xc),
            &reference,
            &mut FixedProbe(truth),
        );
        acc += black_box(out).cmd.u[1];
    }
    println!("{n} calls, sum of U2 {acc}");
}
