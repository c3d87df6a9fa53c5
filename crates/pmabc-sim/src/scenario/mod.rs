//! Scenario files: a strict TOML schema, the built-in scenarios S0-S4 of spec §4, resolution
//! into a [`SimConfig`](crate::config::SimConfig), and printing as a complete commented file.
//!
//! # Pipeline
//!
//! 1. [`Scenario::from_toml`] parses a file into the [`schema`] structs. Unknown keys, wrong
//!    types and unknown variant names are rejected with the key path and line/column.
//! 2. [`Scenario::apply_overrides`] applies command-line [`Overrides`] (`--controller`,
//!    `--preset`, `--dt`, …).
//! 3. [`Scenario::resolve`] applies `vehicle.set` and `controller.preset`, then the per-field
//!    overrides, then validates everything (the core's `VehicleParams::validate` and
//!    `PmabcSettings::validate` plus the run's own checks) and reports every problem found.
//!
//! [`load`] does all three and locates validation errors in the source text.
//!
//! # Inheritance
//!
//! * `[vehicle]`: `set = "table1" | "plausible_k"` (default `table1`), then any field of
//!   `VehicleParams` overrides the set's value.
//! * `[controller]` (`kind = "pmabc"`): `preset` (default `corrected`), then any field of
//!   `[controller.switches]`, `[controller.roll]`/`pitch`/`yaw`/`altitude`/`position`,
//!   `prior_scale`, `m_p_max`, `q_def` overrides the preset's value.
//! * `[controller]` (`kind = "pid"` / `"se3"`): the baseline's defaults scaled to
//!   `[controller.model]`, then any field of `[controller.pid]` / `[controller.se3]`.
//! * `[controller.model]` (the controller's nominal model): the true vehicle, or `set` when
//!   given, then per-field overrides.
//! * `plant.y_accel`: absent means the preset's `Preset::plant_y_accel()`; so `--preset literal`
//!   also switches the plant's ÿ sign unless the file sets it.
//!
//! # Example
//!
//! ```
//! use pmabc_sim::scenario::{Scenario, builtin};
//! let cfg = builtin("s1").unwrap().scenario().resolve().unwrap();
//! assert_eq!((cfg.duration, cfg.dt, cfg.log_every), (10.0, 1e-4, 10));
//!
//! let err = Scenario::from_toml("[vehicle]\nm_o = -1.0\n").unwrap().resolve().unwrap_err();
//! assert_eq!(err.errors[0].message, "vehicle.m_o = -1 is not allowed (must be finite and > 0)");
//! ```

pub mod env;
pub mod error;
mod print;
mod resolve;
pub mod schema;
mod tagged;
mod trajectory;

pub use error::{ScenarioError, ScenarioErrors};
pub use print::{fmt_f64, fmt_value, PrintStyle};
pub use resolve::{load, Loaded, Overrides, ATTITUDE_LIMIT, DT_MAX, MAX_STEPS, REFERENCE_MAX};
pub use schema::Scenario;

/// A built-in scenario: an embedded TOML file (`crates/pmabc-sim/scenarios/`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Builtin {
    /// Name, e.g. `"S1"`.
    pub name: &'static str,
    /// The file text, exactly as shipped (a file users can copy).
    pub source: &'static str,
}

impl Builtin {
    /// The parsed scenario. Built-ins are tested to parse and resolve.
    pub fn scenario(&self) -> Scenario {
        Scenario::from_toml(self.source)
            .unwrap_or_else(|e| panic!("built-in {} does not parse: {e}", self.name))
    }

    /// The one-line description from the file.
    pub fn description(&self) -> String {
        self.scenario().description
    }
}

/// The built-in scenarios of spec §4.1/§4.6, in order, then the realism scenarios S5 (wind,
/// sensor noise, motor lag, circle) and S6 (figure-eight, payload, a rotor at 80 %) of the
/// comparison beyond the paper (issue 8).
pub const BUILTINS: [Builtin; 7] = [
    Builtin {
        name: "S0",
        source: include_str!("../../scenarios/s0.toml"),
    },
    Builtin {
        name: "S1",
        source: include_str!("../../scenarios/s1.toml"),
    },
    Builtin {
        name: "S2",
        source: include_str!("../../scenarios/s2.toml"),
    },
    Builtin {
        name: "S3",
        source: include_str!("../../scenarios/s3.toml"),
    },
    Builtin {
        name: "S4",
        source: include_str!("../../scenarios/s4.toml"),
    },
    Builtin {
        name: "S5",
        source: include_str!("../../scenarios/s5.toml"),
    },
    Builtin {
        name: "S6",
        source: include_str!("../../scenarios/s6.toml"),
    },
];

/// A built-in scenario by name, case-insensitive (`"s1"`, `"S1"`).
pub fn builtin(name: &str) -> Option<&'static Builtin> {
    BUILTINS.iter().find(|b| b.name.eq_ignore_ascii_case(name))
}

/// The names of the built-in scenarios, in order.
pub fn builtin_names() -> impl Iterator<Item = &'static str> {
    BUILTINS.iter().map(|b| b.name)
}
