//! Was it the step? A stopped fixed-step run flown again at a quarter of its step.
//!
//! A run that stops (a rate over its limit, a non-finite state, …) either stopped because the
//! closed loop's solution does, or because classical RK4 at the run's `dt` does not follow
//! that solution. The second happens in practice: a mode whose eigenvalue λ has |λ|·dt beyond
//! RK4's stability region (2√2 ≈ 2.83 on the imaginary axis) grows by a factor |R(λ·dt)| > 1
//! per step, whatever the continuous system does. In PMABC the (z_r, β̃ⱼ) adaptation loop of a
//! channel oscillates at ω ≈ |Yⱼ|·√(γⱼ/β₁) (β₁ż_r = −Yⱼβ̃ⱼ + …, β̃̇ⱼ = γⱼYⱼz_r), and its
//! regressor Y₃ = Ω_Φ·θ̇ reaches ≈ 1400 rad/s × 5 rad/s when S1 starts 0.1 rad off its
//! reference. At dt = 1e-4 s that flight stops after 0.9 ms with |φ̇| ≈ 1e6 rad/s, while at
//! 5e-5, 2e-5 and 1e-5 s it flies with max |φ̇| = 5.37, 5.40 and 5.41 rad/s (converging). In a
//! Monte Carlo campaign such a stop would be counted as the controller's failure.
//!
//! [`check_step`] tells the two apart the way a numerical analyst would: it flies the same
//! configuration at dt/[`DIVISOR`] from the start to a little past the stop, without
//! observers, and compares ([`StepVerdict`]). The cost is paid only by stopped runs: about
//! `DIVISOR` times the flown part.

use crate::config::{IntegratorConfig, SimConfig};
use crate::runner::{run, ExitStatus};
use crate::scenario::MAX_STEPS;
use serde_json::json;

/// The check's step is `dt / DIVISOR`. Four: a mode with |λ|·dt up to 4 × 2.83 ≈ 11 is
/// inside RK4's stability region at dt/4, and RK4's global error, O(dt⁴), falls 256-fold, so
/// a stop the step resolved happens again at the same time; while the re-run costs only four
/// times the flown part.
pub const DIVISOR: f64 = 4.0;

/// How far past the stop the check flies: `max(MARGIN_STEPS·dt, MARGIN_FRACTION·t,
/// MARGIN_PERIODS·loop_delay)` \[s\], clipped at the run's duration. Twenty steps: an RK4 instability at dt grows by orders of
/// magnitude within a few steps (the S1 case above: from 0.1 rad to 1e6 rad/s in 9 steps),
/// so a run that survives twenty of the run's steps past it at dt/4 has left it behind.
pub const MARGIN_STEPS: f64 = 20.0;

/// See [`MARGIN_STEPS`]: 5 % of the time of the stop, for stops late in a run, where a
/// divergence of the solution itself may take longer to show; it adds 5 % to the check's
/// cost.
pub const MARGIN_FRACTION: f64 = 0.05;

/// See [`MARGIN_STEPS`]: three of the feedback loop's longest sampling delay
/// ([`loop_delay`]: a sensor or controller clock's period times one plus its latency). In a
/// sampled loop what the controller sees changes only once per period, so the loop's own
/// divergence unfolds over periods, not steps, and a flight at dt/4 that survives a few
/// steps past the stop has not yet shown anything. (Measured: S1 with a 1 kHz sample-and-hold
/// controller and the rates on a 250 Hz clock stops at 18.3 ms at dt = 1e-4 s and at 20.5 ms
/// at dt/4, 0.55 of a 4 ms period later, and at 25.0 and 25.2 ms at dt/16 and dt/64, so the
/// loop diverges at every step; twenty steps, 2 ms past the stop, would have called it
/// `step_size`.) Without sensors it is 0.
pub const MARGIN_PERIODS: f64 = 3.0;

/// The longest sampling delay in the feedback loop \[s\]: over the sensors' clocks (the
/// controller's `rate_hz`, the sensors' `sample_hz`, the groups' own clocks, or every step
/// when there is none) the clock's period times 1 + its latency in samples; 0 without
/// sensors.
pub fn loop_delay(cfg: &SimConfig) -> f64 {
    let Some(s) = cfg.sensors.as_ref() else {
        return 0.0;
    };
    let period = |rate: Option<f64>| rate.map_or(cfg.dt, |r| 1.0 / r);
    let mut d = period(s.rate_hz.or(s.sample_hz)) * (1 + s.latency) as f64;
    for c in s.clocks.iter().flatten() {
        d = d.max((1 + c.latency) as f64 / c.sample_hz);
    }
    d
}

/// Two stops count as the same time when they differ by at most
/// `max(SAME_TIME_STEPS·dt, SAME_TIME_FRACTION·t)`: the run detects a stop on its own step grid
/// (to within one dt), and a stop of the continuous solution moves with the step by RK4's
/// error, far less than a step.
pub const SAME_TIME_STEPS: f64 = 2.0;

/// See [`SAME_TIME_STEPS`]: 1 % of the time of the stop.
pub const SAME_TIME_FRACTION: f64 = 0.01;

/// What flying at dt/[`DIVISOR`] showed about a stopped run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepVerdict {
    /// At dt/4 the flight passes the stop (by the margin, or to the run's end) without
    /// stopping: the stop came from the step size, not from the closed loop. Fly it at a
    /// smaller `dt`.
    StepSize,
    /// At dt/4 the flight stops the same way at the same time: the step resolved the
    /// closed loop's solution, and the stop is that solution's. The time is then resolved to
    /// about the two flights' difference only where RK4 has its order; on a law with sign
    /// terms (the DI term's oracle sgn(β̃)) it converges at first order and erratically, so
    /// the agreement bounds less (docs/scenarios.md, "Was it the step?": S1 at 250 Hz under
    /// `corrected` is `converged` at 3.125e-6 s at 38.5 ms, 1.2 ms from its limit).
    Converged,
    /// At dt/4 the flight stops otherwise (another kind, or another time): the solution is
    /// sensitive to the step (chattering sign terms) or the step is still too large; neither
    /// is shown. (Measured, docs/scenarios.md: S1 under `corrected` with a 250 Hz
    /// sample-and-hold controller stops at 45.1 ms at 1e-4 s and 44.4 ms at dt/4, and the
    /// stop converges, to 37.3 ms, only below 4e-7 s: the DI term's chattering, latched at
    /// each sample and amplified by the diverging loop; the sample clocks are the same at
    /// every step.)
    Inconclusive,
    /// Not flown: the sensors draw their noise or count their latency per integration step
    /// (neither `sensors.rate_hz` nor `sensors.sample_hz`;
    /// [`crate::sensors::SensorConfig::depends_on_step`]), so at dt/4 the flight would be
    /// another system (another noise realisation, four times the noise bandwidth, a quarter
    /// of the delay), and its outcome says nothing about this one's step. With either rate
    /// set, samples fall at the same times at every step and the check flies. The same holds for Dryden turbulence (`disturbances.wind.dryden`)
    /// without its clock: it is then drawn once per integration step ([`crate::wind`],
    /// "Discretisation"), so at dt/4 the same seed gives another gust history; with
    /// `disturbances.wind.dryden.rate_hz` the gusts are the same at every step and the check
    /// flies.
    NotComparable,
    /// Not flown: at dt/4 the check's flight (to a little past the stop) would take more than
    /// the scenario limit of [`MAX_STEPS`] steps, which bounds every flight pmabc makes (a stop
    /// late in a long run at a coarse step). Nothing is shown about the step; fly the run at a
    /// smaller `dt`, or a shorter part of it, to see.
    TooLong,
}

impl StepVerdict {
    /// `step_size`, `converged`, `inconclusive`, `not_comparable` or `too_long` (the runs.csv
    /// and summary.json spelling).
    pub fn name(self) -> &'static str {
        match self {
            StepVerdict::StepSize => "step_size",
            StepVerdict::Converged => "converged",
            StepVerdict::Inconclusive => "inconclusive",
            StepVerdict::NotComparable => "not_comparable",
            StepVerdict::TooLong => "too_long",
        }
    }
}

/// The check of one stopped run.
#[derive(Clone, Debug, PartialEq)]
pub struct StepCheck {
    /// The run's step \[s\].
    pub dt_run: f64,
    /// The time the check flew to \[s\] (0 when it was not comparable; for
    /// [`StepVerdict::TooLong`] the time it would have flown to).
    pub horizon: f64,
    /// How the check's flight ended (`None` when it was not flown:
    /// [`StepVerdict::NotComparable`], [`StepVerdict::TooLong`]).
    pub status: Option<ExitStatus>,
    /// What that shows.
    pub verdict: StepVerdict,
}

impl StepCheck {
    /// The check's step, dt/[`DIVISOR`] \[s\].
    pub fn dt(&self) -> f64 {
        self.dt_run / DIVISOR
    }

    /// The check as JSON (`summary.json`'s `status.step_check`).
    pub fn to_json(&self) -> serde_json::Value {
        json!({
            "verdict": self.verdict.name(),
            "dt": self.dt(),
            "horizon": self.horizon,
            "status": self.status.as_ref().map(ExitStatus::kind),
            "message": self.status.as_ref().map_or_else(|| self.note(), ExitStatus::to_string),
        })
    }

    /// One sentence for a person: what the check did and what it shows.
    pub fn note(&self) -> String {
        let (dt, h) = (self.dt(), self.horizon);
        let status = self
            .status
            .as_ref()
            .map_or_else(String::new, ExitStatus::to_string);
        match self.verdict {
            StepVerdict::StepSize => format!(
                "at dt/{DIVISOR} = {dt:e} s the same flight passes t = {h:.4} s without stopping: \
                 the stop comes from the step size (a mode too fast for RK4 at dt = {:e} s), \
                 not from the closed loop; fly it with a smaller dt (e.g. --dt {dt:e})",
                self.dt_run
            ),
            StepVerdict::Converged => format!(
                "at dt/{DIVISOR} = {dt:e} s the same flight stops the same way ({status}): the stop is \
                 the closed loop's, not the step's"
            ),
            StepVerdict::Inconclusive => format!(
                "at dt/{DIVISOR} = {dt:e} s the same flight ends otherwise ({status}): the outcome \
                 depends on the step; compare at a smaller dt"
            ),
            StepVerdict::NotComparable => format!(
                "not checked at dt/{DIVISOR}: the sensors draw noise or count latency per \
                 integration step (no sensors.rate_hz or sensors.sample_hz, nor the noisy group's own \
                 sample_hz), or Dryden turbulence is drawn per step \
                 (no disturbances.wind.dryden.rate_hz), so a flight at another step is another \
                 system (another noise or gust realisation); set those rates to make the check \
                 possible"
            ),
            StepVerdict::TooLong => format!(
                "not checked at dt/{DIVISOR} = {dt:e} s: flying to t = {h:.4} s would take \
                 {:e} steps, beyond the limit of {MAX_STEPS:e} steps of any flight",
                (h / dt).ceil()
            ),
        }
    }
}

/// Fly a stopped fixed-step run again at dt/[`DIVISOR`] and say whether its stop was the
/// step's (module docs). `None` for a completed run, for the adaptive integrator (its step
/// is already error-controlled) and for settings the law rejects.
///
/// ```
/// use pmabc_sim::runner::ExitStatus;
/// use pmabc_sim::scenario::builtin;
/// use pmabc_sim::step_check::check_step;
/// let cfg = builtin("S1").unwrap().scenario().resolve().unwrap();
/// assert!(check_step(&cfg, &ExitStatus::Ok).is_none()); // nothing to check
/// ```
pub fn check_step(cfg: &SimConfig, status: &ExitStatus) -> Option<StepCheck> {
    let t_stop = status.time()?;
    if !matches!(cfg.integrator, IntegratorConfig::Rk4) {
        return None;
    }
    // Dryden turbulence without a clock advances once per step, so another step is another
    // gust history; with `rate_hz` it ticks at the same times at every step.
    let per_step_wind = cfg
        .wind
        .as_ref()
        .is_some_and(|w| w.dryden.is_some_and(|d| d.rate_hz.is_none()));
    let per_step_sensors = cfg.sensors.as_ref().is_some_and(|s| s.depends_on_step());
    if per_step_sensors || per_step_wind {
        return Some(StepCheck {
            dt_run: cfg.dt,
            horizon: 0.0,
            status: None,
            verdict: StepVerdict::NotComparable,
        });
    }
    let margin = (MARGIN_STEPS * cfg.dt)
        .max(MARGIN_FRACTION * t_stop)
        .max(MARGIN_PERIODS * loop_delay(cfg));
    let horizon = (t_stop + margin).min(cfg.duration);
    let mut c = cfg.clone();
    c.dt = cfg.dt / DIVISOR;
    c.duration = horizon;
    // The check is a flight like any other: held to the scenario's step limit (it is about
    // DIVISOR times the flown part, which the limit allowed, so only a stop late in a long
    // run reaches this).
    if horizon / c.dt > MAX_STEPS {
        return Some(StepCheck {
            dt_run: cfg.dt,
            horizon,
            status: None,
            verdict: StepVerdict::TooLong,
        });
    }
    let r = run(&c, &mut []).ok()?;
    let same_time = (SAME_TIME_STEPS * cfg.dt).max(SAME_TIME_FRACTION * t_stop);
    let verdict = match r.status.time() {
        None => StepVerdict::StepSize,
        Some(t) if r.status.kind() == status.kind() && (t - t_stop).abs() <= same_time => {
            StepVerdict::Converged
        }
        Some(_) => StepVerdict::Inconclusive,
    };
    Some(StepCheck {
        dt_run: cfg.dt,
        horizon,
        status: Some(r.status),
        verdict,
    })
}
