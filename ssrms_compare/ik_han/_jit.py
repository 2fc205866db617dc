"""``jit``: numba's ``njit(cache=True)`` with a cache that knows every source it compiles.

Numba keys a function's on-disk cache on the modification time and size of the one file that
defines the function; a change in a *called* function of another file is not seen (a documented
limitation of numba's caching), so an edited ``closed_form.py`` would leave the cached IK-HAN
kernel of ``solver.py`` running the old geometry; the same holds for the array layouts of
``layout.py``, which numba freezes into the compiled code as constants. :func:`jit` appends a
digest of the sources of every compiled module of the package (:data:`COMPILED_MODULES`) to
that key: a change in any of them recompiles every function, a cache built from the same
sources is reused.

No ``fastmath``: the compiled code does the same IEEE operations as the Python source, so the
results do not depend on whether a function runs compiled or as ``.py_func`` (tests check it).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any

import numba

__all__ = ["COMPILED_MODULES", "jit", "source_digest"]

#: The modules of :mod:`ssrms_compare.ik_han` the compiled code is built from (file names): every
#: module with a compiled function and every module whose constants compiled code reads.
COMPILED_MODULES: tuple[str, ...] = (
    "_jit.py",
    "layout.py",
    "closed_form.py",
    "forward.py",
    "limits.py",
    "tasks.py",
    "pso.py",
    "fitness.py",
    "search.py",
    "solver.py",
)


@cache
def source_digest() -> str:
    """SHA-1 of the sources of :data:`COMPILED_MODULES` (a missing file counts as empty)."""
    digest = hashlib.sha1()
    here = Path(__file__).resolve().parent
    for name in COMPILED_MODULES:
        path = here / name
        digest.update(name.encode())
        digest.update(path.read_bytes() if path.is_file() else b"")
    return digest.hexdigest()


def jit(
    function: Callable[..., Any] | None = None, *, inline: bool = False, allocates: bool = False
) -> Any:
    """Compile ``function`` with ``numba.njit(cache=True)``, its cache bound to the sources.

    The binding uses numba's cache-file object (``dispatcher._cache._cache_file``); when a
    numba version does not have it, the function is still compiled and cached with numba's
    own (per-file) invalidation.

    Args:
        function: The function (``@jit``) or ``None`` (``@jit(inline=True)``).
        inline: Inline the function into its compiled callers at numba's IR level.
        allocates: The function creates arrays (``np.empty``...) and needs numba's runtime
            (NRT). Every other function is compiled without it (``_nrt=False``): it only
            borrows the arrays it is given, and the hot loop pays no atomic reference counting
            on them (measured: the fitness evaluation takes half the time).
    """
    if function is None:
        return lambda f: jit(f, inline=inline, allocates=allocates)
    njit: Any = numba.njit  # ``_nrt`` is a private keyword its type stubs do not list
    dispatcher = njit(cache=True, inline="always" if inline else "never", _nrt=allocates)(function)
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    if cache_file is not None and hasattr(cache_file, "_source_stamp"):
        cache_file._source_stamp = (cache_file._source_stamp, source_digest())
    return dispatcher
