//! The catalogue of bad scenario files in `tests/bad_inputs/`: every file is rejected, and
//! every problem in it is reported, each naming the file, the key path, the line and column,
//! the value and what is allowed.
//!
//! Each file states what it expects in its header, one line per error:
//!
//! ```text
//! # Negative vehicle mass.
//! # expect: vehicle.m_o | vehicle.m_o = -1 is not allowed (must be finite and > 0)
//! ```
//!
//! (`key | fragment of the message`; an empty key for a syntax error.) The file must produce
//! exactly as many errors as it has `# expect:` lines, one matching each. To add a case, add a
//! file.

use pmabc_sim::scenario::{load, Overrides, ScenarioErrors};
use std::path::{Path, PathBuf};

/// One expected error: its key path and a fragment of its message.
struct Expect {
    key: String,
    fragment: String,
}

struct Case {
    path: PathBuf,
    name: String,
    text: String,
    expects: Vec<Expect>,
}

fn catalogue() -> Vec<Case> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).unwrap();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let expects = text
                .lines()
                .filter_map(|l| l.strip_prefix("# expect:"))
                .map(|rest| {
                    let (key, fragment) = rest
                        .split_once(" | ")
                        .unwrap_or_else(|| panic!("{name}: `# expect: key | fragment`"));
                    Expect {
                        key: key.trim().to_owned(),
                        fragment: fragment.trim().to_owned(),
                    }
                })
                .collect::<Vec<_>>();
            assert!(!expects.is_empty(), "{name}: no `# expect:` line");
            Case {
                path,
                name,
                text,
                expects,
            }
        })
        .collect()
}

fn rejected(case: &Case) -> ScenarioErrors {
    match load(&case.text, &case.name, &Overrides::default()) {
        Ok(_) => panic!("{}: accepted", case.path.display()),
        Err(e) => e,
    }
}

/// The last key of a path without indices: `events.payload[1].t` → `t`.
fn leaf(key: &str) -> &str {
    let last = key.rsplit('.').next().unwrap_or(key);
    last.split('[').next().unwrap_or(last)
}

#[test]
fn the_catalogue_has_at_least_40_files_and_several_with_many_errors() {
    let cases = catalogue();
    assert!(cases.len() >= 40, "only {} bad inputs", cases.len());
    let multi = cases.iter().filter(|c| c.expects.len() >= 3).count();
    assert!(multi >= 3, "only {multi} files with 3 or more errors");
}

#[test]
fn every_bad_file_is_rejected_with_every_error_located_and_explained() {
    let mut failures = Vec::new();
    let cases = catalogue();
    for case in &cases {
        let errs = rejected(case);
        let shown = errs.to_string();
        let lines: Vec<&str> = case.text.lines().collect();
        if errs.errors.len() != case.expects.len() {
            failures.push(format!(
                "{}: {} errors, expected {}:\n{shown}",
                case.name,
                errs.errors.len(),
                case.expects.len()
            ));
        }
        for want in &case.expects {
            let Some(e) = errs
                .errors
                .iter()
                .find(|e| e.key == want.key && e.message.contains(&want.fragment))
            else {
                failures.push(format!(
                    "{}: no error with key `{}` and `{}`; got:\n{shown}",
                    case.name, want.key, want.fragment
                ));
                continue;
            };
            // The message names the key path ...
            if !e.message.contains(&want.key) {
                failures.push(format!(
                    "{}: message does not name `{}`: {}",
                    case.name, want.key, e.message
                ));
            }
            // ... it has a line and column, shown after the file name ...
            let Some((l, c)) = e.line_col else {
                failures.push(format!("{}: no line/column: {}", case.name, e.message));
                continue;
            };
            let prefix = format!("{}:{l}:{c}: {}", case.name, e.message);
            if !shown.lines().any(|s| s == prefix) {
                failures.push(format!(
                    "{}: `{prefix}` not in the report:\n{shown}",
                    case.name
                ));
            }
            // ... and that line is the one that sets the key (or opens its table).
            let src = lines.get(l - 1).copied().unwrap_or("");
            let at_key = want.key.is_empty() || src.contains(leaf(&want.key));
            if !at_key || c > src.chars().count() + 1 {
                failures.push(format!(
                    "{}: {l}:{c} is `{src}`, not the line of `{}`",
                    case.name, want.key
                ));
            }
        }
        // Errors come in file order.
        let starts: Vec<usize> = errs
            .errors
            .iter()
            .filter_map(|e| e.span.as_ref().map(|s| s.start))
            .collect();
        if !starts.windows(2).all(|w| w[0] <= w[1]) {
            failures.push(format!("{}: not in file order:\n{shown}", case.name));
        }
    }
    assert!(
        failures.is_empty(),
        "{} problems in {} files:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n\n")
    );
}

#[test]
fn the_report_holds_every_error_of_a_file_one_per_line() {
    let case = catalogue()
        .into_iter()
        .max_by_key(|c| c.expects.len())
        .unwrap();
    let errs = rejected(&case);
    let shown = errs.to_string();
    assert_eq!(shown.lines().count(), case.expects.len(), "{shown}");
    for line in shown.lines() {
        assert!(line.starts_with(&format!("{}:", case.name)), "{line}");
    }
}
