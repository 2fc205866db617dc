"""The complexity study: the paper's Section V-C-2, measured instead of asserted.

Two measurements, both of the method's own work only (``StepResult.solve_time_s``), as the
median over many tracking steps after untimed warm-up steps:

* **Swarm size.** IK-HAN's step time on the SSRMS arm for every (particles, iterations) of a
  grid from 5x5 to 60x60. Eq. (59) says the work is
  ``N_H1 n_H + N_H2 n_H log(n_H) + N_Hd N_Hg n_AA``: a constant plus a term linear in
  iterations x particles.
* **Degrees of freedom.** ``jpi``, ``qp`` and ``dls`` on synthetic serial chains of 7 to 50
  revolute joints built in Pinocchio (:func:`synthetic_chain`). The paper claims o(n^3) for
  IK-JPI (eq. 61) and o(n^2) for IK-CLO (eq. 60).

Beside the times the flop counts of eqs. (59)-(61) are evaluated, log-log slopes are fitted
(:func:`fit_loglog`) and one sentence per method says whether the measurement agrees with the
paper's claim (:func:`agreement_sentences`).

Methods that are not registered (or cannot run on a chain) are skipped with a note recorded in
the results, so the study picks up ``ik-han``, ``jpi`` and ``qp`` as soon as they exist.

Interpretations of the paper (also in ``docs/report.md``):

* Eq. (59) leaves N_H1 (firing rules) and N_H2 (trigonometric evaluations) open and does not
  say which logarithm; we evaluate it with N_H1 = N_H2 = 1 and the natural log. Only its growth
  with N_Hd N_Hg matters, and with n_H = 3 fixed the other two terms are constants.
* Eqs. (60)-(61) are evaluated with N_c = N_J = 1 (one optimisation / correction per step) and
  m = 6. Over n = 7..50 the local log-log slope of eq. (61) is below its asymptotic 3, because
  the 3 m n^2 term dominates n^3 until n > 18; agreement is judged against the formula's slope
  over the same range of n, not against the asymptotic exponent alone.
* The results directory of the study is not a run directory: its ``manifest.json`` has
  ``"mode": "complexity"``, and ``swarm.csv`` / ``dof.csv`` hold one row per measured point.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ssrms_compare.errors import InvalidInputError, SsrmsCompareError
from ssrms_compare.experiment.machine import git_commit, machine_info, package_versions
from ssrms_compare.model.paper import THETA_INI
from ssrms_compare.model.robot import Robot
from ssrms_compare.rundir.results import read_csv, write_csv, write_json

__all__ = [
    "ComplexityResults",
    "ComplexitySettings",
    "LoglogFit",
    "agreement_sentences",
    "fit_loglog",
    "flops_eq59",
    "flops_eq60",
    "flops_eq61",
    "load_complexity",
    "machine_info",
    "package_versions",
    "run_complexity_study",
    "synthetic_chain",
]

#: Workspace dimension m of eq. (61).
WORKSPACE_DIM = 6
#: How far a measured slope may be from the formula's slope over the same range and still
#: "agree" [-].
SLOPE_TOLERANCE = 0.3
#: The joint path of the swarm study (theta_ini of the paper: not singular).
_SWARM_Q_CENTER = np.array(THETA_INI)
_SWARM_Q_AMPLITUDE = np.array([0.05, -0.04, 0.05, 0.06, -0.04, 0.05, 0.03])
_PERIOD_STEPS = 200


# ---------------------------------------------------------------------- the paper's formulas
def flops_eq59(
    particles, iterations, n_h: int = 3, n_aa: int = 1, n_h1: float = 1.0, n_h2: float = 1.0
):
    """Eq. (59): ``N_H1 n_H + N_H2 n_H log(n_H) + N_Hd N_Hg n_AA`` [flop].

    ``N_Hd`` is the iteration count and ``N_Hg`` the swarm size; N_H1 = N_H2 = 1 and the
    natural log by default (the paper gives neither).
    """
    particles = np.asarray(particles, dtype=float)
    iterations = np.asarray(iterations, dtype=float)
    return n_h1 * n_h + n_h2 * n_h * math.log(n_h) + iterations * particles * n_aa


def flops_eq60(n, n_c: float = 1.0):
    """Eq. (60), IK-CLO: ``N_c (n + 2 n^2)`` [flop]."""
    n = np.asarray(n, dtype=float)
    return n_c * (n + 2.0 * n**2)


def flops_eq61(n, m: int = WORKSPACE_DIM, n_j: float = 1.0):
    """Eq. (61), IK-JPI: ``N_J (3 m n^2 + n^3 + 1.5 m^2 n - 0.5 m n)`` [flop]."""
    n = np.asarray(n, dtype=float)
    return n_j * (3.0 * m * n**2 + n**3 + 1.5 * m**2 * n - 0.5 * m * n)


@dataclass(frozen=True)
class LoglogFit:
    """A least-squares line through (log x, log y).

    Attributes:
        slope: The exponent k of ``y ~ x^k`` [-].
        intercept: ``log y`` at ``x = 1``.
        slope_upper: The slope over the points with ``x >= median(x)`` (the asymptotic end).
        n_points: Number of points of the fit.
    """

    slope: float
    intercept: float
    slope_upper: float
    n_points: int


def fit_loglog(x: Sequence[float], y: Sequence[float]) -> LoglogFit:
    """Fit ``log y = slope log x + intercept``, over all points and over the upper half.

    Raises:
        InvalidInputError: fewer than two distinct positive x values.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    x, y = x[ok], y[ok]
    if len(np.unique(x)) < 2:
        raise InvalidInputError(f"a log-log fit needs two distinct x > 0, got {x.tolist()}")
    slope, intercept = np.polyfit(np.log(x), np.log(y), 1)
    upper = x >= np.median(x)
    slope_upper = (
        float(np.polyfit(np.log(x[upper]), np.log(y[upper]), 1)[0])
        if len(np.unique(x[upper])) >= 2
        else float(slope)
    )
    return LoglogFit(float(slope), float(intercept), slope_upper, len(x))


# ---------------------------------------------------------------------- synthetic chains
def synthetic_chain(n_joints: int, reach_m: float = 3.5) -> Robot:
    """A serial chain of ``n_joints`` revolute joints, as a :class:`Robot`.

    The axes cycle z, y, x (no two neighbours parallel), each link is ``reach_m / n_joints``
    long along the local z axis with a small lateral offset, limits are +-270 deg and 1 rad/s,
    and a ``tool`` frame sits one link beyond the last joint. The collision model is empty.

    Raises:
        InvalidInputError: ``n_joints < 2``.
    """
    if n_joints < 2:
        raise InvalidInputError(f"a synthetic chain needs >= 2 joints, got {n_joints}")
    model = pin.Model()
    model.name = f"chain{n_joints}"
    link_m = reach_m / n_joints
    axes = (pin.JointModelRZ, pin.JointModelRY, pin.JointModelRX)
    limit = math.radians(270.0)
    parent, previous_frame = 0, 0
    for i in range(n_joints):
        offset = np.array([0.1 * link_m * (i % 2), 0.0, link_m if i else 0.1])
        joint_id = model.addJoint(
            parent,
            axes[i % 3](),
            pin.SE3(np.eye(3), offset),
            f"joint{i + 1}",
            np.array([100.0]),
            np.array([1.0]),
            np.array([-limit]),
            np.array([limit]),
        )
        model.appendBodyToJoint(
            joint_id, pin.Inertia.FromCylinder(1.0, 0.05, link_m), pin.SE3.Identity()
        )
        previous_frame = model.addBodyFrame(
            f"link{i + 1}", joint_id, pin.SE3.Identity(), previous_frame
        )
        parent = joint_id
    model.addFrame(
        pin.Frame(
            "tool",
            parent,
            previous_frame,
            pin.SE3(np.eye(3), np.array([0.0, 0.0, link_m])),
            pin.FrameType.OP_FRAME,
        )
    )
    return Robot(model, pin.GeometryModel(), "tool", model.name)


# ---------------------------------------------------------------------- the study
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
    """

    swarm_method: str = "ik-han"
    particles: tuple[int, ...] = (5, 10, 20, 40, 60)
    iterations: tuple[int, ...] = (5, 10, 20, 40, 60)
    dof_methods: tuple[str, ...] = ("jpi", "qp", "dls")
    dofs: tuple[int, ...] = (7, 10, 14, 20, 28, 40, 50)
    timed_steps: int = 100
    warmup_steps: int = 10
    max_seconds_per_point: float = 0.6
    min_timed_steps: int = 8
    repeats: int = 3
    dt_s: float = 0.1
    seed: int = 0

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
            dofs=(7, 14, 28, 50),
            timed_steps=15,
            warmup_steps=3,
            max_seconds_per_point=0.25,
            min_timed_steps=5,
            repeats=1,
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
    times, iterations, found, errors = [], [], [], []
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
    """Measure, then write ``manifest.json``, ``swarm.csv`` and ``dof.csv`` in ``out_dir``.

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
    out.mkdir(parents=True, exist_ok=True)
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
    chains = {n: synthetic_chain(int(n)) for n in settings.dofs}
    for name in settings.dof_methods:
        for n, chain in chains.items():
            method = _build(name, chain, notes)
            if method is None:
                break
            targets, q0 = _chain_targets(chain, settings.seed)
            try:
                timing = _time_steps(method, chain, targets, q0, settings)
            except SsrmsCompareError as exc:
                notes.append(f"{name}: failed on the {n}-joint chain ({exc}), skipped")
                break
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

    _write_rows(out / "swarm.csv", _SWARM_COLUMNS, swarm_rows)
    _write_rows(out / "dof.csv", _DOF_COLUMNS, dof_rows)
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
    return out


_TIMING_COLUMNS = (
    "n_steps",
    "step_time_median_s",
    "step_time_p25_s",
    "step_time_p75_s",
    "iterations_median",
    "found_rate",
    "pos_err_median_m",
)
_SWARM_COLUMNS = ("method", "particles", "iterations", "flops_eq59", *_TIMING_COLUMNS)
_DOF_COLUMNS = ("method", "dof", "flops_eq60", "flops_eq61", *_TIMING_COLUMNS)


def _unique(items: Sequence[str]) -> list[str]:
    return list(dict.fromkeys(items))


def _write_rows(path: Path, columns: Sequence[str], rows: Sequence[dict]) -> None:
    write_csv(path, columns, ([row[column] for column in columns] for row in rows))


# ---------------------------------------------------------------------- reading back
@dataclass(frozen=True)
class ComplexityResults:
    """A complexity results directory, read back.

    Attributes:
        path: The directory.
        manifest: Its ``manifest.json``.
        swarm: Rows of ``swarm.csv`` (numbers as floats, ``method`` as text).
        dof: Rows of ``dof.csv``.
    """

    path: Path
    manifest: dict
    swarm: tuple[dict, ...] = field(default=())
    dof: tuple[dict, ...] = field(default=())

    @property
    def notes(self) -> list[str]:
        """The notes of the study (skipped methods)."""
        return list(self.manifest.get("notes", []))

    def dof_methods(self) -> list[str]:
        """Methods of the DOF study, in measurement order."""
        return _unique([r["method"] for r in self.dof])

    def dof_series(self, method: str) -> tuple[np.ndarray, np.ndarray]:
        """(n, median step time [s]) of one method."""
        rows = [r for r in self.dof if r["method"] == method]
        return (
            np.array([r["dof"] for r in rows]),
            np.array([r["step_time_median_s"] for r in rows]),
        )

    def swarm_fit(self) -> LoglogFit | None:
        """Fit of IK-HAN's median step time against particles x iterations."""
        if len(self.swarm) < 2:
            return None
        work = [r["particles"] * r["iterations"] for r in self.swarm]
        try:
            return fit_loglog(work, [r["step_time_median_s"] for r in self.swarm])
        except InvalidInputError:
            return None

    def dof_fit(self, method: str) -> LoglogFit | None:
        """Fit of one method's median step time against n."""
        n, t = self.dof_series(method)
        try:
            return fit_loglog(n, t)
        except InvalidInputError:
            return None


def load_complexity(path: str | Path) -> ComplexityResults:
    """Read a directory written by :func:`run_complexity_study`.

    Raises:
        InvalidInputError: no ``manifest.json`` with ``"mode": "complexity"``.
    """
    path = Path(path)
    manifest_path = path / "manifest.json"
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise InvalidInputError(f"{manifest_path}: not a readable manifest ({exc})") from exc
    if manifest.get("mode") != "complexity":
        raise InvalidInputError(
            f"{manifest_path}: mode is {manifest.get('mode')!r}, not 'complexity'"
        )

    def read(name: str) -> tuple[dict, ...]:
        file = path / name
        if not file.is_file():
            return ()
        return tuple(
            {k: (v if k == "method" else (float(v) if v else math.nan)) for k, v in row.items()}
            for row in read_csv(file)
        )

    return ComplexityResults(path, manifest, read("swarm.csv"), read("dof.csv"))


# ---------------------------------------------------------------------- the verdicts
def _verdict(measured: float, predicted: float) -> str:
    if abs(measured - predicted) <= SLOPE_TOLERANCE:
        return "agrees with"
    return "grows more slowly than" if measured < predicted else "grows faster than"


def agreement_sentences(results: ComplexityResults) -> dict[str, str]:
    """One sentence per measured method on the paper's O() claim.

    A measurement agrees when its log-log slope over the upper half of the measured range is
    within :data:`SLOPE_TOLERANCE` of the slope of the paper's formula over the same points.
    """
    sentences: dict[str, str] = {}
    fit = results.swarm_fit()
    if fit is not None:
        work = np.array([r["particles"] * r["iterations"] for r in results.swarm])
        flops = np.array([r["flops_eq59"] for r in results.swarm])
        predicted = fit_loglog(work, flops)
        name = results.swarm[0]["method"]
        verdict = _verdict(fit.slope_upper, predicted.slope_upper)
        sentences[name] = (
            f"{name}: eq. (59) grows as (particles x iterations)^{predicted.slope_upper:.2f} "
            f"over the larger half of the grid; the measured step time grows as "
            f"^{fit.slope_upper:.2f} there (^{fit.slope:.2f} over the whole grid "
            f"{int(work.min())}..{int(work.max())}), so the measurement {verdict} the paper's "
            f"claim that the optimisation work is linear in the swarm work "
            f"(o(n_H) in Table 2: independent of the arm's DOF, which IK-HAN cannot vary)."
        )
    claims = {
        "jpi": ("IK-JPI", "o(n^3)", "61", flops_eq61),
        "ik-clo": ("IK-CLO", "o(n^2)", "60", flops_eq60),
    }
    for method in results.dof_methods():
        fit = results.dof_fit(method)
        if fit is None:
            continue
        n, _ = results.dof_series(method)
        span = f"n = {int(n.min())}..{int(n.max())}"
        measured = (
            f"the measured step time grows as n^{fit.slope_upper:.2f} over the upper "
            f"half of {span} (n^{fit.slope:.2f} over all of it)"
        )
        if method in claims:
            label, claim, eq, formula = claims[method]
            predicted = fit_loglog(n, formula(n))
            verdict = _verdict(fit.slope_upper, predicted.slope_upper)
            sentences[method] = (
                f"{method}: the paper claims {claim} for {label} (eq. {eq}, whose slope is "
                f"{predicted.slope_upper:.2f} over the same points); {measured}, so the "
                f"measurement {verdict} the claim."
            )
        else:
            p61 = fit_loglog(n, flops_eq61(n)).slope_upper
            p60 = fit_loglog(n, flops_eq60(n)).slope_upper
            sentences[method] = (
                f"{method}: the paper makes no O() claim for it; {measured} "
                f"(for reference, eq. (61) of IK-JPI has slope {p61:.2f} and eq. (60) of "
                f"IK-CLO {p60:.2f} over the same points)."
            )
    return sentences
