"""The options of IK-HAN's search, shared by ``ik-han`` and ``ik-locked`` (and their grids).

:class:`SearchOptions` holds what both parametrisations of the redundancy search with: the
tasks and weights of eq. (41), the swarm of eq. (39), the safety distances of X2, the form of
X3 and the seed. :class:`GridOptions` adds the dense grid of the deterministic references.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ssrms_compare.ik_han.tasks import PAPER_WEIGHTS
from ssrms_compare.model.dh import BOOM_RADIUS_M
from ssrms_compare.model.options import MethodOptions, above, at_least, option

__all__ = ["GridOptions", "SearchOptions"]

TaskName = Literal["X1", "X2", "X3", "X4"]


@dataclass(frozen=True)
class SearchOptions(MethodOptions):
    """Options of IK-HAN's search (names of docs/results_format.md).

    Attributes:
        particles: Swarm size (n_max).
        iterations: Generations after the initial swarm (r_max).
        inertia: Inertia weight w of eq. (39).
        cognitive: Acceleration h1 toward the particle's own best.
        social: Acceleration h2 toward the swarm best.
        weights: lambda1..lambda4 of eq. (41).
        tasks: The tasks switched on, a subset of X1, X2, X3, X4.
        collision_distance_m: xi_0 [m]; the default c4/2 is the capsule radius.
        safety_margin_m: xi [m]; X2 acts below d_s = xi_0 + xi (0: X2 is only the
            collision rule).
        x3: The form of X3: ``"printed"`` (eq. 49 as printed) or ``"abs"`` (each term with
            the nearer of +-e_o); see :mod:`ssrms_compare.ik_han.tasks`.
        seed: Seed of the PSO's random numbers.
    """

    particles: int = option(15, at_least(1))
    iterations: int = option(15, at_least(0))
    inertia: float = option(0.79, at_least(0))
    cognitive: float = option(1.532, at_least(0))
    social: float = option(1.49, at_least(0))
    weights: tuple[float, ...] = option(PAPER_WEIGHTS, at_least(0), length=4)
    tasks: tuple[TaskName, ...] = ("X1", "X3", "X4")
    collision_distance_m: float = option(BOOM_RADIUS_M, at_least(0), unit="m")
    safety_margin_m: float = option(0.05, at_least(0), unit="m")
    x3: Literal["printed", "abs"] = "printed"
    seed: int = option(0, at_least(0))

    def check(self) -> None:
        """The tasks: at least one, none twice."""
        if not self.tasks or len(set(self.tasks)) != len(self.tasks):
            raise ValueError(f"tasks must be a non-empty list without repeats, got {self.tasks}")


@dataclass(frozen=True)
class GridOptions:
    """The dense grid of a deterministic reference (mixed into its search's options).

    Attributes:
        grid_points: Samples over the full turn per branch.
        refine_tolerance_rad: Golden-section refinement stops at this bracket width [rad].
    """

    grid_points: int = option(720, at_least(8))
    refine_tolerance_rad: float = option(1e-9, above(0), unit="rad")
