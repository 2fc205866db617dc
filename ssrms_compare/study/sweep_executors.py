"""Where the points of a sweep run: a local process pool or a Dask cluster.

:func:`open_executor` yields a :class:`concurrent.futures.Executor` and a record of it for the
sweep's manifest:

* ``local`` with one worker: the points run one after the other in this process
  (:class:`~ssrms_compare.experiment.execute.SerialExecutor`, no start-up cost);
* ``local`` with N > 1 workers: a :class:`~concurrent.futures.ProcessPoolExecutor` of N
  processes, started by ``fork`` on Linux (:data:`POOL_START_METHOD`) and ``spawn`` elsewhere
  (fork is not safe on macOS). Measured on the 2-core machine with 2 workers: starting the
  pool and loading the kernels takes 0.36 s with fork, 3.8 s with spawn and 3.9 s with
  forkserver (each spawned worker imports everything and loads the compiled kernels from
  numba's cache), and the three give the same numbers: neither numba (no parallel kernels, no
  threading layer) nor Pinocchio needs a fresh interpreter. ``ProcessPoolExecutor`` forks all
  its workers before it starts its manager thread.
* ``dask``: ``distributed.Client.get_executor()`` of a new ``LocalCluster`` of N worker
  processes with one thread each, or of the existing cluster at ``scheduler``
  (``tcp://HOST:PORT``). Dask is an optional extra: ``pip install 'ssrms-compare[dask]'``.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import logging
import multiprocessing
import sys
import time
from collections.abc import Iterator
from concurrent.futures import Executor
from typing import Any

from ssrms_compare.errors import InvalidInputError, SolverNotInstalledError
from ssrms_compare.experiment.execute import SerialExecutor
from ssrms_compare.experiment.machine import machine_info

__all__ = ["EXECUTORS", "POOL_START_METHOD", "open_executor", "warm_worker"]

#: How the local pool starts its workers.
POOL_START_METHOD: str = "fork" if sys.platform.startswith("linux") else "spawn"
#: The executors of ``ssrms-compare sweep --executor``.
EXECUTORS: tuple[str, ...] = ("local", "dask")


def _dask() -> Any:
    try:
        import distributed
    except ImportError:
        raise SolverNotInstalledError(
            "--executor dask needs Dask distributed: pip install 'ssrms-compare[dask]'"
        ) from None
    return distributed


def warm_worker(hold_s: float = 0.0) -> float:
    """Load the robot and IK-HAN's compiled kernels in this process; returns the time [s].

    Run once per worker before the sweep starts, so that no run pays for it and the
    executor's start-up time is measured apart (manifest ``executor_start_s``).

    Args:
        hold_s: Sleep this long afterwards [s] (a pool worker then cannot take a second
            warm-up task before the others have taken theirs).
    """
    from ssrms_compare.experiment.plan import load_robot
    from ssrms_compare.methods import make_method, method_names

    clock = time.perf_counter()
    robot = load_robot("ssrms")
    for name in ("ik-han", "ik-han-grid"):
        if name in method_names():
            make_method(name, robot)  # its constructor runs the kernels once
    time.sleep(hold_s)
    return time.perf_counter() - clock


@contextlib.contextmanager
def open_executor(
    kind: str, workers: int, scheduler: str | None = None
) -> Iterator[tuple[Executor, dict[str, Any]]]:
    """An executor for the points of a sweep, shut down (cluster included) on exit.

    Args:
        kind: ``local`` or ``dask``.
        workers: Processes of the local pool or of the ``LocalCluster`` (ignored with
            ``scheduler``: the cluster has the workers it has).
        scheduler: Address of an existing Dask scheduler (``tcp://HOST:PORT``).

    Yields:
        ``(executor, record)``; the record goes to the sweep's manifest.
    """
    if kind not in EXECUTORS:
        raise InvalidInputError(f"--executor must be one of {', '.join(EXECUTORS)}, got {kind!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError(f"--workers must be an integer >= 1, got {workers!r}")
    if scheduler is not None and kind != "dask":
        raise InvalidInputError("--scheduler needs --executor dask")
    if kind == "local":
        if workers == 1:
            clock = time.perf_counter()
            warm_worker()
            record = {"executor": "local", "workers": 1, "pool": "in-process"}
            yield SerialExecutor(), {**record, "executor_start_s": time.perf_counter() - clock}
            return
        pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context(POOL_START_METHOD)
        )
        try:
            clock = time.perf_counter()
            for future in [pool.submit(warm_worker, 0.3) for _ in range(workers)]:
                future.result()
            record = {"executor": "local", "workers": workers, "pool": POOL_START_METHOD}
            yield pool, {**record, "executor_start_s": time.perf_counter() - clock}
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    distributed = _dask()
    cluster = None
    clock = time.perf_counter()
    try:
        if scheduler is None:
            cluster = distributed.LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            client = distributed.Client(cluster)
        else:
            try:
                client = distributed.Client(scheduler, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise InvalidInputError(
                    f"--scheduler {scheduler!r}: cannot connect to the Dask scheduler ({exc})"
                ) from None
    except BaseException:
        if cluster is not None:
            cluster.close()
        raise
    try:
        worker_machines = client.run(machine_info)
        client.run(warm_worker)
        record = {
            "executor": "dask",
            "scheduler": scheduler or "LocalCluster",
            "workers": len(worker_machines),
            "threads_per_worker": 1 if scheduler is None else None,
            "worker_machines": worker_machines,
            "dask": getattr(distributed, "__version__", None),
            "executor_start_s": time.perf_counter() - clock,
        }
        yield client.get_executor(pure=False), record
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
