//! `cargo bench --bench qp_large [--features faer-sparse] [--features osqp]`: one solve of a
//! large, OCP-shaped sparse QP with each compiled-in backend, with the time split.
//!
//! The QP has the structure of a multiple-shooting OCP for a robot with `nq = nv = 80`
//! (state 160) and 48 inputs over 120 intervals: variables `x_0, u_0, …, x_119, u_119, x_120`
//! ordered by knot (25,120 variables); equalities `x_0 = x̄`, dynamics
//! `x_{k+1} = A_k x_k + B_k u_k + c_k` with `q⁺ = q + h v` and a dense-ish (30 %) velocity block,
//! and 30 loop-closure rows per knot on `q_k` (22,990 equalities in all); box bounds on all
//! states and inputs; a block-diagonal PSD cost (diagonal on states, dense on inputs). Values
//! come from a seeded RNG; bounds are placed around a feasible trajectory so the QP is feasible.
//!
//! Printed: pattern assembly (triplets → CSC with value maps), value assembly (one `O(nnz)`
//! scatter), backend setup (Clarabel: KKT assembly + symbolic factorization; OSQP: scaling +
//! first factorization), the solve (iterations, time) and a second solve after an in-place value
//! update (symbolic analysis reused), plus Clarabel's own timer tree. OSQP runs with
//! `eps = 1e-5` and at most 4000 iterations (see below). `QP_LARGE_SKIP_CLARABEL=1` runs OSQP
//! only.

#![allow(clippy::needless_range_loop)]

use hybrid_trajopt::qp::{
    ClarabelLinearSolver, ClarabelQp, CscMatrix, QpSettings, QpSolver, SparseQp,
};
use std::time::Instant;

const N: usize = 120;
const NQ: usize = 80;
const NX: usize = 2 * NQ;
const NU: usize = 48;
const NC: usize = 30;
const H: f64 = 0.01;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self) -> f64 {
        2.0 * self.next() - 1.0
    }
}

fn xi(k: usize) -> usize {
    k * (NX + NU)
}
fn ui(k: usize) -> usize {
    xi(k) + NX
}

/// Triplets and values of the QP, plus a feasible point.
struct Problem {
    n: usize,
    m: usize,
    p_rows: Vec<usize>,
    p_cols: Vec<usize>,
    p_vals: Vec<f64>,
    a_rows: Vec<usize>,
    a_cols: Vec<usize>,
    a_vals: Vec<f64>,
    rhs: Vec<f64>,
    x_feas: Vec<f64>,
    q: Vec<f64>,
}

fn build(rng: &mut Rng) -> Problem {
    let n = N * (NX + NU) + NX;
    let mut pr = Vec::new();
    let mut pc = Vec::new();
    let mut pv = Vec::new();
    for k in 0..=N {
        for i in 0..NX {
            pr.push(xi(k) + i);
            pc.push(xi(k) + i);
            pv.push(0.1 + rng.next());
        }
        if k < N {
            let mut l = vec![0.0; NU * NU];
            for v in l.iter_mut() {
                *v = 0.3 * rng.sym();
            }
            for j in 0..NU {
                for i in 0..=j {
                    let mut s: f64 = (0..NU).map(|t| l[i * NU + t] * l[j * NU + t]).sum();
                    if i == j {
                        s += 1.0;
                    }
                    pr.push(ui(k) + i);
                    pc.push(ui(k) + j);
                    pv.push(s);
                }
            }
        }
    }
    // Feasible trajectory and the equality rows.
    let mut x = vec![0.0; n];
    for i in 0..NX {
        x[i] = 0.5 * rng.sym();
    }
    let (mut ar, mut ac, mut av, mut rhs) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0;
    for i in 0..NX {
        ar.push(row);
        ac.push(i);
        av.push(1.0);
        rhs.push(x[i]);
        row += 1;
    }
    for k in 0..N {
        for j in 0..NU {
            x[ui(k) + j] = 0.5 * rng.sym();
        }
        // q rows: q_{k+1} - q_k - h v_k = 0.
        for i in 0..NQ {
            x[xi(k + 1) + i] = x[xi(k) + i] + H * x[xi(k) + NQ + i];
            for (col, v) in [(xi(k + 1) + i, 1.0), (xi(k) + i, -1.0), (xi(k) + NQ + i, -H)] {
                ar.push(row);
                ac.push(col);
                av.push(v);
            }
            rhs.push(0.0);
            row += 1;
        }
        // v rows: v_{k+1} + F [x_k; u_k] = c_k with F dense-ish (30 %) and -1 on v_k.
        for i in 0..NQ {
            ar.push(row);
            ac.push(xi(k + 1) + NQ + i);
            av.push(1.0);
            let mut s = 0.0;
            for j in 0..NX + NU {
                let is_diag = j == NQ + i;
                if is_diag || rng.next() < 0.3 {
                    let f = 5.0 * H * rng.sym();
                    let v = if is_diag { -1.0 - f } else { -f };
                    ar.push(row);
                    ac.push(xi(k) + j);
                    av.push(v);
                    s += v * x[xi(k) + j];
                }
            }
            let c = 0.1 * rng.sym();
            x[xi(k + 1) + NQ + i] = c - s;
            rhs.push(c);
            row += 1;
        }
    }
    // Loop closures G_k q_k = G_k q_k(feasible): G (30 × 80, 50 % dense) varies slowly along
    // the trajectory, as a closure Jacobian evaluated at nearby configurations does.
    let mut g0 = vec![0.0; NC * NQ];
    for v in g0.iter_mut() {
        *v = if rng.next() < 0.5 { rng.sym() } else { 0.0 };
    }
    for k in 0..=N {
        for r in 0..NC {
            let mut s = 0.0;
            for j in 0..NQ {
                let g = g0[r * NQ + j];
                if g != 0.0 {
                    let v = g * (1.0 + 0.01 * rng.sym());
                    ar.push(row);
                    ac.push(xi(k) + j);
                    av.push(v);
                    s += v * x[xi(k) + j];
                }
            }
            rhs.push(s);
            row += 1;
        }
    }
    let q = (0..n).map(|_| rng.sym()).collect();
    Problem {
        n,
        m: row,
        p_rows: pr,
        p_cols: pc,
        p_vals: pv,
        a_rows: ar,
        a_cols: ac,
        a_vals: av,
        rhs,
        x_feas: x,
        q,
    }
}

/// Pattern assembly (triplets to CSC with value maps) and value scatter.
fn assemble(pb: &Problem) -> (SparseQp, Vec<usize>, Vec<usize>, f64, f64) {
    let t = Instant::now();
    let (p, pm, _) =
        CscMatrix::upper_from_triplets(pb.n, &pb.p_rows, &pb.p_cols, true).expect("P pattern");
    let (a, am) = CscMatrix::from_triplets(pb.m, pb.n, &pb.a_rows, &pb.a_cols).expect("A pattern");
    let mut qp = SparseQp::new(p, a);
    let t_pattern = t.elapsed().as_secs_f64();
    let t = Instant::now();
    qp.P.scatter(&pm, &pb.p_vals);
    qp.A.scatter(&am, &pb.a_vals);
    qp.q.copy_from_slice(&pb.q);
    qp.l.copy_from_slice(&pb.rhs);
    qp.u.copy_from_slice(&pb.rhs);
    for j in 0..pb.n {
        qp.lb[j] = pb.x_feas[j] - 0.2 - (j % 7) as f64;
        qp.ub[j] = pb.x_feas[j] + 0.2 + (j % 5) as f64;
    }
    let t_values = t.elapsed().as_secs_f64();
    (qp, pm, am, t_pattern, t_values)
}

fn perturb(qp: &mut SparseQp, pb: &Problem, pm: &[usize], am: &[usize], rng: &mut Rng) -> f64 {
    let pv: Vec<f64> = pb.p_vals.iter().map(|v| v * (1.0 + 0.1 * rng.next())).collect();
    let av: Vec<f64> = pb.a_vals.iter().map(|v| v * (1.0 + 1e-3 * rng.sym())).collect();
    let t = Instant::now();
    qp.P.scatter(pm, &pv);
    qp.A.scatter(am, &av);
    for v in qp.q.iter_mut() {
        *v += 0.1 * rng.sym();
    }
    // Keep the QP feasible: shift the equality right-hand sides to A x_feas.
    let mut ax = vec![0.0; qp.m()];
    qp.A.mul_add(&pb.x_feas, &mut ax);
    qp.l.copy_from_slice(&ax);
    qp.u.copy_from_slice(&ax);
    t.elapsed().as_secs_f64()
}

fn report(name: &str, s: &dyn QpSolver, t_setup: f64, t_solve: f64, st: impl std::fmt::Debug) {
    let info = s.info();
    println!(
        "  {name:<28} status {st:?}, {:>4} iterations, setup {:.3} s, solve {:.3} s ({:.1} ms/iteration)",
        info.iterations,
        t_setup,
        t_solve,
        1e3 * t_solve / f64::from(info.iterations.max(1))
    );
}

fn main() {
    let mut rng = Rng(0x00C0_FFEE_1234_5678);
    let pb = build(&mut rng);
    let (mut qp, pm, am, t_pattern, t_values) = assemble(&pb);
    println!(
        "OCP-shaped QP: n = {}, m = {} equalities, {} bounds, nnz(P) = {}, nnz(A) = {}",
        qp.n(),
        qp.m(),
        2 * qp.n(),
        qp.P.nnz(),
        qp.A.nnz()
    );
    println!(
        "assembly: pattern (triplets -> CSC + maps) {:.3} s, values (scatter) {:.4} s",
        t_pattern, t_values
    );

    let mut solvers = vec![("clarabel (auto)", ClarabelLinearSolver::Auto)];
    if cfg!(feature = "faer-sparse") {
        solvers.push(("clarabel (qdldl)", ClarabelLinearSolver::Qdldl));
        solvers.push(("clarabel (faer)", ClarabelLinearSolver::Faer));
    }
    if std::env::var("QP_LARGE_SKIP_CLARABEL").is_ok() {
        solvers.clear();
    }
    for (name, ls) in solvers {
        let mut settings = QpSettings::default();
        settings.clarabel.linear_solver = ls;
        let t = Instant::now();
        let mut s = match ClarabelQp::setup(&qp, &settings) {
            Ok(s) => s,
            Err(e) => {
                println!("  {name}: setup failed: {e}");
                continue;
            }
        };
        let t_setup = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let st = s.solve();
        let t_solve = t.elapsed().as_secs_f64();
        println!("{name}:");
        report("first solve", &s, t_setup, t_solve, st);
        println!("  Clarabel timers (first solve):");
        s.print_timers();
        let t_update = perturb(&mut qp, &pb, &pm, &am, &mut Rng(7));
        let t = Instant::now();
        let upd = s.update_values(&qp);
        let t_upd = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let st = s.solve();
        let t_solve2 = t.elapsed().as_secs_f64();
        println!(
            "  value update: scatter {:.4} s + backend update {:.4} s ({:?})",
            t_update,
            t_upd,
            upd.is_ok()
        );
        report("second solve (same pattern)", &s, 0.0, t_solve2, st);
        // Back to the original values for the next backend.
        let (q0, ..) = assemble(&pb);
        qp = q0;
    }

    #[cfg(feature = "osqp")]
    {
        use hybrid_trajopt::qp::OsqpQp;
        // ADMM to the SQP default tolerance (1e-7) needs tens of thousands of iterations on
        // this QP; the bench uses a typical ADMM accuracy and a bounded iteration count.
        let mut settings = QpSettings::default();
        settings.osqp.eps_abs = 1e-5;
        settings.osqp.eps_rel = 1e-5;
        settings.osqp.max_iter = 4000;
        let t = Instant::now();
        match OsqpQp::setup(&qp, &settings) {
            Ok(mut s) => {
                let t_setup = t.elapsed().as_secs_f64();
                let t = Instant::now();
                let st = s.solve();
                let t_solve = t.elapsed().as_secs_f64();
                println!(
                    "osqp (eps_abs = eps_rel = {:e}, max_iter {}, polish {}):",
                    settings.osqp.eps_abs, settings.osqp.max_iter, settings.osqp.polish
                );
                report("first solve", &s, t_setup, t_solve, st);
                let t_update = perturb(&mut qp, &pb, &pm, &am, &mut Rng(7));
                let t = Instant::now();
                let upd = s.update_values(&qp);
                let t_upd = t.elapsed().as_secs_f64();
                let t = Instant::now();
                let st = s.solve();
                let t_solve2 = t.elapsed().as_secs_f64();
                println!(
                    "  value update: scatter {:.4} s + backend update (refactorization) {:.4} s ({:?})",
                    t_update, t_upd, upd.is_ok()
                );
                report("second solve (warm, same pattern)", &s, 0.0, t_solve2, st);
            }
            Err(e) => println!("osqp: setup failed: {e}"),
        }
    }
}
