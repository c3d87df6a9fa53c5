//! Sensors: noise and bias statistics, latency, sample-and-hold, the oracle check and a noisy
//! closed-loop run with the practical preset.

use pmabc_core::control::Preset;
use pmabc_core::model::idx;
use pmabc_sim::closed_loop::Environment;
use pmabc_sim::config::SimConfig;
use pmabc_sim::runner::{run, Observer, StepView};
use pmabc_sim::scenario::{load, Overrides};
use pmabc_sim::sensors::{Channel, GroupClock, SensorConfig, Sensors};

fn attitude_only(ch: Channel) -> SensorConfig {
    SensorConfig {
        groups: [
            Channel::default(),
            Channel::default(),
            ch,
            Channel::default(),
        ],
        ..Default::default()
    }
}

#[test]
fn white_noise_has_the_configured_standard_deviation() {
    let cfg = attitude_only(Channel {
        noise: 0.01,
        ..Default::default()
    });
    let mut s = Sensors::new(&cfg, 1e-3, 3);
    let n = 100_000;
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..n {
        let y = s.measure(&[0.0; 12]);
        // Only the attitude group is touched.
        assert_eq!(y[idx::X], 0.0);
        assert_eq!(y[idx::DPHI], 0.0);
        sum += y[idx::THETA];
        sum2 += y[idx::THETA] * y[idx::THETA];
    }
    let mean = sum / n as f64;
    let sd = (sum2 / n as f64 - mean * mean).sqrt();
    // The sample sd of n Gaussians has relative sd 1/√(2n) = 0.22 %; tolerance 4 of those.
    let tol = 4.0 / (2.0 * n as f64).sqrt();
    assert!((sd / 0.01 - 1.0).abs() < tol, "{sd}");
    assert!(mean.abs() < 4.0 * 0.01 / (n as f64).sqrt(), "{mean}");
}

#[test]
fn bias_random_walk_variance_grows_as_sigma_b_squared_t() {
    // An ensemble of m independent walks (one per seed), sampled every 1 ms from b₀ = 0.5:
    // E b(t) = b₀ and Var b(t) = σ_b² t. The sample variance of m Gaussians has relative sd
    // √(2/m) = 3.2 % for m = 2000; tolerance 4 of those.
    let sigma_b = 0.2;
    let cfg = attitude_only(Channel {
        bias_walk: sigma_b,
        bias: 0.5,
        ..Default::default()
    });
    let m = 2000;
    let checks = [250usize, 1000];
    let mut acc = [[0.0f64; 2]; 2];
    for seed in 0..m {
        let mut s = Sensors::new(&cfg, 1e-3, seed);
        for k in 1..=1000 {
            s.measure(&[0.0; 12]);
            for (c, &at) in checks.iter().enumerate() {
                if k == at {
                    let b = s.bias()[idx::PHI];
                    acc[c][0] += b;
                    acc[c][1] += b * b;
                }
            }
        }
    }
    for (c, &at) in checks.iter().enumerate() {
        let t = at as f64 * 1e-3;
        let mean = acc[c][0] / m as f64;
        let var = acc[c][1] / m as f64 - mean * mean;
        let expect = sigma_b * sigma_b * t;
        assert!(
            (var / expect - 1.0).abs() < 4.0 * (2.0 / m as f64).sqrt(),
            "t = {t}: {var} vs {expect}"
        );
        assert!((mean - 0.5).abs() < 4.0 * expect.sqrt() / (m as f64).sqrt());
    }
}

#[test]
fn latency_delays_the_measurement_by_exactly_n_samples() {
    for n in [0usize, 1, 3] {
        let cfg = SensorConfig {
            latency: n,
            ..Default::default()
        };
        let mut s = Sensors::new(&cfg, 1e-3, 0);
        for j in 0..10usize {
            let mut x = [0.0; 12];
            x[idx::Z] = j as f64;
            let y = s.measure(&x);
            // Sample j sees sample j − N (sample 0 before N samples exist).
            assert_eq!(y[idx::Z], j.saturating_sub(n) as f64, "N = {n}, j = {j}");
        }
    }
}

#[test]
fn on_their_own_clock_the_sensors_draw_the_same_samples_at_every_step() {
    // The clock's definition (sensors.rs): at sample_hz = 1 kHz a sample is every 10 steps of
    // 1e-4 s and every 40 of 2.5e-5 s, held in between, with the bias walk over 1 ms either
    // way. So the measurement the controller is given at the same instant is the same number
    // at both steps: the offset (no latency) and the delayed held sample (latency 2 samples).
    // The true state is the sample index, so only the sensor model can make them differ.
    let noisy = Channel {
        noise: 0.01,
        bias_walk: 0.002,
        bias: 0.1,
    };
    for latency in [0usize, 2] {
        let cfg = SensorConfig {
            groups: [noisy; 4],
            latency,
            sample_hz: Some(1000.0),
            ..Default::default()
        };
        let seen = |dt: f64, per_sample: u64, steps: u64| {
            let mut s = Sensors::new(&cfg, dt, 21);
            let mut env = Environment::default();
            (0..steps)
                .map(|k| {
                    let mut x = [0.0; 12];
                    x[idx::Z] = (k / per_sample) as f64;
                    s.begin_step(k, &x, &mut env);
                    (env.offset, env.measured)
                })
                .collect::<Vec<_>>()
        };
        let coarse = seen(1e-4, 10, 2_000);
        let fine = seen(2.5e-5, 40, 8_000);
        for (k, c) in coarse.iter().enumerate() {
            assert_eq!(*c, fine[4 * k], "latency {latency}, step {k}");
            assert_eq!(*c, coarse[k - k % 10], "held between samples: step {k}");
        }
        assert_ne!(coarse[20], coarse[30], "a new sample every 10 steps");
        if latency == 2 {
            // Sample j sees sample j − 2 (the first one before two exist): z is the sample
            // index plus the 0.1 bias and noise of σ = 0.01, so rounding z − 0.1 recovers it.
            let z = |k: usize| (coarse[k].1.unwrap()[idx::Z] - 0.1).round();
            assert_eq!((z(0), z(10), z(20), z(50)), (0.0, 0.0, 0.0, 3.0));
        }
    }
}

fn s1_with(extra: &str, preset: Option<Preset>, duration: f64) -> Result<SimConfig, String> {
    let src = pmabc_sim::scenario::builtin("S1").unwrap().source;
    let text = format!("{src}\n{extra}");
    let o = Overrides {
        duration: Some(duration),
        preset,
        ..Default::default()
    };
    load(&text, "test", &o)
        .map(|l| l.config)
        .map_err(|e| e.to_string())
}

/// Records the applied command, the attitude errors and the true state at every step.
#[derive(Default)]
struct Trace {
    u: Vec<[f64; 4]>,
    err2: f64,
    n: usize,
    max_abs: f64,
}

impl Observer for Trace {
    fn observe(&mut self, v: &StepView<'_>) {
        self.u.push(v.cap.cmd.u);
        let e = [
            v.x[idx::PHI] - v.cap.att_ref[0].r,
            v.x[idx::THETA] - v.cap.att_ref[1].r,
            v.x[idx::PSI] - v.cap.att_ref[2].r,
        ];
        self.err2 += e.iter().map(|x| x * x).sum::<f64>();
        self.n += 1;
        self.max_abs = v.x.iter().fold(self.max_abs, |m, x| m.max(x.abs()));
    }
}

fn traced(cfg: &SimConfig) -> (pmabc_sim::runner::RunResult, Trace) {
    let mut t = Trace::default();
    let r = {
        let mut o: [&mut dyn Observer; 1] = [&mut t];
        run(cfg, &mut o).unwrap()
    };
    (r, t)
}

#[test]
fn sample_and_hold_holds_the_command_over_each_period() {
    // 1 kHz controller on dt = 0.1 ms: M = 10 steps per sample, no noise.
    let cfg = s1_with("[sensors]\nrate_hz = 1000.0\n", None, 0.2).unwrap();
    let (r, t) = traced(&cfg);
    assert!(r.status.is_ok(), "{}", r.status);
    let mut changes = 0;
    for k in 1..t.u.len() {
        if k % 10 == 0 {
            changes += usize::from(t.u[k] != t.u[k - 1]);
        } else {
            assert_eq!(t.u[k], t.u[k - 1], "step {k} is inside a hold period");
        }
    }
    // The references move, so (nearly) every sample brings a new command.
    assert!(changes >= 190, "{changes}");
}

#[test]
fn the_oracle_acceleration_is_refused_with_noisy_sensors() {
    let e = s1_with("[sensors]\nrate = { noise = 0.01 }\n", None, 1.0).unwrap_err();
    assert!(
        e.contains("controller.switches.accel") && e.contains("dirty_derivative"),
        "{e}"
    );
    // The dirty derivative (practical) is accepted; so is the oracle without noise (latency).
    s1_with(
        "[sensors]\nrate = { noise = 0.01 }\n",
        Some(Preset::Practical),
        1.0,
    )
    .unwrap();
    s1_with("[sensors]\nlatency = 2\n", None, 1.0).unwrap();
}

#[test]
fn a_noisy_s1_with_practical_and_the_dirty_derivative_stays_bounded() {
    // Gyro 0.005 rad/s and attitude 1 mrad white noise, a 0.001 rad/s/√s gyro bias walk,
    // position 1 cm, velocity 1 cm/s: the order of a MEMS IMU with an estimator behind it.
    let sensors = "[sensors]\nposition = { noise = 0.01 }\nvelocity = { noise = 0.01 }\nattitude = { noise = 0.001 }\nrate = { noise = 0.005, bias_walk = 0.001 }\n";
    let noisy = s1_with(sensors, Some(Preset::Practical), 3.0).unwrap();
    let clean = s1_with("", Some(Preset::Practical), 3.0).unwrap();
    let (rn, tn) = traced(&noisy);
    let (rc, tc) = traced(&clean);
    assert!(rn.status.is_ok(), "{}", rn.status);
    assert!(rc.status.is_ok(), "{}", rc.status);
    let rms = |t: &Trace| (t.err2 / (3 * t.n) as f64).sqrt();
    let (a, b) = (rms(&tn), rms(&tc));
    eprintln!("attitude RMS over 3 s: noisy {a:.5} rad, clean {b:.5} rad");
    assert!(tn.max_abs.is_finite() && tn.max_abs < 10.0);
    // The noise does reach the controller (the commands differ from the clean run's).
    assert_ne!(tn.u[100], tc.u[100]);

    // Bounded tracking: the RMS error stays far below the 0.2 rad amplitude of the attitude
    // references (no loss of the loop).
    assert!(a < 0.05, "{a}");
}

#[test]
fn a_group_on_its_own_clock_is_sampled_held_and_delayed_on_its_grid() {
    // The definition (sensors.rs, "Groups on their own clocks"): a 10 Hz position fix with a
    // latency of 1 sample, beside an attitude sensor drawn per step by the section's model. At
    // dt = 1e-3 s the fix is sampled every 100 steps, at 2.5e-4 s every 400; the true position
    // is the sample index j, so the fix seen over sample j is j − 1 (0 before one exists) plus
    // its 0.1 bias and σ = 0.01 noise, held until the next sample, the same at both steps.
    let fix = Channel {
        noise: 0.01,
        bias_walk: 0.0,
        bias: 0.1,
    };
    let imu = Channel {
        noise: 1e-3,
        ..Default::default()
    };
    let mut cfg = SensorConfig {
        groups: [fix, Channel::default(), imu, Channel::default()],
        ..Default::default()
    };
    cfg.clocks[0] = Some(GroupClock {
        sample_hz: 10.0,
        latency: 1,
    });
    // Not step-dependent through the fix; the attitude's per-step noise still is.
    assert!(cfg.depends_on_step());
    let seen = |cfg: &SensorConfig, dt: f64, per_sample: u64, steps: u64| {
        let mut s = Sensors::new(cfg, dt, 5);
        let mut env = Environment::default();
        (0..steps)
            .map(|k| {
                let mut x = [0.0; 12];
                for i in [idx::X, idx::Y, idx::Z] {
                    x[i] = (k / per_sample) as f64;
                }
                s.begin_step(k, &x, &mut env);
                (env.groups.expect("the fix is held"), env.offset)
            })
            .collect::<Vec<_>>()
    };
    let coarse = seen(&cfg, 1e-3, 100, 1_000);
    let fine = seen(&cfg, 2.5e-4, 400, 4_000);
    for (k, (g, offset)) in coarse.iter().enumerate() {
        let mut position = [false; 12];
        for i in [idx::X, idx::Y, idx::Z] {
            position[i] = true;
        }
        assert_eq!(g.mask, position, "only the position states are the group's");
        assert_eq!(
            g.value,
            fine[4 * k].0.value,
            "same fix at both steps: step {k}"
        );
        assert_eq!(g.value, coarse[k - k % 100].0.value, "held: step {k}");
        let j = (k / 100) as f64;
        assert_eq!(
            (g.value[idx::X] - 0.1).round(),
            (j - 1.0).max(0.0),
            "step {k}"
        );
        // The group's states are out of the section's model: no offset is added to them.
        let o = offset.expect("the attitude is drawn per step");
        assert_eq!([o[idx::X], o[idx::Y], o[idx::Z]], [0.0; 3]);
        assert_ne!(o[idx::THETA], 0.0);
    }
    // The fix comes from a stream of its own: the attitude sensor's noise does not change it.
    let mut quiet = cfg;
    quiet.groups[2] = Channel::default();
    let alone = seen(&quiet, 1e-3, 100, 1_000);
    for k in (0..1_000).step_by(100) {
        assert_eq!(alone[k].0.value, coarse[k].0.value, "step {k}");
    }
    // With the fix the only noisy group, nothing depends on the step any more.
    assert!(!quiet.depends_on_step());
}

#[test]
fn a_sample_and_hold_controller_reads_the_latest_sample_of_a_slower_group() {
    // A 100 Hz controller (every 10 steps of 1 ms) and a 10 Hz noiseless position fix (every
    // 100 steps, latency 0): at each controller sample the position is the fix's last sample
    // (the true position at the last multiple of 100 steps), every other state the true one.
    let mut cfg = SensorConfig {
        rate_hz: Some(100.0),
        ..Default::default()
    };
    cfg.clocks[0] = Some(GroupClock {
        sample_hz: 10.0,
        latency: 0,
    });
    let mut s = Sensors::new(&cfg, 1e-3, 0);
    let mut env = Environment::default();
    for k in 0..1_000u64 {
        let x = [k as f64; 12];
        let sampled = s.begin_step(k, &x, &mut env);
        assert_eq!(sampled, k % 10 == 0, "step {k}");
        // The controller's held measurement carries the fix: no separate override.
        assert_eq!(env.groups, None);
        let m = env.measured.expect("sampled at step 0");
        let t_ctrl = (k - k % 10) as f64;
        assert_eq!(m[idx::X], (k - k % 100) as f64, "step {k}");
        assert_eq!(m[idx::VX], t_ctrl, "step {k}");
    }
}

#[test]
fn all_groups_on_the_section_clock_rate_fly_as_the_section_clock_with_its_latency() {
    // Noiseless, the two descriptions are the same sensor: every state sampled at 1 kHz and
    // seen one sample late, held in between (the section's `sample_hz` with `latency` ≥ 1
    // holds the delayed measurement; a group on its own clock always holds its samples). So
    // the closed loops must agree bit for bit, through the runner's measured state.
    let section = s1_with("[sensors]\nsample_hz = 1000.0\nlatency = 1\n", None, 0.5).unwrap();
    let g = "{ sample_hz = 1000.0, latency = 1 }";
    let groups = s1_with(
        &format!("[sensors]\nposition = {g}\nvelocity = {g}\nattitude = {g}\nrate = {g}\n"),
        None,
        0.5,
    )
    .unwrap();
    let clean = s1_with("", None, 0.5).unwrap();
    let (ra, ta) = traced(&section);
    let (rb, tb) = traced(&groups);
    let (_, tc) = traced(&clean);
    assert!(
        ra.status.is_ok() && rb.status.is_ok(),
        "{} {}",
        ra.status,
        rb.status
    );
    assert_eq!(ta.u, tb.u);
    // The delay does reach the controller.
    assert_ne!(ta.u, tc.u);
}

#[test]
fn a_group_on_its_own_clock_walks_its_bias_at_its_own_samples() {
    // The bias of a 100 Hz group (every 10 steps of 1 ms) takes one walk step per sample of its
    // clock, so it changes with the samples of steps 0, 10, 20, … and nowhere else; the other
    // groups' biases stay at their configured constants.
    let mut cfg = SensorConfig {
        groups: [
            Channel::default(),
            Channel {
                bias: -0.3,
                ..Default::default()
            },
            Channel {
                bias_walk: 0.05,
                bias: 0.2,
                ..Default::default()
            },
            Channel::default(),
        ],
        ..Default::default()
    };
    cfg.clocks[2] = Some(GroupClock {
        sample_hz: 100.0,
        latency: 0,
    });
    let mut s = Sensors::new(&cfg, 1e-3, 9);
    let mut env = Environment::default();
    let mut last = s.bias()[idx::PHI];
    assert_eq!(last, 0.2);
    for k in 0..100u64 {
        s.begin_step(k, &[0.0; 12], &mut env);
        let b = s.bias();
        assert_eq!(b[idx::VX], -0.3);
        assert_eq!(b[idx::X], 0.0);
        assert_eq!(b[idx::PHI] != last, k % 10 == 0, "step {k}");
        last = b[idx::PHI];
    }
}
