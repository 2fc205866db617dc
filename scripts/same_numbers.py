"""Check that two ``reproduce`` output directories hold the same numbers, timings aside.

Usage::

    python scripts/same_numbers.py OLD_DIR NEW_DIR

Every CSV of the run directories (``runs/*/summary.csv``, ``runs/*/steps/*.csv``,
``runs/*/traces/*.csv``) is compared cell by cell, except columns that hold a time (their name
has ``time``, ``_us`` or ``_s`` at the end); the complexity study holds only timings and flop
counts, so only its non-timing columns are compared. Prints one line per file and exits with 1
on the first difference. This is how a refactoring shows that behaviour did not change.

A CSV that only NEW has (a file the code writes now, such as ``complexity/han_counts.csv``) is
listed as new and is no difference: it changes no number OLD has. A CSV that NEW lacks is one.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path


def _timing(column: str) -> bool:
    return "time" in column or column.endswith(("_us", "_s", "_ms")) or column == "repeat"


def _rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with path.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    return rows[0], rows[1:]


def compare(old: Path, new: Path) -> list[str]:
    """The differences between two reproduce directories (empty: the same numbers)."""
    problems: list[str] = []
    old_files = sorted(p.relative_to(old) for p in old.glob("runs/**/*.csv"))
    old_files += sorted(p.relative_to(old) for p in old.glob("complexity/*.csv"))
    new_files = {p.relative_to(new) for p in new.glob("runs/**/*.csv")}
    new_files |= {p.relative_to(new) for p in new.glob("complexity/*.csv")}
    missing = sorted(set(old_files) - new_files)
    if missing:
        problems.append(f"files missing from {new}: {[str(p) for p in missing]}")
    for relative in sorted(new_files - set(old_files)):
        print(f"new: {relative} (not in {old}; compared with nothing)")
    for relative in old_files:
        if relative not in new_files:
            continue
        old_header, old_rows = _rows(old / relative)
        new_header, new_rows = _rows(new / relative)
        if old_header != new_header:
            problems.append(f"{relative}: columns differ")
            continue
        if len(old_rows) != len(new_rows):
            problems.append(f"{relative}: {len(old_rows)} rows vs {len(new_rows)}")
            continue
        kept = [i for i, c in enumerate(old_header) if not _timing(c)]
        for n, (a, b) in enumerate(zip(old_rows, new_rows, strict=True)):
            diff = [old_header[i] for i in kept if a[i] != b[i]]
            if diff:
                problems.append(f"{relative}: row {n + 1} differs in {diff[:5]}")
                break
        else:
            shown = f"{len(kept)} of {len(old_header)} columns"
            print(f"same: {relative} ({len(old_rows)} rows, {shown})")
    return problems


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__)
        return 2
    problems = compare(Path(argv[0]), Path(argv[1]))
    for problem in problems:
        print("DIFFERENT:", problem)
    print("identical non-timing numbers" if not problems else f"{len(problems)} differences")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
