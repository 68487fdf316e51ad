use hybrid_trajopt::io::problem_file::ProblemFile;
use hybrid_trajopt::nlp::*;
use hybrid_trajopt::ocp::{EulerTranscription, Layout, LiftProblem, ProblemOptions};
use hybrid_trajopt::sqp::{Solver, SqpSettings};
struct Trace {
    inner: EulerTranscription,
    xs: Vec<Vec<f64>>,
    gs: Vec<Vec<f64>>,
}
impl Nlp for Trace {
    fn num_variables(&self) -> usize {
        self.inner.num_variables()
    }
    fn num_constraints(&self) -> usize {
        self.inner.num_constraints()
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.inner.variable_bounds(l, u)
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        self.inner.constraint_bounds(l, u)
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x)
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        self.inner.objective(x)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.inner.gradient(x, g)
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        let r = self.inner.constraints(x, g);
        self.xs.push(x.to_vec());
        self.gs.push(g.to_vec());
        r
    }
    fn jacobian_pattern(&self) -> SparsityPattern {
        self.inner.jacobian_pattern()
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        self.inner.jacobian_values(x, v)
    }
    fn hessian_pattern(&self) -> Option<(HessianKind, SparsityPattern)> {
        self.inner.hessian_pattern()
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        s: f64,
        l: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        self.inner.hessian_values(x, s, l, v)
    }
    fn least_squares_pattern(&self) -> Option<LeastSquaresPattern> {
        self.inner.least_squares_pattern()
    }
    fn least_squares_values(
        &mut self,
        x: &[f64],
        w: &mut [f64],
        j: &mut [f64],
    ) -> Result<(), EvalError> {
        self.inner.least_squares_values(x, w, j)
    }
}
fn main() {
    let file = ProblemFile::from_file("/tmp/ha_tol.toml").unwrap();
    let p = LiftProblem::from_file(
        &file,
        &ProblemOptions { intervals: Some(20), ..Default::default() },
    )
    .unwrap();
    let model = p.model.clone();
    let l = Layout::new(&model, 20);
    let nlp = EulerTranscription::new(p, None).unwrap();
    let mut t = Trace { inner: nlp, xs: vec![], gs: vec![] };
    let mut s = SqpSettings::default();
    s.max_iter = 12;
    s.print_level = 1;
    let mut solver = Solver::new(&t, s).unwrap();
    let _ = solver.solve(&mut t).unwrap();
    let names = model.joint_names();
    let desc = |i: usize| {
        let k = i / l.stage_vars;
        let o = i % l.stage_vars;
        if o < l.nv {
            format!("a{k}[{}]", names[o])
        } else if o < l.nv + l.na {
            format!("u{k}[{}]", names[model.active_joints()[o - l.nv]])
        } else if o < l.nv + l.na + l.nc {
            format!("lam{k}[{}]", model.constraint_names()[o - l.nv - l.na])
        } else if o < 2 * l.nv + l.na + l.nc {
            format!("q{}[{}]", k + 1, names[o - l.nv - l.na - l.nc])
        } else {
            format!("v{}[{}]", k + 1, names[o - 2 * l.nv - l.na - l.nc])
        }
    };
    let rdesc = |r: usize| {
        let k = r / l.stage_rows;
        let o = r % l.stage_rows;
        if o < l.nv {
            format!("dyn{k}[{}]", names[o])
        } else if o < 2 * l.nv {
            format!("vint{k}[{}]", names[o - l.nv])
        } else if o < 3 * l.nv {
            format!("qint{k}[{}]", names[o - 2 * l.nv])
        } else {
            format!("loop{}[{}]", k + 1, model.constraint_names()[o - 3 * l.nv])
        }
    };
    // For each pair of consecutive evaluations print the largest step comps and worst constraint
    for w in 1..t.xs.len() {
        let d: Vec<f64> = t.xs[w].iter().zip(&t.xs[w - 1]).map(|(a, b)| a - b).collect();
        let (imax, dmax) =
            d.iter()
                .enumerate()
                .fold((0, 0.0f64), |a, (i, &x)| if x.abs() > a.1 { (i, x.abs()) } else { a });
        let (rmax, gmax) = t.gs[w].iter().enumerate().fold((0, 0.0f64), |a, (i, &x)| {
            if x.abs() > a.1 {
                (i, x.abs())
            } else {
                a
            }
        });
        println!(
            "eval {w}: |dx|max {dmax:.3e} at {}   worst constraint {gmax:.3e} at {}",
            desc(imax),
            rdesc(rmax)
        );
    }
}
