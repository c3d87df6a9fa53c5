//! The presets of spec §8: `Literal`, `Faithful`, `Corrected` (default), `Practical`, `Abc`.
//!
//! | Switch | Literal | Faithful | Corrected | Practical | Abc |
//! |---|---|---|---|---|---|
//! | α̇ | PaperMixed | Corrected | Corrected | Corrected | Corrected |
//! | DI (attitude / mass) | PaperLiteral | PaperLiteral | LyapunovConsistent | LyapunovConsistent / Off (composite) | Off |
//! | Sign (attitude / mass) | Oracle / Estimate | Oracle / Estimate | Oracle / Oracle | Nominal / – | – |
//! | Acceleration | Oracle | Oracle | Oracle | DirtyDerivative 5 ms | Oracle (unused) |
//! | Disturbance estimators | PaperPitchYaw (oracle) | PaperPitchYaw (oracle) | Corrected | Corrected | Corrected |
//! | Projection | PaperLiteral | Standard | Standard | Smooth ε = 0.1 | Off |
//! | Re-projection | no | yes | yes | yes | no |
//! | Mass bounds | [−2, 2] | [0, 2] | [0, 2] | [0, 2] | none |
//! | Altitude / update sign | PaperSplit / PaperLiteral | PaperSplit / Corrected | PaperSplit / Corrected | PaperSplit / Corrected | PaperSplit / Corrected |
//! | Mass law | Gradient | Gradient | Gradient | Composite κ = 1 | Gradient |
//! | Pitch gyro sign | Paper | Paper | Corrected | Corrected | Corrected |
//! | Position → angle | Paper | Corrected | Corrected | Corrected | Corrected |
//! | Nominal prior | 1 | 1 | 1 | 0.95 (spec §7) | 1 |
//!
//! `Literal` also implies the printed ÿ sign in the plant (`YAccelSign::Paper`); the plant is
//! not the controller's to set, so the simulator reads [`Preset::plant_y_accel`].

use super::settings::*;
use crate::model::{OmegaPhiDef, OmegaPhiEval, QDef, VehicleParams, YAccelSign};

/// A named set of switches (spec §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Preset {
    /// As printed; documents the failure modes (diverges at t ≈ 0.66 s).
    Literal,
    /// Paper structure with only the unambiguous repairs; DI as printed with an oracle sign.
    Faithful,
    /// Lyapunov-consistent with an oracle sign: the reference for the paper's claims. Default.
    #[default]
    Corrected,
    /// Implementable: no oracle, filtered derivatives, smooth projection, composite mass law.
    Practical,
    /// The baseline: simple adaptive backstepping (no DI, no projection), spec §3.
    Abc,
}

impl Preset {
    /// Every preset, in the order of the spec §8 table.
    pub const ALL: [Preset; 5] = [
        Preset::Literal,
        Preset::Faithful,
        Preset::Corrected,
        Preset::Practical,
        Preset::Abc,
    ];

    /// Lower-case name as used in scenario files and on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Preset::Literal => "literal",
            Preset::Faithful => "faithful",
            Preset::Corrected => "corrected",
            Preset::Practical => "practical",
            Preset::Abc => "abc",
        }
    }

    /// Parse a lower-case name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == s)
    }

    /// The plant's ÿ sign that goes with the preset's position inversion (spec §1.2, §2.9 X4).
    pub const fn plant_y_accel(self) -> YAccelSign {
        match self {
            Preset::Literal => YAccelSign::Paper,
            _ => YAccelSign::Standard,
        }
    }

    /// The switches of this preset (spec §8 table).
    pub fn switches(self) -> Switches {
        let corrected = Switches {
            alpha_dot: AlphaDotForm::Corrected,
            di: DiForm::LyapunovConsistent,
            mass_di: DiForm::LyapunovConsistent,
            sign: SignSource::Oracle,
            mass_sign: SignSource::Oracle,
            accel: AccelSource::Oracle,
            dist: DistEstLaw::Corrected,
            projection: ProjectionMode::Standard { weighted: false },
            set: ProjectionSet::Ball { radius_factor: 1.5 },
            reproject: true,
            mass_bounds: MassBounds::Interval { lo: 0.0, hi: 2.0 },
            alt_structure: AltitudeStructure::PaperSplit,
            alt_update_sign: AltUpdateSign::Corrected,
            mass_law: MassLaw::Gradient,
            pitch_gyro: PitchGyroSign::Corrected,
            pos_to_angle: PositionToAngle::Corrected,
            omega_phi_eval: OmegaPhiEval::FromU1U4,
            freeze_on_saturation: false,
        };
        match self {
            Preset::Corrected => corrected,
            Preset::Faithful => Switches {
                di: DiForm::PaperLiteral,
                mass_di: DiForm::PaperLiteral,
                mass_sign: SignSource::Estimate,
                dist: DistEstLaw::PaperPitchYaw { oracle_sign: true },
                pitch_gyro: PitchGyroSign::Paper,
                ..corrected
            },
            Preset::Literal => Switches {
                alpha_dot: AlphaDotForm::PaperMixed,
                di: DiForm::PaperLiteral,
                mass_di: DiForm::PaperLiteral,
                mass_sign: SignSource::Estimate,
                dist: DistEstLaw::PaperPitchYaw { oracle_sign: true },
                projection: ProjectionMode::PaperLiteral,
                reproject: false,
                mass_bounds: MassBounds::Interval { lo: -2.0, hi: 2.0 },
                alt_update_sign: AltUpdateSign::PaperLiteral,
                pitch_gyro: PitchGyroSign::Paper,
                pos_to_angle: PositionToAngle::Paper,
                ..corrected
            },
            Preset::Practical => Switches {
                sign: SignSource::Nominal,
                mass_di: DiForm::Off,
                mass_sign: SignSource::PredictionError,
                accel: AccelSource::DirtyDerivative { tau: 0.005 },
                projection: ProjectionMode::Smooth { eps: 0.1 },
                mass_law: MassLaw::Composite { kappa: 1.0 },
                ..corrected
            },
            Preset::Abc => Switches {
                di: DiForm::Off,
                mass_di: DiForm::Off,
                projection: ProjectionMode::Off,
                reproject: false,
                mass_bounds: MassBounds::None,
                ..corrected
            },
        }
    }
}

impl Switches {
    /// The ABC baseline of spec §3 for the PMABC variant with these switches: the same
    /// control laws, disturbance and recoil estimators, altitude structure and signs, with the
    /// DI term, the projection (and re-projection) and the mass bounds taken out and the mass
    /// law the pure gradient `β̂̇_z2 = −γ_z1 z₈(g + α̇₄)`, so that the comparison isolates
    /// DI + PM. The DI's own inputs (its sign sources and its acceleration) are set to those
    /// of [`Preset::Abc`]: nothing reads them without a DI term, and a baseline that differs
    /// only in unread fields is the same baseline.
    ///
    /// ```
    /// use pmabc_core::control::{settings::DistEstLaw, Preset};
    /// // `abc` is the baseline of the default `corrected`...
    /// assert_eq!(Preset::Corrected.switches().abc_baseline(), Preset::Abc.switches());
    /// // ... and of `practical` (which differs from it only in DI, projection and mass law).
    /// assert_eq!(Preset::Practical.switches().abc_baseline(), Preset::Abc.switches());
    /// // `faithful`'s baseline keeps its printed disturbance estimator law.
    /// let f = Preset::Faithful.switches().abc_baseline();
    /// assert_eq!(f.dist, DistEstLaw::PaperPitchYaw { oracle_sign: true });
    /// assert_ne!(f, Preset::Abc.switches());
    /// ```
    pub fn abc_baseline(self) -> Switches {
        let abc = Preset::Abc.switches();
        Switches {
            di: DiForm::Off,
            mass_di: DiForm::Off,
            projection: ProjectionMode::Off,
            reproject: false,
            mass_bounds: MassBounds::None,
            mass_law: MassLaw::Gradient,
            sign: abc.sign,
            mass_sign: abc.mass_sign,
            accel: abc.accel,
            ..self
        }
    }
}

impl PmabcSettings {
    /// Settings of a preset for a controller whose model of the vehicle is `model`, with the
    /// Table 2 gains (spec §4.5).
    pub fn preset(preset: Preset, model: VehicleParams) -> Self {
        Self {
            roll: AttitudeGains::ROLL,
            pitch: AttitudeGains::PITCH,
            yaw: AttitudeGains::YAW,
            altitude: AltitudeGains::default(),
            position: PositionGains::default(),
            switches: preset.switches(),
            model,
            q_def: QDef::Eq3,
            omega_phi_def: OmegaPhiDef::NetSpinPlusZ,
            prior_scale: if preset == Preset::Practical {
                0.95
            } else {
                1.0
            },
            m_p_max: 2.0,
        }
    }
}

impl Default for PmabcSettings {
    fn default() -> Self {
        Self::preset(Preset::Corrected, VehicleParams::table1())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_match_spec_table() {
        let l = Preset::Literal.switches();
        assert_eq!(l.alpha_dot, AlphaDotForm::PaperMixed);
        assert_eq!(l.projection, ProjectionMode::PaperLiteral);
        assert!(!l.reproject);
        assert_eq!(l.mass_bounds, MassBounds::Interval { lo: -2.0, hi: 2.0 });
        assert_eq!(l.alt_update_sign, AltUpdateSign::PaperLiteral);
        assert_eq!(l.pos_to_angle, PositionToAngle::Paper);
        let f = Preset::Faithful.switches();
        assert_eq!(f.di, DiForm::PaperLiteral);
        assert_eq!(
            (f.sign, f.mass_sign),
            (SignSource::Oracle, SignSource::Estimate)
        );
        assert_eq!(f.pitch_gyro, PitchGyroSign::Paper);
        assert_eq!(f.projection, ProjectionMode::Standard { weighted: false });
        let c = Preset::Corrected.switches();
        assert_eq!(c.di, DiForm::LyapunovConsistent);
        assert_eq!(
            (c.sign, c.mass_sign),
            (SignSource::Oracle, SignSource::Oracle)
        );
        assert_eq!(c.dist, DistEstLaw::Corrected);
        let p = Preset::Practical.switches();
        assert_eq!(p.accel, AccelSource::DirtyDerivative { tau: 0.005 });
        assert_eq!(p.projection, ProjectionMode::Smooth { eps: 0.1 });
        assert_eq!(p.mass_law, MassLaw::Composite { kappa: 1.0 });
        let a = Preset::Abc.switches();
        assert_eq!(
            (a.di, a.mass_di, a.projection),
            (DiForm::Off, DiForm::Off, ProjectionMode::Off)
        );
        assert_eq!(a.mass_bounds, MassBounds::None);
        assert!(!a.reproject);
        for pr in Preset::ALL {
            assert_eq!(Preset::from_name(pr.name()), Some(pr));
            assert!(
                PmabcSettings::preset(pr, VehicleParams::table1())
                    .validate()
                    .is_ok(),
                "{pr:?}"
            );
        }
    }

    #[test]
    fn practical_preset_reads_no_truth() {
        let s = PmabcSettings::preset(Preset::Practical, VehicleParams::table1());
        assert!(!s.requires_truth());
        assert!(PmabcSettings::preset(Preset::Corrected, VehicleParams::table1()).requires_truth());
        assert!(PmabcSettings::preset(Preset::Faithful, VehicleParams::table1()).requires_truth());
    }
}
