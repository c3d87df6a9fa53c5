//! Sweeps: results independent of the thread count, and an interrupted sweep resumed gives the
//! same rows as an uninterrupted one, none missing or repeated.

use pmabc_sim::sweep::{run_sweep, SweepOptions, SweepSpec};
use std::path::Path;

fn small() -> SweepSpec {
    SweepSpec::from_toml(&small_text(), "<test>").unwrap()
}

fn small_text() -> String {
    let text = r#"
        base = "S1"
        runs = 12
        seed = 7
        [[param]]
        key = "duration"
        dist = { kind = "uniform", lo = 0.45, hi = 0.6 }
        [[param]]
        key = "disturbances.recoil[0].severity"
        dist = { kind = "uniform", lo = 0.0, hi = 1.0 }
        [[param]]
        key = "controller.model.ix"
        mode = "scale"
        dist = { kind = "normal", mean = 1.0, std = 0.05 }
        [[param]]
        key = "controller.preset"
        dist = { kind = "choice", values = ["corrected", "abc", "literal"] }
        [[param]]
        key = "events.payload[0].t"
        dist = { kind = "uniform", lo = 0.1, hi = 0.2 }
        [[param]]
        key = "events.payload[1].t"
        dist = { kind = "uniform", lo = 0.25, hi = 0.29 }
    "#;
    text.to_string()
}

/// The shipped Monte Carlo campaign, examples/sweeps/paper.toml.
fn paper_spec() -> SweepSpec {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/sweeps/paper.toml"
    );
    SweepSpec::from_toml(&std::fs::read_to_string(path).unwrap(), path).unwrap()
}

fn sorted_rows(dir: &Path) -> (String, Vec<String>) {
    let text = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let mut lines = text.lines().map(String::from);
    let header = lines.next().unwrap();
    let mut rows: Vec<String> = lines.collect();
    rows.sort_by_key(|r| r.split(',').next().unwrap().parse::<u64>().unwrap());
    (header, rows)
}

#[test]
fn jobs_one_and_two_give_identical_runs() {
    let spec = small();
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_sweep(
        &spec,
        &a,
        &SweepOptions {
            jobs: Some(1),
            ..Default::default()
        },
        &|_, _| {},
    )
    .unwrap();
    run_sweep(
        &spec,
        &b,
        &SweepOptions {
            jobs: Some(2),
            ..Default::default()
        },
        &|_, _| {},
    )
    .unwrap();
    let (ha, ra) = sorted_rows(&a);
    let (hb, rb) = sorted_rows(&b);
    assert_eq!(ha, hb);
    assert_eq!(ra, rb);
    assert_eq!(ra.len(), 12);
    // The sampled preset took effect: literal runs diverge, the others complete.
    let status = ha.split(',').position(|c| c == "status").unwrap();
    let preset = ha
        .split(',')
        .position(|c| c == "controller.preset")
        .unwrap();
    for r in &ra {
        let f: Vec<&str> = r.split(',').collect();
        assert_eq!(f[preset] == "literal", f[status] != "ok", "{r}");
    }
    // The model error was applied relative to the true inertia.
    let ix = ha
        .split(',')
        .position(|c| c == "controller.model.ix")
        .unwrap();
    for r in &ra {
        let v: f64 = r.split(',').nth(ix).unwrap().parse().unwrap();
        assert!((v / 0.0085136 - 1.0).abs() < 0.3, "{v}");
    }
}

#[test]
fn interrupted_sweep_resumes_without_gaps_or_duplicates() {
    let spec = small();
    let tmp = tempfile::tempdir().unwrap();
    let full = tmp.path().join("full");
    run_sweep(&spec, &full, &SweepOptions::default(), &|_, _| {}).unwrap();
    // Simulate a kill: keep the header and 5 complete rows plus half of a sixth row.
    let part = tmp.path().join("part");
    std::fs::create_dir_all(&part).unwrap();
    let text = std::fs::read_to_string(full.join("runs.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut cut = lines[..6].join("\n");
    cut.push('\n');
    cut.push_str(&lines[6][..lines[6].len() / 2]);
    std::fs::write(part.join("runs.csv"), cut).unwrap();
    let s = run_sweep(
        &spec,
        &part,
        &SweepOptions {
            resume: true,
            ..Default::default()
        },
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(s.resumed, 5);
    assert_eq!(s.executed, 7);
    assert_eq!(sorted_rows(&part), sorted_rows(&full));
}

#[test]
fn resume_refuses_another_sweeps_file() {
    let spec = small();
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("runs.csv"), "run,other\n0,1\n").unwrap();
    let e = run_sweep(
        &spec,
        tmp.path(),
        &SweepOptions {
            resume: true,
            ..Default::default()
        },
        &|_, _| {},
    )
    .unwrap_err();
    assert!(e.to_string().contains("another sweep"), "{e}");
}

#[test]
fn bad_sweeps_are_rejected_naming_the_key() {
    for (text, frag) in [
        ("base = \"S1\"\n[[param]]\nkey = \"vehicle.nope\"\ndist = { kind = \"uniform\", lo = 0.0, hi = 1.0 }", "nope"),
        ("base = \"S1\"\n[[param]]\nkey = \"duration\"\ndist = { kind = \"uniform\", lo = 1.0, hi = 0.0 }", "lo < hi"),
        ("base = \"S1\"\n[[param]]\nkey = \"duration\"\ndist = { kind = \"normal\", mean = 1.0, std = -1.0 }", "std > 0"),
        ("base = \"S1\"\n[[param]]\nkey = \"controller.preset\"\ndist = { kind = \"choice\", values = [] }", "at least one"),
        ("base = \"S9\"", "not a built-in"),
        ("base = \"S1\"\nruns = 0", "runs = 0"),
        ("base = \"S1\"\nbogus = 1", "bogus"),
    ] {
        let e = match SweepSpec::from_toml(text, "<test>") {
            Ok(_) => panic!("accepted: {text}"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(frag), "{text}\n→ {e}");
    }
}

#[test]
fn the_shipped_paper_sweep_loads_and_its_first_run_resolves() {
    let spec = paper_spec();
    assert_eq!(spec.runs(), 1000);
    let cfg = spec.config(3).unwrap();
    assert_eq!(cfg.disturbances.payload.len(), 2);
    // The fixed override took effect.
    assert_eq!(cfg.dt, 2e-5);
}

#[test]
fn resume_refuses_the_rows_of_a_sweep_with_another_seed_or_distribution() {
    // The header names only the sampled keys: a sweep with the same keys but another seed
    // (or other bounds) must not be resumed into the same directory.
    let tmp = tempfile::tempdir().unwrap();
    let opts = |resume| SweepOptions {
        resume,
        runs: Some(3),
        ..Default::default()
    };
    run_sweep(&small(), tmp.path(), &opts(false), &|_, _| {}).unwrap();
    let other =
        SweepSpec::from_toml(&small_text().replace("seed = 7", "seed = 8"), "<test>").unwrap();
    let e = run_sweep(&other, tmp.path(), &opts(true), &|_, _| {}).unwrap_err();
    assert!(e.to_string().contains("another sweep"), "{e}");
    // The same sweep resumes, also with another run count (--runs).
    let more = SweepOptions {
        resume: true,
        runs: Some(5),
        ..Default::default()
    };
    let s = run_sweep(&small(), tmp.path(), &more, &|_, _| {}).unwrap();
    assert_eq!((s.resumed, s.executed), (3, 2));
}

#[test]
fn the_summary_counts_each_run_of_the_sweep_once_and_unreached_metrics_are_empty() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = small();
    let opts = SweepOptions {
        runs: Some(4),
        ..Default::default()
    };
    let s = run_sweep(&spec, tmp.path(), &opts, &|_, _| {}).unwrap();
    let total: u64 = s.status.values().sum();
    assert_eq!(total, 4);
    // A repeated row and a row beyond the sweep's runs (left by an earlier, larger run) are
    // not counted again on a resume.
    let csv = tmp.path().join("runs.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let first_row = text.lines().nth(1).unwrap().to_string();
    let beyond = first_row.replacen(first_row.split(',').next().unwrap(), "9", 1);
    std::fs::write(&csv, format!("{text}{first_row}\n{beyond}\n")).unwrap();
    let resumed = SweepOptions {
        resume: true,
        runs: Some(4),
        ..Default::default()
    };
    let s2 = run_sweep(&spec, tmp.path(), &resumed, &|_, _| {}).unwrap();
    assert_eq!(s2.status.values().sum::<u64>(), 4);
    assert_eq!(s2.success_rate, s.success_rate);
    // These flights last 0.45-0.6 s: the M4 window (from 1 s) is never reached, so its cell is
    // empty, not 0 (a run that never reached a window must not look perfect).
    let (header, rows) = sorted_rows(tmp.path());
    let col = header.split(',').position(|h| h == "param_error").unwrap();
    for r in rows.iter().filter(|r| r.contains(",ok,")) {
        assert_eq!(r.split(',').nth(col), Some(""), "{r}");
    }
}

#[test]
fn the_paper_sweeps_dt_is_fine_enough_for_abc() {
    // At dt = 5e-5 the gyroscopic β̂₃ mode outruns RK4 in some of examples/sweeps/paper.toml's
    // `abc` runs, which then stop within ≈ 1 ms; at the file's 2e-5 the same runs fly the
    // whole 10 s (docs/performance.md, "A numerical finding the sweeps exposed"). Found by
    // flying the first 300 runs for 2 ms at 5e-5, then the first two failures in full.
    let spec = paper_spec();
    let status = |i: u64, dt: f64, duration: Option<f64>| {
        let mut c = spec.config(i).unwrap();
        c.dt = dt;
        if let Some(d) = duration {
            c.duration = d;
        }
        pmabc_sim::runner::run(&c, &mut []).unwrap().status
    };
    let failing: Vec<u64> = (0..300)
        .filter(|&i| !status(i, 5e-5, Some(0.002)).is_ok())
        .take(2)
        .collect();
    assert!(!failing.is_empty(), "no run of the first 300 fails at 5e-5");
    for i in failing {
        let fine = spec.config(i).unwrap().dt;
        assert_eq!(fine, 2e-5);
        let s = status(i, fine, None);
        assert!(s.is_ok(), "run {i} at {fine}: {s}");
    }
}

#[test]
fn truncations_that_rejection_cannot_sample_are_refused_at_load() {
    // N(0, 0.01²) on [0.032, 0.05] keeps 0.07 % of the mass: rejection would end on its clamp
    // and pile half the samples on 0.032 (sweep audit); a NaN bound is not a bound.
    for (dist, frag) in [
        (
            "{ kind = \"normal\", mean = 0.0, std = 0.01, lo = 0.032, hi = 0.05 }",
            "keeps 0.069 %",
        ),
        (
            "{ kind = \"normal\", mean = 0.0, std = 0.01, lo = nan }",
            "lo = NaN",
        ),
    ] {
        let text = format!("base = \"S1\"\n[[param]]\nkey = \"initial.phi\"\ndist = {dist}\n");
        let e = SweepSpec::from_toml(&text, "<test>")
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains(frag), "{e}");
    }
    // 5 % and more is sampled as before.
    let ok = "base = \"S1\"\n[[param]]\nkey = \"initial.phi\"\ndist = { kind = \"normal\", mean = 0.0, std = 0.01, lo = 0.0, hi = 0.05 }\n";
    assert!(SweepSpec::from_toml(ok, "<test>").is_ok());
}

#[test]
fn each_parameter_draws_from_its_own_stream() {
    // Narrowing one distribution changes that parameter's values only: every other
    // parameter of every run is drawn as before (paired sweeps, common random numbers).
    let a = small();
    let b = SweepSpec::from_toml(
        &small_text().replace("std = 0.05 }", "std = 0.01 }"),
        "<test>",
    )
    .unwrap();
    for i in 0..50 {
        let (sa, sb) = (a.sample(i), b.sample(i));
        assert_ne!(sa[2], sb[2], "run {i}: the changed parameter");
        for k in [0, 1, 3, 4, 5] {
            assert_eq!(sa[k], sb[k], "run {i}, parameter {k}");
        }
    }
}

#[test]
fn a_key_sampled_twice_or_the_seed_is_refused() {
    let twice = "base = \"S1\"\n[[param]]\nkey = \"duration\"\ndist = { kind = \"uniform\", lo = 1.0, hi = 2.0 }\n[[param]]\nkey = \"duration\"\ndist = { kind = \"uniform\", lo = 1.0, hi = 2.0 }\n";
    let seed = "base = \"S1\"\n[[param]]\nkey = \"seed\"\ndist = { kind = \"uniform\", lo = 1.0, hi = 2.0 }\n";
    for (text, frag) in [(twice, "sampled twice"), (seed, "cannot be sampled")] {
        let e = SweepSpec::from_toml(text, "<test>")
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains(frag), "{e}");
    }
}

#[test]
fn a_new_sweep_leaves_no_file_of_an_earlier_one_while_it_runs() {
    let tmp = tempfile::tempdir().unwrap();
    for f in ["summary.json", "runs.parquet"] {
        std::fs::write(tmp.path().join(f), "stale").unwrap();
    }
    let opts = SweepOptions {
        runs: Some(2),
        ..Default::default()
    };
    let dir = tmp.path().to_path_buf();
    run_sweep(&small(), tmp.path(), &opts, &|_, _| {
        assert!(!dir.join("summary.json").exists() && !dir.join("runs.parquet").exists());
    })
    .unwrap();
    let summary = std::fs::read_to_string(tmp.path().join("summary.json")).unwrap();
    assert!(summary.contains("\"runs\": 2"), "{summary}");
}

#[test]
fn stopped_runs_carry_their_step_check_and_the_summary_counts_the_verdicts() {
    // S1 0.09 rad off in roll outruns RK4 at 1e-4 s and stops within 1 ms, while its
    // finer-step solution completes (tests/step_check.rs shows it); S1 from its own start
    // completes at 1e-4 s. So the stopped runs are `step_size`, the others have no check.
    let spec = rolled("");
    let tmp = tempfile::tempdir().unwrap();
    let s = run_sweep(&spec, tmp.path(), &SweepOptions::default(), &|_, _| {}).unwrap();
    let (header, rows) = sorted_rows(tmp.path());
    let h: Vec<&str> = header.split(',').collect();
    let col = |name: &str| h.iter().position(|c| *c == name).unwrap();
    let (phi, status, check) = (col("initial.phi"), col("status"), col("step_check"));
    let mut stopped = 0;
    for r in &rows {
        let f: Vec<&str> = r.split(',').collect();
        if f[phi] == "-0.09" {
            stopped += 1;
            assert_eq!((f[status], f[check]), ("over_spin", "step_size"), "{r}");
        } else {
            assert_eq!((f[status], f[check]), ("ok", ""), "{r}");
        }
    }
    assert!(
        stopped > 0 && stopped < rows.len(),
        "both kinds drawn: {rows:?}"
    );
    assert_eq!(s.step_check.get("step_size"), Some(&(stopped as u64)));
    assert_eq!(s.step_check.len(), 1, "{:?}", s.step_check);
}

/// S1 0.09 rad off in roll (`initial.phi` drawn from −0.09 and 0) for 50 ms with its events
/// inside, with `extra` lines added to the sweep file.
fn rolled(extra: &str) -> SweepSpec {
    let text = format!(
        r#"
        base = "S1"
        runs = 6
        seed = 3
        {extra}
        [[fixed]]
        key = "duration"
        value = 0.05
        [[fixed]]
        key = "events.payload[0].t"
        value = 0.02
        [[fixed]]
        key = "events.payload[1].t"
        value = 0.04
        [[fixed]]
        key = "disturbances.recoil[0].t0"
        value = 0.03
        [[param]]
        key = "initial.phi"
        dist = {{ kind = "choice", values = [-0.09, 0.0] }}
    "#
    );
    SweepSpec::from_toml(&text, "<test>").unwrap()
}

#[test]
fn refine_flies_step_size_stops_again_at_a_quarter_step_and_leaves_the_others_alone() {
    // The rolled runs stop at 1e-4 s because of the step (the test above), and the same
    // flight completes at 2.5e-5 s (tests/step_check.rs). With `refine = 1` they are flown
    // again at 2.5e-5 s, so every run completes; the runs that completed at 1e-4 s are not
    // touched, cell for cell.
    let tmp = tempfile::tempdir().unwrap();
    let (plain, refined) = (tmp.path().join("plain"), tmp.path().join("refined"));
    run_sweep(&rolled(""), &plain, &SweepOptions::default(), &|_, _| {}).unwrap();
    let s = run_sweep(
        &rolled("refine = 1"),
        &refined,
        &SweepOptions::default(),
        &|_, _| {},
    )
    .unwrap();
    let (header, before) = sorted_rows(&plain);
    let (header2, after) = sorted_rows(&refined);
    assert_eq!(header, header2);
    let h: Vec<&str> = header.split(',').collect();
    let col = |name: &str| h.iter().position(|c| *c == name).unwrap();
    let (phi, status, check) = (col("initial.phi"), col("status"), col("step_check"));
    let (k, dt) = (col("refinements"), col("dt_flown"));
    let mut n_refined = 0;
    for (b, a) in before.iter().zip(&after) {
        let (fb, fa): (Vec<&str>, Vec<&str>) = (b.split(',').collect(), a.split(',').collect());
        assert_eq!(fa[status], "ok", "{a}");
        assert_eq!(fa[check], "", "a completed flight has no check: {a}");
        if fb[phi] == "-0.09" {
            n_refined += 1;
            assert_eq!((fb[status], fb[k], fb[dt]), ("over_spin", "0", "0.0001"));
            assert_eq!((fa[k], fa[dt].parse::<f64>().unwrap()), ("1", 1e-4 / 4.0));
        } else {
            assert_eq!(a, b, "a run that completed at dt is not flown again");
        }
    }
    assert!(n_refined > 0 && n_refined < after.len(), "{after:?}");
    assert_eq!(s.success_rate, 1.0);
    assert_eq!(s.refined.get(&1), Some(&(n_refined as u64)));
    assert!(s.step_check.is_empty(), "{:?}", s.step_check);
}

#[test]
fn refine_flies_again_in_clocked_turbulence_and_not_in_turbulence_drawn_per_step() {
    // Light Dryden turbulence on the rolled runs. Drawn per step, a flight at dt/4 would meet
    // other gusts, so the stops are `not_comparable` and stay as they are; on its 1 kHz clock
    // the gusts are the same at both steps (tests/wind.rs), so the stops are checked and, the
    // step being what stopped them (as in still air: 50 ms of 0.5 m/s turbulence cannot
    // upset the flight), flown again at dt/4 to the end.
    let wind = |clock: &str| {
        format!(
            "refine = 1\n[[fixed]]\nkey = \"disturbances.wind\"\nvalue = {{ dryden = {{ kind = \"low_altitude\", w20 = 5.0, altitude = 2.0, airspeed = 1.0{clock} }} }}"
        )
    };
    let tmp = tempfile::tempdir().unwrap();
    let go = |extra: &str, dir: &str| {
        let out = tmp.path().join(dir);
        let s = run_sweep(&rolled(extra), &out, &SweepOptions::default(), &|_, _| {}).unwrap();
        (s, sorted_rows(&out))
    };
    let (per_step, (header, drawn)) = go(&wind(""), "per_step");
    let (clocked, (_, ticked)) = go(&wind(", rate_hz = 1000.0"), "clocked");
    let h: Vec<&str> = header.split(',').collect();
    let col = |name: &str| h.iter().position(|c| *c == name).unwrap();
    let (phi, status, check, k) = (
        col("initial.phi"),
        col("status"),
        col("step_check"),
        col("refinements"),
    );
    let rolled_rows = |rows: &[String]| {
        rows.iter()
            .map(|r| r.split(',').map(str::to_owned).collect::<Vec<_>>())
            .filter(|f| f[phi] == "-0.09")
            .collect::<Vec<_>>()
    };
    let (a, b) = (rolled_rows(&drawn), rolled_rows(&ticked));
    assert!(!a.is_empty() && a.len() == b.len(), "{drawn:?}");
    for f in &a {
        assert_eq!(
            (f[status].as_str(), f[check].as_str(), f[k].as_str()),
            ("over_spin", "not_comparable", "0"),
            "{f:?}"
        );
    }
    for f in &b {
        assert_eq!((f[status].as_str(), f[k].as_str()), ("ok", "1"), "{f:?}");
    }
    assert!(per_step.success_rate < 1.0 && !per_step.refined.contains_key(&1));
    assert_eq!(clocked.success_rate, 1.0);
    assert_eq!(clocked.refined.get(&1), Some(&(b.len() as u64)));
}

#[test]
fn a_refinement_that_would_exceed_the_step_limit_is_not_flown() {
    // The scenario limit of 1e9 steps holds for refined flights too. S1 0.03 rad off in roll
    // at dt = 4e-4 s stops within milliseconds because of the step: at 1e-4 s the same flight
    // passes that stop. A 1e6 N·m roll torque from t = 0.1 s then stops any flight a step
    // later, so a refined flight would end at 0.1 s, not at the end. The duration, 2e5 s, is
    // 5e8 steps of 4e-4 s (allowed) and 2e9 of 1e-4 s: the refinement is refused, and the
    // row keeps the first flight with its `step_size` verdict. (At 7 s instead of 2e5 s the
    // same run is refined once and stops at 0.1 s; without the guard so would this one.)
    let text = |duration: &str| {
        format!(
            r#"
        base = "S1"
        runs = 1
        seed = 3
        refine = 1
        [[fixed]]
        key = "duration"
        value = {duration}
        [[fixed]]
        key = "dt"
        value = 4e-4
        [[fixed]]
        key = "initial.phi"
        value = -0.03
        [[fixed]]
        key = "disturbances.injection"
        value = [{{ t_start = 0.1, torque = [1e6, 0.0, 0.0] }}]
    "#
        )
    };
    let row = |duration: &str| {
        let tmp = tempfile::tempdir().unwrap();
        let spec = SweepSpec::from_toml(&text(duration), "<test>").unwrap();
        let s = run_sweep(&spec, tmp.path(), &SweepOptions::default(), &|_, _| {}).unwrap();
        let (header, rows) = sorted_rows(tmp.path());
        let h: Vec<String> = header.split(',').map(str::to_owned).collect();
        let f: Vec<String> = rows[0].split(',').map(str::to_owned).collect();
        let get = |name: &str| f[h.iter().position(|c| c == name).unwrap()].clone();
        (
            get("step_check"),
            get("refinements"),
            get("dt_flown"),
            get("t_end").parse::<f64>().unwrap(),
            s.refined,
        )
    };
    let (check, k, dt, t_end, refined) = row("2e5");
    assert_eq!(
        (check.as_str(), k.as_str(), dt.as_str()),
        ("step_size", "0", "0.0004")
    );
    assert!(t_end < 0.01, "{t_end}");
    assert!(refined.is_empty(), "{refined:?}");
    let (_, k, dt, t_end, _) = row("7.0");
    assert_eq!((k.as_str(), dt.as_str()), ("1", "0.0001"));
    assert!((t_end - 0.1).abs() < 1e-3, "{t_end}");
}

#[test]
fn refine_beyond_its_limit_is_refused_naming_the_field() {
    let text = "base = \"S1\"\nruns = 2\nrefine = 5\n";
    let e = SweepSpec::from_toml(text, "<test>")
        .unwrap_err()
        .to_string();
    assert!(e.contains("refine = 5") && e.contains("0..=4"), "{e}");
}

#[test]
fn a_refine_of_zero_keeps_the_fingerprint_of_a_file_without_it() {
    // Directories written before `refine` existed must stay resumable.
    let a = pmabc_sim::sweep::fingerprint(&small());
    let b = pmabc_sim::sweep::fingerprint(
        &SweepSpec::from_toml(&format!("refine = 0\n{}", small_text()), "<test>").unwrap(),
    );
    let c = pmabc_sim::sweep::fingerprint(
        &SweepSpec::from_toml(&format!("refine = 1\n{}", small_text()), "<test>").unwrap(),
    );
    assert_eq!(a, b);
    assert_ne!(
        a, c,
        "refinement changes the rows, so it is part of the sweep"
    );
}

#[test]
fn resuming_a_directory_of_an_earlier_version_says_so_and_keeps_it() {
    // A runs.csv whose header lacks columns this version writes (here the step-check ones)
    // cannot be completed consistently; the message says which, and the file is untouched.
    let spec = small();
    let tmp = tempfile::tempdir().unwrap();
    let old_header: Vec<String> = spec
        .csv_header()
        .split(',')
        .filter(|c| !matches!(*c, "step_check" | "refinements" | "dt_flown"))
        .map(String::from)
        .collect();
    let csv = tmp.path().join("runs.csv");
    let text = format!("{}\n0,1,2\n", old_header.join(","));
    std::fs::write(&csv, &text).unwrap();
    let opts = SweepOptions {
        resume: true,
        ..Default::default()
    };
    let e = run_sweep(&spec, tmp.path(), &opts, &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("earlier version of pmabc"), "{e}");
    assert!(e.contains("step_check, refinements, dt_flown"), "{e}");
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), text);
}

#[test]
fn resuming_the_directory_of_a_sweep_with_fewer_parameters_names_another_sweep() {
    // A sweep sampling one key fewer writes a header that is a subset of this one's too, but
    // it is another sweep, not an earlier version of pmabc: the message must not send the
    // user looking for a version mismatch.
    let tmp = tempfile::tempdir().unwrap();
    let fewer = small_text().replace(
        "[[param]]\n        key = \"controller.model.ix\"\n        mode = \"scale\"\n        dist = { kind = \"normal\", mean = 1.0, std = 0.05 }",
        "",
    );
    assert_ne!(fewer, small_text());
    let spec = SweepSpec::from_toml(&fewer, "<test>").unwrap();
    let opts = SweepOptions {
        runs: Some(1),
        ..Default::default()
    };
    run_sweep(&spec, tmp.path(), &opts, &|_, _| {}).unwrap();
    let resume = SweepOptions {
        resume: true,
        ..Default::default()
    };
    let e = run_sweep(&small(), tmp.path(), &resume, &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(!e.contains("earlier version"), "{e}");
    assert!(e.contains("another sweep"), "{e}");
}

#[test]
fn refine_with_the_adaptive_integrator_is_refused_naming_both() {
    // Dormand–Prince runs have no step check (their step is error-controlled), so `refine`
    // could never fly anything again: a file asking for it is a mistake, said at load.
    let dopri = "[[fixed]]\nkey = \"integrator\"\nvalue = { kind = \"dopri5\", rtol = 1e-8, atol = 1e-10 }\n";
    let e = SweepSpec::from_toml(&format!("refine = 1\n{}{dopri}", small_text()), "<test>")
        .unwrap_err()
        .to_string();
    assert!(e.contains("refine = 1") && e.contains("dopri5"), "{e}");
    // Without refine the same file loads, and so does refine with RK4.
    SweepSpec::from_toml(&format!("{}{dopri}", small_text()), "<test>").unwrap();
    SweepSpec::from_toml(&format!("refine = 1\n{}", small_text()), "<test>").unwrap();
}

#[test]
fn setting_a_fixed_key_to_its_own_value_keeps_the_sweep_and_its_fingerprint() {
    // `pmabc sweep f.toml --dt 1e-4` on a file whose fixed dt is 1e-4 is the file's own
    // sweep: a --resume with or without the flag must be accepted, so the override may not
    // reorder the fixed list (the fingerprint hashes it in order).
    let text = "base = \"S1\"\nruns = 2\n[[fixed]]\nkey = \"dt\"\nvalue = 1e-4\n[[fixed]]\nkey = \"limits.rate\"\nvalue = 90.0\n";
    let plain = SweepSpec::from_toml(text, "<test>").unwrap();
    let mut file = pmabc_sim::sweep::SweepFile::from_toml(text, "<test>").unwrap();
    assert_eq!(file.fixed.first().map(|f| f.key.as_str()), Some("dt"));
    file.set_fixed("dt", toml::Value::Float(1e-4));
    let same = SweepSpec::load(file.clone(), "<test>").unwrap();
    assert_eq!(
        pmabc_sim::sweep::fingerprint(&same),
        pmabc_sim::sweep::fingerprint(&plain)
    );
    // Another value is another sweep, set once: no second dt left to override it.
    file.set_fixed("dt", toml::Value::Float(5e-5));
    assert_eq!(file.fixed.iter().filter(|f| f.key == "dt").count(), 1);
    let other = SweepSpec::load(file, "<test>").unwrap();
    assert_eq!(other.config(0).unwrap().dt, 5e-5);
    assert_ne!(
        pmabc_sim::sweep::fingerprint(&other),
        pmabc_sim::sweep::fingerprint(&plain)
    );
}

#[test]
fn refined_sweeps_do_not_depend_on_the_thread_count_and_resume_without_repeats() {
    // A refined run's row depends only on (seed, i) as every row does: one thread or two, and
    // a sweep stopped after 2 runs then resumed, give the same rows, each once.
    let tmp = tempfile::tempdir().unwrap();
    let spec = rolled("refine = 1");
    let dirs: Vec<_> = ["one", "two", "resumed"]
        .iter()
        .map(|d| tmp.path().join(d))
        .collect();
    for (dir, jobs) in dirs.iter().zip([1, 2]) {
        let opts = SweepOptions {
            jobs: Some(jobs),
            ..Default::default()
        };
        run_sweep(&spec, dir, &opts, &|_, _| {}).unwrap();
    }
    let first = SweepOptions {
        runs: Some(2),
        ..Default::default()
    };
    run_sweep(&spec, &dirs[2], &first, &|_, _| {}).unwrap();
    let rest = SweepOptions {
        resume: true,
        jobs: Some(2),
        ..Default::default()
    };
    let s = run_sweep(&spec, &dirs[2], &rest, &|_, _| {}).unwrap();
    assert_eq!(s.resumed, 2);
    let one = sorted_rows(&dirs[0]);
    assert_eq!(one, sorted_rows(&dirs[1]));
    assert_eq!(one, sorted_rows(&dirs[2]));
    assert!(
        one.1.iter().any(|r| r.contains(",1,0.000025,")),
        "{:?}",
        one.1
    );
}

#[test]
fn a_sampled_dt_is_refined_from_its_own_value_and_its_column_keeps_the_sample() {
    // S1 0.09 rad off in roll stops at 1e-4 s because of the step, and flies at 5e-5 s
    // (step_check.rs module docs: 5.37 rad/s at most). With dt drawn from both, the 1e-4 runs
    // are refined once, to 2.5e-5 s, the 5e-5 runs not at all; the `dt` column keeps the
    // drawn value (it is the sample, which identifies the run), `dt_flown` the step flown.
    let spec = rolled("refine = 1\n[[param]]\nkey = \"dt\"\ndist = { kind = \"choice\", values = [1e-4, 5e-5] }\n");
    let text = spec.csv_header();
    assert!(text.contains(",dt,"), "{text}");
    let tmp = tempfile::tempdir().unwrap();
    let opts = SweepOptions {
        runs: Some(16),
        ..Default::default()
    };
    run_sweep(&spec, tmp.path(), &opts, &|_, _| {}).unwrap();
    let (header, rows) = sorted_rows(tmp.path());
    let h: Vec<&str> = header.split(',').collect();
    let col = |name: &str| h.iter().position(|c| *c == name).unwrap();
    let (phi, dt, k, flown, status) = (
        col("initial.phi"),
        col("dt"),
        col("refinements"),
        col("dt_flown"),
        col("status"),
    );
    let mut kinds = std::collections::BTreeSet::new();
    for r in &rows {
        let f: Vec<&str> = r.split(',').collect();
        let (drawn, flown) = (
            f[dt].parse::<f64>().unwrap(),
            f[flown].parse::<f64>().unwrap(),
        );
        assert_eq!(f[status], "ok", "{r}");
        let expect = match (f[phi], drawn == 1e-4) {
            ("-0.09", true) => (1, 2.5e-5),
            _ => (0, drawn),
        };
        assert_eq!((f[k].parse::<u32>().unwrap(), flown), expect, "{r}");
        kinds.insert((f[phi].to_string(), f[dt].to_string()));
    }
    assert!(
        kinds.contains(&("-0.09".to_string(), "0.0001".to_string())),
        "{kinds:?}"
    );
    assert!(
        kinds.contains(&("-0.09".to_string(), "0.00005".to_string())),
        "{kinds:?}"
    );
}

#[test]
fn resuming_with_another_refine_is_refused_and_the_message_says_refine_may_differ() {
    // The header is the same (refinement adds no column), so only the fingerprint tells the
    // two sweeps apart; its message must list refine among what may differ, since a user who
    // changed only --refine (or --dt) changed neither the seed nor a distribution.
    let tmp = tempfile::tempdir().unwrap();
    let first = SweepOptions {
        runs: Some(1),
        ..Default::default()
    };
    run_sweep(&rolled(""), tmp.path(), &first, &|_, _| {}).unwrap();
    let resume = SweepOptions {
        resume: true,
        ..Default::default()
    };
    let e = run_sweep(&rolled("refine = 1"), tmp.path(), &resume, &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("another sweep"), "{e}");
    assert!(e.contains("refine") && e.contains("fixed"), "{e}");
}
