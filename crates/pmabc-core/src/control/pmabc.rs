//! The complete PMABC controller: position loop (44) → attitude references, altitude loop
//! (35)-(43), attitude channels (13)-(34) and their pitch/yaw instances, wired in the
//! evaluation order of spec §2.10 so that there is no algebraic loop.
//!
//! Regressors of the three channels (spec §2.5-2.7):
//!
//! | Channel | β | Y₂ | Y₃ |
//! |---|---|---|---|
//! | roll | [I_x, I_y − I_z, I_m] | x₁₀x₁₂ | −Ω_Φx₁₀ |
//! | pitch | [I_y, I_z − I_x, I_m] | x₈x₁₂ | +Ω_Φx₈ (E23; −Ω_Φx₈ with truth −I_m for `PitchGyroSign::Paper`) |
//! | yaw | [I_z, I_x − I_y] | x₈x₁₀ | – |

use super::adaptation::projection::ConvexSet;
use super::altitude::{Altitude, AltitudeInput, DELTA_Z_MIN};
use super::channel::{Channel, ChannelInput};
use super::differentiator::levant;
use super::position::Position;
use super::settings::*;
use super::state::*;
use super::status::StatusFlags;
use super::{
    Command, ControlLaw, Estimates, Measurement, Probe, Reference, RhsOut, RhsReport, Truth,
};
use crate::math::{all_finite, norm};
use crate::model::{idx, Mixer, OmegaPhiEval, VehicleParams};

/// The PMABC controller (and, under the `Abc` preset, the ABC baseline).
#[derive(Clone, Debug)]
pub struct Pmabc {
    settings: PmabcSettings,
    roll: Channel<3>,
    pitch: Channel<3>,
    yaw: Channel<2>,
    alt: Altitude,
    pos: Position,
    mixer: Mixer,
    pitch_sign: f64,
}

fn model_betas(p: &VehicleParams, pitch_sign: f64) -> ([f64; 3], [f64; 3], [f64; 2]) {
    let t = Truth::from_vehicle(p, 0.0);
    let mut th = t.beta_theta;
    th[2] *= pitch_sign;
    (t.beta_phi, th, t.beta_psi)
}

fn set_for<const N: usize>(
    set: &ProjectionSet,
    proj: ProjectionMode,
    beta: &[f64; N],
    axis_inertia: f64,
    i_m: f64,
    gyro_sign: f64,
) -> ConvexSet<N> {
    // The set is built even when projection is off: ABC does not project, but spec §5 M8
    // reports where its estimates go relative to the compared preset's set.
    let _ = proj;
    match *set {
        ProjectionSet::Ball { radius_factor } => ConvexSet::Ball {
            radius: radius_factor * norm(beta),
        },
        ProjectionSet::Box {
            beta1,
            beta2,
            beta3,
        } => {
            let mut lo = [0.0; N];
            let mut hi = [0.0; N];
            let b = [beta1, beta2, beta3];
            for j in 0..N {
                let scale = if j == 2 { i_m } else { axis_inertia };
                let (mut l, mut h) = (b[j][0] * scale, b[j][1] * scale);
                if j == 2 && gyro_sign < 0.0 {
                    (l, h) = (-h, -l);
                }
                lo[j] = l;
                hi[j] = h;
            }
            ConvexSet::Box { lo, hi }
        }
    }
}

impl Pmabc {
    /// Build from validated settings (simulation use: oracle switches allowed; the simulator
    /// must then supply the truth through its [`Probe`]).
    pub fn new(settings: PmabcSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        let s = &settings.switches;
        let m = &settings.model;
        let pitch_sign = match s.pitch_gyro {
            PitchGyroSign::Corrected => 1.0,
            PitchGyroSign::Paper => -1.0,
        };
        let (b_phi, b_theta, b_psi) = model_betas(m, pitch_sign);
        let q = m.q(settings.q_def);
        let scale = |b: &[f64]| -> [f64; 3] {
            let mut o = [0.0; 3];
            for (i, v) in b.iter().enumerate() {
                o[i] = settings.prior_scale * v;
            }
            o
        };
        let nom_psi = scale(&b_psi);
        let mk3 = |gains: AttitudeGains, beta: [f64; 3], inertia: f64, gs: f64| Channel::<3> {
            gains,
            q,
            has_chi: true,
            alpha_dot: s.alpha_dot,
            di: s.di,
            sign: s.sign,
            dist: s.dist,
            projection: s.projection,
            set: set_for(&s.set, s.projection, &beta, inertia, m.i_m, gs),
            nominal: scale(&beta),
            literal_dir: [-1.0, -1.0, 1.0],
        };
        let roll = mk3(settings.roll, b_phi, m.ix, 1.0);
        let pitch = mk3(settings.pitch, b_theta, m.iy, pitch_sign);
        let yaw = Channel::<2> {
            gains: settings.yaw,
            q: 0.0,
            has_chi: false,
            alpha_dot: s.alpha_dot,
            di: s.di,
            sign: s.sign,
            dist: s.dist,
            projection: s.projection,
            set: set_for(&s.set, s.projection, &b_psi, m.iz, m.i_m, 1.0),
            nominal: [nom_psi[0], nom_psi[1]],
            literal_dir: [-1.0, -1.0],
        };
        // Mass interval: projected onto when bounds are set; reported (M8) against
        // [0, m_p,max] when they are not (ABC).
        let (bounds, report) = match s.mass_bounds {
            MassBounds::None => (
                ConvexSet::Unbounded,
                ConvexSet::Box {
                    lo: [0.0],
                    hi: [settings.m_p_max],
                },
            ),
            MassBounds::Interval { lo, hi } => (
                ConvexSet::Box { lo: [lo], hi: [hi] },
                ConvexSet::Box { lo: [lo], hi: [hi] },
            ),
        };
        let alt = Altitude {
            gains: settings.altitude,
            m_o: m.m_o,
            g: m.g,
            structure: s.alt_structure,
            update_sign: s.alt_update_sign,
            di: s.mass_di,
            sign: s.mass_sign,
            law: s.mass_law,
            alpha_dot: s.alpha_dot,
            // A configured mass interval acts also when the attitude estimates are not
            // projected: spec §8 gives the mass bounds a row of their own, and ABC (§3) has
            // none. Under `Off` it takes §2.4's boundary rule (N16's one-dimensional box under
            // the standard operator); before, `abc` with an interval let β̂_z2 fall to
            // −0.65 kg as if unbounded (found by the independent reference, 15 December).
            projection: match (s.mass_bounds, s.projection) {
                (MassBounds::Interval { .. }, ProjectionMode::Off) => {
                    ProjectionMode::Standard { weighted: false }
                }
                (_, p) => p,
            },
            bounds,
            report,
        };
        let pos = Position {
            gains: settings.position,
            alpha_dot: s.alpha_dot,
            mode: s.pos_to_angle,
        };
        let mixer = Mixer::new(m, settings.omega_phi_def);
        Ok(Self {
            settings,
            roll,
            pitch,
            yaw,
            alt,
            pos,
            mixer,
            pitch_sign,
        })
    }

    /// Build for flight: refuses settings that read the simulator's truth (oracle signs or
    /// accelerations), which is what makes an oracle impossible to use by accident on a
    /// vehicle.
    pub fn for_flight(settings: PmabcSettings) -> Result<Self, SettingsError> {
        if settings.requires_truth() {
            return Err(SettingsError {
                field: "switches",
                value: f64::NAN,
                allowed:
                    "no oracle sign or oracle acceleration in flight (use the practical preset)",
            });
        }
        Self::new(settings)
    }

    /// The settings.
    pub fn settings(&self) -> &PmabcSettings {
        &self.settings
    }

    /// The altitude loop's configuration.
    pub fn altitude(&self) -> &Altitude {
        &self.alt
    }

    /// The roll channel's configuration.
    pub fn roll(&self) -> &Channel<3> {
        &self.roll
    }

    /// The pitch channel's configuration.
    pub fn pitch(&self) -> &Channel<3> {
        &self.pitch
    }

    /// The yaw channel's configuration.
    pub fn yaw(&self) -> &Channel<2> {
        &self.yaw
    }

    /// The mixer of the controller's model (for Ω_Φ).
    pub fn mixer(&self) -> &Mixer {
        &self.mixer
    }

    /// Truth in the controller's parameterisation (pitch gyro sign applied).
    fn own_truth(&self, t: &Truth) -> ([f64; 3], [f64; 3], [f64; 2]) {
        let mut th = t.beta_theta;
        th[2] *= self.pitch_sign;
        (t.beta_phi, th, t.beta_psi)
    }

    /// Move every projected estimate to the nearest point of its set (spec §2.4 discrete
    /// re-projection). Returns true when something moved.
    fn reproject_all(&self, xc: &mut CtrlState) -> bool {
        // In place on the state's own slots (copying each estimate out and back cost more
        // than the test itself, after every step).
        // The slots are constants inside NC, so every `if let` holds and folds away.
        let mut moved = false;
        if let Some(b) = slots_mut(xc, BETA_PHI) {
            moved |= self.roll.set.reproject(b);
        }
        if let Some(b) = slots_mut(xc, BETA_THETA) {
            moved |= self.pitch.set.reproject(b);
        }
        if let Some(b) = slots_mut(xc, BETA_PSI) {
            moved |= self.yaw.set.reproject(b);
        }
        if let Some(m) = slots_mut(xc, BETA_Z2) {
            moved |= self.alt.bounds.reproject(m);
        }
        moved
    }

    /// Δ_z = C_θC_φ (eq. (35)), floored at `DELTA_Z_MIN`; the cosines from `trig` when the
    /// probe supplied them (they are then exactly libm's, [`Probe::measured_trig`]).
    fn delta_z(
        x: &crate::model::PlantState,
        trig: Option<crate::model::plant::AttitudeTrig>,
    ) -> (f64, bool) {
        let dz = match trig {
            Some(t) => t.theta.1 * t.phi.1,
            None => libm::cos(x[idx::THETA]) * libm::cos(x[idx::PHI]),
        };
        if dz < DELTA_Z_MIN {
            (DELTA_Z_MIN, true)
        } else {
            (dz, false)
        }
    }

    /// The safe command of every law (hover thrust of the model, zero torques), every
    /// controller state held (`dxc` = 0).
    fn safe_report<P: Probe>(
        &self,
        probe: &mut P,
        flags: StatusFlags,
        dxc: &mut CtrlState,
    ) -> RhsReport {
        super::safe_report(&self.settings.model, probe, flags, dxc)
    }
}

fn arr3(xc: &CtrlState, i: usize) -> [f64; 3] {
    [xc[i], xc[i + 1], xc[i + 2]]
}

/// The N slots of `xc` from `i` on, as an array borrowed in place (`None` if they do not fit).
#[inline(always)]
fn slots_mut<const N: usize>(xc: &mut CtrlState, i: usize) -> Option<&mut [f64; N]> {
    xc.get_mut(i..)?.first_chunk_mut()
}

impl ControlLaw for Pmabc {
    fn initial_state(&self) -> CtrlState {
        // All estimates 0 (spec §4.1 [A]); the y_f filter starts in steady hover, y_f = m_o·g,
        // so that the composite law sees no spurious prediction error at t = 0.
        let mut xc = [0.0; NC];
        xc[MASS_YF] = self.settings.model.m_o * self.settings.model.g;
        // A projected estimate must start inside its set: 0 is inside every ball, but a box
        // such as β₁ ∈ [0.5, 2]·I excludes it, so the start is moved to the nearest point of
        // the set (for that box: β₁ = 0.5·I).
        if !matches!(self.settings.switches.projection, ProjectionMode::Off) {
            self.reproject_all(&mut xc);
        }
        xc
    }

    fn initial_state_at(&self, meas: &Measurement) -> CtrlState {
        // The dirty derivative's states w (spec §2.3) start at the measured φ̇, θ̇, ψ̇, ż, so
        // the filtered acceleration (x − w)/τ starts at 0 rather than at x/τ; so does the
        // mass law's ż filter (spec §6.2: φ_f = (ż − w)/τ_m + g starts at g, not at
        // g + ż/τ_m; found by the independent reference with a velocity bias, 15 December).
        let mut xc = self.initial_state();
        if meas.x[idx::VZ].is_finite() {
            xc[MASS_W] = meas.x[idx::VZ];
        }
        // Levant's z₀ likewise starts on the signal (z₁ = 0: at rest no acceleration).
        if matches!(
            self.settings.switches.accel,
            AccelSource::DirtyDerivative { .. } | AccelSource::Levant { .. }
        ) {
            let x = &meas.x;
            for (i, r) in [x[idx::DPHI], x[idx::DTHETA], x[idx::DPSI], x[idx::VZ]]
                .into_iter()
                .enumerate()
            {
                if r.is_finite() {
                    xc[ACC_FILT + i] = r;
                }
            }
        }
        xc
    }

    #[inline(always)]
    fn rhs<P: Probe>(
        &self,
        t: f64,
        meas: &Measurement,
        xc: &CtrlState,
        r: &Reference,
        probe: &mut P,
    ) -> RhsOut {
        let mut dxc = [0.0; NC];
        let o = self.rhs_into(t, meas, xc, r, probe, &mut dxc);
        RhsOut {
            cmd: o.cmd,
            dxc,
            flags: o.flags,
            att_ref: o.att_ref,
        }
    }

    /// The evaluation itself (`rhs` is this with a local `dxc`): the derivative is written
    /// straight into the caller's buffer (the closed loop's controller slots).
    #[inline(always)]
    fn rhs_into<P: Probe>(
        &self,
        _t: f64,
        meas: &Measurement,
        xc: &CtrlState,
        r: &Reference,
        probe: &mut P,
        dxc: &mut CtrlState,
    ) -> RhsReport {
        use idx::*;
        let x = &meas.x;
        // Rotor telemetry is read only by `OmegaPhiEval::Measured`; a bad value elsewhere is
        // not this law's input.
        let omega_ok = !matches!(
            self.settings.switches.omega_phi_eval,
            OmegaPhiEval::Measured
        ) || meas.omega.is_none_or(|w| all_finite(&w));
        if !(all_finite(x) && all_finite(xc) && r.is_finite() && omega_ok) {
            return self.safe_report(probe, StatusFlags::NONFINITE_INPUT, dxc);
        }
        let s = &self.settings.switches;
        let mut flags = StatusFlags::NONE;

        // 2. Altitude: U₁ does not depend on Ω_Φ.
        let (delta_z, singular) = Self::delta_z(x, probe.measured_trig());
        flags.set_if(singular, StatusFlags::SINGULAR);
        let a_in = AltitudeInput {
            z: x[Z],
            vz: x[VZ],
            r: r.z,
            delta_z,
            beta_hat: xc[BETA_Z2],
            w: xc[MASS_W],
            y_f: xc[MASS_YF],
        };
        let a_law = self.alt.law(&a_in);
        let u1 = a_law.u1;

        // 3. Position loop → command-filtered roll and pitch references (S2).
        *dxc = [0.0; NC];
        let (phi_ref, theta_ref) = match r.xy {
            Some([rx, ry]) => {
                let m_hat = self.alt.mass_hat(xc[BETA_Z2], delta_z);
                // β̂ = m̂/U₁ needs U₁ > 0 (Remark 1); a tenth of the nominal hover thrust is a
                // floor that is never reached in controlled flight.
                let u1_floor = 0.1 * self.settings.model.m_o * self.settings.model.g;
                flags.set_if(u1 < u1_floor, StatusFlags::SINGULAR);
                let po = self.pos.commands(
                    x[X],
                    x[VX],
                    x[Y],
                    x[VY],
                    x[PSI],
                    &rx,
                    &ry,
                    m_hat,
                    u1.max(u1_floor),
                );
                flags.set_if(po.clipped, StatusFlags::REFERENCE_CLIPPED);
                let fp = self.pos.filter(po.phi_c, xc[CMD_PHI], xc[CMD_PHI + 1]);
                let ft = self
                    .pos
                    .filter(po.theta_c, xc[CMD_THETA], xc[CMD_THETA + 1]);
                dxc[CMD_PHI] = fp.rd;
                dxc[CMD_PHI + 1] = fp.rdd;
                dxc[CMD_THETA] = ft.rd;
                dxc[CMD_THETA + 1] = ft.rdd;
                (fp, ft)
            }
            None => (r.phi, r.theta),
        };

        // 4. Yaw: U₄.
        let y_in = ChannelInput::<2> {
            x_a: x[PSI],
            x_r: x[DPSI],
            r: r.psi,
            y: [0.0, x[DPHI] * x[DTHETA]],
            beta_hat: [xc[BETA_PSI], xc[BETA_PSI + 1]],
            rho_hat: xc[RHO_PSI],
            chi_hat: 0.0,
            d_hat: xc[D_HAT + 2],
        };
        let y_law = self.yaw.law(&y_in);
        let u4 = y_law.u;

        // 5. Ω_Φ from (U₁, U₄) (spec §1.5 gap 4), or from measured rotor speeds.
        let mut omega_phi = match (s.omega_phi_eval, meas.omega) {
            (OmegaPhiEval::Measured, Some(w)) => self.mixer.omega_phi_from_speeds(&w),
            _ => self.mixer.omega_phi_from_u1u4(u1, u4),
        };

        // 6. Roll and pitch: U₂, U₃.
        let sp = self.pitch_sign;
        let rp_inputs = |om: f64| {
            let ri = ChannelInput::<3> {
                x_a: x[PHI],
                x_r: x[DPHI],
                r: phi_ref,
                y: [0.0, x[DTHETA] * x[DPSI], -om * x[DTHETA]],
                beta_hat: arr3(xc, BETA_PHI),
                rho_hat: xc[RHO_PHI],
                chi_hat: xc[CHI_PHI],
                d_hat: xc[D_HAT],
            };
            let pi = ChannelInput::<3> {
                x_a: x[THETA],
                x_r: x[DTHETA],
                r: theta_ref,
                y: [0.0, x[DPHI] * x[DPSI], sp * om * x[DPHI]],
                beta_hat: arr3(xc, BETA_THETA),
                rho_hat: xc[RHO_THETA],
                chi_hat: xc[CHI_THETA],
                d_hat: xc[D_HAT + 1],
            };
            (ri, pi)
        };
        let (mut r_in, mut p_in) = rp_inputs(omega_phi);
        let mut r_law = self.roll.law(&r_in);
        let mut p_law = self.pitch.law(&p_in);
        if let OmegaPhiEval::FixedPoint { iters } = s.omega_phi_eval {
            for _ in 0..iters {
                omega_phi = self.mixer.omega_phi_from_u(&[u1, r_law.u, p_law.u, u4]);
                (r_in, p_in) = rp_inputs(omega_phi);
                r_law = self.roll.law(&r_in);
                p_law = self.pitch.law(&p_in);
            }
        }
        let cmd = Command {
            u: [u1, r_law.u, p_law.u, u4],
            omega_phi,
        };
        if !(all_finite(&cmd.u) && omega_phi.is_finite()) {
            return self.safe_report(probe, flags | StatusFlags::NONFINITE_OUTPUT, dxc);
        }

        // 7.-8. Actuators and plant (inside the probe).
        let resp = probe.respond(&cmd);
        flags.set_if(resp.saturated, StatusFlags::SATURATED);

        // 9. DI accelerations.
        let accel = match s.accel {
            AccelSource::Oracle => match resp.accel {
                Some(a) => a,
                None => {
                    if !matches!(s.di, DiForm::Off) || !matches!(s.mass_di, DiForm::Off) {
                        flags |= StatusFlags::ORACLE_MISSING;
                    }
                    // With no oracle the DI magnitude falls back to the reference
                    // acceleration, i.e. only the rate-error part remains.
                    [phi_ref.rdd, theta_ref.rdd, r.psi.rdd, r.z.rdd]
                }
            },
            AccelSource::DirtyDerivative { tau } => {
                let rates = [x[DPHI], x[DTHETA], x[DPSI], x[VZ]];
                let mut a = [0.0; 4];
                for i in 0..4 {
                    a[i] = (rates[i] - xc[ACC_FILT + i]) / tau;
                    dxc[ACC_FILT + i] = a[i];
                }
                a
            }
            AccelSource::Levant { lipschitz } => {
                // Spec §6.3: the differentiator's z₁ is the acceleration (differentiator.rs).
                let rates = [x[DPHI], x[DTHETA], x[DPSI], x[VZ]];
                let mut a = [0.0; 4];
                for i in 0..4 {
                    a[i] = xc[ACC_RATE + i];
                    let (z0_dot, z1_dot) = levant(xc[ACC_FILT + i], a[i], rates[i], lipschitz);
                    dxc[ACC_FILT + i] = z0_dot;
                    dxc[ACC_RATE + i] = z1_dot;
                }
                a
            }
        };

        // 10. Adaptive derivatives.
        let truth = probe.truth();
        let own = truth.as_ref().map(|t| self.own_truth(t));
        let (bd_r, dr_r, f_r) =
            self.roll
                .adapt(&r_in, &r_law, accel[0], own.as_ref().map(|o| &o.0));
        let (bd_p, dr_p, f_p) =
            self.pitch
                .adapt(&p_in, &p_law, accel[1], own.as_ref().map(|o| &o.1));
        let (bd_y, dr_y, f_y) = self
            .yaw
            .adapt(&y_in, &y_law, accel[2], own.as_ref().map(|o| &o.2));
        let m_truth = truth.map(|t| self.alt.truth(t.m_p, delta_z));
        let (bd_z, w_dot, yf_dot, f_z) = self.alt.adapt(&a_in, &a_law, accel[3], m_truth);
        flags |= f_r | f_p | f_y | f_z;

        let saturated = resp.saturated && s.freeze_on_saturation;
        flags.set_if(saturated, StatusFlags::ADAPTATION_FROZEN);
        // A hold request (a shot, docs/errata.md N6) freezes the same set as saturation: the
        // β̂ and also ϱ̂, χ̂, d̂. Holding β̂ alone is not enough: ϱ̂ winds up on the impulse,
        // and as only the product β₁ϱ is identifiable (spec §6.5) its unwinding drags β̂₁
        // along with it (the one-hour soak drifts alike with a β̂-only hold).
        let hold = probe.hold_adaptation();
        flags.set_if(hold, StatusFlags::ADAPTATION_HELD);
        let freeze = saturated || hold;
        if !freeze {
            dxc[BETA_PHI..BETA_PHI + 3].copy_from_slice(&bd_r);
            dxc[RHO_PHI] = dr_r.rho;
            dxc[CHI_PHI] = dr_r.chi;
            dxc[BETA_THETA..BETA_THETA + 3].copy_from_slice(&bd_p);
            dxc[RHO_THETA] = dr_p.rho;
            dxc[CHI_THETA] = dr_p.chi;
            dxc[BETA_PSI..BETA_PSI + 2].copy_from_slice(&bd_y);
            dxc[RHO_PSI] = dr_y.rho;
            dxc[BETA_Z2] = bd_z;
            dxc[D_HAT] = dr_r.d;
            dxc[D_HAT + 1] = dr_p.d;
            dxc[D_HAT + 2] = dr_y.d;
        }
        dxc[MASS_W] = w_dot;
        dxc[MASS_YF] = yf_dot;
        if !all_finite(dxc) {
            // Never integrate a non-finite estimate: hold every state for this evaluation.
            *dxc = [0.0; NC];
            flags |= StatusFlags::NONFINITE_OUTPUT;
        }
        RhsReport {
            cmd,
            flags,
            att_ref: [phi_ref, theta_ref, r.psi],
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
        if self.settings.switches.reproject {
            flags.set_if(self.reproject_all(xc), StatusFlags::REPROJECTED);
        }
        flags
    }

    fn estimates(&self, meas: &Measurement, xc: &CtrlState) -> Estimates {
        let (dz, _) = Self::delta_z(&meas.x, None);
        let bp = arr3(xc, BETA_PHI);
        let bt = arr3(xc, BETA_THETA);
        let by = [xc[BETA_PSI], xc[BETA_PSI + 1]];
        Estimates {
            beta_phi: bp,
            beta_theta: bt,
            beta_psi: by,
            rho: [xc[RHO_PHI], xc[RHO_THETA], xc[RHO_PSI]],
            chi: [xc[CHI_PHI], xc[CHI_THETA]],
            d: arr3(xc, D_HAT),
            beta_z2: xc[BETA_Z2],
            m_p: self.alt.payload_hat(xc[BETA_Z2], dz),
            mass: self.alt.mass_hat(xc[BETA_Z2], dz),
            f: [
                self.roll.set.f(&bp),
                self.pitch.set.f(&bt),
                self.yaw.set.f(&by),
            ],
            f_mass: self.alt.report.f(&[xc[BETA_Z2]]),
        }
    }

    fn expected(&self, meas: &Measurement, truth: &Truth) -> Estimates {
        let (dz, _) = Self::delta_z(&meas.x, None);
        let (bp, bt, by) = self.own_truth(truth);
        let m = &self.settings.model;
        Estimates {
            beta_phi: bp,
            beta_theta: bt,
            beta_psi: by,
            beta_z2: self.alt.truth(truth.m_p, dz),
            m_p: truth.m_p,
            mass: m.m_o + truth.m_p,
            ..Default::default()
        }
    }
}
