//! Integrator invariants on the paper's plant: RK4's fourth-order convergence on a smooth
//! open-loop case, and event timing on integer step indices (spec §4.4).
// Expected values use std's (the C library's) functions: independent of the libm the crate
// uses by policy (clippy.toml), which is the point of an expected value.
#![allow(clippy::disallowed_methods)]

mod common;
use common::*;
use pmabc_core::model::{plant, ExternalInputs, PlantOptions, PlantState, VehicleParams};
use pmabc_sim::integrate::{rk4_step, Dopri5, System};
use pmabc_sim::runner::{run, Observer, StepView};

/// Open-loop plant with constant commands slightly off hover, a gyroscopic Ω_Φ and a smooth
/// external torque: every coupling of eq. (3) is active and the solution is smooth.
struct OpenLoop {
    v: VehicleParams,
}

impl System<12> for OpenLoop {
    fn rhs(&mut self, t: f64, x: &PlantState) -> PlantState {
        let mut v = self.v;
        v.iz = 1.5 * v.ix; // asymmetric so that a₁, a₃, a₅ ≠ 0
        let c = v.coeffs();
        let u = [1.02 * v.m_o * v.g, 0.002, -0.001, 0.0005];
        let ext = ExternalInputs {
            rho: [0.5 * t.sin(), 0.3 * (2.0 * t).cos(), 0.1],
            ..Default::default()
        };
        plant::derivative(&c, &v, &PlantOptions::default(), v.m_o, x, &u, 300.0, &ext)
    }
}

fn rk4_error(h: f64, reference: &PlantState, t_end: f64) -> f64 {
    let mut sys = OpenLoop {
        v: VehicleParams::table1(),
    };
    let n = (t_end / h).round() as usize;
    let mut x = [0.0; 12];
    x[7] = 0.3;
    x[9] = -0.2;
    x[11] = 0.1;
    for k in 0..n {
        x = rk4_step(&mut sys, k as f64 * h, &x, h);
    }
    x.iter()
        .zip(reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn rk4_error_falls_sixteenfold_when_dt_halves() {
    let t_end = 1.0;
    let mut x0 = [0.0; 12];
    x0[7] = 0.3;
    x0[9] = -0.2;
    x0[11] = 0.1;
    let mut d = Dopri5::new(1e-13, 1e-15, 1e-4);
    let reference = d
        .integrate(
            &mut OpenLoop {
                v: VehicleParams::table1(),
            },
            0.0,
            &x0,
            t_end,
        )
        .unwrap();
    let e1 = rk4_error(0.02, &reference, t_end);
    let e2 = rk4_error(0.01, &reference, t_end);
    let e3 = rk4_error(0.005, &reference, t_end);
    // Fourth order: ratio 2⁴ = 16 in the asymptotic range; allow ±15 % for the higher-order
    // terms at these step sizes (the reference error is < 1e-11, far below e3).
    for (a, b) in [(e1, e2), (e2, e3)] {
        let r = a / b;
        assert!((r - 16.0).abs() < 2.4, "ratio {r} ({a:e} / {b:e})");
    }
}

struct MassAt {
    changes: Vec<(u64, f64)>,
    last: f64,
}

impl Observer for MassAt {
    fn observe(&mut self, v: &StepView<'_>) {
        if v.m_p != self.last {
            self.changes.push((v.k, v.m_p));
            self.last = v.m_p;
        }
    }
}

#[test]
fn payload_changes_at_the_first_step_at_or_after_the_event_for_non_binary_dt() {
    // spec §4.4: m(t_k) is evaluated at the left end of each step and is the new mass exactly
    // when t_k ≥ t_e, so the change is at the smallest k with k·dt ≥ t_e (up to the rounding
    // of k·dt: 1e-12 s).
    for dt in [3e-4, 1e-4, 7e-5] {
        let mut cfg = config("S1");
        cfg.dt = dt;
        cfg.duration = 5.5;
        let mut m = MassAt {
            changes: vec![],
            last: 0.0,
        };
        {
            let mut o: [&mut dyn Observer; 1] = [&mut m];
            run(&cfg, &mut o).unwrap();
        }
        let first = |t_e: f64| (0u64..).find(|&k| k as f64 * dt >= t_e - 1e-12).unwrap();
        let (k2, k5) = (first(2.0), first(5.0));
        assert_eq!(m.changes, vec![(k2, 1.0), (k5, 0.0)], "dt = {dt}");
    }
}

/// A constant user torque through the library's disturbance trait reaches the plant exactly as
/// τ/I (spec §1.2 rows 8/10/12 with the injection term).
#[test]
fn custom_disturbance_reaches_the_plant() {
    use pmabc_core::model::ExternalInputs;
    use pmabc_sim::closed_loop::{join, ClosedLoop};
    use pmabc_sim::config::{CustomDisturbances, ExternalDisturbance};
    use std::sync::Arc;

    #[derive(Debug)]
    struct Torque;
    impl ExternalDisturbance for Torque {
        fn external(&self, _t: f64, _x: &PlantState) -> ExternalInputs {
            ExternalInputs {
                torque: [0.01, 0.0, 0.0],
                force: [0.0, 0.0, 1.5],
                ..Default::default()
            }
        }
    }
    let base = config("S0");
    let mut cfg = base.clone();
    cfg.disturbances.custom = CustomDisturbances(vec![Arc::new(Torque)]);
    let law = pmabc_sim::runner::AnyLaw::build(&cfg).unwrap();
    use pmabc_core::control::ControlLaw;
    let x = join(&cfg.initial_state, &law.initial_state());
    let (d1, _) = ClosedLoop::new(&cfg, &law).eval(0.3, &x);
    let (d0, _) = ClosedLoop::new(&base, &law).eval(0.3, &x);
    let v = cfg.vehicle;
    assert!((d1[7] - d0[7] - 0.01 / v.ix).abs() < 1e-9);
    assert!((d1[5] - d0[5] - 1.5 / v.m_o).abs() < 1e-12);
    assert_eq!(d1[9], d0[9]);
}
