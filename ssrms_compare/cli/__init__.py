"""The ``ssrms-compare`` command line: ``main`` here, the argparse in ``parser``, the commands.

``run``, ``table``, ``list``, ``fk``, ``ik``, ``report``, ``reproduce``, ``view`` and ``sweep``;
``--help`` on each.
Every bad input - a malformed or invalid config, an unknown method, a bad number - is one line
on stderr (``ssrms-compare: error: ...``) with exit code 2 and no traceback.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Sequence
from typing import Any

from ssrms_compare.cli._common import PROG
from ssrms_compare.cli.parser import build_parser
from ssrms_compare.errors import SsrmsCompareError
from ssrms_compare.experiment.catalog import default_run_dir, experiment_dirs, find_experiment

__all__ = ["build_parser", "default_run_dir", "experiment_dirs", "find_experiment", "main"]


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that every cleanup of an interrupt runs."""


def _on_sigterm(signum: int, frame: Any) -> None:
    del frame  # Unused.
    raise _Terminated(signum)


def _catch_sigterm() -> Any:
    """Handle SIGTERM as SIGINT (main thread only); the previous handler, to restore."""
    try:
        return signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave SIGTERM alone
        return None


def _os_error(exc: OSError) -> str:
    """An OSError as one line naming the file (no ``[Errno N]``)."""
    text = exc.strerror or str(exc)
    if exc.filename is not None:
        text = f"{exc.filename}: {text}"
        if exc.filename2 is not None:
            text += f" (-> {exc.filename2})"
    return text


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``ssrms-compare``; returns the exit code.

    SIGINT (Ctrl-C) and SIGTERM stop a command the same way: every staging directory is
    removed, one line is printed and the exit code is 128 + the signal (130, 143).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = _catch_sigterm()
    try:
        return int(args.func(args))
    except _Terminated:
        print(f"\n{PROG}: terminated (SIGTERM)", file=sys.stderr)
        return 128 + signal.SIGTERM
    except SsrmsCompareError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # an unwritable --out, a full disk...
        print(f"{PROG}: error: {_os_error(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\n{PROG}: interrupted", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
