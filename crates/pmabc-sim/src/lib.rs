//! # pmabc-sim
//!
//! The simulator around `pmabc-core`: integrators (fixed-step RK4 over the whole closed-loop
//! state, adaptive Dormand–Prince 5(4) to check it), disturbances and events (eq. (45)
//! sinusoid, payload pick-up/drop, gun recoil, user force/torque injection), scenario files,
//! the runner, the metrics of spec §5 and the CSV/JSON outputs.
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
pub mod metrics;
pub mod output;
#[cfg(feature = "parquet")]
pub mod parquet_out;
pub mod reference;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod study;
pub mod sweep;
pub mod trajectory;
pub mod wind;
