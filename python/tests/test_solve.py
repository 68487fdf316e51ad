"""hybrid_trajopt.solve against sqp-solve, Result contents, save, pickling, the GIL."""

from __future__ import annotations

import json
import pickle
import threading

import numpy as np

import hybrid_trajopt as ht
from conftest import ARM, ROOT, run_cli


def max_rel_diff(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    if a.size == 0:
        return 0.0
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


def test_arm_lift_equals_sqp_solve(tmp_path):
    r = run_cli("solve", str(ARM), "--out", str(tmp_path / "cli"), "--quiet")
    assert r.returncode == 0, r.stderr
    cli = json.loads((tmp_path / "cli" / "trajectory.json").read_text())
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())

    result = ht.solve(ht.Problem.from_file(ARM))
    assert result.status == cli_summary["status"] == "solved"
    assert result.success
    assert result.iterations == cli_summary["iterations"]
    assert abs(result.objective - cli["objective"]) <= 1e-12 * abs(cli["objective"])
    assert result.joint_names == cli["joint_names"]
    assert result.actuator_names == cli["actuator_names"]
    assert result.constraint_names == cli["constraint_names"]
    for ours, theirs in [("t", "t"), ("q", "q"), ("v", "v"), ("a", "a"), ("u", "u"), ("lam", "lambda")]:
        assert max_rel_diff(getattr(result, ours), cli[theirs]) <= 1e-12, ours
    n, nv = len(cli["t"]) - 1, len(cli["joint_names"])
    assert result.q.shape == (n + 1, nv) and result.a.shape == (n, nv)
    assert result.u.shape == (n, len(cli["actuator_names"]))
    assert result.lam.shape == (n, len(cli["constraint_names"]))
    assert result.q.dtype == np.float64 and result.q.flags.c_contiguous
    s = result.summary
    assert s["objective"] == result.objective and s["constraint_violation"] == cli_summary["constraint_violation"]
    assert s["tracking_error"] == cli_summary["tracking_error"]


def test_save_writes_the_cli_files(tmp_path):
    result = ht.solve(ht.Problem.from_file(ARM).with_intervals(20))
    result.save(tmp_path / "out")
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"trajectory.json", "summary.json", "tracking.svg", "actuator_efforts.svg"} <= names
    saved = json.loads((tmp_path / "out" / "trajectory.json").read_text())
    assert saved == result.trajectory
    assert np.array_equal(np.array(saved["q"]), result.q)
    # The saved trajectory warm-starts the CLI and Python alike.
    again = ht.solve(ht.Problem.from_file(ARM).with_intervals(20), warm_start=tmp_path / "out" / "trajectory.json")
    assert again.success and again.iterations <= 2
    assert abs(again.objective - result.objective) <= 1e-6 * result.objective


def test_options_reach_the_solver():
    p = ht.Problem.from_file(ARM).with_intervals(20)
    r = ht.solve(p, max_iter=1)
    assert r.status == "max_iterations" and r.iterations == 1 and not r.success
    r = ht.solve(p, settings={"max_iter": 2})
    assert r.status == "max_iterations" and r.iterations == 2
    full = ht.solve(p)
    warm = ht.solve(p, warm_start=full)
    assert warm.iterations < full.iterations
    r = ht.solve(p, max_time=1e-9)
    assert r.status == "time_limit"


def test_interior_point_reaches_the_sqp_optimum():
    p = ht.Problem.from_file(ARM)
    sqp = ht.solve(p)
    ipm = ht.solve(p, solver="ipm")
    assert ipm.status == "solved" and ipm.success
    assert abs(ipm.objective - sqp.objective) <= 1e-6 * abs(sqp.objective)
    assert ipm.summary["solver"]["solver"] == "ipm"
    assert ht.solve(p, solver="ipm", max_iter=2).status == "max_iterations"
    assert ht.solve(p, solver="ipm", max_time=1e-9).status == "time_limit"


def test_pickled_problems_and_results_are_equal():
    p = ht.Problem.from_file(ARM).with_intervals(15).with_payload("hand", 2.0)
    q = pickle.loads(pickle.dumps(p))
    assert repr(q) == repr(p) and q.payloads == p.payloads == [{"frame": "hand", "mass": 2.0, "offset": [0.0, 0.0, 0.0]}]
    r = ht.solve(q)
    assert r.objective == ht.solve(p).objective
    s = pickle.loads(pickle.dumps(r))
    assert s.objective == r.objective and s.status == r.status and s.summary == r.summary
    assert np.array_equal(s.q, r.q) and np.array_equal(s.lam, r.lam)


def test_study_variants_change_what_they_say():
    p = ht.Problem.from_file(ARM)
    assert p.intervals == 50 and p.variant == "full" and p.tree_limits is None
    assert p.with_intervals(10).intervals == 10 and abs(p.with_intervals(10).dt - 0.1) < 1e-15
    assert p.with_target("hand", [0.5, 0.2, 0.4]).targets == {"hand": [0.5, 0.2, 0.4]}
    assert p.with_payload("hand", 5.0).payloads[0]["mass"] == 5.0
    assert p.with_payload("hand", 0.0).payloads == []
    assert p.with_payload("forearm", 1.0, [0.1, 0.0, 0.0]).payloads[1] == {"frame": "forearm", "mass": 1.0, "offset": [0.1, 0.0, 0.0]}
    t = p.with_variant("tree", "lower")
    assert t.variant == "tree" and t.tree_limits == "lower" and t.model.nv < p.model.nv
    # A heavier payload needs more effort: the objective grows.
    light = ht.solve(p.with_intervals(20).with_payload("hand", 1.0))
    heavy = ht.solve(p.with_intervals(20).with_payload("hand", 4.0))
    assert light.success and heavy.success and heavy.objective > light.objective
    # The start moves the initial configuration.
    s = p.with_start({"shoulder_pitch": -0.3, "elbow": -0.5})
    assert s.q0[s.model.joint_names.index("shoulder_pitch")] == -0.3


def test_solve_releases_the_gil():
    p = ht.Problem.from_file(ARM).with_intervals(200)
    done = threading.Event()
    out = {}

    def work():
        out["r"] = ht.solve(p)
        done.set()

    t = threading.Thread(target=work)
    ticks = 0
    t.start()
    while not done.is_set():  # runs only while the solving thread does not hold the GIL
        ticks += 1
    t.join()
    assert out["r"].success
    assert ticks > 10_000, ticks


def test_readme_snippet_runs(capsys, monkeypatch):
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Python"):]
    code = section[section.index("```python") + len("```python"):]
    code = code[: code.index("```")]
    assert len(code.strip().splitlines()) <= 5, code
    monkeypatch.chdir(ROOT)
    exec(compile(code, "README.md", "exec"), {})
    printed = capsys.readouterr().out.split()
    assert printed[0] == "solved" and abs(float(printed[1]) - 0.5749377) < 1e-6, printed


def test_from_toml_and_from_dict_equal_from_file():
    import tomllib

    text = ARM.read_text()
    reference = ht.solve(ht.Problem.from_file(ARM))
    from_text = ht.solve(ht.Problem.from_toml(text, ARM.parent))
    from_dict = ht.solve(ht.Problem.from_dict(tomllib.loads(text), ARM.parent))
    for r in (from_text, from_dict):
        assert r.status == reference.status == "solved"
        assert r.iterations == reference.iterations
        assert abs(r.objective - reference.objective) <= 1e-12 * abs(reference.objective)
        assert max_rel_diff(r.q, reference.q) <= 1e-12
        assert max_rel_diff(r.u, reference.u) <= 1e-12


def test_from_toml_and_from_dict_reject_bad_input():
    import pytest
    import tomllib

    sections = tomllib.loads(ARM.read_text())
    sections["horizon"]["intervals"] = -3
    with pytest.raises(ValueError):
        ht.Problem.from_dict(sections, ARM.parent)
    with pytest.raises(ValueError):
        ht.Problem.from_dict({"model": None}, ARM.parent)
    with pytest.raises(ValueError):
        ht.Problem.from_toml("[horizon\nintervals = 3", ARM.parent)
