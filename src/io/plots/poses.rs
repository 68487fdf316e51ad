//! `poses.svg`: the robot at the start, the middle and the end of a plan, in front and side views
//! (the paper's Figs. 6 and 8), drawn from the model alone (no meshes).
//!
//! The entry point here is [`poses_svg`]. Links are capsules from joint to joint (every URDF joint
//! joins its parent link's origin to its child link's origin); each loop closure adds the segment
//! from its reference link to the closure point, so the four-bars and parallel platforms appear
//! closed, and a ring marks the closure point. Linear actuators are coloured by |force| / limit at
//! that knot. Targets are red circles, payloads black discs, and the tracked frames' paths over
//! the whole plan are dotted. Both views use one scale (metres on the axes, equal aspect ratio).

use super::axis::Ticks;
use super::svg::esc;
use crate::algorithms::{forward_kinematics, frame_placement};
use crate::io::scene::{
    bodies, force_ratio, loop_points, payload_points, point, ratio_rgb, segments, Segment,
};
use crate::ocp::{ActuatorPlan, LiftProblem};
use nalgebra::Vector3;
use std::fmt::Write;

/// Largest capsule radius (m), for the bounds.
const LINK_RADIUS: f64 = 0.013;
/// Radius of a target circle (m).
const TARGET_RADIUS: f64 = 0.03;
/// Plot area of one panel (px).
const PLOT_W: f64 = 340.0;
/// Margin around the drawing (m).
const PAD: f64 = 0.04;

/// A view: the screen axes as functions of a world point, and the depth (larger is nearer).
#[derive(Clone, Copy)]
struct View {
    name: &'static str,
    /// Horizontal axis label.
    h_label: &'static str,
    project: fn(&Vector3<f64>) -> (f64, f64, f64),
}

/// Front view: looking at the robot's front (from +x), its left (+y) on the right.
/// Side view: from the robot's right (-y), forward (+x) to the right.
const VIEWS: [View; 2] = [
    View {
        name: "front",
        h_label: "y (m), robot's left to the right",
        project: |p| (-p.y, p.z, p.x),
    },
    View { name: "side", h_label: "x (m), forward to the right", project: |p| (p.x, p.z, -p.y) },
];

/// World points of one drawn knot.
struct Pose {
    knot: usize,
    t: f64,
    /// Segment end points and, for actuators, |force| / limit.
    segments: Vec<(Vector3<f64>, Vector3<f64>, Option<f64>)>,
    /// Loop closure points.
    closures: Vec<Vector3<f64>>,
    /// Payload centres and masses.
    payloads: Vec<(Vector3<f64>, f64)>,
    /// Attachment points of each heavy body (see [`crate::io::scene::bodies`]).
    hulls: Vec<Vec<Vector3<f64>>>,
}

/// Convex hull of 2D points (Andrew's monotone chain), counter-clockwise.
fn convex_hull(mut p: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let points: Box<dyn Iterator<Item = &(f64, f64)>> =
            if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for &q in points {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

fn pose(problem: &LiftProblem, plan: &ActuatorPlan, segs: &[Segment], knot: usize) -> Option<Pose> {
    let model = problem.full_model();
    let mut data = model.create_data();
    forward_kinematics(model, &mut data, plan.q.get(knot)?.as_slice()).ok()?;
    let segments = segs
        .iter()
        .map(|s| {
            let ratio = s.actuator.and_then(|a| force_ratio(problem, plan, a, knot));
            (point(model, &data, &s.from), point(model, &data, &s.to), ratio)
        })
        .collect();
    let closures = loop_points(model, &data).into_iter().map(|(p, _)| p).collect();
    let payloads = payload_points(problem, &data);
    let hulls = bodies(model)
        .iter()
        .map(|b| b.points.iter().map(|p| point(model, &data, p)).collect())
        .collect();
    Some(Pose { knot, t: *plan.t.get(knot)?, segments, closures, payloads, hulls })
}

/// Paths of the tracked frames over every knot, and their targets.
fn tracked(problem: &LiftProblem, plan: &ActuatorPlan) -> Vec<(Vec<Vector3<f64>>, Vector3<f64>)> {
    let model = problem.full_model();
    let mut data = model.create_data();
    let frames: Vec<Option<usize>> =
        problem.frames.iter().map(|f| model.frame_index(&f.name).ok()).collect();
    let mut paths: Vec<Vec<Vector3<f64>>> =
        frames.iter().map(|_| Vec::with_capacity(plan.q.len())).collect();
    for q in &plan.q {
        if forward_kinematics(model, &mut data, q.as_slice()).is_err() {
            continue;
        }
        for (path, f) in paths.iter_mut().zip(&frames) {
            if let Some(f) = f {
                path.push(frame_placement(model, &data, *f).translation);
            }
        }
    }
    paths.into_iter().zip(problem.frames.iter().map(|f| f.target)).collect()
}

/// SVG colour of an actuator at |force| / limit `r`.
fn ratio_color(r: Option<f64>) -> String {
    let [r, g, b] = ratio_rgb(r);
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// Screen bounds (min_h, max_h, min_v, max_v) of everything drawn in `view`.
fn bounds(view: View, poses: &[Pose], tracked: &[(Vec<Vector3<f64>>, Vector3<f64>)]) -> [f64; 4] {
    let mut b = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
    let mut add = |p: &Vector3<f64>, pad: f64| {
        let (h, v, _) = (view.project)(p);
        b = [b[0].min(h - pad), b[1].max(h + pad), b[2].min(v - pad), b[3].max(v + pad)];
    };
    for pose in poses {
        for (a, c, _) in &pose.segments {
            add(a, LINK_RADIUS);
            add(c, LINK_RADIUS);
        }
        for (c, mass) in &pose.payloads {
            add(c, payload_radius(*mass));
        }
    }
    for (path, target) in tracked {
        path.iter().for_each(|p| add(p, 0.0));
        add(target, TARGET_RADIUS);
    }
    [b[0] - PAD, b[1] + PAD, b[2] - PAD, b[3] + PAD]
}

/// Radius of a payload disc (m): 35 mm for 7.5 kg, growing with the cube root of the mass.
fn payload_radius(mass: f64) -> f64 {
    0.035 * (mass / 7.5).cbrt()
}

/// The SVG of the start, middle and end poses of `plan` on `problem.full_model()`.
pub fn poses_svg(title: &str, problem: &LiftProblem, plan: &ActuatorPlan) -> String {
    let segs = segments(problem.full_model());
    let n = plan.q.len().saturating_sub(1);
    let poses: Vec<Pose> =
        [0, n / 2, n].iter().filter_map(|&k| pose(problem, plan, &segs, k)).collect();
    let tracked = tracked(problem, plan);
    // One scale for every panel: metres per pixel from the widest view.
    let ticks: Vec<(Ticks, Ticks)> = VIEWS
        .iter()
        .map(|&v| {
            let b = bounds(v, &poses, &tracked);
            (Ticks::inside(b[0], b[1], 5), Ticks::inside(b[2], b[3], 6))
        })
        .collect();
    let scale = ticks.iter().map(|(h, _)| PLOT_W / (h.hi - h.lo)).fold(f64::INFINITY, f64::min);
    let (l, r, t, b) = (58.0, 16.0, 26.0, 44.0);
    let pw = PLOT_W + l + r;
    let heights: Vec<f64> = ticks.iter().map(|(_, v)| (v.hi - v.lo) * scale).collect();
    let header = 64.0;
    let w = 16.0 + pw * poses.len().max(1) as f64;
    let h = header + heights.iter().map(|ph| ph + t + b).sum::<f64>() + 8.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif" font-size="11">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="22" font-size="15" font-weight="bold" text-anchor="middle">{}</text>"#,
        w / 2.0,
        esc(title)
    );
    legend(&mut s, w / 2.0, 46.0);
    let mut oy = header;
    for (vi, &view) in VIEWS.iter().enumerate() {
        let (ht, vt) = &ticks[vi];
        for (pi, p) in poses.iter().enumerate() {
            let ox = 8.0 + pw * pi as f64 + l;
            let frame = PanelFrame { x0: ox, y0: oy + t, scale, h: ht, v: vt };
            let label = match pi {
                0 => "start",
                1 if poses.len() == 3 => "middle",
                _ => "end",
            };
            let _ = writeln!(
                s,
                r#"<g data-view="{}" data-knot="{}" data-t="{}">"#,
                view.name, p.knot, p.t
            );
            let _ = writeln!(
                s,
                r#"<text x="{ox:.1}" y="{:.1}" font-size="12" font-weight="bold">{} view, {label} (t = {:.2} s, knot {})</text>"#,
                oy + 17.0,
                capitalize(view.name),
                p.t,
                p.knot
            );
            axes(&mut s, &frame, view, vi + 1 == VIEWS.len());
            draw_pose(&mut s, &frame, view, p, &tracked, &segs);
            let _ = writeln!(s, "</g>");
        }
        oy += heights[vi] + t + b;
    }
    s.push_str("</svg>\n");
    s
}

/// A `poses.svg` saying why the poses cannot be drawn.
pub fn unavailable_svg(reason: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"900\" height=\"60\" font-family=\"sans-serif\" font-size=\"13\">\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/><text x=\"10\" y=\"34\">poses not drawn: the plan \
         cannot be assembled on the full model: {}</text></svg>\n",
        esc(reason)
    )
}

fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    c.next().map(|f| f.to_uppercase().collect::<String>() + c.as_str()).unwrap_or_default()
}

/// Where a panel's plot area is and how world metres map to it.
struct PanelFrame<'a> {
    x0: f64,
    y0: f64,
    /// Pixels per metre.
    scale: f64,
    h: &'a Ticks,
    v: &'a Ticks,
}

impl PanelFrame<'_> {
    fn px(&self, h: f64, v: f64) -> (f64, f64) {
        (self.x0 + (h - self.h.lo) * self.scale, self.y0 + (self.v.hi - v) * self.scale)
    }
    fn size(&self) -> (f64, f64) {
        ((self.h.hi - self.h.lo) * self.scale, (self.v.hi - self.v.lo) * self.scale)
    }
}

fn legend(s: &mut String, cx: f64, y: f64) {
    let x = cx - 330.0;
    let _ = writeln!(
        s,
        r##"<g class="legend"><line x1="{x:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#3b4a5a" stroke-width="9" stroke-linecap="round"/><line x1="{x:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#aebccb" stroke-width="6" stroke-linecap="round"/><text x="{:.1}" y="{y:.1}">link</text>"##,
        y - 4.0,
        x + 24.0,
        y - 4.0,
        y - 4.0,
        x + 24.0,
        y - 4.0,
        x + 34.0
    );
    let x = x + 72.0;
    let _ = writeln!(
        s,
        r##"<defs><linearGradient id="ratio"><stop offset="0" stop-color="{}"/><stop offset="0.7" stop-color="{}"/><stop offset="1" stop-color="{}"/></linearGradient></defs><rect x="{x:.1}" y="{:.1}" width="60" height="8" fill="url(#ratio)" stroke="#333" stroke-width="0.5"/><text x="{:.1}" y="{y:.1}">linear actuator, |force| / limit 0 to 1</text>"##,
        ratio_color(Some(0.0)),
        ratio_color(Some(0.7)),
        ratio_color(Some(1.0)),
        y - 8.0,
        x + 66.0
    );
    let x = x + 300.0;
    let _ = writeln!(
        s,
        r##"<circle cx="{:.1}" cy="{:.1}" r="4" fill="none" stroke="#008080" stroke-width="1.5"/><text x="{:.1}" y="{y:.1}">loop closure</text><circle cx="{:.1}" cy="{:.1}" r="6" fill="#d7191c" fill-opacity="0.25" stroke="#d7191c" stroke-width="1.5"/><text x="{:.1}" y="{y:.1}">target</text><circle cx="{:.1}" cy="{:.1}" r="5" fill="#111"/><text x="{:.1}" y="{y:.1}">payload (kg)</text><line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#0072B2" stroke-width="1.5" stroke-dasharray="2,3"/><text x="{:.1}" y="{y:.1}">tracked frame path</text></g>"##,
        x + 4.0,
        y - 4.0,
        x + 12.0,
        x + 100.0,
        y - 4.0,
        x + 110.0,
        x + 160.0,
        y - 4.0,
        x + 170.0,
        x + 248.0,
        y - 4.0,
        x + 272.0,
        y - 4.0,
        x + 278.0
    );
}

fn axes(s: &mut String, f: &PanelFrame, view: View, with_label: bool) {
    let (w, h) = f.size();
    let _ = writeln!(
        s,
        r##"<rect x="{:.1}" y="{:.1}" width="{w:.1}" height="{h:.1}" fill="#fbfbfb" stroke="#555"/>"##,
        f.x0, f.y0
    );
    // The front view's horizontal axis is -y: its labels are the y values.
    let sign = if view.name == "front" { -1.0 } else { 1.0 };
    for &v in &f.h.values {
        let (px, _) = f.px(v, f.v.lo);
        let _ = writeln!(
            s,
            r##"<line x1="{px:.1}" y1="{:.1}" x2="{px:.1}" y2="{:.1}" stroke="#e4e4e4"/><text x="{px:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            f.y0,
            f.y0 + h,
            f.y0 + h + 14.0,
            f.h.label(sign * v)
        );
    }
    for &v in &f.v.values {
        let (_, py) = f.px(f.h.lo, v);
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{py:.1}" x2="{:.1}" y2="{py:.1}" stroke="#e4e4e4"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            f.x0,
            f.x0 + w,
            f.x0 - 4.0,
            py + 4.0,
            f.v.label(v)
        );
    }
    let ymid = f.y0 + h / 2.0;
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{ymid:.1}" text-anchor="middle" transform="rotate(-90 {:.1} {ymid:.1})">z (m)</text>"#,
        f.x0 - 44.0,
        f.x0 - 44.0
    );
    if with_label || view.name == "front" {
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            f.x0 + w / 2.0,
            f.y0 + h + 30.0,
            view.h_label
        );
    }
}

/// Long: one pose's SVG elements in paint order (hulls, segments, closures, payloads, targets).
fn draw_pose(
    s: &mut String,
    f: &PanelFrame,
    view: View,
    p: &Pose,
    tracked: &[(Vec<Vector3<f64>>, Vector3<f64>)],
    segs: &[Segment],
) {
    // Far to near: segments (i < n) and body hulls (i >= n).
    let n = p.segments.len();
    let mut order: Vec<usize> = (0..n + p.hulls.len()).collect();
    let depth = |i: usize| match p.segments.get(i) {
        Some((a, b, _)) => 0.5 * ((view.project)(a).2 + (view.project)(b).2),
        None => {
            let h = &p.hulls[i - n];
            h.iter().map(|q| (view.project)(q).2).sum::<f64>() / h.len().max(1) as f64
        }
    };
    order.sort_by(|&i, &j| depth(i).total_cmp(&depth(j)));
    let line = |a: &Vector3<f64>, b: &Vector3<f64>| {
        let (ah, av, _) = (view.project)(a);
        let (bh, bv, _) = (view.project)(b);
        let (x1, y1) = f.px(ah, av);
        let (x2, y2) = f.px(bh, bv);
        format!(r#"x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}""#)
    };
    for i in order {
        if i >= n {
            let screen = p.hulls[i - n].iter().map(|q| {
                let (h, v, _) = (view.project)(q);
                f.px(h, v)
            });
            let hull = convex_hull(screen.collect());
            let points: Vec<String> = hull.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
            let _ = writeln!(
                s,
                r##"<polygon points="{}" fill="#c9d3de" stroke="#3b4a5a" stroke-width="1.2" stroke-linejoin="round"/>"##,
                points.join(" ")
            );
            continue;
        }
        let (a, b, ratio) = &p.segments[i];
        if (a - b).norm() < 1e-4 {
            continue;
        }
        let name = esc(&segs[i].name);
        let xy = line(a, b);
        let wpx = 2.0 * segs[i].radius() * f.scale;
        if segs[i].actuator.is_some() {
            let _ = writeln!(
                s,
                r##"<line {xy} stroke="#222" stroke-width="{:.1}" stroke-linecap="round"/><line {xy} stroke="{}" stroke-width="{:.1}" stroke-linecap="round" data-actuator="{name}" data-force-ratio="{}"/>"##,
                wpx + 2.0,
                ratio_color(*ratio),
                wpx,
                ratio.map_or("null".to_string(), |r| format!("{r}"))
            );
        } else {
            let _ = writeln!(
                s,
                r##"<line {xy} stroke="#3b4a5a" stroke-width="{:.1}" stroke-linecap="round"/><line {xy} stroke="#aebccb" stroke-width="{:.1}" stroke-linecap="round" data-link="{name}"/>"##,
                wpx + 2.0,
                (wpx - 1.0).max(1.0)
            );
        }
    }
    let circle = |c: &Vector3<f64>| {
        let (h, v, _) = (view.project)(c);
        f.px(h, v)
    };
    for c in &p.closures {
        let (x, y) = circle(c);
        let _ = writeln!(
            s,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="3.5" fill="none" stroke="#008080" stroke-width="1.5"/>"##
        );
    }
    for (c, mass) in &p.payloads {
        let (x, y) = circle(c);
        let r = payload_radius(*mass) * f.scale;
        let _ = writeln!(
            s,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="#111" data-mass="{mass}"/>"##
        );
        // The mass (kg) inside the disc, never over a target or a link; in the front view only:
        // in the side view the two hands' payloads coincide.
        if view.name == "front" {
            let _ = writeln!(
                s,
                r#"<text x="{x:.1}" y="{:.1}" font-size="9" fill="white" text-anchor="middle">{mass}</text>"#,
                y + 3.0
            );
        }
    }
    for (path, target) in tracked {
        let mut d = String::new();
        for q in path {
            let (x, y) = circle(q);
            let _ = write!(d, "{}{x:.1},{y:.1}", if d.is_empty() { "M" } else { " L" });
        }
        let _ = writeln!(
            s,
            r##"<path d="{d}" fill="none" stroke="#0072B2" stroke-width="1.5" stroke-dasharray="2,3"/>"##
        );
        let (x, y) = circle(target);
        let _ = writeln!(
            s,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="{:.1}" fill="#d7191c" fill-opacity="0.25" stroke="#d7191c" stroke-width="1.5" data-target="{} {} {}"/>"##,
            TARGET_RADIUS * f.scale,
            target.x,
            target.y,
            target.z
        );
    }
}
