//! Error locations and ordering, and the command-line overrides (`--preset`, `--dt`,
//! `--duration`) behave as documented.
//!
//! The catalogue of bad inputs (one file per case, with the expected messages) is in
//! `tests/bad_inputs/`, checked by `tests/bad_inputs.rs`: add new cases there.

use pmabc_core::control::{PmabcSettings, Preset};
use pmabc_core::model::{VehicleParams, YAccelSign};
use pmabc_sim::config::ControllerConfig;
use pmabc_sim::scenario::{builtin, load, Overrides, ScenarioErrors};

fn rejected(toml: &str) -> ScenarioErrors {
    match load(toml, "case.toml", &Overrides::default()) {
        Ok(_) => panic!("accepted:\n{toml}"),
        Err(e) => e,
    }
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
    // A long schedule is summarised, not listed event by event.
    let many: String = (1..=5)
        .map(|i| format!("[[events.payload]]\nt = {i}.0\nmass = {}.0\n", i % 2))
        .collect();
    let l = load(
        &many,
        "f",
        &Overrides {
            duration: Some(1.5),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(l.config.disturbances.payload.len(), 1);
    assert_eq!(
        l.notes,
        ["--duration 1.5: dropped 4 of events.payload (events.payload[1] to [4], t = 2 to 5 s), after the end of the run"]
    );
    // A file that itself puts an event after its end is still an error.
    assert!(load(
        "duration = 1.0\n[[events.payload]]\nt = 2.0\nmass = 1.0\n",
        "f",
        &Overrides::default()
    )
    .is_err());
}
