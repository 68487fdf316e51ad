"""Shared paths and helpers of the hybrid_trajopt tests (run from anywhere: paths are absolute).

`sqp-solve` is the release binary of the repository (target/release/sqp-solve, built by
`cargo build --release`; `.ci/run` builds it before these tests); HT_SQP_SOLVE overrides it.
The RH5v2 model is read from ../shared/models/rh5v2 next to the repository (or RH5V2_DIR).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PROBLEMS = ROOT / "problems"
ARM = PROBLEMS / "hybrid_arm_lift.toml"
RH5 = PROBLEMS / "rh5_lift_15kg.toml"
RH5V2_DIR = Path(os.environ.get("RH5V2_DIR", ROOT.parent / "shared" / "models" / "rh5v2")).resolve()

# python_ref/ (Pinocchio-only references) is imported by the cross-check tests.
sys.path.insert(0, str(ROOT / "python_ref"))


def sqp_solve_binary() -> Path:
    path = Path(os.environ.get("HT_SQP_SOLVE", ROOT / "target" / "release" / "sqp-solve"))
    if not path.is_file():
        pytest.fail(f"{path} is missing: build it with `cargo build --release` (or set HT_SQP_SOLVE)")
    return path


def run_cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """sqp-solve with `args`, from the repository root (so ${RH5V2_DIR} resolves as for the tests)."""
    return subprocess.run([str(sqp_solve_binary()), *args], cwd=cwd, capture_output=True, text=True)


def cli_error(*args: str) -> str:
    """The message sqp-solve prints after `error: ` (it must fail)."""
    r = run_cli(*args)
    assert r.returncode == 1, f"sqp-solve {' '.join(args)} exited {r.returncode}: {r.stderr}"
    start = r.stderr.rfind("error: ")
    assert start >= 0, r.stderr
    return r.stderr[start + len("error: "):].rstrip("\n")
