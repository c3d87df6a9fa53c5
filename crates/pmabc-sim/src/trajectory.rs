//! Position trajectories for the position loop (44): hover, set-point steps, rest-to-rest
//! quintic moves, circles, figure-eights and minimum-jerk splines through waypoints.
//!
//! Every trajectory is a pure function of time that gives the position, velocity and
//! acceleration per axis (what the position loop (44) and the altitude loop consume, as
//! [`Ref3`]s) and a yaw reference ψ_d with its first two derivatives. [`Trajectory::eval`]
//! returns a [`Reference`] with `xy: Some(..)`, `z` and `psi` set (φ_d and θ_d are left at 0:
//! the position loop supplies them). Evaluation is cheap (no allocation; a binary search over
//! the knots for [`Shape::MinJerk`]) because the runner calls it at every RK stage.
//!
//! # The shapes
//! - **Hover**: a constant position.
//! - **Steps**: piecewise-constant set-points; all derivatives are 0 (the controller sees
//!   true steps, as a user's set-point list would give it).
//! - **Quintic**: `from + (to − from)·s((t − t0)/T)` per axis with the C² quintic
//!   s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ of spec §4.6 ([`crate::reference::quintic`]).
//! - **Circle**: `center + R·(cos θ, sin θ, 0)` with θ(t) = phase + σ·Θ(t), σ = +1
//!   counter-clockwise (seen from +z), −1 clockwise.
//! - **Figure-eight**: the 1:2 Lissajous curve `x = cx + a·sin Θ`, `y = cy + (b/2)·sin 2Θ`,
//!   `z = cz`. It passes through its centre at Θ = kπ.
//! - **MinJerk**: the minimum-jerk spline through waypoints at given times (below).
//!
//! # The ramp of the periodic shapes
//! With ω = 2π/period and ramp duration T_r ≥ 0, the phase angle Θ(t) has the rate
//! Θ̇(t) = ω·s(t/T_r) with the same quintic s, i.e. for 0 ≤ t ≤ T_r
//! Θ(t) = ω·T_r·S(t/T_r), S(u) = ∫₀ᵘ s = 5u⁴/2 − 3u⁵ + u⁶, and Θ(t) = ω·(t − T_r/2) after
//! (S(1) = 1/2); Θ = 0 for t ≤ 0. Because s, s′ and s″ are continuous on ℝ (s′ = s″ = 0 at
//! τ = 0 and 1), Θ̇, Θ̈ and Θ⃛ are continuous, hence so are the velocity `R·Θ̇·t̂` and the
//! acceleration `R·(Θ̈·t̂ − Θ̇²·n̂)` (t̂, n̂ the unit tangent and inward normal), and at t = 0 both
//! are 0: the vehicle starts at rest at the start point. T_r = 0 is the plain periodic motion
//! (a velocity step at t = 0).
//!
//! # Minimum-jerk splines
//! Minimising ∫|x⃛|² dt subject to x(tᵢ) = wᵢ and rest at both ends has the Euler–Lagrange
//! equation x⁽⁶⁾ = 0 (Flash & Hogan 1985): the solution is a quintic on every segment. The
//! cost needs x ∈ H³, so x, ẋ, ẍ are continuous at the knots, and the natural conditions of
//! the free knot derivatives (integration by parts twice) make x⃛ and x⁽⁴⁾ continuous too: the
//! spline is C⁴, with x⁽⁵⁾ jumping at the knots (the multiplier of the position constraint).
//! Per axis and with N segments the 6N coefficients solve the 6N linear equations: 2N
//! positions, 4 end conditions (ẋ = ẍ = 0 at t₀ and t_N) and 4(N − 1) continuity conditions.
//! Each segment is written in the normalised time u = (t − tᵢ)/hᵢ ∈ [0, 1] (so the matrix
//! entries are O(1)) and the system is solved by Gaussian elimination with partial pivoting
//! (the band structure makes most eliminations trivial, and those are skipped).
//!
//! # Yaw
//! [`Yaw::Constant`] holds ψ_d. [`Yaw::Velocity`] points the nose along the horizontal
//! velocity, ψ_d = atan2(ẏ_d, ẋ_d), unwrapped continuously:
//! - quintic: the constant direction of the move, atan2(Δy, Δx);
//! - circle: θ + σπ/2 (the tangent), continuous by construction;
//! - figure-eight: the tangent direction h(Θ) = atan2(b·cos 2Θ, a·cos Θ), unwrapped by taking
//!   the branch in (−2π, −π) for cos Θ < 0 and b·cos 2Θ > 0 (the only arc where the principal
//!   value would jump); h is 2π-periodic (the two lobes turn opposite ways) and defined even at
//!   the ramp start (the tangent dp/dΘ never vanishes);
//! - min-jerk: atan2 of the velocity, unwrapped against a table of the unwrapped heading
//!   sampled [`HEADING_SAMPLES`] times per segment; where the horizontal speed is below
//!   [`HEADING_MIN_SPEED`] (the rest ends, and a reversal through a knot) the table's value is
//!   held and ψ̇_d = ψ̈_d = 0.
//!
//! Hover and steps do not move horizontally, so `Velocity` is rejected for them.

use crate::reference::quintic;
use pmabc_core::control::{Ref3, Reference};
use std::f64::consts::{PI, TAU};

/// Horizontal speed [m/s] below which the velocity heading of a min-jerk spline is held:
/// atan2 of a vector of 1 mm/s is no longer a meaningful heading, and ψ̇ = (v×a)/|v|² would
/// grow without bound as |v| → 0.
pub const HEADING_MIN_SPEED: f64 = 1e-3;
/// Samples per segment of the unwrapped heading table of a min-jerk spline \[1\]: the heading
/// changes by far less than π between samples for any spline whose speed stays above
/// [`HEADING_MIN_SPEED`] and whose curvature is moderate, so the nearest branch is the right one.
pub const HEADING_SAMPLES: usize = 256;
/// Most waypoints of a min-jerk spline \[1\]: the dense 6(N − 1)-square system stays below
/// 3 MB and its solution well below a second.
pub const MAX_WAYPOINTS: usize = 100;

/// A problem with a trajectory: the field (relative to the trajectory), its value and what is
/// allowed.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryError {
    /// Field path relative to the trajectory (`radius`, `times[2]`, `waypoints[1][0]`, `yaw`).
    pub field: String,
    /// The offending value, as text.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl std::fmt::Display for TrajectoryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {} is not allowed (must be {})",
            self.field, self.value, self.allowed
        )
    }
}

impl std::error::Error for TrajectoryError {}

/// How ψ_d is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Yaw {
    /// A constant ψ_d \[rad\].
    Constant(f64),
    /// Along the horizontal velocity, unwrapped continuously (see the module docs).
    Velocity,
}

impl Default for Yaw {
    fn default() -> Self {
        Yaw::Constant(0.0)
    }
}

/// The ramped phase angle of the periodic shapes (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase {
    /// ω = 2π/period [rad/s].
    pub omega: f64,
    /// Ramp duration T_r \[s\] (0: none).
    pub ramp: f64,
}

impl Phase {
    /// Θ, Θ̇, Θ̈ at `t` \[s\].
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let (w, tr) = (self.omega, self.ramp);
        if tr <= 0.0 {
            return (w * t, w, 0.0);
        }
        if t <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if t >= tr {
            return (w * (t - 0.5 * tr), w, 0.0);
        }
        let u = t / tr;
        let (s, sd, _) = quintic(u);
        let u4 = u * u * u * u;
        let big_s = u4 * (2.5 - 3.0 * u + u * u);
        (w * tr * big_s, w * s, w * sd / tr)
    }
}

/// One axis of a min-jerk spline: per segment the six coefficients of x(u), u ∈ [0, 1].
#[derive(Clone, Debug, PartialEq)]
struct Spline1 {
    coef: Vec<[f64; 6]>,
}

/// The minimum-jerk spline through waypoints (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct MinJerk {
    times: Vec<f64>,
    axes: [Spline1; 3],
    /// The last waypoint, held exactly after t_N.
    end: [f64; 3],
}

impl MinJerk {
    /// Build the spline through `waypoints` \[m\] at `times` \[s\]: at least 2 waypoints (at most
    /// [`MAX_WAYPOINTS`]), as many times, strictly increasing, the first ≥ 0, all finite.
    pub fn new(waypoints: &[[f64; 3]], times: &[f64]) -> Result<Self, TrajectoryError> {
        let n = waypoints.len();
        if !(2..=MAX_WAYPOINTS).contains(&n) {
            return Err(err(
                "waypoints",
                format!("a list of {n}"),
                format!("a list of at least 2 and at most {MAX_WAYPOINTS} waypoints"),
            ));
        }
        if times.len() != n {
            return Err(err(
                "times",
                format!("a list of {}", times.len()),
                format!("a list of one time per waypoint ({n})"),
            ));
        }
        for (i, w) in waypoints.iter().enumerate() {
            for (j, v) in w.iter().enumerate() {
                if !v.is_finite() {
                    return Err(err(&format!("waypoints[{i}][{j}]"), fmt(*v), "finite"));
                }
            }
        }
        for (i, &t) in times.iter().enumerate() {
            let ok = t.is_finite() && if i == 0 { t >= 0.0 } else { t > times[i - 1] };
            if !ok {
                let allowed = if i == 0 {
                    "finite and >= 0".to_owned()
                } else {
                    format!("finite and > times[{}] = {}", i - 1, fmt(times[i - 1]))
                };
                return Err(err(&format!("times[{i}]"), fmt(t), allowed));
            }
        }
        let h: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        let axis = |k: usize| {
            let w: Vec<f64> = waypoints.iter().map(|p| p[k]).collect();
            solve_axis(&w, &h)
        };
        let mut axes = [axis(0), axis(1), axis(2)];
        // x_i(0) = w_i is one of the equations; write it exactly (the solve leaves rounding
        // errors of a few ulps), so the spline passes through every waypoint bit-exactly.
        for (k, ax) in axes.iter_mut().enumerate() {
            for (c, w) in ax.coef.iter_mut().zip(waypoints) {
                c[0] = w[k];
            }
        }
        if axes
            .iter()
            .any(|a| a.coef.iter().flatten().any(|c| !c.is_finite()))
        {
            return Err(err(
                "times",
                "(these times)",
                "spaced so that the spline system is solvable (no segment negligibly short)",
            ));
        }
        Ok(Self {
            times: times.to_vec(),
            axes,
            end: waypoints[n - 1],
        })
    }

    /// The knot times \[s\].
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Position and its first five time derivatives per axis of segment `seg`'s polynomial at
    /// time `t` \[s\], also outside the segment (extrapolated), which gives the left and right
    /// limits at a knot.
    pub fn segment_derivatives(&self, seg: usize, t: f64) -> [[f64; 6]; 3] {
        let seg = seg.min(self.times.len() - 2);
        let h = self.times[seg + 1] - self.times[seg];
        let u = (t - self.times[seg]) / h;
        let mut out = [[0.0; 6]; 3];
        for (k, ax) in self.axes.iter().enumerate() {
            let c = &ax.coef[seg];
            let mut scale = 1.0;
            for m in 0..6 {
                // d^m/du^m of Σ c_j u^j by Horner, then d/dt = (1/h) d/du.
                let mut acc = 0.0;
                for j in (m..6).rev() {
                    acc = acc * u + c[j] * falling(j, m);
                }
                out[k][m] = acc * scale;
                scale /= h;
            }
        }
        out
    }

    /// Position, velocity, acceleration and jerk per axis at `t` \[s\] (rest outside the knots).
    fn eval(&self, t: f64) -> [[f64; 4]; 3] {
        let (t0, tn) = (self.times[0], self.times[self.times.len() - 1]);
        let mut out = [[0.0; 4]; 3];
        if t <= t0 || t >= tn {
            for k in 0..3 {
                out[k][0] = if t <= t0 {
                    self.axes[k].coef[0][0]
                } else {
                    self.end[k]
                };
            }
            return out;
        }
        let seg = self.times.partition_point(|&x| x <= t).saturating_sub(1);
        let seg = seg.min(self.times.len() - 2);
        let h = self.times[seg + 1] - self.times[seg];
        let u = (t - self.times[seg]) / h;
        for k in 0..3 {
            let c = &self.axes[k].coef[seg];
            let p = horner(c, u);
            let v = c[1] + u * (2.0 * c[2] + u * (3.0 * c[3] + u * (4.0 * c[4] + u * 5.0 * c[5])));
            let a = 2.0 * c[2] + u * (6.0 * c[3] + u * (12.0 * c[4] + u * 20.0 * c[5]));
            let j = 6.0 * c[3] + u * (24.0 * c[4] + u * 60.0 * c[5]);
            out[k] = [p, v / h, a / (h * h), j / (h * h * h)];
        }
        out
    }
}

/// j·(j−1)·…·(j−m+1).
fn falling(j: usize, m: usize) -> f64 {
    (0..m).map(|i| (j - i) as f64).product()
}

fn horner(c: &[f64; 6], u: f64) -> f64 {
    c[0] + u * (c[1] + u * (c[2] + u * (c[3] + u * (c[4] + u * c[5]))))
}

/// Coefficients of the per-segment quintics x_i(u) = Σ c_j u^j, u = (t − t_i)/h_i.
fn solve_axis(w: &[f64], h: &[f64]) -> Spline1 {
    let ns = h.len();
    let n = 6 * ns;
    let mut a = vec![0.0; n * n];
    let mut b = vec![0.0; n];
    let mut row = 0;
    // Row helper: d^m x_i/du^m at u ∈ {0, 1}, times `scale`, into column block i.
    let put = |a: &mut [f64], row: usize, seg: usize, m: usize, u: f64, scale: f64| {
        for j in m..6 {
            let pow = if u == 0.0 {
                if j == m {
                    1.0
                } else {
                    0.0
                }
            } else {
                1.0
            };
            a[row * n + 6 * seg + j] += scale * falling(j, m) * pow;
        }
    };
    // Start at rest: ẋ = ẍ = 0 at u = 0 of segment 0.
    for m in 1..=2 {
        put(&mut a, row, 0, m, 0.0, 1.0);
        row += 1;
    }
    for i in 0..ns {
        put(&mut a, row, i, 0, 0.0, 1.0);
        b[row] = w[i];
        row += 1;
        put(&mut a, row, i, 0, 1.0, 1.0);
        b[row] = w[i + 1];
        row += 1;
        if i + 1 < ns {
            // d^m x/dt^m continuous: x_i^(m)(1)/h_i^m = x_{i+1}^(m)(0)/h_{i+1}^m, multiplied
            // by h_i^m so that the entries stay O(1) for any segment lengths.
            for m in 1..=4 {
                let r = (h[i] / h[i + 1]).powi(m as i32);
                put(&mut a, row, i, m, 1.0, 1.0);
                put(&mut a, row, i + 1, m, 0.0, -r);
                row += 1;
            }
        }
    }
    // End at rest.
    for m in 1..=2 {
        put(&mut a, row, ns - 1, m, 1.0, 1.0);
        row += 1;
    }
    debug_assert_eq!(row, n);
    let x = gauss(a, b, n);
    Spline1 {
        coef: x
            .chunks_exact(6)
            .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]])
            .collect(),
    }
}

/// Solve the dense n×n system by Gaussian elimination with partial pivoting; a singular
/// system gives non-finite values (rejected by the caller).
fn gauss(mut a: Vec<f64>, mut b: Vec<f64>, n: usize) -> Vec<f64> {
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs()))
            .unwrap_or(k);
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            b.swap(k, p);
        }
        let piv = a[k * n + k];
        if piv == 0.0 {
            return vec![f64::NAN; n];
        }
        for i in k + 1..n {
            let f = a[i * n + k] / piv;
            if f == 0.0 {
                continue; // outside the band
            }
            for j in k..n {
                a[i * n + j] -= f * a[k * n + j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k * n + j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k * n + k];
    }
    x
}

/// The geometric shape of a trajectory, with its timing.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A constant position \[m\].
    Hover {
        /// Position \[m\].
        position: [f64; 3],
    },
    /// Piecewise-constant set-points: from `steps[i].0` \[s\] on, `steps[i].1` \[m\]; before the
    /// first time, the first position.
    Steps {
        /// (time \[s\], position \[m\]), strictly increasing times ≥ 0.
        steps: Vec<(f64, [f64; 3])>,
    },
    /// Rest-to-rest quintic move per axis.
    Quintic {
        /// Start position \[m\].
        from: [f64; 3],
        /// End position \[m\].
        to: [f64; 3],
        /// Start time \[s\].
        t0: f64,
        /// Duration \[s\] (> 0).
        duration: f64,
    },
    /// A horizontal circle.
    Circle {
        /// Centre \[m\].
        center: [f64; 3],
        /// Radius R \[m\] (> 0).
        radius: f64,
        /// Angle of the start point from the centre \[rad\].
        phase: f64,
        /// Clockwise seen from +z (σ = −1) instead of counter-clockwise.
        clockwise: bool,
        /// The ramped phase angle (period, ramp).
        timing: Phase,
    },
    /// The 1:2 Lissajous figure-eight `x = cx + a·sin Θ`, `y = cy + (b/2)·sin 2Θ`.
    FigureEight {
        /// Centre \[m\].
        center: [f64; 3],
        /// Half-width along x \[m\] (> 0).
        a: f64,
        /// Half-height along y is b/2 \[m\] (b > 0).
        b: f64,
        /// The ramped phase angle (period, ramp).
        timing: Phase,
    },
    /// The minimum-jerk spline through waypoints.
    MinJerk(MinJerk),
}

/// A validated trajectory with its yaw rule.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    shape: Shape,
    yaw: Yaw,
    /// Unwrapped heading samples of a min-jerk spline with velocity yaw (else empty).
    heading: Vec<f64>,
}

fn fmt(v: f64) -> String {
    format!("{v}")
}

fn err(field: &str, value: impl Into<String>, allowed: impl Into<String>) -> TrajectoryError {
    TrajectoryError {
        field: field.to_owned(),
        value: value.into(),
        allowed: allowed.into(),
    }
}

fn finite3(field: &str, p: &[f64; 3]) -> Result<(), TrajectoryError> {
    match p.iter().position(|v| !v.is_finite()) {
        Some(j) => Err(err(&format!("{field}[{j}]"), fmt(p[j]), "finite")),
        None => Ok(()),
    }
}

fn positive(field: &str, v: f64) -> Result<(), TrajectoryError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(field, fmt(v), "finite and > 0"))
    }
}

/// The ramped phase angle of a period \[s\] (ω = 2π/period) and ramp \[s\], validated.
fn phase(period: f64, ramp: f64) -> Result<Phase, TrajectoryError> {
    positive("period", period)?;
    if !(ramp.is_finite() && ramp >= 0.0) {
        return Err(err("ramp", fmt(ramp), "finite and >= 0"));
    }
    Ok(Phase {
        omega: TAU / period,
        ramp,
    })
}

impl Trajectory {
    /// Validate a shape and yaw rule (see [`Trajectory::hover`] and friends for the usual
    /// constructors). Fails naming the field.
    pub fn new(shape: Shape, yaw: Yaw) -> Result<Self, TrajectoryError> {
        match &shape {
            Shape::Hover { position } => finite3("position", position)?,
            Shape::Steps { steps } => {
                if steps.is_empty() {
                    return Err(err("steps", "[]", "at least one step"));
                }
                for (i, (t, p)) in steps.iter().enumerate() {
                    let ok = t.is_finite()
                        && if i == 0 {
                            *t >= 0.0
                        } else {
                            *t > steps[i - 1].0
                        };
                    if !ok {
                        return Err(err(
                            &format!("steps[{i}].t"),
                            fmt(*t),
                            if i == 0 {
                                "finite and >= 0".to_owned()
                            } else {
                                format!("finite and > steps[{}].t = {}", i - 1, fmt(steps[i - 1].0))
                            },
                        ));
                    }
                    finite3(&format!("steps[{i}].position"), p)?;
                }
            }
            Shape::Quintic {
                from,
                to,
                t0,
                duration,
            } => {
                finite3("from", from)?;
                finite3("to", to)?;
                if !t0.is_finite() {
                    return Err(err("t0", fmt(*t0), "finite"));
                }
                positive("duration", *duration)?;
            }
            Shape::Circle {
                center,
                radius,
                phase,
                timing,
                ..
            } => {
                finite3("center", center)?;
                positive("radius", *radius)?;
                if !phase.is_finite() {
                    return Err(err("phase", fmt(*phase), "finite"));
                }
                check_timing(timing)?;
            }
            Shape::FigureEight {
                center,
                a,
                b,
                timing,
            } => {
                finite3("center", center)?;
                positive("a", *a)?;
                positive("b", *b)?;
                check_timing(timing)?;
            }
            Shape::MinJerk(_) => {}
        }
        match yaw {
            Yaw::Constant(v) if !v.is_finite() => return Err(err("yaw.value", fmt(v), "finite")),
            Yaw::Velocity => {
                let still = match &shape {
                    Shape::Hover { .. } | Shape::Steps { .. } => true,
                    Shape::Quintic { from, to, .. } => from[0] == to[0] && from[1] == to[1],
                    Shape::MinJerk(m) => {
                        let p0 = m.eval(m.times[0]);
                        (0..m.times.len()).all(|i| {
                            let p = m.eval(m.times[i]);
                            p[0][0] == p0[0][0] && p[1][0] == p0[1][0]
                        })
                    }
                    _ => false,
                };
                if still {
                    return Err(err(
                        "yaw",
                        "{ kind = \"velocity\" }",
                        "a constant: this trajectory does not move horizontally, so it has no heading",
                    ));
                }
            }
            Yaw::Constant(_) => {}
        }
        let heading = match (&shape, yaw) {
            (Shape::MinJerk(m), Yaw::Velocity) => heading_table(m),
            _ => Vec::new(),
        };
        Ok(Self {
            shape,
            yaw,
            heading,
        })
    }

    /// A hover at `position` \[m\] with constant yaw ψ_d \[rad\].
    pub fn hover(position: [f64; 3], yaw: f64) -> Result<Self, TrajectoryError> {
        Self::new(Shape::Hover { position }, Yaw::Constant(yaw))
    }

    /// A circle: centre \[m\], radius \[m\], period \[s\], start angle \[rad\], direction, ramp \[s\].
    pub fn circle(
        center: [f64; 3],
        radius: f64,
        period: f64,
        phase0: f64,
        clockwise: bool,
        ramp: f64,
        yaw: Yaw,
    ) -> Result<Self, TrajectoryError> {
        let timing = phase(period, ramp)?;
        Self::new(
            Shape::Circle {
                center,
                radius,
                phase: phase0,
                clockwise,
                timing,
            },
            yaw,
        )
    }

    /// A figure-eight: centre \[m\], a \[m\], b \[m\], period \[s\], ramp \[s\].
    pub fn figure_eight(
        center: [f64; 3],
        a: f64,
        b: f64,
        period: f64,
        ramp: f64,
        yaw: Yaw,
    ) -> Result<Self, TrajectoryError> {
        let timing = phase(period, ramp)?;
        Self::new(
            Shape::FigureEight {
                center,
                a,
                b,
                timing,
            },
            yaw,
        )
    }

    /// The minimum-jerk spline through `waypoints` \[m\] at `times` \[s\].
    pub fn min_jerk(
        waypoints: &[[f64; 3]],
        times: &[f64],
        yaw: Yaw,
    ) -> Result<Self, TrajectoryError> {
        Self::new(Shape::MinJerk(MinJerk::new(waypoints, times)?), yaw)
    }

    /// The shape.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The yaw rule.
    pub fn yaw(&self) -> Yaw {
        self.yaw
    }

    /// Position, velocity and acceleration per axis at `t` \[s\].
    pub fn position(&self, t: f64) -> [Ref3; 3] {
        match &self.shape {
            Shape::Hover { position } => position.map(Ref3::hold),
            Shape::Steps { steps } => {
                let i = steps.partition_point(|s| s.0 <= t).saturating_sub(1);
                steps[i].1.map(Ref3::hold)
            }
            Shape::Quintic {
                from,
                to,
                t0,
                duration,
            } => {
                let (s, sd, sdd) = quintic((t - t0) / duration);
                std::array::from_fn(|k| {
                    let d = to[k] - from[k];
                    Ref3 {
                        r: from[k] + d * s,
                        rd: d * sd / duration,
                        rdd: d * sdd / (duration * duration),
                    }
                })
            }
            Shape::Circle {
                center,
                radius,
                phase,
                clockwise,
                timing,
            } => {
                let sg = if *clockwise { -1.0 } else { 1.0 };
                let (th, thd, thdd) = timing.eval(t);
                let (s, c) = libm::sincos(phase + sg * th);
                let (w, wd) = (sg * thd, sg * thdd);
                let r = *radius;
                [
                    Ref3 {
                        r: center[0] + r * c,
                        rd: -r * w * s,
                        rdd: -r * (wd * s + w * w * c),
                    },
                    Ref3 {
                        r: center[1] + r * s,
                        rd: r * w * c,
                        rdd: r * (wd * c - w * w * s),
                    },
                    Ref3::hold(center[2]),
                ]
            }
            Shape::FigureEight {
                center,
                a,
                b,
                timing,
            } => {
                let (th, w, wd) = timing.eval(t);
                let (s1, c1) = libm::sincos(th);
                let (s2, c2) = libm::sincos(2.0 * th);
                // x = a sin Θ: ẋ = a cos Θ·Θ̇, ẍ = a(cos Θ·Θ̈ − sin Θ·Θ̇²);
                // y = (b/2) sin 2Θ: ẏ = b cos 2Θ·Θ̇, ÿ = b(cos 2Θ·Θ̈ − 2 sin 2Θ·Θ̇²).
                [
                    Ref3 {
                        r: center[0] + a * s1,
                        rd: a * c1 * w,
                        rdd: a * (c1 * wd - s1 * w * w),
                    },
                    Ref3 {
                        r: center[1] + 0.5 * b * s2,
                        rd: b * c2 * w,
                        rdd: b * (c2 * wd - 2.0 * s2 * w * w),
                    },
                    Ref3::hold(center[2]),
                ]
            }
            Shape::MinJerk(m) => {
                let e = m.eval(t);
                e.map(|p| Ref3 {
                    r: p[0],
                    rd: p[1],
                    rdd: p[2],
                })
            }
        }
    }

    /// ψ_d and its first two derivatives at `t` \[s\].
    pub fn yaw_at(&self, t: f64) -> Ref3 {
        match self.yaw {
            Yaw::Constant(v) => Ref3::hold(v),
            Yaw::Velocity => match &self.shape {
                Shape::Quintic { from, to, .. } => {
                    Ref3::hold(libm::atan2(to[1] - from[1], to[0] - from[0]))
                }
                Shape::Circle {
                    phase,
                    clockwise,
                    timing,
                    ..
                } => {
                    let sg = if *clockwise { -1.0 } else { 1.0 };
                    let (th, thd, thdd) = timing.eval(t);
                    Ref3 {
                        r: phase + sg * th + sg * 0.5 * PI,
                        rd: sg * thd,
                        rdd: sg * thdd,
                    }
                }
                Shape::FigureEight { a, b, timing, .. } => {
                    let (th, w, wd) = timing.eval(t);
                    let (h, hp, hpp) = eight_heading(*a, *b, th);
                    Ref3 {
                        r: h,
                        rd: hp * w,
                        rdd: hpp * w * w + hp * wd,
                    }
                }
                Shape::MinJerk(m) => self.min_jerk_heading(m, t),
                // Rejected by `new`.
                Shape::Hover { .. } | Shape::Steps { .. } => Ref3::default(),
            },
        }
    }

    fn min_jerk_heading(&self, m: &MinJerk, t: f64) -> Ref3 {
        let held = Ref3::hold(table_at(&self.heading, m, t));
        let (t0, tn) = (m.times[0], m.times[m.times.len() - 1]);
        if t <= t0 || t >= tn {
            return held;
        }
        let e = m.eval(t);
        let ([vx, ax, jx], [vy, ay, jy]) =
            ([e[0][1], e[0][2], e[0][3]], [e[1][1], e[1][2], e[1][3]]);
        let s2 = vx * vx + vy * vy;
        if s2 < HEADING_MIN_SPEED * HEADING_MIN_SPEED {
            return held;
        }
        let p = libm::atan2(vy, vx);
        let r = p + TAU * ((held.r - p) / TAU).round();
        // ψ = atan2(vy, vx): ψ̇ = (v×a)/|v|², ψ̈ = ((v×j)|v|² − (v×a)·2(v·a))/|v|⁴.
        let cross_a = vx * ay - vy * ax;
        let cross_j = vx * jy - vy * jx;
        let dot = vx * ax + vy * ay;
        Ref3 {
            r,
            rd: cross_a / s2,
            rdd: (cross_j * s2 - 2.0 * cross_a * dot) / (s2 * s2),
        }
    }

    /// The controller's reference at `t` \[s\]: x, y (`xy`), z and ψ; φ_d = θ_d = 0 (the
    /// position loop supplies them).
    pub fn eval(&self, t: f64) -> Reference {
        let [x, y, z] = self.position(t);
        Reference {
            z,
            psi: self.yaw_at(t),
            xy: Some([x, y]),
            ..Default::default()
        }
    }

    /// Only the position part of [`Trajectory::eval`] (ψ left at 0), for the fly-away check.
    pub fn eval_position(&self, t: f64) -> Reference {
        let [x, y, z] = self.position(t);
        Reference {
            z,
            xy: Some([x, y]),
            ..Default::default()
        }
    }
}

fn check_timing(p: &Phase) -> Result<(), TrajectoryError> {
    if !(p.omega.is_finite() && p.omega > 0.0) {
        return Err(err("period", fmt(TAU / p.omega), "finite and > 0"));
    }
    if !(p.ramp.is_finite() && p.ramp >= 0.0) {
        return Err(err("ramp", fmt(p.ramp), "finite and >= 0"));
    }
    Ok(())
}

/// The unwrapped tangent heading h(Θ) of the figure-eight and dh/dΘ, d²h/dΘ² (module docs).
fn eight_heading(a: f64, b: f64, th: f64) -> (f64, f64, f64) {
    let (s1, c1) = libm::sincos(th);
    let (s2, c2) = libm::sincos(2.0 * th);
    // Tangent T = dp/dΘ = (a cos Θ, b cos 2Θ); T′ and T″.
    let (tx, ty) = (a * c1, b * c2);
    let (tx1, ty1) = (-a * s1, -2.0 * b * s2);
    let (tx2, ty2) = (-a * c1, -4.0 * b * c2);
    let mut h = libm::atan2(ty, tx);
    if c1 < 0.0 && h > 0.0 {
        h -= TAU;
    }
    // D = |T|² ≥ min over Θ > 0 (T = 0 would need cos Θ = cos 2Θ = 0 at once, impossible).
    let d = tx * tx + ty * ty;
    let n = tx * ty1 - ty * tx1;
    let n1 = tx * ty2 - ty * tx2;
    let d1 = 2.0 * (tx * tx1 + ty * ty1);
    (h, n / d, (n1 * d - n * d1) / (d * d))
}

/// The unwrapped velocity heading of a min-jerk spline sampled on a uniform grid per
/// segment; below [`HEADING_MIN_SPEED`] the last heading is held (the first valid one before
/// any).
fn heading_table(m: &MinJerk) -> Vec<f64> {
    let ns = m.times.len() - 1;
    let k = HEADING_SAMPLES;
    let mut raw: Vec<Option<f64>> = Vec::with_capacity(ns * k + 1);
    for i in 0..ns {
        let (ta, tb) = (m.times[i], m.times[i + 1]);
        for j in 0..k {
            let t = ta + (tb - ta) * j as f64 / k as f64;
            raw.push(speed_heading(m, t));
        }
    }
    raw.push(None);
    let first = raw.iter().flatten().next().copied().unwrap_or(0.0);
    let mut out = Vec::with_capacity(raw.len());
    let mut prev = first;
    for r in raw {
        if let Some(p) = r {
            prev = p + TAU * ((prev - p) / TAU).round();
        }
        out.push(prev);
    }
    out
}

fn speed_heading(m: &MinJerk, t: f64) -> Option<f64> {
    let e = m.eval(t);
    let (vx, vy) = (e[0][1], e[1][1]);
    (libm::hypot(vx, vy) >= HEADING_MIN_SPEED).then(|| libm::atan2(vy, vx))
}

/// Linear interpolation of the heading table at `t`.
fn table_at(tab: &[f64], m: &MinJerk, t: f64) -> f64 {
    let Some(&last) = tab.last() else {
        return 0.0;
    };
    let (t0, tn) = (m.times[0], m.times[m.times.len() - 1]);
    if t <= t0 {
        return tab[0];
    }
    if t >= tn {
        return last;
    }
    let seg = m
        .times
        .partition_point(|&x| x <= t)
        .saturating_sub(1)
        .min(m.times.len() - 2);
    let (ta, tb) = (m.times[seg], m.times[seg + 1]);
    let f = (t - ta) / (tb - ta) * HEADING_SAMPLES as f64;
    let j = (f.floor() as usize).min(HEADING_SAMPLES - 1);
    let i = seg * HEADING_SAMPLES + j;
    let w = f - j as f64;
    tab[i] + w * (tab[i + 1] - tab[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_phase_matches_its_closed_form_at_the_ends() {
        // Θ(T_r) = ω·T_r·S(1) = ω·T_r/2, the value of the linear branch there.
        let p = Phase {
            omega: 2.0,
            ramp: 3.0,
        };
        let (th, w, wd) = p.eval(3.0);
        assert!((th - 3.0).abs() < 1e-12 && (w - 2.0).abs() < 1e-12 && wd.abs() < 1e-12);
        assert_eq!(p.eval(0.0), (0.0, 0.0, 0.0));
    }

    #[test]
    fn a_two_point_min_jerk_is_the_rest_to_rest_quintic() {
        // With two waypoints the spline is the unique quintic with rest at both ends: s(τ).
        let m = MinJerk::new(&[[0.0; 3], [2.0, -1.0, 0.5]], &[1.0, 3.0]).unwrap();
        for &t in &[1.3, 2.0, 2.7] {
            let (s, _, _) = quintic((t - 1.0) / 2.0);
            let e = m.eval(t);
            assert!((e[0][0] - 2.0 * s).abs() < 1e-12);
            assert!((e[1][0] + s).abs() < 1e-12);
        }
    }
}
