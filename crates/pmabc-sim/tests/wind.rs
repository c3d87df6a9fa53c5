//! Wind: Dryden turbulence statistics (variance and autocorrelation against MIL-F-8785C's
//! spectra over a long seeded run), reproducibility, the exact deterministic components and
//! the drag force through the closed loop.
// Expected values use std's (the C library's) functions: independent of the libm the crate
// uses by policy (clippy.toml), which is the point of an expected value.
#![allow(clippy::disallowed_methods)]
// Index loops mirror the u, v, w subscripts.
#![allow(clippy::needless_range_loop)]

use pmabc_core::model::idx;
use pmabc_sim::closed_loop::ClosedLoop;
use pmabc_sim::runner::{run, AnyLaw, Observer, StepView};
use pmabc_sim::scenario::{load, Overrides};
use pmabc_sim::wind::{
    stream_seed, to_body, Drag, Dryden, DrydenState, Gust, Wind, WindSine, WindState, WIND_STREAM,
};
use std::f64::consts::PI;

/// σ = (1.0, 0.8, 0.6) m/s, L = (20, 20, 10) m, V = 10 m/s: correlation times L/V of 2, 2, 1 s.
fn dryden() -> Dryden {
    Dryden {
        sigma: [1.0, 0.8, 0.6],
        length: [20.0, 20.0, 10.0],
        airspeed: 10.0,
        rate_hz: None,
    }
}

/// `n` steps of dt, every component recorded.
fn series(d: &Dryden, dt: f64, n: usize, seed: u64) -> [Vec<f64>; 3] {
    let mut g = DrydenState::new(d, dt, seed);
    let mut out = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    for _ in 0..n {
        let v = g.velocity();
        for i in 0..3 {
            out[i].push(v[i]);
        }
        g.step();
    }
    out
}

/// Sample autocovariance at a lag (zero-mean process: the mean is known to be 0).
fn autocov(x: &[f64], lag: usize) -> f64 {
    let n = x.len() - lag;
    x[..n]
        .iter()
        .zip(&x[lag..])
        .map(|(a, b)| a * b)
        .sum::<f64>()
        / n as f64
}

#[test]
fn dryden_variance_and_autocorrelation_match_mil_f_8785c() {
    // The exact discretisation is exact for any dt, so a coarse dt = 0.01 s (≪ L/V) keeps the
    // run cheap: T = 4·10⁴ s = 2·10⁴ correlation times of u.
    let d = dryden();
    let dt = 0.01;
    let n = 4_000_000;
    let t_total = n as f64 * dt;
    let x = series(&d, dt, n, 7);
    for axis in 0..3 {
        let tc = d.length[axis] / d.airspeed;
        let s2 = d.sigma[axis] * d.sigma[axis];
        // Tolerance from the estimator's own variance: for a stationary Gaussian process the
        // sample autocovariance over T has Var ≈ (1/T)∫[R(s)² + R(s+τ)R(s−τ)] ds ≤ (2/T)∫R² ds,
        // and ∫R² ds = σ⁴·T_c for u (R = σ²e^{−|s|/T_c}) and (5/8)σ⁴T_c for v, w
        // (R = σ²(1 − |s|/(2T_c))e^{−|s|/T_c}). That is T/(2T_c) independent samples for u.
        // Four standard deviations of the bound (a false failure about once in 10⁴ seeds).
        let int_r2 = if axis == 0 { 1.0 } else { 5.0 / 8.0 } * s2 * s2 * tc;
        let tol = 4.0 * (2.0 * int_r2 / t_total).sqrt();
        let var = autocov(&x[axis], 0);
        assert!(
            (var - s2).abs() < tol,
            "axis {axis}: variance {var} vs σ² = {s2} (tol {tol})"
        );
        // Spectrum shape through the autocorrelation: exp(−Vτ/L) for u and
        // (1 − Vτ/(2L))exp(−Vτ/L) for v, w (MIL-HDBK-1797 Dryden form), at τ = T_c/2, T_c, 2T_c
        // (R_v vanishes at 2T_c where the first-order exponential would still be 0.135σ²).
        for mult in [0.5, 1.0, 2.0] {
            let tau = mult * tc;
            let lag = (tau / dt).round() as usize;
            let r = autocov(&x[axis], lag);
            let expect = match axis {
                0 => s2 * (-mult).exp(),
                _ => s2 * (1.0 - 0.5 * mult) * (-mult).exp(),
            };
            assert!((expect - d.autocorrelation(axis, tau)).abs() < 1e-12);
            assert!(
                (r - expect).abs() < tol,
                "axis {axis}, τ = {tau}: R̂ = {r} vs {expect} (tol {tol})"
            );
        }
    }
}

#[test]
fn dryden_is_reproducible_from_the_seed_and_independent_of_dt_resolution() {
    let d = dryden();
    let a = series(&d, 1e-3, 1000, 1);
    let b = series(&d, 1e-3, 1000, 1);
    let c = series(&d, 1e-3, 1000, 2);
    assert_eq!(a, b, "same seed, same sequence (bit for bit)");
    for i in 0..3 {
        assert!(a[i].iter().zip(&c[i]).all(|(x, y)| x != y), "axis {i}");
    }
    // The run's stream is derived from the master seed and the wind's tag, and differs from
    // the master seed used directly.
    assert_ne!(stream_seed(0, WIND_STREAM), 0);
    let w = Wind {
        dryden: Some(d),
        ..Default::default()
    };
    let mut ws = WindState::new(&w, 1e-3, 5);
    let mut g = DrydenState::new(&d, 1e-3, stream_seed(5, WIND_STREAM));
    for _ in 0..10 {
        assert_eq!(ws.advance(0.0), g.velocity());
        g.step();
    }
}

#[test]
fn with_its_clock_the_turbulence_is_the_same_at_every_step() {
    // The clock's definition (wind.rs, "Discretisation"): at 1 kHz the generator advances by
    // the exact update over 1 ms at t = 1, 2, 3 ... ms and holds in between, so at dt = 1e-4
    // (10 steps per tick) and dt = 2.5e-5 (40 steps per tick) the wind at the same instant is
    // the same number, and at the ticks it is the sequence of a generator stepped at 1 ms.
    let d = Dryden {
        rate_hz: Some(1000.0),
        ..dryden()
    };
    let w = Wind {
        dryden: Some(d),
        ..Default::default()
    };
    let history = |dt: f64, steps: usize| {
        let mut s = WindState::new(&w, dt, 3);
        (0..steps)
            .map(|k| s.advance(k as f64 * dt))
            .collect::<Vec<_>>()
    };
    let coarse = history(1e-4, 10_000);
    let fine = history(2.5e-5, 40_000);
    for (k, c) in coarse.iter().enumerate() {
        assert_eq!(*c, fine[4 * k], "step {k}");
    }
    let mut g = DrydenState::new(&d, 1e-3, stream_seed(3, WIND_STREAM));
    for (k, c) in coarse.iter().enumerate() {
        if k > 0 && k % 10 == 0 {
            g.step();
        }
        assert_eq!(
            *c,
            g.velocity(),
            "step {k}: held between ticks, a 1 ms step at each"
        );
    }
    // Without the clock the same seed at a quarter of the step is another history.
    let free = Wind {
        dryden: Some(dryden()),
        ..Default::default()
    };
    let mut a = WindState::new(&free, 1e-4, 3);
    let mut b = WindState::new(&free, 2.5e-5, 3);
    let (mut va, mut vb) = (a.advance(0.0), b.advance(0.0));
    for k in 1..=1000u32 {
        va = a.advance(f64::from(k) * 1e-4);
        for j in 1..=4 {
            vb = b.advance(f64::from(4 * (k - 1) + j) * 2.5e-5);
        }
    }
    assert_ne!(va, vb);
}

#[test]
fn dryden_is_exact_for_a_step_as_long_as_the_correlation_time() {
    // One step of Δt = T_c (a step Euler could not take: it would give R(T_c) = 0) from the
    // stationary start must still have the analytic lag-T_c correlation. Averaging u₁·u₀ over
    // many independent stationary starts gives σ²e^{−1}: 20000 seeds, tolerance 4σ²·√(2/20000)
    // (the product of two unit-correlated Gaussians has variance ≤ 2σ⁴).
    let d = Dryden {
        sigma: [2.0, 1.0, 1.0],
        length: [10.0, 10.0, 10.0],
        airspeed: 10.0,
        rate_hz: None,
    };
    let m = 20_000;
    let mut s = [0.0; 3];
    for seed in 0..m {
        let mut g = DrydenState::new(&d, 1.0, seed);
        let v0 = g.velocity();
        g.step();
        let v1 = g.velocity();
        for i in 0..3 {
            s[i] += v0[i] * v1[i];
        }
    }
    let tol = 4.0 * (2.0 / m as f64).sqrt();
    let r_u = s[0] / m as f64 / 4.0;
    assert!((r_u - (-1f64).exp()).abs() < tol, "{r_u}");
    // v and w: R(T_c)/σ² = (1 − 1/2)e^{−1}.
    for i in 1..3 {
        let r = s[i] / m as f64;
        assert!((r - 0.5 * (-1f64).exp()).abs() < tol, "axis {i}: {r}");
    }
}

#[test]
fn gust_and_sine_are_exact() {
    let g = Gust {
        t_start: 3.0,
        duration: 1.0,
        amplitude: [3.0, -2.0, 1.0],
    };
    // (A/2)(1 − cos(2πτ/T)): 0 at both ends, A at mid-gust (cos π = −1 exactly), A/2 at T/4.
    assert_eq!(g.eval(2.999), [0.0; 3]);
    assert_eq!(g.eval(3.0), [0.0; 3]);
    assert_eq!(g.eval(3.5), [3.0, -2.0, 1.0]);
    let q = g.eval(3.25);
    for (v, a) in q.iter().zip(g.amplitude) {
        assert!((v - a / 2.0).abs() < 1e-15, "{v}");
    }
    assert!(g.eval(4.0).iter().all(|v| v.abs() < 1e-15));
    assert_eq!(g.eval(4.001), [0.0; 3]);
    let w = Wind {
        mean: [1.0, 0.5, 0.0],
        sine: Some(WindSine {
            amplitude: [0.5, 0.0, 0.2],
            omega: 2.0,
            phase: 0.25,
        }),
        gusts: vec![g],
        ..Default::default()
    };
    for t in [0.0, 0.7, 3.5, 9.0] {
        let s = (2.0 * t + 0.25f64).sin();
        let gust = if t == 3.5 { [3.0, -2.0, 1.0] } else { [0.0; 3] };
        let expect = [1.0 + 0.5 * s + gust[0], 0.5 + gust[1], 0.2 * s + gust[2]];
        assert_eq!(w.deterministic(t), expect, "t = {t}");
    }
}

#[test]
fn linear_drag_at_rest_is_d_times_w_and_zero_moving_with_the_air() {
    let w = Wind {
        drag: Drag::Linear {
            coefficient: [0.3, 0.4, 0.5],
        },
        ..Default::default()
    };
    let air = [2.0, -1.0, 0.5];
    let rest = [0.0; 12];
    let (f, tq) = w.force_torque(&rest, &air);
    assert_eq!(f, [0.6, -0.4, 0.25]);
    assert_eq!(tq, [0.0; 3]);
    let mut drift = [0.0; 12];
    drift[idx::VX] = air[0];
    drift[idx::VY] = air[1];
    drift[idx::VZ] = air[2];
    assert_eq!(w.force_torque(&drift, &air).0, [0.0; 3]);
    // Quadratic: F = −C|v_r|v_r; at rest in a (3, 4, 0) m/s wind |v_r| = 5.
    let q = Wind {
        drag: Drag::Quadratic {
            coefficient: [0.01; 3],
        },
        ..Default::default()
    };
    let fq = q.force_torque(&rest, &[3.0, 4.0, 0.0]).0;
    for (a, b) in fq.iter().zip([0.15, 0.2, 0.0]) {
        assert!((a - b).abs() < 1e-16, "{fq:?}");
    }
    // Torque r_cp × F_body: level and ψ = 0, so F_body = F; r = (0, 0, 0.1) m above the
    // centre of mass and F = (Fx, 0, 0) give τ = (0, 0.1·Fx, 0).
    let t = Wind {
        r_cp: [0.0, 0.0, 0.1],
        ..w.clone()
    };
    let (f, tq) = t.force_torque(&rest, &[2.0, 0.0, 0.0]);
    assert_eq!(f, [0.6, 0.0, 0.0]);
    assert!((tq[1] - 0.06).abs() < 1e-16 && tq[0] == 0.0 && tq[2] == 0.0);
    // Yawed by 90°: inertial x is body −y.
    let fb = to_body(0.0, 0.0, PI / 2.0, &[1.0, 0.0, 0.0]);
    assert!(fb[0].abs() < 1e-16 && (fb[1] + 1.0).abs() < 1e-16);
}

fn s1_with(extra: &str, duration: f64) -> pmabc_sim::config::SimConfig {
    let src = pmabc_sim::scenario::builtin("S1").unwrap().source;
    let text = format!("{src}\n{extra}");
    let o = Overrides {
        duration: Some(duration),
        ..Default::default()
    };
    load(&text, "test", &o)
        .unwrap_or_else(|e| panic!("{e}"))
        .config
}

#[test]
fn the_drag_reaches_the_plant_through_the_closed_loop() {
    let cfg = s1_with(
        "[disturbances.wind]\nmean = [2.0, -1.0, 0.0]\ndrag = { kind = \"linear\", coefficient = [0.3, 0.3, 0.5] }\n",
        1.0,
    );
    let law = AnyLaw::build(&cfg).unwrap();
    let mut cl = ClosedLoop::new(&cfg, &law);
    cl.env.wind = Some([2.0, -1.0, 0.0]);
    let x = pmabc_sim::closed_loop::join(&cfg.initial_state, &law_init(&law));
    let (d, cap) = cl.eval(0.0, &x);
    assert_eq!(cap.ext.force, [0.6, -0.3, 0.0]);
    // ẍ = F/m at rest and level (no thrust component along x): 0.6 N / 1.5 kg.
    assert!((d[idx::VX] - 0.6 / 1.5).abs() < 1e-15, "{}", d[idx::VX]);
}

fn law_init(l: &AnyLaw) -> pmabc_core::control::CtrlState {
    use pmabc_core::control::ControlLaw;
    l.initial_state()
}

/// Records x and the wind-induced force at every step.
#[derive(Default)]
struct Trace {
    x: Vec<f64>,
    fx: Vec<f64>,
}

impl Observer for Trace {
    fn observe(&mut self, v: &StepView<'_>) {
        self.x.push(v.x[idx::X]);
        self.fx.push(v.cap.ext.force[0]);
    }
}

#[test]
fn a_turbulent_run_is_reproducible_and_the_seed_matters() {
    let wind = "[disturbances.wind]\nmean = [2.0, 0.0, 0.0]\n[disturbances.wind.dryden]\nkind = \"low_altitude\"\nw20 = 5.0\naltitude = 10.0\nairspeed = 5.0\n";
    let go = |seed: u64| {
        let mut cfg = s1_with(wind, 0.5);
        cfg.seed = seed;
        let mut t = Trace::default();
        let r = {
            let mut o: [&mut dyn Observer; 1] = [&mut t];
            run(&cfg, &mut o).unwrap()
        };
        assert!(r.status.is_ok(), "{}", r.status);
        t
    };
    let (a, b, c) = (go(0), go(0), go(1));
    assert_eq!(a.x, b.x);
    assert_eq!(a.fx, b.fx);
    assert_ne!(a.fx, c.fx);
}

#[test]
fn turbulence_axes_turn_with_the_mean_wind() {
    // MIL-F-8785C low altitude: u along the mean wind, v across it (to its left), w up. The
    // same seed with the mean wind along +x and along +y (and −x) gives the same u, v, w,
    // turned by the heading: a rotation, so only its rounding differs (≤ 1e-15 of σ).
    let d = dryden();
    let along = |mean: [f64; 3]| {
        let w = Wind {
            mean,
            dryden: Some(d),
            ..Default::default()
        };
        let mut s = WindState::new(&w, 1e-3, 9);
        (0..200)
            .map(|_| {
                let v = s.advance(0.0);
                [v[0] - mean[0], v[1] - mean[1], v[2] - mean[2]]
            })
            .collect::<Vec<_>>()
    };
    let x = along([2.0, 0.0, 0.0]);
    let y = along([0.0, 3.0, 0.0]);
    let back = along([-2.0, 0.0, 0.0]);
    let diag = along([1.0, 1.0, 0.0]);
    let tol = 1e-12;
    for k in 0..200 {
        let [u, v, w] = x[k];
        // Heading +y: u → +y, v → −x.
        assert!(
            (y[k][1] - u).abs() < tol && (y[k][0] + v).abs() < tol,
            "{k}"
        );
        assert_eq!(y[k][2], w);
        // Heading −x: u → −x, v → −y.
        assert!((back[k][0] + u).abs() < tol && (back[k][1] + v).abs() < tol);
        // Heading 45°: u along (1, 1)/√2.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((diag[k][0] - h * (u - v)).abs() < tol && (diag[k][1] - h * (u + v)).abs() < tol);
    }
    // No mean wind, or a purely vertical one: the inertial axes, as along +x (the series
    // differ only by the rounding of adding and removing the mean).
    for mean in [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]] {
        let z = along(mean);
        for k in 0..200 {
            for i in 0..3 {
                assert!((z[k][i] - x[k][i]).abs() < tol, "{mean:?} {k} {i}");
            }
        }
    }
}
