#!/usr/bin/env python3
"""IPOPT (through CasADi, exact Hessian) reference for the Hock-Schittkowski suite.

Every problem of tests/common/hs_a.rs and hs_b.rs is written here a second time, independently,
from Hock & Schittkowski (1981), and solved by IPOPT from the same starting point. The script
writes tests/data/hs_ipopt.json with, per problem: n, m, x0, f(x0) and g(x0) (so that the Rust
suite can check that both transcriptions agree), IPOPT's status, objective, x, multipliers and
iteration count, plus the versions and options used.

Constraint types: "eq" g(x) = 0, "ge" g(x) >= 0, ("range", lo, hi) lo <= g(x) <= hi.

Run:  python3 python_ref/hs_ipopt.py   (needs casadi and numpy, see requirements.txt)
"""

import contextlib
import json
import math
import os
import platform
import sys
import tempfile

import casadi as ca
import numpy as np

INF = math.inf
PROBLEMS = {}


def problem(name, cls, x0, cons=(), lo=None, up=None):
    """Registers fn(x) -> (f, [g_i]) as a problem."""

    def deco(fn):
        n = len(x0)
        PROBLEMS[name] = dict(
            name=name,
            cls=cls,
            x0=[float(v) for v in x0],
            cons=list(cons),
            lbx=[float(v) for v in (lo if lo is not None else [-INF] * n)],
            ubx=[float(v) for v in (up if up is not None else [INF] * n)],
            fn=fn,
        )
        return fn

    return deco


def rosen(x):
    return 100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2


problem("hs001", "bounds", [-2, 1], lo=[-INF, -1.5])(lambda x: (rosen(x), []))
problem("hs002", "bounds", [-2, 1], lo=[-INF, 1.5])(lambda x: (rosen(x), []))
problem("hs003", "bounds", [10, 1], lo=[-INF, 0])(
    lambda x: (x[1] + 1e-5 * (x[1] - x[0]) ** 2, []))
problem("hs004", "bounds", [1.125, 0.125], lo=[1, 0])(
    lambda x: ((x[0] + 1) ** 3 / 3 + x[1], []))
problem("hs005", "bounds", [0, 0], lo=[-1.5, -3], up=[4, 3])(
    lambda x: (ca.sin(x[0] + x[1]) + (x[0] - x[1]) ** 2 - 1.5 * x[0] + 2.5 * x[1] + 1, []))
problem("hs006", "equality", [-1.2, 1], ["eq"])(
    lambda x: ((1 - x[0]) ** 2, [10 * (x[1] - x[0] ** 2)]))
problem("hs007", "equality", [2, 2], ["eq"])(
    lambda x: (ca.log(1 + x[0] ** 2) - x[1], [(1 + x[0] ** 2) ** 2 + x[1] ** 2 - 4]))
problem("hs008", "equality", [2, 1], ["eq", "eq"])(
    lambda x: (-1 + 0 * x[0], [x[0] ** 2 + x[1] ** 2 - 25, x[0] * x[1] - 9]))
problem("hs009", "nonconvex", [0, 0], ["eq"])(
    lambda x: (ca.sin(math.pi * x[0] / 12) * ca.cos(math.pi * x[1] / 16), [4 * x[0] - 3 * x[1]]))
problem("hs010", "inequality", [-10, 10], ["ge"])(
    lambda x: (x[0] - x[1], [-3 * x[0] ** 2 + 2 * x[0] * x[1] - x[1] ** 2 + 1]))
problem("hs011", "inequality", [4.9, 0.1], ["ge"])(
    lambda x: ((x[0] - 5) ** 2 + x[1] ** 2 - 25, [-x[0] ** 2 + x[1]]))
problem("hs012", "inequality", [0, 0], ["ge"])(
    lambda x: (0.5 * x[0] ** 2 + x[1] ** 2 - x[0] * x[1] - 7 * x[0] - 7 * x[1],
               [25 - 4 * x[0] ** 2 - x[1] ** 2]))
problem("hs013", "degenerate", [-2, -2], ["ge"], lo=[0, 0])(
    lambda x: ((x[0] - 2) ** 2 + x[1] ** 2, [(1 - x[0]) ** 3 - x[1]]))
problem("hs014", "mixed", [2, 2], ["eq", "ge"])(
    lambda x: ((x[0] - 2) ** 2 + (x[1] - 1) ** 2,
               [x[0] - 2 * x[1] + 1, -x[0] ** 2 / 4 - x[1] ** 2 + 1]))
problem("hs015", "inequality", [-2, 1], ["ge", "ge"], up=[0.5, INF])(
    lambda x: (rosen(x), [x[0] * x[1] - 1, x[0] + x[1] ** 2]))
problem("hs016", "inequality", [-2, 1], ["ge", "ge"], lo=[-0.5, -INF], up=[0.5, 1])(
    lambda x: (rosen(x), [x[0] + x[1] ** 2, x[0] ** 2 + x[1]]))
problem("hs017", "inequality", [-2, 1], ["ge", "ge"], lo=[-0.5, -INF], up=[0.5, 1])(
    lambda x: (rosen(x), [x[1] ** 2 - x[0], x[0] ** 2 - x[1]]))
problem("hs018", "inequality", [2, 2], ["ge", "ge"], lo=[2, 0], up=[50, 50])(
    lambda x: (0.01 * x[0] ** 2 + x[1] ** 2, [x[0] * x[1] - 25, x[0] ** 2 + x[1] ** 2 - 25]))
problem("hs019", "nonconvex", [20.1, 5.84], ["ge", "ge"], lo=[13, 0], up=[100, 100])(
    lambda x: ((x[0] - 10) ** 3 + (x[1] - 20) ** 3,
               [(x[0] - 5) ** 2 + (x[1] - 5) ** 2 - 100,
                -(x[1] - 5) ** 2 - (x[0] - 6) ** 2 + 82.81]))
problem("hs020", "inequality", [-2, 1], ["ge"] * 3, lo=[-0.5, -INF], up=[0.5, INF])(
    lambda x: (rosen(x), [x[0] + x[1] ** 2, x[0] ** 2 + x[1], x[0] ** 2 + x[1] ** 2 - 1]))
problem("hs021", "inequality", [-1, -1], ["ge"], lo=[2, -50], up=[50, 50])(
    lambda x: (0.01 * x[0] ** 2 + x[1] ** 2 - 100, [10 * x[0] - x[1] - 10]))
problem("hs022", "inequality", [2, 2], ["ge", "ge"])(
    lambda x: ((x[0] - 2) ** 2 + (x[1] - 1) ** 2, [-x[0] - x[1] + 2, -x[0] ** 2 + x[1]]))
problem("hs023", "inequality", [3, 1], ["ge"] * 5, lo=[-50, -50], up=[50, 50])(
    lambda x: (x[0] ** 2 + x[1] ** 2,
               [x[0] + x[1] - 1, x[0] ** 2 + x[1] ** 2 - 1, 9 * x[0] ** 2 + x[1] ** 2 - 9,
                x[0] ** 2 - x[1], x[1] ** 2 - x[0]]))
S3 = math.sqrt(3)
problem("hs024", "nonconvex", [1, 0.5], ["ge", ("range", 0, 6)], lo=[0, 0])(
    lambda x: (((x[0] - 3) ** 2 - 9) * x[1] ** 3 / (27 * S3),
               [x[0] / S3 - x[1], x[0] + S3 * x[1]]))
problem("hs026", "equality", [-2.6, 2, 2], ["eq"])(
    lambda x: ((x[0] - x[1]) ** 2 + (x[1] - x[2]) ** 4, [(1 + x[1] ** 2) * x[0] + x[2] ** 4 - 3]))
problem("hs027", "equality", [2, 2, 2], ["eq"])(
    lambda x: (0.01 * (x[0] - 1) ** 2 + (x[1] - x[0] ** 2) ** 2, [x[0] + x[2] ** 2 + 1]))


def hs028(x):
    return (x[0] + x[1]) ** 2 + (x[1] + x[2]) ** 2, [x[0] + 2 * x[1] + 3 * x[2] - 1]


problem("hs028", "equality", [-4, 1, 1], ["eq"])(hs028)
problem("hs028_dup", "degenerate", [-4, 1, 1], ["eq", "eq"])(
    lambda x: (hs028(x)[0], hs028(x)[1] * 2))
problem("hs029", "nonconvex", [1, 1, 1], ["ge"])(
    lambda x: (-x[0] * x[1] * x[2], [-x[0] ** 2 - 2 * x[1] ** 2 - 4 * x[2] ** 2 + 48]))
problem("hs030", "inequality", [1, 1, 1], ["ge"], lo=[1, -10, -10], up=[10, 10, 10])(
    lambda x: (x[0] ** 2 + x[1] ** 2 + x[2] ** 2, [x[0] ** 2 + x[1] ** 2 - 1]))
problem("hs031", "inequality", [1, 1, 1], ["ge"], lo=[-10, 1, -10], up=[10, 10, 1])(
    lambda x: (9 * x[0] ** 2 + x[1] ** 2 + 9 * x[2] ** 2, [x[0] * x[1] - 1]))
problem("hs032", "mixed", [0.1, 0.7, 0.2], ["ge", "eq"], lo=[0, 0, 0])(
    lambda x: ((x[0] + 3 * x[1] + x[2]) ** 2 + 4 * (x[0] - x[1]) ** 2,
               [6 * x[1] + 4 * x[2] - x[0] ** 3 - 3, 1 - x[0] - x[1] - x[2]]))
problem("hs033", "nonconvex", [0, 0, 3], ["ge", "ge"], lo=[0, 0, 0], up=[INF, INF, 5])(
    lambda x: ((x[0] - 1) * (x[0] - 2) * (x[0] - 3) + x[2],
               [x[2] ** 2 - x[0] ** 2 - x[1] ** 2, x[0] ** 2 + x[1] ** 2 + x[2] ** 2 - 4]))
problem("hs034", "inequality", [0, 1.05, 2.9], ["ge", "ge"], lo=[0, 0, 0], up=[100, 100, 10])(
    lambda x: (-x[0], [x[1] - ca.exp(x[0]), x[2] - ca.exp(x[1])]))
problem("hs035", "inequality", [0.5, 0.5, 0.5], ["ge"], lo=[0, 0, 0])(
    lambda x: (9 - 8 * x[0] - 6 * x[1] - 4 * x[2] + 2 * x[0] ** 2 + 2 * x[1] ** 2 + x[2] ** 2
               + 2 * x[0] * x[1] + 2 * x[0] * x[2], [3 - x[0] - x[1] - 2 * x[2]]))
problem("hs036", "nonconvex", [10, 10, 10], ["ge"], lo=[0, 0, 0], up=[20, 11, 42])(
    lambda x: (-x[0] * x[1] * x[2], [72 - x[0] - 2 * x[1] - 2 * x[2]]))
problem("hs037", "nonconvex", [10, 10, 10], ["ge", "ge"], lo=[0, 0, 0], up=[42, 42, 42])(
    lambda x: (-x[0] * x[1] * x[2], [72 - x[0] - 2 * x[1] - 2 * x[2], x[0] + 2 * x[1] + 2 * x[2]]))
problem("hs038", "bounds", [-3, -1, -3, -1], lo=[-10] * 4, up=[10] * 4)(
    lambda x: (100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2 + 90 * (x[3] - x[2] ** 2) ** 2
               + (1 - x[2]) ** 2 + 10.1 * ((x[1] - 1) ** 2 + (x[3] - 1) ** 2)
               + 19.8 * (x[1] - 1) * (x[3] - 1), []))


def hs039(x):
    return -x[0], [x[1] - x[0] ** 3 - x[2] ** 2, x[0] ** 2 - x[1] - x[3] ** 2]


problem("hs039", "equality", [2, 2, 2, 2], ["eq", "eq"])(hs039)
problem("hs039_dup", "degenerate", [2, 2, 2, 2], ["eq"] * 3)(
    lambda x: (hs039(x)[0], hs039(x)[1] + [hs039(x)[1][0]]))
problem("hs040", "equality", [0.8] * 4, ["eq"] * 3)(
    lambda x: (-x[0] * x[1] * x[2] * x[3],
               [x[0] ** 3 + x[1] ** 2 - 1, x[0] ** 2 * x[3] - x[2], x[3] ** 2 - x[1]]))
problem("hs041", "nonconvex", [2] * 4, ["eq"], lo=[0] * 4, up=[1, 1, 1, 2])(
    lambda x: (2 - x[0] * x[1] * x[2], [x[0] + 2 * x[1] + 2 * x[2] - x[3]]))
problem("hs042", "equality", [1] * 4, ["eq", "eq"])(
    lambda x: ((x[0] - 1) ** 2 + (x[1] - 2) ** 2 + (x[2] - 3) ** 2 + (x[3] - 4) ** 2,
               [x[0] - 2, x[2] ** 2 + x[3] ** 2 - 2]))
problem("hs043", "inequality", [0] * 4, ["ge"] * 3)(
    lambda x: (x[0] ** 2 + x[1] ** 2 + 2 * x[2] ** 2 + x[3] ** 2 - 5 * x[0] - 5 * x[1] - 21 * x[2]
               + 7 * x[3],
               [8 - x[0] ** 2 - x[1] ** 2 - x[2] ** 2 - x[3] ** 2 - x[0] + x[1] - x[2] + x[3],
                10 - x[0] ** 2 - 2 * x[1] ** 2 - x[2] ** 2 - 2 * x[3] ** 2 + x[0] + x[3],
                5 - 2 * x[0] ** 2 - x[1] ** 2 - x[2] ** 2 - 2 * x[0] + x[1] + x[3]]))
problem("hs044", "nonconvex", [0] * 4, ["ge"] * 6, lo=[0] * 4)(
    lambda x: (x[0] - x[1] - x[2] - x[0] * x[2] + x[0] * x[3] + x[1] * x[2] - x[1] * x[3],
               [8 - x[0] - 2 * x[1], 12 - 4 * x[0] - x[1], 12 - 3 * x[0] - 4 * x[1],
                8 - 2 * x[2] - x[3], 8 - x[2] - 2 * x[3], 5 - x[2] - x[3]]))
problem("hs045", "bounds", [2] * 5, lo=[0] * 5, up=[1, 2, 3, 4, 5])(
    lambda x: (2 - x[0] * x[1] * x[2] * x[3] * x[4] / 120, []))
S2 = math.sqrt(2)
problem("hs046", "equality", [S2 / 2, 1.75, 0.5, 2, 2], ["eq", "eq"])(
    lambda x: ((x[0] - x[1]) ** 2 + (x[2] - 1) ** 2 + (x[3] - 1) ** 4 + (x[4] - 1) ** 6,
               [x[0] ** 2 * x[3] + ca.sin(x[3] - x[4]) - 1, x[1] + x[2] ** 4 * x[3] ** 2 - 2]))
problem("hs047", "nonconvex", [2, S2, -1, 2 - S2, 0.5], ["eq"] * 3)(
    lambda x: ((x[0] - x[1]) ** 2 + (x[1] - x[2]) ** 3 + (x[2] - x[3]) ** 4 + (x[3] - x[4]) ** 4,
               [x[0] + x[1] ** 2 + x[2] ** 3 - 3, x[1] - x[2] ** 2 + x[3] - 1, x[0] * x[4] - 1]))


def hs048(x):
    return ((x[0] - 1) ** 2 + (x[1] - x[2]) ** 2 + (x[3] - x[4]) ** 2,
            [x[0] + x[1] + x[2] + x[3] + x[4] - 5, x[2] - 2 * (x[3] + x[4]) + 3])


problem("hs048", "equality", [3, 5, -3, 2, -2], ["eq", "eq"])(hs048)
problem("hs048_red", "degenerate", [3, 5, -3, 2, -2], ["eq"] * 3)(
    lambda x: (hs048(x)[0], hs048(x)[1] + [hs048(x)[1][0] + hs048(x)[1][1]]))
problem("hs049", "equality", [10, 7, 2, -3, 0.8], ["eq", "eq"])(
    lambda x: ((x[0] - x[1]) ** 2 + (x[2] - 1) ** 2 + (x[3] - 1) ** 4 + (x[4] - 1) ** 6,
               [x[0] + x[1] + x[2] + 4 * x[3] - 7, x[2] + 5 * x[4] - 6]))
problem("hs050", "equality", [35, -31, 11, 5, -5], ["eq"] * 3)(
    lambda x: ((x[0] - x[1]) ** 2 + (x[1] - x[2]) ** 2 + (x[2] - x[3]) ** 4 + (x[3] - x[4]) ** 2,
               [x[0] + 2 * x[1] + 3 * x[2] - 6, x[1] + 2 * x[2] + 3 * x[3] - 6,
                x[2] + 2 * x[3] + 3 * x[4] - 6]))
problem("hs051", "equality", [2.5, 0.5, 2, -1, 0.5], ["eq"] * 3)(
    lambda x: ((x[0] - x[1]) ** 2 + (x[1] + x[2] - 2) ** 2 + (x[3] - 1) ** 2 + (x[4] - 1) ** 2,
               [x[0] + 3 * x[1] - 4, x[2] + x[3] - 2 * x[4], x[1] - x[4]]))


def hs052(x):
    return ((4 * x[0] - x[1]) ** 2 + (x[1] + x[2] - 2) ** 2 + (x[3] - 1) ** 2 + (x[4] - 1) ** 2,
            [x[0] + 3 * x[1], x[2] + x[3] - 2 * x[4], x[1] - x[4]])


problem("hs052", "equality", [2] * 5, ["eq"] * 3)(hs052)
problem("hs053", "mixed", [2] * 5, ["eq"] * 3, lo=[-10] * 5, up=[10] * 5)(
    lambda x: ((x[0] - x[1]) ** 2 + (x[1] + x[2] - 2) ** 2 + (x[3] - 1) ** 2 + (x[4] - 1) ** 2,
               hs052(x)[1]))
A56 = math.asin(math.sqrt(1 / 4.2))
B56 = math.asin(math.sqrt(5 / 7.2))
problem("hs056", "nonconvex", [1, 1, 1, A56, A56, A56, B56], ["eq"] * 4)(
    lambda x: (-x[0] * x[1] * x[2],
               [x[0] - 4.2 * ca.sin(x[3]) ** 2, x[1] - 4.2 * ca.sin(x[4]) ** 2,
                x[2] - 4.2 * ca.sin(x[5]) ** 2,
                x[0] + 2 * x[1] + 2 * x[2] - 7.2 * ca.sin(x[6]) ** 2]))
problem("hs060", "mixed", [2, 2, 2], ["eq"], lo=[-10] * 3, up=[10] * 3)(
    lambda x: ((x[0] - 1) ** 2 + (x[0] - x[1]) ** 2 + (x[1] - x[2]) ** 4,
               [x[0] * (1 + x[1] ** 2) + x[2] ** 4 - 4 - 3 * S2]))
problem("hs061", "equality", [0, 0, 0], ["eq", "eq"])(
    lambda x: (4 * x[0] ** 2 + 2 * x[1] ** 2 + 2 * x[2] ** 2 - 33 * x[0] + 16 * x[1] - 24 * x[2],
               [3 * x[0] - 2 * x[1] ** 2 - 7, 4 * x[0] - x[2] ** 2 - 11]))
problem("hs064", "inequality", [1, 1, 1], ["ge"], lo=[1e-5] * 3)(
    lambda x: (5 * x[0] + 50000 / x[0] + 20 * x[1] + 72000 / x[1] + 10 * x[2] + 144000 / x[2],
               [1 - 4 / x[0] - 32 / x[1] - 120 / x[2]]))
problem("hs065", "inequality", [-5, 5, 0], ["ge"], lo=[-4.5, -4.5, -5], up=[4.5, 4.5, 5])(
    lambda x: ((x[0] - x[1]) ** 2 + (x[0] + x[1] - 10) ** 2 / 9 + (x[2] - 5) ** 2,
               [48 - x[0] ** 2 - x[1] ** 2 - x[2] ** 2]))
problem("hs066", "inequality", [0, 1.05, 2.9], ["ge", "ge"], lo=[0] * 3, up=[100, 100, 10])(
    lambda x: (0.2 * x[2] - 0.8 * x[0], [x[1] - ca.exp(x[0]), x[2] - ca.exp(x[1])]))
problem("hs071", "nonconvex", [1, 5, 5, 1], [("range", 25, INF), ("range", 40, 40)],
        lo=[1] * 4, up=[5] * 4)(
    lambda x: (x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
               [x[0] * x[1] * x[2] * x[3], x[0] ** 2 + x[1] ** 2 + x[2] ** 2 + x[3] ** 2]))
problem("hs076", "inequality", [0.5] * 4, ["ge"] * 3, lo=[0] * 4)(
    lambda x: (x[0] ** 2 + 0.5 * x[1] ** 2 + x[2] ** 2 + 0.5 * x[3] ** 2 - x[0] * x[2]
               + x[2] * x[3] - x[0] - 3 * x[1] + x[2] - x[3],
               [5 - x[0] - 2 * x[1] - x[2] - x[3], 4 - 3 * x[0] - x[1] - 2 * x[2] + x[3],
                x[1] + 4 * x[2] - 1.5]))
problem("hs077", "equality", [2] * 5, ["eq", "eq"])(
    lambda x: ((x[0] - 1) ** 2 + (x[0] - x[1]) ** 2 + (x[2] - 1) ** 2 + (x[3] - 1) ** 4
               + (x[4] - 1) ** 6,
               [x[0] ** 2 * x[3] + ca.sin(x[3] - x[4]) - 2 * S2,
                x[1] + x[2] ** 4 * x[3] ** 2 - 8 - S2]))


def hs078_cons(x):
    return [x[0] ** 2 + x[1] ** 2 + x[2] ** 2 + x[3] ** 2 + x[4] ** 2 - 10,
            x[1] * x[2] - 5 * x[3] * x[4], x[0] ** 3 + x[1] ** 3 + 1]


problem("hs078", "nonconvex", [-2, 1.5, 2, -1, -1], ["eq"] * 3)(
    lambda x: (x[0] * x[1] * x[2] * x[3] * x[4], hs078_cons(x)))
problem("hs079", "equality", [2] * 5, ["eq"] * 3)(
    lambda x: ((x[0] - 1) ** 2 + (x[0] - x[1]) ** 2 + (x[1] - x[2]) ** 2 + (x[2] - x[3]) ** 4
               + (x[3] - x[4]) ** 4,
               [x[0] + x[1] ** 2 + x[2] ** 3 - 2 - 3 * S2, x[1] - x[2] ** 2 + x[3] + 2 - 2 * S2,
                x[0] * x[4] - 2]))
problem("hs080", "nonconvex", [-2, 2, 2, -1, -1], ["eq"] * 3,
        lo=[-2.3, -2.3, -3.2, -3.2, -3.2], up=[2.3, 2.3, 3.2, 3.2, 3.2])(
    lambda x: (ca.exp(x[0] * x[1] * x[2] * x[3] * x[4]), hs078_cons(x)))
problem("hs100", "inequality", [1, 2, 0, 4, 0, 1, 1], ["ge"] * 4)(
    lambda x: ((x[0] - 10) ** 2 + 5 * (x[1] - 12) ** 2 + x[2] ** 4 + 3 * (x[3] - 11) ** 2
               + 10 * x[4] ** 6 + 7 * x[5] ** 2 + x[6] ** 4 - 4 * x[5] * x[6] - 10 * x[5]
               - 8 * x[6],
               [127 - 2 * x[0] ** 2 - 3 * x[1] ** 4 - x[2] - 4 * x[3] ** 2 - 5 * x[4],
                282 - 7 * x[0] - 3 * x[1] - 10 * x[2] ** 2 - x[3] + x[4],
                196 - 23 * x[0] - x[1] ** 2 - 6 * x[5] ** 2 + 8 * x[6],
                -4 * x[0] ** 2 - x[1] ** 2 + 3 * x[0] * x[1] - 2 * x[2] ** 2 - 5 * x[5]
                + 11 * x[6]]))


def hs110(x):
    s = 0
    p = 1
    for i in range(10):
        s = s + ca.log(x[i] - 2) ** 2 + ca.log(10 - x[i]) ** 2
        p = p * x[i]
    return s - p ** 0.2, []


problem("hs110", "bounds", [9] * 10, lo=[2.001] * 10, up=[9.999] * 10)(hs110)
problem("hs113", "inequality", [2, 3, 5, 5, 1, 2, 7, 3, 6, 10], ["ge"] * 8)(
    lambda x: (x[0] ** 2 + x[1] ** 2 + x[0] * x[1] - 14 * x[0] - 16 * x[1] + (x[2] - 10) ** 2
               + 4 * (x[3] - 5) ** 2 + (x[4] - 3) ** 2 + 2 * (x[5] - 1) ** 2 + 5 * x[6] ** 2
               + 7 * (x[7] - 11) ** 2 + 2 * (x[8] - 10) ** 2 + (x[9] - 7) ** 2 + 45,
               [105 - 4 * x[0] - 5 * x[1] + 3 * x[6] - 9 * x[7],
                -10 * x[0] + 8 * x[1] + 17 * x[6] - 2 * x[7],
                8 * x[0] - 2 * x[1] - 5 * x[8] + 2 * x[9] + 12,
                -3 * (x[0] - 2) ** 2 - 4 * (x[1] - 3) ** 2 - 2 * x[2] ** 2 + 7 * x[3] + 120,
                -5 * x[0] ** 2 - 8 * x[1] - (x[2] - 6) ** 2 + 2 * x[3] + 40,
                -0.5 * (x[0] - 8) ** 2 - 2 * (x[1] - 4) ** 2 - 3 * x[4] ** 2 + x[5] + 30,
                -x[0] ** 2 - 2 * (x[1] - 2) ** 2 + 2 * x[0] * x[1] - 14 * x[4] + 6 * x[5],
                3 * x[0] - 6 * x[1] - 12 * (x[8] - 8) ** 2 + 7 * x[9]]))

# Optimal objective values from Hock & Schittkowski (1981), used only to flag transcription
# errors when this script runs (printed, not stored as a reference).
LITERATURE = {
    "hs001": 0.0, "hs002": 0.0504261879, "hs003": 0.0, "hs004": 8 / 3, "hs005": -1.9132229549,
    "hs006": 0.0, "hs007": -S3, "hs008": -1.0, "hs009": -0.5, "hs010": -1.0,
    "hs011": -8.498464223, "hs012": -30.0, "hs013": 1.0, "hs014": 9 - 2.875 * math.sqrt(7),
    "hs015": 306.5, "hs016": 0.25, "hs017": 1.0, "hs018": 5.0, "hs019": -6961.81381,
    "hs020": 40.19873, "hs021": -99.96, "hs022": 1.0, "hs023": 2.0, "hs024": -1.0, "hs026": 0.0,
    "hs027": 0.04, "hs028": 0.0, "hs028_dup": 0.0, "hs029": -16 * S2, "hs030": 1.0,
    "hs031": 6.0, "hs032": 1.0, "hs033": S2 - 6, "hs034": -math.log(math.log(10)),
    "hs035": 1 / 9, "hs036": -3300.0, "hs037": -3456.0, "hs038": 0.0, "hs039": -1.0,
    "hs039_dup": -1.0, "hs040": -0.25, "hs041": 52 / 27, "hs042": 28 - 10 * S2, "hs043": -44.0,
    "hs044": -15.0, "hs045": 1.0, "hs046": 0.0, "hs047": 0.0, "hs048": 0.0, "hs048_red": 0.0,
    "hs049": 0.0, "hs050": 0.0, "hs051": 0.0, "hs052": 1859 / 349, "hs053": 176 / 43,
    "hs056": -3.456, "hs060": 0.0325682, "hs061": -143.646142, "hs064": 6299.842428,
    "hs065": 0.9535288567, "hs066": 0.5181632741, "hs071": 17.0140173, "hs076": -4.681818181,
    "hs077": 0.24150513, "hs078": -2.91970041, "hs079": 0.0787768209, "hs080": 0.0539498478,
    "hs100": 680.6300573, "hs110": -45.77846971, "hs113": 24.3062091,
}

IPOPT_OPTIONS = {"tol": 1e-10, "max_iter": 3000, "print_level": 0, "sb": "yes"}


def bounds_of(cons):
    lbg, ubg = [], []
    for c in cons:
        if c == "eq":
            lbg.append(0.0)
            ubg.append(0.0)
        elif c == "ge":
            lbg.append(0.0)
            ubg.append(INF)
        else:
            lbg.append(float(c[1]))
            ubg.append(float(c[2]))
    return lbg, ubg


@contextlib.contextmanager
def captured_stdout():
    """Captures the C-level stdout (IPOPT prints its banner there)."""
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 1)
        out = {}
        try:
            yield out
        finally:
            sys.stdout.flush()
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            out["text"] = tmp.read().decode(errors="replace")


def ipopt_version():
    x = ca.SX.sym("x")
    with captured_stdout() as out:
        s = ca.nlpsol("v", "ipopt", {"x": x, "f": (x - 1) ** 2}, {"ipopt.print_level": 5})
        s(x0=0)
    for line in out["text"].splitlines():
        if "Ipopt version" in line:
            return line.split("Ipopt version")[1].split(",")[0].strip()
    return "unknown"


def solve(p):
    n = len(p["x0"])
    x = ca.SX.sym("x", n)
    f, g = p["fn"](x)
    g = ca.vertcat(*g) if g else ca.SX(0, 1)
    ff = ca.Function("fg", [x], [f, g])
    f0, g0 = ff(p["x0"])
    lbg, ubg = bounds_of(p["cons"])
    opts = {"ipopt." + k: v for k, v in IPOPT_OPTIONS.items()}
    opts["print_time"] = False
    solver = ca.nlpsol(p["name"], "ipopt", {"x": x, "f": f, "g": g}, opts)
    r = solver(x0=p["x0"], lbx=p["lbx"], ubx=p["ubx"], lbg=lbg, ubg=ubg)
    st = solver.stats()
    return {
        "class": p["cls"],
        "n": n,
        "m": len(lbg),
        "x0": p["x0"],
        "f0": float(f0),
        "g0": np.array(g0).ravel().tolist(),
        "status": st["return_status"],
        "success": bool(st["success"]),
        "objective": float(r["f"]),
        "x": np.array(r["x"]).ravel().tolist(),
        "lam_g": np.array(r["lam_g"]).ravel().tolist(),
        "lam_x": np.array(r["lam_x"]).ravel().tolist(),
        "iterations": int(st["iter_count"]),
    }


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out_path = os.path.join(root, "tests", "data", "hs_ipopt.json")
    results = {}
    for name in sorted(PROBLEMS):
        r = solve(PROBLEMS[name])
        lit = LITERATURE.get(name)
        flag = ""
        if lit is not None and abs(r["objective"] - lit) > 1e-5 * max(1.0, abs(lit)):
            flag = f"  (literature {lit:.10g}: different local optimum or transcription error)"
        print(f"{name:10s} {r['status']:22s} f={r['objective']:.10g} it={r['iterations']}{flag}")
        results[name] = r
    doc = {
        "generator": "python_ref/hs_ipopt.py",
        "casadi_version": ca.__version__,
        "ipopt_version": ipopt_version(),
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "ipopt_options": IPOPT_OPTIONS,
        "problems": results,
    }
    with open(out_path, "w") as fh:
        json.dump(doc, fh, indent=1, allow_nan=True)
        fh.write("\n")
    print(f"wrote {out_path} ({len(results)} problems)")


if __name__ == "__main__":
    main()
