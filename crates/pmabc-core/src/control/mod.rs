//! Control laws and the one shape they all share.
//!
//! Every law is a struct built from a validated settings struct, with a continuous-time
//! right-hand side [`ControlLaw::rhs`] `(t, measurement, controller state, reference) →
//! (inputs, controller-state derivative)` that the simulator integrates together with the
//! plant (RK4 evaluates it at every stage, spec §4.7), its in-place form
//! [`ControlLaw::rhs_into`] (the same evaluation writing the controller-state derivative into
//! a caller's buffer, e.g. the controller slots of the closed-loop derivative, so that no
//! state-sized array is returned and copied per evaluation), a post-step hook (the discrete
//! re-projection, spec §2.4), and a discrete wrapper [`Discrete`] with `update(dt, …)`,
//! `reset()` and `status()` for flight code.
//!
//! Truth that only a simulator has (true parameters for oracle signs, the plant's own
//! accelerations) enters through one explicit argument, the [`Probe`]; flight code passes
//! [`FlightProbe`], and [`Pmabc::for_flight`] refuses settings that would need more.

pub mod adaptation;
pub mod altitude;
pub mod baseline;
pub mod channel;
pub mod differentiator;
pub mod pid;
pub mod pmabc;
pub mod position;
pub mod presets;
pub mod se3;
pub mod settings;
pub mod state;
pub mod status;

pub use baseline::{Backstepping, BacksteppingSettings};
pub use pid::{Pid, PidSettings};
pub use pmabc::Pmabc;
pub use presets::Preset;
pub use se3::{Se3, Se3Settings};
pub use settings::PmabcSettings;
pub use state::{CtrlState, NC};
pub use status::{Health, Status, StatusFlags};

use crate::model::{PlantState, VehicleParams};

/// A reference signal and its first two time derivatives (one per lane for a
/// [`crate::lanes::Real`] other than `f64`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ref3<T = f64> {
    /// Value r.
    pub r: T,
    /// First derivative ṙ.
    pub rd: T,
    /// Second derivative r̈.
    pub rdd: T,
}

impl Ref3 {
    /// A constant reference.
    pub const fn hold(r: f64) -> Self {
        Self {
            r,
            rd: 0.0,
            rdd: 0.0,
        }
    }
}

/// References for one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reference {
    /// Altitude z_d \[m\].
    pub z: Ref3,
    /// Roll φ_d \[rad\]; ignored when `xy` is set (the position loop supplies it).
    pub phi: Ref3,
    /// Pitch θ_d \[rad\]; ignored when `xy` is set.
    pub theta: Ref3,
    /// Yaw ψ_d \[rad\].
    pub psi: Ref3,
    /// Position references (x_d, y_d) \[m\]; when present the position loop (44) computes the
    /// roll and pitch references.
    pub xy: Option<[Ref3; 2]>,
}

impl Reference {
    /// True when every value a law reads is finite: z and ψ, and (x, y) when set or else φ
    /// and θ (which are ignored when `xy` is set, so a NaN there is not an input).
    #[allow(clippy::eq_op)] // v − v is the test itself (as in `math::all_finite`), not a typo
    pub fn is_finite(&self) -> bool {
        // One branch-free pass over the 12 values that are read, with `math::all_finite`'s
        // test (v − v is +0 when v is finite and NaN otherwise, and a NaN term makes the sum
        // NaN whatever the order), summed straight from the fields: gathering them into an
        // array first cost a copy of each at every evaluation.
        let (z, p) = (&self.z, &self.psi);
        let (a, b) = match &self.xy {
            Some([x, y]) => (x, y),
            None => (&self.phi, &self.theta),
        };
        let d = |q: &Ref3| (q.r - q.r) + (q.rd - q.rd) + (q.rdd - q.rdd);
        (d(z) + d(p)) + (d(a) + d(b)) == 0.0
    }
}

/// What the controller measures: the full plant state (the paper's state feedback) and,
/// optionally, the rotor speeds (ESC telemetry).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement {
    /// `[x, ẋ, y, ẏ, z, ż, φ, φ̇, θ, θ̇, ψ, ψ̇]`.
    pub x: PlantState,
    /// Measured rotor speeds Ω₁…Ω₄ [rad/s], if available. Used only under
    /// `OmegaPhiEval::Measured` (for Ω_Φ); `None` (default) leaves every law as in the paper.
    pub omega: Option<[f64; 4]>,
}

impl Measurement {
    /// A measurement of the plant state only (no rotor speeds).
    pub const fn from_state(x: PlantState) -> Self {
        Self { x, omega: None }
    }
}

/// The physical truth, available only in simulation (oracle signs, metrics).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Truth {
    /// β_φ = [I_x, I_y − I_z, I_m] [kg·m²] (spec §2.5).
    pub beta_phi: [f64; 3],
    /// β_θ = [I_y, I_z − I_x, I_m] [kg·m²] (spec §2.6, physical sign).
    pub beta_theta: [f64; 3],
    /// β_ψ = [I_z, I_x − I_y] [kg·m²] (spec §2.7).
    pub beta_psi: [f64; 2],
    /// Payload mass m_p \[kg\].
    pub m_p: f64,
}

impl Truth {
    /// The true parameters of a vehicle carrying payload `m_p`.
    pub fn from_vehicle(p: &VehicleParams, m_p: f64) -> Self {
        Self {
            beta_phi: [p.ix, p.iy - p.iz, p.i_m],
            beta_theta: [p.iy, p.iz - p.ix, p.i_m],
            beta_psi: [p.iz, p.ix - p.iy],
            m_p,
        }
    }
}

/// Commands for the plant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// U₁ \[N\], U₂, U₃, U₄ [N·m].
    pub u: [f64; 4],
    /// Ω_Φ [rad/s] as the controller evaluated it; the plant must use the same value
    /// (spec §1.5 gap 4).
    pub omega_phi: f64,
}

/// The plant's answer to a command inside one right-hand-side evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantResponse {
    /// Plant accelerations [φ̈, θ̈, ψ̈, z̈] (the oracle acceleration source), if known.
    pub accel: Option<[f64; 4]>,
    /// True when the actuators saturated.
    pub saturated: bool,
}

/// The explicit channel through which a simulator hands a controller what only it knows.
///
/// `respond` is called exactly once per [`ControlLaw::rhs`] (or [`ControlLaw::rhs_into`])
/// call, after all four commands are known (spec §2.10 step 8), so a simulator can compute
/// the plant derivative there and reuse it.
pub trait Probe {
    /// Apply the command to the plant and report its accelerations and saturation.
    fn respond(&mut self, cmd: &Command) -> PlantResponse;
    /// The truth at this instant, if this probe has it.
    fn truth(&self) -> Option<Truth>;
    /// Whether the flight stack asks the law to hold its adaptive estimates at this instant
    /// (e.g. from the trigger pull of its own gun until the recoil transient has settled: an
    /// impulsive torque that is not in the model would otherwise be learnt as a parameter
    /// error; issue 7, docs/errata.md N6). The held set is the one frozen under saturation
    /// (spec §6.6): every β̂, ϱ̂, χ̂, d̂ and the mass estimate; filters keep running.
    /// Default: never.
    fn hold_adaptation(&self) -> bool {
        false
    }
    /// The sines and cosines of the *measurement's* φ, θ, ψ, when the caller has them already
    /// (the simulator computes them once per evaluation for the plant, eq. (1), and hands them
    /// over when the controller measures the true state), so that a law need not compute
    /// them again (Δ_z = C_θC_φ of eq. (35)). A probe that returns `Some` must return exactly
    /// [`AttitudeTrig::of`](crate::model::plant::AttitudeTrig::of) of the measured state, so
    /// the law's outputs are bit-identical either way. Default: `None` (the law computes
    /// them).
    #[inline]
    fn measured_trig(&self) -> Option<crate::model::plant::AttitudeTrig> {
        None
    }
}

/// The probe of flight code: no truth, no plant accelerations, a saturation flag that the
/// caller may set from its actuator feedback, and a hold request it may set around the events
/// it commands itself (a shot).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlightProbe {
    /// Whether the actuators currently saturate.
    pub saturated: bool,
    /// Whether the adaptive estimates are to be held (see [`Probe::hold_adaptation`]).
    pub hold_adaptation: bool,
}

impl Probe for FlightProbe {
    fn respond(&mut self, _cmd: &Command) -> PlantResponse {
        PlantResponse {
            accel: None,
            saturated: self.saturated,
        }
    }
    fn truth(&self) -> Option<Truth> {
        None
    }
    fn hold_adaptation(&self) -> bool {
        self.hold_adaptation
    }
}

/// Result of one right-hand-side evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RhsOut {
    /// Commands.
    pub cmd: Command,
    /// Controller-state derivative.
    pub dxc: CtrlState,
    /// Flags raised by this evaluation.
    pub flags: StatusFlags,
    /// The attitude references actually tracked (φ, θ, ψ), e.g. from the command filter.
    pub att_ref: [Ref3; 3],
}

/// Result of [`ControlLaw::rhs_into`]: everything of [`RhsOut`] except the controller-state
/// derivative, which `rhs_into` writes into the caller's buffer instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RhsReport {
    /// Commands.
    pub cmd: Command,
    /// Flags raised by this evaluation.
    pub flags: StatusFlags,
    /// The attitude references actually tracked (φ, θ, ψ), e.g. from the command filter.
    pub att_ref: [Ref3; 3],
}

impl RhsOut {
    /// Split into the report and the derivative (what [`ControlLaw::rhs_into`]'s default
    /// does with [`ControlLaw::rhs`]'s result).
    #[inline(always)]
    pub fn into_report(self, dxc: &mut CtrlState) -> RhsReport {
        *dxc = self.dxc;
        RhsReport {
            cmd: self.cmd,
            flags: self.flags,
            att_ref: self.att_ref,
        }
    }
}

/// Adaptive estimates in a law's own parameterisation (for logs and metrics). Laws without
/// a given estimate report their fixed value.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Estimates {
    /// β̂_φ [kg·m²].
    pub beta_phi: [f64; 3],
    /// β̂_θ [kg·m²] (third entry in the law's own sign convention).
    pub beta_theta: [f64; 3],
    /// β̂_ψ [kg·m²].
    pub beta_psi: [f64; 2],
    /// ϱ̂_φ, ϱ̂_θ, ϱ̂_ψ [rad/s²].
    pub rho: [f64; 3],
    /// χ̂_φ, χ̂_θ.
    pub chi: [f64; 2],
    /// Lumped d̂_φ, d̂_θ, d̂_ψ [N·m].
    pub d: [f64; 3],
    /// β̂_z2 \[kg\].
    pub beta_z2: f64,
    /// m̂_p \[kg\].
    pub m_p: f64,
    /// m̂ = m_o + m̂_p \[kg\].
    pub mass: f64,
    /// Projection functions f(β̂) of roll, pitch, yaw (≤ 0 inside the set; spec §5 M8).
    pub f: [f64; 3],
    /// Mass-interval violation (≤ 0 inside).
    pub f_mass: f64,
}

/// The shape every control law shares.
pub trait ControlLaw {
    /// Controller state at t = 0 (estimates at their initial values, filters at rest).
    fn initial_state(&self) -> CtrlState;

    /// Controller state at t = 0 for a vehicle that starts in `meas`: [`Self::initial_state`]
    /// with every filter of a measured signal (a dirty derivative, a rate low-pass) at the
    /// measured value, so that a vehicle starting in motion sees no phantom derivative (at
    /// rest both are the same). A non-finite measured value leaves its filter at rest.
    fn initial_state_at(&self, meas: &Measurement) -> CtrlState {
        let _ = meas;
        self.initial_state()
    }

    /// The continuous-time law: commands and controller-state derivative at time `t` \[s\].
    /// Never returns a non-finite command for finite inputs.
    fn rhs<P: Probe>(
        &self,
        t: f64,
        meas: &Measurement,
        xc: &CtrlState,
        reference: &Reference,
        probe: &mut P,
    ) -> RhsOut;

    /// [`ControlLaw::rhs`] writing the controller-state derivative into `dxc` (every slot is
    /// overwritten) instead of returning it, so that a simulator that integrates plant and
    /// controller as one state vector can point `dxc` at the controller part of its
    /// derivative and no `NC`-state array is moved per evaluation (docs/performance.md,
    /// session 9). Same arithmetic, same order: the outputs are bit-identical to `rhs`'s.
    /// The default calls `rhs` and copies; a law whose evaluation is hot overrides it (and
    /// then implements `rhs` through it).
    #[inline(always)]
    fn rhs_into<P: Probe>(
        &self,
        t: f64,
        meas: &Measurement,
        xc: &CtrlState,
        reference: &Reference,
        probe: &mut P,
        dxc: &mut CtrlState,
    ) -> RhsReport {
        self.rhs(t, meas, xc, reference, probe).into_report(dxc)
    }

    /// Hook after each accepted integration step: the discrete re-projection of spec §2.4 and
    /// the replacement of any non-finite state. Returns the flags it raised.
    fn post_step(&self, xc: &mut CtrlState) -> StatusFlags;

    /// Estimates in the law's own parameterisation.
    fn estimates(&self, meas: &Measurement, xc: &CtrlState) -> Estimates;

    /// The true values of the estimated parameters in the law's own parameterisation
    /// (β_z2 = m_p/Δ_z, the pitch gyro sign), for logs and metrics.
    fn expected(&self, meas: &Measurement, truth: &Truth) -> Estimates;
}

/// The safe command (hover thrust of the model, zero torques) for a rejected input or a
/// non-finite result, shared by every law.
pub(crate) fn safe_out<P: Probe>(
    model: &VehicleParams,
    probe: &mut P,
    flags: StatusFlags,
) -> RhsOut {
    let mut dxc = [0.0; NC];
    let r = safe_report(model, probe, flags, &mut dxc);
    RhsOut {
        cmd: r.cmd,
        dxc,
        flags: r.flags,
        att_ref: r.att_ref,
    }
}

/// [`safe_out`] for [`ControlLaw::rhs_into`]: the derivative (every state held) written as
/// zeros into `dxc`.
pub(crate) fn safe_report<P: Probe>(
    model: &VehicleParams,
    probe: &mut P,
    flags: StatusFlags,
    dxc: &mut CtrlState,
) -> RhsReport {
    let cmd = Command {
        u: [model.m_o * model.g, 0.0, 0.0, 0.0],
        omega_phi: 0.0,
    };
    let _ = probe.respond(&cmd);
    *dxc = [0.0; NC];
    RhsReport {
        cmd,
        flags,
        att_ref: [Ref3::default(); 3],
    }
}

/// One control period of flight code: `xc ← xc + dt·ẋc` (forward Euler over the period
/// `dt` \[s\], which must be finite and > 0), then the law's [`ControlLaw::post_step`] (the
/// re-projection of spec §2.4). A non-finite new state is rejected: `xc` keeps its old value
/// and `NONFINITE_OUTPUT` is returned, so no non-finite estimate is ever stored. Returns the
/// flags raised. [`Discrete::update`] and the simulator's discrete mode (`sensors.update =
/// "discrete"`) both advance the state with it, so the simulator flies the flight code's
/// update itself.
///
/// ```
/// use pmabc_core::control::{euler_update, Pmabc, PmabcSettings, Preset, StatusFlags, NC};
/// use pmabc_core::model::VehicleParams;
/// let law = Pmabc::new(PmabcSettings::preset(Preset::Corrected, VehicleParams::table1())).unwrap();
/// let f = pmabc_core::control::state::ACC_FILT; // a filter state: no projection applies
/// let mut xc = [0.0; NC];
/// let mut dxc = [0.0; NC];
/// dxc[f] = 2.0;
/// assert_eq!(euler_update(&law, &mut xc, &dxc, 0.01), StatusFlags::NONE);
/// assert!((xc[f] - 0.02).abs() < 1e-15);
/// dxc[f] = f64::INFINITY;
/// assert_eq!(euler_update(&law, &mut xc, &dxc, 0.01), StatusFlags::NONFINITE_OUTPUT);
/// assert!((xc[f] - 0.02).abs() < 1e-15); // the old state is kept
/// ```
pub fn euler_update<C: ControlLaw>(
    law: &C,
    xc: &mut CtrlState,
    dxc: &CtrlState,
    dt: f64,
) -> StatusFlags {
    let mut next = *xc;
    for i in 0..NC {
        next[i] += dt * dxc[i];
    }
    if crate::math::all_finite(&next) {
        let flags = law.post_step(&mut next);
        *xc = next;
        flags
    } else {
        StatusFlags::NONFINITE_OUTPUT
    }
}

/// Discrete-time wrapper for flight code: owns the controller state, integrates it with
/// forward Euler over each `update` period, and keeps the status.
///
/// ```
/// use pmabc_core::control::{Discrete, Pmabc, PmabcSettings, Preset, Measurement, Reference, Ref3};
/// use pmabc_core::model::VehicleParams;
/// let p = VehicleParams::table1();
/// let law = Pmabc::for_flight(PmabcSettings::preset(Preset::Practical, p)).unwrap();
/// let mut ctl = Discrete::new(law);
/// let mut meas = Measurement::default();
/// meas.x[4] = 1.0; // hovering at z = 1 m
/// let r = Reference { z: Ref3::hold(1.0), ..Default::default() };
/// let cmd = ctl.update(0.002, &meas, &r);
/// // Estimates start at 0, so U₁ = U_o = m_o·g exactly at the equilibrium.
/// assert!((cmd.u[0] - p.m_o * p.g).abs() < 1e-12);
/// assert_eq!(cmd.u[1..], [0.0; 3]);
/// ```
#[derive(Clone, Debug)]
pub struct Discrete<C: ControlLaw> {
    law: C,
    xc: CtrlState,
    t: f64,
    status: Status,
    probe: FlightProbe,
    /// No update since `new` or `reset`: the next one starts the filters at its measurement.
    fresh: bool,
}

impl<C: ControlLaw> Discrete<C> {
    /// Wrap a law; the state starts at [`ControlLaw::initial_state`].
    pub fn new(law: C) -> Self {
        let xc = law.initial_state();
        Self {
            law,
            xc,
            t: 0.0,
            status: Status::default(),
            probe: FlightProbe::default(),
            fresh: true,
        }
    }

    /// Back to the initial state, time 0, no flags, and no saturation or hold request (a
    /// new flight starts adapting).
    pub fn reset(&mut self) {
        self.xc = self.law.initial_state();
        self.t = 0.0;
        self.status = Status::default();
        self.probe = FlightProbe::default();
        self.fresh = true;
    }

    /// Tell the law whether the actuators saturate (for adaptation freeze, spec §6.6).
    pub fn set_saturated(&mut self, saturated: bool) {
        self.probe.saturated = saturated;
    }

    /// Ask the law to hold its adaptive estimates (e.g. from the trigger pull until the
    /// recoil transient has settled; [`Probe::hold_adaptation`]) or release them.
    pub fn set_hold_adaptation(&mut self, hold: bool) {
        self.probe.hold_adaptation = hold;
    }

    /// One control period of length `dt` \[s\]: evaluate the law at the current state, apply
    /// forward Euler to the controller state, re-project. A non-finite new state is rejected
    /// (the old one is kept, `NONFINITE_OUTPUT` raised); `dt` must be finite and > 0, else the
    /// state is held (`NONFINITE_INPUT` raised) and the command of the current state is still
    /// returned.
    ///
    /// **Control period.** The laws are continuous-time and the period must be short against
    /// their fastest loop. With Table 2's gains (rate loops c₂/I up to ≈ 700 s⁻¹, spec §4.5)
    /// run PMABC at 2 ms or less (≥ 500 Hz): closed with the paper's plant, `practical`
    /// tracks at 2.0–2.8 ms and diverges at 3.0 ms, `abc` diverges at 2.5 ms (audit of 15
    /// December); the PID baseline holds to ≈ 5 ms and diverges at 10 ms. Nothing flags a
    /// period that is too long; slower loops need gains scaled to the vehicle (as
    /// `pmabc.rotorpy.scaled_gains` does for 100 Hz).
    pub fn update(&mut self, dt: f64, meas: &Measurement, reference: &Reference) -> Command {
        if self.fresh {
            // The first update of a flight: filters of measured signals start at the
            // measurement ([`ControlLaw::initial_state_at`]).
            self.xc = self.law.initial_state_at(meas);
            self.fresh = false;
        }
        let out = self
            .law
            .rhs(self.t, meas, &self.xc, reference, &mut self.probe);
        let mut flags = out.flags;
        if dt.is_finite() && dt > 0.0 {
            flags |= euler_update(&self.law, &mut self.xc, &out.dxc, dt);
            self.t += dt;
        } else {
            flags |= StatusFlags::NONFINITE_INPUT;
        }
        self.status.flags = flags;
        self.status.sticky |= flags;
        out.cmd
    }

    /// Status of the last `update`.
    pub fn status(&self) -> Status {
        self.status
    }

    /// The controller state.
    pub fn state(&self) -> &CtrlState {
        &self.xc
    }

    /// The wrapped law.
    pub fn law(&self) -> &C {
        &self.law
    }

    /// Current estimates.
    pub fn estimates(&self, meas: &Measurement) -> Estimates {
        self.law.estimates(meas, &self.xc)
    }
}

#[cfg(test)]
mod tests {
    use super::{Ref3, Reference};

    /// The 12 values of a reference as mutable places, in the order z, ψ, φ/x, θ/y with
    /// (r, ṙ, r̈) each: `xy` chooses the position references instead of φ, θ.
    fn places(r: &mut Reference, xy: bool) -> [&mut f64; 12] {
        let [a, b] = match (&mut r.xy, xy) {
            (Some([x, y]), true) => [x, y],
            _ => [&mut r.phi, &mut r.theta],
        };
        let [z, p] = [&mut r.z, &mut r.psi];
        [
            &mut z.r, &mut z.rd, &mut z.rdd, &mut p.r, &mut p.rd, &mut p.rdd, &mut a.r, &mut a.rd,
            &mut a.rdd, &mut b.r, &mut b.rd, &mut b.rdd,
        ]
    }

    #[test]
    fn reference_is_finite_exactly_when_every_read_value_is() {
        // Finiteness by its IEEE 754 definition: NaN and both infinities are not finite; the
        // largest and smallest finite magnitudes are.
        let base = |xy: bool| Reference {
            z: Ref3::hold(1.0),
            phi: Ref3::hold(0.1),
            theta: Ref3::hold(-0.1),
            psi: Ref3::hold(0.2),
            xy: xy.then_some([Ref3::hold(3.0), Ref3::hold(-3.0)]),
        };
        for xy in [false, true] {
            assert!(base(xy).is_finite());
            for i in 0..12 {
                for (v, finite) in [
                    (f64::NAN, false),
                    (f64::INFINITY, false),
                    (f64::NEG_INFINITY, false),
                    (f64::MAX, true),
                    (-f64::MAX, true),
                    (f64::MIN_POSITIVE / 2.0, true),
                ] {
                    let mut r = base(xy);
                    *places(&mut r, xy)[i] = v;
                    assert_eq!(r.is_finite(), finite, "xy {xy}, value {i} = {v}");
                }
            }
        }
        // With position references the roll and pitch references are not read.
        let mut r = base(true);
        r.phi.r = f64::NAN;
        r.theta.rdd = f64::INFINITY;
        assert!(r.is_finite());
        // Twelve largest finite values: their v − v is still 0 (no overflow in the test).
        let mut r = base(false);
        for p in places(&mut r, false) {
            *p = f64::MAX;
        }
        assert!(r.is_finite());
    }
}
