//! Minimal SVG plots of a trajectory: actuator efforts and speeds against their limits (like the
//! paper's Fig. 9), tracked frame positions against targets, and the loop residual per knot.
//!
//! The entry point here is [`write_plots`]; [`small_multiples`] draws any set of panels.

use crate::ocp::{LiftProblem, Trajectory};
use std::fmt::Write;
use std::path::Path;

/// One curve of a panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Dashed (limits and targets) or solid.
    pub dashed: bool,
}

/// One panel of a figure.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Logarithmic ordinate (values <= 0 are clipped to the smallest positive one).
    pub log_y: bool,
}

const COLORS: [&str; 6] = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf"];

/// An SVG figure with `panels` on a grid of `cols` columns.
pub fn small_multiples(title: &str, x_label: &str, panels: &[Panel], cols: usize) -> String {
    let cols = cols.max(1);
    let (pw, ph) = (300.0, 190.0);
    let rows = panels.len().div_ceil(cols).max(1);
    let (w, h) = (pw * cols as f64 + 20.0, ph * rows as f64 + 50.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="10">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="20" font-size="14" text-anchor="middle">{}</text>"#,
        w / 2.0,
        esc(title)
    );
    for (i, p) in panels.iter().enumerate() {
        let (ox, oy) = (10.0 + pw * (i % cols) as f64, 35.0 + ph * (i / cols) as f64);
        panel(&mut s, p, ox, oy, pw, ph, x_label);
    }
    s.push_str("</svg>\n");
    s
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn panel(s: &mut String, p: &Panel, ox: f64, oy: f64, pw: f64, ph: f64, x_label: &str) {
    let (l, r, t, b) = (48.0, 8.0, 18.0, 30.0);
    let (x0, x1, y0, y1) = (ox + l, ox + pw - r, oy + t, oy + ph - b);
    let tf = |v: f64| if p.log_y { v.abs().max(1e-300).log10() } else { v };
    let finite = |v: &f64| v.is_finite();
    let xs: Vec<f64> = p.series.iter().flat_map(|c| c.x.iter().copied()).filter(finite).collect();
    let ys: Vec<f64> =
        p.series.iter().flat_map(|c| c.y.iter().map(|&v| tf(v))).filter(finite).collect();
    let (mut xmin, mut xmax) = minmax(&xs);
    let (mut ymin, mut ymax) = minmax(&ys);
    if xmax <= xmin {
        xmax = xmin + 1.0;
        xmin -= 0.0;
    }
    if ymax <= ymin {
        let d = if ymin.abs() > 0.0 { 0.1 * ymin.abs() } else { 1.0 };
        ymin -= d;
        ymax += d;
    }
    let pad = 0.05 * (ymax - ymin);
    let (ymin, ymax) = (ymin - pad, ymax + pad);
    let sx = |v: f64| x0 + (v - xmin) / (xmax - xmin) * (x1 - x0);
    let sy = |v: f64| y1 - (tf(v) - ymin) / (ymax - ymin) * (y1 - y0);
    let _ = writeln!(
        s,
        r##"<rect x="{x0}" y="{y0}" width="{}" height="{}" fill="none" stroke="#888"/>"##,
        x1 - x0,
        y1 - y0
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle" font-size="11">{}</text>"#,
        (x0 + x1) / 2.0,
        oy + 12.0,
        esc(&p.title)
    );
    for k in 0..=4 {
        let fy = ymin + (ymax - ymin) * k as f64 / 4.0;
        let py = y1 - (y1 - y0) * k as f64 / 4.0;
        let label = if p.log_y { format!("1e{:.0}", fy) } else { format!("{:.3}", fy) };
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="end">{label}</text>"#,
            x0 - 3.0,
            py + 3.0
        );
        let fx = xmin + (xmax - xmin) * k as f64 / 4.0;
        let px = x0 + (x1 - x0) * k as f64 / 4.0;
        let _ =
            writeln!(s, r#"<text x="{px}" y="{}" text-anchor="middle">{fx:.2}</text>"#, y1 + 12.0);
    }
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
        (x0 + x1) / 2.0,
        y1 + 24.0,
        esc(x_label)
    );
    for (c, series) in p.series.iter().enumerate() {
        let color = COLORS[c % COLORS.len()];
        let mut d = String::new();
        for (&x, &y) in series.x.iter().zip(&series.y) {
            if x.is_finite() && tf(y).is_finite() {
                let _ =
                    write!(d, "{}{:.2},{:.2}", if d.is_empty() { "M" } else { " L" }, sx(x), sy(y));
            }
        }
        let dash = if series.dashed { r#" stroke-dasharray="4,3""# } else { "" };
        let _ =
            writeln!(s, r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="1.3"{dash}/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" fill="{color}" font-size="9">{}</text>"#,
            x0 + 4.0,
            y0 + 10.0 + 10.0 * c as f64,
            esc(&series.label)
        );
    }
}

fn minmax(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    }
}

fn limit_series(label: &str, t: &[f64], value: f64) -> Option<Series> {
    value.is_finite().then(|| Series {
        label: label.into(),
        x: t.to_vec(),
        y: vec![value; t.len()],
        dashed: true,
    })
}

/// Writes `actuator_efforts.svg`, `actuator_speeds.svg`, `tracking.svg` and
/// `loop_residual.svg` into `dir`.
pub fn write_plots(dir: &Path, problem: &LiftProblem, traj: &Trajectory) -> std::io::Result<()> {
    let model = &problem.model;
    let b = &problem.bounds;
    let t_int: Vec<f64> = traj.t[..traj.u.len()].to_vec();
    let mut efforts = Vec::new();
    let mut speeds = Vec::new();
    for (a, &j) in model.active_joints().iter().enumerate() {
        let name = &model.joints()[j].name;
        let mut s = vec![Series {
            label: "u".into(),
            x: t_int.clone(),
            y: traj.u.iter().map(|r| r[a]).collect(),
            dashed: false,
        }];
        s.extend(limit_series("limit", &t_int, b.u_upper[a]));
        s.extend(limit_series("", &t_int, b.u_lower[a]));
        efforts.push(Panel { title: name.clone(), series: s, log_y: false });
        let mut s = vec![Series {
            label: "v".into(),
            x: traj.t.clone(),
            y: traj.v.iter().map(|r| r[j]).collect(),
            dashed: false,
        }];
        s.extend(limit_series("limit", &traj.t, b.v_upper[j]));
        s.extend(limit_series("", &traj.t, b.v_lower[j]));
        speeds.push(Panel { title: name.clone(), series: s, log_y: false });
    }
    std::fs::write(
        dir.join("actuator_efforts.svg"),
        small_multiples(
            &format!("{}: actuator efforts (N or N m) and limits", traj.problem),
            "t (s)",
            &efforts,
            3,
        ),
    )?;
    std::fs::write(
        dir.join("actuator_speeds.svg"),
        small_multiples(
            &format!("{}: actuator speeds (m/s or rad/s) and limits", traj.problem),
            "t (s)",
            &speeds,
            3,
        ),
    )?;
    let mut data = model.create_data();
    let mut frames = Vec::new();
    for f in &problem.frames {
        let mut p = vec![Vec::new(); 3];
        for q in &traj.q {
            if crate::algorithms::forward_kinematics(model, &mut data, q).is_ok() {
                let x = crate::algorithms::frame_placement(model, &data, f.frame).translation;
                for (c, pc) in p.iter_mut().enumerate() {
                    pc.push(x[c]);
                }
            }
        }
        for (c, axis) in ["x", "y", "z"].iter().enumerate() {
            let mut s = vec![Series {
                label: format!("{axis} (m)"),
                x: traj.t.clone(),
                y: p[c].clone(),
                dashed: false,
            }];
            s.extend(limit_series("target", &traj.t, f.target[c]));
            frames.push(Panel { title: format!("{} {axis}", f.name), series: s, log_y: false });
        }
    }
    std::fs::write(
        dir.join("tracking.svg"),
        small_multiples(
            &format!("{}: tracked frames and targets", traj.problem),
            "t (s)",
            &frames,
            3,
        ),
    )?;
    let residual = Panel {
        title: "max |phi(q_k)| (m)".into(),
        series: vec![Series {
            label: "loop residual".into(),
            x: traj.t.clone(),
            y: traj.loop_residual.clone(),
            dashed: false,
        }],
        log_y: true,
    };
    std::fs::write(
        dir.join("loop_residual.svg"),
        small_multiples(
            &format!("{}: loop-closure residual per knot", traj.problem),
            "t (s)",
            &[residual],
            1,
        ),
    )?;
    Ok(())
}
