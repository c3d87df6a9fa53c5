//! Helpers shared by the integration tests of `pmabc-core`.
//!
//! Everything here is written from the spec, not from the code under test:
//!
//! * [`spec_plant_rhs`] is eq. (3) with erratum E1, spec §1.2, typed in again from the spec
//!   (coefficients a₁…a₅, b₁…b₃ computed here from the inertias), so that tests can compare
//!   `model::plant::derivative` against an independent transcription;
//! * [`PlantProbe`] closes the loop the way spec §2.10 steps 7-9 describe it: it applies the
//!   command (Ideal actuator, the command's own Ω_Φ) to the plant and reports the plant's
//!   accelerations as the oracle acceleration source;
//! * [`true_betas`] is the truth of spec §2.5-2.7 (β_φ = [I_x, I_y − I_z, I_m],
//!   β_θ = [I_y, I_z − I_x, I_m], β_ψ = [I_z, I_x − I_y]).
#![allow(dead_code)]

use pmabc_core::control::{Command, PlantResponse, Probe, Truth};
use pmabc_core::model::plant::derivative;
use pmabc_core::model::{
    ActuatorModel, ExternalInputs, Mixer, OmegaPhiDef, PlantOptions, PlantState, VehicleParams,
};

/// Eq. (3) with E1 (spec §1.2), transcribed independently of `model::plant`.
///
/// `x = [x, ẋ, y, ẏ, z, ż, φ, φ̇, θ, θ̇, ψ, ψ̇]`, `u = [U₁, U₂, U₃, U₄]`, `rho = ϱ`, `rec = Qχ`.
pub fn spec_plant_rhs(
    p: &VehicleParams,
    mass: f64,
    x: &PlantState,
    u: &[f64; 4],
    om: f64,
    rho: [f64; 3],
    rec: [f64; 2],
) -> PlantState {
    let (ix, iy, iz, im) = (p.ix, p.iy, p.iz, p.i_m);
    let a1 = (iy - iz) / ix;
    let a2 = im / ix;
    let a3 = (iz - ix) / iy;
    let a4 = im / iy;
    let a5 = (ix - iy) / iz;
    let (b1, b2, b3) = (1.0 / ix, 1.0 / iy, 1.0 / iz);
    let (sf, cf) = (x[6].sin(), x[6].cos());
    let (st, ct) = (x[8].sin(), x[8].cos());
    let (sp, cp) = (x[10].sin(), x[10].cos());
    let at = u[0] / mass;
    [
        x[1],
        at * (st * cf * cp + sf * sp),
        x[3],
        at * (st * cf * sp - sf * cp),
        x[5],
        at * ct * cf - p.g,
        x[7],
        a1 * x[9] * x[11] - a2 * om * x[9] + b1 * u[1] + rho[0] - rec[0],
        x[9],
        a3 * x[7] * x[11] + a4 * om * x[7] + b2 * u[2] + rho[1] - rec[1],
        x[11],
        a5 * x[7] * x[9] + b3 * u[3] + rho[2],
    ]
}

/// The true parameter vectors of spec §2.5-2.7 (physical pitch gyro sign, +I_m).
pub fn true_betas(p: &VehicleParams) -> ([f64; 3], [f64; 3], [f64; 2]) {
    (
        [p.ix, p.iy - p.iz, p.i_m],
        [p.iy, p.iz - p.ix, p.i_m],
        [p.iz, p.ix - p.iy],
    )
}

/// Table 1 with asymmetric inertias: I_y = 1.3·I_x, I_z = 1.8·I_x. The triangle inequality
/// holds (1.8 ≤ 1 + 1.3, 1.3 ≤ 1 + 1.8, 1 ≤ 1.3 + 1.8), and every β₂ is non-zero:
/// β_φ2 = −0.5·I_x, β_θ2 = +0.8·I_x, β_ψ2 = −0.3·I_x.
pub fn asymmetric() -> VehicleParams {
    let mut p = VehicleParams::table1();
    p.iy = 1.3 * p.ix;
    p.iz = 1.8 * p.ix;
    assert!(p.validate().is_ok());
    p
}

/// A simulator-side probe for one right-hand-side evaluation (spec §2.10 steps 7-9):
/// it applies the command through the Ideal actuator with the command's Ω_Φ to
/// `model::plant::derivative`, remembers the plant derivative, and returns the plant's
/// [φ̈, θ̈, ψ̈, z̈] as the oracle accelerations. No disturbance, no recoil (scenario S0).
pub struct PlantProbe {
    /// The true vehicle.
    pub p: VehicleParams,
    /// Payload m_p [kg]; the plant mass is m_o + m_p.
    pub m_p: f64,
    /// The plant state at this evaluation.
    pub x: PlantState,
    /// External inputs (zero in S0).
    pub ext: ExternalInputs,
    /// The plant derivative computed in `respond`.
    pub dx: Option<PlantState>,
    /// The command seen in `respond`.
    pub cmd: Option<Command>,
    /// Number of `respond` calls.
    pub calls: usize,
}

impl PlantProbe {
    /// A probe for vehicle `p` with payload `m_p` at plant state `x`.
    pub fn new(p: VehicleParams, m_p: f64, x: PlantState) -> Self {
        Self {
            p,
            m_p,
            x,
            ext: ExternalInputs::default(),
            dx: None,
            cmd: None,
            calls: 0,
        }
    }
}

impl Probe for PlantProbe {
    fn respond(&mut self, cmd: &Command) -> PlantResponse {
        let mixer = Mixer::new(&self.p, OmegaPhiDef::NetSpinPlusZ);
        let act = ActuatorModel::Ideal.apply(&mixer, &cmd.u);
        let c = self.p.coeffs();
        let dx = derivative(
            &c,
            &self.p,
            &PlantOptions::default(),
            self.p.m_o + self.m_p,
            &self.x,
            &act.u,
            cmd.omega_phi,
            &self.ext,
        );
        self.dx = Some(dx);
        self.cmd = Some(*cmd);
        self.calls += 1;
        PlantResponse {
            accel: Some([dx[7], dx[9], dx[11], dx[5]]),
            saturated: act.saturated,
        }
    }

    fn truth(&self) -> Option<Truth> {
        Some(Truth::from_vehicle(&self.p, self.m_p))
    }
}
