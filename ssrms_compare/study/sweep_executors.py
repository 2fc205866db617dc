"""Where the points of a sweep run: a local process pool or a Dask cluster.

:func:`open_executor` yields a :class:`concurrent.futures.Executor` and a record of it for the
sweep's manifest:

* ``local`` with one worker: the points run one after the other in this process
  (:class:`~ssrms_compare.experiment.execute.SerialExecutor`, no start-up cost);
* ``local`` with N > 1 workers: a :class:`~ssrms_compare.experiment.pool.LocalPool` of N
  processes, started by ``spawn`` like the runner's (:data:`POOL_START_METHOD`, the reason is
  written there). Its workers ignore Ctrl-C, die on SIGTERM without a traceback and exit when
  the parent dies; an interrupt terminates them at once; a dead worker fails only the run it
  held and the pool is rebuilt for the rest (:func:`ssrms_compare.study.sweep.run_sweep`).
* ``dask``: ``distributed.Client.get_executor()`` of a new ``LocalCluster`` of N worker
  processes with one thread each, or of the existing cluster at ``scheduler``
  (``tcp://HOST:PORT``). Dask is an optional extra: ``pip install 'ssrms-compare[dask]'``.
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Iterator
from concurrent.futures import Executor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from ssrms_compare.errors import InvalidInputError, SolverNotInstalledError, WorkerDiedError
from ssrms_compare.experiment.execute import SerialExecutor
from ssrms_compare.experiment.machine import machine_info
from ssrms_compare.experiment.pool import POOL_START_METHOD, LocalPool

__all__ = ["EXECUTORS", "POOL_START_METHOD", "open_executor", "warm_worker"]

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


def _warm(pool: LocalPool, workers: int) -> None:
    """Warm every worker; a worker that dies meanwhile: rebuild once, then give up.

    On an empty numba cache the compile plan is first compiled on all the workers at once
    (:func:`~ssrms_compare.experiment.warmup.precompile`); each worker's warm-up then loads it.
    """
    from ssrms_compare.experiment.warmup import precompile

    for attempt in range(2):
        try:
            precompile(pool.submit, workers, when_cold=True)
            for future in [pool.submit(warm_worker, 0.3) for _ in range(workers)]:
                future.result()
            return
        except BrokenProcessPool:
            if attempt:
                raise WorkerDiedError(
                    "worker processes of the pool died twice while it started; nothing was run"
                ) from None
            pool.rebuild()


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
        pool = LocalPool(workers)
        try:
            clock = time.perf_counter()
            _warm(pool, workers)
            record = {"executor": "local", "workers": workers, "pool": POOL_START_METHOD}
            yield pool, {**record, "executor_start_s": time.perf_counter() - clock}
        except BaseException:
            pool.terminate()  # an interrupt or an error: stop the workers now, do not wait
            raise
        pool.shutdown(wait=True)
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
            except (ValueError, TypeError) as exc:  # not an address: 'garbage://:::'
                raise InvalidInputError(
                    f"--scheduler {scheduler!r} is not a Dask scheduler address "
                    f"(tcp://HOST:PORT): {str(exc).splitlines()[0] if str(exc) else exc!r}"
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
