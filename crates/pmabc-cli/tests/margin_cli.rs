//! `pmabc margin` end to end: the files and the table of a search, the shipped examples, and a
//! refused file that leaves the output directory untouched.

use std::path::Path;
use std::process::Command;

fn pmabc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pmabc"))
        .args(args)
        .output()
        .unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn a_search_writes_every_flight_and_the_brackets() {
    let tmp = tempfile::tempdir().unwrap();
    // The smallest body-rate limit a 1 s S1 flight survives, for two presets.
    let file = write(
        tmp.path(),
        "m.toml",
        "base = \"S1\"\nkey = \"limits.rate\"\nlo = 0.5\nhi = 100.0\ntol = 0.5\n\
         criterion = \"completed\"\ncontrollers = [\"corrected\", \"abc\"]\n\
         [[fixed]]\nkey = \"duration\"\nvalue = 1.0\n[[fixed]]\nkey = \"events.payload\"\nvalue = []\n",
    );
    let out = tmp.path().join("out");
    let o = pmabc(&[
        "margin",
        &file,
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    for c in ["corrected", "abc"] {
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with(c) && l.contains("bracketed")),
            "{stdout}"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(out.join("margin.csv")).unwrap();
    let mut flights = 0;
    for m in summary["controllers"].as_array().unwrap() {
        let (ok, bad) = (
            m["survived"].as_f64().unwrap(),
            m["failed"].as_f64().unwrap(),
        );
        // Here lo fails and hi survives: the margin is a smallest value.
        assert!(bad < ok && ok - bad <= 0.5, "{m}");
        flights += m["evaluations"].as_u64().unwrap();
        // Both sides of the bracket are flights of margin.csv with those outcomes.
        let label = m["controller"].as_str().unwrap();
        for (v, survived) in [(ok, "1"), (bad, "0")] {
            assert!(
                csv.lines().any(|l| {
                    let f: Vec<&str> = l.split(',').collect();
                    f[0] == label && f[2].parse::<f64>().ok() == Some(v) && f[3] == survived
                }),
                "{label} {v} {survived}\n{csv}"
            );
        }
    }
    assert_eq!(csv.lines().count() as u64, 1 + flights);
}

#[test]
fn a_refused_file_leaves_the_output_untouched() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("margin.csv"), "an earlier search\n").unwrap();
    let file = write(
        tmp.path(),
        "bad.toml",
        "base = \"S1\"\nkey = \"disturbances.recoil[0].severity\"\nlo = 2.0\nhi = 1.0\n",
    );
    let o = pmabc(&["margin", &file, "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(err.contains("lo = 2, hi = 1"), "{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("margin.csv")).unwrap(),
        "an earlier search\n"
    );
}

#[test]
fn an_output_that_cannot_be_written_exits_1() {
    // The module's contract: 1 when an output could not be written, 2 for invalid input
    // only. A directory in the way of margin.csv's temporary file makes its write fail
    // after the (two-flight: both ends survive) search has run.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    std::fs::create_dir_all(out.join("margin.csv.partial")).unwrap();
    let file = write(
        tmp.path(),
        "m.toml",
        "base = \"S1\"\nkey = \"limits.rate\"\nlo = 90.0\nhi = 100.0\ncriterion = \"completed\"\n\
         controllers = [\"corrected\"]\n[[fixed]]\nkey = \"duration\"\nvalue = 0.5\n\
         [[fixed]]\nkey = \"events.payload\"\nvalue = []\n",
    );
    let o = pmabc(&["margin", &file, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("margin.csv"), "{err}");
}

#[test]
fn the_shipped_margin_files_load() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/margins");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        pmabc_sim::margin::MarginSpec::from_toml(&text, &p.to_string_lossy())
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        n += 1;
    }
    assert!(n >= 2);
}

#[test]
fn a_campaign_writes_one_bracket_per_run_and_controller() {
    let tmp = tempfile::tempdir().unwrap();
    let search = "base = \"S1\"\nkey = \"limits.rate\"\nlo = 0.5\nhi = 100.0\ntol = 0.5\n\
                  criterion = \"completed\"\ncontrollers = [\"corrected\", \"pid\"]\n\
                  [[fixed]]\nkey = \"duration\"\nvalue = 1.0\n[[fixed]]\nkey = \"events.payload\"\nvalue = []\n";
    let campaign = format!(
        "runs = 3\nseed = 4\n{search}[[param]]\nkey = \"disturbances.recoil[0].severity\"\n\
         dist = {{ kind = \"uniform\", lo = 0.2, hi = 1.5 }}\n"
    );
    let file = write(tmp.path(), "c.toml", &campaign);
    let out = tmp.path().join("out");
    let o = pmabc(&["margin", &file, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert!(stdout.contains("campaign of 3 runs (seed 4)"), "{stdout}");
    let table = std::fs::read_to_string(out.join("margins.csv")).unwrap();
    let rows: Vec<Vec<&str>> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 6);
    let header: Vec<&str> = table.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (controller, verdict) = (col("controller"), col("verdict"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // The summary's counts are the table's, controller by controller.
    for st in summary["campaign"]["controllers"].as_array().unwrap() {
        let c = st["controller"].as_str().unwrap();
        let n = rows
            .iter()
            .filter(|r| r[controller] == c && r[verdict] == "bracketed")
            .count() as u64;
        assert_eq!(st["bracketed"].as_u64(), Some(n), "{st}");
        assert_eq!(st["runs"].as_u64(), Some(3), "{st}");
    }
    // A search on the base scenario into the same directory leaves no campaign table behind.
    let plain = write(tmp.path(), "p.toml", search);
    let o = pmabc(&["margin", &plain, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("margins.csv").exists());
    let flights = std::fs::read_to_string(out.join("margin.csv")).unwrap();
    assert!(flights.starts_with("controller,"), "{flights}");
}

#[test]
fn a_campaign_killed_and_resumed_equals_an_uninterrupted_one() {
    use std::time::{Duration, Instant};
    let tmp = tempfile::tempdir().unwrap();
    // 24 runs of a cheap search (1 s flights): the record gains a chunk of 4 runs at a time
    // on one thread.
    let file = write(
        tmp.path(),
        "c.toml",
        "base = \"S1\"\nkey = \"limits.rate\"\nlo = 0.5\nhi = 100.0\ntol = 0.5\n\
         criterion = \"completed\"\ncontrollers = [\"corrected\"]\nruns = 24\nseed = 3\n\
         [[fixed]]\nkey = \"duration\"\nvalue = 1.0\n[[fixed]]\nkey = \"events.payload\"\nvalue = []\n\
         [[param]]\nkey = \"disturbances.recoil[0].severity\"\n\
         dist = { kind = \"uniform\", lo = 0.2, hi = 1.5 }\n",
    );
    let full = tmp.path().join("full");
    let o = pmabc(&[
        "margin",
        &file,
        "--out",
        full.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let part = tmp.path().join("part");
    let mut child = Command::new(env!("CARGO_BIN_EXE_pmabc"))
        .args(["margin", &file, "--jobs", "1", "--out"])
        .arg(&part)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let record = part.join("campaign.jsonl");
    let lines = || {
        std::fs::read_to_string(&record)
            .map(|t| t.lines().count())
            .unwrap_or(0)
    };
    let start = Instant::now();
    while lines() < 5 && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    let kept = lines();
    assert!(
        (5..25).contains(&kept),
        "killed mid-way: {kept} lines (a fingerprint and runs)"
    );
    assert!(!part.join("margins.csv").exists());
    let o = pmabc(&[
        "margin",
        &file,
        "--out",
        part.to_str().unwrap(),
        "--jobs",
        "2",
        "--resume",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["margin.csv", "margins.csv", "campaign.jsonl"] {
        let read = |d: &Path| std::fs::read(d.join(f)).unwrap();
        assert_eq!(read(&part), read(&full), "{f}");
    }
    // --resume of a single search is refused (it keeps no record of runs).
    let plain = write(
        tmp.path(),
        "p.toml",
        "base = \"S1\"\nkey = \"limits.rate\"\nlo = 0.5\nhi = 100.0\n",
    );
    let o = pmabc(&[
        "margin",
        &plain,
        "--out",
        part.to_str().unwrap(),
        "--resume",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("resume needs a campaign"));
}
