//! Geometric tracking control on SE(3): T. Lee, M. Leok, N. H. McClamroch, "Geometric
//! tracking control of a quadrotor UAV on SE(3)", IEEE CDC 2010 (cited as "Lee (n)").
//!
//! Lee's frame is z-*down* (thrust −f R e₃); our plant (eq. (1) of the seed paper) is z-*up*
//! (thrust +U₁ R e₃, gravity −g e₃). Flipping e₃ turns Lee's laws into:
//!
//! * errors, Lee (6)-(7): e_x = x − x_d, e_v = v − ẋ_d;
//! * A = −k_x e_x − k_v e_v + m g e₃ + m ẍ_d (Lee's −(…) − m g e₃ with e₃ → −e₃);
//! * b₃d = A/‖A‖, Lee (12); b₁d from the heading b₁c = (C_ψd, S_ψd, 0) (see below);
//! * thrust f = A · R e₃, Lee (13) (z-up sign);
//! * e_R = ½ vee(R_dᵀR − RᵀR_d), e_Ω = Ω − RᵀR_dΩ_d, Lee (8)-(9);
//! * moment M = −k_R e_R − k_Ω e_Ω + Ω × JΩ − J(Ω̂RᵀR_dΩ_d − RᵀR_dΩ̇_d), Lee (14).
//!
//! # Modelling choice for the seed paper's plant
//!
//! The plant (eq. (1)/(3), [`plant`](crate::model::plant)) is the near-hover model whose
//! rotational states are the ZYX Euler angles η = (φ, θ, ψ) and whose rotational dynamics are
//! J η̈ = −η̇ × Jη̇ + (gyroscopic rotor terms) + (U₂, U₃, U₄), J = diag(I_x, I_y, I_z) (row 8:
//! I_xφ̈ = (I_y − I_z)θ̇ψ̇ + …, which is −(η̇ × Jη̇)_x). So this law takes
//!
//! * R := R_z(ψ)R_y(θ)R_x(φ), whose third column is the plant's thrust direction: in the
//!   thrust f = A·Re₃ the column is [`thrust_direction`] with the configured ÿ sign, exactly as
//!   the plant applies it;
//! * Ω := (φ̇, θ̇, ψ̇), and M = (U₂, U₃, U₄), so that Lee's Ω × JΩ cancels the plant's
//!   inertial coupling exactly. The rotor gyroscopic term (I_mΩ_Φ) is not in Lee's model and
//!   is left to feedback.
//!
//! Lee's kinematics Ṙ = RΩ̂ hold for this pair only to first order about hover, which is the
//! regime the paper's model is valid in.
//!
//! # Desired attitude and its rates
//!
//! R_d is the ZYX attitude with third column b₃d and yaw ψ_d: with d₁ = b₃d,xC_ψ + b₃d,yS_ψ,
//! d₂ = b₃d,xS_ψ − b₃d,yC_ψ, φ_c = asin d₂, θ_c = atan2(d₁, b₃d,z). Its first column
//! (C_θC_ψ, C_θS_ψ, −S_θ) = C_θb₁c − S_θe₃ is orthogonal to b₃d, as Lee's b₁d must be; it
//! differs from Lee's projection of b₁c only at second order in the tilt. Ω_d and Ω̇_d are not
//! differentiated analytically (that needs the jerk and snap of the references): φ_c, θ_c pass
//! through the second-order command filter of the PMABC position loop (spec §2.9,
//! r̈ = ω_n²(c − r) − 2ζω_nṙ), and R_d, Ω_d = (φ̇_d, θ̇_d, ψ̇_d), Ω̇_d are those of the
//! filtered angles, so they are consistent with each other. On a *step* of the position
//! reference the filter's r̈ jumps to ω_n²(φ_c − φ_d), so Lee's feed-forward JΩ̇_d is a torque
//! kick (21.7 N·m for a 1 m x step with Table 1's vehicle, see the example below, against
//! l·k·Ω_max² = 2.76 N·m available): ideal actuators deliver it, rotor-limited ones saturate;
//! smooth references (S2's quintic moves) or a lower `filter_wn` avoid it.
//!
//! **Without position references** (`Reference::xy = None`, attitude scenarios S0/S1): only
//! the z component of A is formed, R_d = R(φ_d, θ_d, ψ_d) from the references with their
//! derivatives as Ω_d, Ω̇_d (no filter), and f = A_z/(Re₃)_z (Δ_z guarded as in the altitude
//! loop), so that the altitude loop is exact instead of losing a factor C_θC_φ.
//!
//! Ω_Φ is evaluated from (U₁, U₄) by the controller's mixer (`OmegaPhiEval::FromU1U4`).
//!
//! # Gains
//!
//! Lee's simulation (Section IV) uses k_x = 16m, k_v = 5.6m (so the translational loop is
//! s² + 5.6s + 16: ω_n = 4 rad/s, ζ = 0.7, whatever the mass) and k_R = 8.81, k_Ω = 2.54 for
//! J₁₁ = 0.0820 kg·m². The settings hold them per unit mass and per unit inertia, so that
//! they scale to the vehicle: k_x = 16 [1/s²], k_v = 5.6 [1/s], k_R = 8.81/0.082 = 107.44
//! [1/s²], k_Ω = 2.54/0.082 = 30.976 [1/s], applied as m_o·k_x, m_o·k_v and J_i·k_R,
//! J_i·k_Ω per axis (attitude loop ω_n = 10.4 rad/s, ζ = 1.49).
//!
//! # Controller state
//!
//! | Slot | Symbol | Unit |
//! |---|---|---|
//! | [`CMD_PHI_F`], `+1` | filtered φ_c and its rate | rad, rad/s |
//! | [`CMD_THETA_F`], `+1` | filtered θ_c and its rate | rad, rad/s |
//!
//! ```
//! use pmabc_core::control::{Discrete, Measurement, Ref3, Reference, Se3, Se3Settings};
//! use pmabc_core::model::VehicleParams;
//! let p = VehicleParams::table1();
//! let mut ctl = Discrete::new(Se3::for_flight(Se3Settings::with_model(p)).unwrap());
//! let mut meas = Measurement::default();
//! meas.x[0] = 1.0; // 1 m short of x_d = 2 m, at rest, level, at the right altitude
//! let r = Reference {
//!     xy: Some([Ref3::hold(2.0), Ref3::hold(0.0)]),
//!     ..Default::default()
//! };
//! let cmd = ctl.update(0.002, &meas, &r);
//! // Lee (13): A = (k_x·m_o·1 m, 0, m_o·g) and f = A·Re₃ = m_o·g while still level.
//! assert_eq!(cmd.u[0], p.m_o * p.g);
//! // The desired attitude tilts towards +x: θ_c = atan2(k_x·1 m, g). The command filter starts
//! // at rest (R_d = R = I, so e_R = e_Ω = 0), and all that acts is Lee's feed-forward
//! // J·Ω̇_d with the filter's θ̈_d = ω_n²·θ_c.
//! let theta_c = libm::atan2(16.0, p.g);
//! let want = p.iy * 50.0 * 50.0 * theta_c;
//! assert!((cmd.u[2] - want).abs() < 1e-12 * want);
//! assert_eq!([cmd.u[1], cmd.u[3]], [0.0, 0.0]);
//! ```

use super::altitude::DELTA_Z_MIN;
use super::pid::{nominal_estimates, truth_estimates};
use super::safe_out;
use super::settings::positive;
use super::settings::SettingsError;
use super::state::{CtrlState, NC};
use super::status::StatusFlags;
use super::{Command, ControlLaw, Estimates, Measurement, Probe, Ref3, Reference, RhsOut, Truth};
use crate::math::{all_finite, asin_clipped, sincos};
use crate::model::plant::thrust_direction;
use crate::model::{idx, Mixer, OmegaPhiDef, VehicleParams, YAccelSign};

/// Command-filter state (φ_c, φ̇_c).
pub const CMD_PHI_F: usize = 0;
/// Command-filter state (θ_c, θ̇_c).
pub const CMD_THETA_F: usize = 2;

/// Smallest ‖A‖ \[N\] divided by, as a fraction of m_o·g: below a hundredth of the weight the
/// thrust direction is undefined (free fall commanded); b₃d falls back to e₃.
const A_MIN_FRAC: f64 = 0.01;

/// Gains of the SE(3) tracking law. Defaults: Lee 2010 Section IV, see the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Se3Settings {
    /// [1/s²] position gain per unit mass, k_x/m (Lee 2010: 16).
    pub k_x: f64,
    /// [1/s] velocity gain per unit mass, k_v/m (Lee 2010: 5.6).
    pub k_v: f64,
    /// [1/s²] attitude gain per unit inertia, k_R/J (Lee 2010: 8.81/0.082 = 107.44).
    pub k_r: f64,
    /// [1/s] angular-rate gain per unit inertia, k_Ω/J (Lee 2010: 2.54/0.082 = 30.976).
    pub k_omega: f64,
    /// [rad/s] natural frequency ω_n of the desired-attitude command filter (spec §2.9: 50).
    pub filter_wn: f64,
    /// \[1\] damping ratio ζ of the command filter (spec §2.9: 1).
    pub filter_zeta: f64,
    /// The nominal model: mass m_o, inertias, mixer (for Ω_Φ).
    pub model: VehicleParams,
    /// Ω_Φ sign convention (must match the plant's, spec §1.5 gap 3).
    pub omega_phi_def: OmegaPhiDef,
    /// ÿ sign of the plant's thrust direction (Re₃ in f = A·Re₃ is built with it). Keep
    /// `Standard`: the attitude inversion and the rotation matrix assume the physical sign,
    /// and with `Paper` the law drives y the wrong way (S2 flew away at 5.97 s; the
    /// simulator refuses the combination).
    pub y_accel: YAccelSign,
}

impl Se3Settings {
    /// Lee 2010's gains with a nominal model.
    pub fn with_model(model: VehicleParams) -> Self {
        Self {
            k_x: 16.0,
            k_v: 5.6,
            k_r: 8.81 / 0.082,
            k_omega: 2.54 / 0.082,
            filter_wn: 50.0,
            filter_zeta: 1.0,
            model,
            omega_phi_def: OmegaPhiDef::NetSpinPlusZ,
            y_accel: YAccelSign::Standard,
        }
    }

    /// Every gain finite and > 0, and a valid model.
    pub fn validate(&self) -> Result<(), SettingsError> {
        // The model first: the defaults are derived from it.
        if self.model.validate().is_err() {
            return Err(SettingsError {
                field: "model",
                value: f64::NAN,
                allowed: "a valid vehicle model",
            });
        }
        positive("se3.k_x", self.k_x)?;
        positive("se3.k_v", self.k_v)?;
        positive("se3.k_r", self.k_r)?;
        positive("se3.k_omega", self.k_omega)?;
        positive("se3.filter_wn", self.filter_wn)?;
        positive("se3.filter_zeta", self.filter_zeta)?;
        Ok(())
    }
}

impl Default for Se3Settings {
    fn default() -> Self {
        Self::with_model(VehicleParams::table1())
    }
}

type M3 = [[f64; 3]; 3];

/// R = R_z(ψ)R_y(θ)R_x(φ) (ZYX, standard sign), row-major.
fn rot_zyx(phi: f64, theta: f64, psi: f64) -> M3 {
    let (sf, cf) = sincos(phi);
    let (st, ct) = sincos(theta);
    let (sp, cp) = sincos(psi);
    [
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ]
}

/// AᵀB.
fn at_b(a: &M3, b: &M3) -> M3 {
    let mut o = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            o[i][j] = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
        }
    }
    o
}

fn mv(a: &M3, v: &[f64; 3]) -> [f64; 3] {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The SE(3) geometric tracking law.
#[derive(Clone, Debug)]
pub struct Se3 {
    s: Se3Settings,
    mixer: Mixer,
}

impl Se3 {
    /// Build from validated settings.
    pub fn new(settings: Se3Settings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self {
            s: settings,
            mixer: Mixer::new(&settings.model, settings.omega_phi_def),
        })
    }

    /// Build for flight: this law reads no truth, so this is [`Se3::new`].
    pub fn for_flight(settings: Se3Settings) -> Result<Self, SettingsError> {
        Self::new(settings)
    }

    /// The settings.
    pub fn settings(&self) -> &Se3Settings {
        &self.s
    }

    fn filter(&self, cmd: f64, r: f64, rd: f64) -> Ref3 {
        let wn = self.s.filter_wn;
        Ref3 {
            r,
            rd,
            rdd: wn * wn * (cmd - r) - 2.0 * self.s.filter_zeta * wn * rd,
        }
    }
}

impl ControlLaw for Se3 {
    fn initial_state(&self) -> CtrlState {
        [0.0; NC]
    }

    fn rhs<P: Probe>(
        &self,
        _t: f64,
        meas: &Measurement,
        xc: &CtrlState,
        r: &Reference,
        probe: &mut P,
    ) -> RhsOut {
        use idx::*;
        let x = &meas.x;
        let s = &self.s;
        let m = &s.model;
        if !(all_finite(x) && all_finite(xc) && r.is_finite()) {
            return safe_out(m, probe, StatusFlags::NONFINITE_INPUT);
        }
        let mut flags = StatusFlags::NONE;
        let mut dxc = [0.0; NC];
        let mass = m.m_o;
        let (kx, kv) = (mass * s.k_x, mass * s.k_v);
        let re3 = thrust_direction(x[PHI], x[THETA], x[PSI], s.y_accel);

        let (f, att) = match r.xy {
            Some([rx, ry]) => {
                let e_x = [x[X] - rx.r, x[Y] - ry.r, x[Z] - r.z.r];
                let e_v = [x[VX] - rx.rd, x[VY] - ry.rd, x[VZ] - r.z.rd];
                let acc = [rx.rdd, ry.rdd, r.z.rdd];
                let mut a = [0.0; 3];
                for i in 0..3 {
                    a[i] = -kx * e_x[i] - kv * e_v[i] + mass * acc[i];
                }
                a[2] += mass * m.g;
                let n = crate::math::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
                let b3d = if n > A_MIN_FRAC * mass * m.g {
                    [a[0] / n, a[1] / n, a[2] / n]
                } else {
                    flags |= StatusFlags::SINGULAR;
                    [0.0, 0.0, 1.0]
                };
                // Lee (13), z-up.
                let f = a[0] * re3[0] + a[1] * re3[1] + a[2] * re3[2];
                let (sp, cp) = sincos(r.psi.r);
                let d1 = b3d[0] * cp + b3d[1] * sp;
                let d2 = b3d[0] * sp - b3d[1] * cp;
                let (phi_c, c) = asin_clipped(d2);
                flags.set_if(c, StatusFlags::REFERENCE_CLIPPED);
                let theta_c = libm::atan2(d1, b3d[2]);
                let fp = self.filter(phi_c, xc[CMD_PHI_F], xc[CMD_PHI_F + 1]);
                let ft = self.filter(theta_c, xc[CMD_THETA_F], xc[CMD_THETA_F + 1]);
                dxc[CMD_PHI_F] = fp.rd;
                dxc[CMD_PHI_F + 1] = fp.rdd;
                dxc[CMD_THETA_F] = ft.rd;
                dxc[CMD_THETA_F + 1] = ft.rdd;
                (f, [fp, ft, r.psi])
            }
            None => {
                let a_z = -kx * (x[Z] - r.z.r) - kv * (x[VZ] - r.z.rd) + mass * (m.g + r.z.rdd);
                let mut dz = re3[2];
                if dz < DELTA_Z_MIN {
                    dz = DELTA_Z_MIN;
                    flags |= StatusFlags::SINGULAR;
                }
                (a_z / dz, [r.phi, r.theta, r.psi])
            }
        };

        // Attitude: Lee (8), (9), (14) with R, Ω as in the module docs.
        let rm = rot_zyx(x[PHI], x[THETA], x[PSI]);
        let rd = rot_zyx(att[0].r, att[1].r, att[2].r);
        let om = [x[DPHI], x[DTHETA], x[DPSI]];
        let om_d = [att[0].rd, att[1].rd, att[2].rd];
        let om_dd = [att[0].rdd, att[1].rdd, att[2].rdd];
        let rdt_r = at_b(&rd, &rm);
        let rt_rd = at_b(&rm, &rd);
        // vee of the skew matrix S = ½(R_dᵀR − RᵀR_d): (S₃₂, S₁₃, S₂₁).
        let e_r = [
            0.5 * (rdt_r[2][1] - rt_rd[2][1]),
            0.5 * (rdt_r[0][2] - rt_rd[0][2]),
            0.5 * (rdt_r[1][0] - rt_rd[1][0]),
        ];
        let om_d_b = mv(&rt_rd, &om_d);
        let om_dd_b = mv(&rt_rd, &om_dd);
        let e_om = [om[0] - om_d_b[0], om[1] - om_d_b[1], om[2] - om_d_b[2]];
        let j = [m.ix, m.iy, m.iz];
        let j_om = [j[0] * om[0], j[1] * om[1], j[2] * om[2]];
        let gyro = cross(&om, &j_om);
        // Ω̂ RᵀR_dΩ_d = Ω × (RᵀR_dΩ_d).
        let hat = cross(&om, &om_d_b);
        let mut u = [f, 0.0, 0.0, 0.0];
        for i in 0..3 {
            u[1 + i] = -j[i] * s.k_r * e_r[i] - j[i] * s.k_omega * e_om[i] + gyro[i]
                - j[i] * (hat[i] - om_dd_b[i]);
        }
        let omega_phi = self.mixer.omega_phi_from_u1u4(u[0], u[3]);
        let cmd = Command { u, omega_phi };
        if !(all_finite(&cmd.u) && omega_phi.is_finite()) {
            return safe_out(m, probe, flags | StatusFlags::NONFINITE_OUTPUT);
        }
        let resp = probe.respond(&cmd);
        flags.set_if(resp.saturated, StatusFlags::SATURATED);
        if !all_finite(&dxc) {
            dxc = [0.0; NC];
            flags |= StatusFlags::NONFINITE_OUTPUT;
        }
        RhsOut {
            cmd,
            dxc,
            flags,
            att_ref: att,
        }
    }

    fn post_step(&self, xc: &mut CtrlState) -> StatusFlags {
        let mut flags = StatusFlags::NONE;
        for v in xc.iter_mut() {
            if !v.is_finite() {
                *v = 0.0;
                flags |= StatusFlags::NONFINITE_OUTPUT;
            }
        }
        flags
    }

    fn estimates(&self, _meas: &Measurement, _xc: &CtrlState) -> Estimates {
        nominal_estimates(&self.s.model, 0.0)
    }

    fn expected(&self, _meas: &Measurement, truth: &Truth) -> Estimates {
        truth_estimates(&self.s.model, truth)
    }
}
