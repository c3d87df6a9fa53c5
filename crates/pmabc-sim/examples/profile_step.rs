//! A fixed workload for instruction counting (docs/performance.md): a built-in scenario run
//! with no observers, so that the count is the step loop's alone.
//!
//! `valgrind --tool=callgrind target/release/examples/profile_step S1 1.0` runs S1 for 1 s
//! (10,000 RK4 steps at dt = 1e-4); divide the total instruction count by the step count
//! printed on stdout (after subtracting a zero-duration run, which is the setup cost).
//! A third argument `metrics` attaches the spec §5 metrics observer, as `pmabc run` and a
//! sweep's runs do, so that the difference of the two counts is the observers' cost per step.
//! `flight_code=HZ` flies the law as flight code at HZ (`sensors.update = "discrete"`).

use pmabc_sim::runner::{run, step_count};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "S1".to_string());
    let duration: Option<f64> = args.next().and_then(|d| d.parse().ok());
    let mut cfg = pmabc_sim::scenario::builtin(&name)
        .expect("built-in scenario")
        .scenario()
        .resolve()
        .expect("valid scenario");
    if let Some(d) = duration {
        cfg.duration = d;
    }
    let mut metrics = false;
    for a in args {
        if a == "metrics" {
            metrics = true;
        } else if let Some(hz) = a.strip_prefix("flight_code=") {
            cfg.sensors = Some(pmabc_sim::sensors::SensorConfig {
                rate_hz: Some(hz.parse().expect("flight_code=HZ")),
                update: pmabc_sim::sensors::LawUpdate::Discrete,
                ..Default::default()
            });
        } else {
            panic!("unknown argument {a} (metrics | flight_code=HZ)");
        }
    }
    let r = if metrics {
        let mut m = pmabc_sim::metrics::Metrics::new(&cfg);
        let mut o: [&mut dyn pmabc_sim::runner::Observer; 1] = [&mut m];
        run(&cfg, &mut o).expect("valid controller")
    } else {
        run(&cfg, &mut []).expect("valid controller")
    };
    println!("{} steps, status {}", step_count(&cfg), r.status.kind());
}
