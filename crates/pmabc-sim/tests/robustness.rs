//! The proptest twin of the cargo-fuzz target `fuzz/fuzz_targets/scenario.rs`: the same
//! property ([`support::robustness::check`]) over structured but hostile scenario files, for a
//! bounded number of cases so that CI runs it on every change.
//!
//! Two generators: the built-in scenarios with a few lines mutated (values replaced by
//! extreme numbers or wrong types, lines deleted, keys misspelt, sections appended), which
//! stay close to valid and so mostly *run*; and files assembled from the schema's sections and
//! keys with hostile values and missing parts, which mostly exercise validation.

#[path = "support/robustness.rs"]
mod robustness;

use pmabc_sim::scenario::BUILTINS;
use proptest::prelude::*;
use robustness::{check, Outcome};

/// A hostile value for any key: extreme or boundary numbers, wrong types, odd strings.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => number(),
        1 => prop_oneof![Just("true"), Just("false")].prop_map(str::to_owned),
        1 => "[a-z_]{0,12}".prop_map(|s| format!("\"{s}\"")),
        1 => prop::collection::vec(number(), 0..5).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => (word(), number()).prop_map(|(k, v)| format!("{{ kind = \"{k}\", {k} = {v} }}")),
        1 => Just("\"\\u00e9\\\" \\n#\"".to_owned()),
    ]
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => (-20.0f64..20.0).prop_map(|x| format!("{x:?}")),
        2 => (1e-6f64..2.0).prop_map(|x| format!("{x:e}")),
        2 => prop::sample::select(vec![
            "0.0", "-0.0", "1", "-1", "0", "nan", "inf", "-inf", "+inf", "1e-310", "5e-324",
            "1e308", "-1e308", "1.7976931348623157e308", "1e-4", "1e-5", "0.01", "0.0100001",
            "1.5", "1.5707963267948966", "1e9", "9223372036854775807", "-9223372036854775808",
            "1e15", "0.1", "100", "9077",
        ])
        .prop_map(str::to_owned),
    ]
}

fn word() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "off",
        "standard",
        "smooth",
        "ball",
        "box",
        "interval",
        "oracle",
        "nominal",
        "estimate",
        "dirty_derivative",
        "e_modification",
        "composite",
        "fixed_point",
        "constant",
        "sine",
        "quintic",
        "single_gun",
        "both",
        "rk4",
        "dopri5",
        "table1",
        "plausible_k",
        "literal",
        "faithful",
        "corrected",
        "practical",
        "abc",
        "eps",
        "tau",
        "sigma",
        "kappa",
        "iters",
        "radius_factor",
        "value",
    ])
    .prop_map(str::to_owned)
}

/// Sections and their keys (a few misspelt), as in the schema.
const SECTIONS: &[(&str, &[&str])] = &[
    (
        "",
        &[
            "name",
            "duration",
            "dt",
            "integrator",
            "log_every",
            "seed",
            "durations",
        ],
    ),
    (
        "[limits]",
        &[
            "attitude",
            "rate",
            "fly_away",
            "positive_thrust",
            "rotor_speed",
        ],
    ),
    (
        "[vehicle]",
        &[
            "set",
            "ix",
            "iy",
            "iz",
            "m_o",
            "k",
            "b",
            "i_m",
            "l",
            "omega_min",
            "omega_max",
            "g",
            "h_g",
            "m_b",
            "m_g",
            "v_g",
            "mass",
        ],
    ),
    ("[plant]", &["y_accel", "actuator", "omega_phi_def"]),
    (
        "[initial]",
        &[
            "x",
            "vx",
            "y",
            "vy",
            "z",
            "vz",
            "phi",
            "phi_dot",
            "theta",
            "theta_dot",
            "psi",
            "psi_dot",
        ],
    ),
    ("[disturbances.sinusoid]", &["amplitude", "omega", "phase"]),
    (
        "[[disturbances.recoil]]",
        &["t0", "width", "severity", "axes", "translational"],
    ),
    (
        "[[disturbances.injection]]",
        &["t_start", "t_end", "force", "torque"],
    ),
    ("[events]", &["payload_initial"]),
    ("[[events.payload]]", &["t", "mass"]),
    ("[references]", &["z", "phi", "theta", "psi"]),
    ("[references.position]", &["x", "y"]),
    (
        "[controller]",
        &["kind", "preset", "prior_scale", "m_p_max", "q_def"],
    ),
    (
        "[controller.switches]",
        &[
            "alpha_dot",
            "di",
            "mass_di",
            "sign",
            "mass_sign",
            "accel",
            "dist",
            "projection",
            "set",
            "reproject",
            "mass_bounds",
            "alt_structure",
            "alt_update_sign",
            "mass_law",
            "pitch_gyro",
            "pos_to_angle",
            "omega_phi_eval",
            "freeze_on_saturation",
        ],
    ),
    (
        "[controller.roll]",
        &["c1", "c2", "gamma", "gamma_rho", "gamma_chi", "kd", "ki"],
    ),
    (
        "[controller.altitude]",
        &["c_z1", "c_z2", "gamma_z1", "kd_z1", "ki_z1", "tau_m"],
    ),
    (
        "[controller.position]",
        &[
            "c_x1",
            "c_x2",
            "c_y1",
            "c_y2",
            "tilt_max",
            "filter_wn",
            "filter_zeta",
        ],
    ),
    ("[controller.model]", &["set", "ix", "m_o", "k"]),
];

/// A file assembled from sections, each with a few keys set to hostile values.
fn assembled() -> impl Strategy<Value = String> {
    let section = (0..SECTIONS.len()).prop_flat_map(|i| {
        let (header, keys) = SECTIONS[i];
        prop::collection::vec((prop::sample::select(keys.to_vec()), value()), 0..4).prop_map(
            move |kv| {
                let mut s = format!("{header}\n");
                for (k, v) in kv {
                    s.push_str(&format!("{k} = {v}\n"));
                }
                s
            },
        )
    });
    prop::collection::vec(section, 0..6).prop_map(|v| v.concat())
}

/// A line edit of a built-in scenario.
#[derive(Clone, Debug)]
enum Edit {
    /// Replace the value of the n-th `key = value` line.
    Value(usize, String),
    /// Delete the n-th line.
    Delete(usize),
    /// Append a section.
    Append(String),
}

/// Tight but valid limits, so that runs of a few hundred steps end in every way.
fn tight_limits() -> impl Strategy<Value = String> {
    (
        0.001f64..0.3,
        0.01f64..5.0,
        1e-4f64..0.05,
        any::<bool>(),
        prop::option::of(4000.0f64..6000.0),
    )
        .prop_map(|(a, r, f, p, w)| {
            let w = w.map_or(String::new(), |w| format!("rotor_speed = {w:?}\n"));
            format!("[limits]\nattitude = {a:?}\nrate = {r:?}\nfly_away = {f:?}\npositive_thrust = {p}\n{w}")
        })
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), value()).prop_map(|(i, v)| Edit::Value(i, v)),
        1 => any::<usize>().prop_map(Edit::Delete),
        1 => assembled().prop_map(Edit::Append),
        2 => tight_limits().prop_map(Edit::Append),
    ]
}

fn mutated() -> impl Strategy<Value = String> {
    (0..BUILTINS.len(), prop::collection::vec(edit(), 1..4)).prop_map(|(b, edits)| {
        let mut lines: Vec<String> = BUILTINS[b].source.lines().map(str::to_owned).collect();
        for e in edits {
            let assigns: Vec<usize> = (0..lines.len())
                .filter(|&i| !lines[i].starts_with('#') && lines[i].contains(" = "))
                .collect();
            match e {
                Edit::Value(i, v) if !assigns.is_empty() => {
                    let at = assigns[i % assigns.len()];
                    let key = lines[at].split(" = ").next().unwrap().to_owned();
                    lines[at] = format!("{key} = {v}");
                }
                Edit::Delete(i) if !lines.is_empty() => {
                    let at = i % lines.len();
                    lines.remove(at);
                }
                Edit::Append(s) => lines.push(s),
                _ => {}
            }
        }
        lines.join("\n")
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn hostile_scenarios_are_rejected_cleanly_or_run_to_a_finite_typed_end(
        text in prop_oneof![mutated(), assembled()]
    ) {
        let start = std::time::Instant::now();
        let _ = check(text.as_bytes());
        // A hang shows up as a case far slower than the few milliseconds one costs.
        prop_assert!(start.elapsed().as_secs_f64() < 10.0, "slow case: {:?}", start.elapsed());
    }
}

/// The generators are not degenerate: a fixed sample both rejects and runs scenarios, and
/// the runs reach more than one kind of ending.
#[test]
fn the_generators_reach_both_validation_and_the_runner() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let strategy = prop_oneof![mutated(), assembled()];
    let (mut rejected, mut ran, mut kinds) = (0, 0, std::collections::BTreeSet::new());
    // 500 draws: the sample must reach three endings whatever the built-in list holds (with
    // S5 and S6 added, 200 deterministic draws reached only two).
    for _ in 0..500 {
        let text = strategy.new_tree(&mut runner).unwrap().current();
        match check(text.as_bytes()) {
            Outcome::Rejected(n) => {
                assert!(n >= 1);
                rejected += 1
            }
            Outcome::Ran(s) => {
                ran += 1;
                kinds.insert(s.kind());
            }
            Outcome::NotText => {}
        }
    }
    assert!(
        rejected >= 20 && ran >= 20,
        "rejected {rejected}, ran {ran}"
    );
    assert!(kinds.len() >= 3, "only {kinds:?}");
}

/// Every input the fuzzer found breaking the property (`tests/fuzz_regressions/`, one file
/// each, bytes as found) now satisfies it.
#[test]
fn fuzz_regressions_satisfy_the_property() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        let bytes = std::fs::read(&path).unwrap();
        let outcome = check(&bytes);
        println!("{}: {outcome:?}", path.display());
        n += 1;
    }
    assert!(n >= 1);
}

/// The built-ins themselves satisfy the property (and run their first steps cleanly).
#[test]
fn every_builtin_satisfies_the_property() {
    for b in &BUILTINS {
        match check(b.source.as_bytes()) {
            Outcome::Ran(s) => assert!(s.is_ok(), "{}: {s}", b.name),
            other => panic!("{}: {other:?}", b.name),
        }
    }
}
