//! `capacity.svg`: the largest liftable mass per variant as bars, and the peak actuator usage
//! against the payload mass for each variant: the larger of the peak force / limit and the peak
//! speed / limit over every actuator, in actuator space (what decides executability, with the
//! stroke; the full model's forces sit at their limits, so its motor speeds show where it stops).
//!
//! The entry point here is [`capacity_svg`]. The figure carries its data: every bar has
//! `data-variant` and `data-capacity-kg` attributes (`data-at-least="true"` when the search did
//! not find the upper end), every point of the right panel `data-variant`, `data-mass-kg`,
//! `data-force-ratio`, `data-speed-ratio`, `data-usage` (the larger of the two, drawn) and
//! `data-verdict`.

use crate::study::{CapacityReport, Class, Resolution, SolveRecord, VariantCapacity, Verdict};
use std::fmt::Write;

const COLORS: [&str; 4] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
const PANEL_W: f64 = 420.0;
const PANEL_H: f64 = 300.0;
const MARGIN: (f64, f64, f64, f64) = (58.0, 16.0, 30.0, 46.0); // left, right, top, bottom

/// Round axis ticks (1-2-5 steps) covering `[lo, hi]`: (first, step, count).
fn ticks(lo: f64, hi: f64) -> (f64, f64, usize) {
    let span = (hi - lo).max(1e-12);
    let raw = span / 6.0;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * p).find(|s| *s >= raw).unwrap_or(10.0 * p);
    let first = (lo / step).ceil() * step;
    let count = ((hi - first) / step + 1e-9).floor() as usize + 1;
    (first, step, count)
}

fn fmt_tick(v: f64, step: f64) -> String {
    let digits = (-step.log10().floor()).max(0.0) as usize;
    format!("{v:.digits$}")
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A panel's plot area and data ranges.
struct Frame {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    xr: (f64, f64),
    yr: (f64, f64),
}

impl Frame {
    fn new(ox: f64, xr: (f64, f64), yr: (f64, f64)) -> Self {
        let (l, r, t, b) = MARGIN;
        Self { x0: ox + l, y0: 40.0 + t, x1: ox + PANEL_W - r, y1: 40.0 + PANEL_H - b, xr, yr }
    }
    fn sx(&self, v: f64) -> f64 {
        self.x0 + (v - self.xr.0) / (self.xr.1 - self.xr.0) * (self.x1 - self.x0)
    }
    fn sy(&self, v: f64) -> f64 {
        self.y1 - (v - self.yr.0) / (self.yr.1 - self.yr.0) * (self.y1 - self.y0)
    }

    /// Box, title, y ticks and labels; x ticks unless `categorical`.
    fn axes(&self, s: &mut String, title: &str, x_label: &str, y_label: &str, categorical: bool) {
        let (x0, y0, x1, y1) = (self.x0, self.y0, self.x1, self.y1);
        let _ = writeln!(
            s,
            r##"<rect x="{x0}" y="{y0}" width="{}" height="{}" fill="none" stroke="#888"/>"##,
            x1 - x0,
            y1 - y0
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle" font-size="12">{}</text>"#,
            (x0 + x1) / 2.0,
            y0 - 10.0,
            esc(title)
        );
        let (first, step, n) = ticks(self.yr.0, self.yr.1);
        for k in 0..n {
            let v = first + step * k as f64;
            let py = self.sy(v);
            let _ = writeln!(
                s,
                r##"<line x1="{x0}" y1="{py:.2}" x2="{x1}" y2="{py:.2}" stroke="#eee"/><text x="{}" y="{:.2}" text-anchor="end">{}</text>"##,
                x0 - 4.0,
                py + 3.0,
                fmt_tick(v, step)
            );
        }
        if !categorical {
            let (first, step, n) = ticks(self.xr.0, self.xr.1);
            for k in 0..n {
                let v = first + step * k as f64;
                let _ = writeln!(
                    s,
                    r#"<text x="{:.2}" y="{}" text-anchor="middle">{}</text>"#,
                    self.sx(v),
                    y1 + 13.0,
                    fmt_tick(v, step)
                );
            }
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            (x0 + x1) / 2.0,
            y1 + 30.0,
            esc(x_label)
        );
        let _ = writeln!(
            s,
            r#"<text transform="translate({},{}) rotate(-90)" text-anchor="middle">{}</text>"#,
            x0 - 42.0,
            (y0 + y1) / 2.0,
            esc(y_label)
        );
    }
}

/// The bar of a variant: the capacity, and whether it is only a lower bound.
fn bar_value(v: &VariantCapacity) -> (f64, bool) {
    let at_least = !matches!(v.resolution, Resolution::Resolved | Resolution::NoneLiftable);
    (v.capacity_kg.unwrap_or(0.0), at_least)
}

/// The figure as SVG text.
pub fn capacity_svg(report: &CapacityReport) -> String {
    let w = 2.0 * PANEL_W + 20.0;
    let h = PANEL_H + 60.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="10">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="20" font-size="14" text-anchor="middle">{}: payload capacity per variant (each payload, target within {:.1} mm)</text>"#,
        w / 2.0,
        esc(&report.problem),
        report.target_tolerance_m * 1e3
    );
    bars(&mut s, report);
    usage_panel(&mut s, report);
    s.push_str("</svg>\n");
    s
}

fn bars(s: &mut String, report: &CapacityReport) {
    let n = report.variants.len().max(1);
    let top = report.variants.iter().map(|v| bar_value(v).0).fold(0.0, f64::max).max(1e-3);
    let f = Frame::new(10.0, (0.0, n as f64), (0.0, 1.12 * top));
    f.axes(s, "largest liftable mass", "variant", "mass per payload (kg)", true);
    for (i, v) in report.variants.iter().enumerate() {
        let (value, at_least) = bar_value(v);
        let color = COLORS[i % COLORS.len()];
        let (bx0, bx1) = (f.sx(i as f64 + 0.2), f.sx(i as f64 + 0.8));
        let (by, base) = (f.sy(value), f.sy(0.0));
        let _ = writeln!(
            s,
            r#"<rect data-variant="{}" data-capacity-kg="{value}" data-at-least="{at_least}" x="{bx0:.2}" y="{by:.2}" width="{:.2}" height="{:.2}" fill="{color}" fill-opacity="{}" stroke="{color}"/>"#,
            v.variant.name(),
            bx1 - bx0,
            (base - by).max(0.0),
            if at_least { 0.35 } else { 0.8 }
        );
        let label = match (v.capacity_kg, at_least) {
            (None, _) => "none".to_string(),
            (Some(c), true) => format!(">= {c:.2}"),
            (Some(c), false) => format!("{c:.2}"),
        };
        let _ = writeln!(
            s,
            r#"<text x="{:.2}" y="{:.2}" text-anchor="middle">{label}</text><text x="{:.2}" y="{}" text-anchor="middle">{}</text>"#,
            (bx0 + bx1) / 2.0,
            by - 4.0,
            (bx0 + bx1) / 2.0,
            f.y1 + 13.0,
            v.variant.name()
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" font-size="9">light bar: lower bound (solver did not converge above it, or top of range)</text>"#,
        f.x0 + 4.0,
        f.y0 + 11.0
    );
}

/// The usage drawn for a solve: max(peak force / limit, peak speed / limit).
fn usage(r: &SolveRecord) -> f64 {
    r.peak_force_ratio.max(r.peak_speed_ratio)
}

fn usage_panel(s: &mut String, report: &CapacityReport) {
    let points: Vec<(f64, f64)> = report
        .variants
        .iter()
        .flat_map(|v| v.solves.iter().map(|r| (r.mass_kg, usage(r))))
        .filter(|(m, r)| m.is_finite() && r.is_finite())
        .collect();
    let xmax = points.iter().map(|p| p.0).fold(1e-3, f64::max);
    let xmin = points.iter().map(|p| p.0).fold(xmax, f64::min).min(0.0);
    let ymax = points.iter().map(|p| p.1).fold(1.0, f64::max);
    let f = Frame::new(PANEL_W + 10.0, (xmin, 1.04 * xmax), (0.0, 1.1 * ymax));
    f.axes(
        s,
        "peak actuator force or speed / limit (tree: mapped)",
        "mass per payload (kg)",
        "max(|u| / force limit, |v| / speed limit)",
        false,
    );
    let _ = writeln!(
        s,
        r##"<line x1="{}" y1="{y:.2}" x2="{}" y2="{y:.2}" stroke="#444" stroke-dasharray="5,3"/><text x="{}" y="{:.2}" text-anchor="end" font-size="9">limit</text>"##,
        f.x0,
        f.x1,
        f.x1 - 3.0,
        f.sy(1.0) - 3.0,
        y = f.sy(1.0)
    );
    for (i, v) in report.variants.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        let mut solved: Vec<_> =
            v.solves.iter().filter(|r| r.verdict.class() != Class::Unknown).collect();
        solved.sort_by(|a, b| a.mass_kg.total_cmp(&b.mass_kg));
        let mut d = String::new();
        for r in &solved {
            let _ = write!(
                d,
                "{}{:.2},{:.2}",
                if d.is_empty() { "M" } else { " L" },
                f.sx(r.mass_kg),
                f.sy(usage(r))
            );
        }
        if !d.is_empty() {
            let _ =
                writeln!(s, r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="1.3"/>"#);
        }
        for r in &v.solves {
            let (verdict, fill) = match r.verdict {
                Verdict::Liftable => ("liftable", color),
                Verdict::NotLiftable { .. } => ("not_liftable", "white"),
                Verdict::Unknown { .. } => ("unknown", "none"),
            };
            let dash = if verdict == "unknown" { r#" stroke-dasharray="1,1""# } else { "" };
            let _ = writeln!(
                s,
                r#"<circle data-variant="{}" data-mass-kg="{}" data-force-ratio="{}" data-speed-ratio="{}" data-usage="{}" data-verdict="{verdict}" cx="{:.2}" cy="{:.2}" r="3" fill="{fill}" stroke="{color}"{dash}/>"#,
                v.variant.name(),
                r.mass_kg,
                r.peak_force_ratio,
                r.peak_speed_ratio,
                usage(r),
                f.sx(r.mass_kg),
                f.sy(usage(r))
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" fill="{color}" font-size="10">{}</text>"#,
            f.x0 + 6.0,
            f.y0 + 13.0 + 12.0 * i as f64,
            v.variant.name()
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" font-size="9">filled: liftable, open: not liftable, dotted: solver did not converge</text>"#,
        f.x0 + 6.0,
        f.y1 - 6.0
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let (first, step, n) = ticks(0.0, 33.6);
        assert_eq!((first, step, n), (0.0, 10.0, 4));
        let (first, step, n) = ticks(0.0, 1.1);
        assert_eq!((first, step), (0.0, 0.2));
        assert_eq!(n, 6);
        assert_eq!(fmt_tick(0.4, 0.2), "0.4");
        assert_eq!(fmt_tick(20.0, 10.0), "20");
    }
}
