//! Contracts of the PMABC controller (spec §2, §4.5, §8), checked from the spec's text and
//! equations.
//!
//! What is proved, and why each tolerance is what it is:
//!
//! * **Hover equilibrium.** Level, zero rates, references equal to the state, every estimate at
//!   its true value in the law's own parameterisation (β_θ3 = −I_m under the printed pitch gyro
//!   sign, spec §2.6 P1; β_z2 = m_p/Δ_z = m_p at level for the split structure, m̂_p = m_p for
//!   the unified one; ϱ̂ = χ̂ = 0; filters at their steady values) gives, for every preset,
//!   with and without the position loop:
//!   U₂ = U₃ = U₄ = 0 and Ω_Φ = 0 *exactly* (every term is a product with an exact 0);
//!   U₁ = m·g, m = m_o + m_p, to 2 ulps (U_o + U_p = m_o·g + m_p·g is a sum of two rounded
//!   products, exactly m·g only by luck); plant derivative 0 (z̈ to 2 ulps of g, the rest
//!   exactly); and a controller derivative of 0 (attitude estimates exactly; the mass and filter
//!   slots to 1e-12, since the oracle z̈ and y_f see that one ulp).
//! * **Presets.** Each preset's switches equal the spec §8 table, field by field, typed in
//!   here from the table (and from §2.4, §6.2, §6.4 for the values the table names only in
//!   prose: ball radius 1.5, ε = 0.1, τ_f = 5 ms, κ = 1), independently of presets.rs. The
//!   gains equal Table 2 as mapped in spec §4.5.
//! * **Flight builder.** `Pmabc::for_flight` rejects every preset that reads the truth
//!   (`Literal`, `Faithful`, `Corrected`: oracle signs or accelerations) and accepts `Practical`
//!   (and `Abc`, whose pure gradient law needs no truth, spec §3); making any one switch of
//!   `Practical` an oracle gets it rejected.
//! * **Finiteness.** For ≥ 10,000 random extreme-but-finite inputs (states to ±1e6, angles near
//!   ±π/2, estimates and filter states to ±1e6, references to ±1e6, with and without the
//!   position loop) every preset returns a finite command, Ω_Φ, dxc and attitude reference,
//!   with either a truthful plant probe or the flight probe — and computes it, rather than
//!   falling back to the safe hover command (no intermediate can overflow at ±1e6). 10,000
//!   cases × (6 PMABC laws + the PID and SE(3) baselines on two vehicles) × 2 probes.
//! * **Discrete wrapper.** `Discrete::update` never stores a non-finite state, for extreme
//!   inputs and any dt (tiny, huge, 0, negative, NaN, ∞), and holds the state on a non-finite
//!   measurement.
//! * **Position inversion** (spec §2.9). When nothing is clipped, the thrust direction
//!   R(φ_c, θ_c, ψ)·e₃ has horizontal components exactly (u_x, u_y), for any ψ: with
//!   φ_c = asin(u_xS_ψ − u_yC_ψ) and θ_c = asin((u_xC_ψ + u_yS_ψ)/C_φc),
//!   e_x = S_θC_φC_ψ + S_φS_ψ = (u_xC_ψ + u_yS_ψ)C_ψ + (u_xS_ψ − u_yC_ψ)S_ψ = u_x and likewise
//!   e_y = u_y. u_x, u_y are computed here from §2.9. Tolerance 1e-14 (sin∘asin and a few
//!   products).

mod common;

use common::{asymmetric, true_betas, PlantProbe};
use pmabc_core::control::position::Position;
use pmabc_core::control::settings::*;
use pmabc_core::control::state::*;
use pmabc_core::control::{
    Backstepping, BacksteppingSettings, ControlLaw, CtrlState, Discrete, FlightProbe, Measurement,
    Pid, PidSettings, Pmabc, PmabcSettings, Preset, Probe, Ref3, Reference, Se3, Se3Settings,
    StatusFlags,
};
use pmabc_core::model::plant::thrust_direction;
use pmabc_core::model::{OmegaPhiDef, OmegaPhiEval, PlantState, QDef, VehicleParams, YAccelSign};
use proptest::prelude::*;
use std::sync::OnceLock;

// ---------------------------------------------------------------------------------------
// Hover

fn hover_state(p: &VehicleParams, law: &Pmabc, m_p: f64) -> CtrlState {
    let s = law.settings().switches;
    let (bp, mut bt, by) = true_betas(p);
    if s.pitch_gyro == PitchGyroSign::Paper {
        bt[2] = -bt[2];
    }
    let mut xc = law.initial_state();
    xc[BETA_PHI..BETA_PHI + 3].copy_from_slice(&bp);
    xc[BETA_THETA..BETA_THETA + 3].copy_from_slice(&bt);
    xc[BETA_PSI..BETA_PSI + 2].copy_from_slice(&by);
    // Level: Δ_z = 1, so β_z2 = m_p/Δ_z = m_p (split) and m̂_p = m_p (unified).
    xc[BETA_Z2] = m_p;
    // Steady filters: w = ż = 0, y_f = U₁Δ_z = m·g, dirty-derivative states = rates = 0.
    xc[MASS_W] = 0.0;
    xc[MASS_YF] = (p.m_o + m_p) * p.g;
    xc
}

#[test]
fn hover_with_true_estimates_is_an_exact_equilibrium() {
    for p in [VehicleParams::table1(), asymmetric()] {
        for preset in Preset::ALL {
            for structure in [AltitudeStructure::PaperSplit, AltitudeStructure::Unified] {
                for m_p in [0.0, 1.0, 0.37] {
                    for with_xy in [false, true] {
                        let mut s = PmabcSettings::preset(preset, p);
                        s.switches.alt_structure = structure;
                        let law = Pmabc::new(s).unwrap();
                        let xc = hover_state(&p, &law, m_p);
                        let x: PlantState =
                            [0.7, 0.0, -1.3, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.4, 0.0];
                        let r = Reference {
                            z: Ref3::hold(2.0),
                            phi: Ref3::hold(0.0),
                            theta: Ref3::hold(0.0),
                            psi: Ref3::hold(0.4),
                            xy: with_xy.then_some([Ref3::hold(0.7), Ref3::hold(-1.3)]),
                        };
                        let mut probe = PlantProbe::new(p, m_p, x);
                        let out = law.rhs(1.0, &Measurement::from_state(x), &xc, &r, &mut probe);
                        let what = format!("{preset:?} {structure:?} m_p={m_p} xy={with_xy}");
                        let mg = (p.m_o + m_p) * p.g;
                        assert!(
                            (out.cmd.u[0] - mg).abs() <= 2.0 * f64::EPSILON * mg,
                            "{what}: U₁ = {}",
                            out.cmd.u[0]
                        );
                        assert_eq!(out.cmd.u[1..], [0.0; 3], "{what}");
                        assert_eq!(out.cmd.omega_phi, 0.0, "{what}");
                        let dx = probe.dx.unwrap();
                        assert!(
                            dx[5].abs() <= 2.0 * f64::EPSILON * p.g,
                            "{what}: z̈ = {}",
                            dx[5]
                        );
                        for i in [0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 11] {
                            assert_eq!(dx[i], 0.0, "{what}: ẋ[{i}]");
                        }
                        for i in BETA_PHI..BETA_Z2 {
                            assert_eq!(out.dxc[i], 0.0, "{what}: dxc[{i}]");
                        }
                        for i in BETA_Z2..NC {
                            assert!(
                                out.dxc[i].abs() <= 1e-12,
                                "{what}: dxc[{i}] = {}",
                                out.dxc[i]
                            );
                        }
                        assert!(!out
                            .flags
                            .contains(pmabc_core::control::StatusFlags::NONFINITE_OUTPUT));
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Presets against the spec §8 table

#[test]
fn preset_switches_match_the_spec_table() {
    use AlphaDotForm as A;
    use DiForm as D;
    use SignSource as S;
    let std_unweighted = ProjectionMode::Standard { weighted: false };
    for preset in Preset::ALL {
        let s = preset.switches();
        let name = format!("{preset:?}");
        // Rows of the §8 table, column by column.
        let (
            alpha,
            di,
            sign,
            mass_sign,
            accel,
            dist,
            proj,
            reproject,
            bounds,
            update,
            gyro,
            pos,
            yacc,
        ) = match preset {
            Preset::Literal => (
                A::PaperMixed,
                Some(D::PaperLiteral),
                Some(S::Oracle),
                Some(S::Estimate),
                Some(AccelSource::Oracle),
                DistEstLaw::PaperPitchYaw { oracle_sign: true },
                ProjectionMode::PaperLiteral,
                false,
                MassBounds::Interval { lo: -2.0, hi: 2.0 },
                AltUpdateSign::PaperLiteral,
                PitchGyroSign::Paper,
                PositionToAngle::Paper,
                YAccelSign::Paper,
            ),
            Preset::Faithful => (
                A::Corrected,
                Some(D::PaperLiteral),
                Some(S::Oracle),
                Some(S::Estimate),
                Some(AccelSource::Oracle),
                DistEstLaw::PaperPitchYaw { oracle_sign: true },
                std_unweighted,
                true,
                MassBounds::Interval { lo: 0.0, hi: 2.0 },
                AltUpdateSign::Corrected,
                PitchGyroSign::Paper,
                PositionToAngle::Corrected,
                YAccelSign::Standard,
            ),
            Preset::Corrected => (
                A::Corrected,
                Some(D::LyapunovConsistent),
                Some(S::Oracle),
                Some(S::Oracle),
                Some(AccelSource::Oracle),
                DistEstLaw::Corrected,
                std_unweighted,
                true,
                MassBounds::Interval { lo: 0.0, hi: 2.0 },
                AltUpdateSign::Corrected,
                PitchGyroSign::Corrected,
                PositionToAngle::Corrected,
                YAccelSign::Standard,
            ),
            Preset::Practical => (
                A::Corrected,
                Some(D::LyapunovConsistent),
                Some(S::Nominal),
                None, // "(composite)": checked below
                Some(AccelSource::DirtyDerivative { tau: 0.005 }),
                DistEstLaw::Corrected,
                ProjectionMode::Smooth { eps: 0.1 },
                true,
                MassBounds::Interval { lo: 0.0, hi: 2.0 },
                AltUpdateSign::Corrected,
                PitchGyroSign::Corrected,
                PositionToAngle::Corrected,
                YAccelSign::Standard,
            ),
            // "as the compared preset" / "same": the default Corrected; "–" where unused.
            Preset::Abc => (
                A::Corrected,
                Some(D::Off),
                None,
                None,
                None,
                DistEstLaw::Corrected,
                ProjectionMode::Off,
                false,
                MassBounds::None,
                AltUpdateSign::Corrected,
                PitchGyroSign::Corrected,
                PositionToAngle::Corrected,
                YAccelSign::Standard,
            ),
        };
        assert_eq!(s.alpha_dot, alpha, "{name}: AlphaDotForm");
        if let Some(d) = di {
            assert_eq!(s.di, d, "{name}: DiForm (attitude)");
        }
        if let Some(x) = sign {
            assert_eq!(s.sign, x, "{name}: SignSource (attitude)");
        }
        if let Some(x) = mass_sign {
            assert_eq!(s.mass_sign, x, "{name}: SignSource (mass)");
        }
        if let Some(x) = accel {
            assert_eq!(s.accel, x, "{name}: AccelSource");
        }
        assert_eq!(s.dist, dist, "{name}: DistEstLaw");
        assert_eq!(s.projection, proj, "{name}: ProjectionMode");
        assert_eq!(s.reproject, reproject, "{name}: re-projection clamp");
        assert_eq!(s.mass_bounds, bounds, "{name}: mass bounds");
        assert_eq!(
            s.alt_structure,
            AltitudeStructure::PaperSplit,
            "{name}: AltitudeStructure"
        );
        assert_eq!(s.alt_update_sign, update, "{name}: AltUpdateSign");
        assert_eq!(s.pitch_gyro, gyro, "{name}: PitchGyroSign");
        assert_eq!(s.pos_to_angle, pos, "{name}: PositionToAngle");
        assert_eq!(preset.plant_y_accel(), yacc, "{name}: YAccelSign");
        assert_eq!(
            s.omega_phi_eval,
            OmegaPhiEval::FromU1U4,
            "{name}: OmegaPhiEval"
        );
        // §2.4 [A]: β_M = 1.5‖β‖ (the ball; Box is an option).
        assert_eq!(
            s.set,
            ProjectionSet::Ball { radius_factor: 1.5 },
            "{name}: ProjectionSet"
        );
        // Mass DI and law: the DI row of the table; Practical uses the composite law of
        // §6.2 (κ = 1), which has no DI term; ABC has no DI (§3).
        match preset {
            Preset::Practical => {
                assert_eq!(
                    s.mass_law,
                    MassLaw::Composite { kappa: 1.0 },
                    "{name}: mass law"
                );
                assert_eq!(s.mass_di, D::Off, "{name}: composite replaces the mass DI");
                assert_ne!(
                    s.mass_sign,
                    S::Oracle,
                    "{name}: the practical mass law reads no truth"
                );
            }
            Preset::Abc => {
                assert_eq!(s.mass_law, MassLaw::Gradient);
                assert_eq!(s.mass_di, D::Off, "{name}: mass DI");
            }
            _ => {
                assert_eq!(s.mass_law, MassLaw::Gradient, "{name}: mass law");
                assert_eq!(s.mass_di, di.unwrap(), "{name}: mass DI follows the DI row");
            }
        }
        // Common to all presets (spec §8 "OmegaPhi" row; §1.5 gap 5 Q; Table 2 gains).
        let st = PmabcSettings::preset(preset, VehicleParams::table1());
        assert_eq!(st.omega_phi_def, OmegaPhiDef::NetSpinPlusZ, "{name}");
        assert_eq!(st.q_def, QDef::Eq3, "{name}");
        assert_eq!(st.m_p_max, 2.0, "{name}: §4.5 T6 m_p,max");
        assert!(st.validate().is_ok(), "{name}");
        table2_gains(&st, &name);
    }
}

/// Table 2 as mapped in spec §4.5 (typed in from the spec).
fn table2_gains(s: &PmabcSettings, name: &str) {
    let r = s.roll;
    assert_eq!((r.c1, r.c2), (20.0, 4.776), "{name} roll c");
    assert_eq!(r.gamma, [0.28, 4.98, 1.03], "{name} roll γ");
    assert_eq!(
        (r.gamma_rho, r.gamma_chi),
        (10.0, 1.32),
        "{name} roll γ_ϱ, γ_χ"
    );
    assert_eq!(r.kd, [0.045, 0.45, 0.35], "{name} roll kd");
    assert_eq!(r.ki, [0.1, 0.01, 0.01], "{name} roll ki");
    let p = s.pitch;
    assert_eq!((p.c1, p.c2), (20.0, 5.98), "{name} pitch c");
    assert_eq!(p.gamma, [1.98, 4.82, 1.03], "{name} pitch γ");
    assert_eq!(
        (p.gamma_rho, p.gamma_chi),
        (1.2, 1.32),
        "{name} pitch γ_ϱ, γ_χ"
    );
    assert_eq!(p.kd, [0.21, 0.41, 0.35], "{name} pitch kd");
    assert_eq!(p.ki, [0.00001, 0.001, 0.01], "{name} pitch ki (T5 kept)");
    let y = s.yaw;
    assert_eq!((y.c1, y.c2), (20.0, 2.8), "{name} yaw c");
    assert_eq!(y.gamma[..2], [12.98, 0.28], "{name} yaw γ");
    assert_eq!(y.gamma_rho, 10.0, "{name} yaw γ_ϱ (= γ_ψ3)");
    assert_eq!(y.kd[..2], [0.2, 0.99], "{name} yaw kd");
    assert_eq!(y.ki[..2], [0.1, 0.5], "{name} yaw ki");
    let z = s.altitude;
    assert_eq!(
        (z.c_z1, z.c_z2, z.gamma_z1),
        (4.9, 2.0, 1.1),
        "{name} altitude"
    );
    assert_eq!(
        (z.kd_z1, z.ki_z1),
        (4.8, 1.1),
        "{name} altitude kd, ki (Z5: index 1)"
    );
    assert_eq!(z.tau_m, 0.05, "{name} §6.2 τ_m");
    let x = s.position;
    assert_eq!(
        (x.c_x1, x.c_x2, x.c_y1, x.c_y2),
        (0.48, 5.0, 0.48, 5.0),
        "{name} position"
    );
    assert_eq!(
        (x.tilt_max, x.filter_wn, x.filter_zeta),
        (0.5, 50.0, 1.0),
        "{name} §4.5 T6"
    );
}

#[test]
fn for_flight_rejects_oracles_and_accepts_practical() {
    let p = VehicleParams::table1();
    for preset in [Preset::Literal, Preset::Faithful, Preset::Corrected] {
        assert!(
            Pmabc::for_flight(PmabcSettings::preset(preset, p)).is_err(),
            "{preset:?} must not fly"
        );
        assert!(
            Pmabc::new(PmabcSettings::preset(preset, p)).is_ok(),
            "{preset:?} must simulate"
        );
    }
    assert!(Pmabc::for_flight(PmabcSettings::preset(Preset::Practical, p)).is_ok());
    assert!(Pmabc::for_flight(PmabcSettings::preset(Preset::Abc, p)).is_ok());
    // Any single oracle switch in Practical gets it rejected.
    let oracle_variants: [fn(&mut Switches); 4] = [
        |s| s.sign = SignSource::Oracle,
        |s| s.accel = AccelSource::Oracle,
        |s| s.dist = DistEstLaw::PaperPitchYaw { oracle_sign: true },
        |s| {
            s.mass_di = DiForm::LyapunovConsistent;
            s.mass_sign = SignSource::Oracle;
        },
    ];
    for (k, f) in oracle_variants.iter().enumerate() {
        let mut s = PmabcSettings::preset(Preset::Practical, p);
        f(&mut s.switches);
        assert!(
            Pmabc::for_flight(s).is_err(),
            "oracle variant {k} accepted for flight"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Finiteness

fn laws() -> &'static Vec<Pmabc> {
    static LAWS: OnceLock<Vec<Pmabc>> = OnceLock::new();
    LAWS.get_or_init(|| {
        let mut v: Vec<Pmabc> = Preset::ALL
            .iter()
            .map(|pr| Pmabc::new(PmabcSettings::preset(*pr, VehicleParams::table1())).unwrap())
            .collect();
        let mut s = PmabcSettings::preset(Preset::Corrected, asymmetric());
        s.switches.alt_structure = AltitudeStructure::Unified;
        s.switches.projection = ProjectionMode::Standard { weighted: true };
        s.switches.set = ProjectionSet::Box {
            beta1: [0.5, 2.0],
            beta2: [-1.0, 1.0],
            beta3: [0.0, 5.0],
        };
        v.push(Pmabc::new(s).unwrap());
        // Levant's differentiator (its square root of |z₀ − f| meets the extreme values too).
        let mut s = PmabcSettings::preset(Preset::Practical, VehicleParams::table1());
        s.switches.accel = AccelSource::Levant { lipschitz: 1e3 };
        v.push(Pmabc::new(s).unwrap());
        v
    })
}

/// Extreme but finite values: huge, ordinary, tiny, zero, near ±π/2.
fn extreme() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -1e6f64..1e6,
        2 => -10.0f64..10.0,
        1 => -1e-9f64..1e-9,
        1 => Just(0.0),
        1 => (-1e-6f64..1e-6).prop_map(|d| std::f64::consts::FRAC_PI_2 + d),
        1 => (-1e-6f64..1e-6).prop_map(|d| -std::f64::consts::FRAC_PI_2 + d),
        1 => prop_oneof![Just(1e6), Just(-1e6)],
    ]
}

fn angle() -> impl Strategy<Value = f64> {
    prop_oneof![
        2 => -std::f64::consts::FRAC_PI_2..std::f64::consts::FRAC_PI_2,
        1 => (-1e-9f64..1e-9).prop_map(|d| std::f64::consts::FRAC_PI_2 + d),
        1 => (-1e-9f64..1e-9).prop_map(|d| -std::f64::consts::FRAC_PI_2 + d),
        1 => -1e6f64..1e6,
    ]
}

fn ref3() -> impl Strategy<Value = Ref3> {
    (extreme(), extreme(), extreme()).prop_map(|(r, rd, rdd)| Ref3 { r, rd, rdd })
}

prop_compose! {
    fn extreme_inputs()(
        a in prop::array::uniform6(extreme()),
        ang in prop::array::uniform3(angle()),
        rates in prop::array::uniform3(extreme()),
        xc in prop::collection::vec(extreme(), NC),
        refs in prop::array::uniform4(ref3()),
        xy in prop::option::of(prop::array::uniform2(ref3())),
        t in extreme(),
    ) -> (PlantState, CtrlState, Reference, f64) {
        let x = [a[0], a[1], a[2], a[3], a[4], a[5], ang[0], rates[0], ang[1], rates[1], ang[2], rates[2]];
        let mut c = [0.0; NC];
        c.copy_from_slice(&xc);
        (x, c, Reference { z: refs[0], phi: refs[1], theta: refs[2], psi: refs[3], xy }, t)
    }
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn check_finite<L: ControlLaw, P: Probe>(
    law: &L,
    x: &PlantState,
    xc: &CtrlState,
    r: &Reference,
    t: f64,
    probe: &mut P,
) -> Result<(), TestCaseError> {
    let out = law.rhs(t, &Measurement::from_state(*x), xc, r, probe);
    // Not merely the safe fallback: with every input within ±1e6 no intermediate can overflow
    // (the largest products are β̂ⱼYⱼ ~ 1e6·1e6·1e6), so the law must compute a real command.
    prop_assert!(
        !out.flags.contains(StatusFlags::NONFINITE_OUTPUT)
            && !out.flags.contains(StatusFlags::NONFINITE_INPUT),
        "fallback taken: {:?}",
        out.flags
    );
    prop_assert!(
        all_finite(&out.cmd.u) && out.cmd.omega_phi.is_finite(),
        "command {:?}",
        out.cmd
    );
    prop_assert!(all_finite(&out.dxc), "dxc {:?}", out.dxc);
    for a in out.att_ref {
        prop_assert!(a.r.is_finite() && a.rd.is_finite() && a.rdd.is_finite());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, ..ProptestConfig::default() })]

    #[test]
    fn rhs_is_finite_for_extreme_finite_inputs((x, xc, r, t) in extreme_inputs()) {
        let p = VehicleParams::table1();
        for law in laws() {
            check_finite(law, &x, &xc, &r, t, &mut PlantProbe::new(p, 1.0, x))?;
            check_finite(law, &x, &xc, &r, t, &mut FlightProbe::default())?;
        }
        // The classical baselines (PID cascade, SE(3)), on the Table 1 vehicle and on an
        // asymmetric one.
        for (pid, se3) in baselines() {
            check_finite(pid, &x, &xc, &r, t, &mut PlantProbe::new(p, 1.0, x))?;
            check_finite(pid, &x, &xc, &r, t, &mut FlightProbe::default())?;
            check_finite(se3, &x, &xc, &r, t, &mut PlantProbe::new(p, 1.0, x))?;
            check_finite(se3, &x, &xc, &r, t, &mut FlightProbe::default())?;
        }
    }
}

fn baselines() -> &'static Vec<(Pid, Se3)> {
    static LAWS: OnceLock<Vec<(Pid, Se3)>> = OnceLock::new();
    LAWS.get_or_init(|| {
        [VehicleParams::table1(), asymmetric()]
            .into_iter()
            .map(|p| {
                (
                    Pid::new(PidSettings::with_model(p)).unwrap(),
                    Se3::new(Se3Settings::with_model(p)).unwrap(),
                )
            })
            .collect()
    })
}

#[test]
fn backstepping_baseline_is_finite_and_exact_at_hover() {
    // The non-adaptive baseline uses the nominal parameters as if exact: at hover with the
    // nominal mass it returns U₁ = m_o·g and zero torques.
    let p = VehicleParams::table1();
    let law = Backstepping::new(BacksteppingSettings::with_model(p)).unwrap();
    let x: PlantState = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let r = Reference {
        z: Ref3::hold(1.0),
        ..Default::default()
    };
    let out = law.rhs(
        0.0,
        &Measurement::from_state(x),
        &law.initial_state(),
        &r,
        &mut PlantProbe::new(p, 0.0, x),
    );
    assert_eq!(out.cmd.u, [p.m_o * p.g, 0.0, 0.0, 0.0]);
    assert_eq!(out.dxc[..BETA_Z2 + 1], [0.0; BETA_Z2 + 1]);
}

fn dt_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 1e-5f64..0.01,
        1 => Just(1e-300),
        1 => Just(1e6),
        1 => Just(1e300),
        1 => Just(0.0),
        1 => Just(-0.002),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn discrete_update_never_stores_a_nonfinite_state(
        steps in prop::collection::vec((extreme_inputs(), dt_strategy(), any::<bool>(), 0u8..8), 1..6),
        which in 0usize..6,
    ) {
        let law = laws()[which].clone();
        let mut ctl = Discrete::new(law);
        for (k, ((x, _xc, r, _t), dt, sat, poison)) in steps.into_iter().enumerate() {
            let mut x = x;
            // Sometimes a non-finite measurement: the state must be held.
            let bad = poison == 0;
            if bad {
                x[7] = f64::NAN;
            }
            ctl.set_saturated(sat);
            let meas = Measurement::from_state(x);
            // The first update starts the filters of measured signals at the measurement
            // (ControlLaw::initial_state_at) before anything else: that is its "before".
            let before = if k == 0 {
                ctl.law().initial_state_at(&meas)
            } else {
                *ctl.state()
            };
            let cmd = ctl.update(dt, &meas, &r);
            prop_assert!(all_finite(ctl.state()), "stored {:?}", ctl.state());
            prop_assert!(all_finite(&cmd.u) && cmd.omega_phi.is_finite());
            if !(dt.is_finite() && dt > 0.0) {
                // No step at all.
                prop_assert_eq!(*ctl.state(), before);
            } else if bad {
                // Adaptation held (dxc = 0); only the post-step hook may act, e.g. a
                // re-projection of an initial state that lies outside a box set.
                let mut expect = before;
                ctl.law().post_step(&mut expect);
                prop_assert_eq!(*ctl.state(), expect);
            }
        }
        ctl.reset();
        prop_assert_eq!(*ctl.state(), ctl.law().initial_state());
    }
}

// ---------------------------------------------------------------------------------------
// Position inversion (spec §2.9)

fn position(mode: PositionToAngle) -> Position {
    Position {
        gains: PositionGains::default(),
        alpha_dot: AlphaDotForm::Corrected,
        mode,
    }
}

/// u_x or u_y of spec §2.9, computed here: z = q − q_d, α = −c₁z + q̇_d, z_v = q̇ − α,
/// α̇ = −c₁(q̇ − q̇_d) + q̈_d, u = −z + β̂α̇ − c₂z_v with β̂ = m̂/U₁.
fn spec_u(q: f64, qd: f64, r: &Ref3, c1: f64, c2: f64, beta: f64) -> f64 {
    let z = q - r.r;
    let alpha = -c1 * z + r.rd;
    let zv = qd - alpha;
    let alpha_dot = -c1 * (qd - r.rd) + r.rdd;
    -z + beta * alpha_dot - c2 * zv
}

proptest! {
    #[test]
    fn position_inversion_reproduces_the_requested_direction(
        e in prop::array::uniform4(-0.03f64..0.03),
        refs in prop::array::uniform2((-5.0f64..5.0, -1.0f64..1.0, -1.0f64..1.0)),
        psi in -std::f64::consts::PI..std::f64::consts::PI,
        mass_hat in 1.0f64..4.0,
        u1 in 5.0f64..50.0,
    ) {
        prop_assume!(psi.abs() > 1e-3);
        let pos = position(PositionToAngle::Corrected);
        let g = pos.gains;
        let rx = Ref3 { r: refs[0].0, rd: refs[0].1, rdd: refs[0].2 };
        let ry = Ref3 { r: refs[1].0, rd: refs[1].1, rdd: refs[1].2 };
        let (x, vx, y, vy) = (rx.r + e[0], rx.rd + e[1], ry.r + e[2], ry.rd + e[3]);
        let beta = mass_hat / u1;
        let ux = spec_u(x, vx, &rx, g.c_x1, g.c_x2, beta);
        let uy = spec_u(y, vy, &ry, g.c_y1, g.c_y2, beta);
        let lim = g.tilt_max.sin();
        let out = pos.commands(x, vx, y, vy, psi, &rx, &ry, mass_hat, u1);
        if ux.abs() < lim && uy.abs() < lim {
            // |u_xS_ψ − u_yC_ψ| ≤ √2·sin 0.5 = 0.678 and C_φc ≥ 0.735, so neither asin clips.
            prop_assert!(!out.clipped);
            let t = thrust_direction(out.phi_c, out.theta_c, psi, YAccelSign::Standard);
            prop_assert!((t[0] - ux).abs() <= 1e-14 && (t[1] - uy).abs() <= 1e-14,
                "e_h = ({}, {}) vs u = ({}, {})", t[0], t[1], ux, uy);
        } else {
            prop_assert!(out.clipped);
        }
    }

    #[test]
    fn paper_inversion_matches_the_paper_y_sign_at_zero_yaw(
        ux_t in -0.4f64..0.4,
        uy_t in -0.4f64..0.4,
    ) {
        // At ψ = 0 with PositionToAngle::Paper (θ = asin u_x, φ = asin u_y) and the printed ÿ
        // sign, e_y = +S_φ = u_y: the pair is sign-consistent (X4). With the standard ÿ the
        // same angles give e_y = −u_y: positive feedback, which is why the pair must match.
        let pos = position(PositionToAngle::Paper);
        let g = pos.gains;
        // Choose a state whose u equals (ux_t, uy_t): with zero references and velocities,
        // u = −z(1 + c₂c₁) + β̂·(0)… so set z = −u/(1 + c₁c₂).
        let x = -ux_t / (1.0 + g.c_x1 * g.c_x2);
        let y = -uy_t / (1.0 + g.c_y1 * g.c_y2);
        let out = pos.commands(x, 0.0, y, 0.0, 0.0, &Ref3::hold(0.0), &Ref3::hold(0.0), 2.0, 20.0);
        let ux = spec_u(x, 0.0, &Ref3::hold(0.0), g.c_x1, g.c_x2, 0.1);
        let uy = spec_u(y, 0.0, &Ref3::hold(0.0), g.c_y1, g.c_y2, 0.1);
        let tp = thrust_direction(out.phi_c, out.theta_c, 0.0, YAccelSign::Paper);
        let ts = thrust_direction(out.phi_c, out.theta_c, 0.0, YAccelSign::Standard);
        prop_assert!((tp[1] - uy).abs() <= 1e-14);
        prop_assert!((ts[1] + uy).abs() <= 1e-14);
        prop_assert!((out.theta_c.sin() - ux).abs() <= 1e-14);
    }
}

#[test]
fn projection_sets_follow_spec_2_4() {
    use pmabc_core::control::adaptation::projection::ConvexSet;
    use pmabc_core::control::Truth;
    let p = VehicleParams::table1();
    // Truth of spec §2.5-2.7.
    let t = Truth::from_vehicle(&asymmetric(), 0.4);
    let (bp, bt, by) = true_betas(&asymmetric());
    assert_eq!(
        (t.beta_phi, t.beta_theta, t.beta_psi, t.m_p),
        (bp, bt, by, 0.4)
    );
    // Radii: β_M = 1.5‖β‖ = 0.01283 (roll, pitch) and 0.01277 (yaw), spec §2.4 [A].
    let law = Pmabc::new(PmabcSettings::preset(Preset::Corrected, p)).unwrap();
    let radius = |s: &ConvexSet<3>| match s {
        ConvexSet::Ball { radius } => *radius,
        other => panic!("not a ball: {other:?}"),
    };
    assert!((radius(&law.roll().set) - 0.01283).abs() < 5e-6);
    assert!((radius(&law.pitch().set) - 0.01283).abs() < 5e-6);
    match law.yaw().set {
        ConvexSet::Ball { radius } => assert!((radius - 0.01277).abs() < 5e-6),
        other => panic!("{other:?}"),
    }
    // Mass interval [0, m_p,max = 2] (spec §2.4 "mass parameter").
    assert_eq!(
        law.altitude().bounds,
        ConvexSet::Box {
            lo: [0.0],
            hi: [2.0]
        }
    );
    // Box option: β₁ ∈ [0.5, 2]·I, β₂ ∈ [−I, I], β₃ ∈ [0, 5·I_m]; under the printed pitch gyro
    // sign the pitch β₃ estimates −I_m, so its interval is mirrored to [−5·I_m, 0].
    for gyro in [PitchGyroSign::Corrected, PitchGyroSign::Paper] {
        let mut s = PmabcSettings::preset(Preset::Corrected, asymmetric());
        s.switches.set = ProjectionSet::Box {
            beta1: [0.5, 2.0],
            beta2: [-1.0, 1.0],
            beta3: [0.0, 5.0],
        };
        s.switches.pitch_gyro = gyro;
        let law = Pmabc::new(s).unwrap();
        let q = asymmetric();
        let close =
            |a: [f64; 3], b: [f64; 3]| a.iter().zip(b.iter()).all(|(x, y)| (x - y).abs() <= 1e-15);
        match law.roll().set {
            ConvexSet::Box { lo, hi } => {
                assert!(
                    close(lo, [0.5 * q.ix, -q.ix, 0.0])
                        && close(hi, [2.0 * q.ix, q.ix, 5.0 * q.i_m]),
                    "{lo:?} {hi:?}"
                );
            }
            other => panic!("{other:?}"),
        }
        match law.pitch().set {
            ConvexSet::Box { lo, hi } => {
                let (l3, h3) = if gyro == PitchGyroSign::Paper {
                    (-5.0 * q.i_m, 0.0)
                } else {
                    (0.0, 5.0 * q.i_m)
                };
                assert!(
                    close(lo, [0.5 * q.iy, -q.iy, l3]) && close(hi, [2.0 * q.iy, q.iy, h3]),
                    "{gyro:?}: {lo:?} {hi:?}"
                );
            }
            other => panic!("{other:?}"),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Fire-control hold (issue 7, docs/errata.md N6)
// ---------------------------------------------------------------------------------------

/// A plant probe whose flight stack asks for a hold.
struct Holding(PlantProbe);

impl Probe for Holding {
    fn respond(
        &mut self,
        cmd: &pmabc_core::control::Command,
    ) -> pmabc_core::control::PlantResponse {
        self.0.respond(cmd)
    }
    fn truth(&self) -> Option<pmabc_core::control::Truth> {
        self.0.truth()
    }
    fn hold_adaptation(&self) -> bool {
        true
    }
}

#[test]
fn a_hold_request_freezes_every_adaptive_estimate_and_nothing_else() {
    // GIVEN a state away from equilibrium (tracking errors on every axis, so every update
    // law moves) and every preset.
    let p = VehicleParams::table1();
    let x: PlantState = [
        0.1, 0.2, -0.1, 0.1, 1.8, -0.3, 0.05, 0.4, -0.04, -0.3, 0.2, 0.1,
    ];
    let r = Reference {
        z: Ref3::hold(2.0),
        phi: Ref3 {
            r: 0.1,
            rd: 0.2,
            rdd: -0.1,
        },
        theta: Ref3 {
            r: -0.1,
            rd: 0.1,
            rdd: 0.3,
        },
        psi: Ref3::hold(0.3),
        xy: None,
    };
    // The adaptive estimates (spec §6.6's freeze set); the rest are filters.
    let adaptive: Vec<usize> = (BETA_PHI..=D_HAT + 2).collect();
    for preset in Preset::ALL {
        let law = Pmabc::new(PmabcSettings::preset(preset, p)).unwrap();
        let mut xc = law.initial_state();
        xc[BETA_PHI] = 0.5 * p.ix;
        xc[BETA_THETA] = 0.5 * p.iy;
        // Not along an axis: `Literal`'s printed projection removes the radial component at
        // every β̂ ≠ 0 (docs/errata.md N1), which for β̂ = (β̂₁, 0, 0) would be all of β̂̇₁.
        xc[BETA_PHI + 2] = 0.3 * p.i_m;
        xc[BETA_THETA + 2] = 0.3 * p.i_m;
        xc[BETA_Z2] = 0.3;
        let free = law.rhs(
            1.0,
            &Measurement::from_state(x),
            &xc,
            &r,
            &mut PlantProbe::new(p, 0.5, x),
        );
        let held = law.rhs(
            1.0,
            &Measurement::from_state(x),
            &xc,
            &r,
            &mut Holding(PlantProbe::new(p, 0.5, x)),
        );
        // THEN the command is the same (a hold changes what is learnt, not what is flown),
        assert_eq!(held.cmd, free.cmd, "{preset:?}");
        // every β̂ moved without the hold (else the hold would prove nothing here) …
        let params = (BETA_PHI..BETA_PHI + 3)
            .chain(BETA_THETA..BETA_THETA + 3)
            .chain([BETA_PSI, BETA_Z2]);
        for i in params {
            assert_ne!(free.dxc[i], 0.0, "{preset:?}: dxc[{i}] does not move");
        }
        // … and with it every adaptive derivative is exactly zero,
        for &i in &adaptive {
            assert_eq!(held.dxc[i], 0.0, "{preset:?}: dxc[{i}]");
        }
        // while every filter state moves exactly as without it.
        for i in (0..NC).filter(|i| !adaptive.contains(i)) {
            assert_eq!(
                held.dxc[i].to_bits(),
                free.dxc[i].to_bits(),
                "{preset:?}: dxc[{i}]"
            );
        }
        assert!(
            held.flags.contains(StatusFlags::ADAPTATION_HELD),
            "{preset:?}"
        );
        assert!(
            !free.flags.contains(StatusFlags::ADAPTATION_HELD),
            "{preset:?}"
        );
    }
}

#[test]
fn a_bad_value_in_an_input_the_law_does_not_read_changes_nothing() {
    // Rotor telemetry is read only under `OmegaPhiEval::Measured`, and φ_d, θ_d are ignored
    // when position references are set (Reference docs): a NaN there is not an input, so the
    // command, the derivative and the flags are those of the clean input.
    let p = VehicleParams::table1();
    let x: PlantState = [
        0.1, 0.2, -0.1, 0.0, 1.0, 0.1, 0.05, 0.1, -0.04, 0.2, 0.3, -0.1,
    ];
    let r = Reference {
        z: Ref3::hold(1.0),
        phi: Ref3::hold(0.0),
        theta: Ref3::hold(0.0),
        psi: Ref3::hold(0.3),
        xy: Some([Ref3::hold(0.0), Ref3::hold(0.0)]),
    };
    let law = Pmabc::new(PmabcSettings::preset(Preset::Practical, p)).unwrap();
    let xc = law.initial_state();
    let clean = law.rhs(
        0.5,
        &Measurement::from_state(x),
        &xc,
        &r,
        &mut PlantProbe::new(p, 0.0, x),
    );
    let nan_telemetry = Measurement {
        x,
        omega: Some([f64::NAN; 4]),
    };
    let mut nan_phi = r;
    nan_phi.phi.r = f64::NAN;
    nan_phi.theta.rdd = f64::INFINITY;
    for (meas, rr) in [(nan_telemetry, r), (Measurement::from_state(x), nan_phi)] {
        let out = law.rhs(0.5, &meas, &xc, &rr, &mut PlantProbe::new(p, 0.0, x));
        assert_eq!(out.cmd, clean.cmd);
        assert_eq!(out.dxc, clean.dxc);
        assert_eq!(out.flags, clean.flags);
    }
    // … but telemetry the law does read is checked.
    let mut s = PmabcSettings::preset(Preset::Practical, p);
    s.switches.omega_phi_eval = OmegaPhiEval::Measured;
    let measured = Pmabc::new(s).unwrap();
    let out = measured.rhs(
        0.5,
        &nan_telemetry,
        &xc,
        &r,
        &mut PlantProbe::new(p, 0.0, x),
    );
    assert!(out.flags.contains(StatusFlags::NONFINITE_INPUT));
}

#[test]
fn reset_starts_a_new_flight_without_a_hold_or_saturation_request() {
    let p = VehicleParams::table1();
    let mut d =
        Discrete::new(Pmabc::for_flight(PmabcSettings::preset(Preset::Practical, p)).unwrap());
    let mut x = [0.0; 12];
    x[4] = 1.0;
    let r = Reference {
        z: Ref3::hold(1.0),
        ..Default::default()
    };
    d.set_hold_adaptation(true);
    d.set_saturated(true);
    d.update(1e-3, &Measurement::from_state(x), &r);
    assert!(d.status().flags.contains(StatusFlags::ADAPTATION_HELD));
    d.reset();
    d.update(1e-3, &Measurement::from_state(x), &r);
    assert!(!d.status().flags.contains(StatusFlags::ADAPTATION_HELD));
    assert!(!d.status().flags.contains(StatusFlags::SATURATED));
}

#[test]
fn a_flight_that_starts_rotating_sees_no_phantom_derivative() {
    // The dirty derivative's states start at the first measurement (ControlLaw::
    // initial_state_at): with φ̇ = 0.5 rad/s at the first update the filtered φ̈ is 0, not
    // 0.5/τ = 100 rad/s², so the states stay where they started; after a reset the next
    // measurement seeds them again. The PID's rate low-pass likewise.
    let p = VehicleParams::table1();
    let mut x = [0.0; 12];
    x[4] = 1.0;
    x[idx_dphi()] = 0.5;
    x[5] = -0.2; // ż
    let r = Reference {
        z: Ref3::hold(1.0),
        ..Default::default()
    };
    let mut d =
        Discrete::new(Pmabc::for_flight(PmabcSettings::preset(Preset::Practical, p)).unwrap());
    d.update(1e-3, &Measurement::from_state(x), &r);
    assert_eq!(d.state()[ACC_FILT], 0.5);
    assert_eq!(d.state()[ACC_FILT + 3], -0.2);
    d.reset();
    x[idx_dphi()] = -0.3;
    d.update(1e-3, &Measurement::from_state(x), &r);
    assert_eq!(d.state()[ACC_FILT], -0.3);
    // A non-finite first measurement leaves the filter at rest (nothing non-finite stored).
    let mut bad = x;
    bad[idx_dphi()] = f64::NAN;
    d.reset();
    d.update(1e-3, &Measurement::from_state(bad), &r);
    assert!(d.state().iter().all(|v| v.is_finite()));
    let mut pid = Discrete::new(Pid::for_flight(PidSettings::with_model(p)).unwrap());
    pid.update(1e-3, &Measurement::from_state(x), &r);
    assert_eq!(pid.state()[pmabc_core::control::pid::RATE_FILT], -0.3);
}

fn idx_dphi() -> usize {
    pmabc_core::model::idx::DPHI
}

#[test]
fn levant_accelerations_are_its_z1_states_and_start_on_the_signal() {
    // AccelSource::Levant (spec §6.3, control/differentiator.rs): the DI term reads z₁
    // (slots ACC_RATE), and the law integrates (ż₀, ż₁) of the differentiator in the slots
    // ACC_FILT and ACC_RATE. On the sliding set (z₀ = the measured rate) ż₀ = z₁ and ż₁ = 0;
    // the first measurement puts z₀ there, with z₁ = 0.
    let p = VehicleParams::table1();
    let mut s = PmabcSettings::preset(Preset::Practical, p);
    s.switches.accel = AccelSource::Levant { lipschitz: 400.0 };
    let law = Pmabc::new(s).unwrap();
    let mut x = [0.0; 12];
    x[idx_dphi()] = 0.5;
    x[5] = -0.2; // ż
    let meas = Measurement::from_state(x);
    let xc0 = law.initial_state_at(&meas);
    assert_eq!(xc0[ACC_FILT], 0.5);
    assert_eq!(xc0[ACC_FILT + 3], -0.2);
    assert_eq!(xc0[ACC_RATE..ACC_RATE + 4], [0.0; 4]);
    let mut xc = xc0;
    xc[ACC_RATE] = 3.0; // an estimated φ̈ of 3 rad/s²
    let r = Reference {
        z: Ref3::hold(1.0),
        ..Default::default()
    };
    let mut probe = PlantProbe::new(p, 0.0, x);
    let out = law.rhs(0.0, &meas, &xc, &r, &mut probe);
    assert_eq!(out.dxc[ACC_FILT], 3.0);
    assert_eq!(out.dxc[ACC_RATE], 0.0);
    // Off the set the integral term pushes z₁ back: z₀ above φ̇ → ż₁ = −λ₀L.
    xc[ACC_FILT] = 0.6;
    let out = law.rhs(0.0, &meas, &xc, &r, &mut probe);
    assert!(
        (out.dxc[ACC_RATE] + 1.1 * 400.0).abs() < 1e-9,
        "{}",
        out.dxc[ACC_RATE]
    );
    // And L must be positive.
    let mut bad = PmabcSettings::preset(Preset::Practical, p);
    bad.switches.accel = AccelSource::Levant { lipschitz: 0.0 };
    assert!(Pmabc::new(bad).is_err());
}
