"""The complexity study: the paper's Section V-C-2, measured instead of asserted.

IK-HAN's step time over a grid of swarm sizes (eq. 59); ``jpi``, ``ik-clo``, ``qp``, ``dls``
over synthetic chains of 7 to 400 joints (eqs. 60-61), far enough for per-call overhead to end;
each method's SSRMS step split into kinematics, collision, linear algebra, search and the rest
(:mod:`~ssrms_compare.study.split`). Times are medians of the method's own time; flop counts are
:mod:`~ssrms_compare.study.formulas`, fits :mod:`~ssrms_compare.study.results`; IK-HAN's
operations per step are counted on its code path for every swarm size
(:func:`~ssrms_compare.study.opcount.han_swarm_ops`, after the timings). Output: ``swarm.csv``,
``dof.csv``, ``split.csv``, ``han_counts.csv`` (docs/report.md, docs/results_format.md).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError, SsrmsCompareError
from ssrms_compare.experiment.machine import git_commit, machine_info, package_versions
from ssrms_compare.model.paper import THETA_INI
from ssrms_compare.model.robot import Robot
from ssrms_compare.rundir.atomic import write_csv, write_json
from ssrms_compare.rundir.staging import COMPLEXITY_LAYOUT, foreign_entries, snapshot, staged
from ssrms_compare.study.chains import synthetic_chain
from ssrms_compare.study.formulas import flops_eq59, flops_eq60, flops_eq61
from ssrms_compare.study.split import SPLIT_COLUMNS, measure_split

__all__ = [
    "DOF_COLUMNS",
    "HAN_COUNT_COLUMNS",
    "SWARM_COLUMNS",
    "ComplexitySettings",
    "PointTiming",
    "run_complexity_study",
]

#: The joint path of the swarm study (theta_ini of the paper: not singular).
_SWARM_Q_CENTER = np.array(THETA_INI)
_SWARM_Q_AMPLITUDE = np.array([0.05, -0.04, 0.05, 0.06, -0.04, 0.05, 0.03])
_PERIOD_STEPS = 200


@dataclass(frozen=True)
class ComplexitySettings:
    """What the study measures.

    Attributes:
        swarm_method: The PSO method of the swarm study.
        particles: Swarm sizes of the grid.
        iterations: Iteration counts of the grid.
        dof_methods: Methods of the DOF study.
        dofs: Numbers of joints of the synthetic chains.
        timed_steps: Timed steps per point (at most).
        warmup_steps: Untimed steps per point before the timed ones.
        max_seconds_per_point: Fewer timed steps (but at least ``min_timed_steps``) when the
            first step says the point would take longer than this [s].
        min_timed_steps: The least number of timed steps of a point.
        repeats: Times each point is measured (reset, warm-up, timed steps); the repeat with
            the smallest median is kept, so a burst of load on the machine during one repeat
            does not become a point of the fit (a 100-step median was seen 2x off that way).
        dt_s: Time step of the tracking [s].
        seed: Seed of the chains' start configurations and of the PSO.
        split_steps: Timed steps of the step split (0: no split).
    """

    swarm_method: str = "ik-han"
    particles: tuple[int, ...] = (5, 10, 20, 40, 60)
    iterations: tuple[int, ...] = (5, 10, 20, 40, 60)
    dof_methods: tuple[str, ...] = ("jpi", "ik-clo", "qp", "dls")
    dofs: tuple[int, ...] = (7, 14, 28, 50, 100, 200, 400)
    timed_steps: int = 100
    warmup_steps: int = 10
    max_seconds_per_point: float = 0.6
    min_timed_steps: int = 8
    repeats: int = 3
    dt_s: float = 0.1
    seed: int = 0
    split_steps: int = 150

    def __post_init__(self) -> None:
        for name in ("particles", "iterations", "dofs"):
            values = getattr(self, name)
            if not values or any(int(v) != v or v < 1 for v in values):
                raise InvalidInputError(
                    f"complexity settings: {name} must be positive integers, got {values!r}"
                )
        if self.repeats < 1:
            raise InvalidInputError(
                f"complexity settings: repeats must be >= 1, got {self.repeats}"
            )
        if self.timed_steps < 1 or self.min_timed_steps < 1 or self.warmup_steps < 0:
            raise InvalidInputError(
                "complexity settings: step counts must be >= 1 "
                f"(warm-up >= 0), got {self.timed_steps}, "
                f"{self.min_timed_steps}, {self.warmup_steps}"
            )

    @classmethod
    def quick(cls) -> ComplexitySettings:
        """A small grid for ``reproduce --quick`` and the tests (a few seconds)."""
        return cls(
            particles=(5, 15, 60),
            iterations=(5, 15, 60),
            dofs=(7, 14, 28, 50, 100, 200, 400),
            timed_steps=15,
            warmup_steps=3,
            max_seconds_per_point=0.25,
            min_timed_steps=5,
            repeats=1,
            split_steps=40,
        )


@dataclass(frozen=True)
class PointTiming:
    """Timing of one point (one method on one problem size)."""

    n_steps: int
    step_time_median_s: float
    step_time_p25_s: float
    step_time_p75_s: float
    iterations_median: float
    found_rate: float
    pos_err_median_m: float


def _time_steps(
    method,
    robot: Robot,
    targets: Callable[[int], pin.SE3],
    q0: np.ndarray,
    settings: ComplexitySettings,
) -> PointTiming:
    """:func:`_time_once` ``settings.repeats`` times; the timing with the smallest median."""
    timings = [_time_once(method, robot, targets, q0, settings) for _ in range(settings.repeats)]
    return min(timings, key=lambda timing: timing.step_time_median_s)


def _time_once(
    method,
    robot: Robot,
    targets: Callable[[int], pin.SE3],
    q0: np.ndarray,
    settings: ComplexitySettings,
) -> PointTiming:
    """Reset at ``q0``, step untimed ``warmup_steps``, then time up to ``timed_steps``."""
    method.reset(q0)
    k = 0
    for _ in range(settings.warmup_steps):
        method.step(targets(k), settings.dt_s)
        k += 1
    times: list[float] = []
    iterations: list[int] = []
    found: list[bool] = []
    errors: list[float] = []
    budget = settings.timed_steps
    while len(times) < budget:
        target = targets(k)
        result = method.step(target, settings.dt_s)
        k += 1
        times.append(result.solve_time_s)
        iterations.append(result.iterations)
        found.append(result.found)
        errors.append(float(np.linalg.norm(robot.fk(result.q).translation - target.translation)))
        if len(times) == 1 and result.solve_time_s > 0:
            affordable = int(settings.max_seconds_per_point / result.solve_time_s)
            budget = max(settings.min_timed_steps, min(settings.timed_steps, affordable))
    times_arr = np.asarray(times)
    return PointTiming(
        n_steps=len(times),
        step_time_median_s=float(np.median(times_arr)),
        step_time_p25_s=float(np.percentile(times_arr, 25)),
        step_time_p75_s=float(np.percentile(times_arr, 75)),
        iterations_median=float(np.median(iterations)),
        found_rate=float(np.mean(found)),
        pos_err_median_m=float(np.median(errors)),
    )


def _build(name: str, robot: Robot, notes: list[str], **options):
    """The method, or ``None`` with a note when it is not registered or cannot run."""
    from ssrms_compare.methods import get_method_class, make_method

    try:
        cls = get_method_class(name)
    except SsrmsCompareError:
        notes.append(f"{name}: not registered in this installation, skipped")
        return None
    reason = cls.not_applicable_reason(robot)
    if reason:
        notes.append(f"{name}: not applicable to {robot.name} ({reason}), skipped")
        return None
    try:
        return make_method(name, robot, **options)
    except SsrmsCompareError as exc:
        notes.append(f"{name}: cannot be built on {robot.name} ({exc}), skipped")
        return None


def _swarm_targets(robot: Robot) -> tuple[Callable[[int], pin.SE3], np.ndarray]:
    def q_at(k: int) -> np.ndarray:
        return _SWARM_Q_CENTER + _SWARM_Q_AMPLITUDE * math.sin(2 * math.pi * k / _PERIOD_STEPS)

    cache: dict[int, pin.SE3] = {}

    def target(k: int) -> pin.SE3:
        if k not in cache:
            cache[k] = robot.fk(q_at(k + 1))
        return cache[k]

    return target, q_at(0)


def _chain_targets(robot: Robot, seed: int) -> tuple[Callable[[int], pin.SE3], np.ndarray]:
    rng = np.random.default_rng(seed + robot.nq)
    q0 = rng.uniform(-0.6, 0.6, robot.nq)
    start = robot.fk(q0)
    radius_m = 0.02

    def target(k: int) -> pin.SE3:
        phase = 2 * math.pi * (k + 1) / _PERIOD_STEPS
        offset = radius_m * np.array([math.cos(phase) - 1.0, math.sin(phase), 0.0])
        return pin.SE3(start.rotation, start.translation + offset)

    return target, q0


def run_complexity_study(
    out_dir: str | Path,
    settings: ComplexitySettings | None = None,
    *,
    quick: bool = False,
    progress: Callable[[str], None] | None = None,
) -> Path:
    """Measure, then write the study's manifest and CSVs in ``out_dir``.

    The files: ``manifest.json``, ``swarm.csv``, ``dof.csv``, ``split.csv``, ``han_counts.csv``.
    IK-HAN's operations (``han_counts.csv``) are counted after every timing, one row per point
    of the swarm grid that ran (none when ``swarm_method`` is not ``ik-han``: the count follows
    that kernel's code path).

    Args:
        out_dir: The results directory (created).
        settings: What to measure; default :class:`ComplexitySettings` (or its ``quick``).
        quick: Use :meth:`ComplexitySettings.quick` when ``settings`` is ``None``.
        progress: Called with one line per measured point.

    Returns:
        ``out_dir``.
    """
    from ssrms_compare.model.robot import load_ssrms

    if settings is None:
        settings = ComplexitySettings.quick() if quick else ComplexitySettings()
    out = Path(out_dir)
    before = snapshot(out)  # put in place only if out still holds this at the end
    check_complexity_dir(out)
    notes: list[str] = []
    say = progress or (lambda line: None)

    swarm_rows = []
    ssrms = load_ssrms()
    probe = _build(settings.swarm_method, ssrms, notes)
    if probe is not None:
        targets, q0 = _swarm_targets(ssrms)
        for particles in settings.particles:
            for iterations in settings.iterations:
                method = _build(
                    settings.swarm_method,
                    ssrms,
                    notes,
                    particles=int(particles),
                    iterations=int(iterations),
                    seed=settings.seed,
                )
                if method is None:
                    continue
                timing = _time_steps(method, ssrms, targets, q0, settings)
                swarm_rows.append(
                    {
                        "method": settings.swarm_method,
                        "particles": int(particles),
                        "iterations": int(iterations),
                        "flops_eq59": float(flops_eq59(particles, iterations)),
                        **asdict(timing),
                    }
                )
                say(
                    f"{settings.swarm_method} {particles}x{iterations}: "
                    f"{timing.step_time_median_s * 1e6:.1f} us"
                )

    dof_rows = []
    # One chain at a time: a long chain's pinocchio.Data holds n^3 tensors (4 GB at n = 400).
    for n in dict.fromkeys(int(v) for v in settings.dofs):
        chain = synthetic_chain(n)
        for name in settings.dof_methods:
            method = _build(name, chain, notes)
            if method is None:
                continue
            targets, q0 = _chain_targets(chain, settings.seed)
            try:
                timing = _time_steps(method, chain, targets, q0, settings)
            except SsrmsCompareError as exc:
                notes.append(f"{name}: failed on the {n}-joint chain ({exc}), skipped")
                continue
            del method
            dof_rows.append(
                {
                    "method": name,
                    "dof": int(n),
                    "flops_eq60": float(flops_eq60(n)),
                    "flops_eq61": float(flops_eq61(n)),
                    **asdict(timing),
                }
            )
            say(f"{name} n={n}: {timing.step_time_median_s * 1e6:.1f} us")
        del chain
    dof_rows.sort(key=lambda row: settings.dof_methods.index(row["method"]))

    split_rows = measure_split(steps=settings.split_steps) if settings.split_steps else []
    count_rows = _han_count_rows(settings, swarm_rows)  # after every timing: not timed
    staging = staged(
        out,
        expected=before,
        check=check_complexity_dir,
        layout=COMPLEXITY_LAYOUT,
        what="complexity results",
    )
    with staging as tmp:
        _write_results(tmp, settings, notes, swarm_rows, dof_rows, split_rows, count_rows)
    return out


def _han_count_rows(
    settings: ComplexitySettings, swarm_rows: Sequence[dict[str, Any]]
) -> list[dict[str, Any]]:
    """IK-HAN's operations of one step counted for every swarm point that was timed."""
    from ssrms_compare.study.opcount import han_swarm_ops

    if settings.swarm_method != "ik-han":
        return []
    rows = [han_swarm_ops(int(r["particles"]), int(r["iterations"])) for r in swarm_rows]
    return [{k: int(v) if k in _HAN_COUNT_INTEGERS else v for k, v in r.items()} for r in rows]


def check_complexity_dir(out: Path) -> None:
    """Raise unless ``out`` is absent, empty or a previous study holding only its own files.

    Raises:
        InvalidInputError: ``out`` is a file, another directory, or holds foreign files.
    """
    if not out.exists():
        return
    if not out.is_dir():
        raise InvalidInputError(f"complexity output {str(out)!r} exists and is not a directory")
    if not any(out.iterdir()):
        return
    try:
        mode = json.loads((out / "manifest.json").read_text(encoding="utf-8")).get("mode")
    except (OSError, ValueError, AttributeError):
        mode = None
    if mode != "complexity":
        raise InvalidInputError(
            f"complexity output {str(out)!r} is a non-empty directory that holds no previous "
            f"complexity study; choose another directory"
        )
    foreign = foreign_entries(out, COMPLEXITY_LAYOUT)
    if foreign:
        raise InvalidInputError(
            f"complexity output {str(out)!r} holds files the study did not write "
            f"({', '.join(foreign[:3])}); move them, or choose another directory"
        )


def _write_results(
    out: Path,
    settings: ComplexitySettings,
    notes: list[str],
    swarm_rows: list[dict[str, Any]],
    dof_rows: list[dict[str, Any]],
    split_rows: list[dict[str, Any]],
    count_rows: list[dict[str, Any]],
) -> None:
    """The study's CSVs and ``manifest.json`` into ``out``."""
    _write_rows(out / "swarm.csv", SWARM_COLUMNS, swarm_rows)
    _write_rows(out / "dof.csv", DOF_COLUMNS, dof_rows)
    _write_rows(out / "split.csv", SPLIT_COLUMNS, split_rows)
    _write_rows(out / "han_counts.csv", HAN_COUNT_COLUMNS, count_rows)
    manifest = {
        "format": 1,
        "experiment": "complexity",
        "mode": "complexity",
        "seed": settings.seed,
        "settings": {
            k: list(v) if isinstance(v, tuple) else v for k, v in asdict(settings).items()
        },
        "notes": _unique(notes),
        "machine": machine_info(),
        "versions": package_versions(),
        "git_commit": git_commit(),
    }
    write_json(out / "manifest.json", manifest)


_TIMING_COLUMNS = (
    "n_steps",
    "step_time_median_s",
    "step_time_p25_s",
    "step_time_p75_s",
    "iterations_median",
    "found_rate",
    "pos_err_median_m",
)
SWARM_COLUMNS = ("method", "particles", "iterations", "flops_eq59", *_TIMING_COLUMNS)
DOF_COLUMNS = ("method", "dof", "flops_eq60", "flops_eq61", *_TIMING_COLUMNS)
#: ``han_counts.csv``: :func:`~ssrms_compare.study.opcount.han_step_count`'s keys, in its order.
HAN_COUNT_COLUMNS = (
    "particles",
    "iterations",
    "evaluations",
    "evaluations_counted",
    "ops_per_evaluation",
    "closed_form_per_evaluation",
    "fitness_per_evaluation",
    "trig_per_evaluation",
    "step_ops",
    "search_ops",
    "max_joint_difference_rad",
)
#: The columns of ``han_counts.csv`` that are counts (written as integers).
_HAN_COUNT_INTEGERS = frozenset(
    {"particles", "iterations", "evaluations", "evaluations_counted", "step_ops", "search_ops"}
)


def _unique(items: Sequence[str]) -> list[str]:
    return list(dict.fromkeys(items))


def _write_rows(path: Path, columns: Sequence[str], rows: Sequence[dict]) -> None:
    write_csv(path, columns, ([row[column] for column in columns] for row in rows))
