"""Where a run directory is built and how it replaces what was there.

A run is written into a hidden staging directory beside its output,
``.<NAME>.partial-<pid>-<ns>``, and renamed to ``<NAME>`` when complete (:func:`staged`). The
rules, also in ``docs/results_format.md`` ("Writing a run"):

* **What may be replaced** (:func:`check_out_dir`): an absent or empty ``out_dir`` is written;
  a previous run directory is replaced only with ``overwrite=True`` (``run --overwrite``), and
  only when everything in it is a run's own file (``manifest.json``, ``summary.csv``,
  ``waypoints.csv``, ``steps/*.csv``, ``traces/*.csv``): a run never deletes a file it did not
  write. Anything else is refused with one line.
* **Interrupted runs** (an exception, ``SIGINT``, ``SIGTERM``): the staging directory is
  removed, and so are the parent directories the run created, if still empty.
* **Killed runs** (``SIGKILL``, a crash): the staging directory stays. Every staging directory
  holds an owner file, :data:`OWNER_FILE` (pid, host, start time). The next run into the same
  place removes ``.<NAME>.partial-*`` and ``.<NAME>.old-*`` directories of the same ``NAME``
  whose owner process no longer exists on this host (:func:`remove_stale`) and which hold
  nothing but run files. A directory without an owner file (older versions) counts when the
  pid of its name is dead. A live owner, another host or a foreign file: left alone.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.rundir.read import is_run_directory

__all__ = ["OWNER_FILE", "check_out_dir", "foreign_entries", "remove_stale", "staged"]

#: The owner record inside every staging directory.
OWNER_FILE = ".ssrms-compare-owner.json"
_RUN_FILES = {"manifest.json", "summary.csv", "waypoints.csv"}
_RUN_DIRS = {"steps", "traces"}


def _is_temporary(name: str) -> bool:
    return name.startswith(".") and name.endswith(".tmp")  # rundir.atomic's temporary files


def foreign_entries(directory: Path) -> list[str]:
    """Entries of ``directory`` that no run writes (relative paths, sorted)."""
    foreign = []
    for entry in sorted(directory.iterdir()):
        name = entry.name
        if (name in _RUN_FILES and entry.is_file()) or name == OWNER_FILE or _is_temporary(name):
            continue
        if name in _RUN_DIRS and entry.is_dir() and not entry.is_symlink():
            for inner in sorted(entry.iterdir()):
                ok = inner.is_file() and (inner.suffix == ".csv" or _is_temporary(inner.name))
                if not ok:
                    foreign.append(f"{name}/{inner.name}")
            continue
        foreign.append(name)
    return foreign


def check_out_dir(out_dir: Path, overwrite: bool = True) -> None:
    """Raise unless a run may be written to ``out_dir`` (see the module docstring).

    Args:
        out_dir: The run directory to write.
        overwrite: Whether a previous run directory there may be replaced.

    Raises:
        InvalidInputError: ``out_dir`` is a file, a directory holding something else, a
            previous run (without ``overwrite``), or a run plus files no run writes.
    """
    if not out_dir.exists():
        return
    if not out_dir.is_dir():
        raise InvalidInputError(f"output {str(out_dir)!r} exists and is not a directory")
    if not any(out_dir.iterdir()):
        return
    if not is_run_directory(out_dir):
        raise InvalidInputError(
            f"output directory {str(out_dir)!r} exists and is not a run directory "
            f"(no manifest.json or summary.csv); choose another --out"
        )
    if not overwrite:
        raise InvalidInputError(
            f"run directory {str(out_dir)!r} already holds a run; give --overwrite to replace "
            f"it, or choose another --out"
        )
    foreign = foreign_entries(out_dir)
    if foreign:
        shown = ", ".join(foreign[:3]) + (
            f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        )
        raise InvalidInputError(
            f"run directory {str(out_dir)!r} holds files a run did not write ({shown}); a run "
            f"never deletes them: move them, or choose another --out"
        )


# ---------------------------------------------------------------------- stale directories
def _alive(pid: int) -> bool:
    if pid <= 0:
        return True  # not a pid we can judge: keep
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def _owner_pid(directory: Path) -> int | None:
    """The pid owning a staging directory (``None``: not ours, or another host's)."""
    owner = directory / OWNER_FILE
    if owner.is_file():
        try:
            record = json.loads(owner.read_text(encoding="utf-8"))
            pid, host = int(record["pid"]), str(record["host"])
        except (OSError, ValueError, KeyError, TypeError):
            return None
        return pid if host == socket.gethostname() else None
    match = re.search(r"\.(?:partial|old)-(\d+)-\d+$", directory.name)
    return int(match.group(1)) if match else None


def remove_stale(out_dir: Path) -> list[Path]:
    """Remove the staging directories of dead runs into ``out_dir`` (see the module docstring).

    Returns:
        The directories removed.
    """
    parent = out_dir.parent
    if not parent.is_dir():
        return []
    pattern = re.compile(rf"^\.{re.escape(out_dir.name)}\.(?:partial|old)-\d+-\d+$")
    removed = []
    for entry in sorted(parent.iterdir()):
        if not pattern.match(entry.name) or not entry.is_dir() or entry.is_symlink():
            continue
        pid = _owner_pid(entry)
        if pid is None or pid == os.getpid() or _alive(pid):
            continue
        if foreign_entries(entry):
            continue
        shutil.rmtree(entry, ignore_errors=True)
        removed.append(entry)
    return removed


# ---------------------------------------------------------------------- staging
def _make_parents(directory: Path) -> list[Path]:
    """``mkdir -p directory``; the directories created, deepest first."""
    missing = []
    current = directory
    while not current.exists():
        missing.append(current)
        if current.parent == current:
            break
        current = current.parent
    directory.mkdir(parents=True, exist_ok=True)
    return missing


def _remove_empty(directories: list[Path]) -> None:
    for directory in directories:  # deepest first
        try:
            directory.rmdir()
        except OSError:
            return


def _staging_dir(out_dir: Path) -> Path:
    stamp = f"{os.getpid()}-{time.monotonic_ns()}"
    staging = out_dir.parent / f".{out_dir.name}.partial-{stamp}"
    staging.mkdir()
    record = {"pid": os.getpid(), "host": socket.gethostname(), "started_unix_s": time.time()}
    (staging / OWNER_FILE).write_text(json.dumps(record) + "\n", encoding="utf-8")
    return staging


def _publish(staging: Path, out_dir: Path) -> None:
    """Rename the finished staging directory to ``out_dir`` (replacing a previous run)."""
    (staging / OWNER_FILE).unlink(missing_ok=True)
    if out_dir.exists():
        old = out_dir.parent / f".{out_dir.name}.old-{os.getpid()}-{time.monotonic_ns()}"
        os.replace(out_dir, old)
        os.replace(staging, out_dir)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(staging, out_dir)


@contextmanager
def staged(out_dir: Path) -> Iterator[Path]:
    """A staging directory to write a run into; renamed to ``out_dir`` on a clean exit.

    Stale staging directories of dead runs into ``out_dir`` are removed first. On any
    exception (``KeyboardInterrupt`` and the CLI's ``SIGTERM`` included) the staging directory
    and the parent directories it needed are removed and ``out_dir`` is left as it was.
    """
    out_dir = Path(out_dir)
    created = _make_parents(out_dir.parent)
    staging = None
    try:
        remove_stale(out_dir)
        staging = _staging_dir(out_dir)
        yield staging
        _publish(staging, out_dir)
    except BaseException:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        _remove_empty(created)
        raise
