//! Vehicle parameters: Table 1 of the paper, the values the paper leaves out (spec §1.5),
//! and the derived coefficients of eq. (3).
//!
//! | Paper symbol | Field | Unit | Table 1 value |
//! |---|---|---|---|
//! | I_x, I_y, I_z | `ix`, `iy`, `iz` | kg·m² | 0.0085136 each |
//! | m (= m_o) | `m_o` | kg | 1.5 |
//! | k | `k` | N/(rad/s)² | 1.4865e-7 |
//! | b | `b` | N·m/(rad/s)² | 1.27513e-7 |
//! | I_m | `i_m` | kg·m² | 8.5e-4 |
//! | l | `l` | m | missing; 0.225 (spec §1.5 gap 1) |
//! | Ω_max | `omega_max` | rad/s | missing; 9077 (spec §1.5 gap 2) |
//! | g | `g` | m/s² | 9.8 |
//! | h_g, m_b, m_g | `h_g`, `m_b`, `m_g` | m, kg, kg | 0.12192, 0.00635029, 0.907185 |
//! | v_g | `v_g` | m/s | 1.88976 (Section IV) |

/// Which printed or corrected parameter set to start from (spec §1.6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ParamSet {
    /// Table 1 exactly as printed (k = 1.4865e-7, Ω_max = 9077 rad/s). Default.
    #[default]
    Table1,
    /// The single-exponent-typo repair k = 1.4865e-5 with Ω_max = 908 rad/s, which gives
    /// plausible hover speeds (497 rad/s at 1.5 kg) and b/k = 8.6 mm (spec §1.6, scenario S4).
    PlausibleK,
}

/// Which definition of the recoil constant Q to use (spec §1.5 gap 5, erratum E5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum QDef {
    /// Q = h_g·m_b/m_g = 8.5344e-4 m, the definition after eq. (3); the only one computable
    /// from Table 1. Default.
    #[default]
    Eq3,
    /// Q = h_g·m_b/(I_g·m_g) with the undefined I_g read as I_x, giving 0.10024.
    TextWithIx,
}

/// Physical parameters of the vehicle (true plant or a controller's nominal model).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct VehicleParams {
    /// Roll inertia I_x [kg·m²] (Table 1: 0.0085136).
    pub ix: f64,
    /// Pitch inertia I_y [kg·m²] (Table 1: 0.0085136).
    pub iy: f64,
    /// Yaw inertia I_z [kg·m²] (Table 1: 0.0085136).
    pub iz: f64,
    /// Vehicle mass without payload m_o \[kg\] (Table 1: 1.5).
    pub m_o: f64,
    /// Thrust coefficient k [N/(rad/s)²] (Table 1: 1.4865e-7; implausible, see spec §1.6).
    pub k: f64,
    /// Rotor drag (yaw-torque) coefficient b [N·m/(rad/s)²] (Table 1: 1.27513e-7).
    pub b: f64,
    /// Rotor (motor + propeller) moment of inertia I_m [kg·m²] (Table 1: 8.5e-4).
    pub i_m: f64,
    /// Arm length l \[m\] (missing from Table 1; 0.225, an F450-class frame, spec §1.5 gap 1).
    pub l: f64,
    /// Lowest rotor speed Ω_min [rad/s] (missing from Table 1; 0, spec §1.5 gap 2).
    pub omega_min: f64,
    /// Highest rotor speed Ω_max [rad/s] (missing; 9077, i.e. thrust/weight = 2 at 2.5 kg,
    /// spec §1.5 gap 2).
    pub omega_max: f64,
    /// Gravitational acceleration g [m/s²] (paper: 9.8).
    pub g: f64,
    /// Offset h_g of the weapon's centre of mass below its barrel axis \[m\] (Table 1: 0.12192).
    pub h_g: f64,
    /// Bullet mass m_b \[kg\] (Table 1: 0.00635029, i.e. 98 grains).
    pub m_b: f64,
    /// Gun mass m_g \[kg\] (Table 1: 0.907185, i.e. 2 lb).
    pub m_g: f64,
    /// Free-recoil velocity of the gun v_g [m/s] (Section IV: 1.88976, i.e. 6.2 ft/s).
    pub v_g: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self::table1()
    }
}

/// The coefficients a₁…a₅, b₁…b₃ of eq. (3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coeffs {
    /// a₁ = (I_y − I_z)/I_x \[1\].
    pub a1: f64,
    /// a₂ = I_m/I_x \[1\].
    pub a2: f64,
    /// a₃ = (I_z − I_x)/I_y \[1\].
    pub a3: f64,
    /// a₄ = I_m/I_y \[1\].
    pub a4: f64,
    /// a₅ = (I_x − I_y)/I_z \[1\].
    pub a5: f64,
    /// b₁ = 1/I_x [1/(kg·m²)].
    pub b1: f64,
    /// b₂ = 1/I_y [1/(kg·m²)].
    pub b2: f64,
    /// b₃ = 1/I_z [1/(kg·m²)].
    pub b3: f64,
}

/// A parameter outside its allowed range: names the field, the value and what is allowed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// The offending field (for example `"ix"`).
    pub field: &'static str,
    /// The value that was given.
    pub value: f64,
    /// What is allowed, in words (for example `"> 0"`).
    pub allowed: &'static str,
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} = {} is not allowed (must be {})",
            self.field, self.value, self.allowed
        )
    }
}

impl VehicleParams {
    /// Table 1 as printed, with the missing arm length and rotor limits filled (spec §1.4-1.5).
    pub const fn table1() -> Self {
        Self {
            ix: 0.0085136,
            iy: 0.0085136,
            iz: 0.0085136,
            m_o: 1.5,
            k: 1.4865e-7,
            b: 1.27513e-7,
            i_m: 8.5e-4,
            l: 0.225,
            omega_min: 0.0,
            omega_max: 9077.0,
            g: 9.8,
            h_g: 0.12192,
            m_b: 0.00635029,
            m_g: 0.907185,
            v_g: 1.88976,
        }
    }

    /// Table 1 with k = 1.4865e-5 and Ω_max = 908 rad/s (spec §1.6, `ParamSet::PlausibleK`).
    pub const fn plausible_k() -> Self {
        let mut p = Self::table1();
        p.k = 1.4865e-5;
        p.omega_max = 908.0;
        p
    }

    /// The parameters of a named set.
    pub const fn from_set(set: ParamSet) -> Self {
        match set {
            ParamSet::Table1 => Self::table1(),
            ParamSet::PlausibleK => Self::plausible_k(),
        }
    }

    /// Coefficients of eq. (3).
    pub fn coeffs(&self) -> Coeffs {
        Coeffs {
            a1: (self.iy - self.iz) / self.ix,
            a2: self.i_m / self.ix,
            a3: (self.iz - self.ix) / self.iy,
            a4: self.i_m / self.iy,
            a5: (self.ix - self.iy) / self.iz,
            b1: 1.0 / self.ix,
            b2: 1.0 / self.iy,
            b3: 1.0 / self.iz,
        }
    }

    /// The recoil constant Q \[m\] under a definition (spec §1.5 gap 5).
    pub fn q(&self, def: QDef) -> f64 {
        match def {
            QDef::Eq3 => self.h_g * self.m_b / self.m_g,
            QDef::TextWithIx => self.h_g * self.m_b / (self.ix * self.m_g),
        }
    }

    /// Angular velocity impulse of one shot about an axis of inertia `inertia`:
    /// Δω = h_g·m_g·v_g/I [rad/s] (spec §4.3; 24.55 rad/s for Table 1).
    pub fn recoil_delta_omega(&self, inertia: f64) -> f64 {
        self.h_g * self.m_g * self.v_g / inertia
    }

    /// Check every field: positive inertias obeying the triangle inequality, positive masses
    /// and coefficients, `0 ≤ Ω_min < Ω_max`, `g > 0`, non-negative weapon data.
    pub fn validate(&self) -> Result<(), ParamError> {
        let pos: [(&'static str, f64); 8] = [
            ("ix", self.ix),
            ("iy", self.iy),
            ("iz", self.iz),
            ("m_o", self.m_o),
            ("k", self.k),
            ("b", self.b),
            ("l", self.l),
            ("g", self.g),
        ];
        for (field, value) in pos {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamError {
                    field,
                    value,
                    allowed: "finite and > 0",
                });
            }
        }
        let nonneg: [(&'static str, f64); 5] = [
            ("i_m", self.i_m),
            ("h_g", self.h_g),
            ("m_b", self.m_b),
            ("v_g", self.v_g),
            ("omega_min", self.omega_min),
        ];
        for (field, value) in nonneg {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamError {
                    field,
                    value,
                    allowed: "finite and >= 0",
                });
            }
        }
        if !(self.m_g.is_finite() && self.m_g > 0.0) {
            return Err(ParamError {
                field: "m_g",
                value: self.m_g,
                allowed: "finite and > 0",
            });
        }
        if !(self.omega_max.is_finite() && self.omega_max > self.omega_min) {
            return Err(ParamError {
                field: "omega_max",
                value: self.omega_max,
                allowed: "finite and > omega_min",
            });
        }
        // Triangle inequality of a rigid body's principal inertias: each is at most the sum
        // of the other two. A small relative slack admits the planar limit I_z = I_x + I_y.
        let slack = 1e-12 * (self.ix + self.iy + self.iz);
        let tri: [(&'static str, f64, f64); 3] = [
            ("ix", self.ix, self.iy + self.iz),
            ("iy", self.iy, self.ix + self.iz),
            ("iz", self.iz, self.ix + self.iy),
        ];
        for (field, value, bound) in tri {
            if value > bound + slack {
                return Err(ParamError {
                    field,
                    value,
                    allowed: "<= the sum of the other two inertias (triangle inequality)",
                });
            }
        }
        Ok(())
    }

    /// Hover rotor speed √(m g/(4k)) [rad/s] at total mass `mass` \[kg\].
    pub fn hover_rotor_speed(&self, mass: f64) -> f64 {
        crate::math::sqrt(mass * self.g / (4.0 * self.k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_values_match_spec_1_4() {
        let p = VehicleParams::table1();
        let c = p.coeffs();
        assert!((c.a2 - 0.0998403).abs() < 1e-6);
        assert!((c.b1 - 117.4591).abs() < 1e-3);
        assert_eq!(c.a1, 0.0);
        assert!((p.q(QDef::Eq3) - 8.5344e-4).abs() < 1e-7);
        assert!((p.q(QDef::TextWithIx) - 0.10024).abs() < 1e-4);
        assert!((p.recoil_delta_omega(p.ix) - 24.55).abs() < 0.01);
        // Hover speeds of spec §1.6.
        assert!((p.hover_rotor_speed(1.5) - 4972.0).abs() < 1.0);
        assert!((VehicleParams::plausible_k().hover_rotor_speed(1.5) - 497.2).abs() < 0.5);
        // Ω_max is set by T/W = 2 at 2.5 kg: 4kΩ² = 2·2.5·g.
        let om = crate::math::sqrt(2.0 * 2.5 * p.g / (4.0 * p.k));
        assert!((om - p.omega_max).abs() < 1.0);
    }

    #[test]
    fn validation_names_field_and_range() {
        let mut p = VehicleParams::table1();
        p.m_o = -1.0;
        let e = p.validate().unwrap_err();
        assert_eq!(e.field, "m_o");
        p = VehicleParams::table1();
        p.iz = 0.1;
        assert_eq!(p.validate().unwrap_err().field, "iz");
        assert!(VehicleParams::plausible_k().validate().is_ok());
    }
}
