"""Batch solves: many problems in parallel processes, threads, or on a Ray cluster.

The entry point here is `solve_many`. Problems that are neighbours in the list (consecutive
payloads, targets, durations of a study grid) are solved in chains: each problem of a chain
starts from the solution of the one before it (when that one converged), which usually saves
iterations. The chains are the same whatever the backend, so a batch gives the same results on
every backend and every cluster size for the same `chunk_size`.

Problems travel to the workers as their input (problem file, overrides, variant edits) and are
resolved again there from the same files: on a multi-machine Ray cluster the model and problem
files must exist at the same paths on every node.
"""

from __future__ import annotations

import math
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from typing import Any, Dict, List, Optional, Sequence

from ._core import Problem, Result, solve

__all__ = ["solve_many"]

BACKENDS = ("process", "thread", "ray")


def _solve_one(problem: Problem, previous: Optional[Result], kwargs: Dict[str, Any]) -> Result:
    """Solves one problem, warm-started from `previous` if that solve converged."""
    warm = previous if previous is not None and previous.success else None
    return solve(problem, warm_start=warm, **kwargs)


def _solve_chain(problems: Sequence[Problem], warm: bool, kwargs: Dict[str, Any]) -> List[Result]:
    """Solves a chain of problems in order, each warm-started from the one before (if `warm`)."""
    results: List[Result] = []
    for p in problems:
        previous = results[-1] if warm and results else None
        results.append(_solve_one(p, previous, kwargs))
    return results


def _chains(n: int, chunk_size: int) -> List[range]:
    return [range(i, min(i + chunk_size, n)) for i in range(0, n, chunk_size)]


def _ray_cpus(ray: Any) -> int:
    return max(1, int(ray.cluster_resources().get("CPU", 1)))


def solve_many(
    problems: Sequence[Problem],
    backend: str = "process",
    *,
    workers: Optional[int] = None,
    chunk_size: Optional[int] = None,
    warm_start: bool = True,
    ray_options: Optional[Dict[str, Any]] = None,
    **solve_kwargs: Any,
) -> List[Result]:
    """Solves `problems` in parallel and returns their results in the same order.

    Args:
        problems: the problems (e.g. variants made with `Problem.with_payload`, `with_target`).
        backend: ``"process"`` (a pool of `workers` processes on this machine), ``"thread"``
            (threads in this process: `solve` releases the GIL) or ``"ray"`` (every problem a
            Ray task on the cluster that `ray.init()` connected to; needs the `ray` extra,
            ``pip install ./python[ray]``).
        workers: parallel workers of the process and thread backends. Default: the CPU count.
            For Ray, the cluster's CPUs (only used for the default `chunk_size`).
        chunk_size: problems per warm-start chain (neighbours in the list). Default: the list
            split evenly over the workers, ``ceil(len(problems) / workers)``. Results depend on
            the chains (through the warm starts), not on the backend.
        warm_start: start each problem of a chain from its predecessor's solution when that one
            converged (`Result.success`); False solves every problem from its default guess.
        ray_options: options of each Ray task (``.options(**ray_options)``, e.g.
            ``{"num_cpus": 1}``).
        **solve_kwargs: passed to `hybrid_trajopt.solve` (`max_iter`, `max_time`, `settings`,
            ...).

    Raises:
        ValueError: an unknown backend, a bad `workers` / `chunk_size`, or an element of
            `problems` that is not a Problem; the first error of a solve, in list order, is
            raised as it is.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    for name, value in (("workers", workers), ("chunk_size", chunk_size)):
        if value is not None and (not isinstance(value, int) or value < 1):
            raise ValueError(f"{name}: expected a positive integer, got {value!r}")
    problems = list(problems)
    for i, p in enumerate(problems):
        if not isinstance(p, Problem):
            raise ValueError(f"problems[{i}]: expected a hybrid_trajopt.Problem, got {type(p).__name__}")
    if not problems:
        return []
    ray = None
    if backend == "ray":
        try:
            import ray  # noqa: F811 (optional dependency)
        except ImportError as e:
            raise ImportError("backend='ray' needs Ray: pip install './python[ray]'") from e
        if not ray.is_initialized():
            ray.init()
        n_workers = workers or _ray_cpus(ray)
    else:
        n_workers = workers or os.cpu_count() or 1
    size = chunk_size or math.ceil(len(problems) / n_workers)
    chains = _chains(len(problems), size)
    if backend == "ray":
        return _run_ray(ray, problems, chains, warm_start, ray_options or {}, solve_kwargs)
    if backend == "thread":
        pool = ThreadPoolExecutor(max_workers=n_workers)
    else:
        # Spawned workers: no fork of a process whose solver threads may be running.
        pool = ProcessPoolExecutor(max_workers=n_workers, mp_context=multiprocessing.get_context("spawn"))
    with pool:
        futures = [pool.submit(_solve_chain, [problems[i] for i in c], warm_start, solve_kwargs) for c in chains]
        return [r for f in futures for r in f.result()]


def _run_ray(
    ray: Any,
    problems: List[Problem],
    chains: List[range],
    warm: bool,
    options: Dict[str, Any],
    kwargs: Dict[str, Any],
) -> List[Result]:
    """One Ray task per problem; within a chain each task takes its predecessor's result (an
    object reference, resolved by Ray) as its warm start, so chains run in parallel and the
    problems of a chain in order."""
    task = ray.remote(_solve_one)
    if options:
        task = task.options(**options)
    refs = []
    for c in chains:
        previous = None
        for i in c:
            ref = task.remote(problems[i], previous if warm else None, kwargs)
            refs.append(ref)
            previous = ref
    return list(ray.get(refs))
