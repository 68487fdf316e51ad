"""Initial guess from another solution (`--warm-start trajectory.json`): the entry point here is `warm_start`.

Vectors are matched by name (joints, actuators, loop rows); names the file lacks keep the default
guess of ocp_spec.md section 3. If the file's N differs, knots are interpolated linearly in
normalised time s = k/N, interval quantities at the interval midpoints. Knot 0 stays the start.
"""

from __future__ import annotations

import numpy as np

from .transcription import Transcription


def _resample(arr: np.ndarray, n_out: int, knots: bool) -> np.ndarray:
    n_in = arr.shape[0]
    if n_in == n_out:
        return arr
    if knots:
        s_in, s_out = np.linspace(0, 1, n_in), np.linspace(0, 1, n_out)
    else:
        s_in, s_out = (np.arange(n_in) + 0.5) / n_in, (np.arange(n_out) + 0.5) / n_out
    return np.stack([np.interp(s_out, s_in, arr[:, j]) for j in range(arr.shape[1])], axis=1) if arr.shape[1] \
        else np.zeros((n_out, 0))


def warm_start(tr: Transcription, doc: dict) -> tuple[dict, dict]:
    """(guess arrays, counts of matched names per quantity) from trajectory document `doc`."""
    ocp = tr.ocp
    guess = tr.initial_guess()
    matched = {}
    spec = [("q", "joint_names", ocp.joint_names, True), ("v", "joint_names", ocp.joint_names, True),
            ("a", "joint_names", ocp.joint_names, False), ("u", "actuator_names", ocp.active, False),
            ("lam", "constraint_names", ocp.rows, False)]
    for key, names_key, want, knots in spec:
        src_key = "lambda" if key == "lam" else key
        names = doc.get(names_key, [])
        rows = doc.get(src_key, [])
        if not names or not rows:
            matched[key] = 0
            continue
        arr = np.asarray(rows, dtype=float).reshape(len(rows), len(names))
        arr = _resample(arr, tr.N + 1 if knots else tr.N, knots)
        idx = {n: i for i, n in enumerate(names)}
        hits = [(j, idx[n]) for j, n in enumerate(want) if n in idx]
        for j, i in hits:
            if knots:
                guess[key][1:, j] = arr[1:, i]
            else:
                guess[key][:, j] = arr[:, i]
        matched[key] = len(hits)
    return guess, matched
