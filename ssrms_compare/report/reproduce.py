"""``reproduce``: every experiment of the paper, the complexity study and the report, in one go.

:func:`reproduce` runs, in this order, the three paper cases (free motion, static and dynamic
obstacles), the random-pose benchmark, the Panda case and the complexity study, then writes
the report. Layout of ``out_dir``::

    runs/<case>/...        one run directory per case (plan_experiment, execute_plan)
    complexity/            the complexity study (ssrms_compare.study.complexity)
    sweeps/<name>/         the sweeps of SWEEPS (ssrms_compare.study.sweep): the spread over
                           seeds of Table 2 and the case tables, the sensitivity section
    report/report.md       the report, its figures and tables
    reproduce.json         wall time of every stage [s] (kept out of the report, so reports diff)
    cases.csv              every case's summary rows with the methods' wall times
                           (ssrms_compare.report.case_table; the docs' per-case tables)

``--quick`` (about a minute on a 2-core machine: a check that every stage runs, not the
numbers the docs quote) uses ``experiments/quick/<case>.toml`` when it exists (coarser time
steps, 30 random poses), the full config otherwise, the small grid of
:meth:`~ssrms_compare.study.complexity.ComplexitySettings.quick`, the quick sweep specs
(``experiments/sweeps/quick/``: fewer seeds and points), leaves out the methods of
:attr:`ReproduceCase.quick_skip_methods` and draws GIFs of :data:`QUICK_GIF_FRAMES` frames.
The cases' methods, the sweeps' runs and the report's case sections share one pool of
:data:`SWEEP_WORKERS` processes (one per core of the 2-core reference machine).

:func:`export_paper_figures` copies the figures that reproduce the paper's into ``paper_figs/``
with an index; ``ssrms-compare reproduce --out runs/reproduce --paper-figs paper_figs``
(:data:`REGENERATE_COMMAND`) regenerates the committed ones. The command line is in
:mod:`ssrms_compare.cli`.
"""

from __future__ import annotations

import concurrent.futures
import datetime
import json
import shutil
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path

from ssrms_compare.errors import ConfigError
from ssrms_compare.experiment.catalog import SHIPPED_EXPERIMENTS
from ssrms_compare.experiment.execute import execute_plan
from ssrms_compare.experiment.machine import machine_info
from ssrms_compare.experiment.plan import ExperimentPlan, plan_experiment
from ssrms_compare.experiment.progress import Progress
from ssrms_compare.report.case_table import write_case_table
from ssrms_compare.report.sections_media import GIF_FRAMES
from ssrms_compare.report.write import write_report
from ssrms_compare.study.complexity import run_complexity_study
from ssrms_compare.study.sweep import run_sweeps
from ssrms_compare.study.sweep_executors import open_executor

__all__ = [
    "CASES",
    "LEFT_OUT",
    "PAPER_FIGS_FILES",
    "QUICK_GIF_FRAMES",
    "QUICK_LEFT_OUT",
    "REGENERATE_COMMAND",
    "SWEEPS",
    "SWEEP_WORKERS",
    "ReproduceCase",
    "default_experiments_dir",
    "export_paper_figures",
    "reproduce",
]


@dataclass(frozen=True)
class ReproduceCase:
    """One experiment of :func:`reproduce`.

    Attributes:
        name: The config's file stem in ``experiments/`` (and the run's directory name).
        description: What it reproduces.
        config_stem: The stem of the config the default (non-quick) reproduce runs, when it is
            not ``name`` (the 10,000-pose benchmark takes about 20 min with every method, so
            ``reproduce`` runs the 500-pose one).
        skip_methods: Methods of the config reproduce leaves out, to keep it within 5 min on
            2 cores (60 s with ``--quick``).
        quick_skip_methods: Methods ``--quick`` also leaves out.
    """

    name: str
    description: str
    config_stem: str | None = None
    skip_methods: tuple[str, ...] = ()
    quick_skip_methods: tuple[str, ...] = ()


#: In --quick every method runs somewhere, each slow Python-level peer on fewer cases: ikpy
#: (pure Python, 10-90 ms a step or pose) on the random poses only, ik-locked (EAIK called per
#: swarm evaluation, about 12 ms a step) on the free motion and the random poses, pink (5 ms
#: a step) on all but the 400-step dynamic case; ik-locked-grid (EAIK per grid point, 25 ms a
#: step) in the full reproduce only.
_QUICK_SKIP = ("ikpy", "ik-locked-grid")


#: Why :func:`reproduce` leaves a method out of a case (``skip_methods``): the run's manifest
#: records it and the report says it.
LEFT_OUT: dict[str, str] = {
    "ik-han-printed": "left out of reproduce's case runs (plain numpy, 10-50 ms a step); the "
    "sweep printed runs it",
    "ik-locked-grid": "left out of this case by reproduce (EAIK called per grid point from "
    "Python, about 25 ms a step or pose); reproduce compares it on the free-motion and "
    "static cases",
}
#: Why ``--quick`` also leaves a method out (``quick_skip_methods``).
QUICK_LEFT_OUT: dict[str, str] = {
    "ikpy": "left out by reproduce --quick (pure Python, 10-90 ms a step); it runs on the quick "
    "random poses, and everywhere in the full reproduce",
    "ik-locked-grid": "left out by reproduce --quick (EAIK called per grid point from Python, "
    "about 25 ms a step); the full reproduce runs it",
    "ik-locked": "left out of this case by reproduce --quick (EAIK called per swarm evaluation "
    "from Python, about 12 ms a step); it runs on the quick free motion and random poses, and "
    "everywhere in the full reproduce",
    "pink": "left out of this case by reproduce --quick (about 5 ms a step on its 400 steps); it "
    "runs on the other quick cases, and everywhere in the full reproduce",
}

#: The experiments, in the order they run and appear in the report.
#: ``ik-han-printed`` (plain numpy, 10-50 ms a step) is left out of every case run; the sweep
#: ``printed`` runs it on the free-motion and dynamic cases.
CASES: tuple[ReproduceCase, ...] = (
    ReproduceCase(
        "free_motion",
        "paper Section V-A, Figs. 14-16",
        skip_methods=("ik-han-printed",),
        quick_skip_methods=_QUICK_SKIP,
    ),
    ReproduceCase(
        "static_obstacles",
        "the paper's static-obstacles case (designed: no data)",
        skip_methods=("ik-han-printed",),
        quick_skip_methods=(*_QUICK_SKIP, "ik-locked"),
    ),
    ReproduceCase(
        "dynamic_obstacles",
        "paper Section V-B, Figs. 17-21 and Table 2 (ik-locked-grid left out: 62 s on the 2,000 "
        "steps; it is compared on the two other paper cases)",
        skip_methods=("ik-locked-grid", "ik-han-printed"),
        quick_skip_methods=(*_QUICK_SKIP, "ik-locked", "pink"),
    ),
    ReproduceCase(
        "random_poses",
        "solve-mode benchmark on random reachable poses (ik-locked-grid left out: 21 ms a pose)",
        "random_poses_500",
        skip_methods=("ik-locked-grid", "ik-han-printed"),
    ),
    ReproduceCase(
        "panda_generality",
        "Franka Panda, numerical methods only",
        quick_skip_methods=_QUICK_SKIP,
    ),
)

#: The shipped sweep specs reproduce runs (``experiments/sweeps/[quick/]<name>.toml``), in
#: the order of the report's sensitivity section; ``seeds`` also gives the spread over seeds
#: of Table 2 and of the case tables.
SWEEPS: tuple[str, ...] = (
    "seeds",
    "pso_size",
    "weights",
    "start_branches",
    "printed",
    "hold_swarms",
    "fig21_seeds",
    "avoidance",
)
#: Frames of each paper case's GIF in ``--quick`` (the full reproduce: the report's
#: :data:`~ssrms_compare.report.sections_media.GIF_FRAMES`).
QUICK_GIF_FRAMES = 20
#: The sweeps whose runs are the longest (ik-han-printed, plain numpy: 14-32 s a run in the
#: full reproduce, against 0.5-6 s for the others): queued before the others.
LONG_RUN_SWEEPS: tuple[str, ...] = ("printed",)
#: Processes of the one pool the sweeps share.
SWEEP_WORKERS = 2
#: The share of the work of each stage (the wall times of a full reproduce on the 2-core
#: reference machine [s]), from which the progress lines estimate the time left.
STAGE_WEIGHTS: dict[str, float] = {
    "free_motion": 39.2,
    "static_obstacles": 40.6,
    "dynamic_obstacles": 33.4,
    "random_poses": 83.3,
    "panda_generality": 4.0,
    "complexity": 18.9,
    "sweep_seeds": 54.5,
    "sweep_pso_size": 37.8,
    "sweep_weights": 17.8,
    "sweep_start_branches": 17.8,
    "sweep_printed": 50.0,
    "sweep_hold_swarms": 6.0,
    "sweep_fig21_seeds": 7.6,
    "sweep_avoidance": 16.3,
    "report": 49.8,
}

#: ``paper_figs/`` file -> (report file, paper figure, what it shows).
PAPER_FIGS_FILES: dict[str, tuple[str, str, str]] = {
    "fig14ab_free_motion_configurations.png": (
        "free_motion_configurations.png",
        "14a-b",
        "free motion: the arm in two views",
    ),
    "fig14cd_free_motion_eo_joints.png": (
        "free_motion_eo_joints.png",
        "14c-d",
        "free motion: e_o and joint trajectories",
    ),
    "fig15_free_motion_convergence.png": (
        "free_motion_convergence.png",
        "15",
        "free motion: convergence index (52) per generation",
    ),
    "fig16_free_motion_errors.png": (
        "free_motion_errors_time.png",
        "16",
        "free motion: position and orientation errors",
    ),
    "fig17ad_dynamic_obstacles_configurations.png": (
        "dynamic_obstacles_configurations.png",
        "17a-d",
        "dynamic obstacles: the arm and the obstacles in two views",
    ),
    "fig17e_dynamic_obstacles_eo_joints.png": (
        "dynamic_obstacles_eo_joints.png",
        "17e",
        "dynamic obstacles: e_o and joints",
    ),
    "fig18a_dynamic_obstacles_x2_active.png": (
        "dynamic_obstacles_x2_active.png",
        "18a",
        "dynamic obstacles: when X2 is active",
    ),
    "fig18b_dynamic_obstacles_convergence.png": (
        "dynamic_obstacles_convergence.png",
        "18b",
        "dynamic obstacles: convergence index, free motion vs avoidance",
    ),
    "fig19_dynamic_obstacles_errors.png": (
        "dynamic_obstacles_errors_time.png",
        "19",
        "dynamic obstacles: errors over time",
    ),
    "fig20_dynamic_obstacles_error_histograms.png": (
        "dynamic_obstacles_error_histograms.png",
        "20",
        "dynamic obstacles: error histograms",
    ),
    "fig21_dynamic_obstacles_manipulability.png": (
        "dynamic_obstacles_manipulability_tasks.png",
        "21",
        "dynamic obstacles: manipulability against X3 and X4",
    ),
    "extra_dynamic_obstacles_distributions.png": (
        "dynamic_obstacles_distributions.png",
        "-",
        "dynamic obstacles: error and step-time distributions of every method",
    ),
    "extra_dynamic_obstacles_clearance.png": (
        "dynamic_obstacles_clearance.png",
        "-",
        "dynamic obstacles: clearance of every method",
    ),
    "extra_static_obstacles_clearance.png": (
        "static_obstacles_clearance.png",
        "-",
        "static obstacles: clearance of every method",
    ),
    "extra_random_poses_distributions.png": (
        "random_poses_distributions.png",
        "-",
        "random poses: error and time per solve",
    ),
    "extra_complexity_swarm.png": (
        "complexity_swarm.png",
        "Sec. V-C-2",
        "IK-HAN step time vs particles x iterations",
    ),
    "extra_complexity_dof.png": (
        "complexity_dof.png",
        "Sec. V-C-2",
        "jpi / qp / dls step time vs DOF",
    ),
    "anim_free_motion.gif": (
        "free_motion_motion.gif",
        "14 (moving)",
        "free motion: the arm of ik-han, jpi and qp in motion",
    ),
    "anim_static_obstacles.gif": (
        "static_obstacles_motion.gif",
        "-",
        "static obstacles: the arm of ik-han, jpi and qp in motion",
    ),
    "anim_dynamic_obstacles.gif": (
        "dynamic_obstacles_motion.gif",
        "17 (moving)",
        "dynamic obstacles: the arm of ik-han, jpi and qp in motion",
    ),
    "table2.md": ("table2.md", "Table 2", "Table 2, printed and measured (also .csv, .tex)"),
    "table2.csv": ("table2.csv", "Table 2", "the same as CSV"),
    "table2.tex": ("table2.tex", "Table 2", "the same as a LaTeX tabular"),
    # the sweeps' tables docs/ik_han.md quotes (read by scripts/docs_numbers.py)
    "paper_hold_swarms.csv": (
        "paper_hold_swarms.csv",
        "14c-d",
        "free motion: joint steps per phase by swarm, hold rule and seed (sweep hold_swarms)",
    ),
    "paper_avoidance_count.csv": (
        "paper_avoidance_count.csv",
        "18a",
        "dynamic obstacles: X2 step counts per reading against the paper's 182 (sweep avoidance)",
    ),
    "paper_fig21_phases.csv": (
        "paper_fig21_phases.csv",
        "21",
        "Pearson r of manipulability with X3, X4 per case and window over seeds (fig21_seeds)",
    ),
    "paper_errors_printed.csv": (
        "paper_errors_printed.csv",
        "16, 19",
        "ik-han-printed: position and orientation errors per phase (sweep printed)",
    ),
}

#: The command that regenerates the committed ``paper_figs/`` (from the repository root).
REGENERATE_COMMAND = "ssrms-compare reproduce --out runs/reproduce --paper-figs paper_figs"


def default_experiments_dir() -> Path:
    """The experiment configs shipped with the package (``ssrms_compare/experiments/``)."""
    return SHIPPED_EXPERIMENTS


def _config_path(case: ReproduceCase, directory: Path, quick: bool) -> Path:
    if quick:
        candidate = directory / "quick" / f"{case.name}.toml"
        if candidate.is_file():
            return candidate
    path = directory / f"{case.config_stem or case.name}.toml"
    if not path.is_file():
        raise ConfigError(
            f"reproduce: experiment config {str(path)!r} does not exist (case {case.name!r})"
        )
    return path


def reproduce(
    out_dir: str | Path,
    quick: bool = False,
    *,
    experiments_dir: str | Path | None = None,
    progress: bool = False,
    paper_figs_dir: str | Path | None = None,
    case_workers: int = SWEEP_WORKERS,
) -> Path:
    """Run every experiment and the complexity study, then write the report.

    Args:
        out_dir: Where to write (``runs/``, ``complexity/``, ``report/``).
        quick: The short versions (<= 60 s on a 2-core machine).
        experiments_dir: The experiment configs; those shipped with the package by default.
        progress: Print one line per stage to stderr (name, time, estimate of what is left)
            and let the runs and sweeps show theirs (:mod:`ssrms_compare.experiment.progress`).
        paper_figs_dir: When given, also export the paper's figures there
            (:func:`export_paper_figures`).
        case_workers: Methods of a case run at once on the pool (1: one after the other in
            this process, each method's step times measured alone; 2, the default: one per
            core, the same numbers in about half the time, the step times measured beside
            another method).

    Returns:
        The path of ``report.md``.

    Raises:
        ConfigError: an experiment config is missing.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    started_utc = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    cpu_start = _cpu_seconds()
    directory = Path(experiments_dir) if experiments_dir is not None else default_experiments_dir()
    configs = [(case, _config_path(case, directory, quick)) for case in CASES]
    names = [case.name for case, _ in configs] + ["complexity"]
    names += [f"sweep_{name}" for name in SWEEPS] + ["report"]
    stage_progress = (
        Progress(
            sum(STAGE_WEIGHTS.get(n, 1.0) for n in names),
            "reproduce",
            "stages",
            bar=False,
            items=len(names),
        )
        if progress
        else None
    )

    def say(text: str) -> None:
        if stage_progress is not None:
            stage_progress.line(text)

    def stage_done(name: str, seconds: float, into: dict[str, float] | None = None) -> None:
        (stages if into is None else into)[name] = seconds
        if stage_progress is not None:
            stage_progress.finish(name, STAGE_WEIGHTS.get(name, 1.0), note=f" in {seconds:.1f} s")

    stages: dict[str, float] = {}
    run_wall: dict[str, float] = {}  # each case's own wall time (concurrent: they overlap)
    start = time.perf_counter()
    # One pool of SWEEP_WORKERS processes (one per core) for everything but the complexity
    # study: the methods of every case (all cases at once, see _run_cases), the sweeps' runs,
    # and the report's case sections (figures, GIFs, viewers) while this process draws the
    # studies' sections.
    with open_executor("local", SWEEP_WORKERS) as (pool, _):
        stages["pool_start"] = time.perf_counter() - start
        start = time.perf_counter()

        run_dirs = _run_cases(
            configs, out / "runs", quick, pool if case_workers > 1 else None, say,
            lambda name, seconds: stage_done(name, seconds, into=run_wall), progress,
        )  # fmt: skip
        stages["cases"] = time.perf_counter() - start
        start = time.perf_counter()
        say("reproduce: complexity study")  # alone: it measures step times
        complexity_dir = run_complexity_study(out / "complexity", quick=quick)
        stage_done("complexity", time.perf_counter() - start)
        sweep_dirs = _run_sweeps(
            out / "sweeps", quick, stages, say, progress, stage_done, pool=pool
        )
        start = time.perf_counter()
        say("reproduce: report")
        report = write_report(
            [*run_dirs, complexity_dir, *sweep_dirs],
            out / "report",
            executor=pool,
            gif_frames=QUICK_GIF_FRAMES if quick else GIF_FRAMES,
        )
        stage_done("report", time.perf_counter() - start)
    stages["total"] = sum(stages.values())
    (out / "reproduce.json").write_text(
        json.dumps(
            {
                "quick": quick,
                "configs": {c.name: str(p) for c, p in configs},
                "sweeps": {name: str(_sweep_spec(name, quick)) for name in SWEEPS},
                "wall_time_s": {k: round(v, 3) for k, v in stages.items()},
                "case_wall_time_s": {k: round(v, 3) for k, v in run_wall.items()},
                "cpu_time_s": round(_cpu_seconds() - cpu_start, 3),
                "machine": machine_info(),
                "date_utc": started_utc,
            },
            indent=2,
        )
        + "\n",
        encoding="utf-8",
    )
    write_case_table(
        [(c.name, d) for (c, _), d in zip(configs, run_dirs, strict=True)], out / "cases.csv"
    )
    if paper_figs_dir is not None:
        export_paper_figures(report.parent, paper_figs_dir, quick=quick)
    say(f"reproduce: done in {stages['total']:.1f} s; report at {report}")
    return report


def _run_cases(
    configs: list[tuple[ReproduceCase, Path]],
    out: Path,
    quick: bool,
    pool: Executor | None,
    say: Callable[[str], None],
    done: Callable[[str, float], None],
    progress: bool,
) -> list[Path]:
    """Run every case; returns the run directories in the order of ``configs``.

    On a pool every case runs at once: each is planned here, one after the other (planning
    imports the optional back ends: imports in several threads at once can break a package
    like sympy), then run by a thread of this process that queues its methods on the one pool
    (two at a time there) and writes the run directory: no core waits at the end of a case for
    its longest method. The cases are planned and started longest first
    (:data:`STAGE_WEIGHTS`), so their methods queue in that order. The numbers are those of one
    case after the other: each method's run is the same work in a worker process, measured
    beside another method as before. The first failure (or an interrupt) terminates the pool,
    waits for the other threads, and is raised. Without a pool: one case after the other, their
    methods in this process.
    """

    def exclude(case: ReproduceCase) -> dict[str, str]:  # each with the reason the run records
        left = {name: LEFT_OUT.get(name, "left out by reproduce") for name in case.skip_methods}
        if quick:
            for name in case.quick_skip_methods:
                left.setdefault(name, QUICK_LEFT_OUT.get(name, "left out by reproduce --quick"))
        return left

    def execute(case: ReproduceCase, plan: ExperimentPlan, concurrent: bool, clock: float) -> Path:
        run_dir = execute_plan(
            plan,
            out / case.name,
            progress=progress and not concurrent,  # one bar at a time on a terminal
            executor=pool,
        )
        done(case.name, time.perf_counter() - clock)
        return Path(run_dir)

    if pool is None:
        dirs = []
        for case, config in configs:
            clock = time.perf_counter()
            say(f"reproduce: {case.name} ({config})")
            dirs.append(execute(case, plan_experiment(config, exclude=exclude(case)), False, clock))
        return dirs
    order = sorted(configs, key=lambda item: -STAGE_WEIGHTS.get(item[0].name, 1.0))
    threads = concurrent.futures.ThreadPoolExecutor(len(order), thread_name_prefix="case")
    futures: dict[concurrent.futures.Future, str] = {}
    try:
        for case, config in order:
            clock = time.perf_counter()
            say(f"reproduce: {case.name} ({config})")
            plan = plan_experiment(config, exclude=exclude(case))
            futures[threads.submit(execute, case, plan, True, clock)] = case.name
        finished = {futures[f]: f.result() for f in concurrent.futures.as_completed(futures)}
    except BaseException:
        terminate = getattr(pool, "terminate", None)
        if terminate is not None:
            terminate()  # the other cases' runs end at once (BrokenProcessPool in their threads)
        threads.shutdown(wait=True, cancel_futures=True)
        raise
    threads.shutdown(wait=True)
    return [finished[case.name] for case, _ in configs]


def _cpu_seconds() -> float:
    """CPU time [s] of this process and of its finished children (the pool's workers)."""
    try:
        import resource  # POSIX only
    except ImportError:
        return time.process_time()
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _sweep_spec(name: str, quick: bool) -> Path:
    return SHIPPED_EXPERIMENTS / "sweeps" / ("quick" if quick else "") / f"{name}.toml"


def _run_sweeps(
    out: Path,
    quick: bool,
    stages: dict[str, float],
    say: Callable[[str], None],
    progress: bool,
    stage_done: Callable[[str, float], None] | None = None,
    pool: Executor | None = None,
) -> list[Path]:
    """Run every sweep of :data:`SWEEPS` on one queue; their times go into ``stages``.

    The sweeps' runs share one queue on ``pool`` (:func:`~ssrms_compare.study.sweep.run_sweeps`:
    no core waits at the end of a sweep), so a sweep's time is from the end of the one before
    it (or the start) to its own end: they add up to the wall time of all the sweeps.
    ``pool``: the pool to use (else one of :data:`SWEEP_WORKERS` processes is opened here).
    """
    if not SWEEPS:
        return []
    if pool is None:
        start = time.perf_counter()
        with open_executor("local", SWEEP_WORKERS) as (own, _):
            stages["sweeps_pool_start"] = time.perf_counter() - start
            return _run_sweeps(out, quick, stages, say, progress, stage_done, own)
    specs = [_sweep_spec(name, quick) for name in SWEEPS]
    for name, spec in zip(SWEEPS, specs, strict=True):
        say(f"reproduce: sweep {name} ({spec})")
    last = [time.perf_counter()]

    def ended(index: int, _result: object) -> None:  # in the order the sweeps end
        now = time.perf_counter()
        name, seconds = f"sweep_{SWEEPS[index]}", now - last[0]
        last[0] = now
        if stage_done is not None:
            stage_done(name, seconds)
        else:
            stages[name] = seconds

    # the sweeps of the longest runs first: the short runs of the others fill both cores at the end
    order = sorted(range(len(SWEEPS)), key=lambda i: SWEEPS[i] not in LONG_RUN_SWEEPS)
    results = run_sweeps(
        [(specs[i], out / SWEEPS[i]) for i in order],
        executor=pool,
        workers=SWEEP_WORKERS,
        yes=True,
        progress=progress,
        on_end=lambda position, result: ended(order[position], result),
    )
    return [results[order.index(i)].out_dir for i in range(len(SWEEPS))]


def export_paper_figures(report_dir: str | Path, dest: str | Path, quick: bool = False) -> Path:
    """Copy the figures that reproduce the paper's to ``dest`` and write its ``README.md``.

    Each line of the index maps a file to the paper's figure and says what was measured (the
    caption of the report, which carries the measured numbers).

    Args:
        report_dir: A report directory (with ``index.json``).
        dest: The ``paper_figs/`` directory.
        quick: Whether the report came from ``reproduce --quick`` (said in the index).

    Returns:
        The path of the index ``README.md``.
    """
    report_dir, dest = Path(report_dir), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    index = json.loads((report_dir / "index.json").read_text(encoding="utf-8"))
    captions = {
        item["file"]: item["caption"]
        for item in index["items"]
        if item["kind"] in ("figure", "animation")
    }
    lines = [
        "# paper_figs: the paper's figures, regenerated from run data",
        "",
        "Regenerate every file here with one command, from the repository root:",
        "",
        "```bash",
        REGENERATE_COMMAND,
        "```",
        "",
        "It runs every experiment, the complexity study, the sweeps (seeds, PSO size, "
        "weights, start branch) and the report (`runs/reproduce/report/report.md`), then "
        "copies the files below."
        + (" These files come from `--quick` runs (short trajectories)." if quick else ""),
        "",
        "| file | paper | what was measured |",
        "|---|---|---|",
    ]
    missing = []
    for name, (source, paper, what) in PAPER_FIGS_FILES.items():
        path = report_dir / source
        if not path.is_file():
            missing.append(
                f"- `{name}` ({what}): not produced by this run "
                "(see the skipped figures of the report)"
            )
            continue
        shutil.copyfile(path, dest / name)
        lines.append(f"| `{name}` | {paper} | {captions.get(source, what)} |")
    timings = report_dir.parent / "reproduce.json"
    if timings.is_file():  # the stage times, machine and date: the docs' number blocks
        shutil.copyfile(timings, dest / "reproduce.json")
        lines.append(
            "| `reproduce.json` | - | the wall time of every stage, the machine and the date "
            "(read by `scripts/docs_numbers.py`) |"
        )
    cases = report_dir.parent / "cases.csv"
    if cases.is_file():  # the per-case numbers the docs quote (ssrms_compare.report.case_table)
        shutil.copyfile(cases, dest / "cases.csv")
        lines.append(
            "| `cases.csv` | - | every case's summary rows and method wall times (read by "
            "`scripts/docs_numbers.py`) |"
        )
    if missing:
        lines += ["", "Not produced:", "", *missing]
    readme = dest / "README.md"
    readme.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return readme
