//! The check of a stopped run at a quarter of its step (`pmabc_sim::step_check`): a stop the
//! step caused is told apart from a stop of the closed loop's solution, each shown here by an
//! independent reason (the solution's convergence as dt falls, and the paper's recoil peak).

use pmabc_core::model::idx;
use pmabc_sim::config::{IntegratorConfig, SimConfig};
use pmabc_sim::runner::{run, ExitStatus, Observer, StepView};
use pmabc_sim::scenario::builtin;
use pmabc_sim::step_check::{check_step, StepVerdict, DIVISOR};

fn s1() -> SimConfig {
    builtin("S1").unwrap().scenario().resolve().unwrap()
}

/// S1 starting 0.09 rad off in roll: the gyroscopic adaptation mode (step_check.rs module
/// docs) is too fast for RK4 at the spec's 1e-4 s.
fn s1_rolled(dt: f64, duration: f64) -> SimConfig {
    let mut c = s1();
    c.initial_state[idx::PHI] = -0.09;
    c.dt = dt;
    c.duration = duration;
    c
}

/// The largest |φ̇| a run reaches.
#[derive(Default)]
struct MaxRollRate(f64);
impl Observer for MaxRollRate {
    fn observe(&mut self, v: &StepView<'_>) {
        self.0 = self.0.max(v.x[idx::DPHI].abs());
    }
}

/// The stop of the rolled S1 at 1e-4 s (an over-spin in roll after a millisecond).
fn rolled_stop() -> ExitStatus {
    ExitStatus::OverSpin {
        var: "dphi",
        value: 1e6,
        limit: 100.0,
        t: 0.001,
    }
}

/// `c`'s check of `stop` is `not_comparable`, and nothing was flown for it.
fn assert_not_flown(c: &SimConfig, stop: &ExitStatus) {
    let check = check_step(c, stop).unwrap();
    assert_eq!(check.verdict, StepVerdict::NotComparable, "{check:?}");
    assert!(check.status.is_none() && check.horizon == 0.0, "{check:?}");
}

fn max_roll_rate(c: &SimConfig) -> (ExitStatus, f64) {
    let mut m = MaxRollRate::default();
    let r = run(c, &mut [&mut m]).unwrap();
    (r.status, m.0)
}

#[test]
fn a_stop_the_step_caused_is_classified_step_size() {
    let duration = 0.05;
    let coarse = s1_rolled(1e-4, duration);
    let (status, _) = max_roll_rate(&coarse);
    assert_eq!(status.kind(), "over_spin", "{status}");
    assert!(status.time().unwrap() < 0.005, "{status}");

    // The independent reason: the closed loop's solution does not stop. Flown at two finer
    // steps, it completes, and its largest roll rate agrees between them to 1 % (RK4's error
    // falls 16-fold from one to the other), at a few rad/s: nowhere near the 100 rad/s limit.
    let (s_a, w_a) = max_roll_rate(&s1_rolled(2.5e-5, duration));
    let (s_b, w_b) = max_roll_rate(&s1_rolled(1.25e-5, duration));
    assert!(s_a.is_ok() && s_b.is_ok(), "{s_a}; {s_b}");
    assert!((w_a - w_b).abs() <= 0.01 * w_b, "{w_a} vs {w_b}");
    assert!(w_b < 20.0, "{w_b}");

    let c = check_step(&coarse, &status).expect("a stopped RK4 run is checked");
    assert_eq!(c.verdict, StepVerdict::StepSize, "{c:?}");
    assert_eq!(c.dt(), 1e-4 / DIVISOR);
    assert!(
        c.status.as_ref().is_some_and(ExitStatus::is_ok) && c.horizon > status.time().unwrap(),
        "{c:?}"
    );
    assert!(c.note().contains("step size"), "{}", c.note());
}

#[test]
fn a_stop_of_the_solution_is_classified_converged() {
    // S1's roll reference starts at φ̇_d(0) = 0.2π ≈ 0.63 rad/s (φ_d = 0.2 sin πt) while the
    // vehicle starts at rest, so its roll rate rises through 0.5 rad/s within the first
    // 0.1 s as it catches up (α = −c₁z_a + φ̇_d, c_φ1 = 20 1/s): the solution itself crosses
    // a 0.5 rad/s rate limit, transversally.
    let mut c = s1();
    c.duration = 0.3;
    c.limits.rate = 0.5;
    let status = run(&c, &mut []).unwrap().status;
    assert_eq!(status.kind(), "over_spin", "{status}");
    let t = status.time().unwrap();
    assert!(t > 0.0 && t < 0.1, "{status}");

    let check = check_step(&c, &status).unwrap();
    assert_eq!(check.verdict, StepVerdict::Converged, "{check:?}");
    let t_check = check.status.as_ref().and_then(ExitStatus::time).unwrap();
    assert!((t_check - t).abs() <= 2.0 * c.dt, "{t_check} vs {t}");
    assert!(check.note().contains("closed loop's"), "{}", check.note());
}

#[test]
fn completed_and_adaptive_runs_are_not_checked() {
    let c = s1();
    assert!(check_step(&c, &ExitStatus::Ok).is_none());
    // Dormand–Prince controls its own error: a quarter of its output interval says nothing.
    let mut d = s1_rolled(1e-4, 0.01);
    d.integrator = IntegratorConfig::Dopri5 {
        rtol: 1e-6,
        atol: 1e-9,
    };
    let stop = ExitStatus::IntegratorFailure { t: 0.001 };
    assert!(check_step(&d, &stop).is_none());
}

#[test]
fn a_flight_whose_sensors_count_steps_is_not_compared_at_another_step() {
    use pmabc_sim::sensors::{Channel, SensorConfig};
    let noisy_rates = Channel {
        noise: 5e-3,
        ..Channel::default()
    };
    let mut groups = [Channel::default(); 4];
    groups[3] = noisy_rates;
    // Without a controller rate every step is a sample: at dt/4 the noise would be another
    // realisation with four times the bandwidth, so nothing is flown.
    let mut c = s1_rolled(1e-4, 0.05);
    c.sensors = Some(SensorConfig {
        groups,
        rate_hz: None,
        latency: 0,
        sample_hz: None,
        clocks: [None; 4],
        ..Default::default()
    });
    let stop = rolled_stop();
    assert_not_flown(&c, &stop);
    // So does a latency counted in steps, without any noise.
    let mut lag = c.clone();
    lag.sensors = Some(SensorConfig {
        groups: [Channel::default(); 4],
        rate_hz: None,
        latency: 2,
        sample_hz: None,
        clocks: [None; 4],
        ..Default::default()
    });
    assert_not_flown(&lag, &stop);
    // At a fixed controller rate the samples fall at the same times at every step (one
    // sample per 4 steps at dt/4 instead of one per step), and the check flies.
    let mut held = c.clone();
    held.sensors = Some(SensorConfig {
        groups,
        rate_hz: Some(1e4),
        latency: 0,
        sample_hz: None,
        clocks: [None; 4],
        ..Default::default()
    });
    let flown = check_step(&held, &stop).unwrap();
    assert_ne!(flown.verdict, StepVerdict::NotComparable, "{flown:?}");
    assert!(flown.status.is_some() && flown.horizon > 0.0, "{flown:?}");
    // So does the law as flight code at that rate: its Euler period is the controller's, not
    // the step, so the flights at dt/4 are the same system.
    let mut code = held.clone();
    if let Some(s) = code.sensors.as_mut() {
        s.update = pmabc_sim::sensors::LawUpdate::Discrete;
    }
    let flown = check_step(&code, &stop).unwrap();
    assert_ne!(flown.verdict, StepVerdict::NotComparable, "{flown:?}");
    assert!(flown.status.is_some() && flown.horizon > 0.0, "{flown:?}");
    // So do the sensors on their own clock with the controller in continuous time: the
    // noise and a latency of 2 samples are drawn and counted on the 10 kHz grid, the same at
    // 1e-4 s (a sample per step) and at dt/4 (one per 4 steps; tests/sensors.rs).
    for latency in [0, 2] {
        let mut clocked = c.clone();
        clocked.sensors = Some(SensorConfig {
            groups,
            rate_hz: None,
            latency,
            sample_hz: Some(1e4),
            clocks: [None; 4],
            ..Default::default()
        });
        let flown = check_step(&clocked, &stop).unwrap();
        assert_ne!(flown.verdict, StepVerdict::NotComparable, "{flown:?}");
        assert!(flown.status.is_some() && flown.horizon > 0.0, "{flown:?}");
    }
    // And so does the noisy group on a clock of its own (`sensors.rate.sample_hz`), with no
    // section clock: nothing else draws per step. A second noisy group left on the per-step
    // model makes the flight another system again.
    let mut own = [None; 4];
    own[3] = Some(pmabc_sim::sensors::GroupClock {
        sample_hz: 1e4,
        latency: 1,
    });
    let mut group_clock = c.clone();
    group_clock.sensors = Some(SensorConfig {
        groups,
        rate_hz: None,
        latency: 0,
        sample_hz: None,
        clocks: own,
        ..Default::default()
    });
    let flown = check_step(&group_clock, &stop).unwrap();
    assert_ne!(flown.verdict, StepVerdict::NotComparable, "{flown:?}");
    assert!(flown.status.is_some() && flown.horizon > 0.0, "{flown:?}");
    let mut mixed = group_clock.clone();
    if let Some(s) = mixed.sensors.as_mut() {
        s.groups[2] = noisy_rates;
    }
    assert_not_flown(&mixed, &stop);
}

#[test]
fn a_flight_in_dryden_turbulence_is_not_compared_at_another_step() {
    use pmabc_sim::wind::{Dryden, Wind, WindState};
    // The independent reason: the turbulence is drawn once per integration step (wind.rs,
    // "Discretisation"), so the same seed at dt/4 draws four times as many innovations and
    // gives another gust history. After 1 s (10⁴ steps at 1e-4 s, 4·10⁴ at 2.5e-5 s) the two
    // velocities differ by a sizeable fraction of σ, not by a discretisation error.
    let wind = Wind {
        dryden: Some(Dryden::low_altitude(5.0, 2.0, 1.0)),
        ..Wind::default()
    };
    let at_one_second = |dt: f64| {
        let mut s = WindState::new(&wind, dt, 7);
        let steps = (1.0 / dt).round() as u64;
        let mut w = s.advance(0.0);
        for k in 1..=steps {
            w = s.advance(k as f64 * dt);
        }
        w
    };
    let (coarse, fine) = (at_one_second(1e-4), at_one_second(1e-4 / DIVISOR));
    let sigma_w = 0.1 * 5.0;
    let gap = (0..3)
        .map(|i| (coarse[i] - fine[i]).abs())
        .fold(0.0, f64::max);
    assert!(gap > 0.05 * sigma_w, "{coarse:?} vs {fine:?}");

    // So a stopped run in that turbulence is another flight at dt/4: nothing is flown.
    let mut c = s1_rolled(1e-4, 0.05);
    c.wind = Some(wind.clone());
    let stop = rolled_stop();
    assert_not_flown(&c, &stop);
    // Without the turbulence (the mean, gusts and sinusoid are functions of time) it flies.
    let mut calm = c.clone();
    calm.wind = Some(Wind {
        mean: [1.0, 0.0, 0.0],
        ..Wind::default()
    });
    assert_ne!(
        check_step(&calm, &stop).unwrap().verdict,
        StepVerdict::NotComparable
    );
    // With the turbulence clock (1 kHz: 10 steps per tick at 1e-4 s, 40 at dt/4) the gusts
    // are the same at both steps (tests/wind.rs), and the check flies.
    let mut clocked = c.clone();
    clocked.wind = Some(Wind {
        dryden: Some(Dryden {
            rate_hz: Some(1000.0),
            ..Dryden::low_altitude(5.0, 2.0, 1.0)
        }),
        ..Wind::default()
    });
    let flown = check_step(&clocked, &stop).unwrap();
    assert_ne!(flown.verdict, StepVerdict::NotComparable, "{flown:?}");
    assert!(flown.status.is_some() && flown.horizon > 0.0, "{flown:?}");
}

#[test]
fn a_check_beyond_the_step_limit_is_not_flown() {
    // A run of 2e5 s at dt = 4e-4 s (5e8 steps, inside the scenario limit of 1e9) that stopped
    // at t = 1.5e5 s: its check would fly to 1.5e5·1.05 s at 1e-4 s, 1.6e9 steps, so it is
    // refused (and is answered at once: flying it would take hours).
    let c = s1_rolled(4e-4, 2e5);
    let late = ExitStatus::OverSpin {
        var: "dphi",
        value: 1e6,
        limit: 100.0,
        t: 1.5e5,
    };
    let check = check_step(&c, &late).unwrap();
    assert_eq!(check.verdict, StepVerdict::TooLong, "{check:?}");
    assert!(check.status.is_none(), "{check:?}");
    assert!((check.horizon - 1.5e5 * 1.05).abs() < 1e-6, "{check:?}");
    assert!(check.note().contains("1e9 steps"), "{}", check.note());
    assert_eq!(check.to_json()["verdict"], "too_long");
    // An early stop of the same run is checked as usual (to t = 0.001 + 20·4e-4 s: 90 steps).
    let early = check_step(&c, &rolled_stop()).unwrap();
    assert_ne!(early.verdict, StepVerdict::TooLong, "{early:?}");
    assert!(early.status.is_some(), "{early:?}");
}

#[test]
fn a_sampled_loop_is_checked_over_its_sampling_periods() {
    // S1 with a 1 kHz sample-and-hold controller and the rates on a 250 Hz clock of their own
    // (no noise): the loop diverges at every step (the independent reason: flown at dt/16 and
    // dt/64 it still stops), but later at a finer step, so twenty steps past the stop at
    // dt = 1e-4 (2 ms, half a sensor period) would have shown the flight at dt/4 passing it:
    // `step_size`. Three periods of the 4 ms rate clock show it stopping otherwise.
    use pmabc_sim::sensors::{GroupClock, SensorConfig};
    let mut c = s1();
    c.duration = 0.1;
    let mut clocks = [None; 4];
    clocks[3] = Some(GroupClock {
        sample_hz: 250.0,
        latency: 0,
    });
    c.sensors = Some(SensorConfig {
        rate_hz: Some(1000.0),
        clocks,
        ..Default::default()
    });
    assert_eq!(pmabc_sim::step_check::loop_delay(&c), 4e-3);
    let (stop, _) = max_roll_rate(&c);
    let t_stop = stop.time().expect("the sampled loop diverges");
    for div in [16.0, 64.0] {
        let mut fine = c.clone();
        fine.dt = c.dt / div;
        assert!(
            run(&fine, &mut []).unwrap().status.time().is_some(),
            "dt/{div}"
        );
    }
    let check = check_step(&c, &stop).unwrap();
    assert_eq!(check.verdict, StepVerdict::Inconclusive, "{check:?}");
    assert!(check.horizon >= t_stop + 3.0 * 4e-3 - 1e-12, "{check:?}");
}

/// The sensors of the 250 Hz flight of tools/reference/README.md ("Aside for the step
/// check"): a sample-and-hold controller at 250 Hz with the section latency `ls` (controller
/// samples), the rates on their own 1 kHz clock `lg` of their samples late, and the attitude
/// on a 400 Hz clock, whose ticks fall between the controller's.
fn sampled_250(ls: usize, lg: usize) -> pmabc_sim::sensors::SensorConfig {
    use pmabc_sim::sensors::{GroupClock, SensorConfig};
    let mut s = SensorConfig {
        rate_hz: Some(250.0),
        latency: ls,
        ..SensorConfig::default()
    };
    s.clocks[3] = Some(GroupClock {
        sample_hz: 1000.0,
        latency: lg,
    });
    s.clocks[2] = Some(GroupClock {
        sample_hz: 400.0,
        latency: 0,
    });
    s
}

#[test]
fn a_sampled_controller_and_its_groups_sample_at_the_same_instants_at_every_step() {
    use pmabc_sim::closed_loop::Environment;
    use pmabc_sim::sensors::Sensors;
    // The definition (sensors.rs): the controller samples at t = j/250 s, each group at
    // t = i/sample_hz_g s, and at its sample the controller reads each group's latest sample
    // at or before that instant (the groups tick first), `lg` of the group's own samples back,
    // and the rest of the state `ls` controller samples back (the first sample while fewer
    // exist). So the instants and what is held there are functions of time alone, the same at
    // dt = 1e-4 s and at dt/2, dt/4, dt/8 (the step check flies dt/4). The true state is the
    // time in units of the finest step, so every held value says when it was sampled.
    let fine = 1e-4 / 8.0;
    // Periods in units of the finest step: 4 ms, 1 ms, 2.5 ms.
    let (p_ctrl, p_rate, p_att) = (320u64, 80u64, 200u64);
    for (ls, lg) in [(0, 0), (1, 2)] {
        let cfg = sampled_250(ls, lg);
        let samples = |dt: f64| {
            let per = (dt / fine).round() as u64;
            let mut s = Sensors::new(&cfg, dt, 3);
            let mut env = Environment::default();
            let steps = (0.05 / dt).round() as u64;
            (0..=steps)
                .filter_map(|k| {
                    let n = k * per;
                    let sampled = s.begin_step(k, &[n as f64; 12], &mut env);
                    sampled.then(|| (n, env.measured.expect("a sample sets the measurement")))
                })
                .collect::<Vec<_>>()
        };
        let coarse = samples(1e-4);
        for j in [2.0, 4.0, 8.0] {
            assert_eq!(samples(1e-4 / j), coarse, "dt/{j}, latencies ({ls}, {lg})");
        }
        assert_eq!(coarse.len(), 13, "t = 0, 4, …, 48 ms");
        let back = |n: u64, periods: usize, p: u64| n.saturating_sub(periods as u64 * p);
        for (j, (n, m)) in coarse.iter().enumerate() {
            assert_eq!(*n, j as u64 * p_ctrl, "the controller's sample {j}");
            for i in [idx::DPHI, idx::DTHETA, idx::DPSI] {
                assert_eq!(m[i], back(*n, lg, p_rate) as f64, "rate at {n}");
            }
            for i in [idx::PHI, idx::THETA, idx::PSI] {
                // The latest 400 Hz tick: 0, 2.5, 7.5, 10, 15, … ms at 0, 4, 8, 12, 16 ms.
                assert_eq!(m[i], (n - n % p_att) as f64, "attitude at {n}");
            }
            for i in [idx::X, idx::VX, idx::Z, idx::VZ] {
                assert_eq!(m[i], back(*n, ls, p_ctrl) as f64, "state {i} at {n}");
            }
        }
    }
}

/// The plant state at the last step a run observed.
#[derive(Default)]
struct EndState(Option<[f64; 12]>);
impl Observer for EndState {
    fn observe(&mut self, v: &StepView<'_>) {
        self.0 = Some(*v.x);
    }
}

#[test]
fn a_smooth_law_in_the_250_hz_sampled_loop_converges_at_rk4s_order() {
    // The 250 Hz flight of tools/reference/README.md with the non-adaptive backstepping law,
    // whose right-hand side is smooth (no sign terms, no projection): between the samples RK4
    // integrates a smooth ODE whose inputs change only at the sample instants, so if those
    // instants and the held values are the same at every step (the test above), the state at a
    // fixed time converges at RK4's fourth order, the difference falling ~16-fold per halving
    // of dt. A sample one step off at the finer steps would leave an O(dt) difference (a
    // 2-fold fall). The loop diverges at 250 Hz (the samples are too slow for these gains),
    // and that stop, being the solution's, is found at every step (`converged`).
    let src = pmabc_sim::scenario::builtin("S1").unwrap().source;
    let text = src.replace(
        "kind = \"pmabc\"\npreset = \"corrected\"",
        "kind = \"backstepping\"",
    ) + "\n[sensors]\nrate_hz = 250.0\nrate = { sample_hz = 1000.0 }\n";
    assert!(text.contains("\"backstepping\""));
    let base = pmabc_sim::scenario::load(&text, "test", &Default::default())
        .unwrap()
        .config;
    let at = |dt: f64, duration: f64| {
        let mut c = base.clone();
        c.dt = dt;
        c.duration = duration;
        let mut end = EndState::default();
        let r = run(&c, &mut [&mut end]).unwrap();
        (c, r.status, end.0.unwrap())
    };
    // 30 ms: seven samples in, before the over-spin (|φ̇| of a few rad/s).
    let x: Vec<[f64; 12]> = [1e-4, 5e-5, 2.5e-5]
        .iter()
        .map(|&dt| {
            let (_, s, x) = at(dt, 0.03);
            assert!(s.is_ok(), "{s}");
            x
        })
        .collect();
    let gap =
        |a: &[f64; 12], b: &[f64; 12]| (0..12).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max);
    let (g1, g2) = (gap(&x[0], &x[1]), gap(&x[1], &x[2]));
    eprintln!(
        "dt → dt/2: {g1:e}, dt/2 → dt/4: {g2:e}, ratio {:.1}",
        g1 / g2
    );
    assert!(
        g1 > 0.0 && g1 / g2 > 10.0 && g1 / g2 < 25.0,
        "{g1:e} / {g2:e}"
    );

    let (c, stop, _) = at(1e-4, 0.1);
    assert_eq!(stop.kind(), "over_spin", "{stop}");
    let check = check_step(&c, &stop).unwrap();
    assert_eq!(check.verdict, StepVerdict::Converged, "{check:?}");
}
