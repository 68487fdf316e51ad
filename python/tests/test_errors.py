"""Bad input raises ValueError, unreadable files OSError, with the messages of sqp-solve."""

from __future__ import annotations

import pytest

import hybrid_trajopt as ht
from conftest import ARM, ROOT, cli_error


def arm_variant(tmp_path, old: str, new: str):
    """problems/hybrid_arm_lift.toml with `old` replaced by `new` (model paths made absolute)."""
    text = ARM.read_text()
    assert old in text
    text = text.replace('"../models/', f'"{ROOT}/models/')
    text = text.replace('"hybrid_arm_limits.toml"', f'"{ROOT}/problems/hybrid_arm_limits.toml"')
    path = tmp_path / "variant.toml"
    path.write_text(text.replace(old, new))
    return path


def test_missing_files_raise_oserror_with_the_cli_message(tmp_path):
    missing = tmp_path / "missing.toml"
    with pytest.raises(OSError) as e:
        ht.Problem.from_file(missing)
    assert str(e.value) == cli_error("solve", str(missing))
    with pytest.raises(OSError) as e:
        ht.Model.from_urdf(tmp_path / "missing.urdf")
    assert str(e.value) == cli_error("model", "--urdf", str(tmp_path / "missing.urdf"))
    with pytest.raises(OSError):
        ht.solve(ht.Problem.from_file(ARM).with_intervals(5), warm_start=tmp_path / "none.json")


@pytest.mark.parametrize(
    "old,new,needle",
    [
        ("duration = 1.0", "duration = 1.0\nduraton = 2.0", "duraton"),
        ("elbow = -0.5 }", "elbw = -0.5 }", "`elbw`"),
        ('frame = "hand"\ntarget', 'frame = "hnd"\ntarget', "`hnd`"),
        ("elbow = -0.5 }", "elbow = -3.0 }", "elbow"),
    ],
)
def test_bad_problem_files_raise_valueerror_with_the_cli_message(tmp_path, old, new, needle):
    path = arm_variant(tmp_path, old, new)
    with pytest.raises(ValueError) as e:
        ht.Problem.from_file(path)
    assert needle in str(e.value)
    assert str(e.value).rstrip("\n") == cli_error("solve", str(path))


def test_bad_study_variants_raise_valueerror():
    p = ht.Problem.from_file(ARM)
    with pytest.raises(ValueError, match="intervals must be >= 1"):
        p.with_intervals(0)
    with pytest.raises(ValueError, match="no \\[\\[cost.frame\\]\\] term tracks frame `elbow_link`"):
        p.with_target("elbow_link", [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="not finite"):
        p.with_target("hand", [0.0, float("nan"), 0.0])
    with pytest.raises(ValueError, match="nohand"):
        p.with_payload("nohand", 1.0)
    with pytest.raises(ValueError, match="mass"):
        p.with_payload("hand", -1.0)
    with pytest.raises(ValueError, match="full"):
        p.with_variant("partial")
    with pytest.raises(ValueError, match="`wrist`"):
        p.with_start({"wrist": 0.1})


def test_bad_solve_options_raise_valueerror():
    p = ht.Problem.from_file(ARM).with_intervals(5)
    with pytest.raises(ValueError, match="solver"):
        ht.solve(p, solver="newton")
    with pytest.raises(ValueError, match="max_time"):
        ht.solve(p, max_time=-1.0)
    with pytest.raises(ValueError, match="tol_primall"):
        ht.solve(p, settings={"tol_primall": 1e-6})
    with pytest.raises(ValueError, match="warm_start"):
        ht.solve(p, warm_start=42)


def test_bad_model_input_raises_valueerror():
    model = ht.Problem.from_file(ARM).model
    nv = model.nv
    with pytest.raises(ValueError, match=f"wrong size for q: expected {nv}, got 3"):
        model.rnea([0.0] * 3, [0.0] * nv, [0.0] * nv)
    with pytest.raises(ValueError, match="1-D"):
        model.crba([[0.0] * nv])
    with pytest.raises(ValueError, match="not an array of numbers"):
        model.crba(["a"] * nv)
    with pytest.raises(ValueError, match="unknown frame `nohand`"):
        model.frame_placement([0.0] * nv, "nohand")
    with pytest.raises(ValueError, match="unknown joint `nojoint`"):
        model.assemble({"nojoint": 1.0})
    with pytest.raises(ValueError, match="not an independent joint"):
        model.assemble({"elbow_act": 0.01})
    with pytest.raises(ValueError, match="payloads"):
        ht.Model.from_urdf(ROOT / "models" / "hybrid_arm.urdf", payloads=[{"frame": "hand", "mas": 1.0}])
    with pytest.raises(ValueError, match="matches no movable joint"):
        ht.Model.from_urdf(ROOT / "models" / "hybrid_arm.urdf", lock=["Head*"])
    with pytest.raises(ValueError, match="lock"):
        ht.Model.from_urdf(ROOT / "models" / "hybrid_arm.urdf", lock=3)
