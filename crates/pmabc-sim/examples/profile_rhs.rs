//! A fixed workload for instruction counting of the controller alone (docs/performance.md):
//! `Pmabc::rhs` with S1's settings at the state, reference and probe of the criterion
//! benchmark `controller/pmabc_corrected_rhs` (benches/step.rs), called N times.
//!
//! `valgrind --tool=callgrind target/release/examples/profile_rhs 100000` minus
//! `... profile_rhs 0` (the setup), divided by N, is the instruction count per call.

use pmabc_core::control::{ControlLaw, Measurement};
use std::hint::black_box;

#[path = "../benches/common/mod.rs"]
mod common;
use common::{controller_case, s1, FixedProbe};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let case = controller_case(&s1());
    let (pm, xc, reference, truth) = (&case.pm, case.xc, case.reference, case.truth);
    let meas = Measurement::from_state(case.x);
    let mut acc = 0.0;
    for _ in 0..n {
        let out = pm.rhs(
            case.t,
            black_box(&meas),
            black_box(&xc),
            &reference,
            &mut FixedProbe(truth),
        );
        acc += black_box(out).cmd.u[1];
    }
    println!("{n} calls, sum of U2 {acc}");
}
