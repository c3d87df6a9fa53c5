//! The `pmabc` binary: exit codes, messages, and that rejected input writes nothing.

use std::path::Path;
use std::process::{Command, Output};

fn pmabc(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pmabc"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run pmabc")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A rejected invocation: (what, scenario file to write as `case.toml` or none, arguments
/// after `run`, fragment expected on stderr). `--out out` is appended.
const BAD_RUNS: &[(&str, Option<&str>, &[&str], &str)] = &[
    (
        "negative vehicle mass",
        Some("[vehicle]\nm_o = -1.0\n"),
        &["case.toml"],
        "case.toml:2:7: vehicle.m_o = -1 is not allowed (must be finite and > 0)",
    ),
    (
        "unknown field",
        Some("[plant]\nactuators = \"ideal\"\n"),
        &["case.toml"],
        "plant.actuators: unknown field `actuators`",
    ),
    (
        "negative payload mass",
        Some("[[events.payload]]\nt = 2.0\nmass = -1.0\n"),
        &["case.toml"],
        "events.payload[0].mass = -1 is not allowed (must be finite and >= 0 kg)",
    ),
    (
        "TOML syntax error",
        Some("duration = \n"),
        &["case.toml"],
        "case.toml:1:12: TOML syntax",
    ),
    (
        "--preset for the non-adaptive baseline",
        Some("[controller]\nkind = \"backstepping\"\n"),
        &["case.toml", "--preset", "abc"],
        "--preset abc is only valid for controller.kind = \"pmabc\"",
    ),
    (
        "--preset with --controller pid",
        None,
        &["S2", "--controller", "pid", "--preset", "abc"],
        "--preset abc selects a PMABC preset and cannot be combined with --controller pid",
    ),
    (
        "unknown controller",
        None,
        &["S2", "--controller", "lqr"],
        "unknown controller `lqr` (allowed: pmabc, pid, se3)",
    ),
    (
        "bad PID gain",
        Some("[controller]\nkind = \"pid\"\n[controller.pid]\nrate_p = -1.0\n"),
        &["case.toml"],
        "case.toml:4:10: controller.pid.rate_p = -1 is not allowed (must be finite and > 0)",
    ),
    (
        "PMABC gains with kind = \"se3\"",
        Some("[controller]\nkind = \"se3\"\n[controller.roll]\nc1 = 2.0\n"),
        &["case.toml"],
        "case.toml:4:6: controller.roll.c1 is not used by controller.kind = \"se3\"",
    ),
    (
        "--dt out of range",
        None,
        &["S1", "--dt", "0.5"],
        "dt = 0.5 is not allowed (must be in (0, 0.01] s) (set by --dt)",
    ),
    (
        "--log-every 0",
        None,
        &["S1", "--log-every", "0"],
        "log_every = 0 is not allowed (must be >= 1) (set by --log-every)",
    ),
    (
        "--duration negative",
        None,
        &["S1", "--duration=-1"],
        "duration = -1 is not allowed",
    ),
    (
        "unknown preset",
        None,
        &["S1", "--preset", "fast"],
        "unknown preset `fast` (allowed: literal, faithful, corrected, practical, abc)",
    ),
    // Negative numbers are values: they reach the scenario's validation (field, value, allowed
    // range), the same message as the `--dt=-1` spelling, not clap's "unexpected argument".
    (
        "--dt negative",
        None,
        &["S1", "--dt", "-1"],
        "built-in S1: dt = -1 is not allowed (must be in (0, 0.01] s) (set by --dt)",
    ),
    (
        "--duration negative, separate value",
        None,
        &["S1", "--duration", "-3"],
        "duration = -3 is not allowed (must be finite and > 0 s) (set by --duration)",
    ),
    (
        "--log-every negative",
        None,
        &["S1", "--log-every", "-1"],
        "log_every = -1 is not allowed (must be >= 1)",
    ),
    (
        "a scenario path that does not exist",
        None,
        &["missing/case.toml"],
        "cannot read missing/case.toml: no such file",
    ),
    (
        "unknown scenario",
        None,
        &["S9"],
        "`S9` is neither a scenario file nor a built-in scenario (built-ins: S0, S1, S2, S3, S4, S5, S6)",
    ),
];

#[test]
fn rejected_input_exits_2_with_a_clear_message_and_writes_nothing() {
    for (what, file, args, fragment) in BAD_RUNS {
        let dir = tempfile::tempdir().unwrap();
        if let Some(f) = file {
            std::fs::write(dir.path().join("case.toml"), f).unwrap();
        }
        let mut argv = vec!["run"];
        argv.extend_from_slice(args);
        argv.extend_from_slice(&["--out", "out"]);
        let o = pmabc(&argv, dir.path());
        let err = text(&o.stderr);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{what}: exit code; stderr:\n{err}"
        );
        assert!(
            err.contains(fragment),
            "{what}: stderr lacks `{fragment}`:\n{err}"
        );
        assert!(
            !dir.path().join("out").exists(),
            "{what}: created the output directory"
        );
        let mut left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        left.retain(|n| n != "case.toml");
        assert!(left.is_empty(), "{what}: wrote {left:?}");
    }
}

#[test]
fn run_writes_the_timeseries_and_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let o = pmabc(
        &["run", "s1", "--out", "out/S1", "--duration", "0.05"],
        dir.path(),
    );
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(0), "stdout:\n{out}\nstderr:\n{err}");
    assert!(
        out.starts_with("S1: ") && out.contains("(pmabc/corrected)") && out.contains("500 steps"),
        "{out}"
    );
    assert!(
        err.contains("note: --duration 0.05: dropped"),
        "the later events are dropped with a note: {err}"
    );
    for f in ["timeseries.csv", "summary.json"] {
        let meta = std::fs::metadata(dir.path().join("out/S1").join(f))
            .unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(meta.len() > 0, "{f} is empty");
    }
}

#[test]
fn a_stop_the_step_caused_is_said_so_with_the_step_to_fly_instead() {
    // S1 0.09 rad off in roll outruns RK4 at 1e-4 s (docs/scenarios.md, "Was it the step?");
    // tests/step_check.rs in pmabc-sim shows the finer-step solution completes.
    let dir = tempfile::tempdir().unwrap();
    let s1 = text(&pmabc(&["scenario", "print", "S1"], dir.path()).stdout);
    assert!(s1.contains("\nphi = 0.0\n"), "{s1}");
    let case = s1.replacen("\nphi = 0.0\n", "\nphi = -0.09\n", 1);
    std::fs::write(dir.path().join("case.toml"), case).unwrap();
    let o = pmabc(
        &["run", "case.toml", "--out", "out", "--duration", "0.05"],
        dir.path(),
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "stderr:\n{err}");
    assert!(
        err.contains("error: the flight did not complete: over_spin"),
        "{err}"
    );
    assert!(
        err.contains("note: at dt/4 = 2.5e-5 s the same flight passes")
            && err.contains("--dt 2.5e-5"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("out/summary.json")).unwrap())
            .unwrap();
    let check = &summary["status"]["step_check"];
    assert_eq!(check["verdict"], "step_size", "{summary}");
    assert_eq!(check["status"], "ok", "{summary}");
    assert_eq!(check["dt"], 2.5e-5, "{summary}");
}

#[test]
fn printed_scenarios_are_accepted_unchanged_and_resolve_alike() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["S0", "S1", "S2", "S3", "S4", "S5", "S6"] {
        for extra in [&[][..], &["--explicit"][..]] {
            let mut argv = vec!["scenario", "print", name];
            argv.extend_from_slice(extra);
            let o = pmabc(&argv, dir.path());
            assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
            let file = dir.path().join(format!("{name}.toml"));
            std::fs::write(&file, &o.stdout).unwrap();
            let direct = pmabc(&["scenario", "check", name], dir.path());
            let printed = pmabc(&["scenario", "check", file.to_str().unwrap()], dir.path());
            assert_eq!(
                printed.status.code(),
                Some(0),
                "{name} {extra:?}: {}",
                text(&printed.stderr)
            );
            assert_eq!(
                text(&printed.stdout),
                text(&direct.stdout),
                "{name} {extra:?}"
            );
        }
    }
}

#[test]
fn controller_flag_selects_the_baselines_and_printed_files_run_bit_identically() {
    // `pmabc run S2 --controller K` flies K (the label says so), and the printed scenario
    // (inherited and explicit) runs to the same bytes as the flag. 0.3 s keeps it quick.
    let dir = tempfile::tempdir().unwrap();
    for kind in ["pid", "se3"] {
        let direct = pmabc(
            &[
                "run",
                "S2",
                "--controller",
                kind,
                "--duration",
                "0.3",
                "--out",
                "direct",
            ],
            dir.path(),
        );
        assert_eq!(direct.status.code(), Some(0), "{}", text(&direct.stderr));
        assert!(
            text(&direct.stdout).contains(&format!("S2: ok ({kind}),")),
            "{}",
            text(&direct.stdout)
        );
        assert!(
            text(&direct.stderr).contains("note: --controller"),
            "the dropped preset is noted: {}",
            text(&direct.stderr)
        );
        let want = std::fs::read(dir.path().join("direct/timeseries.csv")).unwrap();
        for extra in [&[][..], &["--explicit"][..]] {
            let mut argv = vec!["scenario", "print", "S2", "--controller", kind];
            argv.extend_from_slice(extra);
            let o = pmabc(&argv, dir.path());
            assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
            let printed = text(&o.stdout);
            assert!(
                printed.contains(&format!("\nkind = \"{kind}\"\n")),
                "{printed}"
            );
            assert!(
                printed.contains(&format!("\n[controller.{kind}]\n")),
                "{printed}"
            );
            let file = dir.path().join(format!("{kind}.toml"));
            std::fs::write(&file, &o.stdout).unwrap();
            let run = pmabc(
                &[
                    "run",
                    file.to_str().unwrap(),
                    "--duration",
                    "0.3",
                    "--out",
                    "printed",
                ],
                dir.path(),
            );
            assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
            let got = std::fs::read(dir.path().join("printed/timeseries.csv")).unwrap();
            assert!(
                got == want,
                "{kind} {extra:?}: printed file runs differently"
            );
        }
    }
    // --controller pmabc on a pid file switches back (and --preset then applies).
    std::fs::write(
        dir.path().join("pid.toml"),
        "[controller]\nkind = \"pid\"\n[controller.pid]\nrate_p = 20.0\n",
    )
    .unwrap();
    let o = pmabc(
        &[
            "scenario",
            "check",
            "pid.toml",
            "--controller",
            "pmabc",
            "--preset",
            "abc",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("(pmabc/abc,"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn preset_flag_overrides_the_scenario_preset() {
    let dir = tempfile::tempdir().unwrap();
    let o = pmabc(&["scenario", "print", "S1", "--preset", "abc"], dir.path());
    let out = text(&o.stdout);
    assert!(out.contains("\npreset = \"abc\"\n"), "{out}");
    assert!(
        out.contains("\n# di = \"off\"\n"),
        "the inherited switches are the abc preset's"
    );
    let o = pmabc(&["scenario", "check", "S1", "--preset", "ABC"], dir.path());
    assert!(
        text(&o.stdout).contains("(pmabc/abc,"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn list_names_every_builtin_with_its_description() {
    let dir = tempfile::tempdir().unwrap();
    let o = pmabc(&["scenario", "list"], dir.path());
    let out = text(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 7, "{out}");
    for (l, name) in lines.iter().zip(["S0", "S1", "S2", "S3", "S4", "S5", "S6"]) {
        assert!(l.starts_with(name) && l.len() > name.len() + 10, "{l}");
    }
}

#[test]
fn the_circle_example_prints_checks_and_runs() {
    let dir = tempfile::tempdir().unwrap();
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/scenarios/circle.toml"
    );
    let direct = pmabc(&["scenario", "check", example], dir.path());
    assert_eq!(direct.status.code(), Some(0), "{}", text(&direct.stderr));
    for extra in [&[][..], &["--explicit"][..]] {
        let mut argv = vec!["scenario", "print", example];
        argv.extend_from_slice(extra);
        let o = pmabc(&argv, dir.path());
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        assert!(text(&o.stdout)
            .contains("\n[references.trajectory]\n# Kind of trajectory.\nkind = \"circle\"\n"));
        let file = dir.path().join("printed.toml");
        std::fs::write(&file, &o.stdout).unwrap();
        let printed = pmabc(&["scenario", "check", file.to_str().unwrap()], dir.path());
        assert_eq!(printed.status.code(), Some(0), "{}", text(&printed.stderr));
        assert_eq!(text(&printed.stdout), text(&direct.stdout), "{extra:?}");
    }
    let o = pmabc(
        &["run", example, "--out", "out", "--duration", "0.05"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).starts_with("circle: ok (pmabc/practical)"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn a_closed_output_pipe_ends_the_program_quietly() {
    // `pmabc scenario print S1 | head -1`: the reader is gone before pmabc writes (the read
    // end is closed right after the spawn, long before the child has parsed its arguments),
    // so its write fails with EPIPE. That ends it with status 0 and no panic message, as Unix
    // filters do.
    let dir = tempfile::tempdir().unwrap();
    for args in [&["scenario", "print", "S1"][..], &["scenario", "list"]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_pmabc"))
            .args(args)
            .current_dir(dir.path())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("run pmabc");
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o.stderr));
        assert!(!text(&o.stderr).contains("panicked"), "{}", text(&o.stderr));
    }
}

#[test]
fn negative_values_get_the_same_message_in_both_spellings() {
    let dir = tempfile::tempdir().unwrap();
    for (flag, value) in [("--dt", "-1"), ("--duration", "-3")] {
        let apart = pmabc(&["run", "S1", flag, value, "--out", "out"], dir.path());
        let joined = pmabc(
            &["run", "S1", &format!("{flag}={value}"), "--out", "out"],
            dir.path(),
        );
        assert_eq!(apart.status.code(), Some(2), "{flag} {value}");
        let err = text(&apart.stderr);
        assert_eq!(err, text(&joined.stderr), "{flag} {value}");
        // One error: the invalid value itself, not also every event it would leave "outside"
        // a negative duration.
        assert_eq!(err.lines().count(), 1, "{flag} {value}: {err}");
    }
}

#[test]
fn run_without_out_writes_to_out_slash_the_scenario_name() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("case.toml"), "duration = 0.01\n").unwrap();
    for (scenario, out) in [
        ("S1", "out/S1"),
        ("s0", "out/S0"),
        ("case.toml", "out/case"),
    ] {
        let o = pmabc(&["run", scenario, "--duration", "0.01"], dir.path());
        assert!(o.status.success(), "{scenario}: {}", text(&o.stderr));
        for f in ["timeseries.csv", "summary.json"] {
            assert!(
                dir.path().join(out).join(f).is_file(),
                "{scenario}: no {out}/{f}"
            );
        }
    }
}

/// The OS error appears exactly once in the message (it used to be chained twice).
fn os_error_once(err: &str) {
    assert_eq!(err.matches("(os error").count(), 1, "{err}");
    let errors = err.lines().filter(|l| !l.starts_with("note: ")).count();
    assert_eq!(errors, 1, "{err}");
}

#[test]
fn an_unwritable_output_directory_is_reported_once_and_reproduce_checks_it_first() {
    let dir = tempfile::tempdir().unwrap();
    // A regular file where a directory is needed: create_dir_all fails with ENOTDIR.
    std::fs::write(dir.path().join("blocker"), "").unwrap();
    let o = pmabc(
        &["run", "S1", "--duration", "0.01", "--out", "blocker/sub"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(err.contains("blocker/sub"), "{err}");
    os_error_once(&err);

    let o = pmabc(
        &["reproduce", "--quick", "--out", "blocker/sub"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(err.contains("cannot write to blocker/sub"), "{err}");
    os_error_once(&err);
    // Nothing ran: the study prints its summary line only after its runs.
    assert!(text(&o.stdout).is_empty(), "{}", text(&o.stdout));
}
