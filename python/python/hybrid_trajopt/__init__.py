"""hybrid_trajopt: trajectory optimization for series-parallel hybrid robots, from Python.

Robots whose joints are driven through closed kinematic loops (linear actuators moving knees,
elbows, wrists and torsos through four-bars and parallel platforms): the optimal control problem
keeps every loop closure at position level and limits the actuators (stroke, speed, force).

Where to start::

    import hybrid_trajopt as ht
    problem = ht.Problem.from_file("problems/hybrid_arm_lift.toml")
    result = ht.solve(problem)
    print(result.status, result.objective)

- `Problem`: a lift problem file resolved against its model; `with_payload`, `with_target`,
  `with_intervals`, `with_variant`, `with_start` make variants for studies.
- `solve(problem, ...) -> Result`: status, objective, the trajectory as numpy arrays (`t`, `q`,
  `v`, `a`, `u`, `lam`), the summary as a dict, `save(dir)`.
- `Model`: rigid-body and loop-closure functions (RNEA, CRBA, their derivatives, frame
  placements, loop residual and Jacobian, assembly, actuation maps) on a URDF + loop file.
- `hybrid_trajopt.batch.solve_many`: many problems in parallel processes or on a Ray cluster,
  warm-starting neighbours.

Units are SI (m, rad, s, kg, N, N m); the base frame is the URDF root link's, z up. Bad input
raises `ValueError`, unreadable files `OSError`, with the messages of the `sqp-solve` CLI.
"""

from ._core import ActuationMap, Model, Problem, Result, solve

__all__ = ["ActuationMap", "Model", "Problem", "Result", "solve"]
