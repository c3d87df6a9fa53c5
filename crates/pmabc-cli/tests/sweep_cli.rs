//! `pmabc sweep` end to end: a sweep SIGKILLed mid-way and resumed gives exactly the rows of an
//! uninterrupted sweep (none missing, none repeated), and `--jobs 1` equals `--jobs 2`.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

const SWEEP: &str = r#"
base = "S1"
runs = 24
seed = 11
[[fixed]]
key = "duration"
value = 0.6
[[param]]
key = "disturbances.recoil[0].severity"
dist = { kind = "uniform", lo = 0.0, hi = 1.0 }
[[param]]
key = "events.payload[0].t"
dist = { kind = "uniform", lo = 0.1, hi = 0.3 }
[[param]]
key = "events.payload[1].t"
dist = { kind = "uniform", lo = 0.35, hi = 0.55 }
[[param]]
key = "controller.preset"
dist = { kind = "choice", values = ["corrected", "practical", "abc"] }
"#;

fn pmabc(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pmabc"))
        .args(args)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap()
}

fn rows(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let mut r: Vec<String> = text.lines().skip(1).map(String::from).collect();
    r.sort_by_key(|l| l.split(',').next().unwrap().parse::<u64>().unwrap());
    r
}

#[test]
fn killed_and_resumed_equals_uninterrupted_and_jobs_do_not_matter() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    std::fs::write(&file, SWEEP).unwrap();
    let f = file.to_str().unwrap();
    let full = tmp.path().join("full");
    assert!(pmabc(&["sweep", f, "--jobs", "2"], &full).status.success());
    let one = tmp.path().join("one");
    assert!(pmabc(&["sweep", f, "--jobs", "1"], &one).status.success());
    assert_eq!(rows(&full), rows(&one));
    assert_eq!(rows(&full).len(), 24);

    // Start, wait for a few finished rows, SIGKILL, resume.
    let part = tmp.path().join("part");
    let mut child = Command::new(env!("CARGO_BIN_EXE_pmabc"))
        .args(["sweep", f, "--jobs", "1", "--out"])
        .arg(&part)
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        let n = std::fs::read_to_string(part.join("runs.csv"))
            .map(|t| t.lines().count())
            .unwrap_or(0);
        if n >= 4 || start.elapsed() > Duration::from_secs(60) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let before = std::fs::read_to_string(part.join("runs.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(before >= 4, "the sweep wrote nothing before the kill");
    let out = pmabc(&["sweep", f, "--jobs", "2", "--resume"], &part);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(rows(&part), rows(&full));
    assert!(part.join("summary.json").exists());
}

#[test]
fn bad_sweep_exits_2() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("bad.toml");
    std::fs::write(&file, "base = \"S1\"\nruns = 3\n[[param]]\nkey = \"vehicle.m_o\"\ndist = { kind = \"uniform\", lo = 1.0, hi = 0.5 }\n").unwrap();
    let out = pmabc(&["sweep", file.to_str().unwrap()], &tmp.path().join("o"));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("lo < hi"));
    assert!(!tmp.path().join("o").exists());
}

#[test]
fn an_output_that_cannot_be_written_exits_1() {
    // Exit code 1 is for outputs that could not be written, 2 for invalid input only: a
    // directory in the way of summary.json's temporary file makes its write fail after the
    // runs (the same mapping as `pmabc margin`'s).
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    std::fs::write(
        &file,
        short_s1(
            "base = \"S1\"\nruns = 2\nseed = 1",
            [0.5, 0.1, 0.3, 0.2],
            "",
        ),
    )
    .unwrap();
    let out_dir = tmp.path().join("o");
    std::fs::create_dir_all(out_dir.join("summary.json.partial")).unwrap();
    let out = pmabc(&["sweep", file.to_str().unwrap()], &out_dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("summary.json"), "{err}");
    // The runs themselves were written.
    assert_eq!(rows(&out_dir).len(), 2);
}

/// A sweep file over S1 shortened to `d[0]` s with its pick-up, drop and shot moved inside it
/// (at `d[1]`, `d[2]`, `d[3]` s): `head` (base, runs, seed, …) first, then those fixed keys,
/// then `rest` (more `[[fixed]]` or `[[param]]` tables).
fn short_s1(head: &str, d: [f64; 4], rest: &str) -> String {
    let keys = [
        "duration",
        "events.payload[0].t",
        "events.payload[1].t",
        "disturbances.recoil[0].t0",
    ];
    let fixed: String = keys
        .iter()
        .zip(d)
        .map(|(k, v)| format!("[[fixed]]\nkey = \"{k}\"\nvalue = {v:?}\n"))
        .collect();
    format!("{head}\n{fixed}{rest}")
}

#[test]
fn dt_and_refine_on_the_command_line_are_the_file_settings() {
    // `--dt` replaces the file's fixed dt and `--refine` its refine: the rows are those of a
    // file that says the same, and a --resume without the flags is another sweep.
    let tmp = tempfile::tempdir().unwrap();
    let base = short_s1(
        "base = \"S1\"\nruns = 3\nseed = 5",
        [0.05, 0.02, 0.04, 0.03],
        "[[fixed]]\nkey = \"dt\"\nvalue = 1e-4\n[[param]]\nkey = \"initial.phi\"\ndist = { kind = \"choice\", values = [-0.09, 0.0] }\n",
    );
    let plain = tmp.path().join("plain.toml");
    std::fs::write(&plain, &base).unwrap();
    let edited = tmp.path().join("edited.toml");
    std::fs::write(
        &edited,
        format!(
            "refine = 1\n{}",
            base.replace("value = 1e-4", "value = 5e-5")
        ),
    )
    .unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let p = plain.to_str().unwrap();
    let out = pmabc(&["sweep", p, "--dt", "5e-5", "--refine", "1"], &a);
    assert!(out.status.success(), "{out:?}");
    assert!(pmabc(&["sweep", edited.to_str().unwrap()], &b)
        .status
        .success());
    assert_eq!(rows(&a), rows(&b));
    let again = pmabc(&["sweep", p, "--resume"], &a);
    assert_eq!(again.status.code(), Some(2), "{again:?}");
    for bad in [["--dt", "0"], ["--refine", "9"]] {
        let mut args = vec!["sweep", p];
        args.extend(bad);
        let out = pmabc(&args, &tmp.path().join("c"));
        assert_eq!(out.status.code(), Some(2), "{bad:?}: {out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(bad[0].trim_start_matches('-')),
            "{bad:?}: {err}"
        );
    }
}

#[test]
fn dt_on_the_command_line_is_refused_when_the_file_samples_dt() {
    // `--dt` replaces a fixed dt; the sampled values are applied after the fixed ones, so
    // with `[[param]] key = "dt"` the flag would be silently ignored (every row at the
    // sampled step). It must be refused, naming both.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    std::fs::write(
        &file,
        short_s1(
            "base = \"S1\"\nruns = 2",
            [0.01, 0.004, 0.008, 0.006],
            "[[param]]\nkey = \"dt\"\ndist = { kind = \"choice\", values = [1e-4, 5e-5] }\n",
        ),
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let out = tmp.path().join("o");
    let r = pmabc(&["sweep", f, "--dt", "2.5e-5"], &out);
    assert_eq!(r.status.code(), Some(2), "{r:?}");
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("--dt") && err.contains("[[param]]"), "{err}");
    assert!(!out.join("runs.csv").exists());
    // Without the flag the file's sampled dt flies.
    assert!(pmabc(&["sweep", f], &out).status.success());
}

#[test]
fn refine_says_when_stopped_runs_cannot_be_refined() {
    // A sensor latency counted in integration steps (no sensors.rate_hz) makes every stop
    // `not_comparable`: flown at dt/4 it would be a quarter of the delay, so `refine` has
    // nothing it may fly again, and the command says so instead of staying silent. The rolled
    // S1 at 1e-4 s stops within a millisecond (tests/step_check.rs in pmabc-sim).
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("noisy.toml");
    std::fs::write(
        &file,
        short_s1(
            "base = \"S1\"\nruns = 2\nseed = 1\nrefine = 1",
            [0.05, 0.02, 0.04, 0.03],
            "[[fixed]]\nkey = \"initial.phi\"\nvalue = -0.09\n\
             [[fixed]]\nkey = \"sensors\"\nvalue = { latency = 1 }\n",
        ),
    )
    .unwrap();
    let out = pmabc(&["sweep", file.to_str().unwrap()], &tmp.path().join("o"));
    assert!(out.status.success(), "{out:?}");
    let said =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains("2 of the stopped runs could not be refined"),
        "{said}"
    );
    let rows = rows(&tmp.path().join("o"));
    assert!(
        rows.iter().all(|r| r.contains(",not_comparable,0,")),
        "{rows:?}"
    );
}
