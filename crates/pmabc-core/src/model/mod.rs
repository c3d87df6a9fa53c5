//! The paper's quadcopter model (Section II): parameters (Table 1), the mixer (2), the
//! rotor gyroscopic speed Ω_Φ, the equations of motion (1)/(3) and the actuator models.
//!
//! The equations live in the core, not in the simulator, because a flight controller may need
//! the model too (for instance for Ω_Φ, which the controller and the plant must evaluate
//! identically, spec §1.5 gap 4). Integration lives in `pmabc-sim`.

pub mod actuator;
pub mod mixer;
pub mod params;
pub mod plant;

pub use actuator::{
    forward_with_efficiency, ActuatorError, ActuatorModel, ActuatorOutput, Allocated, Allocation,
    RotorResponse,
};
pub use mixer::{Mixer, OmegaPhiDef, OmegaPhiEval};
pub use params::{Coeffs, ParamError, ParamSet, QDef, VehicleParams};
pub use plant::{idx, AttitudeTrig, ExternalInputs, PlantOptions, PlantState, YAccelSign, NX};
