//! Margin searches (`pmabc_sim::margin`): the multisection against predicates whose change of
//! outcome is known, a real search against a margin known from one flight, the thread count,
//! and the refusals.

use pmabc_core::model::idx;
use pmabc_sim::margin::{multisection, run_margin, MarginSpec, Verdict, CSV_HEADER};
use pmabc_sim::runner::{run, Observer, StepView};
use pmabc_sim::scenario::builtin;

/// A predicate with a change at `t`, counting its calls per round.
fn threshold(t: f64) -> impl FnMut(u32, &[f64]) -> Vec<bool> {
    move |_, xs| xs.iter().map(|&x| x < t).collect()
}

#[test]
fn a_threshold_is_bracketed_within_tol_in_the_predicted_number_of_rounds() {
    // (hi − lo)/tol = 1000 and each round divides the bracket by points + 1 = 4:
    // ⌈log₄ 1000⌉ = 5 rounds (4⁵ = 1024 ≥ 1000 > 4⁴), 2 + 5·3 = 17 values.
    let t = 0.371_9;
    let s = multisection(0.0, 1.0, 1e-3, 3, false, threshold(t));
    assert_eq!(s.verdict, Verdict::Bracketed);
    let (a, b) = (s.survived.unwrap(), s.failed.unwrap());
    assert!(a < t && t <= b, "[{a}, {b}] must hold {t}");
    assert!(b - a <= 1e-3);
    assert_eq!((s.rounds, s.evaluations), (5, 17));
    assert!(s.non_monotone.is_empty());
    // One value per round is bisection: ⌈log₂ 1000⌉ = 10 rounds.
    let s = multisection(0.0, 1.0, 1e-3, 1, false, threshold(t));
    assert_eq!((s.rounds, s.evaluations), (10, 12));
    assert!(s.survived.unwrap() < t && t <= s.failed.unwrap());
}

#[test]
fn a_smallest_value_is_found_when_lo_fails_and_hi_survives() {
    // Survives at x ≥ 2.5 (a rate or limit the flight needs): survived is the upper side.
    let s = multisection(0.0, 10.0, 0.01, 3, false, |_, xs| {
        xs.iter().map(|&x| x >= 2.5).collect()
    });
    assert_eq!(s.verdict, Verdict::Bracketed);
    let (ok, bad) = (s.survived.unwrap(), s.failed.unwrap());
    assert!(bad < 2.5 && 2.5 <= ok && ok - bad <= 0.01, "[{bad}, {ok}]");
}

#[test]
fn survival_beyond_a_failure_is_reported_and_the_change_nearest_lo_is_kept() {
    // Fails on [0.2, 0.5), survives on [0.5, 0.9), fails from 0.9: round 1 flies 0.25
    // (fails), 0.5 and 0.75 (both survive, beyond a failure).
    let s = multisection(0.0, 1.0, 1e-3, 3, false, |_, xs| {
        xs.iter()
            .map(|&x| !(0.2..0.5).contains(&x) && x < 0.9)
            .collect()
    });
    assert_eq!(s.non_monotone, vec![0.5, 0.75]);
    let (a, b) = (s.survived.unwrap(), s.failed.unwrap());
    assert!(a < 0.2 && 0.2 <= b && b - a <= 1e-3, "[{a}, {b}]");
}

#[test]
fn with_hi_surviving_the_change_nearest_hi_is_kept() {
    // A smallest value needed (a rate, a limit) whose survival is not monotone: fails below
    // 0.2, survives on [0.2, 0.5), fails on [0.5, 0.9) and survives from 0.9. The value above
    // which every flight survives is 0.9, known from the predicate alone; keeping the change
    // nearest lo would report 0.2 although 0.5 and 0.75 fail. Round 1 flies 0.25 (survives,
    // below a failure), 0.5 and 0.75 (both fail).
    let s = multisection(0.0, 1.0, 1e-3, 3, false, |_, xs| {
        xs.iter()
            .map(|&x| (0.2..0.5).contains(&x) || x >= 0.9)
            .collect()
    });
    assert_eq!(s.verdict, Verdict::Bracketed);
    assert_eq!(s.non_monotone, vec![0.25]);
    let (ok, bad) = (s.survived.unwrap(), s.failed.unwrap());
    assert!(bad < 0.9 && 0.9 <= ok && ok - bad <= 1e-3, "[{bad}, {ok}]");
}

#[test]
fn whole_numbers_stop_at_tol() {
    // Survives up to 12 samples, fails from 13; tol = 4 stops at a bracket at most 4 wide,
    // in fewer flights than the search to neighbours (tol = 1).
    let pred = |_: u32, xs: &[f64]| xs.iter().map(|&x| x <= 12.0).collect::<Vec<bool>>();
    let wide = multisection(0.0, 64.0, 4.0, 3, true, pred);
    let (ok, bad) = (wide.survived.unwrap(), wide.failed.unwrap());
    assert!(
        ok <= 12.0 && 13.0 <= bad && bad - ok <= 4.0,
        "[{ok}, {bad}]"
    );
    let fine = multisection(0.0, 64.0, 1.0, 3, true, pred);
    assert_eq!((fine.survived, fine.failed), (Some(12.0), Some(13.0)));
    assert!(wide.evaluations < fine.evaluations, "{wide:?} {fine:?}");
}

#[test]
fn whole_numbers_end_on_neighbours() {
    // Survives up to 12 samples of latency, fails from 13.
    let s = multisection(0.0, 64.0, 1.0, 3, true, |_, xs| {
        assert!(xs.iter().all(|x| x.fract() == 0.0), "{xs:?}");
        xs.iter().map(|&x| x <= 12.0).collect()
    });
    assert_eq!((s.survived, s.failed), (Some(12.0), Some(13.0)));
}

#[test]
fn ends_with_one_outcome_say_so_without_searching() {
    let s = multisection(0.0, 1.0, 1e-3, 3, false, |_, xs| vec![true; xs.len()]);
    assert_eq!(
        (s.verdict, s.survived, s.failed, s.evaluations),
        (Verdict::SurvivesRange, Some(1.0), None, 2)
    );
    let s = multisection(0.0, 1.0, 1e-3, 3, false, |_, xs| vec![false; xs.len()]);
    assert_eq!(
        (s.verdict, s.survived, s.failed, s.evaluations),
        (Verdict::FailsRange, None, Some(0.0), 2)
    );
}

/// A margin file on S1 cut to 1 s (the shot at 0.4 s, no payload events), with `keys`.
fn short_s1(keys: &str) -> String {
    format!(
        "base = \"S1\"\n{keys}\n[[fixed]]\nkey = \"duration\"\nvalue = 1.0\n\
         [[fixed]]\nkey = \"events.payload\"\nvalue = []\n"
    )
}

/// The largest |φ̇|, |θ̇|, |ψ̇| at the step ends of a flight.
struct PeakRate(f64);

impl Observer for PeakRate {
    fn observe(&mut self, v: &StepView<'_>) {
        for i in [idx::DPHI, idx::DTHETA, idx::DPSI] {
            self.0 = self.0.max(v.x[i].abs());
        }
    }
}

#[test]
fn the_smallest_rate_limit_a_flight_survives_is_its_peak_rate() {
    // `limits.rate` stops a flight whose |body rate| exceeds it at a step end and changes
    // nothing else, so the smallest limit that S1 survives is the peak rate of the flight
    // without the limit: a margin known from one flight, independently of the search.
    let text = short_s1(
        "key = \"limits.rate\"\nlo = 0.5\nhi = 100.0\ntol = 1e-3\ncriterion = \"completed\"",
    );
    let spec = MarginSpec::from_toml(&text, "<test>").unwrap();
    let cfg = spec.config_for("corrected", 100.0).unwrap();
    let mut peak = PeakRate(0.0);
    let r = run(&cfg, &mut [&mut peak]).unwrap();
    assert!(r.status.is_ok());
    assert!(peak.0 > 0.5 && peak.0 < 100.0, "peak rate {}", peak.0);
    let tmp = tempfile::tempdir().unwrap();
    let s = run_margin(&spec, tmp.path(), None, &|| {}).unwrap();
    let m = &s.controllers[0].search;
    assert_eq!(m.verdict, Verdict::Bracketed);
    let (ok, bad) = (m.survived.unwrap(), m.failed.unwrap());
    assert!(
        bad < peak.0 && peak.0 <= ok && ok - bad <= 1e-3,
        "the bracket [{bad}, {ok}] must hold the peak rate {}",
        peak.0
    );
    let csv = std::fs::read_to_string(tmp.path().join("margin.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some(CSV_HEADER));
    assert_eq!(csv.lines().count() as u32, 1 + m.evaluations);
    // Every failure below the peak is the over-spin limit's.
    assert!(csv
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(3) == Some("0"))
        .all(|l| l.split(',').nth(4) == Some("over_spin")));
}

fn recoil_with(controllers: &str) -> MarginSpec {
    let keys = format!(
        "key = \"disturbances.recoil[0].severity\"\nlo = 0.0\nhi = 128.0\ntol = 2.0\n\
         controllers = {controllers}"
    );
    MarginSpec::from_toml(&short_s1(&keys), "<test>").unwrap()
}

fn recoil_spec() -> MarginSpec {
    recoil_with("[\"corrected\", \"abc\"]")
}

#[test]
fn one_thread_and_two_give_the_same_search() {
    let spec = recoil_spec();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let sa = run_margin(&spec, a.path(), Some(1), &|| {}).unwrap();
    let sb = run_margin(&spec, b.path(), Some(2), &|| {}).unwrap();
    let read = |d: &tempfile::TempDir| std::fs::read(d.path().join("margin.csv")).unwrap();
    assert_eq!(read(&a), read(&b));
    for (x, y) in sa.controllers.iter().zip(&sb.controllers) {
        assert_eq!(x, y);
    }
    // The progress bar's bound holds every flight.
    let flights: u32 = sa.controllers.iter().map(|m| m.search.evaluations).sum();
    assert!(u64::from(flights) <= spec.max_evaluations());
    // The paper's shot (severity 1) is survived by both, so the margins lie above it.
    for m in &sa.controllers {
        assert!(m.search.survived.unwrap() >= 1.0, "{m:?}");
    }
}

#[test]
fn the_search_of_a_controller_does_not_depend_on_the_others() {
    let spec = recoil_spec();
    let alone = recoil_with("[\"abc\"]");
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let both = run_margin(&spec, a.path(), None, &|| {}).unwrap();
    let one = run_margin(&alone, b.path(), None, &|| {}).unwrap();
    assert_eq!(both.controllers[1], one.controllers[0]);
}

#[test]
fn bad_files_are_refused_naming_the_field() {
    let head = "base = \"S1\"\nkey = \"disturbances.recoil[0].severity\"\n";
    let cases = [
        ("lo = 1.0\nhi = 1.0\n", "lo = 1, hi = 1"),
        ("lo = 0.0\nhi = 1.0\ntol = 0.0\n", "tol = 0"),
        ("lo = 0.0\nhi = 1.0\npoints = 0\n", "points = 0"),
        ("lo = 0.0\nhi = 1.0\npoints = 65\n", "points = 65"),
        ("lo = 0.5\nhi = 4.0\ninteger = true\n", "whole numbers"),
        ("lo = 0.0\nhi = 1.0\nrefine = 5\n", "refine = 5"),
        (
            "lo = 0.0\nhi = 1.0\ncontrollers = [\"lqr\"]\n",
            "controllers[0] = \"lqr\"",
        ),
        (
            "lo = 0.0\nhi = 1.0\ncontrollers = [\"abc\", \"ABC\"]\n",
            "listed twice",
        ),
        ("lo = 0.0\nhi = 1.0\nstep = 2\n", "unknown field `step`"),
        ("lo = -1.0\nhi = 1.0\n", "lo = -1 under controller"),
        ("lo = -1e308\nhi = 1e308\n", "finite hi − lo"),
        (
            "lo = 0.0\nhi = 2.0\ninteger = true\nmode = \"scale\"\n",
            "mode = \"scale\" is not allowed with integer",
        ),
        (
            "lo = 0.0\nhi = 2.0\nmode = \"scale\"\n[[fixed]]\nkey = \"disturbances.recoil[0].severity\"\nvalue = 0.0\n",
            "mode = \"scale\" of the base value 0",
        ),
    ];
    let refusal = |text: &str| {
        MarginSpec::from_toml(text, "m.toml")
            .err()
            .unwrap_or_else(|| panic!("accepted: {text}"))
            .to_string()
    };
    for (body, expect) in cases {
        let e = refusal(&format!("{head}{body}"));
        assert!(e.contains(expect), "{body:?}: {e}");
        assert!(e.starts_with("m.toml: "), "{e}");
    }
    let e =
        refusal("base = \"S1\"\nkey = \"disturbances.recoil[2].severity\"\nlo = 0.0\nhi = 1.0\n");
    assert!(e.contains("index 2 out of range"), "{e}");
    // A whole-number key searched as floats says how to search it.
    let e = refusal(
        "base = \"S1\"\nkey = \"sensors.latency\"\nlo = 0.0\nhi = 4.0\n[[fixed]]\nkey = \"sensors.rate_hz\"\nvalue = 2000.0\n",
    );
    assert!(
        e.contains("sensors.latency") && e.contains("set integer = true"),
        "{e}"
    );
    assert!(builtin("S1").is_some());
}

/// The largest altitude error |z − z_d| at the step ends of a flight.
struct PeakEz(f64);

impl Observer for PeakEz {
    fn observe(&mut self, v: &StepView<'_>) {
        self.0 = self.0.max((v.x[idx::Z] - v.cap.reference.z.r).abs());
    }
}

#[test]
fn bounded_survival_also_asks_for_m1s_altitude_bound() {
    // The PID baseline has no mass estimate: S1's 1 kg pick-up at 2 s sags it by more than
    // M1's 0.5 m (spec §5), though no limit stops the flight. So without a shot (severity 0)
    // and with the paper's (1) it completes but is not bounded, and the two criteria give the
    // two verdicts.
    let keys = |criterion: &str| {
        format!(
            "base = \"S1\"\nkey = \"disturbances.recoil[0].severity\"\nlo = 0.0\nhi = 1.0\n\
             controllers = [\"pid\"]\ncriterion = \"{criterion}\"\n[[fixed]]\nkey = \"duration\"\nvalue = 4.0\n\
             [[fixed]]\nkey = \"events.payload\"\nvalue = [{{ t = 2.0, mass = 1.0 }}]\n"
        )
    };
    let bounded = MarginSpec::from_toml(&keys("bounded"), "<test>").unwrap();
    let cfg = bounded.config_for("pid", 0.0).unwrap();
    let mut ez = PeakEz(0.0);
    assert!(run(&cfg, &mut [&mut ez]).unwrap().status.is_ok());
    assert!(ez.0 > 0.5, "max |z − z_d| = {} m", ez.0);
    let tmp = tempfile::tempdir().unwrap();
    let s = run_margin(&bounded, tmp.path(), None, &|| {}).unwrap();
    assert_eq!(s.controllers[0].search.verdict, Verdict::FailsRange);
    let completed = MarginSpec::from_toml(&keys("completed"), "<test>").unwrap();
    let s = run_margin(&completed, tmp.path(), None, &|| {}).unwrap();
    assert_eq!(s.controllers[0].search.verdict, Verdict::SurvivesRange);
}
