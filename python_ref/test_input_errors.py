"""Bad input to python_ref/hybrid gets a clear error naming the file and the joint/frame/loop.

Run: python python_ref/test_input_errors.py   (exit 1 on any failure; prints one line per case)
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from hybrid import (
    Dynamics, LoopFileError, ModelError, Payload, UrdfError, build_model, load_loops,
)

LINK = '<link name="{n}"><inertial><mass value="1.0"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial></link>'


def urdf(joints: str, links=("base", "l1", "l2")) -> str:
    return "<robot name='t'>" + "".join(LINK.format(n=n) for n in links) + joints + "</robot>"


J1 = ('<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
      '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
J2 = ('<joint name="j2" type="{t}"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>'
      '<axis xyz="0 1 0"/>{extra}</joint>')
LIM = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
GOOD = urdf(J1 + J2.format(t="revolute", extra=LIM))

LOOP_TOML = """
[[submechanism]]
name = "m"
type = "RR"
joints = ["j1", "j2"]
active = ["j1"]
independent = ["j1"]
[[submechanism.loop]]
name = "close"
point_frame = "l2"
point_offset = [0.1, 0.0, 0.0]
reference_frame = "base"
axes = {axes}
"""

YML = """submechanisms:
- name: m
  jointnames_spanningtree: [j1, j2]
  jointnames_active: [j1]
  jointnames_independent: [j1]
  loop_constraints:
  - cut_joint: j2
    predecessor_body: {pred}
    successor_body: base
    constraint_axes:
    - name: loopTX
      axis: {axis}
"""


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="hybrid_err_") as tmp:
        return run(Path(tmp))


def run(tmp: Path) -> int:

    def write(name: str, text: str) -> Path:
        p = tmp / name
        p.write_text(text)
        return p

    good = write("good.urdf", GOOD)
    cases = [
        ("mimic joint", UrdfError, "j2",
         lambda: build_model(write("m.urdf", urdf(J1 + J2.format(t="revolute", extra=LIM + '<mimic joint="j1"/>'))))),
        ("floating joint", UrdfError, "floating",
         lambda: build_model(write("f.urdf", urdf(J1 + J2.format(t="floating", extra=""))))),
        ("planar joint", UrdfError, "planar",
         lambda: build_model(write("p.urdf", urdf(J1 + J2.format(t="planar", extra=""))))),
        ("revolute without limit", UrdfError, "j2",
         lambda: build_model(write("nl.urdf", urdf(J1 + J2.format(t="revolute", extra=""))))),
        ("two roots", UrdfError, "root", lambda: build_model(write("r.urdf", urdf(J1, links=("base", "l1", "l2"))))),
        ("unknown child link", UrdfError, "l3",
         lambda: build_model(write("u.urdf", urdf(J1 + J2.format(t="revolute", extra=LIM).replace('"l2"', '"l3"'))))),
        ("malformed xml", UrdfError, "cannot read", lambda: build_model(write("x.urdf", "<robot><link"))),
        ("lock unknown joint", UrdfError, "nope", lambda: build_model(good, locked={"nope": 0.0})),
        ("lock value out of limits", ModelError, "j2", lambda: build_model(good, locked={"j2": 2.0})),
        ("payload on unknown frame", ModelError, "l9", lambda: build_model(good, payloads=[Payload("l9", 1.0)])),
        ("index of a locked joint", ModelError, "locked", lambda: build_model(good, locked={"j2": 0.5}).index("j2")),
        ("TOML unknown key", LoopFileError, "colour",
         lambda: load_loops(write("k.toml", LOOP_TOML.format(axes='["x"]') + 'colour = "red"\n'))),
        ("TOML non-unit axis", LoopFileError, "unit",
         lambda: load_loops(write("a.toml", LOOP_TOML.format(axes='[[1.0, 1.0, 0.0]]')))),
        ("TOML bad axis name", LoopFileError, "w", lambda: load_loops(write("b.toml", LOOP_TOML.format(axes='["w"]')))),
        ("TOML loop frame missing in URDF", LoopFileError, "l7",
         lambda: Dynamics(build_model(good), load_loops(write("c.toml", LOOP_TOML.format(axes='["x"]')
                                                             .replace('"l2"', '"l7"'))))),
        ("YAML cut link not a listed body", LoopFileError, "j2_Link",
         lambda: load_loops(write("d.yml", YML.format(pred="l1", axis="[0, 0, 0, 1, 0, 0]")))),
        ("YAML angular axis", LoopFileError, "angular",
         lambda: load_loops(write("e.yml", YML.format(pred="j2_Link", axis="[1, 0, 0, 0, 0, 0]")))),
    ]
    failures = 0
    for name, exc_type, needle, fn in cases:
        try:
            fn()
        except exc_type as exc:
            ok = needle in str(exc)
            print(f"{'ok  ' if ok else 'FAIL'} {name}: {exc}")
            failures += not ok
        except Exception as exc:  # noqa: BLE001 - any other exception type is a failure
            print(f"FAIL {name}: expected {exc_type.__name__}, got {type(exc).__name__}: {exc}")
            failures += 1
        else:
            print(f"FAIL {name}: no error raised")
            failures += 1

    # well-formed input: row names and residual at q = 0
    loops = load_loops(write("ok.toml", LOOP_TOML.format(axes='["x", [0.6, 0.8, 0.0]]')))
    dyn = Dynamics(build_model(good), loops)
    rows_ok = dyn.row_names == ["close/x", "close/a1"]
    phi0 = float(np.max(np.abs(np.array(dyn.phi([0.0, 0.0])))))
    ok = rows_ok and phi0 < 1e-15
    print(f"{'ok  ' if ok else 'FAIL'} valid TOML: rows {dyn.row_names}, |phi(0)| {phi0:.1e}")
    failures += not ok
    total = len(cases) + 1
    print(f"{total - failures} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
