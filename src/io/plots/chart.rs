//! Line charts as SVG: a figure of columns (one per actuator group, say) of panels, with round
//! ticks, axis labels with units, and one legend above the panels that never covers the data.
//!
//! The entry point here is [`Figure::to_svg`]. Every curve is a `<path>` carrying its own data:
//! `data-label`, `data-role` (`data`, `limit` or `target`), `data-x` and `data-y` (the values,
//! space separated, as written by Rust's shortest round-trip formatting), so a test or a script
//! can read a figure back without a side-car file.

use super::axis::Ticks;
use super::svg::{esc, number_list};
use std::fmt::Write;

/// How a curve is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// Stroke colour (SVG colour).
    pub color: &'static str,
    /// Dash pattern (`"6,4"`), or solid.
    pub dash: Option<&'static str>,
    /// Stroke width (px).
    pub width: f64,
}

/// The colour-blind-safe palette of the data curves (Okabe-Ito).
pub const PALETTE: [&str; 6] = ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00"];

/// Limits: dark red, dashed.
pub const LIMIT: Style = Style { color: "#B2182B", dash: Some("7,4"), width: 1.4 };

/// Targets: black, dotted.
pub const TARGET: Style = Style { color: "#222222", dash: Some("2,3"), width: 1.4 };

/// A solid data curve in palette colour `i`.
pub fn data_style(i: usize) -> Style {
    Style { color: PALETTE[i % PALETTE.len()], dash: None, width: 1.6 }
}

/// What a curve stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A planned quantity.
    Data,
    /// A bound the plan must respect.
    Limit,
    /// A value the plan tracks.
    Target,
}

impl Role {
    fn name(self) -> &'static str {
        match self {
            Role::Data => "data",
            Role::Limit => "limit",
            Role::Target => "target",
        }
    }
}

/// One curve of a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Its legend entry's label.
    pub label: String,
    /// Data, limit or target.
    pub role: Role,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// How it is drawn.
    pub style: Style,
}

impl Series {
    /// A constant `value` over `x` (a limit or a target), or `None` when `value` is infinite.
    pub fn constant(label: &str, role: Role, x: &[f64], value: f64, style: Style) -> Option<Self> {
        value.is_finite().then(|| Series {
            label: label.into(),
            role,
            x: x.to_vec(),
            y: vec![value; x.len()],
            style,
        })
    }
}

/// One panel: axes with ticks and labels, and its curves.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Panel {
    /// Title above the plot area.
    pub title: String,
    /// Ordinate label with its unit, e.g. `u (N)`.
    pub y_label: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Logarithmic ordinate (of |y|).
    pub log_y: bool,
    /// Abscissa range (a zoom); default: the data's.
    pub x_range: Option<(f64, f64)>,
    /// Ordinate range (a zoom); default: the data's and the limits near it.
    pub y_range: Option<(f64, f64)>,
}

/// A column of panels under a heading.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Heading (a group name).
    pub title: String,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
}

/// A whole figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Title.
    pub title: String,
    /// Abscissa label with its unit, e.g. `t (s)`.
    pub x_label: String,
    /// Legend entries (label, style), drawn in one row under the title.
    pub legend: Vec<(String, Style)>,
    /// Columns, left to right.
    pub columns: Vec<Column>,
    /// Size of one panel (px). Default for time series: 330 x 175.
    pub panel_size: (f64, f64),
}

/// Margins of a panel's plot area inside the panel (px): left, right, top, bottom.
const MARGIN: (f64, f64, f64, f64) = (62.0, 14.0, 24.0, 38.0);
/// Height of the title strip (px), above the legend rows.
const TITLE: f64 = 34.0;
/// Height of one legend row (px).
const LEGEND_ROW: f64 = 20.0;
/// Height of a column heading (px).
const COLUMN_HEADING: f64 = 22.0;

impl Figure {
    /// The figure as an SVG document.
    pub fn to_svg(&self) -> String {
        let (pw, ph) = self.panel_size;
        let rows = self.columns.iter().map(|c| c.panels.len()).max().unwrap_or(0).max(1);
        let w = 16.0 + pw * self.columns.len().max(1) as f64;
        let legend_rows = legend_rows(&self.legend, w - 24.0);
        let header = TITLE + LEGEND_ROW * legend_rows.len() as f64 + 8.0;
        let h = header + COLUMN_HEADING + ph * rows as f64 + 8.0;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif" font-size="11">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="22" font-size="15" font-weight="bold" text-anchor="middle">{}</text>"#,
            w / 2.0,
            esc(&self.title)
        );
        for (i, row) in legend_rows.iter().enumerate() {
            legend(&mut s, row, w / 2.0, TITLE + 12.0 + LEGEND_ROW * i as f64);
        }
        let mut clip = 0;
        for (c, column) in self.columns.iter().enumerate() {
            let ox = 8.0 + pw * c as f64;
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" font-size="13" font-weight="bold" text-anchor="middle">{}</text>"#,
                ox + pw / 2.0,
                header + 15.0,
                esc(&column.title)
            );
            for (r, p) in column.panels.iter().enumerate() {
                let oy = header + COLUMN_HEADING + ph * r as f64;
                let last = r + 1 == column.panels.len();
                let _ = writeln!(
                    s,
                    r#"<g class="panel" data-column="{}" data-title="{}">"#,
                    esc(&column.title),
                    esc(&p.title)
                );
                panel(&mut s, p, (ox, oy, pw, ph), if last { &self.x_label } else { "" }, clip);
                s.push_str("</g>\n");
                clip += 1;
            }
        }
        s.push_str("</svg>\n");
        s
    }
}

/// Width of a legend entry (px; 6.5 px per character at 11 px).
fn entry_width(label: &str) -> f64 {
    36.0 + 6.5 * label.chars().count() as f64 + 18.0
}

/// The legend entries split into rows no wider than `width` (px).
fn legend_rows(entries: &[(String, Style)], width: f64) -> Vec<Vec<(String, Style)>> {
    let mut rows: Vec<Vec<(String, Style)>> = vec![];
    let mut used = f64::INFINITY;
    for e in entries {
        let w = entry_width(&e.0);
        if used + w > width {
            rows.push(vec![]);
            used = 0.0;
        }
        used += w;
        if let Some(row) = rows.last_mut() {
            row.push(e.clone());
        }
    }
    rows
}

/// One legend row, centred at `cx`, baseline `y`.
fn legend(s: &mut String, entries: &[(String, Style)], cx: f64, y: f64) {
    let width = entry_width;
    let total: f64 = entries.iter().map(|(l, _)| width(l)).sum();
    let mut x = cx - total / 2.0;
    let _ = writeln!(s, r#"<g class="legend">"#);
    for (label, style) in entries {
        let dash = style.dash.map_or(String::new(), |d| format!(r#" stroke-dasharray="{d}""#));
        let _ = writeln!(
            s,
            r#"<line x1="{x:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{}" stroke-width="{}"{dash}/>"#,
            y - 4.0,
            x + 30.0,
            y - 4.0,
            style.color,
            style.width + 0.6
        );
        let _ = writeln!(s, r#"<text x="{:.1}" y="{y:.1}">{}</text>"#, x + 36.0, esc(label));
        x += width(label);
    }
    let _ = writeln!(s, "</g>");
}

/// The ordinate range of a panel: its data and targets, and each limit on a side the data reaches
/// (a positive limit when some value is positive, a negative one when some value is negative)
/// whose magnitude is at most three times the data's. Other limits would flatten the data: they
/// are named in the panel's title line ("off scale") and clipped.
fn y_range(p: &Panel) -> ((f64, f64), Vec<f64>) {
    let finite = |v: &&f64| v.is_finite();
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for c in p.series.iter().filter(|c| c.role != Role::Limit) {
        for &v in c.y.iter().filter(finite) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    let scale = lo.abs().max(hi.abs());
    let mut off_scale = Vec::new();
    for c in p.series.iter().filter(|c| c.role == Role::Limit) {
        for &v in c.y.iter().filter(finite).take(1) {
            let same_side = (v >= 0.0 && hi > 0.0) || (v <= 0.0 && lo < 0.0);
            if !scale.is_finite() || (same_side && v.abs() <= 3.0 * scale) {
                lo = lo.min(v);
                hi = hi.max(v);
            } else {
                off_scale.push(v);
            }
        }
    }
    ((lo, hi), off_scale)
}

/// One panel in the box `(ox, oy, pw, ph)`.
///
/// Long: one panel's SVG elements in paint order (frame, grid, ticks, bands, series, legend).
fn panel(s: &mut String, p: &Panel, frame: (f64, f64, f64, f64), x_label: &str, clip: usize) {
    let (ox, oy, pw, ph) = frame;
    let (l, r, t, b) = MARGIN;
    let (x0, x1, y0, y1) = (ox + l, ox + pw - r, oy + t, oy + ph - b);
    let xs = p.series.iter().flat_map(|c| c.x.iter().copied()).filter(|v| v.is_finite());
    let (xmin, xmax) = p.x_range.unwrap_or_else(|| {
        xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)))
    });
    let xt = Ticks::linear(xmin, xmax, 6);
    let ((ylo, yhi), off_scale) = match p.y_range {
        Some(r) => (r, vec![]),
        None => y_range(p),
    };
    let yt = if p.log_y {
        let pos = p.series.iter().flat_map(|c| c.y.iter().map(|v| v.abs())).filter(|v| *v > 0.0);
        let (a, b) = pos.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        Ticks::log10(a, b, 5)
    } else {
        Ticks::linear(ylo, yhi, 5)
    };
    let sx = |v: f64| x0 + (v - xt.lo) / (xt.hi - xt.lo) * (x1 - x0);
    let sy = |v: f64| y1 - (yt.coordinate(v) - yt.lo) / (yt.hi - yt.lo) * (y1 - y0);
    let _ = writeln!(
        s,
        r#"<clipPath id="plot{clip}"><rect x="{x0:.1}" y="{y0:.1}" width="{:.1}" height="{:.1}"/></clipPath>"#,
        x1 - x0,
        y1 - y0
    );
    let _ = writeln!(
        s,
        r#"<text x="{x0:.1}" y="{:.1}" font-size="12" font-weight="bold">{}</text>"#,
        oy + 16.0,
        esc(&p.title)
    );
    if !off_scale.is_empty() {
        let values: Vec<String> = match off_scale.as_slice() {
            [a, b] if *a == -*b => vec![format!("±{}", a.abs())],
            v => v.iter().map(|v| format!("{v}")).collect(),
        };
        let _ = writeln!(
            s,
            r##"<text x="{x1:.1}" y="{:.1}" font-size="10" fill="#B2182B" text-anchor="end">limit {} off scale</text>"##,
            oy + 16.0,
            esc(&values.join(", "))
        );
    }
    // Grid and ticks.
    for &v in &yt.values {
        let py = y1 - (v - yt.lo) / (yt.hi - yt.lo) * (y1 - y0);
        let _ = writeln!(
            s,
            r##"<line x1="{x0:.1}" y1="{py:.1}" x2="{x1:.1}" y2="{py:.1}" stroke="#e4e4e4"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            x0 - 4.0,
            py + 4.0,
            yt.label(v)
        );
    }
    for &v in &xt.values {
        let px = sx(v);
        let _ = writeln!(
            s,
            r##"<line x1="{px:.1}" y1="{y0:.1}" x2="{px:.1}" y2="{y1:.1}" stroke="#e4e4e4"/><text x="{px:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            y1 + 14.0,
            xt.label(v)
        );
    }
    let _ = writeln!(
        s,
        r##"<rect x="{x0:.1}" y="{y0:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="#555"/>"##,
        x1 - x0,
        y1 - y0
    );
    let ymid = (y0 + y1) / 2.0;
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{ymid:.1}" text-anchor="middle" transform="rotate(-90 {:.1} {ymid:.1})">{}</text>"#,
        ox + 14.0,
        ox + 14.0,
        esc(&p.y_label)
    );
    if !x_label.is_empty() {
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            (x0 + x1) / 2.0,
            y1 + 30.0,
            esc(x_label)
        );
    }
    // Limits and targets under the data.
    let mut order: Vec<&Series> = p.series.iter().filter(|c| c.role != Role::Data).collect();
    order.extend(p.series.iter().filter(|c| c.role == Role::Data));
    for c in order {
        let mut d = String::new();
        for (&x, &y) in c.x.iter().zip(&c.y) {
            if x.is_finite() && y.is_finite() && !(p.log_y && y == 0.0) {
                let _ =
                    write!(d, "{}{:.1},{:.1}", if d.is_empty() { "M" } else { " L" }, sx(x), sy(y));
            }
        }
        let st = c.style;
        let dash = st.dash.map_or(String::new(), |d| format!(r#" stroke-dasharray="{d}""#));
        let _ = writeln!(
            s,
            r#"<path d="{d}" fill="none" stroke="{}" stroke-width="{}"{dash} clip-path="url(#plot{clip})" data-label="{}" data-role="{}" data-x="{}" data-y="{}"/>"#,
            st.color,
            st.width,
            esc(&c.label),
            c.role.name(),
            number_list(&c.x),
            number_list(&c.y)
        );
    }
}
