//! `[disturbances.wind]` and `[sensors]` in scenario files: the printed file (both styles)
//! parses back to the same configuration, is a fixed point of printing, writes every given
//! field, and runs bit-identically.

use pmabc_core::model::idx;
use pmabc_sim::runner::{run, Observer, StepView};
use pmabc_sim::scenario::{PrintStyle, Scenario};

const EXTRA: &str = r#"
[disturbances.wind]
mean = [2.0, -0.5, 0.0]
drag = { kind = "quadratic", coefficient = [0.02, 0.02, 0.04] }
r_cp = [0.0, 0.0, 0.05]

[disturbances.wind.sine]
amplitude = [0.5, 0.0, 0.1]
omega = 1.5
phase = 0.3

[disturbances.wind.dryden]
kind = "explicit"
sigma = [1.0, 0.8, 0.5]
length = [30.0, 30.0, 10.0]
airspeed = 4.0
rate_hz = 500.0

[[disturbances.wind.gust]]
t_start = 0.2
duration = 0.3
amplitude = [3.0, 0.0, 0.0]

[[disturbances.wind.gust]]
t_start = 0.6
duration = 0.1
amplitude = [0.0, 1.0, 0.0]

[sensors]
rate_hz = 2000.0
latency = 2
position = { noise = 0.01, bias_walk = 0.001, bias = 0.02 }
velocity = { noise = 0.02 }
attitude = { noise = 0.001, bias = -0.002 }
rate = { noise = 0.005, bias_walk = 0.0005 }
"#;

fn scenario_with(extra: &str) -> Scenario {
    let src = pmabc_sim::scenario::builtin("S1").unwrap().source;
    let text =
        format!("{src}\n{extra}").replace("preset = \"corrected\"", "preset = \"practical\"");
    // One second (the payload events after it are dropped, as `--duration 1` does).
    let o = pmabc_sim::scenario::Overrides {
        duration: Some(1.0),
        ..Default::default()
    };
    pmabc_sim::scenario::load(&text, "test", &o)
        .unwrap_or_else(|e| panic!("{e}"))
        .scenario
}

fn leaf_paths(v: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaf_paths(x, &p, out);
            }
        }
        toml::Value::Array(a) if a.iter().all(|x| x.is_table()) && !a.is_empty() => {
            for (i, x) in a.iter().enumerate() {
                leaf_paths(x, &format!("{prefix}[{i}]"), out);
            }
        }
        _ => out.push(prefix.to_owned()),
    }
}

#[derive(Default)]
struct Trace(Vec<[f64; 4]>);

impl Observer for Trace {
    fn observe(&mut self, v: &StepView<'_>) {
        self.0.push([
            v.x[idx::X],
            v.x[idx::PHI],
            v.cap.cmd.u[1],
            v.cap.ext.force[0],
        ]);
    }
}

#[test]
fn wind_and_sensors_print_round_trip_and_run_bit_identically() {
    // A sample-and-hold controller, and the sensors on their own clock instead.
    assert!(EXTRA.contains("\nrate_hz = 2000.0\n"));
    // And with a group on a clock of its own (a 100 Hz position fix, one sample late) under
    // each of the two.
    let fix = "position = { noise = 0.01, bias_walk = 0.001, bias = 0.02, sample_hz = 100.0, latency = 1 }";
    let own = EXTRA.replace(
        "position = { noise = 0.01, bias_walk = 0.001, bias = 0.02 }",
        fix,
    );
    assert!(own.contains(fix));
    // And the law as flight code at that rate.
    let code = EXTRA.replace(
        "\nrate_hz = 2000.0\n",
        "\nrate_hz = 2000.0\nupdate = \"discrete\"\n",
    );
    assert!(code.contains("update = \"discrete\""));
    for extra in [
        EXTRA,
        &EXTRA.replace("\nrate_hz = 2000.0\n", "\nsample_hz = 2000.0\n"),
        &code,
        &own,
        &own.replace("\nrate_hz = 2000.0\n", "\nsample_hz = 2000.0\n"),
    ] {
        round_trip(&scenario_with(extra));
    }
}

fn round_trip(s: &Scenario) {
    let s = s.clone();
    let want = s.resolve().unwrap_or_else(|e| panic!("{e}"));
    assert!(want.wind.is_some() && want.sensors.is_some());
    let go = |cfg: &pmabc_sim::config::SimConfig| {
        let mut t = Trace::default();
        let r = {
            let mut o: [&mut dyn Observer; 1] = [&mut t];
            run(cfg, &mut o).unwrap()
        };
        assert!(r.status.is_ok(), "{}", r.status);
        t.0
    };
    let reference = go(&want);
    for style in [PrintStyle::Inherit, PrintStyle::Explicit] {
        let printed = s.to_commented_toml(style);
        let back = Scenario::from_toml(&printed).unwrap_or_else(|e| panic!("{e}\n{printed}"));
        let cfg = back.resolve().unwrap();
        assert_eq!(cfg, want, "{style:?}");
        assert_eq!(
            back.to_commented_toml(style),
            printed,
            "{style:?}: fixed point"
        );
        assert_eq!(go(&cfg), reference, "{style:?}: bit-identical run");
    }
    // Every given wind and sensor field is written out, under a comment.
    let explicit = s.explicit();
    let text = explicit.to_commented_toml(PrintStyle::Explicit);
    let mut want_keys = Vec::new();
    leaf_paths(
        &toml::Value::try_from(&explicit).unwrap(),
        "",
        &mut want_keys,
    );
    let mut got = Vec::new();
    leaf_paths(&toml::from_str::<toml::Value>(&text).unwrap(), "", &mut got);
    for k in want_keys
        .iter()
        .filter(|k| k.starts_with("disturbances.wind") || k.starts_with("sensors"))
    {
        assert!(got.contains(k), "{k} not printed:\n{text}");
    }
    let lines: Vec<&str> = text.lines().collect();
    for (i, l) in lines.iter().enumerate() {
        if !l.is_empty() && !l.starts_with('#') && !l.starts_with('[') {
            assert!(lines[i - 1].starts_with("# "), "no comment above `{l}`");
        }
    }
}

#[test]
fn a_scenario_without_wind_and_sensors_prints_them_commented_out() {
    let s = pmabc_sim::scenario::builtin("S1").unwrap().scenario();
    let text = s.to_commented_toml(PrintStyle::Inherit);
    for h in [
        "# [disturbances.wind]",
        "# [disturbances.wind.dryden]",
        "# [[disturbances.wind.gust]]",
        "# [sensors]",
    ] {
        assert!(text.lines().any(|l| l == h), "{h}");
    }
}
