"""hybrid_trajopt.batch.solve_many: the same results on processes, threads and a local Ray cluster,
equal to solving the same warm-start chains one by one in this process."""

from __future__ import annotations

import os

import numpy as np
import pytest

import hybrid_trajopt as ht
from hybrid_trajopt.batch import solve_many
from conftest import ARM

# Ray: no usage-stats upload (no network beyond loopback), no dashboard.
os.environ["RAY_USAGE_STATS_ENABLED"] = "0"


@pytest.fixture(scope="module")
def variants():
    """8 hybrid-arm variants: 4 payload masses x 2 targets, neighbours next to each other."""
    base = ht.Problem.from_file(ARM).with_intervals(30)
    return [
        base.with_target("hand", [0.50, 0.23, z]).with_payload("hand", m)
        for z in (0.42, 0.45)
        for m in (1.0, 2.0, 3.0, 4.0)
    ]


@pytest.fixture(scope="module")
def expected(variants):
    """Chains of 4 solved in order, each warm-started from its predecessor."""
    out = []
    for chain in (variants[:4], variants[4:]):
        previous = None
        for p in chain:
            previous = ht.solve(p, warm_start=previous)
            out.append(previous)
    return out


def same(results, expected):
    assert len(results) == len(expected)
    for r, e in zip(results, expected):
        assert r.status == e.status and r.iterations == e.iterations
        assert r.objective == e.objective
        for k in ("q", "v", "a", "u", "lam"):
            assert np.array_equal(getattr(r, k), getattr(e, k)), k


def test_chains_warm_start_and_keep_the_order(variants, expected):
    assert all(r.success for r in expected)
    # Heavier payloads cost more: the results are in the order of the problems.
    objectives = [r.objective for r in expected]
    assert objectives[:4] == sorted(objectives[:4]) and objectives[4:] == sorted(objectives[4:])
    cold = [ht.solve(p) for p in variants[1:4]]
    assert sum(r.iterations for r in expected[1:4]) < sum(r.iterations for r in cold)


def test_process_backend(variants, expected):
    same(solve_many(variants, backend="process", workers=2, chunk_size=4), expected)


def test_thread_backend(variants, expected):
    same(solve_many(variants, backend="thread", workers=2, chunk_size=4), expected)


def test_ray_backend_on_a_local_cluster(variants, expected):
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, object_store_memory=100 * 2**20)
    try:
        same(solve_many(variants, backend="ray", chunk_size=4), expected)
        # The default chunking over the cluster's 2 CPUs is the same: 2 chains of 4.
        same(solve_many(variants, backend="ray"), expected)
    finally:
        ray.shutdown()


def test_without_warm_starts_every_problem_is_solved_cold(variants):
    results = solve_many(variants[:3], backend="thread", workers=3, warm_start=False)
    for p, r in zip(variants[:3], results):
        assert r.objective == ht.solve(p).objective


def test_bad_arguments_raise_valueerror(variants):
    with pytest.raises(ValueError, match="backend"):
        solve_many(variants, backend="dask")
    with pytest.raises(ValueError, match="chunk_size"):
        solve_many(variants, chunk_size=0)
    with pytest.raises(ValueError, match="problems\\[1\\]"):
        solve_many([variants[0], "problem.toml"])
    assert solve_many([]) == []
