//! Margin searches (`pmabc_sim::margin`): the multisection against predicates whose change of
//! outcome is known, a real search against a margin known from one flight, the thread count,
//! and the refusals.

use pmabc_core::model::idx;
use pmabc_sim::margin::{
    campaign_stats, multisection, run_margin, write_campaign, Bound, ControllerMargin, Direction,
    MarginRow, MarginSpec, Search, Verdict, CSV_HEADER,
};
use pmabc_sim::runner::{run, Observer, StepView};
use pmabc_sim::scenario::builtin;
use pmabc_sim::sweep::{run_seed, SweepSpec};
use std::path::Path;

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

/// A campaign row with the given verdict and bracket (for the campaign statistics).
fn margin_of(verdict: Verdict, survived: Option<f64>, failed: Option<f64>) -> MarginRow {
    let m = ControllerMargin {
        controller: "c".into(),
        search: Search {
            verdict,
            survived,
            failed,
            rounds: 1,
            evaluations: 3,
            non_monotone: Vec::new(),
        },
        step_caused: 0,
    };
    let row = MarginRow::new("c", Some(&m));
    // The row's text gives the row back (a Ray worker's rows are written from it).
    assert_eq!(MarginRow::parse(&row.to_csv()).unwrap(), row);
    row
}

#[test]
fn campaign_quantiles_rank_the_runs_beyond_the_range_at_its_ends() {
    // Ten runs of a largest-value margin on [0, 100]: one fails the whole range (margin < 0),
    // six bracket at 10..60, three survive it (margin > 100). Nearest rank ⌈p·10⌉: p5 → 1st
    // (below the range), p25 → 3rd (20), p50 → 5th (40), p75 → 8th and p95 → 10th (above).
    let mut runs = vec![
        margin_of(Verdict::SurvivesRange, Some(100.0), None),
        margin_of(Verdict::FailsRange, None, Some(0.0)),
    ];
    for k in (1..=6).rev() {
        let x = 10.0 * f64::from(k);
        runs.push(margin_of(Verdict::Bracketed, Some(x), Some(x + 1.0)));
    }
    runs.push(margin_of(Verdict::SurvivesRange, Some(100.0), None));
    runs.push(margin_of(Verdict::SurvivesRange, Some(100.0), None));
    let invalid = MarginRow::new("c", None);
    assert_eq!(MarginRow::parse(&invalid.to_csv()).unwrap(), invalid);
    let mut refs: Vec<&MarginRow> = runs.iter().collect();
    refs.push(&invalid);
    let st = campaign_stats("c", 0.0, 100.0, &refs);
    assert_eq!(
        (
            st.runs,
            st.bracketed,
            st.fails_range,
            st.survives_range,
            st.invalid
        ),
        (10, 6, 1, 3, 1)
    );
    assert_eq!(st.direction, Direction::LargestSurvived);
    let q: Vec<(f64, Bound)> = st.quantiles.iter().map(|q| (q.value, q.bound)).collect();
    assert_eq!(
        q,
        vec![
            (0.0, Bound::AtMost),
            (20.0, Bound::Exact),
            (40.0, Bound::Exact),
            (100.0, Bound::AtLeast),
            (100.0, Bound::AtLeast)
        ]
    );
    // A smallest value needed (hi survives: survived > failed): surviving the whole range
    // means needing at most lo, so those runs now rank first.
    let down = [
        margin_of(Verdict::Bracketed, Some(50.0), Some(49.0)),
        margin_of(Verdict::SurvivesRange, Some(100.0), None),
        margin_of(Verdict::FailsRange, None, Some(0.0)),
    ];
    let refs: Vec<&MarginRow> = down.iter().collect();
    let st = campaign_stats("c", 0.0, 100.0, &refs);
    assert_eq!(st.direction, Direction::SmallestNeeded);
    let ends = (st.quantiles[0].bound, st.quantiles[4].bound);
    assert_eq!(ends, (Bound::AtMost, Bound::AtLeast));
    // p75 of three runs is the ⌈2.25⌉ = 3rd, not the nearest to 2.25.
    assert_eq!(st.quantiles[3].bound, Bound::AtLeast);
    assert_eq!(st.quantiles[2].value, 50.0);
    // A run that needs exactly hi ranks below one that needs more than hi, whatever the
    // order of the runs: the median of the two is hi itself.
    let tie = [
        margin_of(Verdict::FailsRange, None, Some(0.0)),
        margin_of(Verdict::Bracketed, Some(100.0), Some(99.9)),
    ];
    let refs: Vec<&MarginRow> = tie.iter().collect();
    let st = campaign_stats("c", 0.0, 100.0, &refs);
    assert_eq!(
        (st.quantiles[2].value, st.quantiles[2].bound),
        (100.0, Bound::Exact)
    );
    // Both directions among the runs: no one distribution.
    let mixed = [down[0].clone(), runs[2].clone()];
    let refs: Vec<&MarginRow> = mixed.iter().collect();
    let st = campaign_stats("c", 0.0, 100.0, &refs);
    assert_eq!(st.direction, Direction::Mixed);
    assert!(st.quantiles.is_empty());
}

/// A campaign of `limits.rate` margins over shots of random severity and time.
fn rate_campaign(runs: u64) -> String {
    short_s1(&format!(
        "key = \"limits.rate\"\nlo = 0.5\nhi = 100.0\ntol = 1e-3\ncriterion = \"completed\"\n\
         controllers = [\"corrected\"]\nruns = {runs}\nseed = 11\n\
         [[param]]\nkey = \"disturbances.recoil[0].severity\"\ndist = {{ kind = \"uniform\", lo = 0.2, hi = 1.5 }}\n\
         [[param]]\nkey = \"disturbances.recoil[0].t0\"\ndist = {{ kind = \"uniform\", lo = 0.3, hi = 0.6 }}\n"
    ))
}

#[test]
fn each_campaign_run_brackets_its_own_flights_peak_rate() {
    // Run i flies the base with run i's draws: its smallest surviving rate limit is the peak
    // rate of that run's flight without the limit, measured here by an observer.
    let spec = MarginSpec::from_toml(&rate_campaign(4), "<test>").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let s = run_margin(&spec, tmp.path(), None, &|| {}).unwrap();
    assert!(s.controllers.is_empty());
    let c = s.campaign.as_ref().unwrap();
    assert_eq!((c.runs, c.controllers[0].bracketed), (4, 4));
    assert_eq!(c.controllers[0].direction, Direction::SmallestNeeded);
    let table = std::fs::read_to_string(tmp.path().join("margins.csv")).unwrap();
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let mut peaks = Vec::new();
    for (i, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f[col("run")], i.to_string());
        assert_eq!(f[col("seed")], run_seed(11, i as u64).to_string());
        let cfg = spec
            .config_for_run("corrected", Some(i as u64), 100.0)
            .unwrap();
        let mut peak = PeakRate(0.0);
        assert!(run(&cfg, &mut [&mut peak]).unwrap().status.is_ok());
        let ok: f64 = f[col("survived")].parse().unwrap();
        let bad: f64 = f[col("failed")].parse().unwrap();
        assert!(
            bad < peak.0 && peak.0 <= ok && ok - bad <= 1e-3,
            "run {i}: [{bad}, {ok}] must hold {}",
            peak.0
        );
        peaks.push(peak.0);
    }
    assert_eq!(peaks.len(), 4);
    // The draws matter: the runs' margins are not one margin four times.
    let spread = peaks.iter().cloned().fold(f64::MIN, f64::max)
        - peaks.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 0.1, "peaks {peaks:?}");
    // margin.csv: a first column `run`, every flight of every run.
    let flights = std::fs::read_to_string(tmp.path().join("margin.csv")).unwrap();
    assert_eq!(flights.lines().next().unwrap(), format!("run,{CSV_HEADER}"));
}

#[test]
fn a_campaign_draws_what_the_sweep_of_the_same_seed_draws() {
    // Run i's values are the sweep's run i's (same seed, same [[param]]), so a margin
    // campaign pairs run by run with a sweep of its base (common random numbers).
    let spec = MarginSpec::from_toml(&rate_campaign(5), "<test>").unwrap();
    let sweep = SweepSpec::from_toml(
        "base = \"S1\"\nruns = 5\nseed = 11\n\
         [[param]]\nkey = \"disturbances.recoil[0].severity\"\ndist = { kind = \"uniform\", lo = 0.2, hi = 1.5 }\n\
         [[param]]\nkey = \"disturbances.recoil[0].t0\"\ndist = { kind = \"uniform\", lo = 0.3, hi = 0.6 }\n",
        "<test>",
    )
    .unwrap();
    for i in 0..5 {
        assert_eq!(spec.sample(i), sweep.sample(i));
        let (m, w) = (
            spec.config_for_run("corrected", Some(i), 100.0).unwrap(),
            sweep.config(i).unwrap(),
        );
        assert_eq!(
            (m.seed, m.disturbances.recoil),
            (w.seed, w.disturbances.recoil)
        );
    }
}

/// A small campaign of recoil margins: 3 runs with random firing times, two controllers.
fn recoil_campaign() -> MarginSpec {
    let text = short_s1(
        "key = \"disturbances.recoil[0].severity\"\nlo = 0.0\nhi = 128.0\ntol = 8.0\n\
         controllers = [\"corrected\", \"pid\"]\ncriterion = \"completed\"\nruns = 3\nseed = 5\n\
         [[param]]\nkey = \"disturbances.recoil[0].t0\"\ndist = { kind = \"uniform\", lo = 0.3, hi = 0.6 }\n",
    );
    MarginSpec::from_toml(&text, "<test>").unwrap()
}

#[test]
fn a_campaign_is_the_same_on_one_thread_and_two() {
    let spec = recoil_campaign();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let sa = run_margin(&spec, a.path(), Some(1), &|| {}).unwrap();
    let sb = run_margin(&spec, b.path(), Some(2), &|| {}).unwrap();
    for f in ["margin.csv", "margins.csv"] {
        let read = |d: &tempfile::TempDir| std::fs::read(d.path().join(f)).unwrap();
        assert_eq!(read(&a), read(&b), "{f}");
    }
    assert_eq!(sa.campaign, sb.campaign);
    // The progress bar's bound holds every flight of the campaign.
    let flights = std::fs::read_to_string(a.path().join("margin.csv"))
        .unwrap()
        .lines()
        .count() as u64
        - 1;
    assert!(flights <= spec.max_evaluations(), "{flights}");
}

#[test]
fn scale_multiplies_each_controllers_own_value() {
    // `practical` flies a nominal prior scaled by 0.95 where `corrected` flies 1.0 (spec
    // §6.1): at a factor of 1 each controller must fly its own unmodified configuration,
    // not the base scenario's value.
    let text =
        "base = \"S1\"\nkey = \"controller.prior_scale\"\nmode = \"scale\"\nlo = 0.5\nhi = 2.0\n\
                controllers = [\"corrected\", \"practical\"]\n";
    let spec = MarginSpec::from_toml(text, "<test>").unwrap();
    for (label, preset) in [
        ("corrected", pmabc_core::control::Preset::Corrected),
        ("practical", pmabc_core::control::Preset::Practical),
    ] {
        let mut own = builtin("S1").unwrap().scenario();
        own.controller.preset = Some(preset);
        let mut want = own.resolve().unwrap();
        let got = spec.config_for(label, 1.0).unwrap();
        want.name = got.name.clone();
        assert_eq!(got, want, "{label}");
    }
}

#[test]
fn bad_campaigns_are_refused_naming_the_field() {
    let head = "base = \"S1\"\nkey = \"disturbances.recoil[0].severity\"\nlo = 0.0\nhi = 1.0\n";
    let param = |key: &str| {
        format!("[[param]]\nkey = \"{key}\"\ndist = {{ kind = \"uniform\", lo = 0.5, hi = 1.0 }}\n")
    };
    let cases = [
        (param("disturbances.recoil[0].t0"), "need runs >= 1"),
        (
            format!("runs = 2\n{}", param("disturbances.recoil[0].severity")),
            "the searched key cannot also be sampled",
        ),
        (
            "runs = 2\ncontrollers = [\"abc\"]\n[[param]]\nkey = \"controller.preset\"\ndist = { kind = \"choice\", values = [\"abc\", \"corrected\"] }\n".to_string(),
            "param[0] (key = \"controller.preset\")",
        ),
        (
            format!("runs = 2\n{}", param("disturbances.recoil[0].nope")),
            "in run 0",
        ),
        (
            "controllers = [\"pmabc\", \"corrected\"]\n".to_string(),
            "flies the same controller as \"pmabc\"",
        ),
    ];
    for (body, expect) in cases {
        let e = MarginSpec::from_toml(&format!("{head}{body}"), "m.toml")
            .err()
            .unwrap_or_else(|| panic!("accepted: {body}"))
            .to_string();
        assert!(e.contains(expect), "{body:?}: {e}");
    }
}

#[test]
fn a_campaign_computed_in_chunks_is_written_as_the_local_one() {
    // As Ray workers do: runs computed in separate calls, in another order, then written.
    let spec = recoil_campaign();
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    run_margin(&spec, a.path(), None, &|| {}).unwrap();
    let mut runs = spec.campaign_runs(&[2], &|| {});
    runs.extend(spec.campaign_runs(&[1, 0], &|| {}));
    let sb = write_campaign(&spec, b.path(), &runs, 1.0).unwrap();
    for f in ["margin.csv", "margins.csv"] {
        let read = |d: &tempfile::TempDir| std::fs::read(d.path().join(f)).unwrap();
        assert_eq!(read(&a), read(&b), "{f}");
    }
    assert_eq!(sb.wall_s, 1.0);
    // A run missing, or given twice, writes nothing.
    let c = tempfile::tempdir().unwrap();
    for wrong in [
        &runs[..2],
        &[runs[0].clone(), runs[0].clone(), runs[1].clone()][..],
    ] {
        let e = write_campaign(&spec, c.path(), wrong, 0.0).unwrap_err();
        assert!(e.to_string().contains("once each"), "{e}");
        assert!(!c.path().join("margin.csv").exists());
    }
}

#[test]
fn a_resumed_campaign_flies_only_the_runs_its_record_lacks() {
    use pmabc_sim::margin::{run_margin_with, MarginOptions, CAMPAIGN_RUNS_FILE};
    use std::sync::atomic::{AtomicU64, Ordering};
    let spec = recoil_campaign();
    let full = tempfile::tempdir().unwrap();
    run_margin(&spec, full.path(), None, &|| {}).unwrap();
    let read = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
    let record = String::from_utf8(read(full.path(), CAMPAIGN_RUNS_FILE)).unwrap();
    let lines: Vec<&str> = record.lines().collect();
    assert_eq!(lines.len(), 4, "a fingerprint line and 3 runs");
    let flights = |d: &Path| {
        String::from_utf8(read(d, "margin.csv"))
            .unwrap()
            .lines()
            .count() as u64
            - 1
    };
    let resume = MarginOptions {
        jobs: None,
        resume: true,
    };
    // A record cut by a kill in the middle of run 2's line: runs 0 and 1 are kept, the cut
    // line is dropped and run 2 flown again, with exactly its own flights.
    let part = tempfile::tempdir().unwrap();
    let cut = format!(
        "{}\n{}\n{}\n{}",
        lines[0],
        lines[1],
        lines[2],
        &lines[3][..lines[3].len() / 2]
    );
    std::fs::write(part.path().join(CAMPAIGN_RUNS_FILE), cut).unwrap();
    let n = AtomicU64::new(0);
    run_margin_with(&spec, part.path(), &resume, &|| {
        n.fetch_add(1, Ordering::Relaxed);
    })
    .unwrap();
    for f in ["margin.csv", "margins.csv", CAMPAIGN_RUNS_FILE] {
        assert_eq!(read(part.path(), f), read(full.path(), f), "{f}");
    }
    let run2 = String::from_utf8(read(full.path(), "margin.csv"))
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("2,"))
        .count() as u64;
    assert_eq!(n.load(Ordering::Relaxed), run2);
    // A complete record resumed flies nothing and writes the same files.
    let n = AtomicU64::new(0);
    run_margin_with(&spec, part.path(), &resume, &|| {
        n.fetch_add(1, Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(n.load(Ordering::Relaxed), 0);
    assert_eq!(flights(part.path()), flights(full.path()));
    // Another campaign's record is refused, and nothing is touched.
    let mut other = spec.file.clone();
    other.seed += 1;
    let other = MarginSpec::new(other, spec.base.clone(), "<test>").unwrap();
    let before = read(part.path(), "margins.csv");
    let e = run_margin_with(&other, part.path(), &resume, &|| {}).unwrap_err();
    assert!(e.to_string().contains("another campaign"), "{e}");
    assert_eq!(read(part.path(), "margins.csv"), before);
    // Raising `runs` extends the campaign: only the new run is flown.
    let mut more = spec.file.clone();
    more.runs = 4;
    let more = MarginSpec::new(more, spec.base.clone(), "<test>").unwrap();
    let n = AtomicU64::new(0);
    run_margin_with(&more, part.path(), &resume, &|| {
        n.fetch_add(1, Ordering::Relaxed);
    })
    .unwrap();
    let run3 = String::from_utf8(read(part.path(), "margin.csv"))
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("3,"))
        .count() as u64;
    assert!(run3 > 0);
    assert_eq!(n.load(Ordering::Relaxed), run3);
}
