//! Disturbances and events (spec §4.2-4.4): the sinusoid (45), the recoil pulse, the payload
//! schedule on integer step indices, and user force/torque injections.

use crate::config::{Disturbances, Injection, PayloadEvent, Recoil, RecoilAxes, Sinusoid};
use pmabc_core::model::{ExternalInputs, PlantState, VehicleParams};
use std::f64::consts::PI;

impl Sinusoid {
    /// Eq. (45): ϱᵢ(t) = aᵢ·sin(ωt + phase) [rad/s²].
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let s = libm::sin(self.omega * t + self.phase);
        [
            self.amplitude[0] * s,
            self.amplitude[1] * s,
            self.amplitude[2] * s,
        ]
    }
}

impl Recoil {
    /// Unit-integral half-sine shape p(t) = (π/(2T_r))·sin(π(t − t_r)/T_r) on [t_r, t_r + T_r]
    /// [1/s]; ∫p dt = 1, and p starts and ends at 0 (spec §4.3).
    pub fn shape(&self, t: f64) -> f64 {
        let tau = t - self.t0;
        if tau < 0.0 || tau > self.width {
            0.0
        } else {
            PI / (2.0 * self.width) * libm::sin(PI * tau / self.width)
        }
    }

    /// Axis weights (w_φ, w_θ).
    pub fn weights(&self) -> [f64; 2] {
        match self.axes {
            RecoilAxes::Both => [1.0, 1.0],
            RecoilAxes::SingleGun { azimuth } => [libm::sin(azimuth), libm::cos(azimuth)],
        }
    }

    /// Recoil decelerations d = Qχ on roll and pitch [rad/s²] (spec §4.3):
    /// d_axis = s_r·w_axis·Δω_axis·p(t), Δω_axis = h_g·m_g·v_g/I_axis.
    pub fn angular(&self, v: &VehicleParams, t: f64) -> [f64; 2] {
        let p = self.shape(t);
        if p == 0.0 {
            return [0.0; 2];
        }
        let w = self.weights();
        [
            self.severity * w[0] * v.recoil_delta_omega(v.ix) * p,
            self.severity * w[1] * v.recoil_delta_omega(v.iy) * p,
        ]
    }

    /// Translational kick −s_r·J·p(t) along the barrel (J = m_g·v_g) in the inertial frame,
    /// with the barrel along body x rotated by the azimuth and the current yaw ψ \[N\].
    ///
    /// The azimuth is measured from +x_b toward −y_b: a barrel along (cos az, −sin az, 0)_b at
    /// height h_g above the centre of mass, pushed back by −J, takes the angular impulse
    /// h_g e_z × (−J)(cos az, −sin az, 0) = −h_g·J·(sin az, cos az, 0), which is the spec's
    /// decelerating split w_φ = sin az, w_θ = cos az (§4.3); measured toward +y_b the kick
    /// would belong to the mirror-image gun (audit of 15 December). The barrel is taken
    /// level (the kick turns with ψ only), as the spec's "add −(J/m)·pulse to ẍ" reads.
    pub fn force(&self, v: &VehicleParams, psi: f64, t: f64) -> [f64; 3] {
        if !self.translational {
            return [0.0; 3];
        }
        let p = self.shape(t);
        let az = match self.axes {
            RecoilAxes::Both => 0.0,
            RecoilAxes::SingleGun { azimuth } => azimuth,
        };
        let j = self.severity * v.m_g * v.v_g * p;
        let (s, c) = libm::sincos(psi - az);
        [-j * c, -j * s, 0.0]
    }
}

impl Injection {
    /// Whether the injection acts at time t: t_start ≤ t < t_end.
    pub fn active(&self, t: f64) -> bool {
        t >= self.t_start && t < self.t_end
    }
}

/// The payload mass as a function of the integer step index (spec §4.4): an event at time
/// t_e takes effect from the first step that starts at or after it, k_e = ⌈t_e/dt⌉, so a jump
/// falls exactly on a step boundary and never on an accumulated floating-point time. m(t_k)
/// is evaluated at the left end of each step, and m = m_after exactly when t_k ≥ t_e; an
/// event time that is a grid point written in decimal (0.7 s at dt = 1e-4: 0.7/1e-4 =
/// 6999.999…) is its grid point, by a relative tolerance of 1e-12 on t_e/dt.
#[derive(Clone, Debug, PartialEq)]
pub struct PayloadSchedule {
    initial: f64,
    steps: Vec<(u64, f64)>,
}

/// k_e = ⌈t_e/dt⌉ with the grid tolerance of [`PayloadSchedule`] (t_e ≥ 0).
pub fn event_step(t_e: f64, dt: f64) -> u64 {
    let q = t_e / dt;
    // 1e-12 relative: far above the rounding of t_e/dt (t_e and dt each within half an ulp
    // of their decimal values, the division another half: ≈ 3e-16 relative), far below one
    // step for any run (an hour at dt = 1e-5 is 3.6e8 steps: 3.6e-4 of a step).
    (q - 1e-12 * q.max(1.0)).ceil().max(0.0) as u64
}

impl PayloadSchedule {
    /// Build from the events (any order) and the step dt \[s\].
    pub fn new(initial: f64, events: &[PayloadEvent], dt: f64) -> Self {
        let mut steps: Vec<(u64, f64)> = events
            .iter()
            .map(|e| (event_step(e.t, dt), e.mass))
            .collect();
        steps.sort_by_key(|s| s.0);
        Self { initial, steps }
    }

    /// Payload mass m_p during step k (from t_k to t_{k+1}) \[kg\].
    pub fn mass_at_step(&self, k: u64) -> f64 {
        self.steps
            .iter()
            .rev()
            .find(|(ks, _)| *ks <= k)
            .map_or(self.initial, |s| s.1)
    }

    /// Step indices at which the mass changes.
    pub fn event_steps(&self) -> impl Iterator<Item = u64> + '_ {
        self.steps.iter().map(|s| s.0)
    }
}

/// The fire-control hold windows `[t_r, t_r + T_r + hold]` of every shot, merged where they
/// overlap and walked with a cursor, since the runner asks at increasing step times only.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct HoldSchedule {
    windows: Vec<(f64, f64)>,
    next: usize,
}

impl HoldSchedule {
    /// The windows of a run's shots (none when `fire_hold` is absent).
    pub fn new(d: &Disturbances) -> Self {
        let Some(hold) = d.fire_hold else {
            return Self::default();
        };
        let mut w: Vec<(f64, f64)> = d
            .recoil
            .iter()
            .map(|r| (r.t0, r.t0 + r.width + hold))
            .collect();
        w.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut windows: Vec<(f64, f64)> = Vec::with_capacity(w.len());
        for (a, b) in w {
            match windows.last_mut() {
                Some(last) if a <= last.1 => last.1 = last.1.max(b),
                _ => windows.push((a, b)),
            }
        }
        Self { windows, next: 0 }
    }

    /// Whether the estimates are held during the step starting at `t` \[s\]; `t` must not
    /// decrease from one call to the next.
    pub fn held_at(&mut self, t: f64) -> bool {
        while self.next < self.windows.len() && self.windows[self.next].1 < t {
            self.next += 1;
        }
        self.windows
            .get(self.next)
            .is_some_and(|&(a, b)| a <= t && t <= b)
    }
}

impl Disturbances {
    /// Everything acting on the plant at stage time `t` \[s\] in plant state `x`.
    pub fn external(&self, v: &VehicleParams, x: &PlantState, t: f64) -> ExternalInputs {
        self.external_with_sinusoid(v, x, t, self.sinusoid.as_ref().map(|s| s.eval(t)))
    }

    /// [`Disturbances::external`] given the eq. (45) sinusoid's value at `t` (`None` when
    /// there is no sinusoid), so that a caller evaluating several states at one time (RK4's
    /// two middle stages share t + h/2) computes the sine once. Bit-identical to `external`.
    #[inline(always)]
    pub fn external_with_sinusoid(
        &self,
        v: &VehicleParams,
        x: &PlantState,
        t: f64,
        sinusoid: Option<[f64; 3]>,
    ) -> ExternalInputs {
        let psi = x[pmabc_core::model::idx::PSI];
        let mut ext = ExternalInputs::default();
        if let Some(rho) = sinusoid {
            ext.rho = rho;
        }
        for r in &self.recoil {
            let d = r.angular(v, t);
            ext.recoil[0] += d[0];
            ext.recoil[1] += d[1];
            let f = r.force(v, psi, t);
            for i in 0..3 {
                ext.force[i] += f[i];
            }
        }
        for c in &self.custom.0 {
            let e = c.external(t, x);
            for i in 0..3 {
                ext.rho[i] += e.rho[i];
                ext.force[i] += e.force[i];
                ext.torque[i] += e.torque[i];
            }
            ext.recoil[0] += e.recoil[0];
            ext.recoil[1] += e.recoil[1];
        }
        for inj in &self.injections {
            if inj.active(t) {
                for i in 0..3 {
                    ext.force[i] += inj.force[i];
                    ext.torque[i] += inj.torque[i];
                }
            }
        }
        ext
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_single_guns_kick_and_its_angular_impulse_belong_to_the_same_barrel() {
        use crate::config::{Recoil, RecoilAxes};
        use pmabc_core::model::VehicleParams;
        // Torque of the kick about the centre of mass, r × F with r = h_g e_z, against the
        // sign of the angular decelerations d = (d_φ, d_θ) (both subtracted in (1)): the
        // body torque of the kick must point along −(d_φ, d_θ) for every azimuth.
        let v = VehicleParams::table1();
        for az in [0.3f64, 1.2, -0.7, 2.5] {
            let r = Recoil {
                t0: 0.0,
                width: 0.01,
                severity: 1.0,
                axes: RecoilAxes::SingleGun { azimuth: az },
                translational: true,
            };
            let (t, psi) = (0.005, 0.0);
            let f = r.force(&v, psi, t);
            let d = r.angular(&v, t);
            // At ψ = 0 the inertial and body horizontal axes agree: τ = h_g(−F_y, F_x).
            let tau = [-f[1], f[0]];
            let dot = tau[0] * -d[0] + tau[1] * -d[1];
            let norms = libm::hypot(tau[0], tau[1]) * libm::hypot(d[0], d[1]);
            assert!(
                (dot / norms - 1.0).abs() < 1e-12,
                "az {az}: τ {tau:?}, d {d:?}"
            );
        }
    }

    #[test]
    fn a_payload_event_takes_effect_at_the_first_step_at_or_after_it() {
        use super::event_step;
        // spec §4.4: m(t_k) = m_after exactly when t_k ≥ t_e.
        assert_eq!(event_step(2.0, 1e-4), 20_000);
        assert_eq!(event_step(2.00003, 1e-4), 20_001); // between grid points: the next one
        assert_eq!(event_step(2.00007, 1e-4), 20_001);
        assert_eq!(event_step(0.7, 1e-4), 7_000); // 0.7/1e-4 = 6999.999… is a grid point
        assert_eq!(event_step(0.0, 1e-4), 0);
        assert_eq!(event_step(3600.0, 1e-5), 360_000_000);
        assert_eq!(event_step(3600.00001, 1e-5), 360_000_001);
    }

    use super::*;

    fn shot(t0: f64, width: f64) -> Recoil {
        Recoil {
            t0,
            width,
            severity: 1.0,
            axes: RecoilAxes::Both,
            translational: false,
        }
    }

    #[test]
    fn hold_windows_cover_each_shot_and_its_settle_time_and_merge_overlaps() {
        // GIVEN shots at 1 s and 5 s (10 ms pulses) and one at 1.2 s whose window overlaps
        // the first, listed out of order, with a 0.3 s hold.
        let d = Disturbances {
            recoil: vec![shot(5.0, 0.01), shot(1.0, 0.01), shot(1.2, 0.01)],
            fire_hold: Some(0.3),
            ..Default::default()
        };
        let mut h = HoldSchedule::new(&d);
        // THEN the windows are [1, 1.51] (merged) and [5, 5.31], closed at both ends.
        let expect = |t: f64| (1.0..=1.51).contains(&t) || (5.0..=5.31).contains(&t);
        for k in 0..70_000u64 {
            let t = k as f64 * 1e-4;
            assert_eq!(h.held_at(t), expect(t), "t = {t}");
        }
        // Without `fire_hold` nothing is ever held.
        let mut none = HoldSchedule::new(&Disturbances {
            fire_hold: None,
            ..d
        });
        assert!(!(0..100).any(|k| none.held_at(k as f64 * 0.1)));
    }

    #[test]
    fn recoil_impulse_is_severity_times_delta_omega() {
        let v = VehicleParams::table1();
        let r = Recoil {
            t0: 0.4,
            width: 0.01,
            severity: 1.0,
            axes: RecoilAxes::Both,
            translational: false,
        };
        // Simpson's rule over the pulse: exact to ~1e-10 for a half sine with 1000 panels.
        let n = 1000;
        let h = r.width / n as f64;
        let mut s = 0.0;
        for i in 0..=n {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            s += w * r.angular(&v, r.t0 + i as f64 * h)[0];
        }
        let impulse = s * h / 3.0;
        assert!((impulse - 24.55).abs() < 0.01, "{impulse}");
        // Peak 32.8 rad/s²·I ... the spec quotes the peak torque: I·π·Δω/(2T) = 32.8 N·m.
        let peak = v.ix * r.angular(&v, 0.405)[0];
        assert!((peak - 32.8).abs() < 0.1, "{peak}");
    }

    #[test]
    fn payload_applies_at_rounded_step_index() {
        // dt = 0.3 ms is not a binary fraction: 2.0/3e-4 = 6666.67 → step 6667.
        let s = PayloadSchedule::new(
            0.0,
            &[
                PayloadEvent { t: 2.0, mass: 1.0 },
                PayloadEvent { t: 5.0, mass: 0.0 },
            ],
            3e-4,
        );
        assert_eq!(s.mass_at_step(6666), 0.0);
        assert_eq!(s.mass_at_step(6667), 1.0);
        assert_eq!(s.mass_at_step(16666), 1.0);
        assert_eq!(s.mass_at_step(16667), 0.0);
    }
}
