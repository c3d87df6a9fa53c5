//! Scenario syntax of the wind (`[disturbances.wind]`) and the sensors (`[sensors]`): schema,
//! validation with key paths, and the explicit printed form (see [`crate::wind`] and
//! [`crate::sensors`] for the models).
//!
//! ```toml
//! [disturbances.wind]
//! mean = [2.0, 0.0, 0.0]                                  # [m/s] inertial
//! drag = { kind = "linear", coefficient = [0.3, 0.3, 0.5] }  # [N·s/m]
//! r_cp = [0.0, 0.0, 0.0]                                  # [m] centre of pressure (body)
//! [disturbances.wind.sine]
//! amplitude = [1.0, 0.0, 0.0]                             # [m/s]
//! omega = 1.0                                             # [rad/s]
//! phase = 0.0                                             # [rad]
//! [disturbances.wind.dryden]
//! kind = "low_altitude"   # or "explicit" with sigma = [m/s; 3], length = [m; 3]
//! w20 = 5.0               # [m/s] wind speed at 20 ft
//! altitude = 10.0         # [m]
//! airspeed = 5.0          # [m/s]
//! rate_hz = 1000.0        # optional: turbulence clock [Hz] (absent: once per step)
//! [[disturbances.wind.gust]]
//! t_start = 3.0           # [s]
//! duration = 1.0          # [s]
//! amplitude = [3.0, 0.0, 0.0]  # [m/s]
//!
//! [sensors]
//! rate_hz = 500.0         # optional: sample-and-hold controller rate [Hz]
//! update = "continuous"   # with rate_hz: or "discrete" (flight code: one Euler step per sample)
//! # sample_hz = 1000.0    # or (not both): the sensors' own clock, controller continuous [Hz]
//! latency = 1             # [samples]
//! attitude = { noise = 1e-3, bias_walk = 1e-4, bias = 0.0 }  # [rad], [rad/√s], [rad]
//! # a group on its own clock [Hz], held between its samples, latency in its samples:
//! position = { noise = 0.02, bias_walk = 0.0, bias = 0.0, sample_hz = 10.0, latency = 1 }
//! ```

use super::error::ScenarioError;
use super::schema::Scenario;
use super::tagged::{opt_tagged, tagged};
use crate::config::ControllerConfig;
use crate::sensors::{Channel, GroupClock, LawUpdate, SensorConfig, GROUP_NAMES};
use crate::wind::{Drag, Dryden, Gust, Wind, WindSine, DEFAULT_DRAG, FT};
use pmabc_core::control::settings::{AccelSource, DiForm};
use serde::{Deserialize, Serialize};

/// Highest altitude of the MIL-F-8785C low-altitude model \[m\] (1000 ft).
pub const LOW_ALTITUDE_MAX: f64 = 1000.0 * FT;
/// Largest sensor latency \[samples\]: the ring buffer is allocated once per run.
pub const LATENCY_MAX: u64 = 100_000;

/// `[disturbances.wind]`: the wind velocity and the drag it causes (absent: still air).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindSpec {
    /// Mean wind in the inertial frame [m/s] (default 0).
    pub mean: [f64; 3],
    /// Drag law: { kind = "linear", coefficient = [N·s/m; 3] } (default, D = [0.3, 0.3, 0.5])
    /// | { kind = "quadratic", coefficient = [N·s²/m²; 3] }.
    #[serde(deserialize_with = "tagged")]
    pub drag: DragSpec,
    /// Centre-of-pressure offset in body axes \[m\] (default 0: no torque).
    pub r_cp: [f64; 3],
    /// Sinusoidal component; absent: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sine: Option<WindSineSpec>,
    /// Dryden turbulence; absent: none.
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "opt_tagged"
    )]
    pub dryden: Option<DrydenSpec>,
    /// Discrete 1 − cosine gusts.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub gust: Vec<GustSpec>,
}

impl Default for WindSpec {
    fn default() -> Self {
        Self {
            mean: [0.0; 3],
            drag: DragSpec::default(),
            r_cp: [0.0; 3],
            sine: None,
            dryden: None,
            gust: Vec::new(),
        }
    }
}

fn default_drag() -> [f64; 3] {
    DEFAULT_DRAG
}

/// Drag law on the relative air velocity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DragSpec {
    /// F = −D ⊙ (v − w).
    Linear {
        /// D per inertial axis [N·s/m] (default [0.3, 0.3, 0.5]).
        #[serde(default = "default_drag")]
        coefficient: [f64; 3],
    },
    /// F = −C ⊙ |v − w| (v − w).
    Quadratic {
        /// C per inertial axis [N·s²/m²] (required).
        coefficient: [f64; 3],
    },
}

impl Default for DragSpec {
    fn default() -> Self {
        DragSpec::Linear {
            coefficient: DEFAULT_DRAG,
        }
    }
}

/// `amplitude·sin(omega·t + phase)` [m/s].
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindSineSpec {
    /// Amplitude per inertial axis [m/s] (default 0).
    pub amplitude: [f64; 3],
    /// Angular frequency [rad/s] (>= 0; default 0).
    pub omega: f64,
    /// Phase \[rad\] (default 0).
    pub phase: f64,
}

/// A 1 − cosine gust `(A/2)(1 − cos(2π(t − t_start)/duration))` on [t_start, t_start + duration].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustSpec {
    /// Start time \[s\] (required; in [0, duration of the run]).
    pub t_start: f64,
    /// Gust duration T \[s\] (required; > 0).
    pub duration: f64,
    /// Peak wind velocity per inertial axis [m/s] (required).
    pub amplitude: [f64; 3],
}

/// Dryden turbulence (MIL-F-8785C).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DrydenSpec {
    /// Low-altitude model: intensities and scales from W₂₀ and the altitude.
    LowAltitude {
        /// Wind speed at 20 ft W₂₀ [m/s] (>= 0; MIL-F-8785C: 15 kn light, 30 kn moderate).
        w20: f64,
        /// Altitude h \[m\] (in (0, 304.8], i.e. below 1000 ft).
        altitude: f64,
        /// Airspeed V [m/s] (> 0) that converts the spatial spectra to time.
        airspeed: f64,
        /// Turbulence clock \[Hz\]: the generator advances every 1/rate_hz s, a whole multiple
        /// of dt, so the gusts do not depend on the step (the step check and `refine` then
        /// apply). Absent: once per integration step.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rate_hz: Option<f64>,
    },
    /// Explicit intensities and scale lengths.
    Explicit {
        /// σ_u, σ_v, σ_w [m/s] (>= 0).
        sigma: [f64; 3],
        /// L_u, L_v, L_w \[m\] (> 0).
        length: [f64; 3],
        /// Airspeed V [m/s] (> 0).
        airspeed: f64,
        /// Turbulence clock \[Hz\]: the generator advances every 1/rate_hz s, a whole multiple
        /// of dt, so the gusts do not depend on the step (the step check and `refine` then
        /// apply). Absent: once per integration step.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rate_hz: Option<f64>,
    },
}

/// `[sensors]`: what the controller measures (absent: the true state, continuous time).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSpec {
    /// Position x, y, z: noise \[m\], bias_walk [m/√s], bias \[m\].
    pub position: ChannelSpec,
    /// Velocity ẋ, ẏ, ż: noise [m/s], bias_walk [m/s/√s], bias [m/s].
    pub velocity: ChannelSpec,
    /// Attitude φ, θ, ψ: noise \[rad\], bias_walk [rad/√s], bias \[rad\].
    pub attitude: ChannelSpec,
    /// Rates φ̇, θ̇, ψ̇ (gyro): noise [rad/s], bias_walk [rad/s/√s], bias [rad/s].
    pub rate: ChannelSpec,
    /// Sample-and-hold controller rate \[Hz\]; 1/(rate_hz·dt) must be a whole number. Absent:
    /// the controller runs in continuous time.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
    /// With `rate_hz`, how the controller's state advances between samples: "continuous"
    /// (default: integrated with the plant at every RK stage, the measurement held) or
    /// "discrete" (flight code: one forward Euler step over the period at each sample, the
    /// plant alone integrated in between). "discrete" needs `rate_hz`.
    #[serde(skip_serializing_if = "is_continuous")]
    pub update: LawUpdate,
    /// The sensors' sample clock \[Hz\] with a continuous-time controller; 1/(sample_hz·dt)
    /// must be a whole number, and it excludes `rate_hz` (which sets the samples itself).
    /// Noise, bias walk and latency are then counted in its samples and do not depend on dt.
    /// Absent: a sample every step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_hz: Option<f64>,
    /// Latency N [controller samples; sensor samples with sample_hz; steps without either]
    /// of the groups without a clock of their own (default 0).
    pub latency: u64,
}

fn is_continuous(u: &LawUpdate) -> bool {
    *u == LawUpdate::Continuous
}

/// One sensor group's noise model.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChannelSpec {
    /// White-noise standard deviation σ [unit] (>= 0; default 0).
    pub noise: f64,
    /// Bias random-walk intensity σ_b [unit/√s] (>= 0; default 0).
    pub bias_walk: f64,
    /// Initial bias [unit] (default 0).
    pub bias: f64,
    /// The group's own sample clock \[Hz\] (e.g. a 10 Hz position fix beside a 1 kHz IMU);
    /// 1/(sample_hz·dt) must be a whole number. Its samples are held until the next one and
    /// drawn from the group's own stream ([`crate::sensors`]). Absent: the group follows the
    /// `[sensors]` clock (`sample_hz`, `rate_hz` or every step).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_hz: Option<f64>,
    /// Latency of the group on its own clock [samples of that clock] (default 0; only with
    /// the group's `sample_hz`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub latency: Option<u64>,
}

fn num(v: f64) -> String {
    if v.is_finite() && v != 0.0 && (v.abs() >= 1e15 || v.abs() < 1e-4) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn check(errs: &mut Vec<ScenarioError>, key: String, v: f64, ok: bool, allowed: &str) {
    if !ok {
        errs.push(ScenarioError::value(key, num(v), allowed));
    }
}

fn finite3(errs: &mut Vec<ScenarioError>, key: &str, v: &[f64; 3]) {
    for (i, x) in v.iter().enumerate() {
        check(errs, format!("{key}[{i}]"), *x, x.is_finite(), "finite");
    }
}

fn nonneg3(errs: &mut Vec<ScenarioError>, key: &str, v: &[f64; 3], unit: &str) {
    for (i, x) in v.iter().enumerate() {
        check(
            errs,
            format!("{key}[{i}]"),
            *x,
            x.is_finite() && *x >= 0.0,
            &format!("finite and >= 0 {unit}"),
        );
    }
}

fn pos(errs: &mut Vec<ScenarioError>, key: &str, v: f64, unit: &str) {
    check(
        errs,
        key.to_owned(),
        v,
        v.is_finite() && v > 0.0,
        &format!("finite and > 0 {unit}"),
    );
}

/// A clock rate \[Hz\] whose period 1/rate is a whole multiple of the step `dt` \[s\] (the sensors'
/// sample-and-hold rate, the turbulence clock): the models tick on step starts, so a period
/// between two multiples would be rounded to one of them silently. The 1e-9 slack absorbs the
/// round-off of 1/(rate·dt) for decimal inputs such as 1000 Hz at 1e-4 s.
fn whole_rate(errs: &mut Vec<ScenarioError>, key: &str, r: f64, dt: f64) {
    let m = 1.0 / (r * dt);
    let whole = r.is_finite() && r > 0.0 && m.is_finite() && m >= 0.5 && {
        let n = m.round();
        (m - n).abs() <= 1e-9 * n
    };
    if !whole {
        errs.push(ScenarioError::value(
            key,
            num(r),
            format!(
                "> 0 Hz, with a period that is a whole multiple of dt = {} s (it is {} dt)",
                num(dt),
                num(m)
            ),
        ));
    }
}

impl Scenario {
    /// Validate and resolve `[disturbances.wind]`.
    pub(super) fn check_wind(&self, errs: &mut Vec<ScenarioError>) -> Option<Wind> {
        let w = self.disturbances.wind.as_ref()?;
        let p = "disturbances.wind";
        finite3(errs, &format!("{p}.mean"), &w.mean);
        finite3(errs, &format!("{p}.r_cp"), &w.r_cp);
        let drag = match w.drag {
            DragSpec::Linear { coefficient } => {
                nonneg3(
                    errs,
                    &format!("{p}.drag.coefficient"),
                    &coefficient,
                    "N·s/m",
                );
                Drag::Linear { coefficient }
            }
            DragSpec::Quadratic { coefficient } => {
                nonneg3(
                    errs,
                    &format!("{p}.drag.coefficient"),
                    &coefficient,
                    "N·s²/m²",
                );
                Drag::Quadratic { coefficient }
            }
        };
        let sine = w.sine.as_ref().map(|s| {
            finite3(errs, &format!("{p}.sine.amplitude"), &s.amplitude);
            check(
                errs,
                format!("{p}.sine.omega"),
                s.omega,
                s.omega.is_finite() && s.omega >= 0.0,
                "finite and >= 0 rad/s",
            );
            check(
                errs,
                format!("{p}.sine.phase"),
                s.phase,
                s.phase.is_finite(),
                "finite",
            );
            WindSine {
                amplitude: s.amplitude,
                omega: s.omega,
                phase: s.phase,
            }
        });
        let mut gusts = Vec::new();
        for (i, g) in w.gust.iter().enumerate() {
            let q = format!("{p}.gust[{i}]");
            let in_run = g.t_start.is_finite() && g.t_start >= 0.0 && g.t_start <= self.duration;
            check(
                errs,
                format!("{q}.t_start"),
                g.t_start,
                in_run,
                &format!("in [0, duration = {}] s", num(self.duration)),
            );
            pos(errs, &format!("{q}.duration"), g.duration, "s");
            finite3(errs, &format!("{q}.amplitude"), &g.amplitude);
            gusts.push(Gust {
                t_start: g.t_start,
                duration: g.duration,
                amplitude: g.amplitude,
            });
        }
        let dryden = w.dryden.as_ref().map(|d| match *d {
            DrydenSpec::LowAltitude {
                w20,
                altitude,
                airspeed,
                rate_hz,
            } => {
                check(
                    errs,
                    format!("{p}.dryden.w20"),
                    w20,
                    w20.is_finite() && w20 >= 0.0,
                    "finite and >= 0 m/s",
                );
                check(
                    errs,
                    format!("{p}.dryden.altitude"),
                    altitude,
                    altitude > 0.0 && altitude <= LOW_ALTITUDE_MAX,
                    "in (0, 304.8] m: the MIL-F-8785C low-altitude model holds below 1000 ft; use kind = \"explicit\" above",
                );
                pos(errs, &format!("{p}.dryden.airspeed"), airspeed, "m/s");
                if let Some(r) = rate_hz {
                    whole_rate(errs, &format!("{p}.dryden.rate_hz"), r, self.dt);
                }
                Dryden {
                    rate_hz,
                    ..Dryden::low_altitude(w20, altitude, airspeed)
                }
            }
            DrydenSpec::Explicit {
                sigma,
                length,
                airspeed,
                rate_hz,
            } => {
                nonneg3(errs, &format!("{p}.dryden.sigma"), &sigma, "m/s");
                for (i, l) in length.iter().enumerate() {
                    pos(errs, &format!("{p}.dryden.length[{i}]"), *l, "m");
                }
                pos(errs, &format!("{p}.dryden.airspeed"), airspeed, "m/s");
                if let Some(r) = rate_hz {
                    whole_rate(errs, &format!("{p}.dryden.rate_hz"), r, self.dt);
                }
                Dryden {
                    sigma,
                    length,
                    airspeed,
                    rate_hz,
                }
            }
        });
        Some(Wind {
            mean: w.mean,
            sine,
            gusts,
            dryden,
            drag,
            r_cp: w.r_cp,
        })
    }

    /// Validate and resolve `[sensors]`; `controller` is the resolved law (the oracle
    /// acceleration is refused with noisy or biased sensors).
    pub(super) fn check_sensors(
        &self,
        controller: &ControllerConfig,
        errs: &mut Vec<ScenarioError>,
    ) -> Option<SensorConfig> {
        let s = self.sensors.as_ref()?;
        let specs = [&s.position, &s.velocity, &s.attitude, &s.rate];
        let mut groups = [Channel::default(); 4];
        let mut clocks = [None; 4];
        for (g, (name, c)) in GROUP_NAMES.iter().zip(specs).enumerate() {
            let q = format!("sensors.{name}");
            for (field, v) in [("noise", c.noise), ("bias_walk", c.bias_walk)] {
                check(
                    errs,
                    format!("{q}.{field}"),
                    v,
                    v.is_finite() && v >= 0.0,
                    "finite and >= 0",
                );
            }
            check(
                errs,
                format!("{q}.bias"),
                c.bias,
                c.bias.is_finite(),
                "finite",
            );
            groups[g] = Channel {
                noise: c.noise,
                bias_walk: c.bias_walk,
                bias: c.bias,
            };
            if let Some(r) = c.sample_hz {
                whole_rate(errs, &format!("{q}.sample_hz"), r, self.dt);
            } else if let Some(n) = c.latency {
                errs.push(ScenarioError::value(
                    format!("{q}.latency"),
                    n,
                    format!("absent unless {q}.sample_hz is set: a group's own latency counts samples of its own clock (sensors.latency counts those of the others)"),
                ));
            }
            let latency = c.latency.unwrap_or(0);
            if latency > LATENCY_MAX {
                errs.push(ScenarioError::value(
                    format!("{q}.latency"),
                    latency,
                    format!("<= {LATENCY_MAX} samples"),
                ));
            }
            clocks[g] = c.sample_hz.map(|sample_hz| GroupClock {
                sample_hz,
                latency: latency.min(LATENCY_MAX) as usize,
            });
        }
        if let Some(r) = s.rate_hz {
            whole_rate(errs, "sensors.rate_hz", r, self.dt);
        } else if s.update == LawUpdate::Discrete {
            errs.push(ScenarioError::value(
                "sensors.update",
                "\"discrete\"",
                "\"continuous\" unless sensors.rate_hz is set: flight code updates at the controller's rate",
            ));
        }
        if let Some(r) = s.sample_hz {
            whole_rate(errs, "sensors.sample_hz", r, self.dt);
            if s.rate_hz.is_some() {
                errs.push(ScenarioError::value(
                    "sensors.sample_hz",
                    num(r),
                    "absent when sensors.rate_hz is set: a sample-and-hold controller samples the sensors at its own rate",
                ));
            }
        }
        if s.latency > LATENCY_MAX {
            errs.push(ScenarioError::value(
                "sensors.latency",
                s.latency,
                format!("<= {LATENCY_MAX} samples"),
            ));
        }
        let cfg = SensorConfig {
            groups,
            rate_hz: s.rate_hz,
            update: s.update,
            latency: s.latency.min(LATENCY_MAX) as usize,
            sample_hz: s.sample_hz,
            clocks,
        };
        if cfg.is_noisy() {
            if let ControllerConfig::Pmabc(p) = controller {
                let sw = &p.switches;
                let reads = !matches!(sw.di, DiForm::Off) || !matches!(sw.mass_di, DiForm::Off);
                if reads && matches!(sw.accel, AccelSource::Oracle) {
                    errs.push(ScenarioError::new(
                        "controller.switches.accel",
                        "controller.switches.accel = \"oracle\" is not allowed with noisy or biased sensors (the oracle reads the plant's true accelerations): set controller.switches.accel = { kind = \"dirty_derivative\", tau = 0.005 } (or use preset \"practical\")",
                    ));
                }
            }
        }
        Some(cfg)
    }

    /// The printed `[disturbances.wind]` sections: every value when the wind is set, else a
    /// commented-out example.
    pub(super) fn wind_toml(&self) -> String {
        let on = self.disturbances.wind.is_some();
        let w = self.disturbances.wind.clone().unwrap_or_default();
        let mut o = Lines::new(on);
        o.section(
            "[disturbances.wind]",
            "Wind (issue 8): w(t) = mean + sine + gusts + Dryden turbulence [m/s], inertial axes; drag on\n\
             v − w through ExternalInputs.force, torque r_cp × F_body. Absent: still air.",
        );
        o.kv("mean", &val(&w.mean), "[m/s] mean wind (x, y, z).");
        o.kv(
            "drag",
            &val(&w.drag),
            "Drag: { kind = \"linear\", coefficient = [N·s/m] } (F = −D ⊙ (v − w); default [0.3, 0.3, 0.5])\n\
             | { kind = \"quadratic\", coefficient = [N·s²/m²] } (F = −C ⊙ |v − w|(v − w)).",
        );
        o.kv(
            "r_cp",
            &val(&w.r_cp),
            "[m] centre-of-pressure offset in body axes (torque r_cp × F_body; 0: none).",
        );
        let sine_on = w.sine.is_some();
        let s = w.sine.clone().unwrap_or_default();
        o.sub(sine_on, |o| {
            o.section(
                "[disturbances.wind.sine]",
                "Sinusoidal wind amplitude·sin(omega·t + phase). Absent: none.",
            );
            o.kv(
                "amplitude",
                &val(&s.amplitude),
                "[m/s] amplitude (x, y, z).",
            );
            o.kv("omega", &fmt(s.omega), "[rad/s] angular frequency (>= 0).");
            o.kv("phase", &fmt(s.phase), "[rad] phase.");
        });
        let d_on = w.dryden.is_some();
        let d = w.dryden.clone().unwrap_or(DrydenSpec::LowAltitude {
            w20: 5.0,
            altitude: 10.0,
            airspeed: 5.0,
            rate_hz: None,
        });
        o.sub(d_on, |o| {
            o.section(
                "[disturbances.wind.dryden]",
                "Dryden turbulence (MIL-F-8785C), exact discretisation, seeded from `seed`. Absent: none.",
            );
            match &d {
                DrydenSpec::LowAltitude {
                    w20,
                    altitude,
                    airspeed,
                    ..
                } => {
                    o.kv(
                        "kind",
                        "\"low_altitude\"",
                        "\"low_altitude\" (w20, altitude, airspeed) | \"explicit\" (sigma, length, airspeed).",
                    );
                    o.kv("w20", &fmt(*w20), "[m/s] wind speed at 20 ft W₂₀; σ_w = 0.1 W₂₀.");
                    o.kv("altitude", &fmt(*altitude), "[m] altitude h (in (0, 304.8]).");
                    o.kv("airspeed", &fmt(*airspeed), "[m/s] airspeed V (> 0).");
                }
                DrydenSpec::Explicit {
                    sigma,
                    length,
                    airspeed,
                    ..
                } => {
                    o.kv(
                        "kind",
                        "\"explicit\"",
                        "\"low_altitude\" (w20, altitude, airspeed) | \"explicit\" (sigma, length, airspeed).",
                    );
                    o.kv("sigma", &val(sigma), "[m/s] σ_u, σ_v, σ_w (>= 0).");
                    o.kv("length", &val(length), "[m] L_u, L_v, L_w (> 0).");
                    o.kv("airspeed", &fmt(*airspeed), "[m/s] airspeed V (> 0).");
                }
            }
            let rate = match &d {
                DrydenSpec::LowAltitude { rate_hz, .. } | DrydenSpec::Explicit { rate_hz, .. } => {
                    *rate_hz
                }
            };
            o.sub(rate.is_some(), |o| {
                o.kv(
                    "rate_hz",
                    &fmt(rate.unwrap_or(1000.0)),
                    "[Hz] turbulence clock (1/(rate_hz·dt) whole): the gusts do not depend on dt. Absent: once per step.",
                )
            });
        });
        let gusts: Vec<(GustSpec, bool)> = if w.gust.is_empty() {
            vec![(
                GustSpec {
                    t_start: 3.0,
                    duration: 1.0,
                    amplitude: [3.0, 0.0, 0.0],
                },
                false,
            )]
        } else {
            w.gust.iter().map(|g| (g.clone(), true)).collect()
        };
        for (g, g_on) in gusts {
            o.sub(g_on, |o| {
                o.section(
                    "[[disturbances.wind.gust]]",
                    "A 1 − cosine gust (A/2)(1 − cos(2π(t − t_start)/duration)) (MIL-F-8785C discrete gust).",
                );
                o.kv("t_start", &fmt(g.t_start), "[s] start time.");
                o.kv("duration", &fmt(g.duration), "[s] duration (> 0).");
                o.kv("amplitude", &val(&g.amplitude), "[m/s] peak wind (x, y, z).");
            });
        }
        o.s
    }

    /// The printed `[sensors]` section.
    pub(super) fn sensors_toml(&self) -> String {
        let on = self.sensors.is_some();
        let s = self.sensors.clone().unwrap_or_default();
        let mut o = Lines::new(on);
        o.section(
            "[sensors]",
            "Sensors (issue 8): y = x + bias + noise on the fed-back states, bias random walk, latency,\n\
             optional sample-and-hold controller rate. Seeded from `seed`. Absent: the true state.",
        );
        o.kv(
            "latency",
            &s.latency.to_string(),
            "[samples] latency N of the groups without a clock of their own (controller samples; sensor samples with sample_hz; steps without either).",
        );
        let r_on = s.rate_hz.is_some();
        o.sub(r_on, |o| {
            o.kv(
                "rate_hz",
                &fmt(s.rate_hz.unwrap_or(500.0)),
                "[Hz] sample-and-hold controller rate (1/(rate_hz·dt) whole). Absent: continuous time.",
            );
            o.kv(
                "update",
                match s.update {
                    LawUpdate::Continuous => "\"continuous\"",
                    LawUpdate::Discrete => "\"discrete\"",
                },
                "\"continuous\" (the law's state integrates at every RK stage, measurement held) or \"discrete\" (flight code: one Euler step per sample, the plant alone in between).",
            )
        });
        o.sub(s.sample_hz.is_some(), |o| {
            o.kv(
                "sample_hz",
                &fmt(s.sample_hz.unwrap_or(1000.0)),
                "[Hz] sensor sample clock, continuous controller (1/(sample_hz·dt) whole; not with rate_hz): noise and latency do not depend on dt. Absent: a sample every step.",
            )
        });
        for (name, c, unit) in [
            ("position", &s.position, "m"),
            ("velocity", &s.velocity, "m/s"),
            ("attitude", &s.attitude, "rad"),
            ("rate", &s.rate, "rad/s"),
        ] {
            // A group's own clock and latency are printed only where it has a clock: absent,
            // the group follows the section's clock (above).
            let clock = c.sample_hz.map_or_else(String::new, |r| {
                format!(
                    ", sample_hz = {}, latency = {}",
                    fmt(r),
                    c.latency.unwrap_or(0)
                )
            });
            o.kv(
                name,
                &format!(
                    "{{ noise = {}, bias_walk = {}, bias = {}{clock} }}",
                    fmt(c.noise),
                    fmt(c.bias_walk),
                    fmt(c.bias)
                ),
                &format!("noise [{unit}], bias_walk [{unit}/√s], bias [{unit}]; optional sample_hz [Hz] (the group's own clock, its samples held) and latency [its samples]."),
            );
        }
        o.s
    }
}

fn fmt(x: f64) -> String {
    super::print::fmt_f64(x)
}

fn val<T: Serialize + ?Sized>(x: &T) -> String {
    super::print::fmt_value(
        &toml::Value::try_from(x).expect("scenario values are representable in TOML"),
    )
}

struct Lines {
    s: String,
    on: bool,
}

impl Lines {
    fn new(on: bool) -> Self {
        Self {
            s: String::new(),
            on,
        }
    }
    fn doc(&mut self, d: &str) {
        for l in d.lines() {
            self.s.push_str("# ");
            self.s.push_str(l);
            self.s.push('\n');
        }
    }
    fn section(&mut self, header: &str, doc: &str) {
        self.s.push('\n');
        self.doc(doc);
        let prefix = if self.on { "" } else { "# " };
        self.s.push_str(&format!("{prefix}{header}\n"));
    }
    fn kv(&mut self, key: &str, value: &str, doc: &str) {
        self.doc(doc);
        let prefix = if self.on { "" } else { "# " };
        self.s.push_str(&format!("{prefix}{key} = {value}\n"));
    }
    /// Lines that are active only when the parent is and `on`.
    fn sub(&mut self, on: bool, f: impl FnOnce(&mut Self)) {
        let parent = self.on;
        self.on = parent && on;
        f(self);
        self.on = parent;
    }
}
