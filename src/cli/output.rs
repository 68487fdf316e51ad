//! What a solve prints: the summary on stderr ([`print_summary`]) and, for a tree plan, its
//! verdict in actuator space ([`print_mapped`]). The files are written by the
//! library ([`hybrid_trajopt::io::output`]: staged, then moved into place).

use anyhow::Result;
use hybrid_trajopt::ocp::compare::evaluate;
use hybrid_trajopt::ocp::{LiftProblem, OcpResult, SolveStatus, Summary};
use hybrid_trajopt::sqp::SqpSettings;

/// A tree plan mapped into actuator space, in one line: whether the real actuators could
/// execute it.
pub fn print_mapped(problem: &LiftProblem, r: &OcpResult) -> Result<()> {
    let row = evaluate(problem, r)?;
    eprintln!(
        "  mapped into actuator space: max force/limit {:.3} ({} @ {}), max speed/limit {:.3} \
         ({}), stroke violation {:.2} mm: {}",
        row.max_force_ratio,
        row.max_force_actuator,
        row.max_force_knot,
        row.max_speed_ratio,
        row.max_speed_actuator,
        row.max_stroke_violation * 1e3,
        if row.executable { "executable" } else { "NOT executable by the actuators" }
    );
    Ok(())
}

/// Prints the summary of a solve to stderr: status, violations, tracking errors, actuator usage,
/// the limits at their bounds, and for a solve that did not converge what the best iterate is.
pub fn print_summary(s: &Summary) {
    eprintln!(
        "\n{} ({}): {} after {} iterations, {:.2} s; objective {:.6e}",
        s.problem, s.variant, s.status, s.iterations, s.wall_time_s, s.objective
    );
    let cv: Vec<String> =
        s.constraint_violation.iter().map(|(k, v)| format!("{k} {v:.2e}")).collect();
    eprintln!("  max constraint violation: {}", cv.join(", "));
    for (f, e) in &s.tracking_error {
        eprintln!("  final tracking error {f}: {:.3} mm", e * 1000.0);
    }
    for a in &s.actuators {
        let r = |x: Option<f64>| x.map_or("-".to_string(), |x| format!("{:.3}", x));
        eprintln!(
            "  {:<16} max |u|/limit {:>6}  max |v|/limit {:>6}",
            a.name,
            r(a.effort_ratio),
            r(a.speed_ratio)
        );
    }
    eprintln!("  loop residual max: {:.2e} m", s.loop_residual_max);
    print_active_limits(s);
    for w in &s.warnings {
        eprintln!("  WARNING: {w}");
    }
    match s.status {
        SolveStatus::Solved => {}
        SolveStatus::AcceptableSolved | SolveStatus::Acceptable => eprintln!(
            "  ACCEPTABLE ({}): converged to the acceptable tolerances (the settings' \
             acceptable_*), not to the strict ones; the trajectory is usable, exit code 0",
            s.status
        ),
        SolveStatus::LocallyInfeasible if s.solver.infeasibility.is_some() => {
            let verdict = s.solver.infeasibility.as_ref().map_or("", |v| v.message.as_str());
            eprintln!(
                "  NOT SOLVED (locally_infeasible): the trajectory written is the point where the \
                 violation is stationary; {verdict}"
            );
        }
        _ => {
            print_not_solved(s);
            if let Some(v) = &s.solver.infeasibility {
                eprintln!("  {}", v.message);
            }
        }
    }
}

/// The limits at their bounds, if any.
fn print_active_limits(s: &Summary) {
    let mut active = Vec::new();
    for a in &s.actuators {
        if !a.effort_active_knots.is_empty() {
            active.push(format!("{} effort ({} intervals)", a.name, a.effort_active_knots.len()));
        }
        if !a.speed_active_knots.is_empty() {
            active.push(format!("{} speed ({} knots)", a.name, a.speed_active_knots.len()));
        }
    }
    if !active.is_empty() {
        eprintln!("  limits at their bounds: {}", active.join(", "));
    }
}

/// What the best iterate of an unconverged solve is (feasible but not optimal, or infeasible),
/// and why the solve stopped: the iteration limit (none at all with `--max-iter 0`) or another
/// cause.
fn print_not_solved(s: &Summary) {
    let acceptable = SqpSettings::default().acceptable_tol_primal;
    let (pr, du) = (s.solver.inf_pr, s.solver.inf_du);
    let feasible = pr <= acceptable;
    let state = if feasible {
        format!(
            "it is feasible (violation {pr:.1e}) but not optimal to tolerance (dual \
             infeasibility {du:.1e})"
        )
    } else {
        format!("it violates the constraints by {pr:.1e}")
    };
    let conflict = "violations and the limits at their bounds above say which constraints \
                    conflict";
    let gauss_newton = "With limits at their bounds on many intervals the Gauss-Newton Hessian \
                        converges slowly or not at all (README: \"Where the Gauss-Newton SQP is \
                        weak\"); more iterations (--max-iter) or a warm start (--warm-start) may \
                        help";
    if s.status == SolveStatus::MaxIterations && s.iterations == 0 {
        eprintln!(
            "  NOT SOLVED (max_iterations): the iteration limit is 0 (--max-iter 0 or [solver] \
             max_iter = 0), so no iteration ran; the trajectory written is the initial guess \
             (the start held still, or the warm start); {state}"
        );
    } else if s.status == SolveStatus::MaxIterations {
        let why = match (feasible, s.iterations >= 100) {
            (true, true) => gauss_newton.to_string(),
            (true, false) => "More iterations (--max-iter) may help".to_string(),
            (false, _) => format!("The {conflict}, unless more iterations (--max-iter) help"),
        };
        eprintln!(
            "  NOT SOLVED (max_iterations): stopped at the iteration limit after {} iterations; \
             the trajectory written is the best iterate; {state}. {why}",
            s.iterations
        );
    } else if feasible {
        eprintln!(
            "  NOT SOLVED ({}): the trajectory written is the best iterate; {state}. \
             {gauss_newton}",
            s.status
        );
    } else {
        eprintln!(
            "  NOT SOLVED ({}): the trajectory written is the best iterate; {state}; the {conflict}",
            s.status
        );
    }
}
