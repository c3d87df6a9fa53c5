//! # pmabc-sim
//!
//! The simulator around `pmabc-core`: integrators (fixed-step RK4 over the whole closed-loop
//! state, adaptive Dormand–Prince 5(4) to check it), disturbances and events (eq. (45)
//! sinusoid, payload pick-up/drop, gun recoil, user force/torque injection), scenario files,
//! the runner, the metrics of spec §5 and the CSV/JSON outputs.
//!
//! ## Same bits on every platform
//!
//! Every sine, cosine, arc tangent, hypotenuse, exponential and power the simulated models
//! evaluate (references, trajectories and their heading, the (45) sinusoid, the recoil pulse,
//! wind and turbulence, the fly-away check) goes through the
//! `libm` crate, as the core's plant and laws do, never through `f64::sin` and friends, which
//! call the platform's C library (glibc, macOS, MSVC differ in the last bit). Square roots
//! are IEEE-exact everywhere and Rust never fuses a·b + c, so a scenario gives the same time
//! series on every platform. It matters: the sign-function DI terms chatter, and S5 and S6
//! carry a one-ulp change of a reference to ≈ 1e-4 of the velocities within seconds (measured
//! when these calls moved from glibc to `libm`, 15 December); the S1 step also got ≈ 3 %
//! faster (docs/performance.md, session 6).
#![deny(missing_docs)]
// Index loops mirror the state and parameter subscripts of the equations.
#![allow(clippy::needless_range_loop)]

pub mod claims;
pub mod closed_loop;
pub mod compare;
pub mod config;
pub mod decimal;
pub mod disturbance;
pub mod integrate;
pub mod log;
pub mod lyapunov;
pub mod margin;
pub mod metrics;
pub mod output;
#[cfg(feature = "parquet")]
pub mod parquet_out;
pub mod reference;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod step_check;
pub mod study;
pub mod sweep;
pub mod trajectory;
pub mod wind;
