//! Rotor dynamics in the closed loop (`plant.actuator = { kind = "rotor_dynamics", … }`).
//!
//! * Motor lag: for a step of the rotor command the closed-loop rotor states follow the
//!   analytic first-order response Ω(t) = Ω_f + (Ω₀ − Ω_f)·e^{−t/τ} (so Ω(τ) = Ω₀ +
//!   (1 − e⁻¹)(Ω_f − Ω₀)), per rotor with its own τ, to RK4 accuracy.
//! * Hover: a vehicle at rest with the hover command stays at the equilibrium, rotors at rest.
//! * Without rotor dynamics nothing changes: the rotor states have zero derivative.
//! * Flights: S1's climb, sinusoid, payload events and a 0.1-severity recoil with the practical
//!   preset (Ω_Φ measured) stay on track with rotor dynamics (plausible k), also with one rotor
//!   at 80 % efficiency.
// Expected values use std's (the C library's) functions: independent of the libm the crate
// uses by policy (clippy.toml), which is the point of an expected value.
#![allow(clippy::disallowed_methods)]

use pmabc_core::control::{
    Command, ControlLaw, CtrlState, Estimates, Measurement, Probe, Reference, RhsOut, StatusFlags,
    Truth, NC,
};
use pmabc_core::model::{ActuatorModel, Allocation};
use pmabc_sim::closed_loop::{rotors, ClosedLoop, N_CL, ROTOR};
use pmabc_sim::config::{References, Signal, SimConfig};
use pmabc_sim::log::TraceRecorder;
use pmabc_sim::runner::{run_law, Observer};
use pmabc_sim::scenario::{builtin, load, Overrides};

/// A "controller" that holds a constant command: isolates the actuator.
struct Hold(Command);

impl ControlLaw for Hold {
    fn initial_state(&self) -> CtrlState {
        [0.0; NC]
    }
    fn rhs<P: Probe>(
        &self,
        _t: f64,
        _m: &Measurement,
        _xc: &CtrlState,
        _r: &Reference,
        probe: &mut P,
    ) -> RhsOut {
        probe.respond(&self.0);
        RhsOut {
            cmd: self.0,
            dxc: [0.0; NC],
            flags: StatusFlags::NONE,
            att_ref: Default::default(),
        }
    }
    fn post_step(&self, _xc: &mut CtrlState) -> StatusFlags {
        StatusFlags::NONE
    }
    fn estimates(&self, _m: &Measurement, _xc: &CtrlState) -> Estimates {
        Estimates::default()
    }
    fn expected(&self, _m: &Measurement, _t: &Truth) -> Estimates {
        Estimates::default()
    }
}

fn s0_with(actuator: ActuatorModel, duration: f64) -> SimConfig {
    let mut cfg = builtin("S0").unwrap().scenario().resolve().unwrap();
    cfg.vehicle = pmabc_core::model::VehicleParams::plausible_k();
    cfg.actuator = actuator;
    cfg.duration = duration;
    cfg.log_every = 1;
    cfg
}

fn trace(cfg: &SimConfig, law: &impl ControlLaw) -> pmabc_sim::log::Trace {
    let mut rec = TraceRecorder::new(1, 0.0);
    let r = run_law(cfg, law, &mut [&mut rec as &mut dyn Observer]);
    assert!(r.status.is_ok(), "{}", r.status);
    rec.trace
}

#[test]
fn rotor_step_response_has_the_configured_time_constants() {
    let tau = [0.01, 0.02, 0.03, 0.04];
    let cfg = s0_with(
        ActuatorModel::RotorDynamics {
            tau_m: tau,
            allocation: Allocation::ThrustPriority,
            efficiency: [1.0; 4],
        },
        0.08,
    );
    let p = cfg.vehicle;
    // Rotors start at the hover speed of m_o g; the command steps to 1.3 m_o g at t = 0.
    let w0 = (p.m_o * p.g / (4.0 * p.k)).sqrt();
    let wf = (1.3 * p.m_o * p.g / (4.0 * p.k)).sqrt();
    let law = Hold(Command {
        u: [1.3 * p.m_o * p.g, 0.0, 0.0, 0.0],
        omega_phi: 0.0,
    });
    let tr = trace(&cfg, &law);
    let t = tr.column("t");
    for (i, tau_i) in tau.iter().enumerate() {
        let w = tr.column(&format!("omega{}", i + 1));
        // The whole rise: 1 − e^{−t/τ}. RK4's local error on ẏ = −y/τ is (dt/τ)⁵/120 per
        // step, ≈ 1e-12 relative at dt/τ = 1e-2, so 1e-9 of the step is a loose bound.
        for (tk, wk) in t.iter().zip(&w) {
            let want = wf + (w0 - wf) * (-tk / tau_i).exp();
            assert!(
                (wk - want).abs() <= 1e-9 * (wf - w0),
                "rotor {}: Ω({tk}) = {wk}, want {want}",
                i + 1
            );
        }
        // At t = τ: 63.2 % of the step.
        let k = (tau_i / cfg.dt).round() as usize;
        let frac = (w[k] - w0) / (wf - w0);
        assert!(
            (frac - (1.0 - (-1.0f64).exp())).abs() < 1e-9,
            "rotor {}: {frac}",
            i + 1
        );
    }
}

#[test]
fn hover_with_rotor_dynamics_stays_at_the_equilibrium() {
    let mut cfg = s0_with(
        ActuatorModel::RotorDynamics {
            tau_m: [0.02; 4],
            allocation: Allocation::ThrustPriority,
            efficiency: [1.0; 4],
        },
        1.0,
    );
    cfg.references = References {
        z: Signal::Constant(0.0),
        phi: Signal::Constant(0.0),
        theta: Signal::Constant(0.0),
        psi: Signal::Constant(0.0),
        position: None,
        trajectory: None,
    };
    let law = pmabc_sim::runner::AnyLaw::build(&cfg).unwrap();
    let cl = ClosedLoop::new(&cfg, &law);
    let x0 = cl.initial_state();
    let (dx, _) = cl.eval(0.0, &x0);
    // Rotors at rest exactly: they start at the hover speeds computed as the allocation does.
    assert_eq!(rotors(&dx), [0.0; 4]);
    // The only residue is the rounding of √ then ² in the thrust (one ulp of g).
    for (i, v) in dx.iter().enumerate() {
        assert!(v.abs() <= 1e-14, "state {i}: {v}");
    }
    let tr = trace(&cfg, &law);
    for name in ["z", "phi", "theta", "psi", "x", "y"] {
        let m = tr.column(name).iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(m <= 1e-12, "{name} drifted to {m}");
    }
    let w0 = x0[ROTOR];
    for i in 1..=4 {
        assert!(tr.column(&format!("omega{i}")).iter().all(|w| *w == w0));
    }
}

#[test]
fn without_rotor_dynamics_the_rotor_states_have_zero_derivative() {
    for act in [
        ActuatorModel::Ideal,
        ActuatorModel::RotorLimited {
            allocation: Allocation::ThrustPriority,
            efficiency: [1.0, 1.0, 1.0, 0.8],
        },
    ] {
        let cfg = builtin("S1").unwrap().scenario().resolve().unwrap();
        let cfg = SimConfig {
            actuator: act,
            ..cfg
        };
        let law = pmabc_sim::runner::AnyLaw::build(&cfg).unwrap();
        let cl = ClosedLoop::new(&cfg, &law);
        let mut x = cl.initial_state();
        assert_eq!(rotors(&x), [0.0; 4]);
        x[ROTOR] = 123.0; // not read by anything
        let (dx, cap) = cl.eval(0.41, &x);
        assert_eq!(rotors(&dx), [0.0; 4]);
        assert_eq!(cap.omega_phi_plant, cap.cmd.omega_phi);
        let mut y = x;
        y[ROTOR] = 0.0;
        assert_eq!(cl.eval(0.41, &y).0[..ROTOR], dx[..ROTOR]);
        assert_eq!(N_CL, ROTOR + 4);
    }
}

/// S1 (climb, sines, eq. (45) sinusoid, payload 1 kg on [2, 5) s) with plausible k (Table 1's
/// k means 47,500 rpm rotors, spec §1.6), the practical preset with Ω_Φ from the measured rotor
/// speeds, motor lag τ_m = 20 ms, thrust-priority allocation, the recoil at S3's severity 0.1
/// (the full S1 shot needs ≈ 29 N·m of roll torque, ten times what the rotors can give, spec
/// §1.5 gap 2, §7), and the given rotor efficiencies.
fn s1_rotor_dynamics(efficiency: &str) -> SimConfig {
    let text = builtin("S1")
        .unwrap()
        .source
        .replace(
            "actuator = \"ideal\"",
            &format!(
                "actuator = {{ kind = \"rotor_dynamics\", tau_m = 0.02, allocation = \"thrust_priority\", efficiency = {efficiency} }}"
            ),
        )
        .replace("set = \"table1\"", "set = \"plausible_k\"")
        .replace("severity = 1.0 ", "severity = 0.1 ")
        .replace("preset = \"corrected\"", "preset = \"practical\"")
        + "\n[controller.model]\nset = \"plausible_k\"\n"
        + "\n[controller.switches]\nomega_phi_eval = \"measured\"\n";
    let mut cfg = load(&text, "test", &Overrides::default()).unwrap().config;
    // Through the payload pick-up (2 s) and drop (5 s).
    cfg.duration = 6.0;
    cfg.log_every = 10;
    cfg
}

#[test]
fn s1_with_rotor_dynamics_flies_with_a_healthy_and_with_a_weak_rotor() {
    for eff in ["[1, 1, 1, 1]", "[1, 1, 1, 0.8]"] {
        let cfg = s1_rotor_dynamics(eff);
        let law = pmabc_sim::runner::AnyLaw::build(&cfg).unwrap();
        let tr = trace(&cfg, &law);
        let t = tr.column("t");
        // After the climb (1.5 s) the vehicle tracks: altitude within 5 cm through both
        // payload events (ideal actuators: 3.1 / 3.5 cm); roll and pitch within 0.1 rad, the
        // recoil peak included (ideal: 0.004 rad at this severity); yaw, which the allocation
        // gives up first and whose torque limit is only 2bΩ_max² = 0.21 N·m with plausible k,
        // within 0.15 rad, and within 0.05 rad once settled (after 2 s).
        let max_after = |name: &str, t0: f64| {
            tr.column(name)
                .iter()
                .zip(&t)
                .filter(|(_, tk)| **tk >= t0)
                .fold(0.0f64, |a, (v, _)| a.max(v.abs()))
        };
        let ez = max_after("e_z", 1.5);
        assert!(ez < 0.05, "efficiency {eff}: max |e_z| = {ez}");
        for (name, t0, bound) in [
            ("e_phi", 0.0, 0.1),
            ("e_theta", 0.0, 0.1),
            ("e_psi", 0.0, 0.15),
            ("e_psi", 2.0, 0.05),
        ] {
            let e = max_after(name, t0);
            assert!(
                e < bound,
                "efficiency {eff}: max |{name}| after {t0} s = {e}"
            );
        }
        // The rotors never leave their speed range.
        let p = cfg.vehicle;
        for i in 1..=4 {
            let w = tr.column(&format!("omega{i}"));
            assert!(w.iter().all(|v| *v >= p.omega_min && *v <= p.omega_max));
        }
    }
}

#[test]
fn over_spin_check_reads_the_rotor_states_under_rotor_dynamics() {
    use pmabc_sim::runner::{check_rotor_states, ExitStatus, Limits};
    let l = Limits {
        rotor_speed: Some(500.0),
        ..Limits::default()
    };
    assert_eq!(
        check_rotor_states(&[400.0, 500.0, 0.0, 499.0], 0.1, &l),
        None
    );
    assert_eq!(
        check_rotor_states(&[400.0, 500.5, 0.0, 0.0], 0.1, &l),
        Some(ExitStatus::RotorOverSpin {
            rotor: 2,
            omega: 500.5,
            limit: 500.0,
            t: 0.1
        })
    );
    assert_eq!(
        check_rotor_states(&[1e9; 4], 0.1, &Limits::default()),
        None,
        "no limit configured"
    );
    // In a run: a limit just below the hover speed stops at the first step.
    let mut cfg = s0_with(
        ActuatorModel::RotorDynamics {
            tau_m: [0.02; 4],
            allocation: Allocation::Clamp,
            efficiency: [1.0; 4],
        },
        0.01,
    );
    let hover = cfg.vehicle.hover_rotor_speed(cfg.vehicle.m_o);
    cfg.limits.rotor_speed = Some(hover * (1.0 - 1e-6));
    let r = pmabc_sim::runner::run(&cfg, &mut []).unwrap();
    assert!(
        matches!(r.status, ExitStatus::RotorOverSpin { t, .. } if t == 0.0),
        "{}",
        r.status
    );
}

#[test]
fn the_plant_spins_its_own_rotors_when_the_controller_misjudges_them() {
    // The gyroscopic terms of (1) are the vehicle's: with the controller's k 10 % low, the
    // plant's Ω_Φ is that of the vehicle's rotors for the commanded (U₁, U₄) (spec §1.5 gap
    // 4, rule [C]), not the controller's estimate; with equal models it is the controller's
    // value itself.
    let cfg = builtin("S1").unwrap().scenario().resolve().unwrap();
    let mut wrong = cfg.clone();
    if let pmabc_sim::config::ControllerConfig::Pmabc(ref mut s) = wrong.controller {
        s.model.k *= 0.9;
    }
    let truth = pmabc_core::model::Mixer::new(&cfg.vehicle, cfg.omega_phi_def);
    for (c, mismatched) in [(&cfg, false), (&wrong, true)] {
        let law = pmabc_sim::runner::AnyLaw::build(c).unwrap();
        let cl = ClosedLoop::new(c, &law);
        let (_, cap) = cl.eval(0.2, &cl.initial_state());
        let own = truth.omega_phi_from_u1u4(cap.cmd.u[0], cap.cmd.u[3]);
        assert_eq!(cap.omega_phi_plant, own);
        assert_eq!(cap.omega_phi_plant == cap.cmd.omega_phi, !mismatched);
    }
}

#[test]
fn the_simulators_controller_filters_start_at_the_initial_state() {
    // A scenario starting with φ̇ = 0.5 rad/s: under the practical preset (dirty-derivative
    // accelerations) the filter states start at the initial rates, so the first evaluation's
    // filtered φ̈ is 0; at rest (every built-in scenario) nothing changes.
    use pmabc_core::control::state::ACC_FILT;
    use pmabc_core::model::{idx, NX};
    let mut cfg = builtin("S1")
        .unwrap()
        .scenario()
        .resolve()
        .unwrap()
        .with_preset(pmabc_core::control::Preset::Practical);
    cfg.initial_state[idx::DPHI] = 0.5;
    let law = pmabc_sim::runner::AnyLaw::build(&cfg).unwrap();
    let cl = ClosedLoop::new(&cfg, &law);
    let x0 = cl.initial_state();
    assert_eq!(x0[NX + ACC_FILT], 0.5);
    let (dx, _) = cl.eval(0.0, &x0);
    assert_eq!(dx[NX + ACC_FILT], 0.0);
}
