"""Compile the package's numba kernels on several processes at once, callees first.

A first run compiles about 60 specialisations of compiled functions (IK-HAN's kernel and the
methods' kernels); one process compiles them one after another, because numba types a
function's callees while it types the function. Each specialisation is cached on disk
(``cache=True``), and a process that needs a callee another process has cached loads it
instead of compiling it. The *compile plan* (``compile_plan.pkl`` beside this module, written by
``scripts/compile_plan.py`` from one compile on an empty cache) lists every specialisation: its
function, its argument types, the specialisations it calls and how long it took to compile.
:func:`compile_in_parallel` compiles them on a pool, each as soon as its callees are cached,
the longest chains first.

Safety: two specialisations of one function are never compiled at the same time (numba's
cache index of a function is a file that two processes would write at once), and a plan made
from other sources or another numba version is not used at all (:func:`load_plan` returns
``None``). The plan saves time, never correctness: whatever it misses is compiled by the
ordinary warm-up that follows it.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import pickle
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numba

from ssrms_compare.ik_han._jit import source_digest

__all__ = [
    "PLAN_FILE",
    "CompilePlan",
    "PlanEntry",
    "compile_entry",
    "compile_in_parallel",
    "counting_compilations",
    "is_cached",
    "load_plan",
    "plan_digest",
    "plan_is_cached",
    "record_plan",
    "roots",
]

#: Where the plan of this package's sources is kept (package data).
PLAN_FILE = Path(__file__).with_name("compile_plan.pkl")
#: The compiled modules outside :mod:`ssrms_compare.ik_han` (their own ``cache=True``).
_METHOD_KERNELS = ("_guard_kernel.py", "_linalg_kernel.py", "_locked_kernel.py")
#: The format of the plan file (bumped when :class:`CompilePlan` changes).
PLAN_FORMAT = 1


@dataclass(frozen=True)
class PlanEntry:
    """One specialisation of a compiled function of the package.

    Attributes:
        module: The module that defines the function.
        name: The function's name in that module.
        args: Its argument types (numba types).
        calls: Indices (into the plan's entries) of the package specialisations it calls.
        seconds: Its compile time when the plan was made, its callees' excluded [s].
    """

    module: str
    name: str
    args: tuple[Any, ...]
    calls: tuple[int, ...]
    seconds: float


@dataclass(frozen=True)
class CompilePlan:
    """Every specialisation a warm-up compiles, with its dependencies.

    Attributes:
        format: :data:`PLAN_FORMAT` of the writer.
        numba_version: The numba that made the plan (types are pickled numba objects).
        digest: :func:`plan_digest` of the sources the plan was made from.
        entries: The specialisations, each after the ones it calls.
    """

    format: int
    numba_version: str
    digest: str
    entries: tuple[PlanEntry, ...]


@cache
def plan_digest() -> str:
    """SHA-1 of every compiled source of the package (IK-HAN's and the methods' kernels)."""
    digest = hashlib.sha1(source_digest().encode())
    here = Path(__file__).resolve().parent
    for name in _METHOD_KERNELS:
        digest.update(name.encode())
        digest.update((here / name).read_bytes())
    return digest.hexdigest()


def load_plan(path: Path = PLAN_FILE) -> CompilePlan | None:
    """The plan at ``path`` when it was made from these sources with this numba, else ``None``."""
    try:
        with path.open("rb") as stream:
            plan = pickle.load(stream)  # the package's own data file
    except Exception:  # absent, unreadable, or types this numba cannot rebuild
        return None
    if (
        not isinstance(plan, CompilePlan)
        or plan.format != PLAN_FORMAT
        or plan.numba_version != numba.__version__
        or plan.digest != plan_digest()
    ):
        return None
    return plan


def _dispatcher(module: str, name: str) -> Any:
    return getattr(importlib.import_module(module), name)


@contextlib.contextmanager
def counting_compilations() -> Iterator[list[int]]:
    """Count the package specialisations numba compiles (not loads) in this block.

    Yields:
        A one-element list that holds the count (read it after the block).
    """
    from numba.core import event

    counted = [0]

    class _Count(event.Listener):
        def on_start(self, event: Any) -> None:
            pass

        def on_end(self, event: Any) -> None:
            function = event.data["dispatcher"].py_func
            counted[0] += function.__module__.startswith("ssrms_compare.")

    with event.install_listener("numba:compile", _Count()):
        yield counted


def compile_entry(module: str, name: str, args: tuple[Any, ...]) -> int:
    """Compile (or load from the cache) one specialisation; returns the compilations it took.

    Run in a pool worker. More than one compilation means that a callee was not yet cached
    (the plan is out of date); nothing goes wrong then, the work is only done twice.
    """
    with counting_compilations() as counted:
        _dispatcher(module, name).compile(args)
    return counted[0]


def record_plan(warm: Callable[[], object]) -> CompilePlan:
    """Run ``warm`` (on an empty numba cache) and record every package specialisation it compiles.

    Compilations of numba's own overloads (``np.empty``...) are charged to the package function
    that needed them: they are not cached on disk, so every process compiles its own.
    """
    from numba.core import event

    records: list[tuple[str, str, tuple[Any, ...], float, list[int]]] = []
    stack: list[tuple[float, list[float], list[int]]] = []

    class _Record(event.Listener):
        def on_start(self, event: Any) -> None:
            stack.append((time.perf_counter(), [0.0], []))

        def on_end(self, event: Any) -> None:
            start, children, calls = stack.pop()
            seconds = time.perf_counter() - start
            function = event.data["dispatcher"].py_func
            ours = function.__module__.startswith("ssrms_compare.")
            if stack:
                stack[-1][1][0] += seconds if ours else 0.0
            if not ours:  # its time and its calls stay with the caller
                if stack:
                    stack[-1][2].extend(calls)
                return
            records.append(
                (function.__module__, function.__name__, tuple(event.data["args"]),
                 seconds - children[0], calls)
            )  # fmt: skip
            if stack:
                stack[-1][2].append(len(records) - 1)

    with event.install_listener("numba:compile", _Record()):
        warm()
    index = {(module, name, args): k for k, (module, name, args, _, _) in enumerate(records)}
    entries = tuple(
        PlanEntry(
            module, name, args,
            tuple(sorted(set(calls) | _typed_calls(module, name, args, index))),
            round(seconds, 3),
        )
        for module, name, args, seconds, calls in records
    )  # fmt: skip
    return CompilePlan(PLAN_FORMAT, numba.__version__, plan_digest(), entries)


_Key = tuple[str, str, tuple[Any, ...]]


def _typed_calls(module: str, name: str, args: tuple[Any, ...], index: dict[_Key, int]) -> set[int]:
    """The package specialisations a compiled specialisation calls, read from its typing.

    A compile event shows a callee under its first caller only (a process compiles it once),
    so every caller's calls are read from the types numba gave its call sites. A callee whose
    argument types are not in ``index`` as such depends on every specialisation of it.
    """
    from numba.core import ir, types

    result = _dispatcher(module, name).overloads.get(args)
    typing = getattr(result, "type_annotation", None)
    calltypes, typemap = getattr(typing, "calltypes", None), getattr(typing, "typemap", None)
    if not calltypes or not typemap:
        return set()
    calls: set[int] = set()
    for expr, signature in calltypes.items():
        if not isinstance(expr, ir.Expr) or expr.op != "call":
            continue
        callee = typemap.get(expr.func.name)
        if not isinstance(callee, types.Dispatcher):
            continue
        function = callee.dispatcher.py_func
        key = (function.__module__, function.__name__, tuple(signature.args))
        if key in index:
            calls.add(index[key])
        else:
            calls.update(k for (m, n, _), k in index.items() if (m, n) == key[:2])
    return calls


def _chain_seconds(entries: tuple[PlanEntry, ...]) -> list[float]:
    """Each entry's own time plus its longest chain of callees [s] (the schedule's priority)."""
    chain: list[float] = []
    for entry in entries:  # callees come first
        chain.append(entry.seconds + max((chain[k] for k in entry.calls), default=0.0))
    return chain


def compile_in_parallel(
    submit: Callable[..., Future[int]], plan: CompilePlan, workers: int
) -> dict[str, float]:
    """Compile the plan's specialisations on a pool, each once its callees are cached.

    Args:
        submit: The pool's ``submit`` (``concurrent.futures`` style).
        plan: The plan (from :func:`load_plan`).
        workers: How many specialisations to compile at once (the pool's workers).

    Returns:
        ``entries`` (compiled or loaded), ``compilations`` (numba compilations the workers
        ran: ``entries`` when the cache was empty, 0 when it was complete), ``failed``
        (entries whose compilation raised: the warm-up compiles them again and reports the
        error) and ``wall_s`` [s].

    Raises:
        BrokenProcessPool: A worker died.
    """
    clock = time.perf_counter()
    entries = plan.entries
    chain = _chain_seconds(entries)
    pending = set(range(len(entries)))
    finished: set[int] = set()
    running: dict[Future[int], int] = {}
    busy: set[tuple[str, str]] = set()  # functions being compiled (one specialisation at once)
    compilations = failed = 0
    while pending or running:
        ready = sorted(
            (
                k for k in pending
                if finished.issuperset(entries[k].calls)
                and (entries[k].module, entries[k].name) not in busy
            ),
            key=lambda k: -chain[k],
        )  # fmt: skip
        for k in ready:
            if len(running) >= max(1, workers):
                break
            function = (entries[k].module, entries[k].name)
            if function in busy:  # a second specialisation of it in this round
                continue
            busy.add(function)
            pending.discard(k)
            entry = entries[k]
            running[submit(compile_entry, entry.module, entry.name, entry.args)] = k
        if not running:  # nothing ready and nothing running: a broken plan (a cycle)
            break
        done, _ = wait(running, return_when=FIRST_COMPLETED)
        for future in done:
            k = running.pop(future)
            try:
                compilations += future.result()
            except BrokenProcessPool:
                raise
            except Exception:  # left to the warm-up that follows (which will say why)
                failed += 1
            finished.add(k)
            busy.discard((entries[k].module, entries[k].name))
    return {
        "entries": float(len(finished)),
        "compilations": float(compilations),
        "failed": float(failed),
        "wall_s": time.perf_counter() - clock,
    }


def roots(plan: CompilePlan) -> Iterable[PlanEntry]:
    """The entries nothing else in the plan calls (the warm-up's own calls)."""
    called = {k for entry in plan.entries for k in entry.calls}
    return (entry for k, entry in enumerate(plan.entries) if k not in called)


def is_cached(entry: PlanEntry) -> bool:
    """Whether numba's disk cache holds ``entry`` for these sources (read from its index).

    Uses numba's cache objects (``dispatcher._cache``), private API: on any error the answer
    is ``False`` (the plan is then compiled, which only loads what is cached).
    """
    try:
        dispatcher = _dispatcher(entry.module, entry.name)
        cache = dispatcher._cache
        key = cache._index_key(entry.args, dispatcher.targetctx.codegen())
        return key in cache._cache_file._load_index()
    except Exception:
        return False


def plan_is_cached(plan: CompilePlan) -> bool:
    """Whether every root of the plan is cached (a warm-up then compiles nothing)."""
    return all(is_cached(entry) for entry in roots(plan))
