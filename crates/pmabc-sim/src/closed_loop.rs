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
    hold: bool,
    /// The held command of sample-and-hold mode: the plant gets it whatever the law asks.
    held: Option<Command>,
    out: Option<(PlantState, [f64; 4], bool)>,
}

impl Probe for SimProbe<'_> {
    fn respond(&mut self, cmd: &Command) -> PlantResponse {
        let cmd = self.held.as_ref().unwrap_or(cmd);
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
    fn hold_adaptation(&self) -> bool {
        self.hold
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
    /// Whether the fire control asks to hold the estimates over the current step (set by the
    /// runner at each step start, like `m_p`).
    pub hold: bool,
    /// Wind and sensor values held over the current step (set by the runner at each step
    /// start; all `None` without wind and sensors).
    pub env: Environment,
}

/// What the runner holds over one step for the wind and sensor models (crate::wind,
/// crate::sensors), next to the payload mass.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Environment {
    /// Wind velocity w [m/s] (inertial) held over the step; the drag uses each stage's v − w.
    pub wind: Option<[f64; 3]>,
    /// Measurement offset (noise + bias) added to each stage's true state for the controller.
    pub offset: Option<PlantState>,
    /// A held measurement the controller sees at every stage instead of the state (latency,
    /// sample-and-hold).
    pub measured: Option<PlantState>,
    /// A held command the plant gets at every stage instead of the controller's (zero-order
    /// hold of sample-and-hold mode); the controller's state still integrates at every stage.
    pub command: Option<Command>,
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
            hold: false,
            env: Environment::default(),
        }
    }

    /// Evaluate the closed loop at (t, X), returning Ẋ and what was observed.
    pub fn eval(&self, t: f64, x: &ClState) -> (ClState, Capture) {
        let (p, c) = split(x);
        let reference = self.cfg.references.eval(t);
        let mut ext = self.cfg.disturbances.external(&self.cfg.vehicle, &p, t);
        if let (Some(w), Some(model)) = (&self.env.wind, &self.cfg.wind) {
            let (f, tq) = model.force_torque(&p, w);
            for i in 0..3 {
                ext.force[i] += f[i];
                ext.torque[i] += tq[i];
            }
        }
        let meas = match (&self.env.measured, &self.env.offset) {
            (Some(m), _) => *m,
            (None, Some(o)) => {
                let mut m = p;
                for i in 0..NX {
                    m[i] += o[i];
                }
                m
            }
            (None, None) => p,
        };
        let mut probe = SimProbe {
            coeffs: &self.coeffs,
            vehicle: &self.cfg.vehicle,
            opts: &self.cfg.plant,
            actuator: &self.cfg.actuator,
            mixer: &self.mixer,
            mass: self.cfg.vehicle.m_o + self.m_p,
            m_p: self.m_p,
            x: &p,
            ext: &ext,
            hold: self.hold,
            held: self.env.command,
            out: None,
        };
        let mut out = self
            .law
            .rhs(t, &Measurement { x: meas }, &c, &reference, &mut probe);
        // Every law calls `respond` exactly once; if one did not, the plant still sees the
        // command (applied here) so the loop stays closed.
        let (pd, u_applied, saturated) = match probe.out {
            Some(o) => o,
            None => {
                probe.respond(&out.cmd);
                probe.out.unwrap_or(([0.0; NX], out.cmd.u, false))
            }
        };
        if let Some(h) = self.env.command {
            // Zero-order hold: what flies (and is logged and checked) is the held command.
            out.cmd = h;
        }
        let cap = Capture {
            cmd: out.cmd,
            u_applied,
            saturated,
            ext,
            reference,
            att_ref: out.att_ref,
            plant_dot: pd,
            flags: out.flags,
        };
        (join(&pd, &out.dxc), cap)
    }
}

impl<C: ControlLaw> System<N_CL> for ClosedLoop<'_, C> {
    #[inline]
    fn rhs(&mut self, t: f64, x: &ClState) -> ClState {
        self.eval(t, x).0
    }
}
