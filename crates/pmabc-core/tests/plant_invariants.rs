//! Plant, mixer and actuator invariants (spec §1.2, §1.3, §1.5 gaps 3-4, §1.7), derived from
//! the spec's equations and from first principles, never from the code's output.
//!
//! What is proved, and why each tolerance is what it is:
//!
//! * **Transcription.** `model::plant::derivative` equals an independent transcription of
//!   eq. (3)+E1 (`common::spec_plant_rhs`) for random states, commands, Ω_Φ, disturbances
//!   and asymmetric inertias. Both evaluate the same formulas in a possibly different order,
//!   so they agree to a few ulps of the largest term in each row: tolerance
//!   `1e-12·(1 + Σ|terms|)`.
//! * **Hover equilibrium.** U₁ = m·g, zero torques, level, zero rates, no disturbance ⇒ every
//!   derivative is exactly 0 (`assert_eq!`): cos 0 = 1 and sin 0 = 0 exactly, and
//!   (m g)/m·1 − g is exact for the masses used here, checked below rather than assumed.
//! * **Free fall.** U = 0 ⇒ z̈ = −g exactly, ẍ = ÿ = 0 exactly, and, with equal inertias and
//!   Ω_Φ = 0, zero angular accelerations exactly (every term is a product with an exact 0).
//! * **Torque-free rotation, equal inertias, Ω_Φ = 0:** rates stay constant (angular
//!   accelerations exactly 0) for random rates: a₁ = a₃ = a₅ = 0 exactly when I_x = I_y = I_z.
//! * **Gyroscopic terms.** With I_m > 0 the rotor torque is −ω × h_r, h_r = I_mΩ_Φe_z
//!   (spec §1.5 gap 3). The cross product is built here, divided by the inertia, and compared
//!   with the plant (relative 1e-12, a few roundings); plus one case worked out by hand
//!   (φ̈ = −(I_m/I_x)Ω_Φθ̇ with I_m/I_x = 8.5e-4/0.0085136 = 0.09984025…).
//! * **Thrust direction.** For random angles `thrust_direction(.., Standard)` has unit norm
//!   (|‖e‖² − 1| ≤ 1e-14: a sum of three products of sines and cosines, each rounded) and equals
//!   R_z(ψ)R_y(θ)R_x(φ)e₃ built here from the three elementary rotation matrices (1e-14 per
//!   component, same reason).
//! * **Mixer.** forward∘inverse = identity over realistic U and inverse∘forward = identity over
//!   feasible rotor speeds. The maps are linear with coefficients k, lk, b that differ by
//!   orders of magnitude, so the bound is 1e-12 relative to the scale of each side.
//! * **Ω_Φ** (FromU1U4): exactly 0 at hover, negative for U₄ > 0 (rotors 2, 4, which spin
//!   about −z_b, speed up), and ≈ −U₄/(2bΩ̄). The Taylor remainder of
//!   √(A−u) − √(A+u) = −u/√A·(1 + (u/A)²/8 + …) bounds the relative error by (u/A)²/4 for
//!   |u/A| ≤ 0.2, which is the tolerance used; it also equals 2(√(A−u) − √(A+u)) computed
//!   here from the inverse mixer of spec §1.3.
//! * **RotorLimited** never yields rotor speeds outside [Ω_min, Ω_max] (up to the rounding of
//!   a mixer round trip, 1e-9·Ω_max²) and is the identity (1e-12 relative) for feasible
//!   commands.
//! * **External injection** enters as F/m and τ/I (1e-12 relative to the terms involved).
//!
//! Case counts: 256 per proptest (the default), cheap (a few µs each).

mod common;

use common::{asymmetric, spec_plant_rhs};
use pmabc_core::model::plant::{derivative, thrust_direction};
use pmabc_core::model::{
    ActuatorModel, ExternalInputs, Mixer, OmegaPhiDef, PlantOptions, PlantState, VehicleParams,
    YAccelSign,
};
use proptest::prelude::*;

fn deriv(
    p: &VehicleParams,
    mass: f64,
    x: &PlantState,
    u: &[f64; 4],
    om: f64,
    ext: &ExternalInputs,
) -> PlantState {
    derivative(
        &p.coeffs(),
        p,
        &PlantOptions::default(),
        mass,
        x,
        u,
        om,
        ext,
    )
}

fn matmul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                c[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    c
}

/// R = R_z(ψ)·R_y(θ)·R_x(φ), the ZYX (yaw-pitch-roll) body-to-inertial rotation.
fn r_zyx(phi: f64, theta: f64, psi: f64) -> [[f64; 3]; 3] {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]];
    let ry = [[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]];
    let rz = [[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]];
    matmul(&rz, &matmul(&ry, &rx))
}

fn plant_state() -> impl Strategy<Value = PlantState> {
    (
        prop::array::uniform6(-10.0f64..10.0),
        (
            -1.4f64..1.4,
            -20.0f64..20.0,
            -1.4f64..1.4,
            -20.0f64..20.0,
            -3.2f64..3.2,
            -20.0f64..20.0,
        ),
    )
        .prop_map(|(a, (f, df, t, dt, s, ds))| {
            [a[0], a[1], a[2], a[3], a[4], a[5], f, df, t, dt, s, ds]
        })
}

fn level_hover(m: f64, p: &VehicleParams) -> (PlantState, [f64; 4]) {
    let mut x = [0.0; 12];
    // Position and yaw are arbitrary at hover: they do not enter any derivative.
    x[0] = 3.0;
    x[2] = -2.0;
    x[4] = 7.5;
    x[10] = 1.1;
    (x, [m * p.g, 0.0, 0.0, 0.0])
}

#[test]
fn hover_is_an_exact_equilibrium() {
    for p in [
        VehicleParams::table1(),
        asymmetric(),
        VehicleParams::plausible_k(),
    ] {
        for m_p in [0.0, 1.0, 0.37] {
            let m = p.m_o + m_p;
            let (mut x, u) = level_hover(m, &p);
            x[10] = 0.0;
            // Hover thrust per spec §1.6 gives Ω_Φ = 0 (checked in its own test); use it.
            let mixer = Mixer::new(&p, OmegaPhiDef::NetSpinPlusZ);
            let om = mixer.omega_phi_from_u1u4(u[0], u[3]);
            assert_eq!(om, 0.0);
            let dx = deriv(&p, m, &x, &u, om, &ExternalInputs::default());
            // (m·g)/m may differ from g by one rounding; the exactness claim is only
            // meaningful when it does not, so check that precondition explicitly.
            if u[0] / m == p.g {
                assert_eq!(dx, [0.0; 12], "p = {p:?}, m_p = {m_p}");
            } else {
                assert!(dx[5].abs() <= 2.0 * f64::EPSILON * p.g);
                assert_eq!([dx[0], dx[1], dx[2], dx[3], dx[4]], [0.0; 5]);
                assert_eq!(dx[6..], [0.0; 6]);
            }
        }
    }
    // The Table 1 masses of the spec (1.5 kg and 2.5 kg) are exact cases.
    let p = VehicleParams::table1();
    for m in [1.5, 2.5] {
        let (x, u) = level_hover(m, &p);
        assert_eq!(u[0] / m, p.g);
        assert_eq!(
            deriv(&p, m, &x, &u, 0.0, &ExternalInputs::default()),
            [0.0; 12]
        );
    }
}

proptest! {
    #[test]
    fn derivative_matches_independent_transcription(
        x in plant_state(),
        u in (1.0f64..50.0, -3.0f64..3.0, -3.0f64..3.0, -20.0f64..20.0),
        om in -3000.0f64..3000.0,
        rho in prop::array::uniform3(-2.0f64..2.0),
        rec in prop::array::uniform2(0.0f64..40.0),
        m_p in 0.0f64..2.0,
        asym in any::<bool>(),
    ) {
        let p = if asym { asymmetric() } else { VehicleParams::table1() };
        let u = [u.0, u.1, u.2, u.3];
        let m = p.m_o + m_p;
        let ext = ExternalInputs { rho, recoil: rec, ..Default::default() };
        let got = deriv(&p, m, &x, &u, om, &ext);
        let want = spec_plant_rhs(&p, m, &x, &u, om, rho, rec);
        // Scale of each row: the sum of the magnitudes of its terms.
        let scale_rot = (x[7].abs() + x[9].abs()) * (x[9].abs() + x[11].abs() + om.abs())
            + u[1].abs().max(u[2].abs()).max(u[3].abs()) / p.ix.min(p.iy).min(p.iz)
            + 45.0;
        for i in 0..12 {
            let s = if i >= 6 { scale_rot } else { u[0] / m + p.g + x[i].abs() + 1.0 };
            prop_assert!((got[i] - want[i]).abs() <= 1e-12 * s, "row {}: {} vs {}", i, got[i], want[i]);
        }
    }

    #[test]
    fn free_fall(
        x in plant_state(),
    ) {
        // U = 0: ẍ = ÿ = 0, z̈ = −g, whatever the attitude. With equal inertias and Ω_Φ = 0
        // the angular accelerations are 0 as well, for any rates.
        let p = VehicleParams::table1();
        let dx = deriv(&p, p.m_o, &x, &[0.0; 4], 0.0, &ExternalInputs::default());
        prop_assert_eq!(dx[1], 0.0);
        prop_assert_eq!(dx[3], 0.0);
        prop_assert_eq!(dx[5], -p.g);
        prop_assert_eq!([dx[7], dx[9], dx[11]], [0.0; 3]);
        // Kinematic rows: ẋ_pos = velocity, angle rates = rates.
        for i in [0, 2, 4, 6, 8, 10] {
            prop_assert_eq!(dx[i], x[i + 1]);
        }
    }

    #[test]
    fn torque_free_rotation_keeps_rates_with_equal_inertias(
        x in plant_state(),
        u1 in 0.0f64..50.0,
    ) {
        let p = VehicleParams::table1();
        assert!(p.ix == p.iy && p.iy == p.iz);
        let dx = deriv(&p, p.m_o, &x, &[u1, 0.0, 0.0, 0.0], 0.0, &ExternalInputs::default());
        prop_assert_eq!([dx[7], dx[9], dx[11]], [0.0; 3]);
    }

    #[test]
    fn gyroscopic_torque_is_minus_omega_cross_rotor_momentum(
        rates in prop::array::uniform3(-20.0f64..20.0),
        om in -5000.0f64..5000.0,
    ) {
        // Equal inertias so that the only rotational terms are the gyroscopic ones.
        let p = VehicleParams::table1();
        let mut x = [0.0; 12];
        x[7] = rates[0];
        x[9] = rates[1];
        x[11] = rates[2];
        let dx = deriv(&p, p.m_o, &x, &[p.m_o * p.g, 0.0, 0.0, 0.0], om, &ExternalInputs::default());
        // τ = −ω × h_r, h_r = (0, 0, I_m Ω_Φ), with p ≈ φ̇, q ≈ θ̇, r ≈ ψ̇ (spec §1.1).
        let h = p.i_m * om;
        let w = rates;
        let cross = [w[1] * h, -w[0] * h, 0.0];
        let tau = [-cross[0], -cross[1], -cross[2]];
        let want = [tau[0] / p.ix, tau[1] / p.iy, tau[2] / p.iz];
        let got = [dx[7], dx[9], dx[11]];
        for i in 0..3 {
            prop_assert!((got[i] - want[i]).abs() <= 1e-12 * (1.0 + want[i].abs()), "{}: {} vs {}", i, got[i], want[i]);
        }
        // In the spec's notation: φ̈ = −a₂Ω_Φθ̇ and θ̈ = +a₄Ω_Φφ̇.
        prop_assert!((got[0] + p.i_m / p.ix * om * w[1]).abs() <= 1e-12 * (1.0 + got[0].abs()));
        prop_assert!((got[1] - p.i_m / p.iy * om * w[0]).abs() <= 1e-12 * (1.0 + got[1].abs()));
    }
}

#[test]
fn gyroscopic_terms_worked_by_hand() {
    // Table 1: I_m/I_x = 8.5e-4/0.0085136 = 0.0998402556...; Ω_Φ = 100 rad/s,
    // θ̇ = 0.5 rad/s ⇒ φ̈ = −0.0998402556·100·0.5 = −4.99201278 rad/s²;
    // φ̇ = −0.2 rad/s ⇒ θ̈ = +0.0998402556·100·(−0.2) = −1.99680511 rad/s².
    let p = VehicleParams::table1();
    let mut x = [0.0; 12];
    x[7] = -0.2;
    x[9] = 0.5;
    let dx = deriv(
        &p,
        p.m_o,
        &x,
        &[p.m_o * p.g, 0.0, 0.0, 0.0],
        100.0,
        &ExternalInputs::default(),
    );
    assert!((dx[7] - (-4.99201278)).abs() < 1e-7, "{}", dx[7]);
    assert!((dx[9] - (-1.99680511)).abs() < 1e-7, "{}", dx[9]);
    assert_eq!(dx[11], 0.0);
}

#[test]
fn asymmetric_euler_terms_worked_by_hand() {
    // I_y = 1.3 I_x, I_z = 1.8 I_x: a₁ = (1.3 − 1.8) = −0.5, a₃ = (1.8 − 1)/1.3 = 0.615384…,
    // a₅ = (1 − 1.3)/1.8 = −0.16666…. Rates (φ̇, θ̇, ψ̇) = (1, 2, 3), Ω_Φ = 0, U = hover:
    // φ̈ = −0.5·2·3 = −3, θ̈ = 0.6153846·1·3 = 1.8461538, ψ̈ = −0.1666667·1·2 = −0.3333333.
    let p = asymmetric();
    let mut x = [0.0; 12];
    x[7] = 1.0;
    x[9] = 2.0;
    x[11] = 3.0;
    let dx = deriv(
        &p,
        p.m_o,
        &x,
        &[p.m_o * p.g, 0.0, 0.0, 0.0],
        0.0,
        &ExternalInputs::default(),
    );
    assert!((dx[7] + 3.0).abs() < 1e-12);
    assert!((dx[9] - 1.846_153_846_153_846).abs() < 1e-12);
    assert!((dx[11] + 0.333_333_333_333_333).abs() < 1e-12);
}

proptest! {
    #[test]
    fn thrust_direction_is_the_unit_vector_r_e3(
        phi in -1.56f64..1.56,
        theta in -1.56f64..1.56,
        psi in -3.15f64..3.15,
    ) {
        let e = thrust_direction(phi, theta, psi, YAccelSign::Standard);
        let n2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        prop_assert!((n2 - 1.0).abs() <= 1e-14, "|e|² = {}", n2);
        let r = r_zyx(phi, theta, psi);
        let re3 = [r[0][2], r[1][2], r[2][2]];
        for i in 0..3 {
            prop_assert!((e[i] - re3[i]).abs() <= 1e-14, "{}: {} vs {}", i, e[i], re3[i]);
        }
        // The plant's translational rows are (U₁/m)·R e₃ − g e_z.
        let p = VehicleParams::table1();
        let mut x = [0.0; 12];
        x[6] = phi;
        x[8] = theta;
        x[10] = psi;
        let dx = deriv(&p, 2.0, &x, &[20.0, 0.0, 0.0, 0.0], 0.0, &ExternalInputs::default());
        prop_assert!((dx[1] - 10.0 * re3[0]).abs() <= 1e-13);
        prop_assert!((dx[3] - 10.0 * re3[1]).abs() <= 1e-13);
        prop_assert!((dx[5] - (10.0 * re3[2] - p.g)).abs() <= 1e-13);
    }

    #[test]
    fn mixer_round_trips(
        u1 in 5.0f64..48.0,
        u2 in -2.76f64..2.76,
        u3 in -2.76f64..2.76,
        u4 in -21.0f64..21.0,
        w2 in prop::array::uniform4(0.0f64..(9077.0 * 9077.0)),
        plausible in any::<bool>(),
    ) {
        let p = if plausible { VehicleParams::plausible_k() } else { VehicleParams::table1() };
        let m = Mixer::new(&p, OmegaPhiDef::NetSpinPlusZ);
        let u = [u1, u2, u3, u4];
        let back = m.forward(&m.inverse(&u));
        // Scale: the largest squared speed the inverse forms, mapped back through each row.
        let w2max = u1 / (4.0 * p.k) + u2.abs().max(u3.abs()) / (2.0 * p.l * p.k) + u4.abs() / (4.0 * p.b);
        let scale = [4.0 * p.k * w2max, 2.0 * p.l * p.k * w2max, 2.0 * p.l * p.k * w2max, 4.0 * p.b * w2max];
        for i in 0..4 {
            prop_assert!((back[i] - u[i]).abs() <= 1e-12 * scale[i], "U{}: {} vs {}", i + 1, back[i], u[i]);
        }
        let w2b = m.inverse(&m.forward(&w2));
        let wmax = w2.iter().cloned().fold(0.0, f64::max);
        for i in 0..4 {
            prop_assert!((w2b[i] - w2[i]).abs() <= 1e-12 * wmax, "Ω{}²", i + 1);
        }
    }
}

#[test]
fn mixer_rows_match_spec_geometry() {
    // One rotor at a time, Ω² = 1e6, against τ = r × F built here from the "+" geometry of
    // spec §1.3 (z_b up): rotor 1 at −x_b, 2 at −y_b, 3 at +x_b, 4 at +y_b; thrust F = kΩ²e_z;
    // rotors 1, 3 spin about +z_b and 2, 4 about −z_b, so the drag reaction on the body is
    // −s·bΩ²e_z with s = +1, −1, +1, −1. Thrust row: kΣΩ² (E2: no l).
    let p = VehicleParams::table1();
    let m = Mixer::new(&p, OmegaPhiDef::NetSpinPlusZ);
    let w = 1e6;
    let pos = [
        [-p.l, 0.0, 0.0],
        [0.0, -p.l, 0.0],
        [p.l, 0.0, 0.0],
        [0.0, p.l, 0.0],
    ];
    let spin = [1.0, -1.0, 1.0, -1.0];
    for i in 0..4 {
        let f = [0.0, 0.0, p.k * w];
        let r = pos[i];
        let tau = [
            r[1] * f[2] - r[2] * f[1],
            r[2] * f[0] - r[0] * f[2],
            r[0] * f[1] - r[1] * f[0] - spin[i] * p.b * w,
        ];
        let want = [f[2], tau[0], tau[1], tau[2]];
        let mut w2 = [0.0; 4];
        w2[i] = w;
        let u = m.forward(&w2);
        for j in 0..4 {
            assert!(
                (u[j] - want[j]).abs() <= 1e-15 * (1.0 + want[j].abs()),
                "rotor {} row {}: {} vs {}",
                i + 1,
                j + 1,
                u[j],
                want[j]
            );
        }
    }
}

#[test]
fn omega_phi_at_hover_and_sign_for_positive_yaw_torque() {
    for p in [VehicleParams::table1(), VehicleParams::plausible_k()] {
        let m = Mixer::new(&p, OmegaPhiDef::NetSpinPlusZ);
        for mass in [1.5, 2.5, 1.93] {
            assert_eq!(m.omega_phi_from_u1u4(mass * p.g, 0.0), 0.0);
            // All four hover speeds equal: the net spin Ω₁ − Ω₂ + Ω₃ − Ω₄ is 0 for any U₂, U₃
            // too only to second order; at U₂ = U₃ = 0 it is exactly 0.
            assert_eq!(m.omega_phi_from_u(&[mass * p.g, 0.0, 0.0, 0.0]), 0.0);
            for u4 in [1e-4, 0.01, 0.3] {
                assert!(m.omega_phi_from_u1u4(mass * p.g, u4) < 0.0);
                assert!(m.omega_phi_from_u1u4(mass * p.g, -u4) > 0.0);
            }
        }
        let mb = Mixer {
            def: OmegaPhiDef::Bouabdallah,
            ..m
        };
        let a = m.omega_phi_from_u1u4(20.0, 0.05);
        assert_eq!(mb.omega_phi_from_u1u4(20.0, 0.05), -a);
    }
}

proptest! {
    #[test]
    fn omega_phi_near_hover_is_minus_u4_over_2b_omega_bar(
        u1 in 10.0f64..40.0,
        ratio in -0.2f64..0.2,
        plausible in any::<bool>(),
    ) {
        let p = if plausible { VehicleParams::plausible_k() } else { VehicleParams::table1() };
        let m = Mixer::new(&p, OmegaPhiDef::NetSpinPlusZ);
        // u/A = ratio with A = U₁/(4k), u = U₄/(4b).
        let a = u1 / (4.0 * p.k);
        let u4 = ratio * a * 4.0 * p.b;
        let om = m.omega_phi_from_u1u4(u1, u4);
        let omega_bar = a.sqrt();
        // Independent exact value from the inverse mixer at U₂ = U₃ = 0 (spec §1.3):
        // Ω₁² = Ω₃² = A − u, Ω₂² = Ω₄² = A + u, Ω_Φ = Ω₁ − Ω₂ + Ω₃ − Ω₄ (no rotor saturates:
        // (1.2·A) ≤ 40/(4k)·1.2 < Ω_max² for both parameter sets is checked here).
        let u = u4 / (4.0 * p.b);
        prop_assume!(a + u.abs() < p.omega_max * p.omega_max);
        let exact = 2.0 * ((a - u).sqrt() - (a + u).sqrt());
        prop_assert!((om - exact).abs() <= 1e-9 * (1.0 + exact.abs()), "{} vs {}", om, exact);
        let approx = -u4 / (2.0 * p.b * omega_bar);
        if ratio != 0.0 {
            prop_assert!(om.signum() == -ratio.signum());
        }
        let rel = ((om - approx) / approx).abs();
        prop_assert!(approx == 0.0 || rel <= ratio * ratio / 4.0 + 1e-9, "rel {} at u/A = {}", rel, ratio);
    }

    #[test]
    fn rotor_limited_stays_in_the_speed_range(
        u1 in -20.0f64..120.0,
        u2 in -10.0f64..10.0,
        u3 in -10.0f64..10.0,
        u4 in -60.0f64..60.0,
        plausible in any::<bool>(),
    ) {
        let p = if plausible { VehicleParams::plausible_k() } else { VehicleParams::table1() };
        let m = Mixer::new(&p, OmegaPhiDef::NetSpinPlusZ);
        let u = [u1, u2, u3, u4];
        let out = ActuatorModel::RotorLimited { allocation: Default::default(), efficiency: [1.0; 4] }.apply(&m, &u);
        let w2 = m.inverse(&out.u);
        let (lo, hi) = (p.omega_min * p.omega_min, p.omega_max * p.omega_max);
        for (i, v) in w2.iter().enumerate() {
            prop_assert!(*v >= lo - 1e-9 * hi && *v <= hi * (1.0 + 1e-9), "rotor {}: Ω² = {}", i + 1, v);
        }
        // Feasible commands (every Ω² of the inverse mixer within the range, independently
        // formed here from spec §1.3) pass unchanged and are not flagged.
        let t = u1 / (4.0 * p.k);
        let r = u2 / (2.0 * p.l * p.k);
        let q = u3 / (2.0 * p.l * p.k);
        let y = u4 / (4.0 * p.b);
        let mine = [t + q - y, t - r + y, t - q - y, t + r + y];
        let feasible = mine.iter().all(|v| *v >= lo && *v <= hi);
        prop_assert_eq!(out.saturated, !feasible);
        if feasible {
            for (i, (got, want)) in out.u.iter().zip(u.iter()).enumerate() {
                prop_assert!((got - want).abs() <= 1e-12 * (1.0 + want.abs() + u1), "U{}", i + 1);
            }
        }
        // Ideal is always the identity.
        prop_assert_eq!(ActuatorModel::Ideal.apply(&m, &u).u, u);
    }

    #[test]
    fn external_force_and_torque_enter_as_f_over_m_and_tau_over_i(
        x in plant_state(),
        force in prop::array::uniform3(-50.0f64..50.0),
        torque in prop::array::uniform3(-1.0f64..1.0),
        m_p in 0.0f64..2.0,
    ) {
        let p = asymmetric();
        let m = p.m_o + m_p;
        let u = [20.0, 0.1, -0.2, 0.05];
        let base = deriv(&p, m, &x, &u, 300.0, &ExternalInputs::default());
        let ext = ExternalInputs { force, torque, ..Default::default() };
        let with = deriv(&p, m, &x, &u, 300.0, &ext);
        let d_lin = [with[1] - base[1], with[3] - base[3], with[5] - base[5]];
        let d_ang = [with[7] - base[7], with[9] - base[9], with[11] - base[11]];
        let inert = [p.ix, p.iy, p.iz];
        for i in 0..3 {
            let s = 1e-12 * (1.0 + base[2 * i + 1].abs() + (force[i] / m).abs());
            prop_assert!((d_lin[i] - force[i] / m).abs() <= s);
            let s = 1e-12 * (1.0 + base[2 * i + 7].abs() + 25.0 / inert[i]);
            prop_assert!((d_ang[i] - torque[i] / inert[i]).abs() <= s);
        }
        for i in [0, 2, 4, 6, 8, 10] {
            prop_assert_eq!(with[i], base[i]);
        }
    }
}
