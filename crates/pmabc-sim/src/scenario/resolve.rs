//! Parsing, resolution (preset → overrides) and validation of scenarios.

use super::error::{key_at, key_from_text, line_col, ScenarioError, ScenarioErrors};
use super::schema::*;
use crate::config::{
    ControllerConfig, Disturbances, Injection, IntegratorConfig, Limits, PayloadEvent, QuinticStep,
    Recoil, RecoilAxes, References, Signal, SimConfig, Sinusoid,
};
use pmabc_core::control::settings::SettingsError;
use pmabc_core::control::{BacksteppingSettings, PidSettings, PmabcSettings, Preset, Se3Settings};
use pmabc_core::model::{
    idx, OmegaPhiDef, PlantOptions, PlantState, VehicleParams, YAccelSign, NX,
};

/// Largest allowed step dt \[s\].
pub const DT_MAX: f64 = 0.01;
/// Largest magnitude of a reference value or of its first two derivatives: the controller's
/// input range (its finiteness contract, `pmabc-core/tests/controller_contracts.rs`, covers
/// references within ±1e6).
pub const REFERENCE_MAX: f64 = 1e6;
/// Largest allowed number of integration steps, duration/dt (a guard against typos that
/// would run for days).
pub const MAX_STEPS: f64 = 1e9;
/// Default attitude limit \[rad\] (`limits.attitude`); the initial |φ|, |θ| must be below the
/// scenario's limit, so that a run never starts already failed.
pub use crate::config::ATTITUDE_LIMIT;

/// Values given on the command line that replace the file's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Replaces `controller.preset` (PMABC only) and, unless the file sets `plant.y_accel`,
    /// the ÿ sign that follows the preset.
    pub preset: Option<Preset>,
    /// Replaces `controller.kind` (`--controller pmabc|pid|se3`). When the kind changes, the
    /// file's settings of the old kind are dropped (with a note); `controller.model` is kept.
    pub controller: Option<ControllerKind>,
    /// Replaces `dt` \[s\].
    pub dt: Option<f64>,
    /// Replaces `duration` \[s\].
    pub duration: Option<f64>,
    /// Replaces `log_every` \[1\].
    pub log_every: Option<u64>,
}

impl Overrides {
    /// The key paths these overrides replace, with the flag that set each.
    pub fn keys(&self) -> Vec<(&'static str, &'static str)> {
        let mut v = Vec::new();
        if self.controller.is_some() {
            v.push(("controller.kind", "--controller"));
        }
        if self.preset.is_some() {
            v.push(("controller.preset", "--preset"));
        }
        if self.dt.is_some() {
            v.push(("dt", "--dt"));
        }
        if self.duration.is_some() {
            v.push(("duration", "--duration"));
        }
        if self.log_every.is_some() {
            v.push(("log_every", "--log-every"));
        }
        v
    }
}

/// A scenario parsed, overridden and resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Loaded {
    /// The scenario after the overrides.
    pub scenario: Scenario,
    /// The resolved, validated run configuration.
    pub config: SimConfig,
    /// Notes for the user (for example file values that a `--preset` does not replace).
    pub notes: Vec<String>,
}

/// Parse, apply command-line overrides, resolve and validate; errors carry the origin and
/// line/column numbers in `text`.
pub fn load(text: &str, origin: &str, overrides: &Overrides) -> Result<Loaded, ScenarioErrors> {
    let mut scenario = Scenario::from_toml(text).map_err(|e| e.with_origin(origin))?;
    let keys = overrides.keys();
    let skip: Vec<&str> = keys.iter().map(|k| k.0).collect();
    let finish = |mut e: ScenarioErrors| {
        for err in &mut e.errors {
            if let Some((_, flag)) = keys.iter().find(|k| k.0 == err.key) {
                err.message.push_str(&format!(" (set by {flag})"));
            }
        }
        e.locate(text, &skip).with_origin(origin)
    };
    let notes = scenario.apply_overrides(overrides).map_err(finish)?;
    let config = scenario.resolve().map_err(finish)?;
    Ok(Loaded {
        scenario,
        config,
        notes,
    })
}

/// Display a number the way the messages quote values (`-1`, `0.0001`, `NaN`, `inf`), very
/// large and very small magnitudes in exponent form (`1e200`, `1e-310`).
fn num(v: f64) -> String {
    if v.is_finite() && v != 0.0 && (v.abs() >= 1e15 || v.abs() < 1e-4) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl Scenario {
    /// Parse a scenario file. Errors name the key path and carry line/column numbers.
    pub fn from_toml(text: &str) -> Result<Scenario, ScenarioErrors> {
        toml::from_str(text).map_err(|e: toml::de::Error| {
            let span = e.span();
            let key = span
                .as_ref()
                .and_then(|s| key_at(text, s.start).or_else(|| key_from_text(text, s.start)))
                .unwrap_or_default();
            let msg = e.message().trim_end().to_owned();
            let message = if key.is_empty() {
                format!("TOML syntax: {msg}")
            } else {
                format!("{key}: {msg}")
            };
            let line_col = span.as_ref().map(|s| line_col(text, s.start));
            ScenarioErrors::new(vec![ScenarioError {
                key,
                message,
                span,
                line_col,
            }])
        })
    }

    /// Apply command-line overrides. Returns notes for the user; fails when an override
    /// does not apply (a `--preset` for a non-PMABC controller).
    pub fn apply_overrides(&mut self, o: &Overrides) -> Result<Vec<String>, ScenarioErrors> {
        let mut notes = Vec::new();
        if let Some(k) = o.controller {
            self.override_controller_kind(k, o.preset, &mut notes)?;
        }
        if let Some(p) = o.preset {
            if self.controller.kind != ControllerKind::Pmabc {
                return Err(ScenarioError::new(
                    "controller.preset",
                    format!(
                        "--preset {} is only valid for controller.kind = \"pmabc\" (this scenario has controller.kind = \"{}\")",
                        p.name(),
                        self.controller.kind.name()
                    ),
                )
                .into());
            }
            self.controller.preset = Some(p);
            let given = self.controller.switches.given();
            if !given.is_empty() {
                notes.push(format!(
                    "--preset {}: the scenario overrides controller.switches.{{{}}}, which keep the file's values",
                    p.name(),
                    given.join(", ")
                ));
            }
            if let Some(y) = self.plant.y_accel {
                if y != p.plant_y_accel() {
                    notes.push(format!(
                        "--preset {}: plant.y_accel is set in the file ({y:?}) and is kept; the preset implies {:?}",
                        p.name(),
                        p.plant_y_accel()
                    ));
                }
            }
        }
        if let Some(dt) = o.dt {
            self.dt = dt;
        }
        if let Some(d) = o.duration {
            self.duration = d;
            // A shorter run simply ends before the later events: drop them (with a note)
            // rather than rejecting the file, whose own events are checked strictly.
            if d.is_finite() && d > 0.0 {
                // (list, time key, times) of every kind of event.
                let kinds: [(&str, &str, Vec<f64>); 3] = [
                    (
                        "events.payload",
                        "t",
                        self.events.payload.iter().map(|p| p.t).collect(),
                    ),
                    (
                        "disturbances.recoil",
                        "t0",
                        self.disturbances.recoil.iter().map(|r| r.t0).collect(),
                    ),
                    (
                        "disturbances.injection",
                        "t_start",
                        self.disturbances
                            .injection
                            .iter()
                            .map(|j| j.t_start)
                            .collect(),
                    ),
                ];
                let mut dropped = Vec::new();
                for (list, key, times) in &kinds {
                    let late: Vec<(usize, f64)> = times
                        .iter()
                        .copied()
                        .enumerate()
                        .filter(|(_, t)| *t > d)
                        .collect();
                    match late.as_slice() {
                        [] => {}
                        // A long schedule is summarised rather than listed.
                        [(i, t), .., (j, u)] if late.len() > 3 => dropped.push(format!(
                            "{} of {list} ({list}[{i}] to [{j}], {key} = {} to {} s)",
                            late.len(),
                            num(*t),
                            num(*u)
                        )),
                        _ => dropped.extend(
                            late.iter()
                                .map(|(i, t)| format!("{list}[{i}] ({key} = {} s)", num(*t))),
                        ),
                    }
                }
                self.events.payload.retain(|p| p.t <= d);
                self.disturbances.recoil.retain(|r| r.t0 <= d);
                self.disturbances.injection.retain(|j| j.t_start <= d);
                if !dropped.is_empty() {
                    notes.push(format!(
                        "--duration {}: dropped {}, after the end of the run",
                        num(d),
                        dropped.join(", ")
                    ));
                }
            }
        }
        if let Some(n) = o.log_every {
            self.log_every = n;
        }
        Ok(notes)
    }

    /// The true vehicle: `vehicle.set` (default `table1`) with the per-field overrides.
    pub fn true_vehicle(&self) -> VehicleParams {
        self.vehicle.build(VehicleParams::table1())
    }

    /// The controller's nominal model: `controller.model` over the true vehicle.
    pub fn controller_model(&self) -> VehicleParams {
        self.controller.model.build(self.true_vehicle())
    }

    /// The preset in effect (PMABC; `corrected` when absent).
    pub fn preset(&self) -> Preset {
        self.controller.preset.unwrap_or_default()
    }

    /// The plant's ÿ sign: `plant.y_accel`, else the preset's (`standard` for backstepping).
    pub fn plant_y_accel(&self) -> YAccelSign {
        self.plant.y_accel.unwrap_or(match self.controller.kind {
            ControllerKind::Pmabc => self.preset().plant_y_accel(),
            ControllerKind::Backstepping | ControllerKind::Pid | ControllerKind::Se3 => {
                YAccelSign::Standard
            }
        })
    }

    /// `--controller K`: switch the kind; the file's settings of another kind do not apply
    /// and are dropped (with a note), `controller.model` is kept. `--preset` selects a PMABC
    /// preset, so it is an error with any other kind.
    fn override_controller_kind(
        &mut self,
        k: ControllerKind,
        preset: Option<Preset>,
        notes: &mut Vec<String>,
    ) -> Result<(), ScenarioErrors> {
        if let (Some(p), true) = (preset, k != ControllerKind::Pmabc) {
            return Err(ScenarioError::new(
                "controller.preset",
                format!(
                    "--preset {} selects a PMABC preset and cannot be combined with --controller {} (drop --preset, or use --controller pmabc)",
                    p.name(),
                    k.name()
                ),
            )
            .into());
        }
        if k == self.controller.kind {
            return Ok(());
        }
        let c = &self.controller;
        let mut dropped: Vec<String> = Vec::new();
        for (key, given) in [
            ("preset", c.preset.is_some()),
            ("prior_scale", c.prior_scale.is_some()),
            ("m_p_max", c.m_p_max.is_some()),
            ("q_def", c.q_def.is_some()),
            ("switches", !c.switches.is_empty()),
            ("roll", !c.roll.is_empty()),
            ("pitch", !c.pitch.is_empty()),
            ("yaw", !c.yaw.is_empty()),
            ("altitude", !c.altitude.is_empty()),
            ("position", !c.position.is_empty()),
            ("pid", !c.pid.is_empty()),
            ("se3", !c.se3.is_empty()),
        ] {
            if given {
                dropped.push(format!("controller.{key}"));
            }
        }
        if !dropped.is_empty() {
            notes.push(format!(
                "--controller {}: the file's settings for controller.kind = \"{}\" ({}) do not apply and are dropped; controller.model is kept",
                k.name(),
                c.kind.name(),
                dropped.join(", ")
            ));
        }
        self.controller = ControllerSpec {
            kind: k,
            model: self.controller.model.clone(),
            ..Default::default()
        };
        Ok(())
    }

    /// PID settings: the defaults scaled to the controller model with `[controller.pid]`
    /// applied (not validated).
    pub fn pid_settings(&self) -> PidSettings {
        let mut s = PidSettings::with_model(self.controller_model());
        self.controller.pid.apply_to(&mut s);
        s.omega_phi_def = self.plant.omega_phi_def;
        s
    }

    /// SE(3) settings: Lee 2010's gains with `[controller.se3]` applied (not validated); the
    /// thrust direction follows the plant's ÿ sign.
    pub fn se3_settings(&self) -> Se3Settings {
        let mut s = Se3Settings::with_model(self.controller_model());
        self.controller.se3.apply_to(&mut s);
        s.omega_phi_def = self.plant.omega_phi_def;
        s.y_accel = self.plant_y_accel();
        s
    }

    /// PMABC settings: the preset with the overrides applied (not validated).
    pub fn pmabc_settings(&self) -> PmabcSettings {
        let c = &self.controller;
        let mut s = PmabcSettings::preset(self.preset(), self.controller_model());
        c.switches.apply_to(&mut s.switches);
        c.roll.apply_to(&mut s.roll);
        c.pitch.apply_to(&mut s.pitch);
        c.yaw.apply_to(&mut s.yaw);
        c.altitude.apply_to(&mut s.altitude);
        c.position.apply_to(&mut s.position);
        if let Some(v) = c.prior_scale {
            s.prior_scale = v;
        }
        if let Some(v) = c.m_p_max {
            s.m_p_max = v;
        }
        if let Some(v) = c.q_def {
            s.q_def = v;
        }
        s.omega_phi_def = self.plant.omega_phi_def;
        s
    }

    /// Backstepping settings: Table 2 gains with the overrides applied (not validated).
    pub fn backstepping_settings(&self) -> BacksteppingSettings {
        let c = &self.controller;
        let mut s = BacksteppingSettings::with_model(self.controller_model());
        c.roll.apply_to(&mut s.roll);
        c.pitch.apply_to(&mut s.pitch);
        c.yaw.apply_to(&mut s.yaw);
        c.altitude.apply_to(&mut s.altitude);
        c.position.apply_to(&mut s.position);
        s
    }

    /// The same scenario with every inherited value written out (vehicle fields, ÿ sign,
    /// every switch and gain, the controller model, φ_d/θ_d): resolves to the same
    /// [`SimConfig`], and no longer depends on `vehicle.set` or `controller.preset`.
    pub fn explicit(&self) -> Scenario {
        let mut s = self.clone();
        s.vehicle = VehicleSpec {
            set: Some(self.vehicle.set.unwrap_or_default()),
            ..VehicleSpec::full(&self.true_vehicle())
        };
        s.plant.y_accel = Some(self.plant_y_accel());
        if s.references.trajectory.is_none() {
            s.references.z.get_or_insert(SignalSpec::ZERO);
            s.references.psi.get_or_insert(SignalSpec::ZERO);
        }
        if s.references.position.is_none() && s.references.trajectory.is_none() {
            s.references.phi.get_or_insert(SignalSpec::ZERO);
            s.references.theta.get_or_insert(SignalSpec::ZERO);
        }
        let c = &mut s.controller;
        match c.kind {
            ControllerKind::Pmabc => {
                let p = self.pmabc_settings();
                c.preset = Some(self.preset());
                c.prior_scale = Some(p.prior_scale);
                c.m_p_max = Some(p.m_p_max);
                c.q_def = Some(p.q_def);
                c.switches = SwitchOverrides::full(&p.switches);
                c.roll = AttitudeGainOverrides::full(&p.roll);
                c.pitch = AttitudeGainOverrides::full(&p.pitch);
                c.yaw = AttitudeGainOverrides::full(&p.yaw);
                c.altitude = AltitudeGainOverrides::full(&p.altitude);
                c.position = PositionGainOverrides::full(&p.position);
                c.model = VehicleSpec::full(&p.model);
            }
            ControllerKind::Backstepping => {
                let b = self.backstepping_settings();
                let att =
                    |g: &pmabc_core::control::settings::AttitudeGains| AttitudeGainOverrides {
                        c1: Some(g.c1),
                        c2: Some(g.c2),
                        ..Default::default()
                    };
                c.roll = att(&b.roll);
                c.pitch = att(&b.pitch);
                c.yaw = att(&b.yaw);
                c.altitude = AltitudeGainOverrides {
                    c_z1: Some(b.altitude.c_z1),
                    c_z2: Some(b.altitude.c_z2),
                    ..Default::default()
                };
                c.position = PositionGainOverrides::full(&b.position);
                c.model = VehicleSpec::full(&b.model);
            }
            ControllerKind::Pid => {
                let p = self.pid_settings();
                c.pid = PidGainOverrides::full(&p);
                c.model = VehicleSpec::full(&p.model);
            }
            ControllerKind::Se3 => {
                let p = self.se3_settings();
                c.se3 = Se3GainOverrides::full(&p);
                c.model = VehicleSpec::full(&p.model);
            }
        }
        s
    }

    /// Resolve into a run configuration: apply `vehicle.set` and `controller.preset`, then the
    /// overrides, then validate everything. All problems found are reported together.
    pub fn resolve(&self) -> Result<SimConfig, ScenarioErrors> {
        let mut errs = Vec::new();
        self.check_run(&mut errs);
        let vehicle = self.true_vehicle();
        check_vehicle(
            "vehicle",
            &vehicle,
            &VehicleParams::from_set(self.vehicle.set.unwrap_or_default()),
            &mut errs,
        );
        let limits = self.check_limits(&vehicle, &mut errs);
        let initial_state = self.check_initial(&limits, &mut errs);
        let disturbances = self.check_disturbances(&vehicle, &mut errs);
        let n_before = errs.len();
        let references = self.check_references(&mut errs);
        if errs.len() == n_before && initial_state.iter().all(|v| v.is_finite()) {
            self.check_initial_distance(&initial_state, &references, &limits, &mut errs);
        }
        let controller = self.check_controller(&mut errs);
        let wind = self.check_wind(&mut errs);
        let sensors = self.check_sensors(&controller, &mut errs);
        check_actuator(
            &self.plant.actuator,
            self.dt,
            matches!(self.integrator, IntegratorSpec::Rk4),
            &mut errs,
        );
        if !errs.is_empty() {
            return Err(ScenarioErrors::new(errs));
        }
        let integrator = match self.integrator {
            IntegratorSpec::Rk4 => IntegratorConfig::Rk4,
            IntegratorSpec::Dopri5 { rtol, atol } => IntegratorConfig::Dopri5 { rtol, atol },
        };
        Ok(SimConfig {
            name: self.name.clone(),
            vehicle,
            plant: PlantOptions {
                y_accel: self.plant_y_accel(),
            },
            actuator: self.plant.actuator,
            omega_phi_def: self.plant.omega_phi_def,
            disturbances,
            references,
            controller,
            integrator,
            dt: self.dt,
            duration: self.duration,
            log_every: self.log_every,
            seed: self.seed,
            initial_state,
            limits,
            wind,
            sensors,
        })
    }

    fn check_run(&self, errs: &mut Vec<ScenarioError>) {
        if self.name.trim().is_empty() {
            errs.push(ScenarioError::new(
                "name",
                "name = \"\" is not allowed (must be a non-empty string)",
            ));
        }
        let dt_ok = self.dt.is_finite() && self.dt > 0.0 && self.dt <= DT_MAX;
        if !dt_ok {
            errs.push(ScenarioError::value(
                "dt",
                num(self.dt),
                format!("in (0, {DT_MAX}] s"),
            ));
        }
        let dur_ok = self.duration.is_finite() && self.duration > 0.0;
        if !dur_ok {
            errs.push(ScenarioError::value(
                "duration",
                num(self.duration),
                "finite and > 0 s",
            ));
        }
        if dt_ok && dur_ok {
            if self.duration < self.dt {
                errs.push(ScenarioError::value(
                    "duration",
                    num(self.duration),
                    format!(">= dt = {} s", num(self.dt)),
                ));
            } else if self.duration / self.dt > MAX_STEPS {
                errs.push(ScenarioError::value(
                    "duration",
                    num(self.duration),
                    format!("at most {MAX_STEPS:e} steps of dt = {} s", num(self.dt)),
                ));
            }
        }
        if self.log_every == 0 {
            errs.push(ScenarioError::value("log_every", 0, ">= 1"));
        }
        if let IntegratorSpec::Dopri5 { rtol, atol } = self.integrator {
            if !(rtol.is_finite() && rtol > 0.0 && rtol < 1.0) {
                errs.push(ScenarioError::value(
                    "integrator.rtol",
                    num(rtol),
                    "in (0, 1)",
                ));
            }
            if !(atol.is_finite() && atol > 0.0) {
                errs.push(ScenarioError::value(
                    "integrator.atol",
                    num(atol),
                    "finite and > 0",
                ));
            }
        }
    }

    /// The `[limits]` table. An invalid limit is reported and replaced by its default, so
    /// that the checks depending on it (the initial state) do not report twice.
    fn check_limits(&self, vehicle: &VehicleParams, errs: &mut Vec<ScenarioError>) -> Limits {
        let l = &self.limits;
        let d = Limits::default();
        let mut out = Limits {
            positive_thrust: l.positive_thrust,
            ..d
        };
        let half_pi = std::f64::consts::FRAC_PI_2;
        if l.attitude.is_finite() && l.attitude > 0.0 && l.attitude < half_pi {
            out.attitude = l.attitude;
        } else {
            errs.push(ScenarioError::value(
                "limits.attitude",
                num(l.attitude),
                "in (0, pi/2) rad: the model holds only for |phi|, |theta| < pi/2 (Remark 2)",
            ));
        }
        for (key, v, slot) in [
            ("limits.rate", l.rate, &mut out.rate),
            ("limits.fly_away", l.fly_away, &mut out.fly_away),
        ] {
            if v.is_finite() && v > 0.0 {
                *slot = v;
            } else {
                let unit = if key == "limits.rate" { "rad/s" } else { "m" };
                errs.push(ScenarioError::value(
                    key,
                    num(v),
                    format!("finite and > 0 {unit}"),
                ));
            }
        }
        if let Some(w) = l.rotor_speed {
            // The hover speed with the heaviest payload of the run: below it the run would
            // stop at once. Only meaningful for a valid vehicle (else reported already).
            let m_p = self
                .events
                .payload
                .iter()
                .map(|p| p.mass)
                .fold(self.events.payload_initial, f64::max);
            let hover = vehicle.hover_rotor_speed(vehicle.m_o + m_p.max(0.0));
            if !(w.is_finite() && w > 0.0) {
                errs.push(ScenarioError::value(
                    "limits.rotor_speed",
                    num(w),
                    "finite and > 0 rad/s, or absent for no check",
                ));
            } else if hover.is_finite() && w <= hover {
                let with = if m_p > 0.0 {
                    format!(" with the heaviest payload ({} kg)", num(m_p))
                } else {
                    String::new()
                };
                errs.push(ScenarioError::value(
                    "limits.rotor_speed",
                    num(w),
                    format!(
                        "> {hover:.1} rad/s, the hover rotor speed{with}, else the run stops at once"
                    ),
                ));
            } else {
                out.rotor_speed = Some(w);
            }
        }
        out
    }

    /// The initial position must be within `limits.fly_away` of the reference at t = 0
    /// (horizontally from the start when the attitude is commanded directly), else the run
    /// would stop at once.
    fn check_initial_distance(
        &self,
        x: &PlantState,
        r: &References,
        limits: &Limits,
        errs: &mut Vec<ScenarioError>,
    ) {
        let r0 = r.eval(0.0);
        let (ex, ey) = match r0.xy {
            Some([rx, ry]) => (x[idx::X] - rx.r, x[idx::Y] - ry.r),
            None => (0.0, 0.0),
        };
        let d = libm::hypot(libm::hypot(ex, ey), x[idx::Z] - r0.z.r);
        if d.is_nan() || d > limits.fly_away {
            errs.push(ScenarioError::new(
                "initial",
                format!(
                    "initial: the initial position is {} m from the reference at t = 0, which is not allowed (must be <= limits.fly_away = {} m, else the run stops at once)",
                    num(d),
                    num(limits.fly_away)
                ),
            ));
        }
    }

    fn check_initial(&self, limits: &Limits, errs: &mut Vec<ScenarioError>) -> PlantState {
        let i = &self.initial;
        let fields: [(&str, usize, f64); NX] = [
            ("x", idx::X, i.x),
            ("vx", idx::VX, i.vx),
            ("y", idx::Y, i.y),
            ("vy", idx::VY, i.vy),
            ("z", idx::Z, i.z),
            ("vz", idx::VZ, i.vz),
            ("phi", idx::PHI, i.phi),
            ("phi_dot", idx::DPHI, i.phi_dot),
            ("theta", idx::THETA, i.theta),
            ("theta_dot", idx::DTHETA, i.theta_dot),
            ("psi", idx::PSI, i.psi),
            ("psi_dot", idx::DPSI, i.psi_dot),
        ];
        let mut x = [0.0; NX];
        for (name, k, v) in fields {
            let key = format!("initial.{name}");
            if !v.is_finite() {
                errs.push(ScenarioError::value(key, num(v), "finite"));
            } else if (k == idx::PHI || k == idx::THETA) && v.abs() >= limits.attitude {
                errs.push(ScenarioError::value(
                    key,
                    num(v),
                    format!(
                        "|value| < limits.attitude = {} rad, else the run stops at once",
                        num(limits.attitude)
                    ),
                ));
            } else if (k == idx::DPHI || k == idx::DTHETA || k == idx::DPSI)
                && v.abs() > limits.rate
            {
                errs.push(ScenarioError::value(
                    key,
                    num(v),
                    format!(
                        "|value| <= limits.rate = {} rad/s, else the run stops at once",
                        num(limits.rate)
                    ),
                ));
            }
            x[k] = v;
        }
        x
    }

    /// True when `t` is a valid event time, in [0, duration]. An invalid duration (not finite,
    /// or <= 0) is reported on its own, so it bounds nothing here: a wrong `--duration` gives
    /// one error, not one per event as well.
    fn within(&self, t: f64) -> bool {
        let bounded = self.duration.is_finite() && self.duration > 0.0;
        t.is_finite() && t >= 0.0 && (!bounded || t <= self.duration)
    }

    fn in_run(&self, key: String, t: f64, errs: &mut Vec<ScenarioError>) -> bool {
        let ok = self.within(t);
        if !ok {
            errs.push(ScenarioError::value(
                key,
                num(t),
                format!("in [0, duration = {}] s", num(self.duration)),
            ));
        }
        ok
    }

    fn check_disturbances(
        &self,
        vehicle: &VehicleParams,
        errs: &mut Vec<ScenarioError>,
    ) -> Disturbances {
        let d = &self.disturbances;
        let sinusoid = d.sinusoid.as_ref().map(|s| {
            for (i, a) in s.amplitude.iter().enumerate() {
                finite(format!("disturbances.sinusoid.amplitude[{i}]"), *a, errs);
            }
            if !(s.omega.is_finite() && s.omega >= 0.0) {
                errs.push(ScenarioError::value(
                    "disturbances.sinusoid.omega",
                    num(s.omega),
                    "finite and >= 0 rad/s",
                ));
            }
            finite("disturbances.sinusoid.phase".into(), s.phase, errs);
            Sinusoid {
                amplitude: s.amplitude,
                omega: s.omega,
                phase: s.phase,
            }
        });
        let mut recoil = Vec::new();
        for (i, r) in d.recoil.iter().enumerate() {
            let p = format!("disturbances.recoil[{i}]");
            // Order is checked against the previous shot only when that one is valid itself.
            if self.in_run(format!("{p}.t0"), r.t0, errs)
                && i > 0
                && self.within(d.recoil[i - 1].t0)
                && r.t0 < d.recoil[i - 1].t0
            {
                errs.push(ScenarioError::value(
                    format!("{p}.t0"),
                    num(r.t0),
                    format!(
                        ">= disturbances.recoil[{}].t0 = {} s: shots must be sorted by time",
                        i - 1,
                        num(d.recoil[i - 1].t0)
                    ),
                ));
            }
            if !(r.width.is_finite() && r.width > 0.0) {
                errs.push(ScenarioError::value(
                    format!("{p}.width"),
                    num(r.width),
                    "finite and > 0 s",
                ));
            }
            if !(r.severity.is_finite() && r.severity >= 0.0) {
                errs.push(ScenarioError::value(
                    format!("{p}.severity"),
                    num(r.severity),
                    "finite and >= 0",
                ));
            }
            let axes = match r.axes {
                RecoilAxesSpec::Both => RecoilAxes::Both,
                RecoilAxesSpec::SingleGun { azimuth } => {
                    finite(format!("{p}.axes.azimuth"), azimuth, errs);
                    RecoilAxes::SingleGun { azimuth }
                }
            };
            // The pulse peak s_r·π·h_g·m_g·v_g/(2·T_r·I) must not overflow (a tiny width with
            // a huge severity would); checked against the smaller of I_x, I_y.
            let inertia = vehicle.ix.min(vehicle.iy);
            let peak = r.severity * std::f64::consts::PI * vehicle.h_g * vehicle.m_g * vehicle.v_g
                / (2.0 * r.width * inertia);
            if r.width > 0.0 && r.severity >= 0.0 && inertia > 0.0 && !peak.is_finite() {
                errs.push(ScenarioError::value(
                    format!("{p}.width"),
                    num(r.width),
                    format!(
                        "large enough that the pulse peak severity·pi·h_g·m_g·v_g/(2·width·I) stays finite (it is {})",
                        num(peak)
                    ),
                ));
            }
            recoil.push(Recoil {
                t0: r.t0,
                width: r.width,
                severity: r.severity,
                axes,
                translational: r.translational,
            });
        }
        let mut injections = Vec::new();
        for (i, j) in d.injection.iter().enumerate() {
            let p = format!("disturbances.injection[{i}]");
            let start_ok = self.in_run(format!("{p}.t_start"), j.t_start, errs);
            let t_end = j.t_end.unwrap_or(f64::INFINITY);
            if start_ok && (t_end.is_nan() || t_end <= j.t_start) {
                errs.push(ScenarioError::value(
                    format!("{p}.t_end"),
                    num(t_end),
                    format!(
                        "> t_start = {} s, or absent for \"until the end\"",
                        num(j.t_start)
                    ),
                ));
            }
            for k in 0..3 {
                finite(format!("{p}.force[{k}]"), j.force[k], errs);
                finite(format!("{p}.torque[{k}]"), j.torque[k], errs);
            }
            injections.push(Injection {
                t_start: j.t_start,
                t_end,
                force: j.force,
                torque: j.torque,
            });
        }
        let e = &self.events;
        if !(e.payload_initial.is_finite() && e.payload_initial >= 0.0) {
            errs.push(ScenarioError::value(
                "events.payload_initial",
                num(e.payload_initial),
                "finite and >= 0 kg",
            ));
        }
        if let Some(h) = e.fire_hold {
            if !(h.is_finite() && h >= 0.0) {
                errs.push(ScenarioError::value(
                    "events.fire_hold",
                    num(h),
                    "finite and >= 0 s, or absent for no hold",
                ));
            }
        }
        let mut payload = Vec::new();
        for (i, ev) in e.payload.iter().enumerate() {
            let p = format!("events.payload[{i}]");
            if self.in_run(format!("{p}.t"), ev.t, errs) && i > 0 && self.within(e.payload[i - 1].t)
            {
                let prev = &e.payload[i - 1];
                if ev.t <= prev.t {
                    errs.push(ScenarioError::value(
                        format!("{p}.t"),
                        num(ev.t),
                        format!(
                            "> events.payload[{}].t = {} s: events must be sorted by time",
                            i - 1,
                            num(prev.t)
                        ),
                    ));
                } else if self.dt.is_finite()
                    && self.dt > 0.0
                    && crate::disturbance::event_step(ev.t, self.dt)
                        == crate::disturbance::event_step(prev.t, self.dt)
                {
                    errs.push(ScenarioError::value(
                        format!("{p}.t"),
                        num(ev.t),
                        format!(
                            "on a later step than events.payload[{}].t = {} s: both take effect at the same step of dt = {} s",
                            i - 1,
                            num(prev.t),
                            num(self.dt)
                        ),
                    ));
                }
            }
            if !(ev.mass.is_finite() && ev.mass >= 0.0) {
                errs.push(ScenarioError::value(
                    format!("{p}.mass"),
                    num(ev.mass),
                    "finite and >= 0 kg",
                ));
            }
            payload.push(PayloadEvent {
                t: ev.t,
                mass: ev.mass,
            });
        }
        Disturbances {
            sinusoid,
            recoil,
            payload,
            payload_initial: e.payload_initial,
            injections,
            fire_hold: e.fire_hold,
            custom: Default::default(),
        }
    }

    fn check_references(&self, errs: &mut Vec<ScenarioError>) -> References {
        let r = &self.references;
        let z = signal(
            "references.z",
            r.z.as_ref().unwrap_or(&SignalSpec::ZERO),
            errs,
        );
        let psi = signal(
            "references.psi",
            r.psi.as_ref().unwrap_or(&SignalSpec::ZERO),
            errs,
        );
        let trajectory = r.trajectory.as_ref().and_then(|t| {
            let given = [
                ("z", r.z.is_some()),
                ("phi", r.phi.is_some()),
                ("theta", r.theta.is_some()),
                ("psi", r.psi.is_some()),
                ("position", r.position.is_some()),
            ];
            for (name, _) in given.iter().filter(|g| g.1) {
                errs.push(ScenarioError::new(
                    format!("references.{name}"),
                    format!(
                        "references.{name} must be absent when references.trajectory is set (the trajectory supplies x_d, y_d, z_d and psi_d, the position loop phi_d and theta_d)"
                    ),
                ));
            }
            super::trajectory::resolve(t, self.duration, errs)
        });
        let position = r.position.as_ref().map(|p| {
            for (name, given) in [("phi", &r.phi), ("theta", &r.theta)] {
                if given.is_some() {
                    errs.push(ScenarioError::new(
                        format!("references.{name}"),
                        format!(
                            "references.{name} must be absent when references.position is set (the position loop supplies it)"
                        ),
                    ));
                }
            }
            [signal("references.position.x", &p.x, errs), signal("references.position.y", &p.y, errs)]
        });
        let phi = signal(
            "references.phi",
            r.phi.as_ref().unwrap_or(&SignalSpec::ZERO),
            errs,
        );
        let theta = signal(
            "references.theta",
            r.theta.as_ref().unwrap_or(&SignalSpec::ZERO),
            errs,
        );
        References {
            z,
            phi,
            theta,
            psi,
            position,
            trajectory,
        }
    }

    fn check_controller(&self, errs: &mut Vec<ScenarioError>) -> ControllerConfig {
        let c = &self.controller;
        let model = self.controller_model();
        let model_base = match c.model.set {
            Some(set) => VehicleParams::from_set(set),
            None => self.true_vehicle(),
        };
        // The model inherits the true vehicle: report only problems with what the model
        // itself sets (the rest are already reported under `vehicle.`).
        let mut model_errs = Vec::new();
        check_vehicle("controller.model", &model, &model_base, &mut model_errs);
        let model_ok = model_errs.is_empty() && errs.iter().all(|e| !e.key.starts_with("vehicle."));
        let own = c.model.given();
        errs.extend(model_errs.into_iter().filter(|e| {
            c.model.set.is_some() || own.iter().any(|f| e.key == format!("controller.model.{f}"))
        }));
        for (key, kind, given) in [
            ("pid", ControllerKind::Pid, c.pid.given()),
            ("se3", ControllerKind::Se3, c.se3.given()),
        ] {
            if c.kind != kind {
                for f in given {
                    errs.push(ScenarioError::new(
                        format!("controller.{key}.{f}"),
                        format!(
                            "controller.{key}.{f} is only valid for controller.kind = \"{key}\" (this scenario has controller.kind = \"{}\"; remove it)",
                            c.kind.name()
                        ),
                    ));
                }
            }
        }
        if matches!(c.kind, ControllerKind::Pid | ControllerKind::Se3) {
            let kind = c.kind.name();
            let mut only = |key: String| {
                errs.push(ScenarioError::new(
                    format!("controller.{key}"),
                    format!(
                        "controller.{key} is not used by controller.kind = \"{kind}\" (its gains are in [controller.{kind}]; remove it)"
                    ),
                ))
            };
            for key in pmabc_scalars_given(c) {
                only(key.to_owned());
            }
            for (table, given) in [
                ("switches", c.switches.given()),
                ("roll", c.roll.given()),
                ("pitch", c.pitch.given()),
                ("yaw", c.yaw.given()),
                ("altitude", c.altitude.given()),
                ("position", c.position.given()),
            ] {
                for f in given {
                    only(format!("{table}.{f}"));
                }
            }
        }
        // The baselines' thrust-to-attitude inversions (and SE(3)'s rotation matrix) assume the
        // physical thrust direction R·e3: with the paper's ÿ sign they push y the wrong way
        // (SE(3) on S2: fly_away at 5.97 s, audit of 15 December).
        let baseline = match c.kind {
            ControllerKind::Pid => Some("pid"),
            ControllerKind::Se3 => Some("se3"),
            _ => None,
        };
        if let Some(kind) = baseline {
            if self.plant_y_accel() != YAccelSign::Standard {
                errs.push(ScenarioError::new(
                    "plant.y_accel",
                    format!(
                        "plant.y_accel = \"paper\" is not supported with controller.kind = \"{kind}\" \
                         (its thrust-to-attitude inversion assumes the physical thrust direction R·e3, erratum E1)"
                    ),
                ));
            }
        }
        match c.kind {
            ControllerKind::Pid => {
                let s = self.pid_settings();
                let fallback = PidSettings::with_model(model);
                check_baseline(&s, &fallback, PidSettings::validate, "pid.", model_ok, errs);
                ControllerConfig::Pid(s)
            }
            ControllerKind::Se3 => {
                let s = self.se3_settings();
                let fallback = Se3Settings {
                    y_accel: s.y_accel,
                    ..Se3Settings::with_model(model)
                };
                check_baseline(&s, &fallback, Se3Settings::validate, "se3.", model_ok, errs);
                ControllerConfig::Se3(s)
            }
            ControllerKind::Pmabc => {
                let s = self.pmabc_settings();
                let fallback = PmabcSettings::preset(self.preset(), model);
                check_settings(&s, &fallback, model_ok, errs);
                ControllerConfig::Pmabc(s)
            }
            ControllerKind::Backstepping => {
                let only = |key: &str, errs: &mut Vec<ScenarioError>| {
                    errs.push(ScenarioError::new(
                        format!("controller.{key}"),
                        format!(
                            "controller.{key} is only valid for controller.kind = \"pmabc\" (backstepping does not adapt; remove it)"
                        ),
                    ))
                };
                for key in pmabc_scalars_given(c) {
                    only(key, errs);
                }
                for f in c.switches.given() {
                    only(&format!("switches.{f}"), errs);
                }
                for (ch, g) in [("roll", &c.roll), ("pitch", &c.pitch), ("yaw", &c.yaw)] {
                    for f in g.given() {
                        if f != "c1" && f != "c2" {
                            only(&format!("{ch}.{f}"), errs);
                        }
                    }
                }
                for f in c.altitude.given() {
                    if f != "c_z1" && f != "c_z2" {
                        only(&format!("altitude.{f}"), errs);
                    }
                }
                if self.plant.omega_phi_def != OmegaPhiDef::NetSpinPlusZ {
                    errs.push(ScenarioError::new(
                        "plant.omega_phi_def",
                        "plant.omega_phi_def = \"bouabdallah\" is not supported with controller.kind = \"backstepping\" \
                         (that law always uses \"net_spin_plus_z\"; the controller must match the plant, spec §1.5 gap 3)",
                    ));
                }
                let b = self.backstepping_settings();
                // Backstepping is PMABC with frozen adaptation: validate its gains the same way.
                let mut s = PmabcSettings::preset(Preset::Abc, b.model);
                s.roll = b.roll;
                s.pitch = b.pitch;
                s.yaw = b.yaw;
                s.altitude = b.altitude;
                s.position = b.position;
                let fallback = PmabcSettings::preset(Preset::Abc, b.model);
                check_settings(&s, &fallback, model_ok, errs);
                ControllerConfig::Backstepping(b)
            }
        }
    }
}

/// `plant.actuator`: τ_m,ᵢ finite and > 0 (and ≥ dt under RK4: RK4 is stable on the lag only
/// for dt/τ_m < 2.78, and one step per time constant is the least that resolves it), ηᵢ in
/// (0, 1]. Four equal bad values (the scalar form `tau_m = 0`) are reported once.
fn check_actuator(
    a: &pmabc_core::model::ActuatorModel,
    dt: f64,
    rk4: bool,
    errs: &mut Vec<ScenarioError>,
) {
    use pmabc_core::model::ActuatorModel;
    let (tau, eta) = match a {
        ActuatorModel::Ideal => return,
        ActuatorModel::RotorLimited { efficiency, .. } => (None, efficiency),
        ActuatorModel::RotorDynamics {
            tau_m, efficiency, ..
        } => (Some(tau_m), efficiency),
    };
    let dt_ok = dt.is_finite() && dt > 0.0;
    let mut check = |name: &str, v: &[f64; 4], ok: &dyn Fn(f64) -> bool, allowed: String| {
        let bad: Vec<usize> = (0..4).filter(|i| !ok(v[*i])).collect();
        if bad.len() == 4 && v.iter().all(|x| x.to_bits() == v[0].to_bits()) {
            errs.push(ScenarioError::value(
                format!("plant.actuator.{name}"),
                num(v[0]),
                &allowed,
            ));
        } else {
            for i in bad {
                errs.push(ScenarioError::value(
                    format!("plant.actuator.{name}[{i}]"),
                    num(v[i]),
                    &allowed,
                ));
            }
        }
    };
    if let Some(tau) = tau {
        if rk4 && dt_ok {
            check(
                "tau_m",
                tau,
                &|t| t.is_finite() && t >= dt,
                format!("finite and >= dt = {} s with the rk4 integrator", num(dt)),
            );
        } else {
            check(
                "tau_m",
                tau,
                &|t| t.is_finite() && t > 0.0,
                "finite and > 0 s".to_string(),
            );
        }
    }
    check(
        "efficiency",
        eta,
        &|e| e.is_finite() && e > 0.0 && e <= 1.0,
        "in (0, 1]".to_string(),
    );
}

fn finite(key: String, v: f64, errs: &mut Vec<ScenarioError>) -> bool {
    let ok = v.is_finite();
    if !ok {
        errs.push(ScenarioError::value(key, num(v), "finite"));
    }
    ok
}

/// Validate controller settings with `PmabcSettings::validate`, reporting every bad field:
/// after each error the field (or, when `fallback` has no such field, for example a switch of
/// another kind, its parent) is reset to its value in `fallback` and validation runs again.
/// A `model` error is reported only when `report_model` (else it is the vehicle's own error,
/// reported under `vehicle.`).
fn check_settings(
    s: &PmabcSettings,
    fallback: &PmabcSettings,
    report_model: bool,
    errs: &mut Vec<ScenarioError>,
) {
    let mut s = *s;
    let mut seen: Vec<&'static str> = Vec::new();
    let Ok(from) = toml::Value::try_from(fallback) else {
        return;
    };
    while let Err(e) = s.validate() {
        if seen.contains(&e.field) || seen.len() > 64 {
            break;
        }
        seen.push(e.field);
        if e.field == "model" {
            if report_model {
                errs.push(settings_error(e));
            }
            // Any valid model lets the other fields be checked.
            s.model = VehicleParams::table1();
            continue;
        }
        errs.push(settings_error(e));
        let Ok(mut v) = toml::Value::try_from(s) else {
            break;
        };
        if !reset_path(&mut v, &from, e.field) {
            break;
        }
        match v.try_into() {
            Ok(next) => s = next,
            Err(_) => break,
        }
    }
}

/// Validate a baseline's settings (`PidSettings`, `Se3Settings`) and report every bad field,
/// like [`check_settings`]: after each error the field is reset to `fallback`'s value and
/// validation runs again. The settings' error paths start with `prefix` (`"pid."`), which
/// is the key below `controller.` in the file.
fn check_baseline<S>(
    s: &S,
    fallback: &S,
    validate: fn(&S) -> Result<(), SettingsError>,
    prefix: &str,
    report_model: bool,
    errs: &mut Vec<ScenarioError>,
) where
    S: Copy + serde::Serialize + serde::de::DeserializeOwned,
{
    let mut s = *s;
    let mut seen: Vec<&'static str> = Vec::new();
    let Ok(from) = toml::Value::try_from(fallback) else {
        return;
    };
    while let Err(e) = validate(&s) {
        if seen.contains(&e.field) || seen.len() > 64 {
            break;
        }
        seen.push(e.field);
        if e.field != "model" || report_model {
            errs.push(settings_error(e));
        }
        let path = e.field.strip_prefix(prefix).unwrap_or(e.field);
        let Ok(mut v) = toml::Value::try_from(s) else {
            break;
        };
        if !reset_path(&mut v, &from, path) {
            break;
        }
        match v.try_into() {
            Ok(next) => s = next,
            Err(_) => break,
        }
    }
}

/// Replace the value at a dotted key path (`roll.gamma[1]`, `switches.set.beta1`) in `v` by
/// the one at the same path in `from`, or the deepest parent path that `from` has.
fn reset_path(v: &mut toml::Value, from: &toml::Value, path: &str) -> bool {
    let mut segs: Vec<String> = Vec::new();
    for part in path.split('.') {
        let (name, rest) = part.split_once('[').unwrap_or((part, ""));
        segs.push(name.to_owned());
        for i in rest.split(['[', ']']).filter(|x| !x.is_empty()) {
            segs.push(format!("[{i}]"));
        }
    }
    fn get<'a>(v: &'a toml::Value, s: &str) -> Option<&'a toml::Value> {
        match s.strip_prefix('[').and_then(|i| i.parse::<usize>().ok()) {
            Some(i) => v.as_array()?.get(i),
            None => v.get(s),
        }
    }
    fn get_mut<'a>(v: &'a mut toml::Value, s: &str) -> Option<&'a mut toml::Value> {
        match s.strip_prefix('[').and_then(|i| i.parse::<usize>().ok()) {
            Some(i) => v.as_array_mut()?.get_mut(i),
            None => v.get_mut(s),
        }
    }
    for n in (1..=segs.len()).rev() {
        let good = segs[..n].iter().try_fold(from, |node, s| get(node, s));
        let slot = segs[..n]
            .iter()
            .try_fold(&mut *v, |node, s| get_mut(node, s));
        if let (Some(good), Some(slot)) = (good, slot) {
            *slot = good.clone();
            return true;
        }
    }
    false
}

fn settings_error(e: SettingsError) -> ScenarioError {
    let key = format!("controller.{}", e.field);
    if e.value.is_nan() {
        let message = format!("{key}: {}", e.allowed);
        ScenarioError::new(key, message)
    } else {
        ScenarioError::value(key, num(e.value), e.allowed)
    }
}

fn signal(key: &str, s: &SignalSpec, errs: &mut Vec<ScenarioError>) -> Signal {
    match s {
        SignalSpec::Constant { value } => {
            if finite(format!("{key}.value"), *value, errs) && value.abs() > REFERENCE_MAX {
                errs.push(ScenarioError::value(
                    format!("{key}.value"),
                    num(*value),
                    format!("within ±{REFERENCE_MAX:e}, the controller's input range"),
                ));
            }
            Signal::Constant(*value)
        }
        SignalSpec::Sine {
            amplitude,
            omega,
            phase,
            offset,
        } => {
            for (f, v) in [
                ("amplitude", amplitude),
                ("omega", omega),
                ("phase", phase),
                ("offset", offset),
            ] {
                finite(format!("{key}.{f}"), *v, errs);
            }
            // The value offset ± amplitude and the derivatives amplitude·omega,
            // amplitude·omega² reach the controller: all within its input range.
            let all = [amplitude, omega, phase, offset]
                .iter()
                .all(|v| v.is_finite());
            let (a, w) = (amplitude.abs(), omega.abs());
            if all && offset.abs() + a > REFERENCE_MAX {
                errs.push(ScenarioError::value(
                    format!("{key}.amplitude"),
                    num(*amplitude),
                    format!(
                        "such that |offset| + |amplitude| <= {REFERENCE_MAX:e}, the controller's input range (offset = {})",
                        num(*offset)
                    ),
                ));
            } else if all && (a * w > REFERENCE_MAX || a * w * w > REFERENCE_MAX) {
                errs.push(ScenarioError::value(
                    format!("{key}.omega"),
                    num(*omega),
                    format!(
                        "such that the derivatives amplitude·omega = {} and amplitude·omega² = {} are <= {REFERENCE_MAX:e}, the controller's input range",
                        num(a * w),
                        num(a * w * w)
                    ),
                ));
            }
            Signal::Sine {
                amplitude: *amplitude,
                omega: *omega,
                phase: *phase,
                offset: *offset,
            }
        }
        SignalSpec::Quintic { steps } => {
            if steps.is_empty() {
                errs.push(ScenarioError::new(
                    format!("{key}.steps"),
                    format!("{key}.steps = [] is not allowed (must have at least one step)"),
                ));
            }
            let mut out = Vec::new();
            for (i, q) in steps.iter().enumerate() {
                let p = format!("{key}.steps[{i}]");
                let ok = finite(format!("{p}.from"), q.from, errs)
                    & finite(format!("{p}.to"), q.to, errs)
                    & finite(format!("{p}.t0"), q.t0, errs);
                let dur_ok = q.duration.is_finite() && q.duration > 0.0;
                if !dur_ok {
                    errs.push(ScenarioError::value(
                        format!("{p}.duration"),
                        num(q.duration),
                        "finite and > 0 s",
                    ));
                }
                if ok {
                    for (f, v) in [("from", q.from), ("to", q.to)] {
                        if v.abs() > REFERENCE_MAX {
                            errs.push(ScenarioError::value(
                                format!("{p}.{f}"),
                                num(v),
                                format!("within ±{REFERENCE_MAX:e}, the controller's input range"),
                            ));
                        }
                    }
                }
                if ok && dur_ok {
                    // Peak |ṙ| = 1.875·|Δ|/T and |r̈| = (10/√3)·|Δ|/T² (spec §4.6's quintic).
                    let delta = (q.to - q.from).abs();
                    let rate = delta * 1.875 / q.duration;
                    let accel = delta * (10.0 / 3f64.sqrt()) / q.duration / q.duration;
                    if rate > REFERENCE_MAX || accel > REFERENCE_MAX || !accel.is_finite() {
                        errs.push(ScenarioError::value(
                            format!("{p}.duration"),
                            num(q.duration),
                            format!(
                                "long enough that the peak rate 1.875·|to - from|/duration = {} and acceleration 5.77·|to - from|/duration² = {} are <= {REFERENCE_MAX:e}, the controller's input range",
                                num(rate),
                                num(accel)
                            ),
                        ));
                    }
                }
                if i > 0 && ok && dur_ok {
                    let prev = &steps[i - 1];
                    let end = prev.t0 + prev.duration;
                    if q.t0 < end {
                        errs.push(ScenarioError::value(
                            format!("{p}.t0"),
                            num(q.t0),
                            format!(
                                ">= {} s, the end of steps[{}]: moves may not overlap",
                                num(end),
                                i - 1
                            ),
                        ));
                    }
                    if q.from != prev.to {
                        errs.push(ScenarioError::value(
                            format!("{p}.from"),
                            num(q.from),
                            format!(
                                "equal to steps[{}].to = {}, else the reference jumps",
                                i - 1,
                                num(prev.to)
                            ),
                        ));
                    }
                }
                out.push(QuinticStep {
                    from: q.from,
                    to: q.to,
                    t0: q.t0,
                    duration: q.duration,
                });
            }
            Signal::Quintic(out)
        }
    }
}

/// Read or write one `VehicleParams` field by name.
fn vehicle_field<'a>(p: &'a mut VehicleParams, name: &str) -> Option<&'a mut f64> {
    Some(match name {
        "ix" => &mut p.ix,
        "iy" => &mut p.iy,
        "iz" => &mut p.iz,
        "m_o" => &mut p.m_o,
        "k" => &mut p.k,
        "b" => &mut p.b,
        "i_m" => &mut p.i_m,
        "l" => &mut p.l,
        "omega_min" => &mut p.omega_min,
        "omega_max" => &mut p.omega_max,
        "g" => &mut p.g,
        "h_g" => &mut p.h_g,
        "m_b" => &mut p.m_b,
        "m_g" => &mut p.m_g,
        "v_g" => &mut p.v_g,
        _ => return None,
    })
}

/// Validate a vehicle with `VehicleParams::validate`, reporting every bad field: after each
/// error the field is reset to its value in `fallback` and validation runs again.
fn check_vehicle(
    prefix: &str,
    p: &VehicleParams,
    fallback: &VehicleParams,
    errs: &mut Vec<ScenarioError>,
) {
    let mut p = *p;
    let mut fallback = *fallback;
    let mut seen: Vec<&'static str> = Vec::new();
    while let Err(e) = p.validate() {
        if seen.contains(&e.field) {
            break;
        }
        seen.push(e.field);
        errs.push(ScenarioError::value(
            format!("{prefix}.{}", e.field),
            num(e.value),
            e.allowed,
        ));
        let good = vehicle_field(&mut fallback, e.field).map(|v| *v);
        match (vehicle_field(&mut p, e.field), good) {
            (Some(slot), Some(v)) => *slot = v,
            _ => break,
        }
    }
}

/// The PMABC-only scalar keys of `[controller]` that a file gives (`preset`, `prior_scale`,
/// `m_p_max`, `q_def`): the laws without adaptation reject each one.
fn pmabc_scalars_given(c: &ControllerSpec) -> impl Iterator<Item = &'static str> {
    [
        ("preset", c.preset.is_some()),
        ("prior_scale", c.prior_scale.is_some()),
        ("m_p_max", c.m_p_max.is_some()),
        ("q_def", c.q_def.is_some()),
    ]
    .into_iter()
    .filter_map(|(k, given)| given.then_some(k))
}
