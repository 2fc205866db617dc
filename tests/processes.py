"""The pool workers of a running command, read from ``/proc`` (Linux), for the kill tests.

Only the tests use this module; it is not part of the package.
"""

from __future__ import annotations

import contextlib
from pathlib import Path


def pool_workers(pid: int) -> list[int]:
    """Process ids of the ``spawn`` workers whose parent is ``pid``, oldest first.

    Only a spawned worker's command line holds ``spawn_main``: the short-lived children a
    command also has (``git rev-parse`` for the manifest's commit, ``uname -p``) are left out,
    and so is multiprocessing's resource tracker. Until 2026-12-17 the kill tests took every
    child; one CI run killed a ``git`` that had already ended (``ProcessLookupError``).
    """
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        with contextlib.suppress(OSError, IndexError, ValueError):
            parent = int((entry / "stat").read_text().split(") ")[1].split()[1])
            command = (entry / "cmdline").read_bytes()
            if parent == pid and b"spawn_main" in command and b"resource_tracker" not in command:
                found.append(int(entry.name))
    return sorted(found)
