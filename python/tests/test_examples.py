"""The examples run and check what they say (small grid; the Pinocchio workflow in full)."""

from __future__ import annotations

import csv
import subprocess
import sys

from conftest import RH5V2_DIR, ROOT


def test_pinocchio_workflow_passes_its_checks():
    r = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / "pinocchio_workflow.py"), "--model-dir", str(RH5V2_DIR)],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "verdict: PASS" in r.stdout and "all checks passed" in r.stdout


def test_payload_target_grid_writes_one_row_per_point(tmp_path):
    out = tmp_path / "grid.csv"
    r = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / "rh5_payload_target_grid.py"), "--masses", "5,7.5",
         "--dz", "0,0.05", "--intervals", "30", "--workers", "2", "--model-dir", str(RH5V2_DIR), "--out", str(out)],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    rows = list(csv.DictReader(out.open()))
    assert [(float(x["mass_per_hand_kg"]), float(x["target_dz_m"])) for x in rows] == [(5.0, 0.0), (7.5, 0.0), (5.0, 0.05), (7.5, 0.05)]
    assert all(x["status"] == "solved" for x in rows)
    # 7.5 kg per hand, unmoved targets, N = 30: the README's RH5 lift at N = 30 (5.118755).
    assert abs(float(rows[1]["objective"]) - 5.118755) < 1e-5
    # More payload or a higher target costs more.
    obj = [float(x["objective"]) for x in rows]
    assert obj[0] < obj[1] and obj[0] < obj[2] and obj[2] < obj[3]
