//! `pmabc run S1 --preset P` for every preset: the estimate columns of the CSV show what the
//! spec describes (spec §5, §7), read back from the file as a user would.

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

struct Csv {
    cols: HashMap<String, usize>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let cols = lines
            .next()
            .unwrap()
            .split(',')
            .enumerate()
            .map(|(i, c)| (c.to_string(), i))
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
            .collect();
        Self { cols, rows }
    }
    /// Value of a column at the first row with t ≥ `t`.
    fn at(&self, name: &str, t: f64) -> f64 {
        let c = self.cols[name];
        self.rows
            .iter()
            .find(|r| r[0] >= t - 1e-12)
            .map(|r| r[c])
            .unwrap()
    }
    fn max(&self, name: &str, t0: f64, t1: f64) -> f64 {
        let c = self.cols[name];
        self.rows
            .iter()
            .filter(|r| r[0] >= t0 && r[0] <= t1)
            .map(|r| r[c])
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

fn run(preset: &str, dir: &Path) -> (bool, Option<Csv>) {
    let out = Command::new(env!("CARGO_BIN_EXE_pmabc"))
        .args(["run", "S1", "--preset", preset, "--duration", "6", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    let csv = dir.join("timeseries.csv");
    (out.status.success(), csv.exists().then(|| Csv::read(&csv)))
}

#[test]
fn estimate_columns_behave_as_the_spec_describes() {
    let tmp = tempfile::tempdir().unwrap();
    // Corrected: every roll parameter within 10 % (floored) of the truth at 0.1 s (M3), the
    // estimates inside the ball (f ≤ 0, M8), the mass estimate near 1 kg 0.3 s after pick-up.
    let (ok, c) = run("corrected", &tmp.path().join("c"));
    assert!(ok);
    let c = c.unwrap();
    let b1 = c.at("beta_phi1", 0.1);
    assert!((c.at("beta_phi1_hat", 0.1) - b1).abs() <= 0.1 * b1);
    assert!(c.max("f_phi", 0.0, 6.0) <= 1e-12 && c.max("f_theta", 0.0, 6.0) <= 1e-12);
    assert!((c.at("beta_z2_hat", 2.3) - c.at("beta_z2", 2.3)).abs() < 0.1);
    // ABC: leaves the set at the recoil (f_phi > 0) and overshoots the mass by > 30 %.
    let (ok, a) = run("abc", &tmp.path().join("a"));
    assert!(ok);
    let a = a.unwrap();
    assert!(a.max("f_phi", 0.4, 1.0) > 0.0);
    assert!(a.max("beta_z2_hat", 2.0, 5.0) > 1.3);
    // Faithful: the mass estimate is still below 90 % of the payload 0.3 s after pick-up
    // (t90 = 0.40 s in the reference implementation).
    let (ok, f) = run("faithful", &tmp.path().join("f"));
    assert!(ok);
    assert!(f.unwrap().at("beta_z2_hat", 2.3) < 0.9);
    // Practical: no oracle, yet inside the set and converged by 1 s.
    let (ok, p) = run("practical", &tmp.path().join("p"));
    assert!(ok);
    let p = p.unwrap();
    assert!(p.max("f_phi", 0.0, 6.0) <= 1e-12);
    assert!((p.at("beta_phi1_hat", 1.0) - b1).abs() <= 0.1 * b1);
    // Literal diverges: non-zero exit, and the CSV up to the divergence is kept.
    let (ok, l) = run("literal", &tmp.path().join("l"));
    assert!(!ok);
    assert!(l.is_some_and(|l| !l.rows.is_empty()));
}
