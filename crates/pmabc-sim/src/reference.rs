//! Reference trajectories with analytic first and second derivatives (spec §4.6).

use crate::config::{QuinticStep, References, Signal};
use pmabc_core::control::{Ref3, Reference};

/// The C² quintic s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and its first two derivatives, τ clamped to
/// [0, 1] (spec §4.6): s(0) = 0, s(1) = 1, s′ = s″ = 0 at both ends.
pub fn quintic(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let t3 = t2 * t;
    let s = t3 * (10.0 - 15.0 * t + 6.0 * t2);
    if tau <= 0.0 || tau >= 1.0 {
        return (s, 0.0, 0.0);
    }
    let sd = 30.0 * t2 * (1.0 - 2.0 * t + t2);
    let sdd = 60.0 * t * (1.0 - 3.0 * t + 2.0 * t2);
    (s, sd, sdd)
}

fn quintic_step(q: &QuinticStep, t: f64) -> Ref3 {
    let (s, sd, sdd) = quintic((t - q.t0) / q.duration);
    let d = q.to - q.from;
    Ref3 {
        r: q.from + d * s,
        rd: d * sd / q.duration,
        rdd: d * sdd / (q.duration * q.duration),
    }
}

impl Signal {
    /// Value and derivatives at time `t` \[s\].
    #[inline(always)]
    pub fn eval(&self, t: f64) -> Ref3 {
        match self {
            Signal::Constant(c) => Ref3::hold(*c),
            Signal::Sine {
                amplitude,
                omega,
                phase,
                offset,
            } => {
                let (s, c) = libm::sincos(omega * t + phase);
                Ref3 {
                    r: offset + amplitude * s,
                    rd: amplitude * omega * c,
                    rdd: -amplitude * omega * omega * s,
                }
            }
            Signal::Quintic(steps) => match steps.iter().rev().find(|q| q.t0 <= t) {
                Some(q) => quintic_step(q, t),
                None => Ref3::hold(steps.first().map_or(0.0, |q| q.from)),
            },
        }
    }
}

impl References {
    /// True when the position loop (44) flies: a position reference or a trajectory is set.
    pub fn has_position(&self) -> bool {
        self.position.is_some() || self.trajectory.is_some()
    }

    /// Only the position references z_d and (x_d, y_d) at time `t` \[s\] (the attitude fields
    /// are left at 0): what the runner's fly-away check needs, without the attitude sines.
    pub fn eval_position(&self, t: f64) -> Reference {
        if let Some(tr) = &self.trajectory {
            return tr.eval_position(t);
        }
        Reference {
            z: self.z.eval(t),
            xy: self.position.as_ref().map(|[x, y]| [x.eval(t), y.eval(t)]),
            ..Default::default()
        }
    }

    /// The controller's reference at time `t` \[s\].
    pub fn eval(&self, t: f64) -> Reference {
        if let Some(tr) = &self.trajectory {
            return tr.eval(t);
        }
        Reference {
            z: self.z.eval(t),
            phi: self.phi.eval(t),
            theta: self.theta.eval(t),
            psi: self.psi.eval(t),
            xy: self.position.as_ref().map(|[x, y]| [x.eval(t), y.eval(t)]),
        }
    }

    /// [`References::eval`] written into `out` field by field (every field is overwritten;
    /// the closed loop's per-stage-time cache fills its slots in place).
    #[inline]
    pub fn eval_into(&self, t: f64, out: &mut Reference) {
        if let Some(tr) = &self.trajectory {
            *out = tr.eval(t);
            return;
        }
        out.z = self.z.eval(t);
        out.phi = self.phi.eval(t);
        out.theta = self.theta.eval(t);
        out.psi = self.psi.eval(t);
        out.xy = self.position.as_ref().map(|[x, y]| [x.eval(t), y.eval(t)]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_derivatives_match_finite_differences() {
        let h = 1e-6;
        for &tau in &[0.1, 0.37, 0.5, 0.81] {
            let (s0, sd, sdd) = quintic(tau);
            let (sp, sdp, _) = quintic(tau + h);
            let (sm, sdm, _) = quintic(tau - h);
            assert!(((sp - sm) / (2.0 * h) - sd).abs() < 1e-8);
            assert!(((sdp - sdm) / (2.0 * h) - sdd).abs() < 1e-6);
            assert!(s0 > 0.0 && s0 < 1.0);
        }
        assert_eq!(quintic(0.0).0, 0.0);
        assert_eq!(quintic(1.0).0, 1.0);
        assert_eq!(quintic(0.5).0, 0.5);
    }
}
