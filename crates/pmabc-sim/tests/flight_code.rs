//! The law as flight code in the simulator (`sensors.update = "discrete"`): one evaluation per
//! control period, one forward Euler step of its state, the plant alone integrated in between.

use pmabc_core::control::{Discrete, Measurement, Pmabc, Preset};
use pmabc_core::model::{plant, ExternalInputs, PlantState, NX};
use pmabc_sim::config::{ControllerConfig, Disturbances, SimConfig};
use pmabc_sim::runner::{run, Observer, StepView};
use pmabc_sim::scenario::{builtin, load, Overrides};
use pmabc_sim::sensors::{LawUpdate, SensorConfig};

/// S1's vehicle, references and initial state with `preset`, over `duration` \[s\].
fn s1(preset: Preset, duration: f64) -> SimConfig {
    let o = Overrides {
        duration: Some(duration),
        preset: Some(preset),
        ..Default::default()
    };
    load(builtin("S1").unwrap().source, "test", &o)
        .unwrap()
        .config
}

fn flight_code(cfg: &mut SimConfig, rate_hz: f64) {
    cfg.sensors = Some(SensorConfig {
        rate_hz: Some(rate_hz),
        update: LawUpdate::Discrete,
        ..Default::default()
    });
}

/// The true plant state and the controller state at every step.
#[derive(Default)]
struct Trace {
    x: Vec<PlantState>,
    xc: Vec<Vec<f64>>,
}

impl Observer for Trace {
    fn observe(&mut self, v: &StepView<'_>) {
        self.x.push(*v.x);
        self.xc.push(v.xc.to_vec());
    }
}

fn traced(cfg: &SimConfig) -> Trace {
    let mut t = Trace::default();
    let r = run(cfg, &mut [&mut t]).unwrap();
    assert!(r.status.is_ok(), "{}", r.status);
    t
}

/// One classical RK4 step of the plant alone under a held command, written here from eq. (3)
/// (`plant::derivative`) and nothing of the simulator's.
fn rk4_plant(cfg: &SimConfig, x: &PlantState, u: &[f64; 4], omega_phi: f64, h: f64) -> PlantState {
    let c = cfg.vehicle.coeffs();
    let ext = ExternalInputs::default();
    let f = |x: &PlantState| {
        plant::derivative(
            &c,
            &cfg.vehicle,
            &cfg.plant,
            cfg.vehicle.m_o,
            x,
            u,
            omega_phi,
            &ext,
        )
    };
    let add = |x: &PlantState, k: &PlantState, s: f64| {
        let mut y = *x;
        for i in 0..NX {
            y[i] += s * k[i];
        }
        y
    };
    let k1 = f(x);
    let k2 = f(&add(x, &k1, h / 2.0));
    let k3 = f(&add(x, &k2, h / 2.0));
    let k4 = f(&add(x, &k3, h));
    let mut y = *x;
    for i in 0..NX {
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    y
}

#[test]
fn the_simulated_flight_code_is_the_cores_discrete_update_in_a_hand_written_loop() {
    // `practical` reads no truth, so the core's own `Discrete<Pmabc>` (what an autopilot
    // links) can fly it outside the simulator. Without disturbances or events both loops fly
    // the same ODE: a 1 kHz update of the law, the plant held between updates and stepped by
    // RK4 at dt. The hand loop is written from the core alone; the simulator's flight must be
    // its trajectory, to rounding.
    let mut cfg = s1(Preset::Practical, 1.0);
    cfg.disturbances = Disturbances::default();
    flight_code(&mut cfg, 1000.0);
    let m = 10; // steps per control period: 1 ms / 0.1 ms
    let sim = traced(&cfg);

    let ControllerConfig::Pmabc(settings) = &cfg.controller else {
        panic!("S1 flies PMABC")
    };
    let mut ctl = Discrete::new(Pmabc::for_flight(*settings).unwrap());
    let period = m as f64 * cfg.dt;
    let mut x = cfg.initial_state;
    let mut worst: f64 = 0.0;
    for j in 0..100 {
        let k = j * m;
        let r = cfg.references.eval(k as f64 * cfg.dt);
        // The law at the sample sees the loop's own state (kept the simulator's, as checked).
        let cmd = ctl.update(period, &Measurement::from_state(x), &r);
        for i in 0..m {
            let s = &sim.x[k + i];
            worst = (0..NX).fold(worst, |w, n| w.max((s[n] - x[n]).abs()));
            x = rk4_plant(&cfg, &x, &cmd.u, cmd.omega_phi, cfg.dt);
        }
        // The controller state the simulator holds over the next period is the one Discrete
        // holds after its update (and it does not move inside the period).
        for i in 1..m {
            assert_eq!(
                sim.xc[k + i + 1],
                sim.xc[k + 1],
                "step {} moved the law's state",
                k + i + 1
            );
        }
        let xc = ctl.state();
        let gap = (0..xc.len()).fold(0.0f64, |w, n| w.max((sim.xc[k + 1][n] - xc[n]).abs()));
        assert!(gap < 1e-9, "controller state after sample {j}: {gap:e}");
    }
    assert!(worst < 1e-9, "plant state: {worst:e}");
    // The flight was not trivial: the attitude references of S1 move the vehicle.
    let swing = sim.x.iter().map(|s| s[6].abs()).fold(0.0, f64::max);
    assert!(swing > 0.05, "{swing}");
}

#[test]
fn flight_code_converges_to_the_continuous_law_at_first_order_in_its_period() {
    // The zero-order hold of the command (and Euler on the law's state) are first order in the
    // period T: the flight-code trajectory differs from the continuous-time law's by O(T),
    // halving when the rate doubles. The non-adaptive backstepping law has a smooth
    // right-hand side (no sign terms, no projection), so the order shows cleanly; it has no
    // state of its own on S1, so this checks the hold and the plant between samples (the
    // Euler period of a law's state is checked by the hand-written loop above). PMABC's sign
    // terms (the ϱ̂ robust term, the DI term) and its projection make its right-hand side
    // discontinuous: its gaps are of order T too but do not halve at every doubling.
    // dt = 1e-5 s throughout, so RK4's own error (O(dt⁴)) is far below these differences.
    let src = builtin("S1").unwrap().source;
    let text = src.replace(
        "kind = \"pmabc\"\npreset = \"corrected\"",
        "kind = \"backstepping\"",
    );
    assert!(text.contains("\"backstepping\""));
    let o = Overrides {
        duration: Some(0.3),
        dt: Some(1e-5),
        ..Default::default()
    };
    let base = load(&text, "test", &o).unwrap().config;
    let end = |cfg: &SimConfig| *traced(cfg).x.last().unwrap();
    let truth = end(&base);
    let gap = |rate: f64| {
        let mut c = base.clone();
        flight_code(&mut c, rate);
        let x = end(&c);
        (0..NX).map(|i| (x[i] - truth[i]).abs()).fold(0.0, f64::max)
    };
    let g: Vec<f64> = [2500.0, 5000.0, 10000.0, 20000.0].map(gap).to_vec();
    eprintln!("gaps to the continuous law: {g:?}");
    for w in g.windows(2) {
        let ratio = w[0] / w[1];
        assert!(ratio > 1.8 && ratio < 2.2, "{g:?}");
    }
}

#[test]
fn flight_code_needs_a_controller_rate() {
    let src = builtin("S1").unwrap().source;
    let text = format!("{src}\n[sensors]\nupdate = \"discrete\"\n");
    let e = load(&text, "test", &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("sensors.update"), "{e}");
    assert!(e.contains("sensors.rate_hz"), "{e}");
    let bad = format!("{src}\n[sensors]\nrate_hz = 1000.0\nupdate = \"euler\"\n");
    let e = load(&bad, "test", &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("update"), "{e}");
    let ok = format!("{src}\n[sensors]\nrate_hz = 1000.0\nupdate = \"discrete\"\n");
    let cfg = load(&ok, "test", &Default::default()).unwrap().config;
    assert_eq!(cfg.sensors.unwrap().update, LawUpdate::Discrete);
}

#[test]
fn flight_code_keeps_the_controller_state_between_samples_and_the_plant_moves() {
    // S1 with its shot and payload, `corrected` at 2 kHz: the law's state (the closed-loop
    // slots NX..ROTOR) changes only across a sample, while the plant moves at every step.
    let mut cfg = s1(Preset::Corrected, 0.5);
    flight_code(&mut cfg, 2000.0);
    let t = traced(&cfg);
    let m = 5;
    let mut changed = 0;
    for k in 1..t.xc.len() {
        if (k - 1) % m == 0 {
            changed += usize::from(t.xc[k] != t.xc[k - 1]);
        } else {
            assert_eq!(t.xc[k], t.xc[k - 1], "step {k} is inside a control period");
        }
        assert_ne!(t.x[k], t.x[k - 1], "the plant stood still at step {k}");
    }
    assert!(changed > 900, "{changed}");
}
