#!/usr/bin/env bash
# Regenerates every Pinocchio reference file the Rust tests read (tests/data/ref/*.json), from
# the URDFs at run time. CI runs this before `cargo test`, so the dynamics tests always compare
# against a fresh evaluation by Pinocchio. Usage: python_ref/regenerate_references.sh [PYTHON]
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${1:-python_ref/.venv/bin/python}
RH5=../shared/models/rh5v2
out=tests/data/ref
for m in four_bar rrpr_arm hybrid_arm; do
  "$PY" python_ref/gen_reference.py --urdf models/$m.urdf --cases 10 --seed 1 --out $out/$m.json
done
"$PY" python_ref/gen_reference.py --urdf $RH5/RH5v2.urdf --cases 10 --seed 1 --out $out/rh5v2.json
"$PY" python_ref/gen_reference.py --urdf $RH5/RH5v2.urdf --locked 'Head*=0' \
  --payload GLBase_Link:7.5:0,0,0.10 --payload GRBase_Link:7.5:0,0,0.10 \
  --cases 10 --seed 2 --out $out/rh5v2_payload.json
"$PY" python_ref/check_closed_forms.py --out $out/closed_forms.json
"$PY" python_ref/gen_constrained_reference.py --urdf $RH5/RH5v2.urdf --loops $RH5/submechanisms.yml \
  --locked 'Head*=0' --payload GLBase_Link:7.5:0,0,0.10 --payload GRBase_Link:7.5:0,0,0.10 \
  --start ALShoulder1=-0.5,ARShoulder1=-0.5,ALShoulder3=-1.5708,ARShoulder3=-1.5708,ALElbow=-0.35,ARElbow=-0.35 \
  --force-frame GLBase_Link --cases 12 --seed 3 --out $out/rh5v2_constrained.json
