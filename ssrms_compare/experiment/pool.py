"""The local process pool of ``run --jobs`` and ``sweep``: how it starts, dies and is rebuilt.

:class:`LocalPool` is a :class:`~concurrent.futures.ProcessPoolExecutor` that

* starts its workers with :data:`POOL_START_METHOD` (``spawn``, see there);
* makes each worker ignore ``SIGINT`` (Ctrl-C reaches the whole process group: the parent
  decides), take the default action on ``SIGTERM`` (no Python handler, so no traceback), and
  exit within :data:`PARENT_POLL_S` when its parent dies (a thread polls ``os.getppid()``);
* is stopped at once by :meth:`LocalPool.terminate` (``SIGTERM``, then ``SIGKILL`` after a
  grace time): the runner and the sweep call it on an interrupt instead of waiting for the
  running tasks;
* notices a dead worker at once, even one spawned by the latest submit (see
  :meth:`LocalPool._wake`);
* tells which task a dead worker held (:meth:`LocalPool.culprits`: every task reports its
  worker's pid when it starts) and can be rebuilt (:meth:`LocalPool.rebuild`).
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import queue
import signal
import threading
import time
from collections.abc import Callable, Hashable
from concurrent.futures import Future
from typing import Any

__all__ = ["PARENT_POLL_S", "POOL_START_METHOD", "LocalPool", "describe_exit"]

#: How every local pool starts its workers. ``spawn``, on every platform, because a worker
#: must not inherit the parent's state: with ``fork`` a worker inherits the command line's
#: SIGTERM handler (a worker then prints a traceback when the pool is terminated), locks held
#: by the parent's threads (the progress bar's, Dask's), and open files of the staging
#: directory; ``fork`` is unsafe on macOS and absent on Windows anyway. It costs a few seconds
#: once per pool (each worker imports the package and loads the compiled kernels from numba's
#: cache); the numbers are the same with every start method.
POOL_START_METHOD = "spawn"
#: How often a worker checks that its parent is alive [s].
PARENT_POLL_S = 0.5
#: Grace time between SIGTERM and SIGKILL when a pool is terminated [s].
TERMINATE_GRACE_S = 2.0

_started: Any = None  # in a worker: the queue its tasks report (key, pid) to


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(PARENT_POLL_S)
        if os.getppid() != parent:
            os._exit(1)  # the parent died: nobody will read our results


def _init_worker(parent: int, started: Any) -> None:
    """Each worker's first code: signals, the parent watch, the start queue."""
    global _started
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _started = started
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _tracked(key: Hashable, fn: Callable[..., Any], *args: Any) -> Any:
    """Run ``fn(*args)`` in a worker after reporting ``(key, pid)``."""
    if _started is not None:
        _started.put((key, os.getpid()))
    return fn(*args)


def describe_exit(code: int | None) -> str:
    """A worker's exit code in words (``killed by SIGKILL``, ``exit code 3``)."""
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


class LocalPool(concurrent.futures.Executor):
    """A process pool that can be terminated at once and rebuilt after a worker died.

    Args:
        workers: Worker processes.
        initializer: Also run in every worker after the pool's own set-up (none by default).
    """

    def __init__(self, workers: int, initializer: Callable[[], Any] | None = None) -> None:
        self.workers = int(workers)
        self._context = multiprocessing.get_context(POOL_START_METHOD)
        self._initializer = initializer
        self._where: dict[Hashable, int] = {}
        self._exits: dict[int, int | None] = {}
        self._pool: concurrent.futures.ProcessPoolExecutor | None = None
        self._queue: Any = None
        self.rebuilds = 0
        self._start()

    def _start(self) -> None:
        self._queue = self._context.Queue()
        self._pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=self._context,
            initializer=_init_worker,
            initargs=(os.getpid(), self._queue),
        )

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        """Submit ``fn(*args, **kwargs)`` (keyword arguments are not tracked)."""
        assert self._pool is not None
        if kwargs:
            future = self._pool.submit(fn, *args, **kwargs)
        else:
            future = self._pool.submit(_tracked, None, fn, *args)
        self._wake()
        return future

    def submit_tracked(self, key: Hashable, fn: Callable[..., Any], *args: Any) -> Future:
        """Submit ``fn(*args)`` under ``key`` (see :meth:`culprits`)."""
        assert self._pool is not None
        future = self._pool.submit(_tracked, key, fn, *args)
        self._wake()
        return future

    def _wake(self) -> None:
        """Make the executor's manager thread look at its worker processes again.

        CPython's ``ProcessPoolExecutor.submit`` (3.9 to 3.13) wakes its manager thread
        *before* it spawns the worker the new task needs (``_adjust_process_count``). The
        manager may then rebuild the list of worker sentinels it waits on without that worker
        and sleep until the next result: a worker killed meanwhile is noticed only when another
        task ends (measured: 1 of 5 kills went unnoticed for the 20 s another task ran). Waking
        it once more after ``submit`` has returned, when the worker is in the pool's process
        table, closes that window.
        """
        wakeup = getattr(self._pool, "_executor_manager_thread_wakeup", None)
        try:
            if wakeup is not None:
                wakeup.wakeup()
        except (OSError, ValueError):  # the pool is shutting down: nothing to watch
            pass

    def _drain(self) -> None:
        while True:
            try:
                key, pid = self._queue.get_nowait()
            except (queue.Empty, OSError, ValueError, EOFError):
                return
            if key is not None:
                self._where[key] = pid

    def processes(self) -> dict[int, Any]:
        """The worker processes (pid -> :class:`multiprocessing.Process`), now."""
        pool = self._pool
        return dict(getattr(pool, "_processes", None) or {})  # CPython's, stable since 3.8

    def culprits(self, keys: list[Hashable], timeout_s: float = 3.0) -> dict[Hashable, str]:
        """After the pool broke: which of the in-flight ``keys`` were on a worker that died.

        A worker the pool terminated itself (``SIGTERM``, because another one died) is not a
        culprit. Returns key -> how its worker ended.
        """
        processes = self.processes()
        deadline = time.monotonic() + timeout_s
        for process in processes.values():
            process.join(max(0.0, deadline - time.monotonic()))
            # The executor's manager thread joins the same processes when the pool breaks. Of
            # two threads reaping one child, the loser's waitpid fails (ECHILD) and
            # multiprocessing reports exitcode None until the winner has stored the status:
            # read it again for a moment instead of taking None for "still running".
            # (is_alive() has the same race; a live worker has used up the deadline in join.)
            while process.exitcode is None and time.monotonic() < deadline:
                time.sleep(0.01)
            self._exits[process.pid] = process.exitcode
        time.sleep(0.05)
        self._drain()
        found = {}
        for key in keys:
            pid = self._where.get(key)
            code = self._exits.get(pid) if pid is not None else None
            if code is not None and code != -signal.SIGTERM:
                found[key] = describe_exit(code)
        return found

    def rebuild(self) -> None:
        """Terminate what is left of the pool and start a new one."""
        self.terminate()
        self.rebuilds += 1
        self._where.clear()
        self._start()

    def terminate(self) -> None:
        """Stop every worker now: SIGTERM, SIGKILL after :data:`TERMINATE_GRACE_S`."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        processes = dict(getattr(pool, "_processes", None) or {})
        for process in processes.values():
            if process.exitcode is None:
                process.terminate()
        deadline = time.monotonic() + TERMINATE_GRACE_S
        for process in processes.values():
            process.join(max(0.0, deadline - time.monotonic()))
            if process.exitcode is None:
                process.kill()
                process.join(1.0)
        pool.shutdown(wait=False, cancel_futures=True)
        if self._queue is not None:
            self._queue.close()
            self._queue.cancel_join_thread()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Shut the pool down (``wait``: after the running tasks)."""
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=wait, cancel_futures=cancel_futures)
        if self._queue is not None:
            self._queue.close()
            self._queue.cancel_join_thread()
