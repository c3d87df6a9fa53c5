//! The closed loop as one ODE: plant states followed by the controller's states (spec §4.7),
//! evaluated in the order of spec §2.10.
//!
//! The controller computes U₁…U₄ and Ω_Φ; inside the [`Probe`] the actuator model is applied
//! and the plant derivative computed once, with the *same* Ω_Φ (spec §1.5 gap 4), the
//! disturbances at the stage time and the payload mass held over the step (spec §4.4). The
//! probe hands the plant's accelerations back for the oracle acceleration source, and the
//! truth for oracle signs: the only place where the controller sees the simulator's truth.

use crate::config::SimConfig;
use crate::integrate::System;
use pmabc_core::control::{
    Command, ControlLaw, CtrlState, Measurement, PlantResponse, Probe, Ref3, Reference,
    StatusFlags, Truth, NC,
};
use pmabc_core::model::{
    idx, plant, ActuatorModel, Coeffs, ExternalInputs, Mixer, PlantOptions, PlantState,
    VehicleParams, NX,
};

/// Length of the closed-loop state: 12 plant states, then [`NC`] controller states.
pub const N_CL: usize = NX + NC;

/// The closed-loop state vector.
pub type ClState = [f64; N_CL];

/// Split a closed-loop state into plant and controller parts.
#[inline]
pub fn split(x: &ClState) -> (PlantState, CtrlState) {
    let mut p = [0.0; NX];
    let mut c = [0.0; NC];
    p.copy_from_slice(&x[..NX]);
    c.copy_from_slice(&x[NX..]);
    (p, c)
}

/// Join plant and controller parts.
#[inline]
pub fn join(p: &PlantState, c: &CtrlState) -> ClState {
    let mut x = [0.0; N_CL];
    x[..NX].copy_from_slice(p);
    x[NX..].copy_from_slice(c);
    x
}

/// Everything observed in one right-hand-side evaluation (for logs and metrics).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Capture {
    /// The controller's commands and Ω_Φ.
    pub cmd: Command,
    /// What the actuators applied.
    pub u_applied: [f64; 4],
    /// Whether the actuators saturated.
    pub saturated: bool,
    /// Disturbances acting on the plant.
    pub ext: ExternalInputs,
    /// The reference handed to the controller.
    pub reference: Reference,
    /// The attitude references actually tracked (φ, θ, ψ).
    pub att_ref: [Ref3; 3],
    /// Plant derivative.
    pub plant_dot: PlantState,
    /// Flags of the controller evaluation.
    pub flags: StatusFlags,
}

struct SimProbe<'a> {
    coeffs: &'a Coeffs,
    vehicle: &'a VehicleParams,
    opts: &'a PlantOptions,
    actuator: &'a ActuatorModel,
    mixer: &'a Mixer,
    mass: f64,
    m_p: f64,
    x: &'a PlantState,
    ext: &'a ExternalInputs,
    out: Option<(PlantState, [f64; 4], bool)>,
}

impl Probe for SimProbe<'_> {
    fn respond(&mut self, cmd: &Command) -> PlantResponse {
        let a = self.actuator.apply(self.mixer, &cmd.u);
        let d = plant::derivative(
            self.coeffs,
            self.vehicle,
            self.opts,
            self.mass,
            self.x,
            &a.u,
            cmd.omega_phi,
            self.ext,
        );
        self.out = Some((d, a.u, a.saturated));
        PlantResponse {
            accel: Some([d[idx::DPHI], d[idx::DTHETA], d[idx::DPSI], d[idx::VZ]]),
            saturated: a.saturated,
        }
    }
    fn truth(&self) -> Option<Truth> {
        Some(Truth::from_vehicle(self.vehicle, self.m_p))
    }
}

/// The time-only inputs of one evaluation: the references and the eq. (45) sinusoid.
#[derive(Clone, Copy, Debug, Default)]
struct TimeTerms {
    reference: Reference,
    sinusoid: Option<[f64; 3]>,
}

impl TimeTerms {
    #[inline]
    fn at(cfg: &SimConfig, t: f64) -> Self {
        Self {
            reference: cfg.references.eval(t),
            sinusoid: cfg.disturbances.sinusoid.as_ref().map(|s| s.eval(t)),
        }
    }
}

/// The [`TimeTerms`] of the last two distinct stage times. They depend on t alone, RK4's two
/// middle stages share t + h/2, and a step's last stage often has the next step's start time,
/// so the sines are evaluated once per distinct time. Keyed by the exact bits of t, so a hit
/// returns exactly what a fresh evaluation would.
#[derive(Clone, Copy, Debug, Default)]
struct TimeCache {
    key: [Option<u64>; 2],
    terms: [TimeTerms; 2],
    /// The slot written last (the other one is replaced on a miss).
    newest: usize,
}

impl TimeCache {
    /// The slot holding the terms at `t` (filled on a miss).
    #[inline]
    fn slot(&mut self, cfg: &SimConfig, t: f64) -> usize {
        let bits = Some(t.to_bits());
        if self.key[self.newest] == bits {
            self.newest
        } else if self.key[1 - self.newest] == bits {
            1 - self.newest
        } else {
            let i = 1 - self.newest;
            self.key[i] = bits;
            self.terms[i] = TimeTerms::at(cfg, t);
            self.newest = i;
            i
        }
    }
}

/// The closed-loop system for one control law.
pub struct ClosedLoop<'a, C: ControlLaw> {
    /// The run's configuration.
    pub cfg: &'a SimConfig,
    /// The control law.
    pub law: &'a C,
    coeffs: Coeffs,
    mixer: Mixer,
    /// Payload mass held over the current step [kg] (set by the runner at each step start).
    pub m_p: f64,
    cache: TimeCache,
}

impl<'a, C: ControlLaw> ClosedLoop<'a, C> {
    /// A closed loop for a configuration and a law.
    pub fn new(cfg: &'a SimConfig, law: &'a C) -> Self {
        Self {
            cfg,
            law,
            coeffs: cfg.vehicle.coeffs(),
            mixer: Mixer::new(&cfg.vehicle, cfg.omega_phi_def),
            m_p: cfg.disturbances.payload_initial,
            cache: TimeCache::default(),
        }
    }

    /// Evaluate the closed loop at (t, X), returning Ẋ and what was observed.
    pub fn eval(&self, t: f64, x: &ClState) -> (ClState, Capture) {
        let mut dx = [0.0; N_CL];
        let tt = TimeTerms::at(self.cfg, t);
        let cap = self.eval_with(t, x, &tt, &mut dx);
        (dx, cap)
    }

    /// [`ClosedLoop::eval`] writing Ẋ into `dx`, with the time-only terms from the cache of
    /// the last two stage times (bit-identical to `eval`).
    #[inline]
    pub fn eval_into(&mut self, t: f64, x: &ClState, dx: &mut ClState) -> Capture {
        let i = self.cache.slot(self.cfg, t);
        self.eval_with(t, x, &self.cache.terms[i], dx)
    }

    #[inline]
    fn eval_with(&self, t: f64, x: &ClState, tt: &TimeTerms, dx: &mut ClState) -> Capture {
        let (p, c) = x.split_at(NX);
        let p: &PlantState = p.try_into().expect("NX plant states");
        let c: &CtrlState = c.try_into().expect("NC controller states");
        let reference = &tt.reference;
        let ext =
            self.cfg
                .disturbances
                .external_with_sinusoid(&self.cfg.vehicle, p, t, tt.sinusoid);
        let mut probe = SimProbe {
            coeffs: &self.coeffs,
            vehicle: &self.cfg.vehicle,
            opts: &self.cfg.plant,
            actuator: &self.cfg.actuator,
            mixer: &self.mixer,
            mass: self.cfg.vehicle.m_o + self.m_p,
            m_p: self.m_p,
            x: p,
            ext: &ext,
            out: None,
        };
        let out = self
            .law
            .rhs(t, &Measurement { x: *p }, c, reference, &mut probe);
        // Every law calls `respond` exactly once; if one did not, the plant still sees the
        // command (applied here) so the loop stays closed.
        let (pd, u_applied, saturated) = match probe.out {
            Some(o) => o,
            None => {
                probe.respond(&out.cmd);
                probe.out.unwrap_or(([0.0; NX], out.cmd.u, false))
            }
        };
        dx[..NX].copy_from_slice(&pd);
        dx[NX..].copy_from_slice(&out.dxc);
        Capture {
            cmd: out.cmd,
            u_applied,
            saturated,
            ext,
            reference: *reference,
            att_ref: out.att_ref,
            plant_dot: pd,
            flags: out.flags,
        }
    }
}

impl<C: ControlLaw> System<N_CL> for ClosedLoop<'_, C> {
    #[inline]
    fn rhs(&mut self, t: f64, x: &ClState) -> ClState {
        self.eval(t, x).0
    }
    #[inline]
    fn rhs_into(&mut self, t: f64, x: &ClState, dx: &mut ClState) {
        let _ = self.eval_into(t, x, dx);
    }
}
