//! Crash-safe outputs: a `pmabc run` killed with SIGKILL in the middle of a long flight leaves
//! no `timeseries.csv` or `summary.json` under the final names (only `.partial` files), and a
//! re-run into the same directory completes and leaves exactly the final files.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn a_run_killed_mid_flight_leaves_only_partial_files_and_a_rerun_overwrites_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // S1 for 3000 s: 30 M steps, far longer than this test waits.
    let mut child = Command::new(env!("CARGO_BIN_EXE_pmabc"))
        .args(["run", "S1", "--duration", "3000", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let partial = out.join("timeseries.csv.partial");
    let start = Instant::now();
    // Wait until the run has written well past the header (the writer is buffered by 1 MiB,
    // so this is mid-flight, after several flushes).
    loop {
        let len = std::fs::metadata(&partial).map_or(0, |m| m.len());
        if len > 3 << 20 {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("pmabc exited early: {status}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no progress: {len} bytes"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert_eq!(names(&out), ["timeseries.csv.partial"], "after SIGKILL");
    assert!(!out.join("timeseries.csv").exists());
    assert!(!out.join("summary.json").exists());

    // A re-run into the same directory replaces the partial file and completes.
    let o = Command::new(env!("CARGO_BIN_EXE_pmabc"))
        .args(["run", "S1", "--duration", "0.05", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(names(&out), ["summary.json", "timeseries.csv"]);
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    // 0.05 s logged every 1 ms: the header and rows t = 0, 0.001, …, 0.05; nothing of the
    // killed run is left in it.
    assert_eq!(csv.lines().count(), 1 + 51);
    let last_t: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((last_t - 0.05).abs() < 1e-12, "{last_t}");
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"kind\": \"ok\""), "{summary}");
}
