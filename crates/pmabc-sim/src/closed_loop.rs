//! The closed loop as one ODE: plant states followed by the controller's states (spec §4.7),
//! evaluated in the order of spec §2.10.
//!
//! The controller computes U₁…U₄ and Ω_Φ; inside the [`Probe`] the actuator model is applied
//! and the plant derivative computed once, with the *same* Ω_Φ (spec §1.5 gap 4), the
//! disturbances at the stage time and the payload mass held over the step (spec §4.4). The
//! probe hands the plant's accelerations back for the oracle acceleration source, and the
//! truth for oracle signs: the only place where the controller sees the simulator's truth.
//!
//! Layout `[plant (12) | controller (NC) | rotors (4)]`. The four rotor speeds Ω₁…Ω₄ [rad/s]
//! are states only under `ActuatorModel::RotorDynamics` (first-order motor lag); for every
//! other actuator model their derivative is exactly 0 and nothing reads them, so the plant and
//! controller parts integrate bit for bit as without them (RK4 works component-wise). They
//! sit at the end so that the plant and controller indices are unchanged.

use crate::config::SimConfig;
use crate::integrate::System;
use pmabc_core::control::{
    Command, ControlLaw, CtrlState, Measurement, PlantResponse, Probe, Ref3, Reference, RhsReport,
    StatusFlags, Truth, NC,
};
use pmabc_core::model::{
    idx, plant, ActuatorModel, AttitudeTrig, Coeffs, ExternalInputs, Mixer, PlantState,
    RotorResponse, NX,
};

/// Number of rotor states (Ω₁…Ω₄).
pub const N_ROTOR: usize = 4;

/// Index of the first rotor state in the closed-loop state.
pub const ROTOR: usize = NX + NC;

/// Length of the closed-loop state: 12 plant states, [`NC`] controller states, then
/// [`N_ROTOR`] rotor speeds.
pub const N_CL: usize = NX + NC + N_ROTOR;

/// The closed-loop state vector.
pub type ClState = [f64; N_CL];

/// Split a closed-loop state into plant and controller parts.
#[inline]
pub fn split(x: &ClState) -> (PlantState, CtrlState) {
    let mut p = [0.0; NX];
    let mut c = [0.0; NC];
    p.copy_from_slice(&x[..NX]);
    c.copy_from_slice(&x[NX..ROTOR]);
    (p, c)
}

/// The rotor speeds Ω₁…Ω₄ [rad/s] of a closed-loop state.
#[inline]
pub fn rotors(x: &ClState) -> [f64; N_ROTOR] {
    let mut w = [0.0; N_ROTOR];
    w.copy_from_slice(&x[ROTOR..]);
    w
}

/// Join plant and controller parts (rotor speeds 0: for models without rotor states).
#[inline]
pub fn join(p: &PlantState, c: &CtrlState) -> ClState {
    join_with_rotors(p, c, &[0.0; N_ROTOR])
}

/// Join plant, controller and rotor parts.
#[inline]
pub fn join_with_rotors(p: &PlantState, c: &CtrlState, w: &[f64; N_ROTOR]) -> ClState {
    let mut x = [0.0; N_CL];
    x[..NX].copy_from_slice(p);
    x[NX..ROTOR].copy_from_slice(c);
    x[ROTOR..].copy_from_slice(w);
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
    /// Rotor speeds Ω₁…Ω₄ [rad/s]: the states under rotor dynamics, else the speeds implied by
    /// the command (see `RotorResponse::omega`). Under ideal actuators nothing in the step
    /// needs them, so an evaluation leaves them at 0 and [`implied_rotor_speeds`] fills them
    /// in for the steps that are observed (the runner does).
    pub omega: [f64; 4],
    /// Ω_Φ the plant used [rad/s]: the controller's (or, when the controller's model of the
    /// rotors is not the vehicle's, the vehicle's for the same U₁, U₄), or the rotor states' under
    /// rotor dynamics.
    pub omega_phi_plant: f64,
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

/// The probe of one evaluation. What is held over the step (the vehicle, the actuator and
/// plant options, Ω_Φ's rule, the payload mass, the hold request, the held command) is read
/// through `cl` rather than copied into the probe at every evaluation.
struct SimProbe<'a, 'c, C: ControlLaw> {
    cl: &'a ClosedLoop<'c, C>,
    x: &'a PlantState,
    /// The sines and cosines of x's φ, θ, ψ, computed once for the plant and, when the
    /// controller measures the true state, for the controller too.
    trig: AttitudeTrig,
    /// Whether the controller's measurement is x itself (no sensor model).
    meas_is_truth: bool,
    omega: &'a [f64; 4],
    ext: &'a ExternalInputs,
    /// Ẋ's plant part: `respond` writes the plant derivative here, in place (no copy out of
    /// the probe afterwards).
    plant_dot: &'a mut PlantState,
    /// Ẋ's rotor part Ω̇ (0 without rotor states), written by `respond` likewise.
    rotor_dot: &'a mut [f64; N_ROTOR],
    /// The capture of an observed evaluation: `respond` writes what the actuators applied and
    /// the plant derivative into it.
    cap: Option<&'a mut Capture>,
    /// Whether `respond` ran (a law that never called it gets it called for it).
    responded: bool,
}

impl<C: ControlLaw> Probe for SimProbe<'_, '_, C> {
    #[inline(always)]
    fn respond(&mut self, cmd: &Command) -> PlantResponse {
        let cl = self.cl;
        // The held command of sample-and-hold mode: the plant gets it whatever the law asks.
        let cmd = cl.env.command.as_ref().unwrap_or(cmd);
        // Ω_Φ by the rule of spec §1.5 gap 4 ([C] `FromU1U4`), from the vehicle's own rotors
        // when the controller's model of them differs; otherwise the controller's value,
        // which is then the same number (one evaluation, the spec's "same value").
        let omega_phi = if cl.plant_omega_phi {
            cl.mixer.omega_phi_from_u1u4(cmd.u[0], cmd.u[3])
        } else {
            cmd.omega_phi
        };
        // Ideal actuators: the command flies as it is; the rotor speeds it implies (an inverse
        // mix and four square roots per RK stage) are only for the log, computed when a step
        // is observed (`implied_rotor_speeds`).
        let a = if matches!(cl.cfg.actuator, ActuatorModel::Ideal) {
            RotorResponse {
                u: cmd.u,
                omega: [0.0; 4],
                omega_dot: [0.0; 4],
                omega_phi,
                saturated: false,
            }
        } else {
            cl.cfg
                .actuator
                .respond(&cl.mixer, &cmd.u, omega_phi, self.omega)
        };
        // Evaluated straight into Ẋ (no temporary copied over) and read back from there.
        *self.plant_dot = plant::derivative_trig(
            &cl.coeffs,
            &cl.cfg.vehicle,
            &cl.cfg.plant,
            cl.cfg.vehicle.m_o + cl.m_p,
            self.x,
            &self.trig,
            &a.u,
            a.omega_phi,
            self.ext,
        );
        let d = &*self.plant_dot;
        *self.rotor_dot = a.omega_dot;
        if let Some(c) = self.cap.as_deref_mut() {
            c.u_applied = a.u;
            c.saturated = a.saturated;
            c.omega = a.omega;
            c.omega_phi_plant = a.omega_phi;
            c.plant_dot = *d;
        }
        self.responded = true;
        PlantResponse {
            accel: Some([d[idx::DPHI], d[idx::DTHETA], d[idx::DPSI], d[idx::VZ]]),
            saturated: a.saturated,
        }
    }
    fn truth(&self) -> Option<Truth> {
        // `Truth::from_vehicle(vehicle, m_p)`: its inertia differences do not change.
        Some(Truth {
            m_p: self.cl.m_p,
            ..self.cl.truth
        })
    }
    fn hold_adaptation(&self) -> bool {
        self.cl.hold
    }
    fn measured_trig(&self) -> Option<AttitudeTrig> {
        self.meas_is_truth.then_some(self.trig)
    }
}

/// Fill in the rotor speeds of a capture under ideal actuators: those of
/// `ActuatorModel::respond`, i.e. √max(0, Ωᵢ²) of the inverse mixer for the command that flew
/// (other models have them already).
pub fn implied_rotor_speeds(actuator: &ActuatorModel, mixer: &Mixer, cap: &mut Capture) {
    if matches!(actuator, ActuatorModel::Ideal) {
        cap.omega = actuator
            .respond(mixer, &cap.cmd.u, cap.cmd.omega_phi, &cap.omega)
            .omega;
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

    /// [`TimeTerms::at`] written in place (the cache's slots; no copy of the reference).
    #[inline]
    fn fill(&mut self, cfg: &SimConfig, t: f64) {
        cfg.references.eval_into(t, &mut self.reference);
        self.sinusoid = cfg.disturbances.sinusoid.as_ref().map(|s| s.eval(t));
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
    /// The slot holding the terms at `t` (filled on a miss). The lookup is inlined into
    /// every evaluation and the fill is not: inlined together, the fill's register pressure
    /// made every lookup (3 of the 5 per RK4 step are hits) save and restore registers.
    #[inline(always)]
    fn slot(&mut self, cfg: &SimConfig, t: f64) -> usize {
        let bits = Some(t.to_bits());
        if self.key[self.newest] == bits {
            self.newest
        } else if self.key[1 - self.newest] == bits {
            1 - self.newest
        } else {
            self.fill_other(cfg, t)
        }
    }

    /// A miss of [`TimeCache::slot`]: the terms at `t` replace the older slot.
    #[inline(never)]
    fn fill_other(&mut self, cfg: &SimConfig, t: f64) -> usize {
        let i = 1 - self.newest;
        self.key[i] = Some(t.to_bits());
        self.terms[i].fill(cfg, t);
        self.newest = i;
        i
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
    /// True when the controller's model of the rotors (k, b, l, Ω limits) is not the
    /// vehicle's: then the controller's Ω_Φ is its estimate, and the plant's gyroscopic
    /// terms take Ω_Φ of the vehicle's rotors for the same (U₁, U₄) (audit of 15 December:
    /// with `controller.model.k = 2e-7` the plant flew Ω_Φ = 13 746 instead of 14 260 rad/s).
    plant_omega_phi: bool,
    /// Payload mass held over the current step \[kg\] (set by the runner at each step start).
    pub m_p: f64,
    /// Whether the fire control asks to hold the estimates over the current step (set by the
    /// runner at each step start, like `m_p`).
    pub hold: bool,
    /// Wind and sensor values held over the current step (set by the runner at each step
    /// start; all `None` without wind and sensors).
    pub env: Environment,
    cache: TimeCache,
    /// The vehicle's true inertia parameters (`Truth::from_vehicle` with m_p = 0), so that an
    /// evaluation only puts in the payload mass of its step.
    truth: Truth,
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
    /// Flight-code mode between samples (`sensors.update = "discrete"`): the law's report of
    /// its last sample. The stages then do not evaluate the law: the plant gets the report's
    /// command (also in `command`), the controller state's derivative is zero (the runner
    /// advanced the state at the sample) and the report stands for the evaluation's.
    pub law: Option<RhsReport>,
    /// The held samples of the sensor groups on their own clocks (`sensors.<group>.sample_hz`),
    /// which replace their states in what the controller sees, over `measured` and `offset`.
    pub groups: Option<HeldGroups>,
}

/// What the controller sees of the sensor groups on their own clocks ([`crate::sensors`]):
/// `value[i]` replaces state i where `mask[i]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HeldGroups {
    /// The held (delayed) samples [state units]; read only where `mask` is set.
    pub value: PlantState,
    /// The states that belong to a group on its own clock.
    pub mask: [bool; NX],
}

impl HeldGroups {
    /// `m` with every masked state replaced by its held sample (what the controller sees:
    /// the one rule for a continuous-time law at every stage and a sample-and-hold law at
    /// its samples).
    #[inline(always)]
    pub fn over(&self, mut m: PlantState) -> PlantState {
        for i in 0..NX {
            if self.mask[i] {
                m[i] = self.value[i];
            }
        }
        m
    }
}

impl<'a, C: ControlLaw> ClosedLoop<'a, C> {
    /// A closed loop for a configuration and a law.
    pub fn new(cfg: &'a SimConfig, law: &'a C) -> Self {
        Self {
            cfg,
            law,
            coeffs: cfg.vehicle.coeffs(),
            mixer: Mixer::new(&cfg.vehicle, cfg.omega_phi_def),
            plant_omega_phi: Mixer::new(&cfg.controller.model(), cfg.omega_phi_def)
                != Mixer::new(&cfg.vehicle, cfg.omega_phi_def),
            m_p: cfg.disturbances.payload_initial,
            hold: false,
            env: Environment::default(),
            cache: TimeCache::default(),
            truth: Truth::from_vehicle(&cfg.vehicle, 0.0),
        }
    }

    /// The closed-loop state at t = 0: the configuration's plant state, the law's initial
    /// state and, under rotor dynamics, the rotors at the hover speeds of the initial total
    /// mass (`ActuatorModel::initial_rotor_speeds`), so that a vehicle that starts in hover
    /// with the hover command starts with its motors at rest (Ω̇ = 0).
    pub fn initial_state(&self) -> ClState {
        let mass = self.cfg.vehicle.m_o + self.cfg.disturbances.payload_initial;
        let w = self
            .cfg
            .actuator
            .initial_rotor_speeds(&self.mixer, mass, self.cfg.vehicle.g);
        // The law's filters of measured signals start at the initial state's values (at rest
        // in every built-in scenario, where this is `initial_state()`).
        let meas = Measurement::from_state(self.cfg.initial_state);
        join_with_rotors(
            &self.cfg.initial_state,
            &self.law.initial_state_at(&meas),
            &w,
        )
    }

    /// The plant state the controller measures over the current step when the true one is `p`:
    /// the held sample (latency, sample-and-hold), `p` plus the held noise and bias, or `p`
    /// itself without sensors (set by the runner at each step start, `env`), with the states of
    /// the sensor groups on their own clocks replaced by their held samples.
    #[inline(always)]
    pub fn measured_plant(&self, p: &PlantState) -> PlantState {
        // Groups on their own clocks come with the section's `measured` or `offset` (the
        // sensors set one of them at their first step), so a flight without sensors keeps
        // the short path and `meas_is_truth` needs no third test.
        debug_assert!(
            self.env.groups.is_none() || self.env.measured.is_some() || self.env.offset.is_some()
        );
        match (&self.env.measured, &self.env.offset) {
            (Some(m), _) => self.with_groups(*m),
            (None, Some(o)) => {
                let mut m = *p;
                for i in 0..NX {
                    m[i] += o[i];
                }
                self.with_groups(m)
            }
            (None, None) => *p,
        }
    }

    /// `m` with the states of the groups on their own clocks replaced by their held samples.
    #[inline(always)]
    fn with_groups(&self, m: PlantState) -> PlantState {
        match &self.env.groups {
            Some(g) => g.over(m),
            None => m,
        }
    }

    /// The law's initial state from what it measures first: its filters of measured signals
    /// (the dirty derivative's, the composite mass law's) start at the first measured values,
    /// as [`pmabc_core::control::Discrete`] starts them on its first update, not at the true
    /// state the controller cannot know (found by the independent reference with a sensor
    /// bias, tools/reference: golden case s1_bias_latency_practical). The runner calls it at
    /// step 0 once the sensors have set `env`; without sensors it is [`Self::initial_state`]'s.
    pub fn initial_law_state_measured(&self, x: &ClState) -> CtrlState {
        let (p, _) = split(x);
        let meas = Measurement {
            x: self.measured_plant(&p),
            omega: self.cfg.actuator.has_rotor_states().then(|| rotors(x)),
        };
        self.law.initial_state_at(&meas)
    }

    /// The measurement the law sees in state `x`: the plant state and, under rotor dynamics,
    /// the rotor speeds (ESC telemetry; used only by `OmegaPhiEval::Measured`).
    pub fn measurement(&self, x: &ClState) -> Measurement {
        let (p, _) = split(x);
        Measurement {
            x: p,
            omega: self.cfg.actuator.has_rotor_states().then(|| rotors(x)),
        }
    }

    /// Evaluate the closed loop at (t, X), returning Ẋ and what was observed.
    pub fn eval(&self, t: f64, x: &ClState) -> (ClState, Capture) {
        let mut dx = [0.0; N_CL];
        let mut cap = Capture::default();
        let tt = TimeTerms::at(self.cfg, t);
        self.eval_with(t, x, &tt, &mut dx, Some(&mut cap));
        (dx, cap)
    }

    /// [`ClosedLoop::eval`] writing Ẋ into `dx`, with the time-only terms from the cache of
    /// the last two stage times (bit-identical to `eval`).
    #[inline]
    pub fn eval_into(&mut self, t: f64, x: &ClState, dx: &mut ClState) -> Capture {
        let mut cap = Capture::default();
        self.eval_capture_into(t, x, dx, &mut cap);
        cap
    }

    /// The references at `t` from the time cache (bit-identical to `References::eval`); a
    /// miss fills a slot, which the next evaluation at `t` then finds.
    #[inline]
    pub fn reference_at(&mut self, t: f64) -> &Reference {
        let i = self.cache.slot(self.cfg, t);
        &self.cache.terms[i].reference
    }

    /// [`ClosedLoop::eval_into`] writing the [`Capture`] into `cap` too (every field is
    /// overwritten), so that a step loop that keeps one capture copies nothing.
    #[inline]
    pub fn eval_capture_into(&mut self, t: f64, x: &ClState, dx: &mut ClState, cap: &mut Capture) {
        let i = self.cache.slot(self.cfg, t);
        self.eval_with(t, x, &self.cache.terms[i], dx, Some(cap));
    }

    /// The evaluation; the [`Capture`] is written field by field into `cap` when one is given
    /// (RK4's inner stages need Ẋ alone, and moving a capture out of an evaluation cost a
    /// `memcpy` each).
    #[inline]
    fn eval_with(
        &self,
        t: f64,
        x: &ClState,
        tt: &TimeTerms,
        dx: &mut ClState,
        cap: Option<&mut Capture>,
    ) {
        let p: &PlantState = x[..NX].try_into().expect("NX plant states");
        let c: &CtrlState = x[NX..ROTOR].try_into().expect("NC controller states");
        let omega = rotors(x);
        let reference = &tt.reference;
        let mut ext =
            self.cfg
                .disturbances
                .external_with_sinusoid(&self.cfg.vehicle, p, t, tt.sinusoid);
        if let (Some(w), Some(model)) = (&self.env.wind, &self.cfg.wind) {
            let (f, tq) = model.force_torque(p, w);
            for i in 0..3 {
                ext.force[i] += f[i];
                ext.torque[i] += tq[i];
            }
        }
        let meas_is_truth = self.env.measured.is_none() && self.env.offset.is_none();
        let meas = self.measured_plant(p);
        // Ẋ in its three parts: the probe writes the plant's and the rotors', the law its own.
        let (plant_dot, rest) = dx.split_at_mut(NX);
        let (dxc, rotor_dot) = rest.split_at_mut(NC);
        let plant_dot: &mut PlantState = plant_dot.try_into().expect("NX plant states");
        let dxc: &mut CtrlState = dxc.try_into().expect("NC controller states");
        let rotor_dot: &mut [f64; N_ROTOR] = rotor_dot.try_into().expect("N_ROTOR rotor states");
        let mut probe = SimProbe {
            cl: self,
            x: p,
            trig: AttitudeTrig::of(p),
            meas_is_truth,
            omega: &omega,
            ext: &ext,
            plant_dot,
            rotor_dot,
            cap,
            responded: false,
        };
        // The controller sees the (noisy, delayed or held) measured state and, with rotor
        // states, the rotor speeds as ESC telemetry.
        let meas = Measurement {
            x: meas,
            omega: self.cfg.actuator.has_rotor_states().then_some(omega),
        };
        let mut out = match &self.env.law {
            // The law writes its state derivative straight into the controller slots of Ẋ.
            None => self.law.rhs_into(t, &meas, c, reference, &mut probe, dxc),
            Some(held) => held_report(held, &mut probe, dxc),
        };
        // Every law calls `respond` exactly once; if one did not, the plant still sees the
        // command (applied here) so the loop stays closed.
        if !probe.responded {
            probe.respond(&out.cmd);
        }
        if let Some(h) = self.env.command {
            // Zero-order hold: what flies (and is logged and checked) is the held command.
            out.cmd = h;
        }
        // `respond` wrote the applied inputs and the plant derivative; the rest here.
        if let Some(c) = probe.cap {
            c.cmd = out.cmd;
            c.ext = ext;
            c.reference = *reference;
            c.att_ref = out.att_ref;
            c.flags = out.flags;
        }
    }
}

/// Flight code between its samples (`Environment::law`): the plant alone under the held
/// command, the law's state still (its sample's Euler step moved it). Kept out of line so that
/// the continuous-time path, which every RK stage of a default flight takes, compiles as if
/// this branch were not there (inlined, it cost the default step 2 % more instructions).
#[cold]
#[inline(never)]
fn held_report<C: ControlLaw>(
    held: &RhsReport,
    probe: &mut SimProbe<'_, '_, C>,
    dxc: &mut CtrlState,
) -> RhsReport {
    *dxc = [0.0; NC];
    probe.respond(&held.cmd);
    *held
}

impl<C: ControlLaw> System<N_CL> for ClosedLoop<'_, C> {
    #[inline]
    fn rhs(&mut self, t: f64, x: &ClState) -> ClState {
        self.eval(t, x).0
    }
    #[inline]
    fn rhs_into(&mut self, t: f64, x: &ClState, dx: &mut ClState) {
        let i = self.cache.slot(self.cfg, t);
        self.eval_with(t, x, &self.cache.terms[i], dx, None);
    }
}
