//! The classical baselines (PID cascade as in PX4, SE(3) tracking of Lee 2010) in the ideal
//! plant: hover, position and yaw steps, attitude tracking, and the PID's anti-windup.
//!
//! Every run is a scenario file resolved like `pmabc run` does, on the Table 1 vehicle with
//! ideal actuators and no disturbances, at dt = 1 ms (the fastest dynamics are the PID's
//! derivative low-pass, τ_d = 5.3 ms, and the rate loop at 26 rad/s: RK4 at h/τ = 0.19 is
//! accurate), so each run takes well under a second in debug builds.
//!
//! Thresholds come from the linear closed loops of the module docs (step responses computed by
//! hand / from the characteristic polynomials, not from this code's output):
//!
//! * PID x/y: position P → velocity PI gives X/R = (K_vK_ps + K_iK_p)/(s³ + K_vs² +
//!   (K_vK_p + K_i)s + K_iK_p); with PX4's 0.95, 1.8, 0.4 its unit step overshoots 7.2 % and
//!   enters ±5 % at 3.6 s, ±2 % at 6.0 s. PID z (1, 4, 2): no overshoot, ±2 % at 3.9 s.
//! * SE(3) x/y/z: s² + 5.6s + 16 (ω_n = 4, ζ = 0.7): overshoot 4.6 %, ±2 % at 1.5 s.
//! * Yaw: PID s³ + 11.2s² + 36.96s + 15.68 (numerator 31.36s + 15.68): no overshoot, ±2 % at
//!   1.0 s; SE(3) s² + 30.98s + 107.4: overdamped, ±2 % at 1.0 s.
//!
//! The tests allow the linear overshoot plus 5 percentage points (the attitude loops are not
//! infinitely fast and the thrust direction is nonlinear in the tilt) and require the error
//! within 2 cm (2 %) by twice the linear ±2 % time, which leaves the same kind of margin.
// Expected values use std's (the C library's) functions: independent of the libm the crate
// uses by policy (clippy.toml), which is the point of an expected value.
#![allow(clippy::disallowed_methods)]

use pmabc_core::control::state::NC;
use pmabc_core::control::{pid, ControlLaw, Pid, PidSettings};
use pmabc_core::model::VehicleParams;
use pmabc_sim::config::SimConfig;
use pmabc_sim::runner::{run, Observer, StepView};
use pmabc_sim::scenario::Scenario;

/// Every step: t, plant state, command, controller state.
#[derive(Default)]
struct Trace {
    t: Vec<f64>,
    x: Vec<[f64; 12]>,
    u: Vec<[f64; 4]>,
    xc: Vec<[f64; NC]>,
}

impl Observer for Trace {
    fn observe(&mut self, v: &StepView<'_>) {
        self.t.push(v.t);
        self.x.push(*v.x);
        self.u.push(v.cap.cmd.u);
        self.xc.push(*v.xc);
    }
}

fn config(kind: &str, body: &str) -> SimConfig {
    let text = format!(
        "name = \"baseline\"\ndt = 1e-3\nduration = 12.0\n{body}\n[controller]\nkind = \"{kind}\"\n"
    );
    Scenario::from_toml(&text)
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
        .resolve()
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn trace(cfg: &SimConfig) -> Trace {
    let mut tr = Trace::default();
    let r = {
        let mut o: [&mut dyn Observer; 1] = [&mut tr];
        run(cfg, &mut o).unwrap()
    };
    assert!(r.status.is_ok(), "{}: {:?}", cfg.name, r.status);
    tr
}

const KINDS: [&str; 2] = ["pid", "se3"];

#[test]
fn hover_is_an_exact_equilibrium() {
    // Start exactly at the reference (x, y, z, ψ) = (0.3, −0.2, 1, 0.4), at rest, with and
    // without the position loop. Every error is an exact 0, so the cascade computes a = 0,
    // F = (0, 0, m_o·g), a level attitude set-point and zero torques: U₁ = m_o·g exactly.
    // The plant's z̈ = U₁(1/m) − g can be off by an ulp, so the state may drift at the 1e-15
    // level; 1e-9 m / 1e-9 rad over 5 s is far below any control action.
    let p = VehicleParams::table1();
    for kind in KINDS {
        for xy in [true, false] {
            let refs = if xy {
                "[references]\nz = { kind = \"constant\", value = 1.0 }\npsi = { kind = \"constant\", value = 0.4 }\n\
                 [references.position]\nx = { kind = \"constant\", value = 0.3 }\ny = { kind = \"constant\", value = -0.2 }\n"
            } else {
                "[references]\nz = { kind = \"constant\", value = 1.0 }\npsi = { kind = \"constant\", value = 0.4 }\n"
            };
            let body = format!("[initial]\nx = 0.3\ny = -0.2\nz = 1.0\npsi = 0.4\n{refs}");
            let mut cfg = config(kind, &body);
            cfg.duration = 5.0;
            let tr = trace(&cfg);
            assert_eq!(tr.u[0], [p.m_o * p.g, 0.0, 0.0, 0.0], "{kind} xy={xy}");
            let target = [0.3, 0.0, -0.2, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.4, 0.0];
            for (t, x) in tr.t.iter().zip(&tr.x) {
                for i in 0..12 {
                    assert!(
                        (x[i] - target[i]).abs() < 1e-9,
                        "{kind} xy={xy} t={t}: x[{i}] = {}",
                        x[i]
                    );
                }
            }
            let u1 = tr.u.last().unwrap()[0];
            assert!((u1 - p.m_o * p.g).abs() < 1e-9, "{kind}: U1 = {u1}");
        }
    }
}

/// Overshoot beyond the target [fraction of the step] and the last time the error exceeds
/// `band` [m].
fn step_metrics(t: &[f64], y: &[f64], from: f64, to: f64, band: f64) -> (f64, f64) {
    let dir = (to - from).signum();
    let over = y
        .iter()
        .map(|v| (v - to) * dir / (to - from).abs())
        .fold(0.0, f64::max);
    let settle = t
        .iter()
        .zip(y)
        .filter(|(_, v)| (*v - to).abs() > band)
        .map(|(t, _)| *t)
        .fold(0.0, f64::max);
    (over, settle)
}

#[test]
fn position_steps_in_x_y_z_have_bounded_overshoot_and_settle() {
    // A genuine 1 m step (constant reference, vehicle starting 1 m away) on one axis at a
    // time, hovering at z = 2 m. Linear limits (module docs): PID x/y 7.2 %, ±2 % by 6.0 s;
    // PID z 0 %, 3.9 s; SE(3) 4.6 %, 1.5 s. Allowed: +5 points, twice the time.
    let limits = |kind: &str, axis: usize| -> (f64, f64) {
        match (kind, axis) {
            ("pid", 2) => (0.05, 7.8),
            ("pid", _) => (0.122, 12.0),
            _ => (0.096, 3.0),
        }
    };
    for kind in KINDS {
        for (axis, name) in [(0usize, "x"), (1, "y"), (2, "z")] {
            let mut r = [0.0, 0.0, 2.0];
            r[axis] += 1.0;
            let body = format!(
                "[initial]\nz = 2.0\n[references]\nz = {{ kind = \"constant\", value = {} }}\npsi = {{ kind = \"constant\", value = 0.0 }}\n\
                 [references.position]\nx = {{ kind = \"constant\", value = {} }}\ny = {{ kind = \"constant\", value = {} }}\n",
                r[2], r[0], r[1]
            );
            let mut cfg = config(kind, &body);
            cfg.duration = if kind == "pid" { 16.0 } else { 6.0 };
            let tr = trace(&cfg);
            let idx = [0, 2, 4][axis];
            let y: Vec<f64> = tr.x.iter().map(|x| x[idx]).collect();
            let (from, to) = (r[axis] - 1.0, r[axis]);
            let (over, settle) = step_metrics(&tr.t, &y, from, to, 0.02);
            let (o_max, t_max) = limits(kind, axis);
            eprintln!("{kind} {name}: overshoot {over:.4}, within 2 cm after {settle:.3} s");
            assert!(over <= o_max, "{kind} {name}: overshoot {over}");
            assert!(settle <= t_max, "{kind} {name}: settles at {settle} s");
            // The other axes stay put: a decoupled step moves nothing else by more than 5 cm
            // (the tilt couples into z through the thrust only at second order).
            for (j, &jdx) in [0usize, 2, 4].iter().enumerate() {
                if j != axis {
                    let dev =
                        tr.x.iter()
                            .map(|x| (x[jdx] - r[j]).abs())
                            .fold(0.0, f64::max);
                    assert!(dev < 0.05, "{kind} {name}: axis {j} moved {dev}");
                }
            }
        }
    }
}

#[test]
fn yaw_step_settles_without_overshoot() {
    // ψ_d = 0.5 rad from ψ = 0 at hover. Linear: no overshoot for either law, ±2 % at 1.0 s.
    // Allowed: 5 % overshoot, ±2 % (0.01 rad) by 2 s; the position is held within 1 cm.
    for kind in KINDS {
        let body = "[initial]\nz = 2.0\n[references]\nz = { kind = \"constant\", value = 2.0 }\npsi = { kind = \"constant\", value = 0.5 }\n\
                    [references.position]\nx = { kind = \"constant\", value = 0.0 }\ny = { kind = \"constant\", value = 0.0 }\n";
        let mut cfg = config(kind, body);
        cfg.duration = 4.0;
        let tr = trace(&cfg);
        let psi: Vec<f64> = tr.x.iter().map(|x| x[10]).collect();
        let (over, settle) = step_metrics(&tr.t, &psi, 0.0, 0.5, 0.01);
        eprintln!("{kind} yaw: overshoot {over:.4}, within 0.01 rad after {settle:.3} s");
        assert!(over <= 0.05, "{kind}: yaw overshoot {over}");
        assert!(settle <= 2.0, "{kind}: yaw settles at {settle} s");
        let dev =
            tr.x.iter()
                .map(|x| x[0].abs().max(x[2].abs()).max((x[4] - 2.0).abs()))
                .fold(0.0, f64::max);
        assert!(
            dev < 0.01,
            "{kind}: position moved {dev} m during the yaw step"
        );
    }
}

/// Start of the steady-state window of the attitude-tracking test [s].
const T_SKIP: f64 = 4.0;

#[test]
fn attitude_references_are_tracked_without_the_position_loop() {
    // S0's references (quintic climb to 2 m, φ_d = 0.2 sin πt, θ_d = 0.2 sin 0.8πt,
    // ψ_d = 0.3 sin(2πt/3)) with no disturbances, as in S0, no position references.
    //
    // PID, from the linear per-axis loop with rate feed-forward and D on the measured rate
    // (module docs): E/R = s²(1 + K_ωd)/(s²(1 + K_ωd) + (K_ω + K_ωi/s)(K_att + s)). At ω = π
    // (roll: 6.5, 26, 34.67, 0.52) |E/R| = 0.0794, so |e_φ| → 0.2·0.0794 = 0.01588 rad; pitch
    // at 0.8π: 0.00982 rad; yaw (2.8, 11.2, 5.6, no D) at 2π/3: 0.03627 rad. With the rotor
    // inertia I_m made negligible (the gyroscopic coupling a₂Ω_Φθ̇, a₄Ω_Φφ̇ is outside that
    // linear model; the inertias are equal, so a₁ = a₃ = a₅ = 0) the loop is exactly this
    // linear system up to the small-angle error of the thrust direction, so the amplitude
    // must agree to 3 %. With Table 1's I_m (a₄ = 0.1) the coupling adds a disturbance; there
    // the bound is 1.5 × the linear value.
    //
    // SE(3) feeds Ω_d and Ω̇_d forward, so its linearised error obeys ë + k_Ωė + k_Re = 0 and
    // decays; what remains is the mismatch between Lee's kinematics Ṙ = RΩ̂ and the Euler-rate
    // model, second order in the 0.2-0.3 rad amplitudes: allowed 0.3² = 0.09 of the amplitude,
    // i.e. 0.02 rad. Both laws hold the altitude within 1 cm of z_d.
    let linear = [0.01588, 0.00982, 0.03627];
    for (kind, i_m) in [("pid", 1e-12), ("pid", 8.5e-4), ("se3", 8.5e-4)] {
        let body = format!(
            "[vehicle]\ni_m = {i_m}\n\
             [references]\nz = {{ kind = \"quintic\", steps = [{{ from = 0.0, to = 2.0, t0 = 0.0, duration = 1.5 }}] }}\n\
             phi = {{ kind = \"sine\", amplitude = 0.2, omega = 3.141592653589793 }}\n\
             theta = {{ kind = \"sine\", amplitude = 0.2, omega = 2.5132741228718345 }}\n\
             psi = {{ kind = \"sine\", amplitude = 0.3, omega = 2.0943951023931953 }}\n"
        );
        let mut cfg = config(kind, &body);
        cfg.duration = 8.0;
        let tr = trace(&cfg);
        let omegas = [
            std::f64::consts::PI,
            0.8 * std::f64::consts::PI,
            2.0 * std::f64::consts::PI / 3.0,
        ];
        let amps = [0.2, 0.2, 0.3];
        let mut worst = [0.0f64; 3];
        let mut worst_z = 0.0f64;
        for (t, x) in tr.t.iter().zip(&tr.x) {
            if *t < T_SKIP {
                continue;
            }
            for i in 0..3 {
                let e = x[6 + 2 * i] - amps[i] * (omegas[i] * t).sin();
                worst[i] = worst[i].max(e.abs());
            }
            worst_z = worst_z.max((x[4] - 2.0).abs());
        }
        eprintln!("{kind} I_m = {i_m}: max attitude errors {worst:?} rad, max |e_z| {worst_z} m");
        for i in 0..3 {
            match (kind, i_m < 1e-9) {
                ("pid", true) => assert!(
                    (worst[i] - linear[i]).abs() <= 0.03 * linear[i],
                    "{kind} axis {i}: {} vs linear {}",
                    worst[i],
                    linear[i]
                ),
                ("pid", false) => assert!(
                    worst[i] <= 1.5 * linear[i],
                    "{kind} axis {i}: {} vs linear {}",
                    worst[i],
                    linear[i]
                ),
                _ => assert!(worst[i] <= 0.02, "{kind} axis {i}: {}", worst[i]),
            }
        }
        assert!(worst_z < 0.01, "{kind}: altitude error {worst_z}");
    }
}

#[test]
fn pid_vertical_integrator_stops_while_the_thrust_saturates() {
    // A 1 kg payload on a vehicle whose PID thinks m_o = 1.5 kg, with the thrust capped at
    // 1.2·m_o·g = 17.64 N < (m_o + m_p)·g = 24.5 N: the vehicle sinks, U₁ sits at the cap,
    // and the clamping anti-windup must hold the vertical integrator instead of letting it
    // grow for as long as the saturation lasts (it would grow by ∫e_v dt ≈ 1 m per second of
    // 1 m/s error). The integral limit g/K_i,z = 4.9 m is far above what it reaches before
    // saturating, so the limit is not what stops it.
    let p = VehicleParams::table1();
    let body = "[initial]\nz = 50.0\n[events]\npayload_initial = 1.0\n[references]\nz = { kind = \"constant\", value = 50.0 }\npsi = { kind = \"constant\", value = 0.0 }\n\
                [references.position]\nx = { kind = \"constant\", value = 0.0 }\ny = { kind = \"constant\", value = 0.0 }\n\
                [controller.pid]\nthrust_max = 17.64\n";
    let mut cfg = config("pid", body);
    cfg.duration = 4.0;
    cfg.limits.fly_away = 1e3;
    let tr = trace(&cfg);
    let first_sat =
        tr.u.iter()
            .position(|u| u[0] >= 17.64 - 1e-9)
            .expect("the thrust saturates");
    let t_sat = tr.t[first_sat];
    assert!(t_sat < 1.0, "saturates at {t_sat} s");
    // From saturation on the integrator is frozen (to rounding) while the vehicle keeps
    // sinking faster and faster.
    let i0 = tr.xc[first_sat + 1][pid::VEL_INT + 2];
    let last = tr.x.len() - 1;
    assert!(tr.u[last][0] >= 17.64 - 1e-9, "still saturated at the end");
    let i_end = tr.xc[last][pid::VEL_INT + 2];
    assert!(
        (i_end - i0).abs() < 1e-3,
        "integrator moved from {i0} to {i_end} while saturated"
    );
    assert!(tr.x[last][5] < -1.0, "sinks: vz = {}", tr.x[last][5]);
    assert!(i_end.abs() < p.g / 2.0, "well inside the limit: {i_end}");
}

#[test]
fn pid_rate_integrator_is_limited() {
    // The rate integral is clamped at rate_int_lim/K_ωi [rad] after every step (PX4
    // MC_RR_INT_LIM): a huge integrator state is pulled back to the limit by post_step.
    let s = PidSettings::with_model(VehicleParams::table1());
    let law = Pid::new(s).unwrap();
    let mut xc = law.initial_state();
    xc[pid::RATE_INT] = 1e6;
    xc[pid::RATE_INT + 2] = -1e6;
    let _ = law.post_step(&mut xc);
    assert_eq!(xc[pid::RATE_INT], s.rate_int_lim / s.rate_i);
    assert_eq!(xc[pid::RATE_INT + 2], -s.rate_int_lim / s.rate_i_yaw);
}
