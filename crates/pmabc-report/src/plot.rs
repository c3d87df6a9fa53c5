//! A small declarative layer over plotters: a [`Figure`] is a title, rows of [`Panel`]s and a
//! caption; each panel holds [`Line`]s. [`save`] renders it to `NAME.png` and `NAME.svg`.
//!
//! plotters does not clip lines to the plotting area, so every line is clipped here (in data
//! coordinates) before it is drawn; long series are min/max-decimated per pixel column so the
//! SVGs stay small without losing peaks.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// The embedded font (DejaVu Sans, see `assets/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The font family every text element uses.
pub const FAMILY: &str = "sans-serif";

/// Register the embedded font with plotters (idempotent).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font (checked by the crate's tests), so this cannot fail.
        let ok = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok();
        debug_assert!(ok, "embedded font rejected");
    });
}

/// Line style.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dash {
    /// Solid.
    Solid,
    /// Dashed (true values and references).
    Dashed,
}

/// One polyline.
#[derive(Clone, Debug)]
pub struct Line {
    /// Legend entry (None: not in the legend).
    pub label: Option<String>,
    /// Abscissae.
    pub xs: Vec<f64>,
    /// Ordinates.
    pub ys: Vec<f64>,
    /// Colour.
    pub color: RGBColor,
    /// Stroke width \[px\].
    pub width: u32,
    /// Solid or dashed.
    pub dash: Dash,
    /// Whether the line takes part in the automatic y range.
    pub fit: bool,
}

impl Line {
    /// A solid line that takes part in the y range.
    pub fn new(label: impl Into<String>, xs: Vec<f64>, ys: Vec<f64>, color: RGBColor) -> Self {
        Self {
            label: Some(label.into()),
            xs,
            ys,
            color,
            width: 2,
            dash: Dash::Solid,
            fit: true,
        }
    }

    /// Dashed.
    pub fn dashed(mut self) -> Self {
        self.dash = Dash::Dashed;
        self
    }

    /// Excluded from the automatic y range (it may be clipped).
    pub fn no_fit(mut self) -> Self {
        self.fit = false;
        self
    }

    /// Stroke width.
    pub fn width(mut self, w: u32) -> Self {
        self.width = w;
        self
    }
}

/// How the y range is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum YRange {
    /// From the lines with `fit` inside the x window, with a margin.
    Auto,
    /// Fixed.
    Fixed(f64, f64),
    /// log₁₀ axis: the lines hold log₁₀ values already; integer decades from lo to hi.
    Log10(i32, i32),
}

/// Where the legend goes.
pub type LegendPos = SeriesLabelPosition;

/// One plot.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Title above the plot.
    pub title: String,
    /// x-axis label (with unit).
    pub x_label: String,
    /// y-axis label (with unit).
    pub y_label: String,
    /// x window.
    pub x: (f64, f64),
    /// y range.
    pub y: YRange,
    /// Lines, drawn in order (later on top).
    pub lines: Vec<Line>,
    /// Vertical event markers (time, label).
    pub events: Vec<(f64, String)>,
    /// Legend position (None: no legend).
    pub legend: Option<LegendPos>,
}

impl Panel {
    /// A panel over the x window `x`.
    pub fn new(title: impl Into<String>, x: (f64, f64), x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x,
            y: YRange::Auto,
            lines: Vec::new(),
            events: Vec::new(),
            legend: Some(SeriesLabelPosition::UpperRight),
        }
    }

    /// Add a line.
    pub fn line(mut self, l: Line) -> Self {
        self.lines.push(l);
        self
    }

    /// Set the y range.
    pub fn y(mut self, y: YRange) -> Self {
        self.y = y;
        self
    }

    /// Set the legend position.
    pub fn legend(mut self, p: Option<LegendPos>) -> Self {
        self.legend = p;
        self
    }

    /// Add event markers that fall inside the x window.
    pub fn events(mut self, ev: &[(f64, &str)]) -> Self {
        for &(t, l) in ev {
            if t > self.x.0 && t < self.x.1 {
                self.events.push((t, l.to_string()));
            }
        }
        self
    }

    /// The y range actually used.
    pub fn y_range(&self) -> (f64, f64) {
        match self.y {
            YRange::Fixed(a, b) => (a, b),
            YRange::Log10(a, b) => (a as f64, b as f64),
            YRange::Auto => {
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for l in self.lines.iter().filter(|l| l.fit) {
                    for (&x, &y) in l.xs.iter().zip(&l.ys) {
                        if x >= self.x.0 && x <= self.x.1 && y.is_finite() {
                            lo = lo.min(y);
                            hi = hi.max(y);
                        }
                    }
                }
                auto_range(lo, hi)
            }
        }
    }
}

/// A range around [lo, hi] with an 8 % margin on each side (never empty).
pub fn auto_range(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        0.08 * span
    } else {
        0.1 * lo.abs().max(1e-6)
    };
    (lo - pad, hi + pad)
}

/// A row of panels with a relative height.
#[derive(Clone, Debug)]
pub struct Row {
    /// Relative height.
    pub weight: f64,
    /// Panels, left to right, equal widths.
    pub panels: Vec<Panel>,
}

/// A figure.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem.
    pub name: String,
    /// Title at the top.
    pub title: String,
    /// Size \[px\].
    pub size: (u32, u32),
    /// Rows, top to bottom.
    pub rows: Vec<Row>,
    /// Caption below the panels (wrapped to the width).
    pub caption: String,
    /// A legend strip for the whole figure, below the panels: (label, colour, dash).
    pub legend: Vec<(String, RGBColor, Dash)>,
}

/// The two files of a saved figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Saved {
    /// File stem (`fig03_altitude`).
    pub name: String,
    /// Figure title.
    pub title: String,
    /// PNG path.
    pub png: PathBuf,
    /// SVG path.
    pub svg: PathBuf,
}

const TITLE_PX: u32 = 22;
const CAPTION_PX: u32 = 14;
const PANEL_TITLE_PX: u32 = 16;
const AXIS_DESC_PX: u32 = 14;
const TICK_PX: u32 = 12;
const LEGEND_PX: u32 = 13;
const EVENT_PX: u32 = 12;
/// Columns per panel kept by the min/max decimation.
const BUCKETS: usize = 900;

/// Render the figure to `dir/NAME.png` and `dir/NAME.svg`, each through a temporary file that
/// is renamed into place.
pub fn save(fig: &Figure, dir: &Path) -> Result<Saved, String> {
    register_font();
    let png = dir.join(format!("{}.png", fig.name));
    let svg = dir.join(format!("{}.svg", fig.name));
    // The PNG encoder picks the format from the extension, so the temporary name ends in .png.
    let tmp_png = dir.join(format!(".{}.partial.png", fig.name));
    {
        let root = BitMapBackend::new(&tmp_png, fig.size).into_drawing_area();
        render(fig, &root)?;
        root.present()
            .map_err(|e| format!("{}: {e}", tmp_png.display()))?;
    }
    std::fs::rename(&tmp_png, &png).map_err(|e| format!("{}: {e}", png.display()))?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, fig.size).into_drawing_area();
        render(fig, &root)?;
        root.present()
            .map_err(|e| format!("{}: {e}", svg.display()))?;
    }
    pmabc_sim::output::write_atomic(&svg, s.as_bytes()).map_err(|e| e.to_string())?;
    Ok(Saved {
        name: fig.name.clone(),
        title: fig.title.clone(),
        png,
        svg,
    })
}

fn font(px: u32) -> FontDesc<'static> {
    (FAMILY, px as f64).into_font()
}

/// Split `text` into lines no wider than `width` pixels.
fn wrap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle,
    width: u32,
) -> Vec<String> {
    let mut out = Vec::new();
    for para in text.split('\n') {
        let mut cur = String::new();
        for w in para.split_whitespace() {
            let cand = if cur.is_empty() {
                w.to_string()
            } else {
                format!("{cur} {w}")
            };
            let fits = area
                .estimate_text_size(&cand, style)
                .map(|(wd, _)| wd <= width)
                .unwrap_or(true);
            if fits || cur.is_empty() {
                cur = cand;
            } else {
                out.push(std::mem::take(&mut cur));
                cur = w.to_string();
            }
        }
        out.push(cur);
    }
    out
}

fn render<DB: DrawingBackend>(fig: &Figure, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let (w, h) = root.dim_in_pixel();
    let title_style = TextStyle::from(font(TITLE_PX)).color(&BLACK);
    let cap_style = TextStyle::from(font(CAPTION_PX)).color(&RGBColor(40, 40, 40));
    let title_lines = wrap(root, &fig.title, &title_style, w - 20);
    let title_h = 10 + title_lines.len() as u32 * (TITLE_PX + 6);
    for (i, l) in title_lines.iter().enumerate() {
        let (tw, _) = root.estimate_text_size(l, &title_style).map_err(err)?;
        root.draw_text(
            l,
            &title_style,
            (
                ((w - tw.min(w)) / 2) as i32,
                (8 + i as u32 * (TITLE_PX + 6)) as i32,
            ),
        )
        .map_err(err)?;
    }
    let cap_lines = if fig.caption.is_empty() {
        Vec::new()
    } else {
        wrap(root, &fig.caption, &cap_style, w - 24)
    };
    let cap_h = if cap_lines.is_empty() {
        4
    } else {
        8 + cap_lines.len() as u32 * (CAPTION_PX + 5)
    };
    for (i, l) in cap_lines.iter().enumerate() {
        root.draw_text(
            l,
            &cap_style,
            (12, (h - cap_h + 4 + i as u32 * (CAPTION_PX + 5)) as i32),
        )
        .map_err(err)?;
    }
    let leg_h = if fig.legend.is_empty() {
        0
    } else {
        LEGEND_PX + 16
    };
    if !fig.legend.is_empty() {
        let style = TextStyle::from(font(LEGEND_PX)).color(&BLACK);
        let (glyph, gap, pad) = (30i32, 22i32, 6i32);
        let widths: Vec<i32> = fig
            .legend
            .iter()
            .map(|(l, _, _)| {
                root.estimate_text_size(l, &style)
                    .map_or(0, |(w, _)| w as i32)
            })
            .collect();
        let total: i32 =
            widths.iter().map(|w| glyph + pad + w).sum::<i32>() + gap * (widths.len() as i32 - 1);
        let mut x = ((w as i32 - total) / 2).max(4);
        let y = (h - cap_h - leg_h / 2) as i32;
        for ((label, color, dash), tw) in fig.legend.iter().zip(widths) {
            let st = ShapeStyle {
                color: color.to_rgba(),
                filled: false,
                stroke_width: 2,
            };
            let pts = vec![(x, y), (x + glyph, y)];
            match dash {
                Dash::Solid => root.draw(&PathElement::new(pts, st)),
                Dash::Dashed => root.draw(&DashedPathElement::new(pts, 6, 4, st)),
            }
            .map_err(err)?;
            root.draw_text(
                label,
                &style,
                (x + glyph + pad, y - (LEGEND_PX as i32) / 2 - 1),
            )
            .map_err(err)?;
            x += glyph + pad + tw + gap;
        }
    }
    let body = root.margin(title_h, cap_h + leg_h, 0, 0);
    let (_, bh) = body.dim_in_pixel();
    let total: f64 = fig.rows.iter().map(|r| r.weight).sum();
    let mut acc = 0.0;
    let mut breaks = Vec::new();
    for r in &fig.rows[..fig.rows.len().saturating_sub(1)] {
        acc += r.weight;
        breaks.push((bh as f64 * acc / total).round() as i32);
    }
    let rows = body.split_by_breakpoints::<i32, i32, _, _>([], &breaks);
    for (row, area) in fig.rows.iter().zip(rows) {
        let cells = area.split_evenly((1, row.panels.len().max(1)));
        for (p, cell) in row.panels.iter().zip(cells) {
            draw_panel(p, &cell)?;
        }
    }
    Ok(())
}

/// Unicode superscript of an integer.
fn superscript(k: i32) -> String {
    const D: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if k < 0 {
        s.push('⁻');
    }
    for c in k.unsigned_abs().to_string().chars() {
        s.push(D[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// Tick label: the shortest decimal form of `v` at the precision the tick step needs.
fn tick_label(v: f64, step: f64) -> String {
    if v.abs() < step * 1e-6 {
        return "0".into();
    }
    let digits = if step > 0.0 {
        (-step.log10().floor()).max(0.0) as usize + 1
    } else {
        3
    };
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    s.replace('-', "−")
}

fn draw_panel<DB: DrawingBackend>(p: &Panel, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (x0, x1) = p.x;
    let (y0, y1) = p.y_range();
    let log = matches!(p.y, YRange::Log10(..));
    let y_step = (y1 - y0) / 6.0;
    let x_step = (x1 - x0) / 8.0;
    let nice = |s: f64| {
        let e = 10f64.powf(s.log10().floor());
        let m = s / e;
        e * if m < 1.5 {
            1.0
        } else if m < 3.5 {
            2.0
        } else if m < 7.5 {
            5.0
        } else {
            10.0
        }
    };
    let (xs, ys) = (nice(x_step), nice(y_step));
    let y_fmt = move |v: &f64| {
        if log {
            let k = v.round();
            if (v - k).abs() < 1e-6 {
                format!("10{}", superscript(k as i32))
            } else {
                String::new()
            }
        } else {
            tick_label(*v, ys)
        }
    };
    let x_fmt = move |v: &f64| tick_label(*v, xs);
    let tick_style = TextStyle::from(font(TICK_PX));
    // y label area wide enough for the longest tick label.
    let mut widest = 0;
    for i in 0..=12 {
        let v = y0 + (y1 - y0) * i as f64 / 12.0;
        let s = y_fmt(&v);
        if let Ok((tw, _)) = area.estimate_text_size(&s, &tick_style) {
            widest = widest.max(tw);
        }
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, font(PANEL_TITLE_PX))
        .margin_top(4)
        .margin_bottom(6)
        .margin_left(8)
        .margin_right(16)
        .x_label_area_size(44)
        .y_label_area_size(widest + 34)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let y_labels = if log {
        ((y1 - y0).round() as usize + 1).min(12)
    } else {
        7
    };
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .axis_desc_style(font(AXIS_DESC_PX))
        .label_style(font(TICK_PX))
        .x_labels(9)
        .y_labels(y_labels)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()
        .map_err(err)?;

    // Event markers.
    let ev_style = ShapeStyle {
        color: RGBColor(120, 120, 120).to_rgba(),
        filled: false,
        stroke_width: 1,
    };
    for (t, _) in &p.events {
        chart
            .draw_series(DashedLineSeries::new(
                vec![(*t, y0), (*t, y1)],
                4,
                4,
                ev_style,
            ))
            .map_err(err)?;
    }

    for l in &p.lines {
        let style = ShapeStyle {
            color: l.color.to_rgba(),
            filled: false,
            stroke_width: l.width,
        };
        let pts = decimate(&l.xs, &l.ys, (x0, x1), BUCKETS);
        let runs: Vec<Vec<(f64, f64)>> = clip(&pts, (x0, x1), (y0, y1))
            .into_iter()
            .flat_map(|r| split_for_stroke(&r, |q| chart.backend_coord(q)))
            .collect();
        let dash = l.dash;
        let mut labelled = false;
        for run in runs {
            let anno = match dash {
                Dash::Solid => chart.draw_series(LineSeries::new(run, style)),
                Dash::Dashed => chart.draw_series(DashedLineSeries::new(run, 9, 6, style)),
            }
            .map_err(err)?;
            if !labelled {
                if let Some(lab) = &l.label {
                    let a = anno.label(lab.clone());
                    match dash {
                        Dash::Solid => {
                            a.legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 24, y)], style)
                            });
                        }
                        Dash::Dashed => {
                            a.legend(move |(x, y)| {
                                DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, style)
                            });
                        }
                    }
                }
                labelled = true;
            }
        }
        if !labelled {
            if let Some(lab) = &l.label {
                let a = chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(err)?
                    .label(lab.clone());
                match dash {
                    Dash::Solid => {
                        a.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
                    }
                    Dash::Dashed => {
                        a.legend(move |(x, y)| {
                            DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, style)
                        });
                    }
                }
            }
        }
    }
    for (t, label) in &p.events {
        chart
            .draw_series(std::iter::once(Text::new(
                label.clone(),
                (*t + 0.006 * (x1 - x0), y1 - 0.02 * (y1 - y0)),
                font(EVENT_PX).color(&RGBColor(90, 90, 90)),
            )))
            .map_err(err)?;
    }
    if let Some(pos) = p.legend.clone() {
        if p.lines.iter().any(|l| l.label.is_some()) {
            chart
                .configure_series_labels()
                .position(pos)
                .margin(6)
                .legend_area_size(30)
                .border_style(RGBColor(160, 160, 160))
                .background_style(WHITE.mix(0.88))
                .label_font(font(LEGEND_PX))
                .draw()
                .map_err(err)?;
        }
    }
    Ok(())
}

/// The points of (xs, ys) inside the window (plus one on each side), min/max-decimated to at
/// most `2·buckets` points: each bucket keeps its lowest and highest point, in time order, so
/// peaks survive.
pub fn decimate(xs: &[f64], ys: &[f64], win: (f64, f64), buckets: usize) -> Vec<(f64, f64)> {
    let n = xs.len().min(ys.len());
    let first = xs[..n].iter().position(|&x| x >= win.0).unwrap_or(n);
    let last = xs[..n]
        .iter()
        .rposition(|&x| x <= win.1)
        .map_or(0, |i| i + 1);
    if first >= last {
        return Vec::new();
    }
    let lo = first.saturating_sub(1);
    let hi = (last + 1).min(n);
    let idx: Vec<usize> = (lo..hi).collect();
    if idx.len() <= 2 * buckets {
        return idx.iter().map(|&i| (xs[i], ys[i])).collect();
    }
    let w = (win.1 - win.0) / buckets as f64;
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let mut i = 0;
    while i < idx.len() {
        let b = ((xs[idx[i]] - win.0) / w).floor();
        let mut j = i;
        let (mut imin, mut imax) = (idx[i], idx[i]);
        while j < idx.len() && ((xs[idx[j]] - win.0) / w).floor() == b {
            let k = idx[j];
            if ys[k] < ys[imin] || ys[imin].is_nan() {
                imin = k;
            }
            if ys[k] > ys[imax] || ys[imax].is_nan() {
                imax = k;
            }
            j += 1;
        }
        let (a, c) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((xs[a], ys[a]));
        if c != a {
            out.push((xs[c], ys[c]));
        }
        i = j;
    }
    out
}

/// Clip a polyline to the rectangle; returns the visible runs (NaN points break a run).
pub fn clip(pts: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        let (p, q) = (w[0], w[1]);
        match clip_segment(p, q, xr, yr) {
            Some((a, b)) => {
                let continues = cur.last().is_some_and(|l| *l == a);
                if !continues {
                    if cur.len() > 1 {
                        runs.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                    cur.push(a);
                }
                cur.push(b);
                if b != q {
                    runs.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if cur.len() > 1 {
                    runs.push(std::mem::take(&mut cur));
                }
                cur.clear();
            }
        }
    }
    if cur.len() > 1 {
        runs.push(cur);
    }
    runs
}

/// Prepare a run for plotters' thick-line rasteriser, which joins segments with unbounded
/// miters: points that fall on the previous point's pixel are dropped, and the run is split
/// wherever it turns by more than 90° (a spike would otherwise draw a miter far outside the
/// plot).
pub fn split_for_stroke(
    run: &[(f64, f64)],
    px: impl Fn(&(f64, f64)) -> (i32, i32),
) -> Vec<Vec<(f64, f64)>> {
    let mut kept: Vec<((f64, f64), (i32, i32))> = Vec::with_capacity(run.len());
    for (i, p) in run.iter().enumerate() {
        let q = px(p);
        match kept.last() {
            Some(&(_, lq)) if lq == q && i + 1 < run.len() => {}
            Some(&(_, lq)) if lq == q => {
                // Keep the exact end point, on the same pixel.
                kept.pop();
                kept.push((*p, q));
            }
            _ => kept.push((*p, q)),
        }
    }
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for i in 0..kept.len() {
        cur.push(kept[i].0);
        if i > 0 && i + 1 < kept.len() {
            let (a, b, c) = (kept[i - 1].1, kept[i].1, kept[i + 1].1);
            let d1 = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
            let d2 = ((c.0 - b.0) as f64, (c.1 - b.1) as f64);
            if d1.0 * d2.0 + d1.1 * d2.1 < 0.0 {
                out.push(std::mem::take(&mut cur));
                cur.push(kept[i].0);
            }
        }
    }
    if cur.len() > 1 {
        out.push(cur);
    }
    out.retain(|r| r.len() > 1);
    out
}

/// Liang-Barsky clipping of one segment.
fn clip_segment(
    p: (f64, f64),
    q: (f64, f64),
    xr: (f64, f64),
    yr: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    if !(p.0.is_finite() && p.1.is_finite() && q.0.is_finite() && q.1.is_finite()) {
        return None;
    }
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (pk, qk) in [
        (-dx, p.0 - xr.0),
        (dx, xr.1 - p.0),
        (-dy, p.1 - yr.0),
        (dy, yr.1 - p.1),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let r = qk / pk;
            if pk < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let a = if t0 > 0.0 {
        (p.0 + t0 * dx, p.1 + t0 * dy)
    } else {
        p
    };
    let b = if t1 < 1.0 {
        (p.0 + t1 * dx, p.1 + t1 * dy)
    } else {
        q
    };
    Some((a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_splits_at_the_boundary() {
        let pts = [(0.0, 0.0), (1.0, 2.0), (2.0, 0.0), (3.0, 0.5)];
        let runs = clip(&pts, (0.0, 3.0), (-1.0, 1.0));
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(runs[1], vec![(1.5, 1.0), (2.0, 0.0), (3.0, 0.5)]);
    }

    #[test]
    fn spikes_are_split() {
        let run = [(0.0, 0.0), (1.0, 10.0), (2.0, 0.0), (2.0, 0.0), (3.0, 0.1)];
        let px = |p: &(f64, f64)| ((p.0 * 10.0) as i32, (-p.1 * 10.0) as i32);
        let parts = split_for_stroke(&run, px);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0], vec![(0.0, 0.0), (1.0, 10.0)]);
        assert_eq!(parts[1], vec![(1.0, 10.0), (2.0, 0.0), (3.0, 0.1)]);
    }

    #[test]
    fn decimation_keeps_peaks() {
        let xs: Vec<f64> = (0..10_001).map(|i| i as f64 * 1e-3).collect();
        let mut ys = vec![0.0; xs.len()];
        ys[4000] = 17.0;
        let d = decimate(&xs, &ys, (0.0, 10.0), 100);
        assert!(d.len() <= 202);
        assert!(d.iter().any(|p| p.1 == 17.0));
    }

    #[test]
    fn embedded_font_loads() {
        assert!(plotters::style::register_font("test-font", FontStyle::Normal, FONT).is_ok());
    }

    #[test]
    fn superscripts() {
        assert_eq!(superscript(-6), "⁻⁶");
        assert_eq!(superscript(0), "⁰");
    }
}
