//! The IPOPT-style iteration log.
//!
//! The entry point here is [`IterationLog`]. Row `k` shows iterate `k` (objective, scaled
//! infeasibilities) and the step that produced it: `‖d‖∞`, step length `α`, QP iterations, flags
//! (`e` elastic QP, `s` second-order correction, `r` Hessian shifted by `δ > 0`) and the elapsed
//! time. Write errors are ignored: logging never stops a solve.

use super::status::{IterationStats, SqpResult};
use std::io::Write;

/// `v` in C-style scientific notation with `prec` digits: `1.2345e+00` (as IPOPT prints).
struct Sci(f64, usize);

impl std::fmt::Display for Sci {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = format!("{:.*e}", self.1, self.0);
        match s.split_once('e') {
            Some((mant, exp)) => {
                let (sign, digits) = match exp.strip_prefix('-') {
                    Some(d) => ('-', d),
                    None => ('+', exp),
                };
                let text = format!("{mant}e{sign}{digits:0>2}");
                f.pad(&text)
            }
            None => f.pad(&s),
        }
    }
}

pub(crate) struct IterationLog {
    out: Option<Box<dyn Write + Send>>,
    level: u8,
}

impl IterationLog {
    pub(crate) fn new(out: Option<Box<dyn Write + Send>>, level: u8) -> Self {
        Self { out, level }
    }

    pub(crate) fn set_writer(&mut self, out: Box<dyn Write + Send>) {
        self.out = Some(out);
    }

    pub(crate) fn set_level(&mut self, level: u8) {
        self.level = level;
    }

    fn active(&mut self) -> Option<&mut Box<dyn Write + Send>> {
        if self.level >= 1 {
            self.out.as_mut()
        } else {
            None
        }
    }

    pub(crate) fn header(&mut self, n: usize, m: usize, backend: &str, hessian: &str) {
        if let Some(w) = self.active() {
            let _ = writeln!(
                w,
                "SQP: {n} variables, {m} constraints, QP backend {backend}, Hessian {hessian}"
            );
            let _ = writeln!(
                w,
                "iter    objective    inf_pr   inf_du   inf_co   ||d||    alpha   qp_it fl  time[s]"
            );
        }
    }

    pub(crate) fn row(&mut self, s: &IterationStats) {
        let level = self.level;
        let Some(w) = self.active() else { return };
        let mut flags = [b' '; 3];
        if s.elastic {
            flags[0] = b'e';
        }
        if s.soc {
            flags[1] = b's';
        }
        if s.regularization > 0.0 {
            flags[2] = b'r';
        }
        let fl = std::str::from_utf8(&flags).unwrap_or("   ");
        if s.iter == 0 {
            let _ = writeln!(
                w,
                "{:4}  {:>14} {:>8} {:>8} {:>8}     -        -        -  {} {:8.3}",
                s.iter,
                Sci(s.objective, 7),
                Sci(s.inf_pr, 2),
                Sci(s.inf_du, 2),
                Sci(s.inf_co, 2),
                fl,
                s.time
            );
        } else {
            let _ = writeln!(
                w,
                "{:4}  {:>14} {:>8} {:>8} {:>8} {:>8} {:>8} {:5} {} {:8.3}",
                s.iter,
                Sci(s.objective, 7),
                Sci(s.inf_pr, 2),
                Sci(s.inf_du, 2),
                Sci(s.inf_co, 2),
                Sci(s.step_norm, 2),
                Sci(s.alpha, 2),
                s.qp_iterations,
                fl,
                s.time
            );
        }
        if level >= 2 && s.iter > 0 {
            let _ = writeln!(
                w,
                "      penalty {}  delta {}  trials {}",
                Sci(s.penalty, 3),
                Sci(s.regularization, 3),
                s.trials
            );
        }
    }

    pub(crate) fn note(&mut self, text: std::fmt::Arguments<'_>) {
        if self.level >= 2 {
            if let Some(w) = self.out.as_mut() {
                let _ = writeln!(w, "      {text}");
            }
        }
    }

    /// A line printed at every print level above 0 (why the solve stops).
    pub(crate) fn notice(&mut self, text: std::fmt::Arguments<'_>) {
        if let Some(w) = self.active() {
            let _ = writeln!(w, "      {text}");
        }
    }

    pub(crate) fn summary(&mut self, r: &SqpResult) {
        let Some(w) = self.active() else { return };
        let t = &r.timing;
        let _ = writeln!(w, "status: {}", r.status.name());
        let _ = writeln!(
            w,
            "objective {:.10e}  constraint violation {:.3e}  iterations {} (best iterate {})",
            r.objective, r.constraint_violation, r.iterations, r.best_iteration
        );
        let _ = writeln!(
            w,
            "time {:.4} s: evaluation {:.4}, hessian {:.4}, qp assembly {:.4}, qp setup {:.4}, \
             qp solve {:.4}  ({} QP solves, longest {:.4} s)",
            t.total,
            t.evaluation,
            t.hessian,
            t.qp_assembly,
            t.qp_setup,
            t.qp_solve,
            r.counts.qp_solves,
            t.longest_qp_solve
        );
        let _ = w.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::Sci;

    #[test]
    fn scientific_format_matches_c() {
        assert_eq!(format!("{}", Sci(5.0, 7)), "5.0000000e+00");
        assert_eq!(format!("{:>10}", Sci(-1.5e-12, 2)), " -1.50e-12");
        assert_eq!(format!("{}", Sci(123.0, 2)), "1.23e+02");
    }
}
