"""The complexity study's results directory, read back, and the verdicts on the paper's claims.

:func:`load_complexity` reads what :func:`~ssrms_compare.study.complexity.run_complexity_study`
wrote, with the run-directory file readers (:mod:`ssrms_compare.rundir.read`).
:func:`agreement_sentences` says, per method, whether the measured log-log slope agrees with
the paper's O() claim: a measurement agrees when its slope over the upper half of the measured
range is within :data:`SLOPE_TOLERANCE` of the slope of the paper's formula over the same
points. A slope whose distance from the formula's is within :data:`NOISE_STANDARD_ERRORS` of its
own standard error of that tolerance is undecided (:func:`slope_undecided`): the timing noise
of one run would decide the verdict.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.rundir.read import read_csv, read_json
from ssrms_compare.study.formulas import (
    LoglogFit,
    OverheadFit,
    fit_loglog,
    fit_overhead,
    flops_eq60,
    flops_eq61,
)

__all__ = [
    "NOISE_STANDARD_ERRORS",
    "SLOPE_TOLERANCE",
    "ComplexityResults",
    "agreement_sentences",
    "load_complexity",
    "slope_undecided",
    "swarm_exponent",
]

#: How far a measured slope may be from the formula's slope over the same range and still
#: "agree" [-].
SLOPE_TOLERANCE = 0.3
#: A slope this many of its standard errors (or fewer) from the edge of the tolerance is
#: undecided [-].
NOISE_STANDARD_ERRORS = 2.0


def slope_undecided(fit: LoglogFit, predicted_slope: float) -> bool:
    """Whether the verdict on ``fit``'s upper slope against ``predicted_slope`` is within noise.

    True when ``| |k - k_formula| - SLOPE_TOLERANCE | < NOISE_STANDARD_ERRORS * se(k)``: the
    slope's own scatter could put it on either side of the tolerance. A fit without a
    standard error (fewer than 3 upper points) is never undecided.
    """
    se = fit.slope_upper_se
    if not math.isfinite(se):
        return False
    gap = abs(fit.slope_upper - predicted_slope)
    return abs(gap - SLOPE_TOLERANCE) < NOISE_STANDARD_ERRORS * se


@dataclass(frozen=True)
class ComplexityResults:
    """A complexity results directory, read back.

    Attributes:
        path: The directory.
        manifest: Its ``manifest.json``.
        swarm: Rows of ``swarm.csv`` (numbers as floats, ``method`` as text).
        dof: Rows of ``dof.csv``.
        split: Rows of ``split.csv`` (the step split; ``variant`` as text).
        han_counts: Rows of ``han_counts.csv`` (IK-HAN's operations per swarm point), or
            ``None`` when the directory has no such file (a study written before the counts
            were part of it: the report says they are missing).
    """

    path: Path
    manifest: dict
    swarm: tuple[dict, ...] = field(default=())
    dof: tuple[dict, ...] = field(default=())
    split: tuple[dict, ...] = field(default=())
    han_counts: tuple[dict, ...] | None = None

    @property
    def notes(self) -> list[str]:
        """The notes of the study (skipped methods)."""
        return list(self.manifest.get("notes", []))

    def dof_methods(self) -> list[str]:
        """Methods of the DOF study, in measurement order."""
        return list(dict.fromkeys(r["method"] for r in self.dof))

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

    def swarm_overhead_fit(self) -> OverheadFit | None:
        """Fit ``t = a + b (particles x iterations)^k`` of IK-HAN's median step time."""
        if len(self.swarm) < 3:
            return None
        work = [r["particles"] * r["iterations"] for r in self.swarm]
        try:
            return fit_overhead(work, [r["step_time_median_s"] for r in self.swarm])
        except InvalidInputError:
            return None

    def dof_overhead_fit(self, method: str) -> OverheadFit | None:
        """Fit ``t = a + b n^k`` of one method's median step time (where the overhead ends)."""
        n, t = self.dof_series(method)
        try:
            return fit_overhead(n, t)
        except InvalidInputError:
            return None

    def han_count(self, particles: float, iterations: float) -> dict | None:
        """The ``han_counts.csv`` row of one swarm point (``None``: not counted)."""
        return next(
            (
                r
                for r in self.han_counts or ()
                if r["particles"] == particles and r["iterations"] == iterations
            ),
            None,
        )

    def split_row(self, method: str, variant: str = "compiled") -> dict | None:
        """The step-split row of ``method`` in ``variant`` (``numpy``, ``compiled``)."""
        return next(
            (r for r in self.split if r["method"] == method and r["variant"] == variant), None
        )

    def dof_fit(self, method: str) -> LoglogFit | None:
        """Fit of one method's median step time against n."""
        n, t = self.dof_series(method)
        try:
            return fit_loglog(n, t)
        except InvalidInputError:
            return None


def load_complexity(path: str | Path) -> ComplexityResults:
    """Read a directory written by :func:`~ssrms_compare.study.complexity.run_complexity_study`.

    Raises:
        InvalidInputError: no readable ``manifest.json`` with ``"mode": "complexity"``.
    """
    path = Path(path)
    manifest_path = path / "manifest.json"
    manifest = read_json(manifest_path)
    if manifest.get("mode") != "complexity":
        raise InvalidInputError(
            f"{manifest_path}: mode is {manifest.get('mode')!r}, not 'complexity'"
        )

    def read(name: str) -> tuple[dict, ...]:
        file = path / name
        if not file.is_file():
            return ()
        return tuple(
            {
                k: (v if k in ("method", "variant") else (float(v) if v else math.nan))
                for k, v in row.items()
            }
            for row in read_csv(file)
        )

    counts = read("han_counts.csv") if (path / "han_counts.csv").is_file() else None
    return ComplexityResults(
        path, manifest, read("swarm.csv"), read("dof.csv"), read("split.csv"), counts
    )


# ---------------------------------------------------------------------- the verdicts
def swarm_exponent(results: ComplexityResults) -> OverheadFit | None:
    """The fit IK-HAN's linearity verdict is taken on, when the overhead can be told apart.

    IK-HAN's step is a fixed per-step part (the target's circle, the result's checks) plus
    the swarm's evaluations; the fixed part flattens the log-log slope, and moves with the
    machine's speed. When ``t = a + b work^k`` puts the crossover (where the swarm's part
    overtakes the overhead) inside the measured grid, the verdict is on ``k``; otherwise
    (``None``: no overhead that dominates any point, or one that dominates all of them) on the
    upper-half slope, with its noise band (:func:`slope_undecided`).
    """
    overhead = results.swarm_overhead_fit()
    if overhead is None:
        return None
    work = [r["particles"] * r["iterations"] for r in results.swarm]
    return overhead if min(work) <= overhead.crossover <= max(work) else None


def _exponent_verdict(measured: float, predicted: float) -> str:
    if abs(measured - predicted) <= SLOPE_TOLERANCE:
        return "agrees with"
    return "grows more slowly than" if measured < predicted else "grows faster than"


def _verdict(fit: LoglogFit, predicted: float) -> str:
    measured = fit.slope_upper
    if slope_undecided(fit, predicted):
        return (
            f"cannot decide (its slope's standard error, {fit.slope_upper_se:.2f}, puts it "
            f"within {NOISE_STANDARD_ERRORS:g} standard errors of the {SLOPE_TOLERANCE:g} "
            "tolerance) on"
        )
    return _exponent_verdict(measured, predicted)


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
        measured = (
            f"the measured step time grows as ^{fit.slope_upper:.2f} there (^{fit.slope:.2f} "
            f"over the whole grid {int(work.min())}..{int(work.max())})"
        )
        overhead = swarm_exponent(results)
        if overhead is not None:
            verdict = _exponent_verdict(overhead.k, predicted.slope_upper)
            measured += (
                f"; a fit t = a + b (particles x iterations)^k gives a = {1e6 * overhead.a:.3g} "
                f"us of per-step overhead, overtaken by the swarm's part at "
                f"{overhead.crossover:.0f}, and k = {overhead.k:.2f}, on which the verdict is "
                "taken"
            )
        else:
            verdict = _verdict(fit, predicted.slope_upper)
        sentences[name] = (
            f"{name}: eq. (59) grows as (particles x iterations)^{predicted.slope_upper:.2f} "
            f"over the larger half of the grid; {measured}, so the measurement {verdict} the "
            f"paper's claim that the optimisation work is linear in the swarm work "
            f"(o(n_H) in Table 2: independent of the arm's DOF, which IK-HAN cannot vary)."
        )
    claims: dict[str, tuple[str, str, str, Callable[..., np.ndarray]]] = {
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
        overhead = results.dof_overhead_fit(method)
        if overhead is not None:
            if overhead.a == 0.0:
                measured += (
                    f"; a fit t = a + b n^k resolves no constant overhead (k = {overhead.k:.2f})"
                )
            elif overhead.crossover <= float(n.max()):
                measured += (
                    f"; a fit t = a + b n^k gives a = {1e6 * overhead.a:.3g} us of per-step "
                    f"overhead and k = {overhead.k:.2f}, the n-dependent part overtaking the "
                    f"overhead at n = {overhead.crossover:.0f}"
                )
            else:
                measured += (
                    f"; a fit t = a + b n^k (k = {overhead.k:.2f}) leaves the overhead "
                    f"a = {1e6 * overhead.a:.3g} us dominant over all of {span}, so the "
                    "study does not reach the asymptotic regime of this method"
                )
        if method in claims:
            label, claim, eq, formula = claims[method]
            predicted = fit_loglog(n, formula(n))
            verdict = _verdict(fit, predicted.slope_upper)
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
