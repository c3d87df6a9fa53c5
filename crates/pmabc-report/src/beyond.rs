//! Beyond the paper: the figures and the report section of the comparison of PMABC
//! (`practical`), the paper's ABC, a PX4-style cascaded PID and SE(3) geometric control on
//! the realism scenarios (S5: wind, sensor noise and motor lag on a circle; S6: a
//! figure-eight with a payload picked up and dropped and one rotor at 80 % efficiency).
//!
//! The numbers come from [`pmabc_sim::compare`]; this module only draws and writes them.

use crate::figures::{ABC_COLOR, EXTRA_COLORS, PMABC_COLOR, SIZE};
use crate::plot::{save, Dash, Figure, Line, Panel, Row, Saved};
use plotters::prelude::{RGBColor, BLACK};
use pmabc_sim::compare::{ComparisonRow, ComparisonTable, Contender};
use std::path::Path;

/// The colour of a contender: PMABC and ABC as in the paper's figures, PID green, SE(3)
/// purple.
pub fn color(c: Contender) -> RGBColor {
    match c {
        Contender::PmabcPractical => PMABC_COLOR,
        Contender::PmabcAbc => ABC_COLOR,
        Contender::Pid => EXTRA_COLORS[0],
        Contender::Se3 => EXTRA_COLORS[1],
    }
}

/// File stem of a scenario's figure (`beyond_s5`).
pub fn figure_name(scenario: &str) -> String {
    format!("beyond_{}", scenario.to_lowercase())
}

/// The scenarios of a table, in first-appearance order.
fn scenarios(t: &ComparisonTable) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for r in &t.rows {
        if !v.contains(&r.scenario) {
            v.push(r.scenario.clone());
        }
    }
    v
}

/// The run of `who` on `scenario` with the lowest seed (the one drawn).
fn first_run<'a>(
    t: &'a ComparisonTable,
    scenario: &str,
    who: Contender,
) -> Option<&'a ComparisonRow> {
    t.rows
        .iter()
        .filter(|r| r.scenario == scenario && r.contender == who)
        .min_by_key(|r| r.seed)
}

/// One figure per scenario: the position error of every controller over time (top), the
/// horizontal path against the reference and the altitude (bottom), for the lowest seed.
pub fn write_figures(t: &ComparisonTable, dir: &Path) -> Result<Vec<Saved>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut out = Vec::new();
    for sc in scenarios(t) {
        let runs: Vec<&ComparisonRow> = Contender::ALL
            .iter()
            .filter_map(|&c| first_run(t, &sc, c))
            .collect();
        let Some(reference) = runs.iter().max_by_key(|r| r.trace.len()) else {
            continue;
        };
        let t_end = reference.trace.last().map_or(1.0, |p| p.t).max(1e-3);
        let col = |r: &ComparisonRow, f: fn(&pmabc_sim::compare::TracePoint) -> f64| -> Vec<f64> {
            r.trace.iter().map(f).collect()
        };
        let mut err = Panel::new(
            "Position error ‖p − p_d‖",
            (0.0, t_end),
            "time t (s)",
            "error (m)",
        )
        .legend(None);
        // The path panel's x window spans every drawn x (the y range is automatic).
        let xs_all: Vec<f64> = runs
            .iter()
            .flat_map(|r| r.trace.iter().flat_map(|p| [p.pos[0], p.pos_ref[0]]))
            .collect();
        let lo = xs_all.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = xs_all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (x0, x1) = if lo.is_finite() && hi > lo {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        } else {
            (-1.0, 1.0)
        };
        let mut path = Panel::new("Horizontal path", (x0, x1), "x (m)", "y (m)").legend(None);
        let mut alt = Panel::new("Altitude", (0.0, t_end), "time t (s)", "z (m)").legend(None);
        path = path.line(
            Line::new(
                "reference",
                col(reference, |p| p.pos_ref[0]),
                col(reference, |p| p.pos_ref[1]),
                BLACK,
            )
            .dashed(),
        );
        alt = alt.line(
            Line::new(
                "reference",
                col(reference, |p| p.t),
                col(reference, |p| p.pos_ref[2]),
                BLACK,
            )
            .dashed(),
        );
        for r in &runs {
            let c = color(r.contender);
            let label = r.contender.label();
            err = err.line(Line::new(label, col(r, |p| p.t), col(r, |p| p.err), c));
            path =
                path.line(Line::new(label, col(r, |p| p.pos[0]), col(r, |p| p.pos[1]), c).width(1));
            alt = alt.line(Line::new(label, col(r, |p| p.t), col(r, |p| p.pos[2]), c).width(1));
        }
        let fig = Figure {
            name: figure_name(&sc),
            title: format!(
                "{sc}: PMABC (practical), ABC, PID and SE(3), seed {}",
                reference.seed
            ),
            size: (SIZE.0, 800),
            rows: vec![
                Row {
                    weight: 1.0,
                    panels: vec![err],
                },
                Row {
                    weight: 1.3,
                    panels: vec![path, alt],
                },
            ],
            caption: {
                let ended: Vec<String> = runs
                    .iter()
                    .filter(|r| !r.status.is_ok())
                    .map(|r| format!("{}: {}", r.contender.label(), r.status.kind()))
                    .collect();
                format!(
                    "The same flight for every controller (the lowest seed of the Monte Carlo table). A curve that stops early is a run that ended ({}).",
                    if ended.is_empty() { "none here".to_owned() } else { ended.join(", ") }
                )
            },
            legend: runs
                .iter()
                .map(|r| {
                    (
                        r.contender.label().to_string(),
                        color(r.contender),
                        Dash::Solid,
                    )
                })
                .chain(std::iter::once((
                    "reference".to_string(),
                    BLACK,
                    Dash::Dashed,
                )))
                .collect(),
        };
        out.push(save(&fig, dir)?);
    }
    Ok(out)
}

/// The report section: what was compared, the Monte Carlo table, and the figures.
pub fn markdown(t: &ComparisonTable, figures: &[Saved], seeds: u64) -> String {
    let s5_row = match seeds {
        0 | 1 => "seed 0".to_string(),
        n => format!("the mean over seeds 0-{}", n - 1),
    };
    let mut s = String::from(
        "\n## Beyond the paper: realistic flight against the controllers users fly\n\n",
    );
    s.push_str(&format!(
        "PMABC under the flyable `practical` preset (no oracle, dirty-derivative accelerations), the paper's ABC baseline, a PX4-style cascaded PID and SE(3) geometric tracking (Lee, Leok & McClamroch 2010) fly the same scenarios, S5 over {seeds} seed(s) of its wind and sensor noise (S6 is deterministic: one run). S5: a 1 m circle in mean wind with Dryden turbulence and a gust, noisy sensors and first-order motor lag. S6: a figure-eight with a 1 kg payload picked up and dropped and rotor 4 at 80 % efficiency. Success: the run completes and the position error stays below 1 m. An S6 row is one command: `pmabc run S6 --controller pid --out out/S6-pid` (or `--controller se3`, or `--preset abc`; without either it flies `pmabc/practical`). An S5 row is {s5_row}: `pmabc run S5 …` flies seed 0; for seed k, set `seed = k` in the file `pmabc scenario print S5 > s5.toml` writes and run `pmabc run s5.toml --controller pid`. Beside a failure, \"at dt/4\" gives what flying the run again at a quarter of its step showed (docs/scenarios.md, \"Was it the step?\"): `converged`, the stop is the closed loop's; `step_size`, the step caused it; `not_comparable`, S5's sensors draw their noise per step, so another step is another flight.\n\n"
    ));
    s.push_str(&t.summary_markdown());
    s.push('\n');
    for f in figures {
        let file = f
            .png
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        s.push_str(&format!("![{}]({})\n\n", f.title, file));
    }
    s
}
