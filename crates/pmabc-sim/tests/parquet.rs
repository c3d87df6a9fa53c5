//! `runs.parquet` (feature `parquet`): read back, it holds exactly runs.csv's columns and
//! values (the CSV is the reference: it is the format the rest of the suite checks), one row
//! per run in run-id order; and a resumed sweep rewrites it from the completed CSV.
#![cfg(feature = "parquet")]

use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use pmabc_sim::sweep::{run_sweep, SweepOptions, SweepSpec};
use std::path::Path;

/// 12 runs of 0.02 s of S1 with a sampled sinusoid amplitude and recoil severity (and the
/// events moved inside the run).
fn spec() -> SweepSpec {
    SweepSpec::from_toml(
        "base = \"S1\"\nruns = 12\nseed = 3\n\
         [[fixed]]\nkey = \"duration\"\nvalue = 0.02\n\
         [[fixed]]\nkey = \"disturbances.recoil[0].t0\"\nvalue = 0.005\n\
         [[fixed]]\nkey = \"events.payload[0].t\"\nvalue = 0.008\n\
         [[fixed]]\nkey = \"events.payload[1].t\"\nvalue = 0.015\n\
         [[param]]\nkey = \"disturbances.sinusoid.amplitude[0]\"\n\
         dist = { kind = \"uniform\", lo = 0.0, hi = 2.0 }\n\
         [[param]]\nkey = \"disturbances.recoil[0].severity\"\n\
         dist = { kind = \"uniform\", lo = 0.0, hi = 1.0 }\n",
        "<test>",
    )
    .unwrap()
}

/// The Parquet file's rows as (column name, field) lists.
fn parquet_rows(path: &Path) -> Vec<Vec<(String, Field)>> {
    let r = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    r.get_row_iter(None)
        .unwrap()
        .map(|row| {
            row.unwrap()
                .get_column_iter()
                .map(|(n, f)| (n.clone(), f.clone()))
                .collect()
        })
        .collect()
}

/// A CSV cell and a Parquet field hold the same value: empty is null, integers are exact,
/// numbers are the same double bit for bit (the CSV holds the shortest round-trip form),
/// text is the same text.
fn same(csv: &str, f: &Field) -> bool {
    match f {
        Field::Null => csv.is_empty(),
        Field::Long(v) => csv.parse::<i64>() == Ok(*v),
        Field::ULong(v) => csv.parse::<u64>() == Ok(*v),
        Field::Double(v) => csv.parse::<f64>().map(f64::to_bits) == Ok(v.to_bits()),
        Field::Str(s) => csv == s,
        _ => false,
    }
}

fn check_against_csv(dir: &Path, runs: usize) {
    let text = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut csv_rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    csv_rows.sort_by_key(|r| r[0].parse::<u64>().unwrap());
    let pq = parquet_rows(&dir.join("runs.parquet"));
    assert_eq!(pq.len(), runs);
    assert_eq!(csv_rows.len(), runs);
    for (i, (c, p)) in csv_rows.iter().zip(&pq).enumerate() {
        let names: Vec<&str> = p.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, header, "columns");
        assert_eq!(p[0].1, Field::Long(i as i64), "rows in run-id order");
        for ((name, f), cell) in p.iter().zip(c) {
            assert!(
                same(cell, f),
                "run {i}, column {name}: csv {cell:?}, parquet {f:?}"
            );
        }
    }
    // Written atomically: no temporary file is left behind.
    let names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.ends_with(".partial")),
        "leftover temporary file in {names:?}"
    );
}

#[test]
fn parquet_holds_the_csv_columns_and_values() {
    let dir = tempfile::tempdir().unwrap();
    run_sweep(&spec(), dir.path(), &SweepOptions::default(), &|_, _| {}).unwrap();
    check_against_csv(dir.path(), 12);
    // The seeds keep 63 bits (`run_seed`: a run's scenario seed is a TOML integer, i64), so
    // the column is an exact INT64, never a rounded double. (An unsigned column, for seeds
    // beyond i64 from another writer, is covered by parquet_out's unit test.)
    let pq = parquet_rows(&dir.path().join("runs.parquet"));
    assert!(pq
        .iter()
        .all(|r| matches!(r[1].1, Field::Long(v) if v >= 0)));
}

#[test]
fn resume_rewrites_parquet_from_the_completed_csv() {
    let dir = tempfile::tempdir().unwrap();
    let partial = SweepOptions {
        runs: Some(5),
        ..Default::default()
    };
    run_sweep(&spec(), dir.path(), &partial, &|_, _| {}).unwrap();
    check_against_csv(dir.path(), 5);
    let resume = SweepOptions {
        resume: true,
        ..Default::default()
    };
    run_sweep(&spec(), dir.path(), &resume, &|_, _| {}).unwrap();
    check_against_csv(dir.path(), 12);
}

#[test]
fn refinement_columns_are_integer_and_double_with_nulls_for_invalid_runs() {
    // S1 0.09 rad off in roll stops at 1e-4 s because of the step and is refined once to
    // 2.5e-5 s (tests/sweep.rs); a drop drawn after the 50 ms run is an `invalid` sample,
    // whose cells are empty. So `refinements` holds 0 and 1 and nulls (INT64), `dt_flown`
    // 1e-4 and 2.5e-5 and nulls (DOUBLE): the types a reader filters on.
    let spec = SweepSpec::from_toml(
        "base = \"S1\"\nruns = 12\nseed = 3\nrefine = 1\n\
         [[fixed]]\nkey = \"duration\"\nvalue = 0.05\n\
         [[fixed]]\nkey = \"events.payload[0].t\"\nvalue = 0.02\n\
         [[fixed]]\nkey = \"disturbances.recoil[0].t0\"\nvalue = 0.03\n\
         [[param]]\nkey = \"events.payload[1].t\"\n\
         dist = { kind = \"choice\", values = [0.04, 0.5] }\n\
         [[param]]\nkey = \"initial.phi\"\n\
         dist = { kind = \"choice\", values = [-0.09, 0.0] }\n",
        "<test>",
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    run_sweep(&spec, dir.path(), &SweepOptions::default(), &|_, _| {}).unwrap();
    check_against_csv(dir.path(), 12);
    let pq = parquet_rows(&dir.path().join("runs.parquet"));
    let field =
        |r: &Vec<(String, Field)>, name: &str| r.iter().find(|(n, _)| n == name).unwrap().1.clone();
    let (mut ks, mut dts, mut nulls) = (Vec::new(), Vec::new(), 0);
    for r in &pq {
        match (field(r, "refinements"), field(r, "dt_flown")) {
            (Field::Long(k), Field::Double(dt)) => {
                ks.push(k);
                dts.push(dt);
            }
            (Field::Null, Field::Null) => nulls += 1,
            other => panic!("{other:?}"),
        }
    }
    assert!(nulls > 0, "an invalid sample drawn");
    assert!(ks.contains(&0) && ks.contains(&1), "{ks:?}");
    assert!(dts.contains(&1e-4) && dts.contains(&2.5e-5), "{dts:?}");
}
