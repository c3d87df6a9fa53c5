//! Wind: a velocity field w(t) in the inertial frame and the aerodynamic force and torque it
//! exerts on the vehicle (issue 8).
//!
//! The wind velocity [m/s] is a sum of components:
//!
//! * a **mean** (constant vector);
//! * a **sinusoid** `A·sin(ω t + phase)` (amplitude vector);
//! * **discrete gusts** of the "1 − cosine" shape of the MIL-F-8785C / MIL-HDBK-1797 discrete
//!   gust model: `w(τ) = (A/2)(1 − cos(2π τ/T))` for `τ = t − t_start` in
//!   `[0, T]`, zero outside (the handbook writes it over the distance `d_m`, `τ = x/V`, with
//!   `T = 2 d_m / V`; here the duration `T` is given directly);
//! * **Dryden turbulence**, MIL-F-8785C (Dryden form of the random turbulence) with its
//!   low-altitude intensities and scales (h < 1000 ft):
//!   `σ_w = 0.1 W₂₀`, `σ_u/σ_w = σ_v/σ_w = 1/(0.177 + 0.000823 h)^0.4`,
//!   `L_w = h`, `L_u = L_v = h/(0.177 + 0.000823 h)^1.2` with h in ft (converted here), or
//!   explicit σ's and L's in SI. With airspeed V the forming filters are
//!   `H_u(s) = σ_u √(2L_u/(πV)) / (1 + (L_u/V)s)` and
//!   `H_v(s) = σ_v √(L_v/(πV)) (1 + √3 (L_v/V)s) / (1 + (L_v/V)s)²` (same form for w).
//!
//! ## Discretisation
//!
//! The turbulence is advanced **exactly**, never by Euler:
//!
//! * u is an Ornstein–Uhlenbeck process with time constant `T = L_u/V` and stationary variance
//!   σ_u² (its autocorrelation is σ_u²·exp(−V|τ|/L_u), which is what H_u forms from white
//!   noise); the exact update is `u ← a u + σ_u √(1 − a²) n`, `a = e^{−Δt/T}`, n ~ N(0, 1).
//! * v and w are the output `y = a²x₁ + √3 a x₂` (a = V/L) of the controllable canonical form
//!   `ẋ₁ = x₂, ẋ₂ = −a²x₁ − 2a x₂ + η` of `(1 + √3 T s)/(1 + T s)²`, driven by white noise of
//!   intensity q = σ²T (which makes the stationary output variance C P∞ Cᵀ = q a = σ², with
//!   P∞ = q·diag(1/(4a³), 1/(4a)), the standard result for a critically damped oscillator).
//!   The step is `x ← Φ x + chol(Q_d) n` with `Φ = e^{AΔt} = e^{−aΔt}(I + (A + aI)Δt)` (A has the
//!   double eigenvalue −a) and `Q_d = q ∫₀^Δt e^{As} B Bᵀ e^{Aᵀs} ds` in closed form through
//!   `f_n(z) = ∫₀¹ uⁿ e^{−zu} du` (series for small z, so nothing cancels when Δt ≪ L/V).
//!
//! Each process starts from its stationary distribution (so a run is statistically stationary
//! from t = 0). The runner calls [`WindState::advance`] at the start of every step and holds
//! the wind velocity over the RK stages (as the payload mass is held, see `ClosedLoop::m_p`).
//! The turbulence advances by Δt_w on the steps where its clock ticks:
//!
//! * **without a clock** (`rate_hz` absent, the default) on every step, Δt_w = dt: the
//!   sequence depends on (seed, dt), so a flight at another step is another gust history
//!   (which is why the step check calls such runs `not_comparable`);
//! * **with a clock** (`rate_hz`) every M = 1/(rate_hz·dt) steps (a whole number, checked by
//!   the scenario validation), Δt_w = 1/rate_hz, held in between: the sequence at the ticks
//!   t = j/rate_hz depends on (seed, rate_hz) alone, so a flight at dt/4 meets the same gusts
//!   and the step check and a sweep's `refine` apply. The exact update keeps the Dryden
//!   statistics at the ticks whatever Δt_w; holding between ticks is a zero-order hold, which
//!   loses nothing while Δt_w is far below the forming filters' time constants L/V (seconds
//!   for a small vehicle near the ground, against 1 ms at 1 kHz).
//!
//! Never on the integrator's stages. The deterministic components are evaluated at the step
//! time t_k.
//!
//! **Axes.** MIL-F-8785C's low-altitude components are in mean-wind axes: u along the mean
//! wind's horizontal direction, v across it, w vertical. They are turned into the inertial
//! frame by the mean wind's heading χ = atan2(w̄_y, w̄_x); a mean wind along +x, or none, uses
//! the inertial x, y, z axes directly (no rotation).
//!
//! ## Force and torque
//!
//! The relative air velocity is `v_r = v − w` (inertial). The drag force (inertial) is
//! `F = −D ⊙ v_r` (linear, per-axis coefficients D [N·s/m]) or `F = −C ⊙ |v_r| v_r`
//! (quadratic, as RotorPy's parasitic drag, C [N·s²/m²]); the optional torque about the body
//! axes is `r_cp × F_body` with `F_body = Rᵀ F` (ZYX Euler angles) and the centre-of-pressure
//! offset r_cp \[m\] in body axes (default 0: no torque). Both go to the plant through
//! `ExternalInputs::force` / `torque`. The drag uses the stage's velocity, so only w is held.
//!
//! Default drag: D = (0.3, 0.3, 0.5) N·s/m. A 10 m/s relative wind then pushes 3 N sideways,
//! which the 1.5 kg vehicle balances with a steady tilt of atan(3/14.7) = 11.5°, and at the
//! position loop's 0.5 rad tilt limit (m g tan 0.5 = 8.0 N) the terminal airspeed is 27 m/s:
//! the order of small multirotors. z is larger because the rotor disks face the vertical flow.

use crate::sweep::splitmix64;
use pmabc_core::model::{idx, PlantState};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::f64::consts::PI;

/// Metres per foot (exact, international foot), for the MIL-F-8785C scales given in ft.
pub const FT: f64 = 0.3048;

/// Default linear drag coefficients [N·s/m] (see the module docs for the justification).
pub const DEFAULT_DRAG: [f64; 3] = [0.3, 0.3, 0.5];

/// Stream tag of the wind's random numbers ("wind" in ASCII), see [`stream_seed`].
pub const WIND_STREAM: u64 = 0x7769_6e64;

/// The seed of an independent random stream `tag` derived from a scenario's master seed:
/// `splitmix64(seed ^ splitmix64(tag))` (the same derivation as a sweep's run seeds, with the
/// stream tag in place of the run index). The wind uses [`WIND_STREAM`], the sensors
/// `crate::sensors::SENSOR_STREAM`, so the two never share numbers.
pub fn stream_seed(seed: u64, tag: u64) -> u64 {
    splitmix64(seed ^ splitmix64(tag))
}

/// A sinusoidal wind component `amplitude·sin(omega·t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindSine {
    /// Amplitude per inertial axis [m/s].
    pub amplitude: [f64; 3],
    /// Angular frequency ω [rad/s].
    pub omega: f64,
    /// Phase \[rad\].
    pub phase: f64,
}

/// A discrete "1 − cosine" gust (MIL-F-8785C / MIL-HDBK-1797 discrete gust).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gust {
    /// Start time \[s\].
    pub t_start: f64,
    /// Duration T \[s\] (> 0).
    pub duration: f64,
    /// Peak wind velocity A per inertial axis [m/s].
    pub amplitude: [f64; 3],
}

impl Gust {
    /// `(A/2)(1 − cos(2π τ/T))` for τ = t − t_start in [0, T], else 0 [m/s].
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let tau = t - self.t_start;
        if !(0.0..=self.duration).contains(&tau) || self.duration <= 0.0 {
            return [0.0; 3];
        }
        let s = 0.5 * (1.0 - libm::cos(2.0 * PI * tau / self.duration));
        self.amplitude.map(|a| a * s)
    }
}

/// Dryden turbulence: intensities, scale lengths and airspeed, resolved to SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dryden {
    /// σ_u, σ_v, σ_w [m/s] (≥ 0).
    pub sigma: [f64; 3],
    /// L_u, L_v, L_w \[m\] (> 0).
    pub length: [f64; 3],
    /// Airspeed V [m/s] (> 0) that converts the spatial spectra to time.
    pub airspeed: f64,
    /// Turbulence clock \[Hz\]: the generator advances every 1/`rate_hz` s, a whole multiple of
    /// the step, so the gust history depends on (seed, rate_hz) alone and not on dt (see
    /// "Discretisation" in the module docs). `None`: once per integration step.
    pub rate_hz: Option<f64>,
}

impl Dryden {
    /// MIL-F-8785C low-altitude model (h < 1000 ft): W₂₀ [m/s] the wind speed at 20 ft,
    /// `altitude` \[m\], `airspeed` [m/s]. σ_w = 0.1 W₂₀; σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4;
    /// L_w = h; L_u = L_v = h/(0.177 + 0.000823 h)^1.2 (h in ft inside the brackets).
    pub fn low_altitude(w20: f64, altitude: f64, airspeed: f64) -> Self {
        let h_ft = altitude / FT;
        let base = 0.177 + 0.000823 * h_ft;
        let sigma_w = 0.1 * w20;
        let sigma_uv = sigma_w / libm::pow(base, 0.4);
        let l_uv = h_ft / libm::pow(base, 1.2) * FT;
        Self {
            sigma: [sigma_uv, sigma_uv, sigma_w],
            length: [l_uv, l_uv, altitude],
            airspeed,
            rate_hz: None,
        }
    }

    /// Steps per turbulence sample M = round(1/(rate_hz·dt)) (1 without `rate_hz`;
    /// [`crate::sensors::steps_per_tick`]); the scenario validation makes 1/(rate_hz·dt) whole.
    pub fn steps_per_sample(&self, dt: f64) -> u64 {
        crate::sensors::steps_per_tick(self.rate_hz, dt)
    }

    /// The generator's step Δt_w \[s\]: 1/rate_hz with a clock (exactly the same number at
    /// every dt, so a flight at dt/4 draws the same history), else the integration step.
    pub fn sample_period(&self, dt: f64) -> f64 {
        self.rate_hz.map_or(dt, |r| 1.0 / r)
    }

    /// The analytic autocorrelation of component `axis` (0 = u, 1 = v, 2 = w) at lag τ [m²/s²]:
    /// σ_u² e^{−V|τ|/L_u} for u and σ²(1 − V|τ|/(2L)) e^{−V|τ|/L} for v, w (MIL-HDBK-1797).
    pub fn autocorrelation(&self, axis: usize, tau: f64) -> f64 {
        let (s, l) = (self.sigma[axis], self.length[axis]);
        let x = self.airspeed * tau.abs() / l;
        if axis == 0 {
            s * s * libm::exp(-x)
        } else {
            s * s * (1.0 - 0.5 * x) * libm::exp(-x)
        }
    }
}

/// Aerodynamic drag law on the relative air velocity v_r = v − w (inertial axes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drag {
    /// F = −D ⊙ v_r, D [N·s/m].
    Linear {
        /// D per inertial axis [N·s/m].
        coefficient: [f64; 3],
    },
    /// F = −C ⊙ |v_r| v_r (RotorPy's parasitic drag form), C [N·s²/m²].
    Quadratic {
        /// C per inertial axis [N·s²/m²].
        coefficient: [f64; 3],
    },
}

impl Default for Drag {
    fn default() -> Self {
        Drag::Linear {
            coefficient: DEFAULT_DRAG,
        }
    }
}

/// A resolved wind model.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Wind {
    /// Mean wind [m/s].
    pub mean: [f64; 3],
    /// Sinusoidal component, if any.
    pub sine: Option<WindSine>,
    /// Discrete gusts.
    pub gusts: Vec<Gust>,
    /// Dryden turbulence, if any.
    pub dryden: Option<Dryden>,
    /// Drag law.
    pub drag: Drag,
    /// Centre-of-pressure offset in body axes \[m\] (torque = r_cp × F_body; 0: no torque).
    pub r_cp: [f64; 3],
}

impl Wind {
    /// The deterministic part of w(t) (mean + sinusoid + gusts) [m/s].
    pub fn deterministic(&self, t: f64) -> [f64; 3] {
        let mut w = self.mean;
        if let Some(s) = &self.sine {
            let v = libm::sin(s.omega * t + s.phase);
            for i in 0..3 {
                w[i] += s.amplitude[i] * v;
            }
        }
        for g in &self.gusts {
            let v = g.eval(t);
            for i in 0..3 {
                w[i] += v[i];
            }
        }
        w
    }

    /// Drag force (inertial) \[N\] and torque about the body axes [N·m] on a vehicle in plant
    /// state `x` in wind `w` [m/s].
    pub fn force_torque(&self, x: &PlantState, w: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
        let vr = [x[idx::VX] - w[0], x[idx::VY] - w[1], x[idx::VZ] - w[2]];
        let f = match self.drag {
            Drag::Linear { coefficient: d } => [-d[0] * vr[0], -d[1] * vr[1], -d[2] * vr[2]],
            Drag::Quadratic { coefficient: c } => {
                let n = (vr[0] * vr[0] + vr[1] * vr[1] + vr[2] * vr[2]).sqrt();
                [-c[0] * n * vr[0], -c[1] * n * vr[1], -c[2] * n * vr[2]]
            }
        };
        if self.r_cp == [0.0; 3] {
            return (f, [0.0; 3]);
        }
        let fb = to_body(x[idx::PHI], x[idx::THETA], x[idx::PSI], &f);
        let r = &self.r_cp;
        let tq = [
            r[1] * fb[2] - r[2] * fb[1],
            r[2] * fb[0] - r[0] * fb[2],
            r[0] * fb[1] - r[1] * fb[0],
        ];
        (f, tq)
    }
}

/// `Rᵀ f` for R = R_z(ψ)R_y(θ)R_x(φ) (body to inertial, ZYX Euler angles).
pub fn to_body(phi: f64, theta: f64, psi: f64, f: &[f64; 3]) -> [f64; 3] {
    let (sf, cf) = libm::sincos(phi);
    let (st, ct) = libm::sincos(theta);
    let (sp, cp) = libm::sincos(psi);
    // Columns of R are the body axes in inertial coordinates; Rᵀf projects f on them.
    let bx = [ct * cp, ct * sp, -st];
    let by = [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct];
    let bz = [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct];
    let dot = |a: [f64; 3]| a[0] * f[0] + a[1] * f[1] + a[2] * f[2];
    [dot(bx), dot(by), dot(bz)]
}

/// `f_n(z) = ∫₀¹ uⁿ e^{−zu} du` for n = 0, 1, 2 and z ≥ 0, without cancellation: the power
/// series Σ_j (−z)^j/(j!(n + j + 1)) for z < 0.5 (terms fall by ≥ 2×, 30 terms reach 1e-17),
/// else the closed forms n!/z^{n+1}·(1 − e^{−z} Σ_{k≤n} z^k/k!).
fn f_n(z: f64) -> [f64; 3] {
    if z < 0.5 {
        let mut out = [0.0; 3];
        let mut term = 1.0; // (−z)^j / j!
        for j in 0..30 {
            for (n, o) in out.iter_mut().enumerate() {
                *o += term / (n + j + 1) as f64;
            }
            term *= -z / (j + 1) as f64;
        }
        out
    } else {
        let e = libm::exp(-z);
        [
            (1.0 - e) / z,
            (1.0 - e * (1.0 + z)) / (z * z),
            2.0 * (1.0 - e * (1.0 + z + 0.5 * z * z)) / (z * z * z),
        ]
    }
}

/// One exactly discretised second-order Dryden channel (v or w).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Second {
    phi: [[f64; 2]; 2],
    /// Lower Cholesky factor of Q_d.
    chol: [f64; 3],
    c: [f64; 2],
    x: [f64; 2],
}

impl Second {
    fn new(sigma: f64, length: f64, v: f64, dt: f64) -> Self {
        let a = v / length;
        let t = length / v;
        let q = sigma * sigma * t;
        let e = libm::exp(-a * dt);
        let phi = [
            [e * (1.0 + a * dt), e * dt],
            [-e * a * a * dt, e * (1.0 - a * dt)],
        ];
        // Q_d = q ∫₀^h e^{−2as}[s, 1 − as]ᵀ[s, 1 − as] ds; with s = h u, z = 2ah:
        // Q11 = q h³ f₂, Q12 = q h²(f₁ − (z/2) f₂), Q22 = q h (f₀ − z f₁ + (z²/4) f₂).
        let h = dt;
        let z = 2.0 * a * h;
        let f = f_n(z);
        let q11 = q * h * h * h * f[2];
        let q12 = q * h * h * (f[1] - 0.5 * z * f[2]);
        let q22 = q * h * (f[0] - z * f[1] + 0.25 * z * z * f[2]);
        let l11 = q11.max(0.0).sqrt();
        let l21 = if l11 > 0.0 { q12 / l11 } else { 0.0 };
        let l22 = (q22 - l21 * l21).max(0.0).sqrt();
        Self {
            phi,
            chol: [l11, l21, l22],
            c: [a * a, 3f64.sqrt() * a],
            x: [0.0; 2],
        }
    }

    /// Stationary start: x ~ N(0, q·diag(1/(4a³), 1/(4a))).
    fn start(&mut self, sigma: f64, length: f64, v: f64, n: [f64; 2]) {
        let a = v / length;
        let q = sigma * sigma / a;
        self.x = [
            (q / (4.0 * a * a * a)).sqrt() * n[0],
            (q / (4.0 * a)).sqrt() * n[1],
        ];
    }

    fn step(&mut self, n: [f64; 2]) {
        let [l11, l21, l22] = self.chol;
        let x = self.x;
        self.x = [
            self.phi[0][0] * x[0] + self.phi[0][1] * x[1] + l11 * n[0],
            self.phi[1][0] * x[0] + self.phi[1][1] * x[1] + l21 * n[0] + l22 * n[1],
        ];
    }

    fn output(&self) -> f64 {
        self.c[0] * self.x[0] + self.c[1] * self.x[1]
    }
}

/// The running Dryden turbulence generator: exact discrete updates at a fixed step.
#[derive(Clone, Debug)]
pub struct DrydenState {
    rng: ChaCha8Rng,
    a_u: f64,
    s_u: f64,
    u: f64,
    vw: [Second; 2],
}

impl DrydenState {
    /// A generator with step `dt` \[s\] (its own Δt_w, see [`Dryden::sample_period`]) seeded
    /// with `seed`, started from its stationary distribution. `d` must be valid (σ ≥ 0, L > 0, V > 0, as the scenario validation
    /// ensures); zero intensities give zero turbulence.
    pub fn new(d: &Dryden, dt: f64, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let v = d.airspeed;
        // a = e^{−Δt V/L}; √(1 − a²) through expm1 so it stays accurate when Δt ≪ L/V.
        let a_u = libm::exp(-dt * v / d.length[0]);
        let s_u = d.sigma[0] * (-libm::expm1(-2.0 * dt * v / d.length[0])).max(0.0).sqrt();
        let mut vw = [
            Second::new(d.sigma[1], d.length[1], v, dt),
            Second::new(d.sigma[2], d.length[2], v, dt),
        ];
        let u = d.sigma[0] * normal(&mut rng);
        for (i, s) in vw.iter_mut().enumerate() {
            let n = [normal(&mut rng), normal(&mut rng)];
            s.start(d.sigma[i + 1], d.length[i + 1], v, n);
        }
        Self {
            rng,
            a_u,
            s_u,
            u,
            vw,
        }
    }

    /// The current turbulence velocity (u, v, w) [m/s].
    pub fn velocity(&self) -> [f64; 3] {
        [self.u, self.vw[0].output(), self.vw[1].output()]
    }

    /// Advance by one step Δt.
    pub fn step(&mut self) {
        self.u = self.a_u * self.u + self.s_u * normal(&mut self.rng);
        for i in 0..2 {
            let n = [normal(&mut self.rng), normal(&mut self.rng)];
            self.vw[i].step(n);
        }
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// A wind model running in a simulation: the turbulence state plus the configuration.
#[derive(Clone, Debug)]
pub struct WindState<'a> {
    wind: &'a Wind,
    dryden: Option<DrydenState>,
    /// (cos χ, sin χ) of the mean wind's horizontal heading χ when it is not along +x (then
    /// the turbulence's u, v are turned into it); `None` for a mean wind along +x or zero.
    heading: Option<(f64, f64)>,
    /// Steps per turbulence sample M ([`Dryden::steps_per_sample`]; 1 without turbulence).
    every: u64,
    /// Steps begun so far (calls of [`WindState::advance`]).
    calls: u64,
}

/// (cos χ, sin χ) of the horizontal heading χ of `mean` [m/s]; `None` when it points along +x
/// (no rotation, so such runs keep their bits) or has no horizontal part.
fn mean_heading(mean: &[f64; 3]) -> Option<(f64, f64)> {
    let h = libm::hypot(mean[0], mean[1]);
    if h > 0.0 && mean[1] != 0.0 {
        Some((mean[0] / h, mean[1] / h))
    } else if h > 0.0 && mean[0] < 0.0 {
        Some((-1.0, 0.0))
    } else {
        None
    }
}

impl<'a> WindState<'a> {
    /// Start a wind model for a run with step `dt` \[s\] and master seed `seed` (the turbulence
    /// uses the stream [`stream_seed`]`(seed, WIND_STREAM)`).
    pub fn new(wind: &'a Wind, dt: f64, seed: u64) -> Self {
        Self {
            wind,
            dryden: wind
                .dryden
                .as_ref()
                .map(|d| DrydenState::new(d, d.sample_period(dt), stream_seed(seed, WIND_STREAM))),
            heading: mean_heading(&wind.mean),
            every: wind.dryden.as_ref().map_or(1, |d| d.steps_per_sample(dt)),
            calls: 0,
        }
    }

    /// The wind velocity at the start of the next step, at time t_k \[s\]: the turbulence is
    /// advanced by one Δt_w on the calls where its clock ticks, every M-th but the first
    /// (step 0 uses the initial state; M = 1 without a clock).
    pub fn advance(&mut self, t: f64) -> [f64; 3] {
        let mut w = self.wind.deterministic(t);
        let tick = self.calls > 0 && self.calls.is_multiple_of(self.every);
        self.calls += 1;
        if let Some(d) = self.dryden.as_mut() {
            if tick {
                d.step();
            }
            let [u, v, wz] = d.velocity();
            // u along the mean wind, v across it (to its left), w up: MIL-F-8785C's low-altitude
            // axes.
            let tv = match self.heading {
                None => [u, v, wz],
                Some((c, s)) => [c * u - s * v, s * u + c * v, wz],
            };
            for i in 0..3 {
                w[i] += tv[i];
            }
        }
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f_n_series_and_closed_form_agree_at_the_switch() {
        // Both branches at z = 0.5 (one just below, one at): f is smooth, so they must agree
        // to the closed form's rounding (≈ 1e-14 relative for n = 2 at z = 0.5).
        let a = f_n(0.5 - 1e-12);
        let b = f_n(0.5);
        for n in 0..3 {
            assert!((a[n] - b[n]).abs() < 1e-12 * b[n], "{n}: {} {}", a[n], b[n]);
        }
        // f_n(0) = 1/(n + 1).
        assert_eq!(f_n(0.0), [1.0, 0.5, 1.0 / 3.0]);
    }

    #[test]
    fn low_altitude_scales_at_100_ft() {
        // h = 100 ft: base = 0.177 + 0.0823 = 0.2593, ln 0.2593 = −1.34977; so
        // σ_u/σ_w = e^{0.4·1.34977} = 1.71585 and L_u = 100 ft·e^{1.2·1.34977} = 505.17 ft
        // = 153.976 m (hand computation to six digits).
        let d = Dryden::low_altitude(10.0, 100.0 * FT, 5.0);
        assert!((d.sigma[2] - 1.0).abs() < 1e-15);
        assert!((d.sigma[0] / 1.71585 - 1.0).abs() < 1e-5, "{}", d.sigma[0]);
        assert_eq!(d.sigma[1], d.sigma[0]);
        assert!(
            (d.length[0] / 153.976 - 1.0).abs() < 1e-5,
            "{}",
            d.length[0]
        );
        assert!((d.length[2] - 30.48).abs() < 1e-12);
    }
}
