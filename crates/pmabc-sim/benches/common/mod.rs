//! The workload shared by the criterion benchmark (`benches/step.rs`) and the instruction
//! count of the controller alone (`examples/profile_rhs.rs`), so that both measure the same
//! call: S1's settings, a mid-flight state and a probe with fixed accelerations and truth.

use pmabc_core::control::{
    Command, ControlLaw, CtrlState, PlantResponse, Pmabc, Probe, Reference, Truth,
};
use pmabc_sim::config::{ControllerConfig, SimConfig};

/// The built-in scenario S1, resolved.
pub fn s1() -> SimConfig {
    pmabc_sim::scenario::builtin("S1")
        .expect("built-in scenario")
        .scenario()
        .resolve()
        .expect("valid scenario")
}

/// The PMABC law of a configuration that flies PMABC.
pub fn law(cfg: &SimConfig) -> Pmabc {
    match cfg.controller {
        ControllerConfig::Pmabc(s) => Pmabc::new(s).expect("valid settings"),
        _ => unreachable!("the benchmarks fly PMABC"),
    }
}

/// A probe with fixed accelerations and truth and no trigonometry (as in flight): isolates
/// the controller's own cost.
pub struct FixedProbe(pub Truth);
impl Probe for FixedProbe {
    fn respond(&mut self, _cmd: &Command) -> PlantResponse {
        PlantResponse {
            accel: Some([1.0, -0.5, 0.2, 0.1]),
            saturated: false,
        }
    }
    fn truth(&self) -> Option<Truth> {
        Some(self.0)
    }
}

/// One controller call's inputs: a representative mid-flight state (tilted, rotating,
/// estimates off the truth) at t = 1.234 s of S1.
pub struct ControllerCase {
    /// S1's law.
    pub pm: Pmabc,
    /// Time [s].
    pub t: f64,
    /// The plant state (measured as it is: `Measurement::from_state`).
    pub x: [f64; 12],
    /// The controller state.
    pub xc: CtrlState,
    /// S1's references at `t`.
    pub reference: Reference,
    /// The truth the probe reports (payload 1 kg).
    pub truth: Truth,
}

/// The case of [`ControllerCase`] for a configuration (S1 in both users).
pub fn controller_case(cfg: &SimConfig) -> ControllerCase {
    let pm = law(cfg);
    let mut x = [0.0; 12];
    x[4] = 2.0;
    x[6] = 0.1;
    x[7] = 0.3;
    x[8] = -0.05;
    x[9] = 0.2;
    x[10] = 0.2;
    x[11] = -0.1;
    let mut xc = pm.initial_state();
    xc[0] = 0.008;
    xc[5] = 0.009;
    xc[13] = 0.5;
    let t = 1.234;
    ControllerCase {
        pm,
        t,
        x,
        xc,
        reference: cfg.references.eval(t),
        truth: Truth::from_vehicle(&cfg.vehicle, 1.0),
    }
}
