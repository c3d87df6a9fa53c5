//! Sensors: what the controller measures instead of the true state (issue 8).
//!
//! For each group of fed-back states — position (x, y, z), velocity (ẋ, ẏ, ż), attitude
//! (φ, θ, ψ) and rates (φ̇, θ̇, ψ̇) — the measurement is
//!
//! `y_k = x(t_k) + b_k + σ n_k`, with the bias random walk `b_{k+1} = b_k + σ_b √Δt_s · n'_k`
//! (so Var b(t) = σ_b² t about b₀) started at the configured initial bias b₀, and n, n' ~ N(0, 1)
//! independent, from a ChaCha8 stream seeded with [`stream_seed`]`(seed, SENSOR_STREAM)`
//! (separate from the wind's). Δt_s is the sample period: the controller's (`rate_hz`), the
//! sensors' own clock (`sample_hz`), or else the simulation step.
//!
//! **Latency** of N samples: the controller at sample j sees y_{j−N} (a ring buffer of N + 1
//! measurements allocated once per run; before N samples exist it sees y₀).
//!
//! **Sample-and-hold** (`rate_hz`): the controller is evaluated every M = round(1/(rate_hz·dt))
//! steps (the period must be a whole multiple of dt, checked by the scenario validation); its
//! command is held (zero-order hold) over the period while RK4 integrates the plant at dt. The
//! controller's own state is integrated over the period in sub-steps of dt with the measurement
//! held: the paper's gains are stiff (a gyro-adaptation mode near 7.7 krad/s), and an Euler
//! step of the whole period would diverge. The runner does this by holding the command and the
//! measurement inside the closed-loop ODE (`closed_loop::Environment`).
//!
//! Without `rate_hz` a new measurement is drawn once per sample and held over the RK stages:
//! with no latency the noise and bias are an *offset* added to each stage's true state; with
//! latency the delayed measurement itself is held. A sample is every step by default, so the
//! noise realisation, its bandwidth 1/(2·dt) and a latency counted in steps all change with
//! dt. **With the sensors' clock** (`sample_hz`, controller still in continuous time) a sample
//! is every M = 1/(sample_hz·dt) steps (a whole number, as for `rate_hz`), and what was drawn
//! is held until the next sample: the noise, the bias walk and the latency then live on the
//! clock's grid t = j/sample_hz and are the same at every dt that divides its period, so the
//! step check and a sweep's `refine` apply (see `crate::step_check`).
//!
//! The measurement never enters the plant or the metrics: observers see the true state.

use crate::closed_loop::Environment;
use crate::wind::stream_seed;
use pmabc_core::model::{idx, PlantState, NX};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Stream tag of the sensors' random numbers ("sens" in ASCII), see [`stream_seed`].
pub const SENSOR_STREAM: u64 = 0x7365_6e73;

/// Plant-state indices of each group: position, velocity, attitude, rates.
pub const GROUPS: [[usize; 3]; 4] = [
    [idx::X, idx::Y, idx::Z],
    [idx::VX, idx::VY, idx::VZ],
    [idx::PHI, idx::THETA, idx::PSI],
    [idx::DPHI, idx::DTHETA, idx::DPSI],
];

/// Names of the groups, in [`GROUPS`] order (the scenario keys).
pub const GROUP_NAMES: [&str; 4] = ["position", "velocity", "attitude", "rate"];

/// Noise model of one group of three states (units of the group: m, m/s, rad, rad/s).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Channel {
    /// White-noise standard deviation σ [unit] (≥ 0).
    pub noise: f64,
    /// Bias random-walk intensity σ_b [unit/√s] (≥ 0).
    pub bias_walk: f64,
    /// Initial bias b₀ [unit].
    pub bias: f64,
}

impl Channel {
    /// True when the channel changes the measurement at all.
    pub fn is_active(&self) -> bool {
        self.noise != 0.0 || self.bias_walk != 0.0 || self.bias != 0.0
    }
}

/// A resolved sensor model.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SensorConfig {
    /// Position, velocity, attitude, rate channels ([`GROUP_NAMES`] order).
    pub groups: [Channel; 4],
    /// Controller rate \[Hz\] for sample-and-hold; `None`: the controller runs in continuous
    /// time (evaluated at every RK stage).
    pub rate_hz: Option<f64>,
    /// Latency N in controller samples (in sensor samples with `sample_hz`, in steps
    /// without either).
    pub latency: usize,
    /// The sensors' own sample clock \[Hz\] with a continuous-time controller; `None`: a sample
    /// every step (or every controller sample with `rate_hz`; the two are exclusive).
    pub sample_hz: Option<f64>,
}

impl SensorConfig {
    /// True when any noise or bias is configured (the oracle acceleration is then refused).
    pub fn is_noisy(&self) -> bool {
        self.groups.iter().any(Channel::is_active)
    }

    /// True when the measurement depends on the integration step itself, not only on time:
    /// without `rate_hz` or `sample_hz` every step is a sample, so white noise and the bias
    /// walk are drawn per step (another realisation, and a noise bandwidth of 1/(2·dt), at
    /// another dt) and `latency` counts steps. Constant biases and a fixed sample clock do not.
    pub fn depends_on_step(&self) -> bool {
        self.rate_hz.is_none()
            && self.sample_hz.is_none()
            && (self.latency > 0
                || self
                    .groups
                    .iter()
                    .any(|g| g.noise != 0.0 || g.bias_walk != 0.0))
    }

    /// Steps per sample M = round(1/(rate·dt)) of the controller's `rate_hz` or the sensors'
    /// `sample_hz` (1 without either).
    pub fn steps_per_sample(&self, dt: f64) -> u64 {
        steps_per_tick(self.rate_hz.or(self.sample_hz), dt)
    }
}

/// Steps of `dt` \[s\] per tick of a clock at `rate_hz` \[Hz\], M = round(1/(rate_hz·dt)) ≥ 1 (1
/// without a clock): the sensors' and the turbulence's clocks, whose periods the scenario
/// validation makes whole multiples of dt.
pub fn steps_per_tick(rate_hz: Option<f64>, dt: f64) -> u64 {
    match rate_hz {
        Some(r) => ((1.0 / (r * dt)).round() as u64).max(1),
        None => 1,
    }
}

/// The running sensor model: bias states, the random stream and the latency buffer.
#[derive(Clone, Debug)]
pub struct Sensors {
    cfg: SensorConfig,
    rng: ChaCha8Rng,
    bias: PlantState,
    /// σ_b √Δt_s per state.
    walk: PlantState,
    noise: PlantState,
    ring: Vec<PlantState>,
    head: usize,
    count: usize,
    every: u64,
}

impl Sensors {
    /// A sensor model for a run with step `dt` \[s\] (sampling every
    /// [`SensorConfig::steps_per_sample`] steps), seeded from the master `seed`.
    pub fn new(cfg: &SensorConfig, dt: f64, seed: u64) -> Self {
        let every = cfg.steps_per_sample(dt);
        let dt_sample = every as f64 * dt;
        let mut bias = [0.0; NX];
        let mut walk = [0.0; NX];
        let mut noise = [0.0; NX];
        for (g, ch) in GROUPS.iter().zip(&cfg.groups) {
            for &i in g {
                bias[i] = ch.bias;
                walk[i] = ch.bias_walk * dt_sample.max(0.0).sqrt();
                noise[i] = ch.noise;
            }
        }
        Self {
            cfg: *cfg,
            rng: ChaCha8Rng::seed_from_u64(stream_seed(seed, SENSOR_STREAM)),
            bias,
            walk,
            noise,
            ring: vec![[0.0; NX]; cfg.latency + 1],
            head: 0,
            count: 0,
            every,
        }
    }

    /// The sensor work at the start of step k with true plant state `x`: set what the
    /// controller measures over the step in `env`. Returns true when, in sample-and-hold mode,
    /// the controller samples at this step: the runner then evaluates the law with the new
    /// measurement and no held command, and holds the command of that evaluation (spec of the
    /// module docs).
    pub fn begin_step(&mut self, k: u64, x: &PlantState, env: &mut Environment) -> bool {
        if self.cfg.rate_hz.is_some() {
            if !k.is_multiple_of(self.every) {
                return false;
            }
            env.command = None;
            env.measured = Some(self.measure(x));
            true
        } else if !k.is_multiple_of(self.every) {
            // Between two samples of the sensors' clock what was drawn stays in `env`.
            false
        } else if self.cfg.latency == 0 {
            env.offset = Some(self.offset());
            false
        } else {
            env.measured = Some(self.measure(x));
            false
        }
    }

    /// The current bias of every state [state units].
    pub fn bias(&self) -> &PlantState {
        &self.bias
    }

    /// The noise and bias of one new sample, y − x (the bias then takes its random-walk step).
    pub fn offset(&mut self) -> PlantState {
        let mut o = [0.0; NX];
        for i in 0..NX {
            if self.noise[i] != 0.0 || self.walk[i] != 0.0 || self.bias[i] != 0.0 {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                o[i] = self.bias[i] + self.noise[i] * n;
                if self.walk[i] != 0.0 {
                    let w: f64 = StandardNormal.sample(&mut self.rng);
                    self.bias[i] += self.walk[i] * w;
                }
            }
        }
        o
    }

    /// Take a sample of the true state `x` and return what the controller sees now: the
    /// sample taken `latency` samples ago (the oldest one while fewer exist).
    pub fn measure(&mut self, x: &PlantState) -> PlantState {
        let o = self.offset();
        let mut y = *x;
        for i in 0..NX {
            y[i] += o[i];
        }
        let n = self.ring.len();
        self.ring[self.head] = y;
        self.head = (self.head + 1) % n;
        self.count += 1;
        if self.count < n {
            // Fewer than N + 1 samples: the first one is the oldest that exists.
            self.ring[0]
        } else {
            // The slot after the newest holds the sample N steps back.
            self.ring[self.head]
        }
    }

    /// The configuration.
    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }
}
