//! Actuator models (spec §1.7): what the plant receives for a commanded U.

use crate::model::mixer::Mixer;

/// How commands reach the plant (spec §1.7).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)
)]
pub enum ActuatorModel {
    /// The commanded U is applied unchanged (the paper's setting). Default.
    #[default]
    Ideal,
    /// Rotor speeds from the inverse mixer are clamped to `[Ω_min, Ω_max]` and U is recomputed
    /// with the forward mixer (spec §1.7). A stress test, not a paper claim.
    RotorLimited,
}

/// The result of passing a command through an actuator model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorOutput {
    /// The U actually applied [N, N·m, N·m, N·m].
    pub u: [f64; 4],
    /// True when at least one rotor hit a limit.
    pub saturated: bool,
}

impl ActuatorModel {
    /// Apply the model to a command.
    pub fn apply(&self, mixer: &Mixer, u: &[f64; 4]) -> ActuatorOutput {
        match self {
            ActuatorModel::Ideal => ActuatorOutput {
                u: *u,
                saturated: false,
            },
            ActuatorModel::RotorLimited => {
                let w2 = mixer.inverse(u);
                let lo2 = mixer.omega_min * mixer.omega_min;
                let hi2 = mixer.omega_max * mixer.omega_max;
                let mut sat = false;
                let mut c = [0.0; 4];
                for i in 0..4 {
                    c[i] = if w2[i] < lo2 {
                        sat = true;
                        lo2
                    } else if w2[i] > hi2 {
                        sat = true;
                        hi2
                    } else {
                        w2[i]
                    };
                }
                ActuatorOutput {
                    u: mixer.forward(&c),
                    saturated: sat,
                }
            }
        }
    }
}
