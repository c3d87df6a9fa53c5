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
