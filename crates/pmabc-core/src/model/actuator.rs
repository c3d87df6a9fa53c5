//! Actuator models (spec §1.7, §6.6): what the plant receives for a commanded U.
//!
//! Three models, from the paper's setting to a realism study:
//!
//! * [`ActuatorModel::Ideal`]: U applied unchanged (the paper).
//! * [`ActuatorModel::RotorLimited`]: rotor speeds limited to `[Ω_min, Ω_max]` by an
//!   [`Allocation`], then U recomputed with the forward mixer (2), optionally with a per-rotor
//!   efficiency loss (a fault).
//! * [`ActuatorModel::RotorDynamics`]: as `RotorLimited`, but the allocated speeds are only
//!   the *commands* Ω_cmd of a first-order motor lag Ω̇ᵢ = (Ω_cmd,ᵢ − Ωᵢ)/τ_m,ᵢ (spec §1.5 gap 4,
//!   option `RotorStates`). The rotor speeds Ωᵢ are four extra states of the closed loop; the
//!   applied U is the forward mix of the actual Ωᵢ, and the plant's Ω_Φ comes from them.
//!
//! First-order lag: the standard brushless-motor/ESC model (e.g. RotorPy's
//! `multirotor.py`, `rotor_speeds_dot = (cmd − ω)/tau_m`; PX4's `motor_time_constant`).
//!
//! **Efficiency fault.** Rotor i at efficiency ηᵢ ∈ (0, 1] produces ηᵢ·kΩᵢ² thrust *and*
//! ηᵢ·bΩᵢ² drag torque. Assumption: the loss is aerodynamic (a damaged or mismatched
//! propeller scales both coefficients by the same factor, since thrust and torque coefficients
//! of a propeller scale together with blade area); a motor that simply cannot reach its
//! commanded speed is modelled by the speed limits instead. The controller never knows η: it
//! enters only the plant-side forward mix ([`forward_with_efficiency`]).

use crate::model::mixer::Mixer;

/// How rotor-speed limits are enforced on a command (spec §6.6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Allocation {
    /// Clamp each Ωᵢ² from the inverse mixer to `[Ω_min², Ω_max²]` independently (spec §1.7).
    /// Simple, but a clamped rotor changes all four U at once, thrust included. Default (the
    /// behaviour of `rotor_limited` before allocation was configurable).
    #[default]
    Clamp,
    /// Thrust-priority allocation (spec §6.6), in this order:
    ///
    /// 1. U₁ is clamped into `[4kΩ_min², 4kΩ_max²]` only if it is infeasible on its own;
    /// 2. with U₁, U₂, U₃ kept, U₄ is scaled by the largest feasible λ₄ ∈ [0, 1] (errata
    ///    N15). Each rotor's bound is linear in λ₄, so the feasible λ₄ form an interval; it
    ///    need not contain 0: when the roll/pitch torque saturates a rotor that the yaw
    ///    command relieves, some yaw keeps U₂, U₃ whole where none would not;
    /// 3. if no λ₄ ∈ [0, 1] is feasible, U₄ = 0 and (U₂, U₃) are scaled by the largest
    ///    feasible common λ ∈ [0, 1] (a common factor keeps the direction of the roll/pitch
    ///    torque).
    ///
    /// Why this order: thrust holds altitude and is what keeps the vehicle in the air; roll and
    /// pitch hold the attitude, which steers the thrust vector; yaw torque (drag, b/k ≪ l) is
    /// the weakest and least critical, a yaw error only rotates the vehicle about its thrust.
    /// Since Σᵢ of the U₂, U₃, U₄ parts of Ωᵢ² is zero, scaling them never changes U₁.
    ThrustPriority,
}

/// Rotor speeds allocated for a command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocated {
    /// Squared rotor speeds Ωᵢ² [(rad/s)²], each within `[Ω_min², Ω_max²]`.
    pub omega_sq: [f64; 4],
    /// True when the command was not feasible and had to be modified.
    pub saturated: bool,
}

/// Largest λ ∈ [0, 1] with `lo ≤ base[i] + λ·dir[i] ≤ hi` for every i, given that λ = 0 is
/// feasible (the ratio test). A zero direction imposes no bound (no division by zero).
fn largest_step(base: &[f64; 4], dir: &[f64; 4], lo: f64, hi: f64) -> f64 {
    let mut lam: f64 = 1.0;
    for i in 0..4 {
        let bound = if dir[i] > 0.0 {
            (hi - base[i]) / dir[i]
        } else if dir[i] < 0.0 {
            (lo - base[i]) / dir[i]
        } else {
            continue;
        };
        // `bound` ≥ 0 mathematically (λ = 0 feasible); rounding can make it −0 or a tiny
        // negative, and a non-finite bound (overflow of huge commands) must not leak out.
        let bound = if bound.is_finite() {
            bound.max(0.0)
        } else {
            0.0
        };
        if bound < lam {
            lam = bound;
        }
    }
    lam
}

/// The largest λ ∈ [0, 1] with lo ≤ baseᵢ + λ·dirᵢ ≤ hi for every i, when `base` itself may
/// be infeasible: each constraint bounds λ from below or above (a zero direction either
/// holds for every λ or for none), and the feasible set is the intersection of the four
/// intervals with [0, 1]. `None` when it is empty or a bound is not finite.
fn largest_in_interval(base: &[f64; 4], dir: &[f64; 4], lo: f64, hi: f64) -> Option<f64> {
    let (mut lower, mut upper): (f64, f64) = (0.0, 1.0);
    for i in 0..4 {
        let (a, b) = if dir[i] > 0.0 {
            ((lo - base[i]) / dir[i], (hi - base[i]) / dir[i])
        } else if dir[i] < 0.0 {
            ((hi - base[i]) / dir[i], (lo - base[i]) / dir[i])
        } else if base[i] >= lo && base[i] <= hi {
            continue;
        } else {
            return None;
        };
        if !(a.is_finite() && b.is_finite()) {
            return None;
        }
        lower = lower.max(a);
        upper = upper.min(b);
    }
    (lower <= upper).then_some(upper)
}

fn clamp_sq(v: f64, lo: f64, hi: f64) -> f64 {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

impl Allocation {
    /// Allocate squared rotor speeds within the mixer's limits for the command `u`.
    pub fn allocate(&self, mixer: &Mixer, u: &[f64; 4]) -> Allocated {
        let lo2 = mixer.omega_min * mixer.omega_min;
        let hi2 = mixer.omega_max * mixer.omega_max;
        match self {
            Allocation::Clamp => {
                let w2 = mixer.inverse(u);
                let mut sat = false;
                let mut c = [0.0; 4];
                for i in 0..4 {
                    sat |= w2[i] < lo2 || w2[i] > hi2;
                    c[i] = clamp_sq(w2[i], lo2, hi2);
                }
                Allocated {
                    omega_sq: c,
                    saturated: sat,
                }
            }
            Allocation::ThrustPriority => thrust_priority(mixer, u, lo2, hi2),
        }
    }
}

fn thrust_priority(mixer: &Mixer, u: &[f64; 4], lo2: f64, hi2: f64) -> Allocated {
    // The inverse mixer (spec §1.3) split into its affine parts: Ωᵢ² = t + dᵢ + cᵢ with t from
    // U₁, d from (U₂, U₃) and c from U₄; summed in the same order as `Mixer::inverse`, so a
    // feasible command gives the same Ωᵢ² bit for bit.
    let w = mixer.inverse(u);
    let t_raw = u[0] / (4.0 * mixer.k);
    let r = u[1] / (2.0 * mixer.l * mixer.k);
    let p = u[2] / (2.0 * mixer.l * mixer.k);
    let y = u[3] / (4.0 * mixer.b);
    if w.iter().all(|v| *v >= lo2 && *v <= hi2) {
        return Allocated {
            omega_sq: w,
            saturated: false,
        };
    }
    // Step 1: U₁ alone (all rotors at t) must be feasible.
    let t = clamp_sq(t_raw, lo2, hi2);
    let d = [p, -r, -p, r];
    let c = [-y, y, -y, y];
    let base = [t + d[0], t + d[1], t + d[2], t + d[3]];
    let mut out = [0.0; 4];
    if base.iter().all(|v| *v >= lo2 && *v <= hi2) {
        // Step 2: keep U₁, U₂, U₃, scale U₄ (λ₄ = 0 feasible: the ratio test from 0).
        let lam4 = largest_step(&base, &c, lo2, hi2);
        for i in 0..4 {
            out[i] = base[i] + lam4 * c[i];
        }
    } else if let Some(lam4) = largest_in_interval(&base, &c, lo2, hi2) {
        // Step 2 with λ₄ = 0 infeasible but some λ₄ ∈ (0, 1] feasible (found by the
        // independent reference, tools/reference: golden case s2_rotor_dynamics_measured).
        for i in 0..4 {
            out[i] = base[i] + lam4 * c[i];
        }
    } else {
        // Step 3: U₄ = 0, scale (U₂, U₃) together; λ = 0 is feasible since t is.
        let tt = [t; 4];
        let lam = largest_step(&tt, &d, lo2, hi2);
        for i in 0..4 {
            out[i] = t + lam * d[i];
        }
    }
    // The ratio test is exact in real arithmetic; the clamp only removes rounding (an ulp).
    for v in out.iter_mut() {
        *v = clamp_sq(*v, lo2, hi2);
    }
    Allocated {
        omega_sq: out,
        saturated: true,
    }
}

/// Forward mix (2) with per-rotor efficiency: rotor i contributes ηᵢkΩᵢ² thrust and ηᵢbΩᵢ²
/// drag torque (module docs). With every ηᵢ = 1 this is exactly [`Mixer::forward`].
pub fn forward_with_efficiency(mixer: &Mixer, omega_sq: &[f64; 4], eta: &[f64; 4]) -> [f64; 4] {
    if *eta == [1.0; 4] {
        return mixer.forward(omega_sq);
    }
    let mut e = [0.0; 4];
    for i in 0..4 {
        e[i] = eta[i] * omega_sq[i];
    }
    mixer.forward(&e)
}

/// √max(0, Ωᵢ²) for each rotor (a negative Ω² is an unrealisable command, shown as 0).
fn speeds(w2: &[f64; 4]) -> [f64; 4] {
    let mut w = [0.0; 4];
    for i in 0..4 {
        w[i] = crate::math::sqrt(if w2[i] > 0.0 { w2[i] } else { 0.0 });
    }
    w
}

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
    /// Rotor speeds allocated within `[Ω_min, Ω_max]` and U recomputed with the forward mixer
    /// (spec §1.7). A stress test, not a paper claim.
    RotorLimited {
        /// How the limits are enforced (default `clamp`).
        #[cfg_attr(feature = "serde", serde(default))]
        allocation: Allocation,
        /// Per-rotor efficiency ηᵢ ∈ (0, 1] \[1\] (default all 1: no fault).
        #[cfg_attr(feature = "serde", serde(default = "unit_efficiency"))]
        efficiency: [f64; 4],
    },
    /// First-order motor lag: rotor speeds are states, Ω̇ᵢ = (Ω_cmd,ᵢ − Ωᵢ)/τ_m,ᵢ, with Ω_cmd
    /// the allocated speeds; U and Ω_Φ come from the actual Ωᵢ.
    RotorDynamics {
        /// Motor time constants τ_m,ᵢ \[s\], each > 0 (a scalar in a scenario file sets all four).
        #[cfg_attr(
            feature = "serde",
            serde(deserialize_with = "scalar_or_four::deserialize")
        )]
        tau_m: [f64; 4],
        /// How the limits are enforced on the command (default `clamp`).
        #[cfg_attr(feature = "serde", serde(default))]
        allocation: Allocation,
        /// Per-rotor efficiency ηᵢ ∈ (0, 1] \[1\] (default all 1: no fault).
        #[cfg_attr(feature = "serde", serde(default = "unit_efficiency"))]
        efficiency: [f64; 4],
    },
}

#[cfg(feature = "serde")]
fn unit_efficiency() -> [f64; 4] {
    [1.0; 4]
}

#[cfg(feature = "serde")]
mod scalar_or_four {
    //! `tau_m = 0.02` or `tau_m = [0.02, 0.02, 0.03, 0.02]`.
    use core::fmt;
    use serde::de::{self, Deserializer, SeqAccess, Visitor};

    struct V;

    impl<'de> Visitor<'de> for V {
        type Value = [f64; 4];
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a number or an array of 4 numbers")
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<[f64; 4], E> {
            Ok([v; 4])
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<[f64; 4], E> {
            Ok([v as f64; 4])
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<[f64; 4], E> {
            Ok([v as f64; 4])
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; 4], A::Error> {
            let mut out = [0.0; 4];
            for (i, o) in out.iter_mut().enumerate() {
                *o = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(i, &self))?;
            }
            if seq.next_element::<f64>()?.is_some() {
                return Err(de::Error::invalid_length(5, &self));
            }
            Ok(out)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 4], D::Error> {
        d.deserialize_any(V)
    }
}

/// The result of passing a command through an actuator model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorOutput {
    /// The U actually applied [N, N·m, N·m, N·m].
    pub u: [f64; 4],
    /// True when at least one rotor hit a limit.
    pub saturated: bool,
}

/// The actuators' answer when rotor speeds are states ([`ActuatorModel::RotorDynamics`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorResponse {
    /// The U applied: forward mix of the actual rotor speeds, with efficiency [N, N·m…].
    pub u: [f64; 4],
    /// Rotor speeds Ωᵢ [rad/s]: the states for `RotorDynamics`, the allocated speeds for
    /// `RotorLimited`, and √max(0, Ωᵢ²) of the inverse mixer for `Ideal` (what the rotors
    /// would have to turn at; may exceed Ω_max).
    pub omega: [f64; 4],
    /// Rotor accelerations Ω̇ᵢ [rad/s²] (all 0 for models without rotor states).
    pub omega_dot: [f64; 4],
    /// Ω_Φ of the actual rotor speeds under the mixer's sign convention [rad/s].
    pub omega_phi: f64,
    /// True when the command had to be modified to respect the speed limits.
    pub saturated: bool,
}

/// A problem with actuator parameters: the field, the value and what is allowed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorError {
    /// `tau_m` or `efficiency`.
    pub field: &'static str,
    /// Rotor index 0…3.
    pub rotor: usize,
    /// The offending value.
    pub value: f64,
    /// What is allowed.
    pub allowed: &'static str,
}

impl ActuatorModel {
    /// True when rotor speeds are closed-loop states.
    pub fn has_rotor_states(&self) -> bool {
        matches!(self, ActuatorModel::RotorDynamics { .. })
    }

    /// Check τ_m,ᵢ finite and > 0 and ηᵢ in (0, 1].
    pub fn validate(&self) -> Result<(), ActuatorError> {
        let (tau, eta) = match self {
            ActuatorModel::Ideal => return Ok(()),
            ActuatorModel::RotorLimited { efficiency, .. } => (None, efficiency),
            ActuatorModel::RotorDynamics {
                tau_m, efficiency, ..
            } => (Some(tau_m), efficiency),
        };
        if let Some(tau) = tau {
            for (i, v) in tau.iter().enumerate() {
                if !(v.is_finite() && *v > 0.0) {
                    return Err(ActuatorError {
                        field: "tau_m",
                        rotor: i,
                        value: *v,
                        allowed: "finite and > 0 s",
                    });
                }
            }
        }
        for (i, v) in eta.iter().enumerate() {
            if !(v.is_finite() && *v > 0.0 && *v <= 1.0) {
                return Err(ActuatorError {
                    field: "efficiency",
                    rotor: i,
                    value: *v,
                    allowed: "in (0, 1]",
                });
            }
        }
        Ok(())
    }

    /// Apply the model to a command without rotor states. For `RotorDynamics` this is the
    /// steady state (rotors at their commanded speeds, τ_m → 0).
    pub fn apply(&self, mixer: &Mixer, u: &[f64; 4]) -> ActuatorOutput {
        match self {
            ActuatorModel::Ideal => ActuatorOutput {
                u: *u,
                saturated: false,
            },
            ActuatorModel::RotorLimited {
                allocation,
                efficiency,
            }
            | ActuatorModel::RotorDynamics {
                allocation,
                efficiency,
                ..
            } => {
                let a = allocation.allocate(mixer, u);
                ActuatorOutput {
                    u: forward_with_efficiency(mixer, &a.omega_sq, efficiency),
                    saturated: a.saturated,
                }
            }
        }
    }

    /// With rotor states `omega` [rad/s]: the applied U, the rotor derivatives and Ω_Φ of the
    /// actual rotors. For models without rotor states this is [`Self::apply`] with zero rotor
    /// derivatives, and `omega_phi` is the controller's `omega_phi_cmd` (spec §1.5 gap 4:
    /// the plant uses the controller's value).
    pub fn respond(
        &self,
        mixer: &Mixer,
        u: &[f64; 4],
        omega_phi_cmd: f64,
        omega: &[f64; 4],
    ) -> RotorResponse {
        match self {
            ActuatorModel::RotorDynamics {
                tau_m,
                allocation,
                efficiency,
            } => {
                let a = allocation.allocate(mixer, u);
                let mut w2 = [0.0; 4];
                let mut omega_dot = [0.0; 4];
                for i in 0..4 {
                    // Ω_cmd ≥ 0 because Ω² ≥ Ω_min² ≥ 0; τ_m > 0 is validated, and a zero
                    // τ is guarded to "no lag" (rotor derivative held at 0).
                    let cmd = crate::math::sqrt(a.omega_sq[i]);
                    omega_dot[i] = if tau_m[i] > 0.0 {
                        (cmd - omega[i]) / tau_m[i]
                    } else {
                        0.0
                    };
                    w2[i] = omega[i] * omega[i];
                }
                RotorResponse {
                    u: forward_with_efficiency(mixer, &w2, efficiency),
                    omega: *omega,
                    omega_dot,
                    omega_phi: mixer.omega_phi_from_speeds(omega),
                    saturated: a.saturated,
                }
            }
            ActuatorModel::Ideal => RotorResponse {
                u: *u,
                omega: speeds(&mixer.inverse(u)),
                omega_dot: [0.0; 4],
                omega_phi: omega_phi_cmd,
                saturated: false,
            },
            ActuatorModel::RotorLimited {
                allocation,
                efficiency,
            } => {
                let a = allocation.allocate(mixer, u);
                RotorResponse {
                    u: forward_with_efficiency(mixer, &a.omega_sq, efficiency),
                    omega: speeds(&a.omega_sq),
                    omega_dot: [0.0; 4],
                    omega_phi: omega_phi_cmd,
                    saturated: a.saturated,
                }
            }
        }
    }

    /// Rotor speeds at the start of a run [rad/s]: the hover speeds Ωᵢ = √(Ωᵢ²) of the
    /// allocated command U = (m g, 0, 0, 0), computed exactly as the allocation computes
    /// them, so that a vehicle starting in hover with the hover command has Ω̇ = 0 exactly.
    /// Zero for models without rotor states.
    pub fn initial_rotor_speeds(&self, mixer: &Mixer, mass: f64, g: f64) -> [f64; 4] {
        match self {
            ActuatorModel::RotorDynamics { allocation, .. } => {
                let a = allocation.allocate(mixer, &[mass * g, 0.0, 0.0, 0.0]);
                let mut w = [0.0; 4];
                for i in 0..4 {
                    w[i] = crate::math::sqrt(a.omega_sq[i]);
                }
                w
            }
            _ => [0.0; 4],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{OmegaPhiDef, VehicleParams};

    #[test]
    fn a_rotor_at_80_percent_gives_80_percent_of_its_thrust_and_drag() {
        let m = Mixer::new(&VehicleParams::plausible_k(), OmegaPhiDef::NetSpinPlusZ);
        // Only rotor 4 spinning: U₁ = kΩ₄², U₂ = lkΩ₄², U₄ = bΩ₄² (eq. (2)).
        let w2 = [0.0, 0.0, 0.0, 400.0 * 400.0];
        let full = forward_with_efficiency(&m, &w2, &[1.0; 4]);
        let weak = forward_with_efficiency(&m, &w2, &[1.0, 1.0, 1.0, 0.8]);
        let th = m.k * 160_000.0;
        assert!((full[0] - th).abs() <= 1e-12 * th);
        assert!((weak[0] - 0.8 * th).abs() <= 1e-12 * th);
        assert!((weak[1] - 0.8 * m.l * th).abs() <= 1e-12 * th);
        assert!((weak[3] - 0.8 * m.b * 160_000.0).abs() <= 1e-12 * th);
        assert_eq!(weak[2], 0.0);
    }

    #[test]
    fn validation_names_the_field_and_rotor() {
        let a = ActuatorModel::RotorDynamics {
            tau_m: [0.02, 0.02, 0.0, 0.02],
            allocation: Allocation::ThrustPriority,
            efficiency: [1.0; 4],
        };
        let e = a.validate().unwrap_err();
        assert_eq!((e.field, e.rotor), ("tau_m", 2));
        let a = ActuatorModel::RotorLimited {
            allocation: Allocation::Clamp,
            efficiency: [1.0, 1.2, 1.0, 1.0],
        };
        let e = a.validate().unwrap_err();
        assert_eq!((e.field, e.rotor, e.value), ("efficiency", 1, 1.2));
    }
}
