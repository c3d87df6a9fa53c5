//! Bad scenario input is rejected with the key path, the value and what is allowed; and the
//! command-line overrides (`--preset`, `--dt`, `--duration`) behave as documented.
//!
//! The table below is the place to add cases: (what the case is about, TOML snippet, expected
//! key path, fragment of the message). Each snippet is a whole file (defaults elsewhere).

use pmabc_core::control::{PmabcSettings, Preset};
use pmabc_core::model::{VehicleParams, YAccelSign};
use pmabc_sim::config::ControllerConfig;
use pmabc_sim::scenario::{builtin, load, Overrides, ScenarioErrors};

struct Bad {
    what: &'static str,
    toml: &'static str,
    key: &'static str,
    fragment: &'static str,
}

const BAD: &[Bad] = &[
    // --- unknown keys, wrong types, unknown variants (parse errors) ---
    Bad { what: "unknown top-level key", toml: "durations = 3.0", key: "durations", fragment: "unknown field `durations`" },
    Bad {
        what: "unknown key in a section",
        toml: "[vehicle]\nmass = 2.0",
        key: "vehicle.mass",
        fragment: "unknown field `mass`, expected one of `set`, `ix`",
    },
    Bad {
        what: "unknown switch",
        toml: "[controller.switches]\nprojektion = \"off\"",
        key: "controller.switches.projektion",
        fragment: "unknown field `projektion`",
    },
    Bad {
        what: "unknown key inside a unit variant's table",
        toml: "[controller.switches]\ndi = { kind = \"off\", sigma = 10.0 }",
        key: "controller.switches.di",
        fragment: "unknown field `sigma` for kind = \"off\"",
    },
    Bad {
        what: "unknown key inside a struct variant",
        toml: "[controller.switches]\nprojection = { kind = \"smooth\", eps = 0.1, weighted = true }",
        key: "controller.switches.projection",
        fragment: "unknown field `weighted`",
    },
    Bad {
        what: "unknown preset, names the allowed ones",
        toml: "[controller]\npreset = \"Corrected\"",
        key: "controller.preset",
        fragment: "expected one of `literal`, `faithful`, `corrected`, `practical`, `abc`",
    },
    Bad { what: "unknown vehicle set", toml: "[vehicle]\nset = \"table2\"", key: "vehicle.set", fragment: "unknown variant `table2`" },
    Bad {
        what: "unknown actuator",
        toml: "[plant]\nactuator = \"saturated\"",
        key: "plant.actuator",
        fragment: "expected `ideal` or `rotor_limited`",
    },
    Bad { what: "wrong type", toml: "duration = \"ten\"", key: "duration", fragment: "invalid type: string \"ten\", expected f64" },
    Bad { what: "negative integer", toml: "log_every = -1", key: "log_every", fragment: "expected u64" },
    Bad {
        what: "variant with fields given by name",
        toml: "[controller.switches]\naccel = \"dirty_derivative\"",
        key: "controller.switches.accel",
        fragment: "missing field `tau`",
    },
    Bad {
        what: "payload event without mass",
        toml: "[[events.payload]]\nt = 2.0",
        key: "events.payload[0]",
        fragment: "missing field `mass`",
    },
    Bad {
        what: "a bare number is not a signal",
        toml: "[references]\nz = 2.0",
        key: "references.z",
        fragment: "a variant name (string) or an inline table with a `kind` key",
    },
    Bad {
        what: "sine without omega",
        toml: "[references]\nz = { kind = \"sine\", amplitude = 1.0 }",
        key: "references.z",
        fragment: "missing field `omega`",
    },
    // --- values outside their range (validation errors) ---
    Bad {
        what: "negative vehicle mass",
        toml: "[vehicle]\nm_o = -1.0",
        key: "vehicle.m_o",
        fragment: "vehicle.m_o = -1 is not allowed (must be finite and > 0)",
    },
    Bad {
        what: "inertia breaking the triangle inequality",
        toml: "[vehicle]\niz = 0.1",
        key: "vehicle.iz",
        fragment: "triangle inequality",
    },
    Bad {
        what: "omega_max below omega_min",
        toml: "[vehicle]\nomega_min = 100.0\nomega_max = 50.0",
        key: "vehicle.omega_max",
        fragment: "> omega_min",
    },
    Bad {
        what: "bad controller model",
        toml: "[controller.model]\nm_o = 0.0",
        key: "controller.model.m_o",
        fragment: "controller.model.m_o = 0 is not allowed (must be finite and > 0)",
    },
    Bad {
        what: "negative payload mass",
        toml: "[[events.payload]]\nt = 2.0\nmass = -1.0",
        key: "events.payload[0].mass",
        fragment: "events.payload[0].mass = -1 is not allowed (must be finite and >= 0 kg)",
    },
    Bad {
        what: "negative initial payload",
        toml: "[events]\npayload_initial = -0.5",
        key: "events.payload_initial",
        fragment: "events.payload_initial = -0.5 is not allowed (must be finite and >= 0 kg)",
    },
    Bad {
        what: "payload event after the end",
        toml: "duration = 3.0\n[[events.payload]]\nt = 5.0\nmass = 1.0",
        key: "events.payload[0].t",
        fragment: "must be in [0, duration = 3] s",
    },
    Bad {
        what: "payload events out of order",
        toml: "[[events.payload]]\nt = 5.0\nmass = 0.0\n[[events.payload]]\nt = 2.0\nmass = 1.0",
        key: "events.payload[1].t",
        fragment: "must be sorted by time",
    },
    Bad {
        what: "two payload events on one step",
        toml: "[[events.payload]]\nt = 2.0\nmass = 1.0\n[[events.payload]]\nt = 2.00001\nmass = 0.0",
        key: "events.payload[1].t",
        fragment: "round to the same step",
    },
    Bad { what: "dt too large", toml: "dt = 0.05", key: "dt", fragment: "dt = 0.05 is not allowed (must be in (0, 0.01] s)" },
    Bad { what: "dt zero", toml: "dt = 0.0", key: "dt", fragment: "dt = 0 is not allowed" },
    Bad { what: "dt NaN", toml: "dt = nan", key: "dt", fragment: "dt = NaN is not allowed" },
    Bad { what: "negative duration", toml: "duration = -1.0", key: "duration", fragment: "must be finite and > 0 s" },
    Bad { what: "duration below dt", toml: "duration = 1e-5", key: "duration", fragment: "must be >= dt = 0.0001 s" },
    Bad { what: "absurd step count", toml: "duration = 1e7", key: "duration", fragment: "at most 1e9 steps" },
    Bad { what: "log_every zero", toml: "log_every = 0", key: "log_every", fragment: "log_every = 0 is not allowed (must be >= 1)" },
    Bad {
        what: "dopri5 tolerance",
        toml: "integrator = { kind = \"dopri5\", rtol = 0.0 }",
        key: "integrator.rtol",
        fragment: "integrator.rtol = 0 is not allowed (must be in (0, 1))",
    },
    Bad {
        what: "recoil width zero",
        toml: "[[disturbances.recoil]]\nwidth = 0.0",
        key: "disturbances.recoil[0].width",
        fragment: "must be finite and > 0 s",
    },
    Bad {
        what: "negative recoil severity",
        toml: "[[disturbances.recoil]]\nseverity = -1.0",
        key: "disturbances.recoil[0].severity",
        fragment: "must be finite and >= 0",
    },
    Bad {
        what: "recoil shots out of order",
        toml: "[[disturbances.recoil]]\nt0 = 1.0\n[[disturbances.recoil]]\nt0 = 0.5",
        key: "disturbances.recoil[1].t0",
        fragment: "shots must be sorted by time",
    },
    Bad {
        what: "injection ending before it starts",
        toml: "[[disturbances.injection]]\nt_start = 2.0\nt_end = 1.0",
        key: "disturbances.injection[0].t_end",
        fragment: "must be > t_start = 2 s",
    },
    Bad {
        what: "negative sinusoid frequency",
        toml: "[disturbances.sinusoid]\nomega = -1.0",
        key: "disturbances.sinusoid.omega",
        fragment: "must be finite and >= 0 rad/s",
    },
    Bad {
        what: "initial attitude beyond the failure limit",
        toml: "[initial]\ntheta = 1.6",
        key: "initial.theta",
        fragment: "|value| < 1.5 rad",
    },
    Bad {
        what: "quintic of zero duration",
        toml: "[references]\nz = { kind = \"quintic\", steps = [{ from = 0.0, to = 2.0, t0 = 0.0, duration = 0.0 }] }",
        key: "references.z.steps[0].duration",
        fragment: "references.z.steps[0].duration = 0 is not allowed (must be finite and > 0 s)",
    },
    Bad {
        what: "quintic moves that jump",
        toml: "[references]\nz = { kind = \"quintic\", steps = [{ from = 0.0, to = 2.0, t0 = 0.0, duration = 1.0 }, { from = 1.0, to = 0.0, t0 = 2.0, duration = 1.0 }] }",
        key: "references.z.steps[1].from",
        fragment: "equal to steps[0].to = 2",
    },
    Bad {
        what: "quintic moves that overlap",
        toml: "[references]\nz = { kind = \"quintic\", steps = [{ from = 0.0, to = 2.0, t0 = 0.0, duration = 1.0 }, { from = 2.0, to = 0.0, t0 = 0.5, duration = 1.0 }] }",
        key: "references.z.steps[1].t0",
        fragment: "moves may not overlap",
    },
    Bad {
        what: "quintic without steps",
        toml: "[references]\nz = { kind = \"quintic\", steps = [] }",
        key: "references.z.steps",
        fragment: "at least one step",
    },
    Bad {
        what: "attitude reference next to the position loop",
        toml: "[references]\ntheta = { kind = \"constant\", value = 0.1 }\n[references.position]\nx = { kind = \"constant\", value = 0.0 }\ny = { kind = \"constant\", value = 0.0 }",
        key: "references.theta",
        fragment: "must be absent when references.position is set",
    },
    Bad {
        what: "gain out of range (core validation)",
        toml: "[controller.roll]\nc1 = -3.0",
        key: "controller.roll.c1",
        fragment: "controller.roll.c1 = -3 is not allowed (must be finite and > 0)",
    },
    Bad {
        what: "gain array entry out of range",
        toml: "[controller.pitch]\ngamma = [1.0, -1.0, 1.0]",
        key: "controller.pitch.gamma[1]",
        fragment: "controller.pitch.gamma[1] = -1 is not allowed (must be finite and >= 0)",
    },
    Bad {
        what: "impossible switch combination (core validation)",
        toml: "[controller.switches]\nsign = \"prediction_error\"",
        key: "controller.switches.sign",
        fragment: "prediction_error is a mass-only sign source",
    },
    Bad {
        what: "switch parameter out of range",
        toml: "[controller.switches]\nprojection = { kind = \"smooth\", eps = 0.0 }",
        key: "controller.switches.projection.eps",
        fragment: "must be finite and > 0",
    },
    Bad {
        what: "preset with the non-adaptive baseline",
        toml: "[controller]\nkind = \"backstepping\"\npreset = \"abc\"",
        key: "controller.preset",
        fragment: "only valid for controller.kind = \"pmabc\"",
    },
    Bad {
        what: "adaptation gain with the non-adaptive baseline",
        toml: "[controller]\nkind = \"backstepping\"\n[controller.yaw]\ngamma = [1.0, 1.0, 0.0]",
        key: "controller.yaw.gamma",
        fragment: "only valid for controller.kind = \"pmabc\"",
    },
    Bad {
        what: "empty name",
        toml: "name = \"  \"",
        key: "name",
        fragment: "must be a non-empty string",
    },
];

fn rejected(toml: &str) -> ScenarioErrors {
    match load(toml, "case.toml", &Overrides::default()) {
        Ok(_) => panic!("accepted:\n{toml}"),
        Err(e) => e,
    }
}

#[test]
fn every_bad_input_is_rejected_naming_the_key_the_value_and_the_rule() {
    let mut failures = Vec::new();
    for case in BAD {
        let errs = rejected(case.toml);
        let hit = errs
            .errors
            .iter()
            .find(|e| e.key == case.key && e.message.contains(case.fragment));
        match hit {
            None => failures.push(format!(
                "{}: wanted key `{}` with `{}`, got:\n{errs}",
                case.what, case.key, case.fragment
            )),
            Some(e) => {
                if !e.message.contains(case.key) {
                    failures.push(format!(
                        "{}: message does not name `{}`: {}",
                        case.what, case.key, e.message
                    ));
                }
                // Every case's key (or its table) is in the snippet, so it has a location.
                if e.line_col.is_none() {
                    failures.push(format!("{}: no line/column for {}", case.what, e.message));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        BAD.len(),
        failures.join("\n\n")
    );
}

#[test]
fn errors_point_at_the_offending_line_and_column() {
    let errs = rejected("name = \"x\"\n[vehicle]\nix = 0.0085\nm_o = -1.0\n");
    let e = &errs.errors[0];
    assert_eq!(e.key, "vehicle.m_o");
    assert_eq!(
        e.line_col,
        Some((4, 7)),
        "the value -1.0 starts at line 4, column 7"
    );
    assert!(
        errs.to_string()
            .starts_with("case.toml:4:7: vehicle.m_o = -1 is not allowed"),
        "{errs}"
    );
    let errs = rejected("[controller.switches]\n\nfoo = 1\n");
    assert_eq!(errs.errors[0].line_col, Some((3, 1)));
}

#[test]
fn several_problems_are_reported_together_in_file_order() {
    let errs = rejected(
        "dt = 0.5\n[vehicle]\nm_o = -1.0\nk = 0.0\n[[events.payload]]\nt = 1.0\nmass = -2.0\n",
    );
    let keys: Vec<&str> = errs.errors.iter().map(|e| e.key.as_str()).collect();
    assert_eq!(
        keys,
        ["dt", "vehicle.m_o", "vehicle.k", "events.payload[0].mass"],
        "{errs}"
    );
}

#[test]
fn a_bad_vehicle_is_reported_once_not_again_through_the_inherited_model() {
    let errs = rejected("[vehicle]\nm_o = -1.0\n");
    assert_eq!(errs.errors.len(), 1, "{errs}");
}

fn s1_with(o: Overrides) -> Result<pmabc_sim::scenario::Loaded, ScenarioErrors> {
    load(builtin("S1").unwrap().source, "S1", &o)
}

#[test]
fn preset_override_replaces_the_preset_and_the_implied_y_sign() {
    let l = s1_with(Overrides {
        preset: Some(Preset::Abc),
        ..Default::default()
    })
    .unwrap();
    let ControllerConfig::Pmabc(s) = &l.config.controller else {
        panic!()
    };
    assert_eq!(
        *s,
        PmabcSettings::preset(Preset::Abc, VehicleParams::table1())
    );
    assert!(l.notes.is_empty());
    // literal implies the printed ÿ sign in the plant, since S1 leaves plant.y_accel out.
    let l = s1_with(Overrides {
        preset: Some(Preset::Literal),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(l.config.plant.y_accel, YAccelSign::Paper);
}

#[test]
fn preset_override_keeps_values_the_file_sets_and_says_so() {
    let text = builtin("S1")
        .unwrap()
        .source
        .replace("[plant]\n", "[plant]\ny_accel = \"standard\"\n")
        + "\n[controller.switches]\nprojection = \"off\"\n";
    let l = load(
        &text,
        "f.toml",
        &Overrides {
            preset: Some(Preset::Literal),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(l.config.plant.y_accel, YAccelSign::Standard);
    let ControllerConfig::Pmabc(s) = &l.config.controller else {
        panic!()
    };
    assert_eq!(s.switches.alpha_dot, Preset::Literal.switches().alpha_dot);
    assert_eq!(
        s.switches.projection,
        pmabc_core::control::settings::ProjectionMode::Off
    );
    assert_eq!(l.notes.len(), 2, "{:?}", l.notes);
    assert!(
        l.notes[0].contains("controller.switches.{projection}"),
        "{:?}",
        l.notes
    );
    assert!(l.notes[1].contains("plant.y_accel"), "{:?}", l.notes);
}

#[test]
fn preset_override_is_an_error_for_backstepping() {
    let errs = load(
        "[controller]\nkind = \"backstepping\"\n",
        "f.toml",
        &Overrides {
            preset: Some(Preset::Abc),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(errs.errors[0].key, "controller.preset");
    assert!(
        errs.errors[0]
            .message
            .contains("--preset abc is only valid for controller.kind = \"pmabc\""),
        "{errs}"
    );
}

#[test]
fn command_line_values_are_validated_and_blamed_on_the_flag() {
    let errs = s1_with(Overrides {
        dt: Some(0.5),
        ..Default::default()
    })
    .unwrap_err();
    let e = &errs.errors[0];
    assert_eq!(
        e.message,
        "dt = 0.5 is not allowed (must be in (0, 0.01] s) (set by --dt)"
    );
    assert_eq!(e.line_col, None, "not located at the file's own dt line");
    let l = s1_with(Overrides {
        dt: Some(5e-5),
        log_every: Some(20),
        ..Default::default()
    })
    .unwrap();
    assert_eq!((l.config.dt, l.config.log_every), (5e-5, 20));
}

#[test]
fn a_shorter_duration_drops_the_later_events_with_a_note() {
    let l = s1_with(Overrides {
        duration: Some(3.0),
        ..Default::default()
    })
    .unwrap();
    assert_eq!(l.config.duration, 3.0);
    assert_eq!(
        l.config.disturbances.payload.len(),
        1,
        "the drop at 5 s is after the end"
    );
    assert_eq!(l.config.disturbances.recoil.len(), 1);
    assert!(
        l.notes[0].contains("events.payload[1] (t = 5 s)"),
        "{:?}",
        l.notes
    );
    // A file that itself puts an event after its end is still an error.
    assert!(load(
        "duration = 1.0\n[[events.payload]]\nt = 2.0\nmass = 1.0\n",
        "f",
        &Overrides::default()
    )
    .is_err());
}
