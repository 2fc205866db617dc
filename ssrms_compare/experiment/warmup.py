"""Compile (or load from numba's cache) every compiled kernel before the first run needs it.

``ssrms-compare compile`` and the start of every pool (``reproduce``, ``sweep``) go through
here: the compile plan (:mod:`ssrms_compare.methods.precompile`) is compiled on the pool's
processes, callees first, and then the ordinary warm-up runs every compiled code path once in
this process (it loads what the pool cached and compiles whatever the plan missed).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

import numpy as np

from ssrms_compare.errors import SsrmsCompareError
from ssrms_compare.experiment.plan import load_robot
from ssrms_compare.methods import make_method, method_names
from ssrms_compare.methods.precompile import (
    compile_in_parallel,
    counting_compilations,
    load_plan,
    plan_is_cached,
)
from ssrms_compare.model.paper import THETA_INI

__all__ = ["COMPILED_METHODS", "compile_kernels", "precompile", "warm_kernels"]

#: The methods whose code paths are compiled (IK-HAN's constructors run their kernels once).
COMPILED_METHODS: tuple[str, ...] = ("ik-han", "ik-han-grid", "ik-locked", "jpi", "dls", "ik-clo")


def warm_kernels() -> None:
    """Run every compiled code path once in this process (compiling what is not cached)."""
    robot = load_robot("ssrms")
    q = np.array(THETA_INI)
    target = robot.fk(q)
    for name in COMPILED_METHODS:
        if name not in method_names():
            continue
        try:
            make_method(name, robot).solve(target, q)
        except SsrmsCompareError:  # an optional back end missing: nothing to compile
            continue


def precompile(
    submit: Callable[..., Future[Any]], workers: int, *, when_cold: bool = False
) -> dict[str, float] | None:
    """Compile the package's compile plan on a pool.

    Args:
        submit: The pool's ``submit``.
        workers: The pool's processes.
        when_cold: Only when the cache misses one of the plan's roots (a pool start: a warm
            cache then costs nothing here).

    Returns:
        What :func:`~ssrms_compare.methods.precompile.compile_in_parallel` returns; ``None``
        without a plan for these sources, or when nothing had to be compiled (``when_cold``).
    """
    plan = load_plan()
    if plan is None or (when_cold and plan_is_cached(plan)):
        return None
    return compile_in_parallel(submit, plan, workers)


def compile_kernels(workers: int) -> dict[str, Any]:
    """Compile every kernel, on ``workers`` processes when a plan exists, else warm up here.

    After the plan, this process runs the warm-up only when an entry failed or is missing
    from the cache (the warm-up then compiles it, or raises its error): a complete cache is
    what the first run needs, and the warm-up here would only load it.

    Returns:
        ``wall_s`` and ``cpu_s`` [s] (this process and its workers), ``compilations`` (package
        specialisations compiled, not loaded: 0 when the cache was complete), ``plan`` (what
        :func:`precompile` returned; ``None`` without a plan, with one worker or when the
        plan was cached already) and
        ``workers``.
    """
    from ssrms_compare.experiment.pool import LocalPool

    cpu, clock = _cpu_s(), time.perf_counter()
    report: dict[str, float] | None = None
    plan = load_plan()
    if workers > 1 and plan is not None and not plan_is_cached(plan):
        pool = LocalPool(workers)
        try:
            report = compile_in_parallel(pool.submit, plan, workers)
        finally:
            pool.shutdown(wait=True)
    if plan is not None and report is not None and report["failed"] == 0 and plan_is_cached(plan):
        here = [0]  # every specialisation is on disk: loading them all here proves nothing more
    else:  # without a plan (or one that failed somewhere): compile here what is missing
        with counting_compilations() as here:
            warm_kernels()
    pool_compilations = 0.0 if report is None else report["compilations"]
    return {
        "wall_s": time.perf_counter() - clock,
        "cpu_s": _cpu_s() - cpu,
        "compilations": int(pool_compilations) + here[0],
        "plan": report,
        "workers": workers,
    }


def _cpu_s() -> float:
    """CPU time of this process and of its finished children [s] (this process only off POSIX)."""
    try:
        import resource  # POSIX only
    except ImportError:
        return time.process_time()
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime
