//! Hock-Schittkowski problems 1-40 (numbering of Hock & Schittkowski, 1981).
//!
//! Each function writes the constraint values into `c` and returns the objective. Constraint
//! types (`Eq`: c = 0, `Ge`: c ≥ 0, `Range`) are given where the problem is registered.

use super::ad::Scalar;
use super::hs::{Con, Con::*, Hs, INF};

fn k<T: Scalar>(v: f64) -> T {
    T::k(v)
}

fn rosen<T: Scalar>(x: &[T]) -> T {
    (x[1] - x[0] * x[0]).powi(2) * 100.0 + (k::<T>(1.0) - x[0]).powi(2)
}

fn hs001<T: Scalar>(x: &[T], _c: &mut [T]) -> T {
    rosen(x)
}

fn hs003<T: Scalar>(x: &[T], _c: &mut [T]) -> T {
    x[1] + (x[1] - x[0]).powi(2) * 1e-5
}

fn hs004<T: Scalar>(x: &[T], _c: &mut [T]) -> T {
    (x[0] + 1.0).powi(3) / 3.0 + x[1]
}

fn hs005<T: Scalar>(x: &[T], _c: &mut [T]) -> T {
    (x[0] + x[1]).sin() + (x[0] - x[1]).powi(2) - x[0] * 1.5 + x[1] * 2.5 + 1.0
}

fn hs006<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = (x[1] - x[0] * x[0]) * 10.0;
    (k::<T>(1.0) - x[0]).powi(2)
}

fn hs007<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = (x[0] * x[0] + 1.0).powi(2) + x[1] * x[1] - 4.0;
    (x[0] * x[0] + 1.0).ln() - x[1]
}

fn hs008<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * x[0] + x[1] * x[1] - 25.0;
    c[1] = x[0] * x[1] - 9.0;
    k(-1.0)
}

fn hs009<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    let pi = std::f64::consts::PI;
    c[0] = x[0] * 4.0 - x[1] * 3.0;
    (x[0] * (pi / 12.0)).sin() * (x[1] * (pi / 16.0)).cos()
}

fn hs010<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * x[0] * (-3.0) + x[0] * x[1] * 2.0 - x[1] * x[1] + 1.0;
    x[0] - x[1]
}

fn hs011<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = -(x[0] * x[0]) + x[1];
    (x[0] - 5.0).powi(2) + x[1] * x[1] - 25.0
}

fn hs012<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = k::<T>(25.0) - x[0] * x[0] * 4.0 - x[1] * x[1];
    x[0] * x[0] * 0.5 + x[1] * x[1] - x[0] * x[1] - x[0] * 7.0 - x[1] * 7.0
}

fn hs013<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = (k::<T>(1.0) - x[0]).powi(3) - x[1];
    (x[0] - 2.0).powi(2) + x[1] * x[1]
}

fn hs014<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] - x[1] * 2.0 + 1.0;
    c[1] = -(x[0] * x[0]) / 4.0 - x[1] * x[1] + 1.0;
    (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2)
}

fn hs015<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * x[1] - 1.0;
    c[1] = x[0] + x[1] * x[1];
    rosen(x)
}

fn hs016<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] * x[1];
    c[1] = x[0] * x[0] + x[1];
    rosen(x)
}

fn hs017<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[1] * x[1] - x[0];
    c[1] = x[0] * x[0] - x[1];
    rosen(x)
}

fn hs018<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * x[1] - 25.0;
    c[1] = x[0] * x[0] + x[1] * x[1] - 25.0;
    x[0] * x[0] * 0.01 + x[1] * x[1]
}

fn hs019<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = (x[0] - 5.0).powi(2) + (x[1] - 5.0).powi(2) - 100.0;
    c[1] = -(x[1] - 5.0).powi(2) - (x[0] - 6.0).powi(2) + 82.81;
    (x[0] - 10.0).powi(3) + (x[1] - 20.0).powi(3)
}

fn hs020<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] * x[1];
    c[1] = x[0] * x[0] + x[1];
    c[2] = x[0] * x[0] + x[1] * x[1] - 1.0;
    rosen(x)
}

fn hs021<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * 10.0 - x[1] - 10.0;
    x[0] * x[0] * 0.01 + x[1] * x[1] - 100.0
}

fn hs022<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = -x[0] - x[1] + 2.0;
    c[1] = -(x[0] * x[0]) + x[1];
    (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2)
}

fn hs023<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] - 1.0;
    c[1] = x[0] * x[0] + x[1] * x[1] - 1.0;
    c[2] = x[0] * x[0] * 9.0 + x[1] * x[1] - 9.0;
    c[3] = x[0] * x[0] - x[1];
    c[4] = x[1] * x[1] - x[0];
    x[0] * x[0] + x[1] * x[1]
}

fn hs024<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    let s3 = 3f64.sqrt();
    c[0] = x[0] / s3 - x[1];
    c[1] = x[0] + x[1] * s3;
    ((x[0] - 3.0).powi(2) - 9.0) * x[1].powi(3) / (27.0 * s3)
}

fn hs026<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = (x[1] * x[1] + 1.0) * x[0] + x[2].powi(4) - 3.0;
    (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(4)
}

fn hs027<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[2] * x[2] + 1.0;
    (x[0] - 1.0).powi(2) * 0.01 + (x[1] - x[0] * x[0]).powi(2)
}

fn hs028<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] * 2.0 + x[2] * 3.0 - 1.0;
    (x[0] + x[1]).powi(2) + (x[1] + x[2]).powi(2)
}

/// HS28 with its constraint duplicated (linearly dependent equalities, non-unique multipliers).
fn hs028_dup<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    let f = hs028(x, &mut c[..1]);
    c[1] = c[0];
    f
}

fn hs029<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = -(x[0] * x[0]) - x[1] * x[1] * 2.0 - x[2] * x[2] * 4.0 + 48.0;
    -(x[0] * x[1] * x[2])
}

fn hs030<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * x[0] + x[1] * x[1] - 1.0;
    x[0] * x[0] + x[1] * x[1] + x[2] * x[2]
}

fn hs031<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * x[1] - 1.0;
    x[0] * x[0] * 9.0 + x[1] * x[1] + x[2] * x[2] * 9.0
}

fn hs032<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[1] * 6.0 + x[2] * 4.0 - x[0].powi(3) - 3.0;
    c[1] = k::<T>(1.0) - x[0] - x[1] - x[2];
    (x[0] + x[1] * 3.0 + x[2]).powi(2) + (x[0] - x[1]).powi(2) * 4.0
}

fn hs033<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[2] * x[2] - x[0] * x[0] - x[1] * x[1];
    c[1] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] - 4.0;
    (x[0] - 1.0) * (x[0] - 2.0) * (x[0] - 3.0) + x[2]
}

fn hs034<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[1] - x[0].exp();
    c[1] = x[2] - x[1].exp();
    -x[0]
}

fn hs035<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = k::<T>(3.0) - x[0] - x[1] - x[2] * 2.0;
    k::<T>(9.0) - x[0] * 8.0 - x[1] * 6.0 - x[2] * 4.0
        + x[0] * x[0] * 2.0
        + x[1] * x[1] * 2.0
        + x[2] * x[2]
        + x[0] * x[1] * 2.0
        + x[0] * x[2] * 2.0
}

fn hs036<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = k::<T>(72.0) - x[0] - x[1] * 2.0 - x[2] * 2.0;
    -(x[0] * x[1] * x[2])
}

fn hs037<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = k::<T>(72.0) - x[0] - x[1] * 2.0 - x[2] * 2.0;
    c[1] = x[0] + x[1] * 2.0 + x[2] * 2.0;
    -(x[0] * x[1] * x[2])
}

fn hs038<T: Scalar>(x: &[T], _c: &mut [T]) -> T {
    (x[1] - x[0] * x[0]).powi(2) * 100.0
        + (k::<T>(1.0) - x[0]).powi(2)
        + (x[3] - x[2] * x[2]).powi(2) * 90.0
        + (k::<T>(1.0) - x[2]).powi(2)
        + ((x[1] - 1.0).powi(2) + (x[3] - 1.0).powi(2)) * 10.1
        + (x[1] - 1.0) * (x[3] - 1.0) * 19.8
}

fn hs039<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[1] - x[0].powi(3) - x[2] * x[2];
    c[1] = x[0] * x[0] - x[1] - x[3] * x[3];
    -x[0]
}

/// HS39 with its first (nonlinear) constraint duplicated.
fn hs039_dup<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    let f = hs039(x, &mut c[..2]);
    c[2] = c[0];
    f
}

fn hs040<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0].powi(3) + x[1] * x[1] - 1.0;
    c[1] = x[0] * x[0] * x[3] - x[2];
    c[2] = x[3] * x[3] - x[1];
    -(x[0] * x[1] * x[2] * x[3])
}

macro_rules! hs {
    ($f:ident, $class:expr, $x0:expr, $cons:expr) => {
        Hs::new(stringify!($f), $class, &$x0, &$cons, $f::<f64>, $f::<super::ad::Hd>)
    };
}

pub fn problems() -> Vec<Hs> {
    let none: [Con; 0] = [];
    vec![
        hs!(hs001, "bounds", [-2.0, 1.0], none).lo(&[-INF, -1.5]),
        Hs::new("hs002", "bounds", &[-2.0, 1.0], &[], hs001::<f64>, hs001::<super::ad::Hd>)
            .lo(&[-INF, 1.5]),
        hs!(hs003, "bounds", [10.0, 1.0], none).lo(&[-INF, 0.0]),
        hs!(hs004, "bounds", [1.125, 0.125], none).lo(&[1.0, 0.0]),
        hs!(hs005, "bounds", [0.0, 0.0], none).lo(&[-1.5, -3.0]).up(&[4.0, 3.0]),
        hs!(hs006, "equality", [-1.2, 1.0], [Eq]),
        hs!(hs007, "equality", [2.0, 2.0], [Eq]),
        hs!(hs008, "equality", [2.0, 1.0], [Eq, Eq]),
        hs!(hs009, "nonconvex", [0.0, 0.0], [Eq]),
        hs!(hs010, "inequality", [-10.0, 10.0], [Ge]),
        hs!(hs011, "inequality", [4.9, 0.1], [Ge]),
        hs!(hs012, "inequality", [0.0, 0.0], [Ge]),
        hs!(hs013, "degenerate", [-2.0, -2.0], [Ge]).lo(&[0.0, 0.0]),
        hs!(hs014, "mixed", [2.0, 2.0], [Eq, Ge]),
        hs!(hs015, "inequality", [-2.0, 1.0], [Ge, Ge]).up(&[0.5, INF]),
        hs!(hs016, "inequality", [-2.0, 1.0], [Ge, Ge]).lo(&[-0.5, -INF]).up(&[0.5, 1.0]),
        hs!(hs017, "inequality", [-2.0, 1.0], [Ge, Ge]).lo(&[-0.5, -INF]).up(&[0.5, 1.0]),
        hs!(hs018, "inequality", [2.0, 2.0], [Ge, Ge]).lo(&[2.0, 0.0]).up(&[50.0, 50.0]),
        hs!(hs019, "nonconvex", [20.1, 5.84], [Ge, Ge]).lo(&[13.0, 0.0]).up(&[100.0, 100.0]),
        hs!(hs020, "inequality", [-2.0, 1.0], [Ge, Ge, Ge]).lo(&[-0.5, -INF]).up(&[0.5, INF]),
        hs!(hs021, "inequality", [-1.0, -1.0], [Ge]).lo(&[2.0, -50.0]).up(&[50.0, 50.0]),
        hs!(hs022, "inequality", [2.0, 2.0], [Ge, Ge]),
        hs!(hs023, "inequality", [3.0, 1.0], [Ge, Ge, Ge, Ge, Ge])
            .lo(&[-50.0, -50.0])
            .up(&[50.0, 50.0]),
        hs!(hs024, "nonconvex", [1.0, 0.5], [Ge, Range(0.0, 6.0)]).lo(&[0.0, 0.0]),
        hs!(hs026, "equality", [-2.6, 2.0, 2.0], [Eq]),
        hs!(hs027, "equality", [2.0, 2.0, 2.0], [Eq]),
        hs!(hs028, "equality", [-4.0, 1.0, 1.0], [Eq]),
        hs!(hs028_dup, "degenerate", [-4.0, 1.0, 1.0], [Eq, Eq]),
        hs!(hs029, "nonconvex", [1.0, 1.0, 1.0], [Ge]),
        hs!(hs030, "inequality", [1.0, 1.0, 1.0], [Ge])
            .lo(&[1.0, -10.0, -10.0])
            .up(&[10.0, 10.0, 10.0]),
        hs!(hs031, "inequality", [1.0, 1.0, 1.0], [Ge])
            .lo(&[-10.0, 1.0, -10.0])
            .up(&[10.0, 10.0, 1.0]),
        hs!(hs032, "mixed", [0.1, 0.7, 0.2], [Ge, Eq]).lo(&[0.0, 0.0, 0.0]),
        hs!(hs033, "nonconvex", [0.0, 0.0, 3.0], [Ge, Ge])
            .lo(&[0.0, 0.0, 0.0])
            .up(&[INF, INF, 5.0]),
        hs!(hs034, "inequality", [0.0, 1.05, 2.9], [Ge, Ge])
            .lo(&[0.0, 0.0, 0.0])
            .up(&[100.0, 100.0, 10.0]),
        hs!(hs035, "inequality", [0.5, 0.5, 0.5], [Ge]).lo(&[0.0, 0.0, 0.0]),
        hs!(hs036, "nonconvex", [10.0, 10.0, 10.0], [Ge])
            .lo(&[0.0, 0.0, 0.0])
            .up(&[20.0, 11.0, 42.0]),
        hs!(hs037, "nonconvex", [10.0, 10.0, 10.0], [Ge, Ge])
            .lo(&[0.0, 0.0, 0.0])
            .up(&[42.0, 42.0, 42.0]),
        hs!(hs038, "bounds", [-3.0, -1.0, -3.0, -1.0], none).lo(&[-10.0; 4]).up(&[10.0; 4]),
        hs!(hs039, "equality", [2.0, 2.0, 2.0, 2.0], [Eq, Eq]),
        hs!(hs039_dup, "degenerate", [2.0, 2.0, 2.0, 2.0], [Eq, Eq, Eq]),
        hs!(hs040, "equality", [0.8, 0.8, 0.8, 0.8], [Eq, Eq, Eq]),
    ]
}
