"""The report: ``report.md`` with PNG figures and the tables as CSV and LaTeX, from run data.

:func:`write_report` reads only run directories (the format of ``docs/results_format.md``)
and, optionally, a complexity results directory (:mod:`ssrms_compare.study.complexity`, recognised
by ``"mode": "complexity"`` in its manifest). Every number of the report comes from those
files; the only literal numbers are the paper's printed values, shown beside the measured ones.

Reports diff cleanly: no timestamps, runs in the order given, methods in run order, every
number in a fixed format (:func:`ssrms_compare.report.tables.number_cell`).

Interpretations (also in ``docs/report.md``):

* **Table 2 is measured on the dynamic-obstacles run** when there is one: the paper's IK-HAN
  accuracy (0.731 mm, 0.059 deg) is the maximum error of its dynamic-obstacles case
  (Section V-B, Fig. 19). Without such a run the first tracking run on the SSRMS arm is used,
  and the report says which. Accuracy = maximum error over the run; efficiency = time per
  step between adjacent waypoints, the mean (the paper's "average consuming time") and the
  median. The paper's rows other than IK-HAN are quoted from other papers ([11], [3], [10])
  with other trajectories; only the IK-HAN row is the same experiment.
* **Orientation error.** The tables use the full rotation angle; the paper's eq. (54) as
  printed is half of it (see :mod:`ssrms_compare.model.poses`), so the paper's 0.059 deg is to be
  compared with half the measured value as well; the report prints both.
* **Convergence index (52)**: see :mod:`ssrms_compare.report.analysis`.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.experiment.pool import LocalPool
from ssrms_compare.report.document import Document, run_labels
from ssrms_compare.report.sections_complexity import complexity_section
from ssrms_compare.report.sections_conclusions import conclusions_section
from ssrms_compare.report.sections_header import header_section, table2_section
from ssrms_compare.report.sections_media import GIF_FRAMES, has_media, media_section
from ssrms_compare.report.sections_paper import paper_section
from ssrms_compare.report.sections_peers import peers_section
from ssrms_compare.report.sections_run import run_figures, run_head, run_section
from ssrms_compare.report.sections_sweep import base_case, sensitivity_section
from ssrms_compare.report.sweep_tables import SweepData, is_sweep_dir, load_sweep
from ssrms_compare.rundir.atomic import write_text_atomic
from ssrms_compare.rundir.read import RunData, load_run, read_json
from ssrms_compare.rundir.staging import OWNER_FILE, Layout, foreign_entries, snapshot, staged
from ssrms_compare.study.results import ComplexityResults, load_complexity

__all__ = ["REPORT_MARKER", "check_report_dir", "write_report"]

#: The file every report writes; a non-empty ``--out`` without it is not a report's.
REPORT_MARKER = "index.json"


def _report_files(out: Path) -> frozenset[str]:
    """The files a previous report in ``out`` wrote (its index, report.md, every item's)."""
    try:
        index = json.loads((out / REPORT_MARKER).read_text(encoding="utf-8"))
        files = {REPORT_MARKER, "report.md"}
        files.update(str(name) for name in index.get("files") or [])  # every file it wrote
        for item in index.get("items") or []:  # older reports: the files of its items
            files.update(str(name) for name in item.get("files") or [])
            if item.get("file"):
                files.add(str(item["file"]))
        return frozenset(files)
    except (OSError, ValueError, AttributeError, TypeError):
        return frozenset({REPORT_MARKER, "report.md"})


def check_report_dir(out: Path) -> None:
    """Raise unless ``out`` is absent, empty or a previous report holding only its own files.

    A previous report is replaced as a whole (:func:`ssrms_compare.rundir.staging.staged`);
    its own files are ``index.json``, ``report.md`` and those its index lists.

    Raises:
        InvalidInputError: ``out`` is a file, a non-empty directory that is not a report, or a
            report beside files it did not write.
    """
    out = Path(out)
    if not out.exists():
        return
    if not out.is_dir():
        raise InvalidInputError(f"report output {str(out)!r} exists and is not a directory")
    if not any(out.iterdir()):
        return
    if not (out / REPORT_MARKER).is_file():
        raise InvalidInputError(
            f"report output {str(out)!r} is a non-empty directory that holds no previous "
            f"report (no {REPORT_MARKER}); choose another --out or an empty directory"
        )
    foreign = foreign_entries(out, Layout(_report_files(out)))
    if foreign:
        shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" * (len(foreign) > 3))
        raise InvalidInputError(
            f"report output {str(out)!r} holds files the report did not write ({shown}); a "
            f"report never deletes them: move them, or choose another --out"
        )


def write_report(
    run_dirs: Sequence[str | Path],
    out_dir: str | Path,
    *,
    executor: Executor | None = None,
    gif_frames: int = GIF_FRAMES,
) -> Path:
    """Write ``report.md``, its PNG figures and its tables (CSV, LaTeX, Markdown).

    Args:
        run_dirs: Run directories, at most one complexity results directory and sweep
            directories (``ssrms-compare sweep``: a sensitivity section; the one named
            ``seeds`` also gives the spread over seeds under Table 2 and each case's table),
            in the order the report shows them.
        out_dir: Where to write: absent, empty, or a previous report holding only its own
            files. The report is built in staging beside it and put in place by one rename,
            only if ``out_dir`` still holds what it held at the start; nothing is left if the
            report fails.
        executor: Render the cases' sections (figures; a paper case's GIF and viewer as a task
            of their own) on this pool while the studies' sections are drawn here, then draw
            here the tasks the pool has not started; the report is the same file for file.
        gif_frames: Frames of each paper case's GIF (``reproduce --quick``: fewer).

    Returns:
        The path of ``report.md``.

    Raises:
        InvalidInputError: no directory given, one is not a complete run directory, or
            ``out_dir`` is a non-empty directory that is not a report.
        PublishConflictError: ``out_dir`` changed while the report was written (the new
            report is kept beside it, under the name the message gives).
    """
    if isinstance(run_dirs, str | Path) or not isinstance(run_dirs, Sequence):
        raise InvalidInputError(
            f"write_report: run_dirs must be a list of directories, got {run_dirs!r}"
        )
    if not run_dirs:
        raise InvalidInputError("write_report needs at least one run directory")
    if isinstance(gif_frames, bool) or not isinstance(gif_frames, int) or gif_frames < 2:
        raise InvalidInputError(
            f"write_report: gif_frames must be an integer >= 2, got {gif_frames!r}"
        )
    out = Path(out_dir)
    before = snapshot(out)  # replaced only if out still holds this at the end
    check_report_dir(out)
    runs: list[RunData] = []
    sweeps: list[SweepData] = []
    complexity: ComplexityResults | None = None
    for directory in run_dirs:
        if is_sweep_dir(directory):
            sweeps.append(load_sweep(directory))
            continue
        manifest_path = Path(directory) / "manifest.json"
        mode = read_json(manifest_path).get("mode") if manifest_path.is_file() else None
        if mode == "complexity":
            if complexity is not None:
                raise InvalidInputError(
                    f"two complexity directories given ({complexity.path}, {directory}); "
                    "a report shows one"
                )
            complexity = load_complexity(directory)
        else:
            runs.append(load_run(directory))
    with staged(out, expected=before, check=check_report_dir, layout=None, what="report") as tmp:
        path = _write(tmp, runs, complexity, sweeps, executor, gif_frames)
    return out / path.name


def _never_run_note(runs: Sequence[RunData], sweeps: Sequence[SweepData] = ()) -> str:
    """One line naming the methods no run could run (not installed...), with the reason.

    A method that does not apply to a robot (IK-HAN on the Panda) is not named: that is the
    design of the case, and its run section says so. Nor is a method a sweep ran (reproduce
    leaves ik-han-printed out of its cases and runs it in a sweep).
    """
    ran = {method for run in runs for method in run.methods}
    ran |= {str(row.get("method")) for sweep in sweeps for row in sweep.rows}
    reasons: dict[str, str] = {}
    for run in runs:
        for skipped in run.manifest.get("skipped_methods") or []:
            method, reason = str(skipped.get("method")), str(skipped.get("reason"))
            if method not in ran and "does not apply to robot" not in reason:
                reasons.setdefault(method, reason)
    if not reasons:
        return ""
    listed = "; ".join(f"`{method}`: {reason}" for method, reason in reasons.items())
    return f"**Not compared in this report** (skipped in every run): {listed}."


def seeds_sweep(sweeps: Sequence[SweepData]) -> SweepData | None:
    """The sweep over seeds the case tables use: the one named ``seeds``, else none."""
    return next((s for s in sweeps if s.name == "seeds"), None)


@dataclass(frozen=True)
class _Part:
    """What one section gave: its Markdown lines, ``index.json`` items and skipped lines.

    ``media_at``: where the case's GIF and viewer go (numbers of lines, index items and
    skipped lines before them) when they were rendered apart (:func:`_media_part`).
    """

    lines: list[str]
    index: list[dict[str, object]]
    skipped: list[str]
    media_at: tuple[int, int, int] | None = None

    def with_media(self, media: _Part) -> _Part:
        """This case's part with its media part put where :func:`run_section` puts it."""
        assert self.media_at is not None
        i, j, k = self.media_at
        return _Part(
            self.lines[:i] + media.lines + self.lines[i:],
            self.index[:j] + media.index + self.index[j:],
            self.skipped[:k] + media.skipped + self.skipped[k:],
        )


def _run_part(
    out: Path,
    run: RunData,
    label: str,
    seeds: SweepData | Path | None,
    media: bool = True,
    gif_frames: int = GIF_FRAMES,
) -> _Part:
    """One case's section (:func:`run_section`), here or in a pool worker.

    A worker gets the run as read here (pickled: a few milliseconds, where reading the run
    directory again takes tens) and the seeds sweep as its path (read there). ``media=False``:
    without the GIF and viewer (:func:`_media_part` renders them), their place recorded.
    """
    if isinstance(seeds, Path):
        seeds = load_sweep(seeds)
    w = Document(out)
    w.label_of = {id(run): label}
    if media:
        run_section(w, run, label, seeds, gif_frames)
        return _Part(w.lines, w.index, w.skipped)
    run_head(w, run, label, seeds)
    at = (len(w.lines), len(w.index), len(w.skipped))
    run_figures(w, run, label)
    return _Part(w.lines, w.index, w.skipped, at)


def _media_part(out: Path, run: RunData, label: str, gif_frames: int = GIF_FRAMES) -> _Part:
    """One case's GIF and viewer (:func:`media_section`), a pool task of its own."""
    w = Document(out)
    w.label_of = {id(run): label}
    media_section(w, run, label, gif_frames)
    return _Part(w.lines, w.index, w.skipped)


_Task = tuple[str, int]  # ("case" or "media", index of the run)
#: Executors whose ``Future.cancel()`` succeeds only for a task no worker has started, so that
#: this process may draw it instead (a Dask executor's future stays pending while its task
#: runs: its tasks are left to it).
_CANCEL_SAFE: tuple[type[Executor], ...] = (ProcessPoolExecutor, ThreadPoolExecutor, LocalPool)


def _pool_parts(
    executor: Executor,
    out: Path,
    runs: list[RunData],
    labels: list[str],
    seeds_dir: Path | None,
    gif_frames: int = GIF_FRAMES,
) -> tuple[list[_Task], dict[_Task, Future], Callable[[_Task], _Part]]:
    """Submit the cases' sections to the pool, the GIF and viewer of a paper case apart.

    The largest tasks first: the paper cases' figures and their media, then the other
    tracking cases, then the solve runs. Returns the tasks in submission order, their
    futures, and the function that runs a task here (:func:`_write` runs the tasks the pool
    has not started yet itself once the studies are drawn).
    """
    tasks: list[_Task] = []
    for k, run in enumerate(runs):
        tasks.append(("case", k))
        if has_media(run):
            tasks.append(("media", k))

    def rank(task: _Task) -> int:
        run = runs[task[1]]
        return 0 if has_media(run) else 1 if run.mode == "track" else 2

    tasks.sort(key=rank)  # stable: the cases' order within a rank, figures before media

    def call(task: _Task) -> tuple[Callable[..., _Part], tuple]:
        kind, k = task
        if kind == "media":
            return _media_part, (out, runs[k], labels[k], gif_frames)
        return _run_part, (out, runs[k], labels[k], seeds_dir, not has_media(runs[k]), gif_frames)

    def here(task: _Task) -> _Part:
        fn, args = call(task)
        return fn(*args)

    futures = {}
    for task in tasks:
        fn, args = call(task)
        futures[task] = executor.submit(fn, *args)
    return tasks, futures, here


def _studies_part(
    out: Path,
    runs: list[RunData],
    labels: list[str],
    complexity: ComplexityResults | None,
    sweeps: Sequence[SweepData],
) -> _Part:
    """The peers, complexity, sensitivity and paper sections (here, not on the pool)."""
    w = Document(out)
    w.label_of = {id(run): label for run, label in zip(runs, labels, strict=True)}
    peers_section(w, runs, labels)
    if complexity is not None:
        complexity_section(w, complexity)
    sensitivity_section(w, sweeps)
    paper_section(w, sweeps, runs)
    return _Part(w.lines, w.index, w.skipped)


def _write(
    out: Path,
    runs: list[RunData],
    complexity: ComplexityResults | None,
    sweeps: Sequence[SweepData] = (),
    executor: Executor | None = None,
    gif_frames: int = GIF_FRAMES,
) -> Path:
    labels = run_labels(runs)
    seeds = seeds_sweep(sweeps)
    seeds_dir = None if seeds is None else seeds.path
    if executor is not None:  # each case on the pool at once (a paper case's GIF and viewer
        # a task of their own), while this process writes the header, Table 2, the
        # conclusions and the studies
        tasks, futures, here = _pool_parts(executor, out, runs, labels, seeds_dir, gif_frames)
    w = Document(out)
    w.label_of = {id(run): label for run, label in zip(runs, labels, strict=True)}
    header_section(w, runs, labels, complexity)
    note = _never_run_note(runs, sweeps)
    if note:  # right under the title: a method the report does not compare is said up front
        w.lines[2:2] = [note, ""]
    if runs or not sweeps:
        table2_section(w, runs, labels, complexity, seeds)
    if runs or complexity is not None:
        conclusions_section(w, runs, labels, complexity)
    if executor is not None:
        tail = _studies_part(out, runs, labels, complexity, sweeps)
        # then this process takes the tasks the pool has not started, the last (smallest)
        # first, while the pool's workers take them from the front
        done = {}
        if isinstance(executor, _CANCEL_SAFE):
            done = {task: here(task) for task in reversed(tasks) if futures[task].cancel()}
        results = {t: done[t] if t in done else futures[t].result() for t in tasks}
        parts = []
        for k in range(len(runs)):
            part = results[("case", k)]
            media = results.get(("media", k))
            parts.append(part if media is None else part.with_media(media))
    else:
        parts = [
            _run_part(out, run, label, seeds, True, gif_frames)
            for run, label in zip(runs, labels, strict=True)
        ]
        tail = _studies_part(out, runs, labels, complexity, sweeps)
    for part in (*parts, tail):
        w.lines += part.lines
        w.index += part.index
        w.skipped += part.skipped
    if w.skipped:
        w.add("## Skipped figures", "")
        w.add(*(f"- {line}" for line in w.skipped), "")
    index = {
        "runs": [
            {"label": label, "directory": run.path.name, "experiment": run.experiment}
            for run, label in zip(runs, labels, strict=True)
        ],
        "sweeps": [
            {"directory": sweep.name, "bases": sorted({base_case(r["base"]) for r in sweep.rows})}
            for sweep in sweeps
        ],
        "items": w.index,
        "skipped": w.skipped,
    }
    path = out / "report.md"
    write_text_atomic(path, "\n".join(w.lines).rstrip("\n") + "\n")
    # every file of the report, so that a rerun knows what it may replace
    index["files"] = sorted(p.name for p in out.iterdir() if p.is_file() and p.name != OWNER_FILE)
    write_text_atomic(out / REPORT_MARKER, json.dumps(index, indent=2) + "\n")
    return path
