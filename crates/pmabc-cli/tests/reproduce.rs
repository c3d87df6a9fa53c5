//! `pmabc reproduce --quick`: the whole pipeline (study, figures, claims.json, report.md), and
//! that claims.json holds exactly what `pmabc_sim::claims` computes for the same study.

use pmabc_core::control::Preset;
use pmabc_sim::study::{run_study, StudyOptions};
use serde_json::Value;
use std::path::Path;
use std::process::Command;

const FIGURES: [&str; 11] = [
    "fig03_altitude",
    "fig04_mass_estimate",
    "fig05_roll_parameters",
    "fig06_pitch_parameters",
    "fig07_yaw_parameters",
    "fig08_disturbance_estimate",
    "fig09_roll_tracking",
    "fig10_pitch_tracking",
    "fig11_yaw_tracking",
    "beyond_s5",
    "beyond_s6",
];

const PNG_MAGIC: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

/// Equal JSON, numbers bit for bit (serde_json's `float_roundtrip` parses the shortest
/// round-trip form that the writer emits back to the same f64).
fn same(a: &Value, b: &Value, at: &str) -> Result<(), String> {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if x.to_bits() == y.to_bits() {
                Ok(())
            } else {
                Err(format!("{at}: {x} != {y}"))
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .try_for_each(|(i, (p, q))| same(p, q, &format!("{at}[{i}]"))),
        (Value::Object(x), Value::Object(y)) if x.len() == y.len() => {
            x.iter().try_for_each(|(k, p)| {
                let q = y.get(k).ok_or_else(|| format!("{at}: key {k} missing"))?;
                same(p, q, &format!("{at}.{k}"))
            })
        }
        _ if a == b => Ok(()),
        _ => Err(format!("{at}: {a} != {b}")),
    }
}

/// The README's claims table (between its `claims-table` markers) is the table `reproduce`
/// wrote, row for row, except M11 (the quick study does not measure it: its row must then be
/// the full run's, a percentage with a verdict); and the README's S6 comparison rows are the
/// report's (S6 is deterministic, so `--quick` flies the same runs; S5's rows are means over
/// five seeds, `--quick` flies one).
fn readme_is_what_was_measured(out: &Path, report_md: &str) {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let begin = readme
        .find("<!-- claims-table begin")
        .expect("README has no claims-table begin marker");
    let end = readme[begin..]
        .find("<!-- claims-table end -->")
        .expect("README has no claims-table end marker")
        + begin;
    let in_readme: Vec<&str> = readme[begin..end].lines().skip(1).collect();
    let generated = std::fs::read_to_string(out.join("readme_claims.md")).unwrap();
    let generated: Vec<&str> = generated.lines().collect();
    assert_eq!(
        in_readme.len(),
        generated.len(),
        "README claims table:\n{in_readme:#?}"
    );
    let mut ids = Vec::new();
    for (r, g) in in_readme.iter().zip(&generated) {
        if g.starts_with("| M11 |") {
            assert!(
                r.starts_with("| M11 | numerical convergence | ")
                    && r.contains(" % change at dt/2 | ")
                    && r.ends_with(" | PASS |"),
                "README M11 row: {r}"
            );
        } else {
            assert_eq!(
                r,
                g,
                "the README's claims table is stale: put the table that `pmabc reproduce` writes to \
                 readme_claims.md between its markers (the M11 row from a full run); measured now:\n{}",
                generated.join("\n")
            );
        }
        if let Some(id) = r.strip_prefix("| M").and_then(|x| x.split(' ').next()) {
            ids.push(id.parse::<u32>().unwrap());
        }
    }
    assert_eq!(ids, (1..=13).collect::<Vec<_>>(), "README claims rows");
    let s6: Vec<&str> = report_md
        .lines()
        .filter(|l| l.starts_with("| S6 |"))
        .collect();
    assert_eq!(s6.len(), 4, "{report_md}");
    for row in s6 {
        assert!(
            readme.lines().any(|l| l == row),
            "the README's S6 comparison row is stale; report.md has\n{row}"
        );
    }
}

fn run_quick(out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pmabc"))
        .args(["reproduce", "--quick", "--out"])
        .arg(out)
        .output()
        .expect("run pmabc")
}

#[test]
fn quick_reproduction_writes_every_file_and_the_claims_of_the_study() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("repro");
    let o = run_quick(&out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success(),
        "exit {:?}\n{stdout}\n{stderr}",
        o.status
    );
    assert!(stdout.contains("every gated claim passes"), "{stdout}");

    // Figures: PNG and SVG, non-empty, PNG magic bytes, no temporary files left.
    for f in FIGURES {
        let png =
            std::fs::read(out.join(format!("{f}.png"))).unwrap_or_else(|e| panic!("{f}.png: {e}"));
        assert!(
            png.len() > 1000 && png.starts_with(&PNG_MAGIC),
            "{f}.png is not a PNG"
        );
        let svg = std::fs::read_to_string(out.join(format!("{f}.svg")))
            .unwrap_or_else(|e| panic!("{f}.svg: {e}"));
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{f}.svg"
        );
    }
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains("partial"), "temporary file left: {name}");
    }

    // claims.json: every id M1-M13, every gated claim passes.
    let claims: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    for k in 1..=13 {
        let id = format!("M{k}");
        assert!(
            claims.iter().any(|c| c["id"] == id.as_str()),
            "{id} missing from claims.json"
        );
    }
    for c in &claims {
        for key in [
            "id",
            "claim",
            "metric",
            "preset",
            "value",
            "threshold",
            "pass",
            "gate",
        ] {
            assert!(c.get(key).is_some(), "claim {} has no {key}", c["id"]);
        }
        if c["gate"] == true {
            assert_eq!(c["pass"], true, "gated claim fails: {c}");
        }
    }
    let m9 = claims.iter().find(|c| c["id"] == "M9").unwrap();
    assert_eq!(m9["gate"], false, "M9 is reported, not gated");

    // report.md embeds every figure and lists every claim.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for f in FIGURES {
        assert!(
            md.contains(&format!("]({f}.png)")),
            "report.md does not embed {f}.png"
        );
    }
    for k in 1..=13 {
        assert!(
            md.contains(&format!("| M{k} |")),
            "report.md has no row for M{k}"
        );
    }
    assert!(md.contains("docs/errata.md"));

    // Beyond the paper: one run per scenario and controller under --quick (seed 0), each
    // in comparison.csv and in the report's summary table.
    assert!(md.contains("## Beyond the paper"), "{md}");
    let csv = std::fs::read_to_string(out.join("comparison.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 8, "{csv}");
    for sc in ["S5", "S6"] {
        for c in ["pmabc/practical", "pmabc/abc", "pid", "se3"] {
            let prefix = format!("{sc},{c},0,");
            assert!(
                rows.iter().any(|r| r.starts_with(&prefix)),
                "no {prefix} row:\n{csv}"
            );
            assert!(
                md.contains(&format!("| {sc} | {c} | 1 |")),
                "no {sc}/{c} summary row"
            );
        }
    }

    // A stopped run carries its step check, a completed one none. S5's sensors draw their
    // noise per integration step (no sensors.rate_hz), so no flight at another step is the
    // same flight: every S5 stop is `not_comparable`, whatever it was.
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (status, check) = (col("status"), col("step_check"));
    for r in &rows {
        let f: Vec<&str> = r.split(',').collect();
        match (f[0], f[status]) {
            (_, "ok") => assert_eq!(f[check], "", "{r}"),
            ("S5", _) => assert_eq!(f[check], "not_comparable", "{r}"),
            _ => assert!(!f[check].is_empty(), "{r}"),
        }
    }

    readme_is_what_was_measured(&out, &md);

    // One source of truth: the same study in-process gives the same claims, value for value.
    let study = run_study(
        &StudyOptions {
            presets: vec![Preset::Corrected],
            quick: true,
            ..StudyOptions::default()
        },
        &|_, _, _| {},
    )
    .unwrap();
    assert!(study.gated_pass());
    for c in &study.claims {
        let want = serde_json::to_value(c).unwrap();
        let got = claims
            .iter()
            .find(|g| g["id"] == c.id && g["preset"] == c.preset.as_str())
            .unwrap_or_else(|| panic!("{} ({}) missing", c.id, c.preset));
        same(got, &want, c.id).unwrap();
    }
    let m4 = study.claims.iter().find(|c| c.id == "M4").unwrap();
    let m4_file = claims.iter().find(|c| c["id"] == "M4").unwrap();
    assert_eq!(
        m4_file["value"]["corrected"].as_f64(),
        m4.value["corrected"].as_f64()
    );
    // The one claim the quick study does not measure is marked so, and not gated.
    let m11 = claims.iter().find(|c| c["id"] == "M11").unwrap();
    assert!(m11["value"].is_null() && m11["gate"] == false, "{m11}");
}

#[test]
fn invalid_arguments_are_rejected_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["--dt", "0"][..],
        &["--dt", "0.5"],
        &["--jobs", "0"],
        &["--presets", "abc"],
        &["--presets", "fast"],
    ] {
        let out = dir.path().join("never");
        let o = Command::new(env!("CARGO_BIN_EXE_pmabc"))
            .arg("reproduce")
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {o:?}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

/// No claim holds for a run that stopped before its window, and the report says where it
/// stopped instead of scoring the empty window as perfect. `literal` leaves the attitude limit
/// within the first steps of S1 (docs/errata.md); at dt = 5 ms RK4 is outside the stability
/// region of the gated preset's stiff gains, so its S1 run stops at once too.
#[test]
fn runs_that_stop_early_hold_no_claim_and_the_report_says_where_they_stopped() {
    for (presets, dt) in [
        (vec![Preset::Corrected, Preset::Literal], 1e-4),
        (vec![Preset::Corrected], 5e-3),
    ] {
        let opts = StudyOptions {
            presets: presets.clone(),
            dt,
            quick: true,
            ..StudyOptions::default()
        };
        let study = run_study(&opts, &|_, _, _| {}).unwrap();
        let mut stopped = Vec::new();
        for p in &presets {
            let run = &study.runs[&format!("S1/{}", p.name())];
            if run.outcome.status.is_ok() {
                continue;
            }
            let t = run.outcome.status.time().unwrap();
            assert!(t < 5.0, "{}: stopped at {t}", p.name());
            stopped.push(p.name());
            // Both stops are the step's. `literal` at 1e-4 s flies past its 0.0006 s stop at
            // dt/4 (docs/errata.md, "Literal divergence time"). At 5e-3 s the gated preset is
            // outside RK4's stability region, as the doc comment above says, and still at
            // dt/4 = 1.25e-3 s, so the check cannot confirm the stop: it stops otherwise.
            let check = run.step_check.as_ref().expect("a stopped run is checked");
            let expected = if dt > 1e-3 {
                pmabc_sim::step_check::StepVerdict::Inconclusive
            } else {
                pmabc_sim::step_check::StepVerdict::StepSize
            };
            assert_eq!(check.verdict, expected, "{}: {check:?}", p.name());
            for c in study
                .claims
                .iter()
                .filter(|c| c.preset.starts_with(p.name()))
            {
                if c.id.len() > 2 {
                    continue; // M12, M13: other scenarios
                }
                assert!(
                    !c.pass,
                    "{} holds for {} stopped at t = {t}: {}",
                    c.id,
                    p.name(),
                    c.value
                );
                if c.id != "M1" {
                    let v = c.value[p.name()].as_str().unwrap_or_default();
                    assert!(v.starts_with("stopped at t = "), "{}: {}", c.id, c.value);
                }
            }
        }
        assert!(
            !stopped.is_empty(),
            "{presets:?} at dt = {dt}: nothing stopped early"
        );
        if dt > 1e-3 {
            // The gated preset stopped: the reproduction fails, on M8 and M9 too.
            assert!(!study.gated_pass());
        }
        let meta = pmabc_report::report::Meta {
            command: "test".into(),
            dt,
            log_every: opts.log_every,
            comparison_dt: None,
            presets: presets.iter().map(|p| p.name().to_string()).collect(),
            quick: true,
            study_wall_s: 0.0,
            figures_wall_s: 0.0,
            cores: 1,
            jobs: 1,
        };
        let claims = pmabc_report::report::claims(&study, &meta);
        let text = pmabc_report::report::not_holding(&study, &claims, &meta);
        assert!(!text.contains("every variant"), "{text}");
        for p in &stopped {
            assert!(text.contains(&format!("{p} stopped at t = ")), "{text}");
            let clause = text
                .split(['.', ';'])
                .find(|c| c.contains("stopped before the window"))
                .unwrap_or_else(|| panic!("no stopped-before-the-window clause: {text}"));
            assert!(clause.contains(&format!("`{p}`")), "{clause}");
        }
        if presets.len() == 2 {
            // The gated preset completed: M7's paragraph quotes its measured torque.
            assert!(text.contains("The claim holds in S1"), "{text}");
        } else {
            assert!(text.contains("so M7 was not measured"), "{text}");
        }
        // The header states the real log interval: 10 steps of dt.
        let md = pmabc_report::report::markdown(&study, &claims, &meta, &[]);
        let every = format!(
            "logged every 10 steps ({} s)",
            (10.0 * dt * 1e9).round() / 1e9
        );
        assert!(md.contains(&every), "no `{every}` in the header");
    }
}

/// `--dt` reaches the comparison beyond the paper too: its S5/S6 runs fly at the chosen step
/// (the report says so, and PMABC's S6 row is not the README's, measured at the default
/// 1e-4 s and checked against a default run by the test above).
#[test]
fn dt_reaches_the_s5_s6_comparison() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("coarse");
    let o = Command::new(env!("CARGO_BIN_EXE_pmabc"))
        .args(["reproduce", "--quick", "--dt", "2e-4", "--out"])
        .arg(&out)
        .output()
        .expect("run pmabc");
    let stderr = String::from_utf8_lossy(&o.stderr);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap_or_default();
    assert!(
        report.contains("flies S5 and S6 at dt = 0.0002 s"),
        "{stderr}\n{report}"
    );
    let row = report
        .lines()
        .find(|l| l.starts_with("| S6 | pmabc/practical |"))
        .expect("S6 row");
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let default_row = readme
        .lines()
        .find(|l| l.starts_with("| S6 | pmabc/practical |"))
        .expect("README S6 row");
    assert_ne!(row, default_row, "the S6 run did not change with --dt");
}
