"""The outside peers beside IK-HAN: when is IK-HAN the better choice than the Toolbox's ik_LM.

Every sentence of the section is generated from the runs' ``summary.csv`` and steps files:
per case the two methods' found rate, maximum errors, step times, largest joint jump, joint
path (the sum of the joint jumps: the smoothness of tracking) and, with obstacles, collisions
and clearance; each criterion is won by one method or tied by a fixed rule
(:data:`CRITERIA`: a tie when both values are under the criterion's floor or within its
relative margin). Then, per peer and case: found rate, the library's "successes" the toolkit's
found-rule rejected (``extra_lib_success_rejected``) and the restarts.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ssrms_compare.report.document import Document, fmt
from ssrms_compare.report.tables import Cell, Table, number_cell, parse_float
from ssrms_compare.rundir.read import RunData

__all__ = ["CHALLENGER", "CRITERIA", "PEERS", "REFERENCE", "Criterion", "peers_section"]

#: The outside peers that read the run's URDF (methods/rtb_peer.py, methods/ikpy_peer.py).
PEERS: tuple[str, ...] = ("rtb-lm", "rtb-gn", "rtb-nr", "ikpy")
#: The two methods the question is about.
REFERENCE = "ik-han"
CHALLENGER = "rtb-lm"


@dataclass(frozen=True)
class Criterion:
    """One comparison of the section.

    Attributes:
        name: What is compared (with its unit).
        value: The value of a method in a run (nan when absent).
        higher_is_better: Direction.
        style: The number format (:func:`number_cell`).
        floor: Both values at or below it (for lower-is-better) are a tie.
        margin: Values within this relative margin are a tie.
        track_only: Only for tracking runs.
        obstacles_only: Only for runs with obstacles.
    """

    name: str
    value: Callable[[RunData, str], float]
    higher_is_better: bool
    style: str
    floor: float = 0.0
    margin: float = 0.0
    track_only: bool = False
    obstacles_only: bool = False


def _summary(key: str, scale: float = 1.0) -> Callable[[RunData, str], float]:
    def value(run: RunData, method: str) -> float:
        for row in run.summary:
            if row["method"] == method:
                return parse_float(row.get(key)) * scale
        return math.nan

    return value


def _found(run: RunData, method: str) -> float:
    key = "success_rate" if run.mode == "solve" else "found_rate"
    return _summary(key)(run, method)


def _joint_path(run: RunData, method: str) -> float:
    jumps = run.steps.get(method, {}).get("joint_jump_rad")
    return float(np.nansum(jumps)) if jumps is not None and jumps.size else math.nan


#: The criteria, in the order the section shows them. The error floors are the solve
#: tolerances 1e-6 m and 1e-6 rad (errors below them are "both within tolerance"); times and
#: joint motion within 10 % are a tie (one run on one machine).
CRITERIA: tuple[Criterion, ...] = (
    Criterion("found rate", _found, True, "pct"),
    Criterion("max position error [mm]", _summary("pos_err_max_mm"), False, "sig3", floor=1e-3),
    Criterion(
        "max orientation error [deg]",
        _summary("rot_err_max_deg"),
        False,
        "sig3",
        floor=math.degrees(1e-6),
    ),
    Criterion("median time [us]", _summary("step_time_median_us"), False, "f1", margin=0.1),
    Criterion("p95 time [us]", _summary("step_time_p95_us"), False, "f1", margin=0.1),
    Criterion(
        "max joint jump [rad]",
        _summary("max_joint_jump_rad"),
        False,
        "sig3",
        floor=1e-3,
        margin=0.1,
        track_only=True,
    ),
    Criterion(
        "joint path [rad]", _joint_path, False, "sig3", floor=1e-3, margin=0.1, track_only=True
    ),
    Criterion("steps in collision", _summary("collisions"), False, "int", obstacles_only=True),
    Criterion(
        "min. clearance [mm]",
        _summary("min_clearance_m", 1e3),
        True,
        "f1",
        margin=0.02,
        obstacles_only=True,
    ),
)


def winner(criterion: Criterion, ours: float, theirs: float) -> str:
    """``REFERENCE``, ``CHALLENGER`` or ``"tie"`` by the criterion's rule (``""``: no data)."""
    if not (math.isfinite(ours) and math.isfinite(theirs)):
        return ""
    if not criterion.higher_is_better and max(ours, theirs) <= criterion.floor:
        return "tie"
    scale = max(abs(ours), abs(theirs))
    if abs(ours - theirs) <= criterion.margin * scale or ours == theirs:
        return "tie"
    better_ours = ours > theirs if criterion.higher_is_better else ours < theirs
    return REFERENCE if better_ours else CHALLENGER


def _applies(criterion: Criterion, run: RunData) -> bool:
    if criterion.track_only and run.mode != "track":
        return False
    return not (criterion.obstacles_only and not run.manifest.get("obstacles"))


def _rejected(run: RunData, method: str) -> tuple[int, int, int]:
    """(library successes rejected, restarts, steps) of a peer in a run."""
    steps = run.steps.get(method, {})
    rejected = steps.get("extra_lib_success_rejected")
    restarts = steps.get("extra_restarts")
    n = len(steps.get("found", ()))
    total = int(np.nansum(rejected)) if rejected is not None else 0
    return total, int(np.nansum(restarts)) if restarts is not None else 0, n


def _join(items: Sequence[str]) -> str:
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


def peers_section(w: Document, runs: Sequence[RunData], labels: Sequence[str]) -> None:
    """The section (nothing when no run has a peer)."""
    with_peers = [
        (run, label)
        for run, label in zip(runs, labels, strict=True)
        if any(p in run.methods for p in PEERS)
    ]
    if not with_peers:
        return
    w.add(f"## Outside peers: when is IK-HAN the better choice than `{CHALLENGER}`?", "")
    w.add(
        "The Robotics Toolbox's C++ solvers (`rtb-lm`, `rtb-gn`, `rtb-nr`) and ikpy (`ikpy`) "
        "run on the same URDF, waypoints and poses as every method; their answers are judged "
        "by the toolkit's FK, joint limits and 1e-6 m / 1e-6 rad tolerances, whatever the "
        "library reports. They know nothing of obstacles (no collision term). Every sentence "
        "below is generated from the runs.",
        "",
    )
    _comparison(w, with_peers)
    _peer_table(w, with_peers)


def _comparison(w: Document, runs: Sequence[tuple[RunData, str]]) -> None:
    both = [(r, label) for r, label in runs if {REFERENCE, CHALLENGER} <= set(r.methods)]
    only = [
        (r, label) for r, label in runs if CHALLENGER in r.methods and REFERENCE not in r.methods
    ]
    rows = []
    verdicts: dict[str, list[tuple[str, str, float, float]]] = {}
    for run, label in both:
        for criterion in CRITERIA:
            if not _applies(criterion, run):
                continue
            ours, theirs = criterion.value(run, REFERENCE), criterion.value(run, CHALLENGER)
            won = winner(criterion, ours, theirs)
            if not won:
                continue
            verdicts.setdefault(criterion.name, []).append((label, won, ours, theirs))
            ratio = theirs / ours if ours not in (0.0,) and math.isfinite(ours) else math.nan
            rows.append(
                (
                    Cell(label),
                    Cell(criterion.name),
                    number_cell(ours, criterion.style),
                    number_cell(theirs, criterion.style),
                    number_cell(ratio, "sig3"),
                    Cell(won),
                )
            )
    if rows:
        w.table(
            Table(
                name="peers_ik_han_vs_rtb_lm",
                title=f"{REFERENCE} against {CHALLENGER}, case by case",
                header=(
                    "case",
                    "criterion",
                    REFERENCE,
                    CHALLENGER,
                    f"ratio {CHALLENGER} / {REFERENCE}",
                    "better",
                ),
                rows=tuple(rows),
                notes=(
                    "Tie rule: errors both below 1e-6 m (1e-3 mm) or 1e-6 rad; times, joint jumps "
                    "and joint path within 10 %; clearance within 2 %. Joint path: the sum of the "
                    "largest joint change of every step [rad]. Times are of one run on one "
                    "machine (the method's own work).",
                ),
            )
        )
    for line in _sentences(verdicts, {criterion.name: criterion for criterion in CRITERIA}):
        w.add(f"- {line}")
    for run, label in both:
        if run.manifest.get("obstacles"):
            w.add(f"- {_obstacle_sentence(run, label)}")
    for run, label in only:
        skipped = {
            str(s.get("method")): str(s.get("reason"))
            for s in run.manifest.get("skipped_methods") or []
        }
        why = skipped.get(REFERENCE, f"{REFERENCE} was not in the run")
        found = fmt(100 * _found(run, CHALLENGER), "f1")
        error = fmt(_summary("pos_err_max_mm")(run, CHALLENGER))
        w.add(
            f"- On `{label}` (robot `{run.robot}`) {REFERENCE} did not run ({why}); {CHALLENGER} "
            f"found {found} % with a max position error of {error} mm: there {CHALLENGER} (or "
            "another general method) is the choice."
        )
    w.add("")


def _obstacle_sentence(run: RunData, label: str) -> str:
    """What knowing nothing of the obstacles did on one run with obstacles."""
    n = len(run.steps.get(CHALLENGER, {}).get("found", ()))
    hits = {m: int(_summary("collisions")(run, m)) for m in (REFERENCE, CHALLENGER)}
    clearance = {m: fmt(_summary("min_clearance_m", 1e3)(run, m), "f1") for m in hits}
    if hits[CHALLENGER] > hits[REFERENCE]:
        verdict = f"{REFERENCE} is the choice when obstacles are on the path"
    elif hits[CHALLENGER] == 0:
        verdict = f"the path does not lead {CHALLENGER}'s arm into them"
    else:
        verdict = f"{CHALLENGER} collided no more than {REFERENCE}"
    return (
        f"Obstacles on `{label}`: {CHALLENGER} does not look at them and was in collision in "
        f"{hits[CHALLENGER]} of {n} steps (min. clearance {clearance[CHALLENGER]} mm); "
        f"{REFERENCE} in {hits[REFERENCE]} (min. clearance {clearance[REFERENCE]} mm): "
        f"{verdict}."
    )


def _sentences(
    verdicts: dict[str, list[tuple[str, str, float, float]]], criteria: dict[str, Criterion]
) -> list[str]:
    lines = []
    ours_wins, theirs_wins, ties, mixed = [], [], [], []
    for name, cases in verdicts.items():
        winners = {won for _, won, _, _ in cases}
        if winners == {REFERENCE}:
            ours_wins.append(name)
        elif winners == {CHALLENGER}:
            theirs_wins.append(name)
        elif winners == {"tie"}:
            ties.append(name)
        else:
            mixed.append(name)
    style = {name: criteria[name].style for name in verdicts}

    def detail(name: str) -> str:
        return "; ".join(
            f"{label}: {fmt(a, style[name])} vs {fmt(b, style[name])}"
            for label, _, a, b in verdicts[name]
        )

    n_cases = len({label for cases in verdicts.values() for label, _, _, _ in cases})
    if ours_wins:
        lines.append(
            f"IK-HAN is the better choice for {_join(ours_wins)}: in every case where both ran "
            f"({n_cases}), " + " | ".join(f"{n} ({detail(n)})" for n in ours_wins) + "."
        )
    if theirs_wins:
        lines.append(
            f"{CHALLENGER} is the better choice for {_join(theirs_wins)}: in every case, "
            + " | ".join(f"{n} ({detail(n)})" for n in theirs_wins)
            + "."
        )
    for name in mixed:
        by = {
            who: [label for label, won, _, _ in verdicts[name] if won == who]
            for who in (REFERENCE, CHALLENGER, "tie")
        }
        parts = [f"{who} in {_join(labels)}" for who, labels in by.items() if labels]
        lines.append(f"For {name} it depends on the case: {'; '.join(parts)} ({detail(name)}).")
    if ties:
        lines.append(
            f"They do not differ (by the tie rule) in {_join(ties)}: "
            + " | ".join(f"{n} ({detail(n)})" for n in ties)
            + "."
        )
    return lines


def _peer_table(w: Document, runs: Sequence[tuple[RunData, str]]) -> None:
    rows = []
    total_rejected = 0
    for run, label in runs:
        for method in (m for m in PEERS if m in run.methods):
            rejected, restarts, n = _rejected(run, method)
            reports = run.has(method, "extra_lib_success")
            total_rejected += rejected
            rows.append(
                (
                    Cell(label),
                    Cell(method),
                    number_cell(_found(run, method), "pct"),
                    Cell(str(rejected)) if reports else Cell("no flag"),
                    Cell(str(restarts)),
                    Cell(str(n)),
                )
            )
    w.table(
        Table(
            name="peers_found_rule",
            title="The peers under the toolkit's found-rule: library successes it rejected",
            header=("case", "method", "found", "library successes rejected", "restarts", "steps"),
            rows=tuple(rows),
            notes=(
                "A library 'success' is rejected when the toolkit's FK puts the answer 1e-6 m "
                "or 1e-6 rad or more from the target, or outside the joint limits; ikpy reports "
                "no success flag ('no flag'). Restarts: searches after the first (from random "
                "configurations within the limits, seeded by the method's seed).",
                f"Library successes rejected over all these runs: {total_rejected}.",
            ),
        )
    )
