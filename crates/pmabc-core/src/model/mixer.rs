//! The mixer, eq. (2), its inverse, and the rotor gyroscopic speed Ω_Φ (spec §1.3, §1.5).
//!
//! Geometry implied by eq. (2) with z_b up ("+" configuration): rotor 3 at +x_b, rotor 1 at
//! −x_b, rotor 4 at +y_b, rotor 2 at −y_b; rotors 1 and 3 spin about +z_b (reaction torque
//! −bΩ² on the body), rotors 2 and 4 about −z_b.
//!
//! | Symbol | Code | Unit |
//! |---|---|---|
//! | Ωᵢ | `omega[i-1]` | rad/s |
//! | U₁ | `u[0]` | N |
//! | U₂, U₃, U₄ | `u[1]`, `u[2]`, `u[3]` | N·m |
//! | Ω_Φ | `omega_phi` | rad/s |

use crate::math::clamp;

/// Sign convention of the net rotor speed Ω_Φ (spec §1.5 gap 3, erratum E4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum OmegaPhiDef {
    /// Ω_Φ = Ω₁ − Ω₂ + Ω₃ − Ω₄, the net rotor spin along +z_b, which is what the paper's
    /// signs −a₂Ω_Φx₁₀ and +a₄Ω_Φx₈ (the torque −ω × I_mΩ_Φe_z) require. Default.
    #[default]
    NetSpinPlusZ,
    /// Ω_r = Ω₂ + Ω₄ − Ω₁ − Ω₃ (Bouabdallah & Siegwart 2005): the opposite sign.
    Bouabdallah,
}

/// How Ω_Φ is evaluated from the commands (spec §1.5 gap 4).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)
)]
pub enum OmegaPhiEval {
    /// From U₁ and U₄ only, at U₂ = U₃ = 0: no algebraic loop through U₂, U₃. Default.
    #[default]
    FromU1U4,
    /// Re-evaluate from all four U, `iters` times. Not recommended: discontinuous when a
    /// rotor command crosses a limit, which breaks RK4 (spec §1.5 gap 4).
    FixedPoint {
        /// Number of fixed-point iterations \[1\].
        iters: u32,
    },
    /// From the measured rotor speeds (`Measurement::omega`, ESC telemetry) when the
    /// measurement carries them, else as `FromU1U4`. With rotor dynamics in the plant
    /// (`ActuatorModel::RotorDynamics`) the plant's Ω_Φ is that of the actual rotors, so this is
    /// how controller and plant keep agreeing on Ω_Φ (spec §1.5 gap 4). Not the paper's law.
    Measured,
}

/// Mixer coefficients of eq. (2) and the rotor-speed limits used to saturate Ω.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mixer {
    /// Thrust coefficient k [N/(rad/s)²].
    pub k: f64,
    /// Drag coefficient b [N·m/(rad/s)²].
    pub b: f64,
    /// Arm length l \[m\].
    pub l: f64,
    /// Lowest rotor speed [rad/s].
    pub omega_min: f64,
    /// Highest rotor speed [rad/s].
    pub omega_max: f64,
    /// Sign convention of Ω_Φ.
    pub def: OmegaPhiDef,
}

impl Mixer {
    /// The mixer of a vehicle.
    pub fn new(p: &crate::model::VehicleParams, def: OmegaPhiDef) -> Self {
        Self {
            k: p.k,
            b: p.b,
            l: p.l,
            omega_min: p.omega_min,
            omega_max: p.omega_max,
            def,
        }
    }

    /// Eq. (2) with erratum E2 (row 1 is kΣΩ², not lkΣΩ²): squared rotor speeds → U.
    pub fn forward(&self, w2: &[f64; 4]) -> [f64; 4] {
        let (k, b, l) = (self.k, self.b, self.l);
        [
            k * (w2[0] + w2[1] + w2[2] + w2[3]),
            l * k * (w2[3] - w2[1]),
            l * k * (w2[0] - w2[2]),
            b * (-w2[0] + w2[1] - w2[2] + w2[3]),
        ]
    }

    /// Inverse of eq. (2): U → squared rotor speeds Ωᵢ² (may be negative when U is not
    /// realisable), spec §1.3.
    pub fn inverse(&self, u: &[f64; 4]) -> [f64; 4] {
        let t = u[0] / (4.0 * self.k);
        let r = u[1] / (2.0 * self.l * self.k);
        let p = u[2] / (2.0 * self.l * self.k);
        let y = u[3] / (4.0 * self.b);
        [t + p - y, t - r + y, t - p - y, t + r + y]
    }

    /// Saturate a squared rotor speed to `[Ω_min, Ω_max]` and return the speed Ω [rad/s].
    #[inline]
    pub fn saturated_speed(&self, w2: f64) -> f64 {
        let w = crate::math::sqrt(if w2 > 0.0 { w2 } else { 0.0 });
        clamp(w, self.omega_min, self.omega_max)
    }

    /// Ω_Φ from four rotor speeds under the configured sign convention (spec §1.5 gap 3).
    pub fn omega_phi_from_speeds(&self, w: &[f64; 4]) -> f64 {
        let net = w[0] - w[1] + w[2] - w[3];
        match self.def {
            OmegaPhiDef::NetSpinPlusZ => net,
            OmegaPhiDef::Bouabdallah => -net,
        }
    }

    /// Ω_Φ from all four commands, rotor speeds saturated (`OmegaPhiEval::FixedPoint` step).
    pub fn omega_phi_from_u(&self, u: &[f64; 4]) -> f64 {
        let w2 = self.inverse(u);
        let w = [
            self.saturated_speed(w2[0]),
            self.saturated_speed(w2[1]),
            self.saturated_speed(w2[2]),
            self.saturated_speed(w2[3]),
        ];
        self.omega_phi_from_speeds(&w)
    }

    /// Ω_Φ from U₁ and U₄ at U₂ = U₃ = 0 (spec §1.5 gap 4, `OmegaPhiEval::FromU1U4`):
    /// Ω_Φ = 2(Ω_a − Ω_b), Ω_a = sat√(U₁/4k − U₄/4b), Ω_b = sat√(U₁/4k + U₄/4b).
    ///
    /// Exact when U₂ = U₃ = 0; U₂, U₃ enter only at second order because
    /// √(A+u) + √(A−u) = 2√A − O(u²).
    #[inline(always)]
    pub fn omega_phi_from_u1u4(&self, u1: f64, u4: f64) -> f64 {
        // `inverse` at U₂ = U₃ = 0: its roll and pitch terms are 0/(2lk), a signed zero
        // whenever 2lk is neither 0 nor NaN, and t ± 0 is t (up to the sign of a zero, which
        // `saturated_speed`'s w2 > 0 test erases), so the squared speeds are t − y, t + y,
        // t − y, t + y: two square roots and two divisions instead of four, bit for bit the
        // same speeds as the general path (taken when 2lk is 0 or NaN).
        let lk2 = 2.0 * self.l * self.k;
        if lk2 == 0.0 || lk2.is_nan() {
            return self.omega_phi_from_u(&[u1, 0.0, 0.0, u4]);
        }
        let t = u1 / (4.0 * self.k);
        let y = u4 / (4.0 * self.b);
        let w_a = self.saturated_speed(t - y);
        let w_b = self.saturated_speed(t + y);
        self.omega_phi_from_speeds(&[w_a, w_b, w_a, w_b])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::VehicleParams;

    fn mixer() -> Mixer {
        Mixer::new(&VehicleParams::table1(), OmegaPhiDef::NetSpinPlusZ)
    }

    #[test]
    fn omega_phi_from_u1u4_is_the_general_path_at_zero_roll_and_pitch_commands() {
        // The shortcut must give exactly `omega_phi_from_u` at U₂ = U₃ = 0 (its doc's
        // argument): over hover, climb, yaw of both signs, unrealisable and saturating
        // commands, and signed zeros.
        let m = mixer();
        for u1 in [0.0, -0.0, 1e-9, 7.0, 14.7, 30.0, 1e4, -5.0] {
            for u4 in [0.0, -0.0, 0.01, -0.01, 1.8, -1.8, 100.0, -100.0] {
                let fast = m.omega_phi_from_u1u4(u1, u4);
                let general = m.omega_phi_from_u(&[u1, 0.0, 0.0, u4]);
                assert_eq!(fast.to_bits(), general.to_bits(), "u1 {u1}, u4 {u4}");
            }
        }
        // NaN in, the same NaN-free saturated answer out of both paths.
        let n = m.omega_phi_from_u1u4(f64::NAN, 1.0);
        assert_eq!(
            n.to_bits(),
            m.omega_phi_from_u(&[f64::NAN, 0.0, 0.0, 1.0]).to_bits()
        );
    }

    #[test]
    fn inverse_round_trips() {
        let m = mixer();
        let u = [20.0, 0.3, -0.7, 0.05];
        let back = m.forward(&m.inverse(&u));
        for i in 0..4 {
            assert!(
                (back[i] - u[i]).abs() <= 1e-12 * (1.0 + u[i].abs()),
                "{i}: {back:?}"
            );
        }
    }

    #[test]
    fn omega_phi_zero_at_hover_and_negative_for_positive_u4() {
        let m = mixer();
        let p = VehicleParams::table1();
        let hover = p.m_o * p.g;
        assert_eq!(m.omega_phi_from_u1u4(hover, 0.0), 0.0);
        // Positive U₄ speeds up rotors 2 and 4, which spin about −z_b.
        let w = m.omega_phi_from_u1u4(hover, 0.01);
        assert!(w < 0.0);
        // Near hover Ω_Φ ≈ −U₄/(2bΩ̄) with Ω̄ = √(U₁/4k) (spec §1.5 gap 4).
        let approx = -0.01 / (2.0 * p.b * crate::math::sqrt(hover / (4.0 * p.k)));
        assert!((w - approx).abs() < 1e-3 * approx.abs());
        let mb = Mixer {
            def: OmegaPhiDef::Bouabdallah,
            ..m
        };
        assert_eq!(mb.omega_phi_from_u1u4(hover, 0.01), -w);
    }
}
