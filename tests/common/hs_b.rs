//! Hock-Schittkowski problems 41-113 (numbering of Hock & Schittkowski, 1981) and a redundant
//! variant of HS48.

use super::ad::Scalar;
use super::hs::{Con, Con::*, Hs, INF};

fn k<T: Scalar>(v: f64) -> T {
    T::k(v)
}

fn hs041<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] * 2.0 + x[2] * 2.0 - x[3];
    k::<T>(2.0) - x[0] * x[1] * x[2]
}

fn hs042<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] - 2.0;
    c[1] = x[2] * x[2] + x[3] * x[3] - 2.0;
    (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2) + (x[2] - 3.0).powi(2) + (x[3] - 4.0).powi(2)
}

fn hs043<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    let sq = |v: T| v * v;
    c[0] = k::<T>(8.0) - sq(x[0]) - sq(x[1]) - sq(x[2]) - sq(x[3]) - x[0] + x[1] - x[2] + x[3];
    c[1] = k::<T>(10.0) - sq(x[0]) - sq(x[1]) * 2.0 - sq(x[2]) - sq(x[3]) * 2.0 + x[0] + x[3];
    c[2] = k::<T>(5.0) - sq(x[0]) * 2.0 - sq(x[1]) - sq(x[2]) - x[0] * 2.0 + x[1] + x[3];
    sq(x[0]) + sq(x[1]) + sq(x[2]) * 2.0 + sq(x[3]) - x[0] * 5.0 - x[1] * 5.0 - x[2] * 21.0
        + x[3] * 7.0
}

fn hs044<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = k::<T>(8.0) - x[0] - x[1] * 2.0;
    c[1] = k::<T>(12.0) - x[0] * 4.0 - x[1];
    c[2] = k::<T>(12.0) - x[0] * 3.0 - x[1] * 4.0;
    c[3] = k::<T>(8.0) - x[2] * 2.0 - x[3];
    c[4] = k::<T>(8.0) - x[2] - x[3] * 2.0;
    c[5] = k::<T>(5.0) - x[2] - x[3];
    x[0] - x[1] - x[2] - x[0] * x[2] + x[0] * x[3] + x[1] * x[2] - x[1] * x[3]
}

fn hs045<T: Scalar>(x: &[T], _c: &mut [T]) -> T {
    k::<T>(2.0) - x[0] * x[1] * x[2] * x[3] * x[4] / 120.0
}

fn hs046<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * x[0] * x[3] + (x[3] - x[4]).sin() - 1.0;
    c[1] = x[1] + x[2].powi(4) * x[3] * x[3] - 2.0;
    (x[0] - x[1]).powi(2) + (x[2] - 1.0).powi(2) + (x[3] - 1.0).powi(4) + (x[4] - 1.0).powi(6)
}

fn hs047<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] * x[1] + x[2].powi(3) - 3.0;
    c[1] = x[1] - x[2] * x[2] + x[3] - 1.0;
    c[2] = x[0] * x[4] - 1.0;
    (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(3) + (x[2] - x[3]).powi(4) + (x[3] - x[4]).powi(4)
}

fn hs048<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] + x[2] + x[3] + x[4] - 5.0;
    c[1] = x[2] - (x[3] + x[4]) * 2.0 + 3.0;
    (x[0] - 1.0).powi(2) + (x[1] - x[2]).powi(2) + (x[3] - x[4]).powi(2)
}

/// HS48 plus the sum of its two constraints (a redundant, linearly dependent equality).
fn hs048_red<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    let f = hs048(x, &mut c[..2]);
    c[2] = c[0] + c[1];
    f
}

fn hs049<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] + x[2] + x[3] * 4.0 - 7.0;
    c[1] = x[2] + x[4] * 5.0 - 6.0;
    (x[0] - x[1]).powi(2) + (x[2] - 1.0).powi(2) + (x[3] - 1.0).powi(4) + (x[4] - 1.0).powi(6)
}

fn hs050<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] * 2.0 + x[2] * 3.0 - 6.0;
    c[1] = x[1] + x[2] * 2.0 + x[3] * 3.0 - 6.0;
    c[2] = x[2] + x[3] * 2.0 + x[4] * 3.0 - 6.0;
    (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(2) + (x[2] - x[3]).powi(4) + (x[3] - x[4]).powi(2)
}

fn hs051<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] * 3.0 - 4.0;
    c[1] = x[2] + x[3] - x[4] * 2.0;
    c[2] = x[1] - x[4];
    (x[0] - x[1]).powi(2)
        + (x[1] + x[2] - 2.0).powi(2)
        + (x[3] - 1.0).powi(2)
        + (x[4] - 1.0).powi(2)
}

fn hs052<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] + x[1] * 3.0;
    c[1] = x[2] + x[3] - x[4] * 2.0;
    c[2] = x[1] - x[4];
    (x[0] * 4.0 - x[1]).powi(2)
        + (x[1] + x[2] - 2.0).powi(2)
        + (x[3] - 1.0).powi(2)
        + (x[4] - 1.0).powi(2)
}

/// HS53: the objective of HS51 with the constraints of HS52 (and bounds).
fn hs053<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    hs052(x, c);
    (x[0] - x[1]).powi(2)
        + (x[1] + x[2] - 2.0).powi(2)
        + (x[3] - 1.0).powi(2)
        + (x[4] - 1.0).powi(2)
}

fn hs056<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] - x[3].sin().powi(2) * 4.2;
    c[1] = x[1] - x[4].sin().powi(2) * 4.2;
    c[2] = x[2] - x[5].sin().powi(2) * 4.2;
    c[3] = x[0] + x[1] * 2.0 + x[2] * 2.0 - x[6].sin().powi(2) * 7.2;
    -(x[0] * x[1] * x[2])
}

fn hs060<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * (x[1] * x[1] + 1.0) + x[2].powi(4) - 4.0 - 3.0 * 2f64.sqrt();
    (x[0] - 1.0).powi(2) + (x[0] - x[1]).powi(2) + (x[1] - x[2]).powi(4)
}

fn hs061<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * 3.0 - x[1] * x[1] * 2.0 - 7.0;
    c[1] = x[0] * 4.0 - x[2] * x[2] - 11.0;
    x[0] * x[0] * 4.0 + x[1] * x[1] * 2.0 + x[2] * x[2] * 2.0 - x[0] * 33.0 + x[1] * 16.0
        - x[2] * 24.0
}

fn hs064<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = k::<T>(1.0) - k::<T>(4.0) / x[0] - k::<T>(32.0) / x[1] - k::<T>(120.0) / x[2];
    x[0] * 5.0
        + k::<T>(50000.0) / x[0]
        + x[1] * 20.0
        + k::<T>(72000.0) / x[1]
        + x[2] * 10.0
        + k::<T>(144000.0) / x[2]
}

fn hs065<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = k::<T>(48.0) - x[0] * x[0] - x[1] * x[1] - x[2] * x[2];
    (x[0] - x[1]).powi(2) + (x[0] + x[1] - 10.0).powi(2) / 9.0 + (x[2] - 5.0).powi(2)
}

fn hs066<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[1] - x[0].exp();
    c[1] = x[2] - x[1].exp();
    x[2] * 0.2 - x[0] * 0.8
}

fn hs071<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = x[0] * x[1] * x[2] * x[3];
    c[1] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
    x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]
}

fn hs076<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = k::<T>(5.0) - x[0] - x[1] * 2.0 - x[2] - x[3];
    c[1] = k::<T>(4.0) - x[0] * 3.0 - x[1] - x[2] * 2.0 + x[3];
    c[2] = x[1] + x[2] * 4.0 - 1.5;
    x[0] * x[0] + x[1] * x[1] * 0.5 + x[2] * x[2] + x[3] * x[3] * 0.5 - x[0] * x[2] + x[2] * x[3]
        - x[0]
        - x[1] * 3.0
        + x[2]
        - x[3]
}

fn hs077<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    let s2 = 2f64.sqrt();
    c[0] = x[0] * x[0] * x[3] + (x[3] - x[4]).sin() - 2.0 * s2;
    c[1] = x[1] + x[2].powi(4) * x[3] * x[3] - 8.0 - s2;
    (x[0] - 1.0).powi(2)
        + (x[0] - x[1]).powi(2)
        + (x[2] - 1.0).powi(2)
        + (x[3] - 1.0).powi(4)
        + (x[4] - 1.0).powi(6)
}

fn hs078_cons<T: Scalar>(x: &[T], c: &mut [T]) {
    c[0] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3] + x[4] * x[4] - 10.0;
    c[1] = x[1] * x[2] - x[3] * x[4] * 5.0;
    c[2] = x[0].powi(3) + x[1].powi(3) + 1.0;
}

fn hs078<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    hs078_cons(x, c);
    x[0] * x[1] * x[2] * x[3] * x[4]
}

fn hs079<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    let s2 = 2f64.sqrt();
    c[0] = x[0] + x[1] * x[1] + x[2].powi(3) - 2.0 - 3.0 * s2;
    c[1] = x[1] - x[2] * x[2] + x[3] + 2.0 - 2.0 * s2;
    c[2] = x[0] * x[4] - 2.0;
    (x[0] - 1.0).powi(2)
        + (x[0] - x[1]).powi(2)
        + (x[1] - x[2]).powi(2)
        + (x[2] - x[3]).powi(4)
        + (x[3] - x[4]).powi(4)
}

fn hs080<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    hs078_cons(x, c);
    (x[0] * x[1] * x[2] * x[3] * x[4]).exp()
}

fn hs100<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    c[0] = k::<T>(127.0)
        - x[0] * x[0] * 2.0
        - x[1].powi(4) * 3.0
        - x[2]
        - x[3] * x[3] * 4.0
        - x[4] * 5.0;
    c[1] = k::<T>(282.0) - x[0] * 7.0 - x[1] * 3.0 - x[2] * x[2] * 10.0 - x[3] + x[4];
    c[2] = k::<T>(196.0) - x[0] * 23.0 - x[1] * x[1] - x[5] * x[5] * 6.0 + x[6] * 8.0;
    c[3] = -(x[0] * x[0]) * 4.0 - x[1] * x[1] + x[0] * x[1] * 3.0 - x[2] * x[2] * 2.0 - x[5] * 5.0
        + x[6] * 11.0;
    (x[0] - 10.0).powi(2)
        + (x[1] - 12.0).powi(2) * 5.0
        + x[2].powi(4)
        + (x[3] - 11.0).powi(2) * 3.0
        + x[4].powi(6) * 10.0
        + x[5] * x[5] * 7.0
        + x[6].powi(4)
        - x[5] * x[6] * 4.0
        - x[5] * 10.0
        - x[6] * 8.0
}

fn hs110<T: Scalar>(x: &[T], _c: &mut [T]) -> T {
    let mut s = k::<T>(0.0);
    let mut p = k::<T>(1.0);
    for &xi in x {
        s = s + (xi - 2.0).ln().powi(2) + (k::<T>(10.0) - xi).ln().powi(2);
        p = p * xi;
    }
    s - p.powf(0.2)
}

fn hs113<T: Scalar>(x: &[T], c: &mut [T]) -> T {
    let sq = |v: T| v * v;
    c[0] = k::<T>(105.0) - x[0] * 4.0 - x[1] * 5.0 + x[6] * 3.0 - x[7] * 9.0;
    c[1] = -x[0] * 10.0 + x[1] * 8.0 + x[6] * 17.0 - x[7] * 2.0;
    c[2] = x[0] * 8.0 - x[1] * 2.0 - x[8] * 5.0 + x[9] * 2.0 + 12.0;
    c[3] = -sq(x[0] - 2.0) * 3.0 - sq(x[1] - 3.0) * 4.0 - sq(x[2]) * 2.0 + x[3] * 7.0 + 120.0;
    c[4] = -sq(x[0]) * 5.0 - x[1] * 8.0 - sq(x[2] - 6.0) + x[3] * 2.0 + 40.0;
    c[5] = -sq(x[0] - 8.0) * 0.5 - sq(x[1] - 4.0) * 2.0 - sq(x[4]) * 3.0 + x[5] + 30.0;
    c[6] = -sq(x[0]) - sq(x[1] - 2.0) * 2.0 + x[0] * x[1] * 2.0 - x[4] * 14.0 + x[5] * 6.0;
    c[7] = x[0] * 3.0 - x[1] * 6.0 - sq(x[8] - 8.0) * 12.0 + x[9] * 7.0;
    sq(x[0]) + sq(x[1]) + x[0] * x[1] - x[0] * 14.0 - x[1] * 16.0
        + sq(x[2] - 10.0)
        + sq(x[3] - 5.0) * 4.0
        + sq(x[4] - 3.0)
        + sq(x[5] - 1.0) * 2.0
        + sq(x[6]) * 5.0
        + sq(x[7] - 11.0) * 7.0
        + sq(x[8] - 10.0) * 2.0
        + sq(x[9] - 7.0)
        + 45.0
}

macro_rules! hs {
    ($f:ident, $class:expr, $x0:expr, $cons:expr) => {
        Hs::new(stringify!($f), $class, &$x0, &$cons, $f::<f64>, $f::<super::ad::Hd>)
    };
}

pub fn problems() -> Vec<Hs> {
    let none: [Con; 0] = [];
    let s2 = 2f64.sqrt();
    let a = (1.0f64 / 4.2).sqrt().asin();
    let b = (5.0f64 / 7.2).sqrt().asin();
    vec![
        hs!(hs041, "nonconvex", [2.0, 2.0, 2.0, 2.0], [Eq]).lo(&[0.0; 4]).up(&[1.0, 1.0, 1.0, 2.0]),
        hs!(hs042, "equality", [1.0, 1.0, 1.0, 1.0], [Eq, Eq]),
        hs!(hs043, "inequality", [0.0, 0.0, 0.0, 0.0], [Ge, Ge, Ge]),
        hs!(hs044, "nonconvex", [0.0, 0.0, 0.0, 0.0], [Ge, Ge, Ge, Ge, Ge, Ge]).lo(&[0.0; 4]),
        hs!(hs045, "bounds", [2.0; 5], none).lo(&[0.0; 5]).up(&[1.0, 2.0, 3.0, 4.0, 5.0]),
        hs!(hs046, "equality", [s2 / 2.0, 1.75, 0.5, 2.0, 2.0], [Eq, Eq]),
        hs!(hs047, "nonconvex", [2.0, s2, -1.0, 2.0 - s2, 0.5], [Eq, Eq, Eq]),
        hs!(hs048, "equality", [3.0, 5.0, -3.0, 2.0, -2.0], [Eq, Eq]),
        hs!(hs048_red, "degenerate", [3.0, 5.0, -3.0, 2.0, -2.0], [Eq, Eq, Eq]),
        hs!(hs049, "equality", [10.0, 7.0, 2.0, -3.0, 0.8], [Eq, Eq]),
        hs!(hs050, "equality", [35.0, -31.0, 11.0, 5.0, -5.0], [Eq, Eq, Eq]),
        hs!(hs051, "equality", [2.5, 0.5, 2.0, -1.0, 0.5], [Eq, Eq, Eq]),
        hs!(hs052, "equality", [2.0; 5], [Eq, Eq, Eq]),
        hs!(hs053, "mixed", [2.0; 5], [Eq, Eq, Eq]).lo(&[-10.0; 5]).up(&[10.0; 5]),
        hs!(hs056, "nonconvex", [1.0, 1.0, 1.0, a, a, a, b], [Eq, Eq, Eq, Eq]),
        hs!(hs060, "mixed", [2.0, 2.0, 2.0], [Eq]).lo(&[-10.0; 3]).up(&[10.0; 3]),
        hs!(hs061, "equality", [0.0, 0.0, 0.0], [Eq, Eq]),
        hs!(hs064, "inequality", [1.0, 1.0, 1.0], [Ge]).lo(&[1e-5; 3]),
        hs!(hs065, "inequality", [-5.0, 5.0, 0.0], [Ge])
            .lo(&[-4.5, -4.5, -5.0])
            .up(&[4.5, 4.5, 5.0]),
        hs!(hs066, "inequality", [0.0, 1.05, 2.9], [Ge, Ge])
            .lo(&[0.0; 3])
            .up(&[100.0, 100.0, 10.0]),
        hs!(hs071, "nonconvex", [1.0, 5.0, 5.0, 1.0], [Range(25.0, INF), Range(40.0, 40.0)])
            .lo(&[1.0; 4])
            .up(&[5.0; 4]),
        hs!(hs076, "inequality", [0.5; 4], [Ge, Ge, Ge]).lo(&[0.0; 4]),
        hs!(hs077, "equality", [2.0; 5], [Eq, Eq]),
        hs!(hs078, "nonconvex", [-2.0, 1.5, 2.0, -1.0, -1.0], [Eq, Eq, Eq]),
        hs!(hs079, "equality", [2.0; 5], [Eq, Eq, Eq]),
        hs!(hs080, "nonconvex", [-2.0, 2.0, 2.0, -1.0, -1.0], [Eq, Eq, Eq])
            .lo(&[-2.3, -2.3, -3.2, -3.2, -3.2])
            .up(&[2.3, 2.3, 3.2, 3.2, 3.2]),
        hs!(hs100, "inequality", [1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0], [Ge, Ge, Ge, Ge]),
        hs!(hs110, "bounds", [9.0; 10], none).lo(&[2.001; 10]).up(&[9.999; 10]),
        hs!(hs113, "inequality", [2.0, 3.0, 5.0, 5.0, 1.0, 2.0, 7.0, 3.0, 6.0, 10.0], [Ge; 8]),
    ]
}
