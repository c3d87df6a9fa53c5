//! Speed of the pieces of a closed-loop step (issue 5; results in docs/performance.md):
//! the controller's right-hand side, the plant derivative, one RK4 closed-loop step, a whole
//! S1 flight (also with the law as 10 kHz and 1 kHz flight code), and a sweep of 1,000 short
//! flights on every core.
//!
//! `cargo bench -p pmabc-sim --bench step` measures; `cargo bench -p pmabc-sim --bench step --
//! --test` runs each benchmark once (what CI does, so the benchmarks cannot rot).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use pmabc_core::control::{ControlLaw, Measurement};
use pmabc_core::model::{plant, ExternalInputs, PlantOptions, VehicleParams};
use pmabc_sim::closed_loop::{join, ClosedLoop, N_CL};
use pmabc_sim::integrate::{rk4_step, rk4_step_with_k1_in_place, System};
use pmabc_sim::runner::run_law;
use pmabc_sim::sensors::{LawUpdate, SensorConfig};
use pmabc_sim::sweep::{run_sweep, SweepOptions, SweepSpec};
use std::hint::black_box;

mod common;
use common::{controller_case, s1, FixedProbe};

fn benches(c: &mut Criterion) {
    let cfg = s1();
    let common::ControllerCase {
        pm,
        t,
        x,
        xc,
        reference,
        truth,
    } = controller_case(&cfg);
    let meas = Measurement::from_state(x);

    let mut g = c.benchmark_group("controller");
    g.throughput(Throughput::Elements(1));
    g.bench_function("pmabc_corrected_rhs", |b| {
        b.iter(|| {
            black_box(pm.rhs(
                t,
                black_box(&meas),
                black_box(&xc),
                &reference,
                &mut FixedProbe(truth),
            ))
        })
    });
    g.finish();

    let v = VehicleParams::table1();
    let coeffs = v.coeffs();
    let ext = ExternalInputs {
        rho: [0.3, 0.3, 0.3],
        ..Default::default()
    };
    let mut g = c.benchmark_group("plant");
    g.throughput(Throughput::Elements(1));
    g.bench_function("derivative", |b| {
        b.iter(|| {
            black_box(plant::derivative(
                &coeffs,
                &v,
                &PlantOptions::default(),
                2.5,
                black_box(&x),
                &[20.0, 0.1, -0.2, 0.05],
                -300.0,
                &ext,
            ))
        })
    });
    g.finish();

    let mut g = c.benchmark_group("closed_loop");
    g.throughput(Throughput::Elements(1));
    let x0 = join(&x, &xc);
    g.bench_function("rk4_step_s1_corrected", |b| {
        let mut sys = ClosedLoop::new(&cfg, &pm);
        b.iter(|| black_box(rk4_step(&mut sys, 1.234, black_box(&x0), 1e-4)))
    });
    // The same step as the runner flies it: k1 evaluated into a buffer kept across steps and
    // the state stepped in place (`runner::run`), so no stage buffer is zero-filled and no
    // state returned by value; only the start state is copied in (one 384-byte copy).
    g.bench_function("rk4_step_s1_corrected_in_place", |b| {
        let mut sys = ClosedLoop::new(&cfg, &pm);
        let (mut k1, mut scratch) = ([0.0; N_CL], [0.0; N_CL]);
        b.iter(|| {
            let mut x = *black_box(&x0);
            sys.rhs_into(1.234, &x, &mut k1);
            rk4_step_with_k1_in_place(&mut sys, 1.234, &mut x, 1e-4, &k1, &mut scratch);
            black_box(x)
        })
    });
    g.finish();

    let mut g = c.benchmark_group("flight");
    g.sample_size(10);
    g.throughput(Throughput::Elements(100_000));
    g.bench_function("s1_corrected_10s", |b| {
        b.iter(|| black_box(run_law(&cfg, &pm, &mut [])))
    });
    // The same flight with the law as flight code (`sensors.update = "discrete"`): evaluated
    // once per control period, its state stepped by Euler, the plant alone integrated by RK4
    // in between. At 10 kHz the law runs once per step instead of four times.
    for (name, rate_hz) in [
        ("s1_corrected_10s_flight_code_10khz", 1e4),
        ("s1_corrected_10s_flight_code_1khz", 1e3),
    ] {
        let mut fc = cfg.clone();
        fc.sensors = Some(SensorConfig {
            rate_hz: Some(rate_hz),
            update: LawUpdate::Discrete,
            ..Default::default()
        });
        g.bench_function(name, |b| b.iter(|| black_box(run_law(&fc, &pm, &mut []))));
    }
    g.finish();

    let sweep = SweepSpec::from_toml(
        "base = \"S1\"\nruns = 1000\nseed = 1\n[[param]]\nkey = \"duration\"\ndist = { kind = \"uniform\", lo = 0.09, hi = 0.11 }\n[[param]]\nkey = \"disturbances.recoil[0].t0\"\ndist = { kind = \"uniform\", lo = 0.01, hi = 0.05 }\n[[param]]\nkey = \"events.payload[0].t\"\ndist = { kind = \"uniform\", lo = 0.02, hi = 0.04 }\n[[param]]\nkey = \"events.payload[1].t\"\ndist = { kind = \"uniform\", lo = 0.05, hi = 0.08 }\n",
        "<bench>",
    )
    .unwrap();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    // 1,000 runs of ≈ 0.1 s at dt = 1e-4: ≈ 1e6 closed-loop steps.
    g.throughput(Throughput::Elements(1_000_000));
    g.bench_function("1000_runs_0.1s_all_cores", |b| {
        b.iter_batched(
            || tempfile::tempdir().unwrap(),
            |dir| {
                black_box(
                    run_sweep(&sweep, dir.path(), &SweepOptions::default(), &|_, _| {}).unwrap(),
                )
            },
            BatchSize::PerIteration,
        )
    });
    g.finish();
}

criterion_group!(step, benches);
criterion_main!(step);
