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
//! held (the continuous-time law of the paper, sampled). The runner does this by holding the
//! command and the measurement inside the closed-loop ODE (`closed_loop::Environment`).
//!
//! **Flight code** (`update = "discrete"` with `rate_hz`): what an autopilot runs instead. At
//! each sample the law is evaluated once and its state takes one forward Euler step over the
//! whole period, then re-projection ([`pmabc_core::control::euler_update`], the update of
//! [`pmabc_core::control::Discrete`]); between samples RK4 integrates the plant alone under the
//! held command (`closed_loop::Environment::law`). This is the mode to ask "at which rate may
//! my flight code run this law?": the hold and Euler are stable only while the period is short
//! against the law's fastest mode. Measured on S1 (docs/scenarios.md, "Flight code"):
//! `corrected` and `practical` fly down to 400 Hz in either mode; `abc`, whose unbounded
//! estimates make a far faster loop, fails at every rate below 100 kHz.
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
//! **Groups on their own clocks** (`sensors.<group>.sample_hz`, e.g. a 10 Hz position fix
//! beside a 1 kHz IMU): such a group is sampled every M_g = 1/(sample_hz_g·dt) steps, from its
//! own random stream ([`GROUP_STREAMS`]), with its bias walk over its own period, and the
//! controller sees its sample *held* until the next one (the reading of a slow sensor, not a
//! continuous state plus a held error), delayed by the group's own `latency` in its own
//! samples. Its states are then left out of the global model above. With a sample-and-hold
//! controller (`rate_hz`) the controller reads, at each of its samples, the group's latest
//! (delayed) sample; between the controller's samples a group still ticks on its own clock, and
//! what it draws is seen at the controller's next sample. Like the sensors' clock, a group's
//! clock puts its samples on the grid t = j/sample_hz_g, the same at every dt that divides its
//! period.
//!
//! The measurement never enters the plant or the metrics: observers see the true state.

use crate::closed_loop::{Environment, HeldGroups};
use crate::wind::stream_seed;
use pmabc_core::model::{idx, PlantState, NX};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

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

/// Stream tags of the groups on their own clocks, in [`GROUPS`] order: "sen" and the group's
/// initial in ASCII ("senp", "senv", "sena", "senr"), so that each such group draws from a
/// stream of its own and another group's clock never changes its numbers (and none is the
/// global [`SENSOR_STREAM`] "sens" or the wind's).
pub const GROUP_STREAMS: [u64; 4] = [0x7365_6e70, 0x7365_6e76, 0x7365_6e61, 0x7365_6e72];

/// The own clock of one sensor group (`sensors.<group>.sample_hz`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupClock {
    /// Sample rate of the group \[Hz\]; 1/(sample_hz·dt) is a whole number (validated).
    pub sample_hz: f64,
    /// Latency N_g [samples of this clock]: the controller sees the group's sample j − N_g.
    pub latency: usize,
}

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

/// How a sample-and-hold controller's state advances between its samples (`sensors.update`,
/// with `sensors.rate_hz`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawUpdate {
    /// The law's state integrates with the plant at every RK stage from the held measurement;
    /// only the command and the measurement are held (the default; see the module docs).
    #[default]
    Continuous,
    /// Flight code: at each sample the law is evaluated once and its state takes one forward
    /// Euler step over the whole period ([`pmabc_core::control::euler_update`], what
    /// [`pmabc_core::control::Discrete::update`] does), then RK4 integrates the plant alone
    /// under the held command until the next sample.
    Discrete,
}

/// A resolved sensor model.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SensorConfig {
    /// Position, velocity, attitude, rate channels ([`GROUP_NAMES`] order).
    pub groups: [Channel; 4],
    /// Controller rate \[Hz\] for sample-and-hold; `None`: the controller runs in continuous
    /// time (evaluated at every RK stage).
    pub rate_hz: Option<f64>,
    /// How the controller's state advances between samples with `rate_hz` (ignored without).
    pub update: LawUpdate,
    /// Latency N in controller samples (in sensor samples with `sample_hz`, in steps
    /// without either) of the groups without a clock of their own.
    pub latency: usize,
    /// The sensors' own sample clock \[Hz\] with a continuous-time controller; `None`: a sample
    /// every step (or every controller sample with `rate_hz`; the two are exclusive).
    pub sample_hz: Option<f64>,
    /// Groups on their own clocks ([`GROUP_NAMES`] order; `None`: the group follows the
    /// model above). See the module docs.
    pub clocks: [Option<GroupClock>; 4],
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
    /// A group on its own clock never does: its samples fall on its clock's grid.
    pub fn depends_on_step(&self) -> bool {
        self.rate_hz.is_none()
            && self.sample_hz.is_none()
            && (self.latency > 0
                || self
                    .groups
                    .iter()
                    .zip(&self.clocks)
                    .any(|(g, c)| c.is_none() && (g.noise != 0.0 || g.bias_walk != 0.0)))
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

/// A latency buffer of N + 1 samples, allocated once per run: [`Ring::push`] stores the
/// newest sample and returns the one N samples back (the first one while fewer exist).
#[derive(Clone, Debug)]
struct Ring<T: Copy> {
    slots: Vec<T>,
    head: usize,
    count: usize,
}

impl<T: Copy> Ring<T> {
    fn new(latency: usize, zero: T) -> Self {
        Self {
            slots: vec![zero; latency + 1],
            head: 0,
            count: 0,
        }
    }

    fn push(&mut self, y: T) -> T {
        let n = self.slots.len();
        self.slots[self.head] = y;
        self.head = (self.head + 1) % n;
        self.count += 1;
        if self.count < n {
            // Fewer than N + 1 samples: the first one is the oldest that exists.
            self.slots[0]
        } else {
            // The slot after the newest holds the sample N samples back.
            self.slots[self.head]
        }
    }
}

/// One group on its own clock while it runs (module docs).
#[derive(Clone, Debug)]
struct OwnClock {
    /// Index into [`GROUPS`].
    group: usize,
    /// Steps per sample M_g.
    every: u64,
    rng: ChaCha8Rng,
    ch: Channel,
    bias: [f64; 3],
    /// σ_b √Δt_g.
    walk: f64,
    ring: Ring<[f64; 3]>,
}

impl OwnClock {
    /// Sample the group's three true states `x`: y = x + b + σn (b then takes its walk step,
    /// drawn after the noise, as in [`Sensors::offset`]); returns the sample N_g back.
    fn sample(&mut self, x: &PlantState) -> [f64; 3] {
        let mut y = [0.0; 3];
        for (j, &i) in GROUPS[self.group].iter().enumerate() {
            y[j] = x[i];
            if self.ch.is_active() {
                let n: f64 = StandardNormal.sample(&mut self.rng);
                y[j] += self.bias[j] + self.ch.noise * n;
                if self.walk != 0.0 {
                    let w: f64 = StandardNormal.sample(&mut self.rng);
                    self.bias[j] += self.walk * w;
                }
            }
        }
        self.ring.push(y)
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
    ring: Ring<PlantState>,
    every: u64,
    /// The groups on their own clocks, and what the controller currently sees of them
    /// (`held.mask` marks their states).
    own: Vec<OwnClock>,
    held: HeldGroups,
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
        let mut own = Vec::new();
        let mut held = HeldGroups::default();
        for (gi, ((g, ch), clock)) in GROUPS.iter().zip(&cfg.groups).zip(&cfg.clocks).enumerate() {
            if let Some(c) = clock {
                // Out of the global model: its own clock, stream, walk period and latency.
                let every_g = steps_per_tick(Some(c.sample_hz), dt);
                own.push(OwnClock {
                    group: gi,
                    every: every_g,
                    rng: ChaCha8Rng::seed_from_u64(stream_seed(seed, GROUP_STREAMS[gi])),
                    ch: *ch,
                    bias: [ch.bias; 3],
                    walk: ch.bias_walk * (every_g as f64 * dt).max(0.0).sqrt(),
                    ring: Ring::new(c.latency, [0.0; 3]),
                });
                for &i in g {
                    held.mask[i] = true;
                }
                continue;
            }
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
            ring: Ring::new(cfg.latency, [0.0; NX]),
            every,
            own,
            held,
        }
    }

    /// Tick the groups on their own clocks at step k (true state `x`): each one whose clock
    /// ticks takes a sample into what the controller sees of it.
    /// Returns true when any group ticked (what the controller sees of them changed).
    fn tick_own(&mut self, k: u64, x: &PlantState) -> bool {
        let mut ticked = false;
        for o in &mut self.own {
            if k.is_multiple_of(o.every) {
                let y = o.sample(x);
                for (j, &i) in GROUPS[o.group].iter().enumerate() {
                    self.held.value[i] = y[j];
                }
                ticked = true;
            }
        }
        ticked
    }

    /// The sensor work at the start of step k with true plant state `x`: set what the
    /// controller measures over the step in `env`. Returns true when, in sample-and-hold mode,
    /// the controller samples at this step: the runner then evaluates the law with the new
    /// measurement and no held command, and holds the command of that evaluation (spec of the
    /// module docs).
    /// Groups on their own clocks tick first, so a controller sample at the same step reads
    /// their new sample.
    pub fn begin_step(&mut self, k: u64, x: &PlantState, env: &mut Environment) -> bool {
        let ticked = !self.own.is_empty() && self.tick_own(k, x);
        if self.cfg.rate_hz.is_some() {
            if !k.is_multiple_of(self.every) {
                return false;
            }
            env.command = None;
            let y = self.measure(x);
            env.measured = Some(if self.own.is_empty() {
                y
            } else {
                self.held.over(y)
            });
            true
        } else {
            if ticked {
                // A continuous-time controller sees the groups' held samples at every stage;
                // between their ticks what is in `env` stays (every group ticks at step 0).
                env.groups = Some(self.held);
            }
            self.begin_continuous(k, x, env);
            false
        }
    }

    /// [`Sensors::begin_step`] for a continuous-time controller: the global model's sample.
    fn begin_continuous(&mut self, k: u64, x: &PlantState, env: &mut Environment) {
        if !k.is_multiple_of(self.every) {
            // Between two samples of the sensors' clock what was drawn stays in `env`.
        } else if self.cfg.latency == 0 {
            env.offset = Some(self.offset());
        } else {
            env.measured = Some(self.measure(x));
        }
    }

    /// The current bias of every state [state units], the groups on their own clocks
    /// included.
    pub fn bias(&self) -> PlantState {
        let mut b = self.bias;
        for o in &self.own {
            for (j, &i) in GROUPS[o.group].iter().enumerate() {
                b[i] = o.bias[j];
            }
        }
        b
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
        self.ring.push(y)
    }

    /// The configuration.
    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }
}
