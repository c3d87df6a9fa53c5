//! Layout of the controller state vector.
//!
//! Every control law keeps its states (adaptive estimates, filters, integrators) in one flat
//! array of fixed length [`NC`], so that the simulator integrates plant and controller
//! together with RK4 (spec §4.7) and so that batched runs can be laid out side by side.
//! Laws that need fewer states leave the rest at zero with zero derivative.
//!
//! | Slot | Paper symbol | Unit |
//! |---|---|---|
//! | `BETA_PHI..+3` | β̂_φ1, β̂_φ2, β̂_φ3 | kg·m² |
//! | `RHO_PHI`, `CHI_PHI` | ϱ̂_φ, χ̂_φ | rad/s², rad/(s²·m) |
//! | `BETA_THETA..+3` | β̂_θ1, β̂_θ2, β̂_θ3 | kg·m² |
//! | `RHO_THETA`, `CHI_THETA` | ϱ̂_θ, χ̂_θ | rad/s², rad/(s²·m) |
//! | `BETA_PSI..+2` | β̂_ψ1, β̂_ψ2 | kg·m² |
//! | `RHO_PSI` | ϱ̂_ψ | rad/s² |
//! | `BETA_Z2` | β̂_z2 (split) or m̂_p (unified) | kg |
//! | `D_HAT..+3` | d̂_φ, d̂_θ, d̂_ψ (lumped, spec §6.5) | N·m |
//! | `ACC_FILT..+4` | dirty-derivative states w for φ̇, θ̇, ψ̇, ż (spec §2.3) | rad/s, m/s |
//! | `MASS_W`, `MASS_YF` | w (filtered ż) and y_f = F\[U₁Δ_z\] (spec §6.2) | m/s, N |
//! | `CMD_PHI`, `CMD_THETA` (+1 each) | command-filter states r, ṙ (spec §2.9) | rad, rad/s |
//! | `ACC_RATE..+4` | Levant differentiator states z₁ for φ̇, θ̇, ψ̇, ż (spec §6.3; z₀ in `ACC_FILT`) | rad/s², m/s² |
//! | `AUX..` | free for baselines (integrators; PMABC's `ACC_RATE` slots are the same) | – |

/// Length of every controller state vector.
pub const NC: usize = 32;

/// A controller state vector.
pub type CtrlState = [f64; NC];

/// β̂_φ (3 slots).
pub const BETA_PHI: usize = 0;
/// ϱ̂_φ.
pub const RHO_PHI: usize = 3;
/// χ̂_φ.
pub const CHI_PHI: usize = 4;
/// β̂_θ (3 slots).
pub const BETA_THETA: usize = 5;
/// ϱ̂_θ.
pub const RHO_THETA: usize = 8;
/// χ̂_θ.
pub const CHI_THETA: usize = 9;
/// β̂_ψ (2 slots).
pub const BETA_PSI: usize = 10;
/// ϱ̂_ψ.
pub const RHO_PSI: usize = 12;
/// β̂_z2 (or m̂_p for the unified altitude structure).
pub const BETA_Z2: usize = 13;
/// Lumped disturbance estimates d̂ (3 slots).
pub const D_HAT: usize = 14;
/// Dirty-derivative filter states (4 slots: φ̇, θ̇, ψ̇, ż).
pub const ACC_FILT: usize = 17;
/// Composite-mass filter state w (filtered ż).
pub const MASS_W: usize = 21;
/// Composite-mass filter state y_f (filtered U₁Δ_z).
pub const MASS_YF: usize = 22;
/// Roll command filter (r, ṙ).
pub const CMD_PHI: usize = 23;
/// Pitch command filter (r, ṙ).
pub const CMD_THETA: usize = 25;
/// First free slot for other laws.
pub const AUX: usize = 27;
/// Levant differentiator states z₁ (4 slots: φ̈, θ̈, ψ̈, z̈ estimates), PMABC only: the slots
/// other laws use from [`AUX`] on.
pub const ACC_RATE: usize = AUX;
