//! Thrust-priority allocation (spec §6.6) and the rotor-state actuator model.
//!
//! What is proved, for random commands over and beyond the feasible range of both parameter
//! sets (Table 1 and plausible k):
//!
//! * the allocated Ωᵢ² always lie in `[Ω_min², Ω_max²]`;
//! * a feasible command (every Ωᵢ² of the inverse mixer in range, formed independently here
//!   from spec §1.3) is passed unchanged and not flagged;
//! * when U₁ alone is feasible, U₁ is kept (to rounding): scaling U₂…U₄ never touches ΣΩ²;
//! * priority: when (U₁, U₂, U₃, λ₄U₄) is feasible for some λ₄ ∈ [0, 1] (found here by a scan
//!   of [0, 1], so also where λ₄ = 0 is not feasible: errata N15), U₂ and U₃ are kept and only
//!   U₄ is scaled, by a factor λ₄ that is the largest feasible one (λ₄ = 1, or a rotor sits on
//!   a limit, and no scanned feasible factor is larger); otherwise U₄ = 0 and (U₂, U₃) are
//!   scaled by one common λ ∈ [0, 1), again maximal;
//! * the rotor-state model's derivative is (Ω_cmd − Ω)/τ, and the plant's Ω_Φ is the net spin
//!   of the actual rotors.

use pmabc_core::model::{ActuatorModel, Allocation, Mixer, OmegaPhiDef, VehicleParams};
use proptest::prelude::*;

fn params(plausible: bool) -> VehicleParams {
    if plausible {
        VehicleParams::plausible_k()
    } else {
        VehicleParams::table1()
    }
}

/// Inverse mixer of spec §1.3, written out independently of `Mixer::inverse`.
fn inverse(p: &VehicleParams, u: &[f64; 4]) -> [f64; 4] {
    let t = u[0] / (4.0 * p.k);
    let r = u[1] / (2.0 * p.l * p.k);
    let q = u[2] / (2.0 * p.l * p.k);
    let y = u[3] / (4.0 * p.b);
    [t + q - y, t - r + y, t - q - y, t + r + y]
}

/// Eq. (2) with E2, written out: Ω² → U.
fn forward(p: &VehicleParams, w: &[f64; 4]) -> [f64; 4] {
    [
        p.k * (w[0] + w[1] + w[2] + w[3]),
        p.l * p.k * (w[3] - w[1]),
        p.l * p.k * (w[0] - w[2]),
        p.b * (-w[0] + w[1] - w[2] + w[3]),
    ]
}

/// A command scaled to the vehicle: U₁ in [−0.2, 1.3]·U₁,max, torques up to 1.5× their
/// single-axis limits (spec §1.5 gap 2: lkΩ_max², 2bΩ_max²).
fn command() -> impl Strategy<Value = ([f64; 4], bool)> {
    (
        -0.2f64..1.3,
        -1.5f64..1.5,
        -1.5f64..1.5,
        -1.5f64..1.5,
        any::<bool>(),
    )
        .prop_map(|(a, b, c, d, plausible)| {
            let p = params(plausible);
            let w2 = p.omega_max * p.omega_max;
            (
                [
                    a * 4.0 * p.k * w2,
                    b * p.l * p.k * w2,
                    c * p.l * p.k * w2,
                    d * 2.0 * p.b * w2,
                ],
                plausible,
            )
        })
}

fn in_range(w: &[f64; 4], lo: f64, hi: f64) -> bool {
    w.iter().all(|v| *v >= lo && *v <= hi)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn thrust_priority_respects_limits_and_priorities((u, plausible) in command()) {
        let p = params(plausible);
        let m = Mixer::new(&p, OmegaPhiDef::NetSpinPlusZ);
        let (lo, hi) = (p.omega_min * p.omega_min, p.omega_max * p.omega_max);
        let a = Allocation::ThrustPriority.allocate(&m, &u);
        // Limits, always and exactly.
        prop_assert!(in_range(&a.omega_sq, lo, hi), "{:?}", a.omega_sq);
        let out = forward(&p, &a.omega_sq);
        let feasible = in_range(&inverse(&p, &u), lo, hi);
        prop_assert_eq!(a.saturated, !feasible);
        if feasible {
            prop_assert_eq!(a.omega_sq, inverse(&p, &u));
            return Ok(());
        }
        let u1_ok = u[0] >= 4.0 * p.k * lo && u[0] <= 4.0 * p.k * hi;
        if !u1_ok {
            // U₁ clamped into the feasible thrust range first.
            let want = u[0].clamp(4.0 * p.k * lo, 4.0 * p.k * hi);
            prop_assert!((out[0] - want).abs() <= 1e-12 * 4.0 * p.k * hi, "{} vs {}", out[0], want);
            return Ok(());
        }
        // U₁ kept.
        prop_assert!((out[0] - u[0]).abs() <= 1e-12 * 4.0 * p.k * hi, "U1 {} vs {}", out[0], u[0]);
        // A rotor at a limit (up to rounding): what makes a scaling factor the largest one.
        let at_limit = a.omega_sq.iter().any(|v| (v - lo).abs() <= 1e-9 * hi || (v - hi).abs() <= 1e-9 * hi);
        let torque_tol = 1e-9 * p.l * p.k * hi;
        // The largest λ₄ of a scan of [0, 1] for which the command with λ₄U₄ is feasible.
        const SCAN: u32 = 4096;
        let scanned = (0..=SCAN)
            .rev()
            .map(|j| f64::from(j) / f64::from(SCAN))
            .find(|l| in_range(&inverse(&p, &[u[0], u[1], u[2], l * u[3]]), lo, hi));
        let kept = (out[1] - u[1]).abs() <= torque_tol && (out[2] - u[2]).abs() <= torque_tol;
        // A feasible interval narrower than the scan's grid may be missed by the scan; the
        // allocation may then keep roll and pitch too (checked like a found one).
        if scanned.is_some() || (kept && out[3].abs() > 1e-9 * p.b * hi) {
            // Roll and pitch kept, yaw scaled down by the largest feasible λ₄ < 1.
            prop_assert!(kept, "U2 {} vs {}, U3 {} vs {}", out[1], u[1], out[2], u[2]);
            let lam4 = if u[3] != 0.0 { out[3] / u[3] } else { 0.0 };
            prop_assert!((-1e-9..=1.0 + 1e-9).contains(&lam4), "λ4 = {}", lam4);
            prop_assert!(at_limit, "λ4 = {} not maximal: {:?}", lam4, a.omega_sq);
            if let Some(l) = scanned {
                prop_assert!(lam4 >= l - 1e-9, "λ4 = {} below the feasible {}", lam4, l);
            }
        } else {
            // Yaw given up entirely, roll and pitch scaled together by a maximal λ.
            prop_assert!(out[3].abs() <= 1e-9 * p.b * hi, "U4 = {}", out[3]);
            let big = if u[1].abs() > u[2].abs() { 1 } else { 2 };
            let lam = out[big] / u[big];
            prop_assert!((-1e-9..1.0).contains(&lam), "λ = {}", lam);
            let other = 3 - big;
            prop_assert!((out[other] - lam * u[other]).abs() <= torque_tol, "direction kept");
            prop_assert!(at_limit, "λ = {} not maximal", lam);
        }
    }

    #[test]
    fn every_allocation_stays_in_range_and_efficiency_only_scales_rotors(
        (u, plausible) in command(),
        eta in prop::array::uniform4(0.05f64..=1.0),
        tp in any::<bool>(),
    ) {
        let p = params(plausible);
        let m = Mixer::new(&p, OmegaPhiDef::NetSpinPlusZ);
        let (lo, hi) = (p.omega_min * p.omega_min, p.omega_max * p.omega_max);
        let allocation = if tp { Allocation::ThrustPriority } else { Allocation::Clamp };
        let a = allocation.allocate(&m, &u);
        prop_assert!(in_range(&a.omega_sq, lo, hi));
        // The efficiency fault: rotor i's Ω² counts ηᵢ times in eq. (2).
        let model = ActuatorModel::RotorLimited { allocation, efficiency: eta };
        let got = model.apply(&m, &u).u;
        let mut scaled = a.omega_sq;
        for i in 0..4 {
            scaled[i] *= eta[i];
        }
        let want = forward(&p, &scaled);
        for i in 0..4 {
            prop_assert!((got[i] - want[i]).abs() <= 1e-12 * (1.0 + want[i].abs()) * 4.0 * p.k * hi);
        }
    }
}

#[test]
fn rotor_dynamics_derivative_is_the_first_order_lag_and_omega_phi_the_net_spin() {
    let p = VehicleParams::plausible_k();
    let m = Mixer::new(&p, OmegaPhiDef::NetSpinPlusZ);
    let tau = [0.02, 0.03, 0.04, 0.05];
    let model = ActuatorModel::RotorDynamics {
        tau_m: tau,
        allocation: Allocation::ThrustPriority,
        efficiency: [1.0, 1.0, 1.0, 0.8],
    };
    // Hover command of 1.5 kg: Ω_cmd = √(m g/4k) on every rotor (spec §1.6: ≈ 497 rad/s).
    let u = [1.5 * p.g, 0.0, 0.0, 0.0];
    let cmd = (1.5 * p.g / (4.0 * p.k)).sqrt();
    let omega = [400.0, 450.0, 500.0, 550.0];
    let r = model.respond(&m, &u, 123.0, &omega);
    for i in 0..4 {
        let want = (cmd - omega[i]) / tau[i];
        assert!((r.omega_dot[i] - want).abs() <= 1e-9 * want.abs(), "{i}");
    }
    // Ω_Φ = Ω₁ − Ω₂ + Ω₃ − Ω₄ of the actual rotors, not the controller's value.
    assert_eq!(r.omega_phi, 400.0 - 450.0 + 500.0 - 550.0);
    // U₁ = k(Ω₁² + Ω₂² + Ω₃² + 0.8·Ω₄²).
    let u1 =
        p.k * (400.0f64.powi(2) + 450.0f64.powi(2) + 500.0f64.powi(2) + 0.8 * 550.0f64.powi(2));
    assert!((r.u[0] - u1).abs() <= 1e-12 * u1);
    assert!(!r.saturated);
    // Starting speeds: the hover speeds of m g, where the lag is at rest exactly.
    let w0 = model.initial_rotor_speeds(&m, 1.5, p.g);
    assert!((w0[0] - cmd).abs() <= 1e-12 * cmd);
    assert_eq!(model.respond(&m, &u, 0.0, &w0).omega_dot, [0.0; 4]);
    // Models without rotor states keep the controller's Ω_Φ and have no rotor derivative.
    let ideal = ActuatorModel::Ideal.respond(&m, &u, 123.0, &omega);
    assert_eq!(
        (ideal.u, ideal.omega_dot, ideal.omega_phi),
        (u, [0.0; 4], 123.0)
    );
}
