//! Non-adaptive backstepping: the first baseline (and the "plain backstepping" the paper's
//! introduction contrasts with adaptive designs).
//!
//! It is the PMABC law with every adaptation rate set to zero and the estimates frozen at the
//! controller's nominal model (β = [I, ΔI, I_m] from `model`, no payload), so every equation
//! is the same code as PMABC's, eqs. (28), (39), (42), (44), with known parameters.

use super::presets::Preset;
use super::settings::{AltitudeGains, AttitudeGains, PmabcSettings, PositionGains, SettingsError};
use super::state::*;
use super::{
    ControlLaw, CtrlState, Estimates, Measurement, Pmabc, Probe, Reference, RhsOut, StatusFlags,
    Truth,
};
use crate::model::VehicleParams;

/// Settings of the non-adaptive backstepping baseline.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct BacksteppingSettings {
    /// Roll gains c₁ [1/s], c₂ [N·m·s/rad] (Table 2 φ); adaptation rates are ignored.
    pub roll: AttitudeGains,
    /// Pitch gains (Table 2 θ).
    pub pitch: AttitudeGains,
    /// Yaw gains (Table 2 ψ).
    pub yaw: AttitudeGains,
    /// Altitude gains c_z1 [1/s], c_z2 [N·s/m] (Table 2 Z).
    pub altitude: AltitudeGains,
    /// Position gains (Table 2 X, Y).
    pub position: PositionGains,
    /// The nominal model whose parameters the law uses as if exact.
    pub model: VehicleParams,
}

impl BacksteppingSettings {
    /// Table 2 gains with a nominal model.
    pub fn with_model(model: VehicleParams) -> Self {
        let s = PmabcSettings::preset(Preset::Abc, model);
        Self {
            roll: s.roll,
            pitch: s.pitch,
            yaw: s.yaw,
            altitude: s.altitude,
            position: s.position,
            model,
        }
    }
}

impl Default for BacksteppingSettings {
    fn default() -> Self {
        Self::with_model(VehicleParams::table1())
    }
}

/// Backstepping with known (nominal) parameters and no adaptation.
#[derive(Clone, Debug)]
pub struct Backstepping {
    inner: Pmabc,
    x0: CtrlState,
}

impl Backstepping {
    /// Build from validated settings.
    pub fn new(settings: BacksteppingSettings) -> Result<Self, SettingsError> {
        let mut s = PmabcSettings::preset(Preset::Abc, settings.model);
        let freeze = |g: AttitudeGains| AttitudeGains {
            gamma: [0.0; 3],
            gamma_rho: 0.0,
            gamma_chi: 0.0,
            ..g
        };
        s.roll = freeze(settings.roll);
        s.pitch = freeze(settings.pitch);
        s.yaw = freeze(settings.yaw);
        s.altitude = AltitudeGains {
            gamma_z1: 0.0,
            ..settings.altitude
        };
        s.position = settings.position;
        let inner = Pmabc::new(s)?;
        let mut x0 = inner.initial_state();
        let t = Truth::from_vehicle(&settings.model, 0.0);
        x0[BETA_PHI..BETA_PHI + 3].copy_from_slice(&t.beta_phi);
        x0[BETA_THETA..BETA_THETA + 3].copy_from_slice(&t.beta_theta);
        x0[BETA_PSI..BETA_PSI + 2].copy_from_slice(&t.beta_psi);
        Ok(Self { inner, x0 })
    }
}

impl ControlLaw for Backstepping {
    fn initial_state(&self) -> CtrlState {
        self.x0
    }
    fn rhs<P: Probe>(
        &self,
        t: f64,
        meas: &Measurement,
        xc: &CtrlState,
        reference: &Reference,
        probe: &mut P,
    ) -> RhsOut {
        self.inner.rhs(t, meas, xc, reference, probe)
    }
    fn post_step(&self, xc: &mut CtrlState) -> StatusFlags {
        self.inner.post_step(xc)
    }
    fn estimates(&self, meas: &Measurement, xc: &CtrlState) -> Estimates {
        self.inner.estimates(meas, xc)
    }
    fn expected(&self, meas: &Measurement, truth: &Truth) -> Estimates {
        self.inner.expected(meas, truth)
    }
}
