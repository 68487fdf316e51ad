//! What `sqp-solve capacity` writes: `capacity.json` (every solve), `capacity.md` (the tables),
//! `capacity.svg` ([`super::capacity_figure`]), and per variant the plan at its capacity
//! (`<variant>/`) and at the bracket's upper end (`<variant>-above/`), in the format of
//! `sqp-solve solve --out`.
//!
//! The entry point here is [`capacity_markdown`]; [`progress_line`] is the line printed per
//! solve; [`super::output::write_capacity_outputs`] writes the files.

use crate::study::{
    CapacityJudge, CapacityPlan, CapacityReport, Class, Resolution, SolveRecord, VariantCapacity,
    Verdict,
};
use std::fmt::Write;

/// The plans a report writes, with their subdirectory names: `<variant>` at each capacity and
/// `<variant>-above` at the bracket's upper end.
pub fn plans(report: &CapacityReport) -> Vec<(String, &CapacityPlan)> {
    let mut out = Vec::new();
    for v in &report.variants {
        let name = v.variant.name();
        if let Some(p) = &v.plan {
            out.push((name.to_string(), p));
        }
        if let Some(p) = &v.plan_above {
            out.push((format!("{name}-above"), p));
        }
    }
    out
}

fn kg(m: Option<f64>) -> String {
    m.map_or("-".into(), |m| format!("{m:.2}"))
}

/// The verdict in words.
pub fn verdict_text(v: &Verdict) -> String {
    match v {
        Verdict::Liftable => "liftable".into(),
        Verdict::NotLiftable { reasons } => format!(
            "not liftable: {}",
            reasons.iter().map(|r| r.to_string()).collect::<Vec<_>>().join("; ")
        ),
        Verdict::Unknown { cause } => format!("unknown (solver: {cause})"),
    }
}

/// The bracket in words: `[31.25, 31.50) kg`, with what is known at its ends.
pub fn bracket_text(v: &VariantCapacity) -> String {
    let upper = match (v.upper_kg, v.upper_class) {
        (Some(u), Some(Class::Unknown)) => format!("{u:.2} (unknown)"),
        (Some(u), _) => format!("{u:.2}"),
        (None, _) => "-".into(),
    };
    let what = match v.resolution {
        Resolution::Resolved => "capacity bracketed to the tolerance",
        Resolution::UnknownAbove => {
            "the solver did not converge at the upper end: capacity at least the lower end"
        }
        Resolution::RangeTop => "liftable at the top of the range: capacity at least that",
        Resolution::NoneLiftable => "not liftable at the bottom of the range",
        Resolution::UnknownBelow => "the solver did not converge at the bottom of the range",
        Resolution::BudgetExhausted => "solve budget exhausted before the bracket closed",
    };
    format!("[{}, {upper}]: {what}", kg(v.capacity_kg))
}

/// One line per solve, as printed during the search.
pub fn progress_line(r: &SolveRecord) -> String {
    let from = r.warm_start_from_kg.map_or("default guess".into(), |m| {
        format!("{m:.2} kg{}", if r.warm_multipliers { " (with multipliers)" } else { "" })
    });
    let free = r.free_limit_ratio.map_or(String::new(), |f| format!(", free limits {f:.4}"));
    format!(
        "capacity {:<11} #{:<2} {:<11} {:>7.2} kg from {from}: {} {} it {:.1} s, target {:.2} mm, violation {:.1e}, peak force {:.3} ({}), speed {:.3} ({}){free} -> {}; bracket [{}, {}]",
        r.variant.name(),
        r.solve,
        format!("{:?}", r.phase).to_lowercase(),
        r.mass_kg,
        solver_text(r),
        r.iterations,
        r.time_s,
        r.max_tracking_error_m * 1e3,
        r.max_violation,
        r.peak_force_ratio,
        r.peak_force_actuator,
        r.peak_speed_ratio,
        r.peak_speed_actuator,
        verdict_text(&r.verdict),
        kg(r.bracket_liftable_kg),
        kg(r.bracket_upper_kg),
    )
}

/// `ipm: solved`, with a first attempt: `sqp: max_iterations (80 it) -> ipm: solved`.
fn solver_text(r: &SolveRecord) -> String {
    let this = format!("{}: {}", r.solver, r.status);
    match &r.first_attempt {
        Some(f) => format!("{}: {} ({} it) -> {this}", f.solver, f.status, f.iterations),
        None => this,
    }
}

/// The tables as Markdown: one row per variant, then every solve.
pub fn capacity_markdown(report: &CapacityReport) -> String {
    let mut s = String::new();
    let range = match report.mass_range.to {
        Some(to) => format!("{:.2} to {to:.2} kg", report.mass_range.from),
        None => format!("from {:.2} kg up", report.mass_range.from),
    };
    let executable = match report.judge {
        CapacityJudge::Executable => {
            "every actuator within its force, speed and stroke limits in actuator space, imposed \
             or not (judge `executable`)"
        }
        CapacityJudge::Imposed => {
            "a tree plan executable in actuator space, a full-model plan within the limits its \
             problem imposes only (judge `imposed`)"
        }
    };
    let _ = writeln!(
        s,
        "Payload capacity for `{}` (every payload of {} gets the mass; liftable: solved, targets \
         within {:.1} mm, {executable}; masses {range}, tolerance {:.2} kg; solver \
         {}, at most {} iterations per solve; {} solves in {:.0} s on {} threads)\n",
        report.problem,
        report.payload_frames.join(", "),
        report.target_tolerance_m * 1e3,
        report.tolerance_kg,
        report.solver.name(),
        report.max_iter,
        report.total_solves,
        report.wall_time_s,
        report.threads
    );
    s += "| variant | capacity (kg per payload) | bracket | limited by (at the upper end) | at capacity: peak force / limit | at capacity: effort bounds active (intervals) | at capacity: target error (mm) | solves | unknown | time (s) |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|\n";
    for v in &report.variants {
        let at = v.plan.as_ref().map(|p| &p.record);
        let limited = if v.limited_by.is_empty() {
            "-".to_string()
        } else {
            v.limited_by.iter().map(|r| r.to_string()).collect::<Vec<_>>().join("; ")
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {limited} | {} | {} | {} | {} | {} | {:.1} |",
            v.variant.name(),
            kg(v.capacity_kg),
            bracket_text(v),
            at.map_or("-".into(), |r| format!(
                "{:.3} ({})",
                r.peak_force_ratio, r.peak_force_actuator
            )),
            at.map_or("-".into(), |r| {
                r.saturated
                    .iter()
                    .map(|a| format!("{} ({})", a.name, a.intervals))
                    .collect::<Vec<_>>()
                    .join(", ")
            }),
            at.map_or("-".into(), |r| format!("{:.2}", r.max_tracking_error_m * 1e3)),
            v.solves.len(),
            v.solves.iter().filter(|r| r.verdict.class() == Class::Unknown).count(),
            v.wall_time_s
        );
    }
    for v in &report.variants {
        let _ = writeln!(s, "\n### {}\n", v.variant.name());
        s += "| # | phase | mass (kg) | start from (kg) | solver: status | iterations | time (s) | objective | target error (mm) | peak force / limit | peak speed / limit | executable | verdict |\n";
        s += "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for r in &v.solves {
            let _ = writeln!(
                s,
                "| {} | {} | {:.2} | {} | {} | {} | {:.2} | {:.6} | {:.2} | {:.3} ({}) | {:.3} ({}) | {} | {} |",
                r.solve,
                format!("{:?}", r.phase).to_lowercase(),
                r.mass_kg,
                r.warm_start_from_kg.map_or("default".into(), |m| format!(
                    "{m:.2}{}",
                    if r.warm_multipliers { " (with multipliers)" } else { "" }
                )),
                solver_text(r),
                r.iterations,
                r.time_s,
                r.objective,
                r.max_tracking_error_m * 1e3,
                r.peak_force_ratio,
                r.peak_force_actuator,
                r.peak_speed_ratio,
                r.peak_speed_actuator,
                if r.executable { "yes" } else { "no" },
                verdict_text(&r.verdict)
            );
        }
    }
    s
}
