//! Figures 3-11 of the paper from a [`Study`]: PMABC (the gated preset, `corrected` by
//! default) beside ABC on scenario S1, as the paper compares them, with zoom panels where the
//! action is (recoil at 0.4 s, payload pick-up at 2 s and drop at 5 s) and the true values
//! drawn beside the estimates. Each function writes `NAME.png` and `NAME.svg` into a directory.
//!
//! All data come from the traces the study logged (every 1 ms); peaks quoted in captions come
//! from the same traces, the claims' numbers from [`pmabc_sim::claims`].

use crate::plot::{save, Dash, Figure, Line, Panel, Row, Saved, YRange};
use plotters::prelude::{RGBColor, SeriesLabelPosition as Pos, BLACK};
use pmabc_sim::log::Trace;
use pmabc_sim::metrics::{MassEvent, RunMetrics};
use pmabc_sim::study::Study;
use std::path::Path;

/// PMABC's colour.
pub const PMABC_COLOR: RGBColor = RGBColor(0, 92, 200);
/// ABC's colour.
pub const ABC_COLOR: RGBColor = RGBColor(222, 60, 30);
/// Colours of the extra presets (faithful, practical, other).
pub const EXTRA_COLORS: [RGBColor; 3] = [
    RGBColor(0, 150, 70),
    RGBColor(140, 60, 180),
    RGBColor(150, 110, 0),
];
const TRUTH: RGBColor = BLACK;

/// Size of the figures \[px\] (1000×600 keeps the README's PNGs small).
pub const SIZE: (u32, u32) = (1000, 600);

/// The figure stems, in the paper's order.
pub const NAMES: [&str; 9] = [
    "fig03_altitude",
    "fig04_mass_estimate",
    "fig05_roll_parameters",
    "fig06_pitch_parameters",
    "fig07_yaw_parameters",
    "fig08_disturbance_estimate",
    "fig09_roll_tracking",
    "fig10_pitch_tracking",
    "fig11_yaw_tracking",
];

/// The S1 event times shown as markers: recoil, payload pick-up, drop \[s\] (spec §4.1), read
/// from the built-in S1 scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct Events {
    /// Recoil pulse start times \[s\].
    pub recoil: Vec<f64>,
    /// Payload events (time \[s\], new payload mass \[kg\]).
    pub payload: Vec<(f64, f64)>,
    /// Recoil pulse widths \[s\].
    pub recoil_width: Vec<f64>,
    /// End of the run \[s\].
    pub t_end: f64,
}

impl Events {
    /// The events of the built-in S1 scenario.
    pub fn s1() -> Result<Self, String> {
        let b = pmabc_sim::scenario::builtin("S1").ok_or("no built-in S1")?;
        let cfg = b.scenario().resolve().map_err(|e| e.to_string())?;
        let d = &cfg.disturbances;
        Ok(Self {
            recoil: d.recoil.iter().map(|r| r.t0).collect(),
            recoil_width: d.recoil.iter().map(|r| r.width).collect(),
            payload: d.payload.iter().map(|p| (p.t, p.mass)).collect(),
            t_end: cfg.duration,
        })
    }

    fn markers(&self) -> Vec<(f64, &'static str)> {
        let mut v: Vec<(f64, &'static str)> = self.recoil.iter().map(|&t| (t, "recoil")).collect();
        let mut prev = 0.0;
        for &(t, m) in &self.payload {
            v.push((t, if m > prev { "pick-up" } else { "drop" }));
            prev = m;
        }
        v
    }

    fn first_recoil(&self) -> f64 {
        self.recoil.first().copied().unwrap_or(0.4)
    }
}

/// What the figures compare: the PMABC preset's and ABC's S1 traces.
pub struct Source<'a> {
    /// PMABC preset name (e.g. `corrected`).
    pub preset: &'a str,
    pm: &'a Trace,
    abc: &'a Trace,
    pmm: &'a RunMetrics,
    abm: &'a RunMetrics,
    ev: Events,
}

impl<'a> Source<'a> {
    /// The S1 traces of `preset` and `abc` in the study.
    pub fn new(study: &'a Study, preset: &'a str) -> Result<Self, String> {
        Ok(Self {
            preset,
            pm: trace(study, &format!("S1/{preset}"))?,
            abc: trace(study, "S1/abc")?,
            pmm: metrics(study, &format!("S1/{preset}"))?,
            abm: metrics(study, "S1/abc")?,
            ev: Events::s1()?,
        })
    }

    fn pm_label(&self) -> String {
        format!("PMABC ({})", self.preset)
    }

    /// The figure legend: ABC, PMABC, and the dashed true value / reference.
    fn legend(&self, truth: &str) -> Vec<(String, RGBColor, Dash)> {
        vec![
            (self.pm_label(), PMABC_COLOR, Dash::Solid),
            ("ABC".into(), ABC_COLOR, Dash::Solid),
            (truth.into(), TRUTH, Dash::Dashed),
        ]
    }

    fn x_full(&self) -> (f64, f64) {
        (0.0, self.ev.t_end)
    }
}

fn trace<'a>(study: &'a Study, key: &str) -> Result<&'a Trace, String> {
    let r = study
        .runs
        .get(key)
        .ok_or_else(|| format!("the study has no run {key}"))?;
    r.trace
        .as_ref()
        .filter(|t| !t.rows.is_empty())
        .ok_or_else(|| format!("run {key} has no trace"))
}

fn metrics<'a>(study: &'a Study, key: &str) -> Result<&'a RunMetrics, String> {
    study
        .runs
        .get(key)
        .map(|r| &r.outcome.metrics)
        .ok_or_else(|| format!("the study has no run {key}"))
}

fn fmt_t90(e: &MassEvent) -> String {
    e.t90.map_or("never".into(), |t| format!("{t:.3} s"))
}

fn col(tr: &Trace, name: &str) -> Vec<f64> {
    tr.column(name)
}

fn scaled(tr: &Trace, name: &str, k: f64) -> Vec<f64> {
    tr.column(name).into_iter().map(|v| v * k).collect()
}

const T_LABEL: &str = "time t (s)";

fn windows_after(ev: &Events, before: f64, after: f64) -> Vec<(f64, f64, f64)> {
    ev.payload
        .iter()
        .map(|&(t, m)| (t - before, t + after, m))
        .collect()
}

/// Fig. 3: altitude z and z_d, both controllers, with zooms at the payload events.
pub fn fig03_altitude(src: &Source, dir: &Path) -> Result<Saved, String> {
    let (pm, abc) = (src.pm, src.abc);
    let t = col(pm, "t");
    let ta = col(abc, "t");
    let full = Panel::new(
        "Altitude over the whole run",
        src.x_full(),
        T_LABEL,
        "z (m)",
    )
    .line(Line::new("ABC", ta.clone(), col(abc, "z"), ABC_COLOR))
    .line(Line::new(
        src.pm_label(),
        t.clone(),
        col(pm, "z"),
        PMABC_COLOR,
    ))
    .line(Line::new("reference z_d", t.clone(), col(pm, "z_ref"), TRUTH).dashed())
    .events(&src.ev.markers())
    .legend(None);
    let mut zooms = Vec::new();
    let mut devs = Vec::new();
    for (i, (a, b, m)) in windows_after(&src.ev, 0.1, 1.0).into_iter().enumerate() {
        let what = if m > 0.0 { "pick-up" } else { "drop" };
        let dev = |r: &RunMetrics| r.mass_events.get(i).map_or(f64::NAN, |e| e.max_abs_ez);
        devs.push(format!(
            "{what}: {:.3} m (PMABC) vs {:.3} m (ABC)",
            dev(src.pmm),
            dev(src.abm)
        ));
        zooms.push(
            Panel::new(
                format!("Zoom: payload {what} at t = {:.0} s", a + 0.1),
                (a, b),
                T_LABEL,
                "z (m)",
            )
            .line(Line::new("ABC", ta.clone(), col(abc, "z"), ABC_COLOR))
            .line(Line::new(
                src.pm_label(),
                t.clone(),
                col(pm, "z"),
                PMABC_COLOR,
            ))
            .line(Line::new("z_d", t.clone(), col(pm, "z_ref"), TRUTH).dashed())
            .events(&src.ev.markers())
            .legend(None),
        );
    }
    let fig = Figure {
        name: "fig03_altitude".into(),
        title: "Fig. 3 — Altitude tracking, S1: PMABC vs ABC".into(),
        size: SIZE,
        rows: vec![
            Row {
                weight: 1.0,
                panels: vec![full],
            },
            Row {
                weight: 1.0,
                panels: zooms,
            },
        ],
        legend: src.legend("reference z_d"),
        caption: format!(
            "1 kg payload picked up at 2 s and dropped at 5 s. Largest altitude deviation in the second after each event (claim M6): {}.",
            devs.join("; ")
        ),
    };
    save(&fig, dir)
}

/// Fig. 4: mass estimate β̂_z2 of both controllers against the true payload.
pub fn fig04_mass_estimate(src: &Source, dir: &Path) -> Result<Saved, String> {
    let (pm, abc) = (src.pm, src.abc);
    let t = col(pm, "t");
    let ta = col(abc, "t");
    let est = |tr: &Trace| col(tr, "beta_z2_hat");
    let mk = |title: String, x: (f64, f64), legend| {
        Panel::new(title, x, T_LABEL, "β_z2 estimate (kg)")
            .line(Line::new("ABC", ta.clone(), est(abc), ABC_COLOR))
            .line(Line::new(src.pm_label(), t.clone(), est(pm), PMABC_COLOR))
            .line(Line::new("true payload m_p", t.clone(), col(pm, "m_p"), TRUTH).dashed())
            .line(
                Line::new(
                    "true β_z2 = m_p/Δ_z",
                    t.clone(),
                    col(pm, "beta_z2"),
                    RGBColor(110, 110, 110),
                )
                .width(1),
            )
            .events(&src.ev.markers())
            .legend(legend)
    };
    let full = mk(
        "Mass estimate over the whole run".into(),
        src.x_full(),
        None,
    );
    let zooms = windows_after(&src.ev, 0.05, 0.7)
        .into_iter()
        .map(|(a, b, m)| {
            let what = if m > 0.0 { "pick-up" } else { "drop" };
            mk(
                format!("Zoom: payload {what} at t = {:.0} s", a + 0.05),
                (a, b),
                None,
            )
        })
        .collect();
    let t90 = |r: &RunMetrics| {
        r.mass_events
            .iter()
            .map(fmt_t90)
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let overshoot = |r: &RunMetrics| {
        r.mass_events
            .iter()
            .filter(|e| e.to > e.from)
            .map(|e| e.overshoot)
            .fold(0.0, f64::max)
            * 100.0
    };
    let mut legend = src.legend("true payload m_p");
    legend.push((
        "true β_z2 = m_p/Δ_z".into(),
        RGBColor(110, 110, 110),
        Dash::Solid,
    ));
    let fig = Figure {
        name: "fig04_mass_estimate".into(),
        title: "Fig. 4 — Payload mass estimate, S1: PMABC vs ABC".into(),
        size: SIZE,
        rows: vec![
            Row {
                weight: 1.0,
                panels: vec![full],
            },
            Row {
                weight: 1.0,
                panels: zooms,
            },
        ],
        legend,
        caption: format!(
            "The estimate is the estimator state of β_z2 (≈ m_p/Δ_z, Δ_z = cos θ cos φ), on which claim M5 is measured. t90 after pick-up / drop: {} (PMABC) vs {} (ABC); overshoot after the pick-up {:.1} % vs {:.1} %.",
            t90(src.pmm),
            t90(src.abm),
            overshoot(src.pmm),
            overshoot(src.abm)
        ),
    };
    save(&fig, dir)
}

/// One attitude parameter: column stem, symbol, physical meaning.
struct Param {
    /// Index among the 8 attitude parameters (M3's order: φ1..3, θ1..3, ψ1..2).
    idx: usize,
    col: &'static str,
    symbol: &'static str,
    meaning: &'static str,
}

const ROLL: [Param; 3] = [
    Param {
        idx: 0,
        col: "beta_phi1",
        symbol: "β_φ1",
        meaning: "I_x",
    },
    Param {
        idx: 1,
        col: "beta_phi2",
        symbol: "β_φ2",
        meaning: "I_y − I_z",
    },
    Param {
        idx: 2,
        col: "beta_phi3",
        symbol: "β_φ3",
        meaning: "I_m",
    },
];
const PITCH: [Param; 3] = [
    Param {
        idx: 3,
        col: "beta_theta1",
        symbol: "β_θ1",
        meaning: "I_y",
    },
    Param {
        idx: 4,
        col: "beta_theta2",
        symbol: "β_θ2",
        meaning: "I_z − I_x",
    },
    Param {
        idx: 5,
        col: "beta_theta3",
        symbol: "β_θ3",
        meaning: "I_m",
    },
];
const YAW: [Param; 2] = [
    Param {
        idx: 6,
        col: "beta_psi1",
        symbol: "β_ψ1",
        meaning: "I_z",
    },
    Param {
        idx: 7,
        col: "beta_psi2",
        symbol: "β_ψ2",
        meaning: "I_x − I_y",
    },
];

/// Parameters are plotted in 10⁻³ kg·m².
const PARAM_SCALE: f64 = 1e3;
const PARAM_UNIT: &str = "(10⁻³ kg·m²)";
/// Zoom window on the initial convergence \[s\] (claim M3 is measured at its end, 0.1 s).
const CONVERGENCE_ZOOM: f64 = 0.1;

fn parameter_figure(
    src: &Source,
    dir: &Path,
    name: &str,
    fig_no: u32,
    axis: &str,
    params: &[Param],
) -> Result<Saved, String> {
    let (pm, abc) = (src.pm, src.abc);
    let t = col(pm, "t");
    let ta = col(abc, "t");
    let mut rows = Vec::new();
    let mut bursts = Vec::new();
    // The channel's β-norm, a floor for the y range of a zero-valued parameter.
    let norm = params
        .iter()
        .map(|q| {
            let v = pm.column(q.col).last().copied().unwrap_or(0.0) * PARAM_SCALE;
            v * v
        })
        .sum::<f64>()
        .sqrt();
    for p in params {
        let hat = format!("{}_hat", p.col);
        let e_pm = scaled(pm, &hat, PARAM_SCALE);
        let e_abc = scaled(abc, &hat, PARAM_SCALE);
        let truth = scaled(pm, p.col, PARAM_SCALE);
        // PMABC's scale: PMABC and the truth (ABC's recoil burst is clipped).
        let (lo, hi) = e_pm
            .iter()
            .chain(&truth)
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let (y0, y1) = crate::plot::auto_range(lo.min(-0.05 * norm), hi.max(0.05 * norm));
        let abc_peak = e_abc.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tr_abs = truth.last().copied().unwrap_or(0.0).abs();
        let ratio = if tr_abs > 0.0 {
            format!(" = {:.0}× the truth", abc_peak / tr_abs)
        } else {
            String::new()
        };
        bursts.push(format!(
            "{} {:.3} kg·m²{ratio}",
            p.symbol,
            abc_peak / PARAM_SCALE
        ));
        let y_label = format!("{} {PARAM_UNIT}", p.symbol);
        let lines = |abc_fit: bool| {
            let a = Line::new("ABC", ta.clone(), e_abc.clone(), ABC_COLOR);
            vec![
                if abc_fit { a } else { a.no_fit() },
                Line::new(src.pm_label(), t.clone(), e_pm.clone(), PMABC_COLOR),
                Line::new(
                    format!("true {} = {}", p.symbol, p.meaning),
                    t.clone(),
                    truth.clone(),
                    TRUTH,
                )
                .dashed(),
            ]
        };
        let with = |mut panel: Panel, abc_fit: bool| {
            panel.lines = lines(abc_fit);
            panel
        };
        rows.push(Row {
            weight: 1.0,
            panels: vec![
                with(
                    Panel::new(
                        format!("{}: first {CONVERGENCE_ZOOM} s", p.symbol),
                        (0.0, CONVERGENCE_ZOOM),
                        T_LABEL,
                        &y_label,
                    )
                    .y(YRange::Fixed(y0, y1))
                    .legend(None),
                    false,
                ),
                with(
                    Panel::new(
                        format!("{} = {}: whole run", p.symbol, p.meaning),
                        src.x_full(),
                        T_LABEL,
                        &y_label,
                    )
                    .y(YRange::Fixed(y0, y1))
                    .legend(None),
                    false,
                )
                .events(&src.ev.markers()),
                with(
                    Panel::new(
                        format!("{}: whole run, ABC's scale", p.symbol),
                        src.x_full(),
                        T_LABEL,
                        &y_label,
                    )
                    .legend(None),
                    true,
                )
                .events(&src.ev.markers()),
            ],
        });
    }
    let ok = |r: &RunMetrics| {
        params
            .iter()
            .filter(|p| r.params_converged_each.get(p.idx).copied().unwrap_or(false))
            .count()
    };
    let caption = format!(
        "Estimates of the {axis} parameters (solid) and their true values (dashed). Left: the first {CONVERGENCE_ZOOM} s; at 0.1 s {} of these {} are within 10 % for PMABC and {} for ABC (claim M3). Middle: the whole run on PMABC's scale, where ABC is clipped; right: the whole run on a scale that holds ABC, whose estimates burst at the recoil (0.4 s) and stay far off (largest |estimate|: {}).",
        ok(src.pmm),
        params.len(),
        ok(src.abm),
        bursts.join(", ")
    );
    let fig = Figure {
        name: name.into(),
        title: format!(
            "Fig. {fig_no} — {} parameter estimates, S1: PMABC vs ABC",
            capitalise(axis)
        ),
        size: (1200, 250 * params.len() as u32 + 170),
        rows,
        caption,
        legend: src.legend("true value"),
    };
    save(&fig, dir)
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// Fig. 5: roll parameters β̂_φ1..3.
pub fn fig05_roll_parameters(src: &Source, dir: &Path) -> Result<Saved, String> {
    parameter_figure(src, dir, "fig05_roll_parameters", 5, "roll", &ROLL)
}

/// Fig. 6: pitch parameters β̂_θ1..3.
pub fn fig06_pitch_parameters(src: &Source, dir: &Path) -> Result<Saved, String> {
    parameter_figure(src, dir, "fig06_pitch_parameters", 6, "pitch", &PITCH)
}

/// Fig. 7: yaw parameters β̂_ψ1..2.
pub fn fig07_yaw_parameters(src: &Source, dir: &Path) -> Result<Saved, String> {
    parameter_figure(src, dir, "fig07_yaw_parameters", 7, "yaw", &YAW)
}

/// Fig. 8: disturbance estimates ϱ̂ against ϱ for the three axes (PMABC).
pub fn fig08_disturbance_estimate(src: &Source, dir: &Path) -> Result<Saved, String> {
    let pm = src.pm;
    let t = col(pm, "t");
    let axes = [
        ("φ", "phi", "roll"),
        ("θ", "theta", "pitch"),
        ("ψ", "psi", "yaw"),
    ];
    let mut rows = Vec::new();
    for (sym, c, name) in axes {
        rows.push(Row {
            weight: 1.0,
            panels: vec![Panel::new(
                format!("{} axis", capitalise(name)),
                src.x_full(),
                T_LABEL,
                &format!("ϱ_{sym} (rad/s²)"),
            )
            .line(Line::new(
                format!("ϱ_{sym} estimate, {}", src.pm_label()),
                t.clone(),
                col(pm, &format!("rho_{c}_hat")),
                PMABC_COLOR,
            ))
            .line(
                Line::new(
                    format!("true ϱ_{sym} = sin(8πt/25)"),
                    t.clone(),
                    col(pm, &format!("rho_{c}")),
                    TRUTH,
                )
                .dashed(),
            )
            .events(&src.ev.markers())
            .legend(Some(Pos::LowerLeft))],
        });
    }
    let fig = Figure {
        name: "fig08_disturbance_estimate".into(),
        title: format!("Fig. 8 — Disturbance estimates, S1: {}", src.pm_label()),
        size: (SIZE.0, 800),
        legend: Vec::new(),
        rows,
        caption: format!(
            "Claim M9 (\"disturbances are traced\") does not hold with the Table 2 gains: RMS(estimate − ϱ_φ) on the second half of the run is {:.3} rad/s² (an estimate ≡ 0 would score 0.707). The estimator's time constant 2c₂/(γ_ϱ·I) is 66-1171 s, and the recoil leaves a lasting offset (see report.md).",
            src.pmm.rho_rms
        ),
    };
    save(&fig, dir)
}

fn tracking_figure(
    src: &Source,
    dir: &Path,
    name: &str,
    fig_no: u32,
    axis: (&str, &str, &str),
) -> Result<Saved, String> {
    let (sym, c, word) = axis;
    let (pm, abc) = (src.pm, src.abc);
    let t = col(pm, "t");
    let ta = col(abc, "t");
    let y_label = format!("{sym} (rad)");
    let ang = |tr: &Trace| col(tr, c);
    let reference = col(pm, &format!("{c}_ref"));
    let full = Panel::new(
        format!("{} angle over the whole run", capitalise(word)),
        src.x_full(),
        T_LABEL,
        &y_label,
    )
    .line(Line::new("ABC", ta.clone(), ang(abc), ABC_COLOR))
    .line(Line::new(src.pm_label(), t.clone(), ang(pm), PMABC_COLOR))
    .line(
        Line::new(
            format!("reference {sym}_d"),
            t.clone(),
            reference.clone(),
            TRUTH,
        )
        .dashed(),
    )
    .events(&src.ev.markers())
    .legend(None);
    let tr0 = src.ev.first_recoil();
    let width_ms = src.ev.recoil_width.first().copied().unwrap_or(0.0) * 1e3;
    // Roll and pitch take the recoil; yaw does not, so its left panel shows the signed error.
    let recoil_axis = c != "psi";
    let left = if recoil_axis {
        Panel::new(
            format!("Zoom around the recoil at t = {tr0} s"),
            (tr0 - 0.05, tr0 + 0.5),
            T_LABEL,
            &y_label,
        )
        .line(Line::new("ABC", ta.clone(), ang(abc), ABC_COLOR))
        .line(Line::new(src.pm_label(), t.clone(), ang(pm), PMABC_COLOR))
        .line(Line::new(format!("{sym}_d"), t.clone(), reference, TRUTH).dashed())
    } else {
        let e = |tr: &Trace| scaled(tr, &format!("e_{c}"), 1e3);
        Panel::new(
            format!("Tracking error {sym} − {sym}_d"),
            src.x_full(),
            T_LABEL,
            &format!("e_{sym} (mrad)"),
        )
        .line(Line::new("ABC", ta.clone(), e(abc), ABC_COLOR).width(1))
        .line(Line::new(src.pm_label(), t.clone(), e(pm), PMABC_COLOR).width(1))
    }
    .events(&src.ev.markers())
    .legend(None);
    let lg = |tr: &Trace| -> Vec<f64> {
        col(tr, &format!("e_{c}"))
            .into_iter()
            .map(|e| e.abs().max(1e-9).log10())
            .collect()
    };
    let err = Panel::new(
        format!("Tracking error |{sym} − {sym}_d|, log scale"),
        src.x_full(),
        T_LABEL,
        &format!("|e_{sym}| (rad)"),
    )
    .line(Line::new("ABC", ta.clone(), lg(abc), ABC_COLOR).width(1))
    .line(Line::new(src.pm_label(), t.clone(), lg(pm), PMABC_COLOR).width(1))
    .y(YRange::Log10(-8, 0))
    .events(&src.ev.markers())
    .legend(None);
    let fig = Figure {
        name: name.into(),
        title: format!(
            "Fig. {fig_no} — {} tracking, S1: PMABC vs ABC",
            capitalise(word)
        ),
        size: SIZE,
        rows: vec![
            Row {
                weight: 1.0,
                panels: vec![full],
            },
            Row {
                weight: 1.0,
                panels: vec![left, err],
            },
        ],
        caption: {
            let ax = match c {
                "phi" => 0,
                "theta" => 1,
                _ => 2,
            };
            let rms = format!(
                "RMS error on the last 2 s (claim M2): {:.2e} rad (PMABC) vs {:.2e} rad (ABC)",
                src.pmm.rms_att[ax], src.abm.rms_att[ax]
            );
            if recoil_axis {
                let rec = |r: &RunMetrics| {
                    r.recoil_events.first().map_or("n/a".to_string(), |e| {
                        let peak = if ax == 0 { e.peak_phi } else { e.peak_theta };
                        let settle = e
                            .settle
                            .map_or("not back below 1e-3 rad within 1.6 s".to_string(), |s| {
                                format!("back below 1e-3 rad (roll and pitch) after {s:.2} s")
                            });
                        format!("peak {peak:.4} rad, {settle}")
                    })
                };
                format!(
                    "Bottom left: the recoil pulse ({width_ms:.0} ms at {tr0} s, on roll and pitch): {} (PMABC), {} (ABC) (claim M7). Bottom right: |e| on a log axis. {rms}.",
                    rec(src.pmm),
                    rec(src.abm)
                )
            } else {
                format!("The recoil acts on roll and pitch only; yaw sees it through the coupling terms. Bottom: the error, signed (left, mrad) and on a log axis (right). {rms}.")
            }
        },
        legend: src.legend(&format!("reference {sym}_d")),
    };
    save(&fig, dir)
}

/// Fig. 9: roll tracking.
pub fn fig09_roll_tracking(src: &Source, dir: &Path) -> Result<Saved, String> {
    tracking_figure(src, dir, "fig09_roll_tracking", 9, ("φ", "phi", "roll"))
}

/// Fig. 10: pitch tracking.
pub fn fig10_pitch_tracking(src: &Source, dir: &Path) -> Result<Saved, String> {
    tracking_figure(
        src,
        dir,
        "fig10_pitch_tracking",
        10,
        ("θ", "theta", "pitch"),
    )
}

/// Fig. 11: yaw tracking.
pub fn fig11_yaw_tracking(src: &Source, dir: &Path) -> Result<Saved, String> {
    tracking_figure(src, dir, "fig11_yaw_tracking", 11, ("ψ", "psi", "yaw"))
}

/// Every preset's S1 run at the payload events (altitude error and mass estimate): the
/// extra presets (faithful, practical) beside the gated one and ABC. `presets` are the
/// non-ABC presets in the study, the gated one first.
pub fn extra_presets_payload(study: &Study, presets: &[&str], dir: &Path) -> Result<Saved, String> {
    let ev = Events::s1()?;
    let mut lines: Vec<(String, &Trace, RGBColor)> = Vec::new();
    lines.push(("ABC".into(), trace(study, "S1/abc")?, ABC_COLOR));
    for (i, p) in presets.iter().enumerate() {
        let color = if i == 0 {
            PMABC_COLOR
        } else {
            EXTRA_COLORS[(i - 1) % EXTRA_COLORS.len()]
        };
        lines.push((
            format!("PMABC ({p})"),
            trace(study, &format!("S1/{p}"))?,
            color,
        ));
    }
    let mut rows = Vec::new();
    for (what, column, y_label) in [
        ("Altitude error", "e_z", "z − z_d (m)"),
        ("Mass estimate", "beta_z2_hat", "β_z2 estimate (kg)"),
    ] {
        let mut panels = Vec::new();
        for (a, b, m) in windows_after(&ev, 0.1, 1.0) {
            let ev_name = if m > 0.0 { "pick-up" } else { "drop" };
            let mut p = Panel::new(
                format!("{what}: payload {ev_name} at t = {:.0} s", a + 0.1),
                (a, b),
                T_LABEL,
                y_label,
            );
            for (label, tr, color) in &lines {
                p = p.line(Line::new(
                    label.clone(),
                    col(tr, "t"),
                    col(tr, column),
                    *color,
                ));
            }
            if column == "beta_z2_hat" {
                let tr = lines[1].1;
                p = p.line(
                    Line::new("true payload m_p", col(tr, "t"), col(tr, "m_p"), TRUTH).dashed(),
                );
            }
            panels.push(p.events(&ev.markers()).legend(None));
        }
        rows.push(Row {
            weight: 1.0,
            panels,
        });
    }
    let fig = Figure {
        name: "extra_presets_payload".into(),
        title: "Every preset at the payload events, S1".into(),
        size: (SIZE.0, 760),
        legend: lines
            .iter()
            .map(|(l, _, c)| (l.clone(), *c, Dash::Solid))
            .chain(std::iter::once(("true payload m_p".to_string(), TRUTH, Dash::Dashed)))
            .collect(),
        rows,
        caption: "faithful keeps the DI term as printed in (29)/(42): its mass estimate is slower than ABC's and its altitude deviation larger (claims M5/M6 fail for it); practical uses no oracle (composite mass law).".into(),
    };
    save(&fig, dir)
}

/// Write figures 3-11 for `preset` (and, when the study has more presets, the extra-preset
/// overlay) into `dir`. `presets` are the study's non-ABC presets, the gated one first.
pub fn write_all(study: &Study, presets: &[&str], dir: &Path) -> Result<Vec<Saved>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let gated = presets.first().copied().unwrap_or("corrected");
    let src = Source::new(study, gated)?;
    type F = fn(&Source, &Path) -> Result<Saved, String>;
    let figs: [F; 9] = [
        fig03_altitude,
        fig04_mass_estimate,
        fig05_roll_parameters,
        fig06_pitch_parameters,
        fig07_yaw_parameters,
        fig08_disturbance_estimate,
        fig09_roll_tracking,
        fig10_pitch_tracking,
        fig11_yaw_tracking,
    ];
    let mut out = Vec::new();
    for f in figs {
        out.push(f(&src, dir)?);
    }
    if presets.len() > 1 {
        out.push(extra_presets_payload(study, presets, dir)?);
    }
    Ok(out)
}
