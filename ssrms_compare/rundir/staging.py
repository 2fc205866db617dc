"""How every result directory (run, sweep point, report, complexity study) is put in place.

A result is written into a hidden staging directory beside its destination,
``.<NAME>.partial-<pid>-<ns>``, and published by one rename when complete (:func:`staged`).
The rules, also in ``docs/results_format.md`` ("Writing a run"):

* **Compare and swap.** What is at the destination is recorded (:func:`snapshot`: every
  entry's name, inode, size and modification time) when the command starts. The rename
  happens only if the destination is still the same: absent (or empty), or the same previous
  result that ``overwrite`` allowed. Otherwise nothing is replaced: the staged result is kept
  beside it as ``<NAME>.unpublished-<pid>-<ns>`` and :class:`PublishConflictError` names both.
  Two commands into one destination: the first to finish wins, the other says so; a file put
  into the destination meanwhile is never deleted.
* **What may be replaced** (:func:`check_out_dir` for runs; a :class:`Layout` for the others):
  an absent or empty destination is written; a previous result only with ``overwrite``, and
  only when everything in it is a file that kind of result writes.
* **Interrupted commands** (an exception, ``SIGINT``, ``SIGTERM``): the staging directory is
  removed, and so are the parent directories the command created, if still empty.
* **Killed commands** (``SIGKILL``, a crash): the staging directory stays. Every staging
  directory holds an owner file, :data:`OWNER_FILE` (pid, host, start time). The next command
  into the same place removes ``.<NAME>.partial-*`` and ``.<NAME>.old-*`` directories of the
  same ``NAME`` whose owner process no longer exists on this host (:func:`remove_stale`) and
  which hold nothing but files of that layout. A live owner, another host or a foreign file:
  left alone.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import re
import shutil
import socket
import stat
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from ssrms_compare.errors import InvalidInputError, PublishConflictError
from ssrms_compare.rundir.read import is_run_directory

__all__ = [
    "COMPLEXITY_LAYOUT",
    "OWNER_FILE",
    "RUN_LAYOUT",
    "Layout",
    "PublishConflictError",
    "Snapshot",
    "check_out_dir",
    "foreign_entries",
    "publish",
    "remove_stale",
    "snapshot",
    "staged",
]

#: The owner record inside every staging directory.
OWNER_FILE = ".ssrms-compare-owner.json"


@dataclass(frozen=True)
class Layout:
    """The files a kind of result writes (anything else in its directory is foreign).

    Attributes:
        files: Top-level file names.
        dirs: Subdirectories whose every file ends with ``suffix``.
        suffix: See ``dirs``.
    """

    files: frozenset[str]
    dirs: frozenset[str] = frozenset()
    suffix: str = ".csv"


#: A run directory (``docs/results_format.md``).
RUN_LAYOUT = Layout(
    frozenset({"manifest.json", "summary.csv", "waypoints.csv"}), frozenset({"steps", "traces"})
)
#: A complexity study's results directory.
COMPLEXITY_LAYOUT = Layout(
    frozenset({"manifest.json", "swarm.csv", "dof.csv", "split.csv", "han_counts.csv"})
)


def _is_temporary(name: str) -> bool:
    return name.startswith(".") and name.endswith(".tmp")  # rundir.atomic's temporary files


def foreign_entries(
    directory: Path, layout: Layout = RUN_LAYOUT, extra: frozenset[str] = frozenset()
) -> list[str]:
    """Entries of ``directory`` that no result of ``layout`` writes (relative paths, sorted).

    Args:
        directory: The directory.
        layout: What the result writes.
        extra: More top-level file names that are the result's own (a report's index).
    """
    foreign = []
    own = layout.files | extra
    for entry in sorted(Path(directory).iterdir()):
        name = entry.name
        if (name in own and entry.is_file() and not entry.is_symlink()) or name == OWNER_FILE:
            continue
        if _is_temporary(name):
            continue
        if name in layout.dirs and entry.is_dir() and not entry.is_symlink():
            for inner in sorted(entry.iterdir()):
                ok = inner.is_file() and (
                    inner.suffix == layout.suffix or _is_temporary(inner.name)
                )
                if not ok:
                    foreign.append(f"{name}/{inner.name}")
            continue
        foreign.append(name)
    return foreign


def _shown(entries: list[str]) -> str:
    more = f" and {len(entries) - 3} more" if len(entries) > 3 else ""
    return ", ".join(entries[:3]) + more


def check_out_dir(out_dir: Path, overwrite: bool = True) -> None:
    """Raise unless a run may be written to ``out_dir`` (see the module docstring).

    Args:
        out_dir: The run directory to write.
        overwrite: Whether a previous run directory there may be replaced.

    Raises:
        InvalidInputError: ``out_dir`` is a file, a directory holding something else, a
            previous run (without ``overwrite``), or a run plus files no run writes; a parent
            of it is a file.
    """
    out_dir = Path(out_dir)
    _check_parents(out_dir)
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
        raise InvalidInputError(
            f"run directory {str(out_dir)!r} holds files a run did not write "
            f"({_shown(foreign)}); a run never deletes them: move them, or choose another --out"
        )


def _check_parents(out_dir: Path) -> None:
    """Raise when a parent of ``out_dir`` exists but is not a directory."""
    for parent in Path(out_dir).parents:
        if parent.exists():
            if not parent.is_dir():
                raise InvalidInputError(
                    f"output {str(out_dir)!r}: {str(parent)!r} is a file, not a directory"
                )
            return


# ---------------------------------------------------------------------- snapshots
#: What a destination held: relative path -> (kind, inode, size, mtime [ns]); ``None`` for an
#: absent or empty directory.
Snapshot = dict[str, tuple[str, int, int, int]] | None


def snapshot(path: Path) -> Snapshot:
    """What is at ``path`` now, to compare with what is there at publishing time."""
    path = Path(path)
    try:
        top = os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):  # a parent a file: refused by the checks
        return None
    if not stat.S_ISDIR(top.st_mode):
        return {".": ("file", top.st_ino, top.st_size, top.st_mtime_ns)}
    entries: dict[str, tuple[str, int, int, int]] = {}
    for root, dirs, files in os.walk(path):
        for name in dirs + files:
            full = os.path.join(root, name)
            try:
                info = os.lstat(full)
            except FileNotFoundError:
                continue
            relative = os.path.relpath(full, path)
            if stat.S_ISDIR(info.st_mode):
                entries[relative] = ("dir", info.st_ino, 0, 0)
            else:
                entries[relative] = ("file", info.st_ino, info.st_size, info.st_mtime_ns)
    if not entries:
        return None
    entries["."] = ("dir", top.st_ino, 0, 0)
    return entries


def _changes(before: Snapshot, after: Snapshot) -> str:
    """In words, what changed between two snapshots of one destination."""
    if after is None:
        return "it was removed or emptied"
    if before is None:
        shown = sorted(name for name in after if name != ".")
        return f"it now holds {_shown(shown)}"
    added = sorted(set(after) - set(before))
    removed = sorted(set(before) - set(after))
    changed = sorted(k for k in set(before) & set(after) if before[k] != after[k] and k != ".")
    if "." in before and "." in after and before["."][1] != after["."][1]:
        return "it was replaced by another directory"
    words = []
    if added:
        words.append(f"added {_shown(added)}")
    if removed:
        words.append(f"removed {_shown(removed)}")
    if changed:
        words.append(f"changed {_shown(changed)}")
    return ", ".join(words) or "it changed"


# ---------------------------------------------------------------------- renames
_RENAME_NOREPLACE = 1
_AT_FDCWD = -100


def _libc_renameat2() -> Callable[..., int] | None:
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        function = libc.renameat2
    except (OSError, AttributeError):
        return None
    text, number = ctypes.c_char_p, ctypes.c_int
    function.argtypes = [number, text, number, text, ctypes.c_uint]
    function.restype = ctypes.c_int
    return function


_RENAMEAT2 = _libc_renameat2()


def rename_noreplace(source: Path, target: Path) -> None:
    """Rename ``source`` to ``target``; :class:`FileExistsError` if ``target`` exists.

    Atomic on Linux (``renameat2(RENAME_NOREPLACE)``); elsewhere, or on a file system without
    it, a check then ``os.rename`` (which refuses a non-empty target directory anyway).
    """
    if _RENAMEAT2 is not None:
        result = _RENAMEAT2(
            _AT_FDCWD, os.fsencode(source), _AT_FDCWD, os.fsencode(target), _RENAME_NOREPLACE
        )
        if result == 0:
            return
        code = ctypes.get_errno()
        if code not in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
            raise OSError(code, os.strerror(code), str(source), None, str(target))
    if os.path.lexists(target):
        raise FileExistsError(errno.EEXIST, os.strerror(errno.EEXIST), str(target))
    os.rename(source, target)


def _stamp() -> str:
    return f"{os.getpid()}-{time.monotonic_ns()}"


def _keep(staging: Path, out_dir: Path) -> Path:
    """Move a staged result that cannot be published beside ``out_dir``; its new path."""
    kept = out_dir.parent / f"{out_dir.name}.unpublished-{_stamp()}"
    (staging / OWNER_FILE).unlink(missing_ok=True)
    os.rename(staging, kept)
    return kept


def publish(staging: Path, out_dir: Path, expected: Snapshot, what: str = "run directory") -> None:
    """Rename ``staging`` to ``out_dir`` if ``out_dir`` still holds ``expected``.

    Args:
        staging: The complete result.
        out_dir: Its destination.
        expected: :func:`snapshot` of ``out_dir`` when the command started.
        what: What the result is, for the message.

    Raises:
        PublishConflictError: ``out_dir`` changed; ``staging`` was moved to
            ``<out_dir>.unpublished-*`` (named in the message) and nothing was replaced.
    """

    def conflict(reason: str, note: str = "") -> PublishConflictError:
        kept = _keep(staging, out_dir)
        return PublishConflictError(
            f"{what} {str(out_dir)!r} changed while this command ran ({reason}); nothing was "
            f"replaced{note}; the new result is in {str(kept)!r}"
        )

    now = snapshot(out_dir)
    if now != expected:
        raise conflict(_changes(expected, now))
    (staging / OWNER_FILE).unlink(missing_ok=True)
    if expected is None:
        if out_dir.is_dir() and not out_dir.is_symlink():
            try:
                out_dir.rmdir()  # empty (checked just above); fails if something arrived
            except OSError:
                raise conflict(_changes(expected, snapshot(out_dir))) from None
        try:
            rename_noreplace(staging, out_dir)
        except FileExistsError:
            raise conflict(_changes(expected, snapshot(out_dir))) from None
        except OSError as exc:
            if exc.errno in (errno.ENOTEMPTY, errno.EEXIST):
                raise conflict(_changes(expected, snapshot(out_dir))) from None
            raise
        return
    old = out_dir.parent / f".{out_dir.name}.old-{_stamp()}"
    try:
        os.rename(out_dir, old)
    except FileNotFoundError:
        raise conflict("it was removed") from None
    moved = snapshot(old)
    if moved != expected:  # changed between the check and the rename: put it back
        try:
            rename_noreplace(old, out_dir)
            note = ""
        except OSError:
            previous = out_dir.parent / f"{out_dir.name}.previous-{_stamp()}"
            os.rename(old, previous)
            note = f" (what was there is now {str(previous)!r})"
        raise conflict(_changes(expected, moved), note)
    try:
        rename_noreplace(staging, out_dir)
    except OSError as exc:
        if not isinstance(exc, FileExistsError) and exc.errno not in (errno.ENOTEMPTY,):
            raise
        previous = out_dir.parent / f"{out_dir.name}.previous-{_stamp()}"
        os.rename(old, previous)
        raise conflict(
            "another result was published meanwhile", f" (the previous one is {str(previous)!r})"
        ) from None
    shutil.rmtree(old, ignore_errors=True)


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


def remove_stale(out_dir: Path, layout: Layout | None = RUN_LAYOUT) -> list[Path]:
    """Remove the staging directories of dead commands into ``out_dir`` (module docstring).

    Args:
        out_dir: The destination.
        layout: What a result there writes (a directory with anything else is kept);
            ``None``: any content (reports: every file of a staging report is its own).

    Returns:
        The directories removed.
    """
    parent = Path(out_dir).parent
    if not parent.is_dir():
        return []
    pattern = re.compile(rf"^\.{re.escape(Path(out_dir).name)}\.(?:partial|old)-\d+-\d+$")
    removed = []
    for entry in sorted(parent.iterdir()):
        if not pattern.match(entry.name) or not entry.is_dir() or entry.is_symlink():
            continue
        pid = _owner_pid(entry)
        if pid is None or pid == os.getpid() or _alive(pid):
            continue
        if layout is not None and foreign_entries(entry, layout):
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
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise InvalidInputError(
            f"cannot create directory {str(directory)!r}: a parent is a file"
        ) from None
    return missing


def _remove_empty(directories: list[Path]) -> None:
    for directory in directories:  # deepest first
        try:
            directory.rmdir()
        except OSError:
            return


def _staging_dir(out_dir: Path) -> Path:
    staging = out_dir.parent / f".{out_dir.name}.partial-{_stamp()}"
    staging.mkdir()
    record = {"pid": os.getpid(), "host": socket.gethostname(), "started_unix_s": time.time()}
    (staging / OWNER_FILE).write_text(json.dumps(record) + "\n", encoding="utf-8")
    return staging


@contextmanager
def staged(
    out_dir: Path,
    *,
    expected: Snapshot | Literal["now"] = "now",
    check: Callable[[Path], None] | None = None,
    layout: Layout | None = RUN_LAYOUT,
    what: str = "run directory",
) -> Iterator[Path]:
    """A staging directory to write a result into; published to ``out_dir`` on a clean exit.

    Args:
        out_dir: The destination.
        expected: What ``out_dir`` must still hold at the end (:func:`snapshot`, taken when
            the command started); ``"now"``: what it holds when the block starts.
        check: Called with ``out_dir`` after the snapshot (raises if it may not be written).
        layout: The result's files, for the stale clean-up (``None``: any).
        what: What the result is, for messages.

    Stale staging directories of dead commands into ``out_dir`` are removed first. On any
    exception (``KeyboardInterrupt`` and the CLI's ``SIGTERM`` included) the staging directory
    and the parent directories it needed are removed and ``out_dir`` is left as it was. If
    ``out_dir`` changed meanwhile, :func:`publish` raises :class:`PublishConflictError`.
    """
    out_dir = Path(out_dir)
    _check_parents(out_dir)
    before = snapshot(out_dir) if isinstance(expected, str) else expected
    if check is not None:
        check(out_dir)
    created = _make_parents(out_dir.parent)
    staging = None
    try:
        remove_stale(out_dir, layout)
        staging = _staging_dir(out_dir)
        yield staging
        publish(staging, out_dir, before, what)
    except BaseException:
        if staging is not None and staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
        _remove_empty(created)
        raise
