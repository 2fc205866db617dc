"""``ik-han-printed``: IK-HAN as the paper prints it, beside the exact ``ik-han``.

The elbow orientation comes from eqs. (33)-(38) as printed (``e_r0 = [e_oy, -e_ox, 0]`` of the
previous step's e_o, turned about [p16] by the unitised quaternion of eq. 36), the joint angles
from the paper's closed form (eqs. 1-28, arccos and sign rules, with only the five fixes listed
in :mod:`ssrms_compare.ik_han.printed`), X2 from the projection (43) with eq. (47) as printed.
Everything else is ``ik-han``'s: the PSO of eq. (39) over a window [-pi, pi) centred on the
previous azimuth (X1 = (phi - phi_prev)^2, eq. 40), the same random numbers per step and seed,
X3 (49) and X4 (50) as printed, the branch signs of the previous configuration, joint limits
as a hard rule with continuity. It is plain numpy (vectorised over the swarm), not compiled,
and has no branch switch: a step whose branch has no feasible candidate is not found.

Option ``eo``: ``"printed"`` (eq. 38 as is), ``"unit"`` (eq. 38 unitised: eq. 32 enforced,
eq. 31 still not), ``"circle"`` (eq. 38's azimuth put on the exact circle: the closed form is
then exact, the check that the error of ``"printed"`` is the parametrisation's).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
import pinocchio as pin

from ssrms_compare.ik_han.geometry import branch_of, kinematic_constants, not_ssrms_reason
from ssrms_compare.ik_han.options import SearchOptions
from ssrms_compare.ik_han.printed import (
    circle_axis,
    closed_form,
    initial_azimuth,
    printed_orientation,
    reference_vector,
    signed_angles,
    x2_printed,
)
from ssrms_compare.ik_han.pso import RandomStream, random_count
from ssrms_compare.ik_han.tasks import TASK_NAMES
from ssrms_compare.methods.base import IKMethod, StepResult, register
from ssrms_compare.model.collision import SphereObstacle
from ssrms_compare.model.robot import Robot

__all__ = ["IkHanPrinted", "IkHanPrintedOptions"]

_TWO_PI = 2.0 * math.pi
_FALLBACK_GRID = 720
#: The readings of eq. (38) (option ``eo``).
EO_READINGS = ("printed", "unit", "circle", "stale")


@dataclass(frozen=True)
class IkHanPrintedOptions(SearchOptions):
    """Options of ``ik-han-printed``: IK-HAN's search options and the reading of eq. (38).

    Attributes:
        eo: ``"printed"``, ``"unit"``, ``"circle"`` or ``"stale"`` (module docstring).
        reference_frame: Components of eq. (35): ``"world"`` (the paper's world) or
            ``"frame0"`` (D-H frame 0).
    """

    eo: Literal["printed", "unit", "circle", "stale"] = "circle"
    reference_frame: Literal["world", "frame0"] = "world"


def _signs(q: np.ndarray) -> tuple[int, int, int]:
    """(shoulder, elbow, wrist) signs of the paper's closed form for configuration q."""

    def sign(x: float) -> int:
        return 1 if x >= 0.0 else -1

    return sign(math.sin(q[1])), sign(-math.sin(q[3])), sign(-math.sin(q[5]))


def _continue(q_raw: np.ndarray, q_prev: np.ndarray, lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """The representation of each row nearest q_prev and whether it is within the limits."""
    k = np.floor((q_prev[None, :] - q_raw) / _TWO_PI + 0.5)
    q = q_raw + k * _TWO_PI
    return q, np.all((q >= lower) & (q <= upper), axis=1)


@register
class IkHanPrinted(IKMethod):
    """IK-HAN with the paper's printed eqs. (35)-(38), (1)-(28), (43), (47); plain numpy."""

    name = "ik-han-printed"
    description = (
        "IK-HAN as printed: eq. (35) reference from the previous e_o, eqs. (36)-(38), the "
        "paper's arccos closed form, X2 by eq. (43) projection (numpy, not compiled)"
    )
    Options = IkHanPrintedOptions
    TRACE_EXTRAS: ClassVar[tuple[str, ...]] = ("fitness_history",)

    def __init__(
        self, robot: Robot, obstacles: Iterable[SphereObstacle] = (), **options: Any
    ) -> None:
        super().__init__(robot, obstacles, **options)
        k = kinematic_constants(robot)
        self._k = k
        self._home7 = float(robot.ssrms.table[6].theta_home_rad) if robot.ssrms else math.pi
        self._centres = np.array([ob.center_m for ob in self.obstacles], dtype=float).reshape(-1, 3)
        o = self.options
        self._on = np.array([t in o.tasks for t in TASK_NAMES])
        self._w = np.array(o.weights, dtype=float)
        self._count = random_count(o.particles, o.iterations)
        self._stream = RandomStream(o.seed, self._count)
        self._solve_rand = RandomStream(o.seed, self._count).next().copy()
        self._e_o = np.zeros(3)  # the previous step's e_o, frame 0, as eq. (38) gave it
        self._phi = 0.0
        self._previous_circle: tuple[np.ndarray, float] = (np.zeros(3), 0.0)

    @classmethod
    def not_applicable_reason(cls, robot: Robot) -> str | None:
        """The paper's closed form applies only to the SSRMS-type arm."""
        return not_ssrms_reason(robot)

    # ------------------------------------------------------------------ the pieces
    def _elbow_of(self, q: np.ndarray) -> np.ndarray:
        """e_o (z of D-H frame 4) of configuration q, in frame 0."""
        return self._k.base.T @ self.robot.joint_frames(q)[3].rotation[:, 2]

    def _orientations(self, axis, d, e_r0, phi) -> np.ndarray:
        e_o = printed_orientation(axis, d, e_r0, phi)
        if self.options.eo == "unit":
            e_o = e_o / np.linalg.norm(e_o, axis=1, keepdims=True)
        elif self.options.eo in ("circle", "stale"):
            radial = e_o - np.outer(e_o @ axis, axis)
            radial /= np.linalg.norm(radial, axis=1, keepdims=True)
            e_o = d * axis[None, :] + math.sqrt(max(0.0, 1.0 - d * d)) * radial
        return e_o

    def _score(self, delta, ctx) -> tuple[np.ndarray, dict[str, Any]]:
        """Fitness (41) of candidate offsets delta (and what the chosen one needs)."""
        H0, axis, d, e_r0, phi_prev, q_prev, signs = ctx
        delta = np.atleast_1d(delta)
        e_o = self._orientations(axis, d, e_r0, phi_prev + delta)
        geom = closed_form(H0, e_o, self._k.c, signs, self._home7)
        q, within = _continue(geom.q, q_prev, self._k.lower, self._k.upper)
        e_e = H0[:3, 2]
        e_b = np.array([0.0, 1.0, 0.0])
        x1 = delta**2
        near_b = np.linalg.norm(e_b - e_o, axis=1)
        near_e = np.linalg.norm(e_e - e_o, axis=1)
        if self.options.x3 == "abs":  # the nearer of +-e_o (ik-han's option x3 = "abs")
            near_b = np.minimum(near_b, np.linalg.norm(e_b + e_o, axis=1))
            near_e = np.minimum(near_e, np.linalg.norm(e_e + e_o, axis=1))
        x3 = 1.0 / near_b + 1.0 / near_e
        x4 = ((e_b + e_e) @ e_o.T) ** 2
        B = self._k.base
        o = self.options
        x2, dist = x2_printed(
            geom.p34 @ B.T, geom.p45 @ B.T, self._centres, o.collision_distance_m,
            o.safety_margin_m,
        )  # fmt: skip
        tasks = np.stack([x1, x2, x3, x4], axis=1)
        with np.errstate(invalid="ignore"):
            fitness = np.where(self._on, tasks * self._w, 0.0).sum(axis=1)
        ok = geom.feasible & within & np.isfinite(fitness)
        fitness = np.where(ok, fitness, math.inf)
        return fitness, {"e_o": e_o, "q": q, "tasks": tasks, "dist": dist}

    def _search(self, ctx, rand: np.ndarray) -> tuple[float, float, np.ndarray, bool]:
        """PSO (eq. 39) over delta in [-pi, pi), synchronous, as ``ik-han``'s."""
        o = self.options
        n = o.particles
        x = -math.pi + _TWO_PI * rand[:n]
        v = np.zeros(n)
        f, _ = self._score(x, ctx)
        own, own_f = x.copy(), f.copy()
        i = int(np.argmin(f))
        best, best_f = float(x[i]), float(f[i])
        history = [best_f]
        k = n
        for _ in range(o.iterations):
            r = rand[k : k + 2 * n].reshape(n, 2)
            k += 2 * n
            v = o.inertia * v + o.cognitive * r[:, 0] * (own - x) + o.social * r[:, 1] * (best - x)
            v = np.clip(v, -_TWO_PI, _TWO_PI)
            x = x + v
            x = x - _TWO_PI * np.floor((x + math.pi) / _TWO_PI)
            f, _ = self._score(x, ctx)
            better = f < own_f
            own = np.where(better, x, own)
            own_f = np.where(better, f, own_f)
            i = int(np.argmin(f))
            if f[i] < best_f:
                best, best_f = float(x[i]), float(f[i])
            history.append(best_f)
        fallback = False
        if not math.isfinite(best_f):  # as ik-han: the grid on the same branch
            grid = -math.pi + _TWO_PI * np.arange(_FALLBACK_GRID) / _FALLBACK_GRID
            f, _ = self._score(grid, ctx)
            i = int(np.argmin(f))
            best, best_f, fallback = float(grid[i]), float(f[i]), True
        return best, best_f, np.array(history), fallback

    def _run(self, target: pin.SE3, q_prev: np.ndarray, rand: np.ndarray) -> StepResult:
        H0 = self._k.to_frame0(target.homogeneous)
        axis, d, p16 = circle_axis(H0, self._k.c)
        D = self._k.c[2] + self._k.c[4] + self._k.c[6]
        nan = math.nan
        if d >= 1.0:
            return StepResult(
                q=q_prev.copy(), found=False,
                extras={"reason": f"|p16| = {p16:.4f} m <= D: no elbow circle"},
            )  # fmt: skip
        e_r0 = reference_vector(self._e_o, self._k.base, self.options.reference_frame)
        if self.options.eo == "stale":  # e_o on the circle of the previous waypoint
            ctx = (H0, *self._previous_circle, e_r0, self._phi, q_prev, _signs(q_prev))
        else:
            ctx = (H0, axis, d, e_r0, self._phi, q_prev, _signs(q_prev))
        delta, fitness, history, fallback = self._search(ctx, rand)
        evaluations = self.options.particles * (1 + self.options.iterations)
        if not math.isfinite(fitness):
            return StepResult(
                q=q_prev.copy(), found=False, iterations=self.options.iterations,
                extras={
                    "reason": "no feasible azimuth on the branch (printed closed form)",
                    "fitness_history": history, "X1": nan, "X2": nan, "X3": nan, "X4": nan,
                },
            )  # fmt: skip
        _, best = self._score(np.array([delta]), ctx)
        q = best["q"][0].copy()
        # Eq. (27) as printed (fix 5): x7 of the forward kinematics at theta7 = 0.
        q7_zero = q.copy()
        q7_zero[6] = 0.0
        R = self.robot.fk(q7_zero).rotation
        x_d7 = target.rotation[:, 0]
        theta7 = float(signed_angles(R[:, 0][None, :], x_d7[None, :], R[:, 2][None, :])[0])
        q[6] = theta7 + _TWO_PI * math.floor((q_prev[6] - theta7) / _TWO_PI + 0.5)
        e_o = best["e_o"][0]
        tasks = best["tasks"][0]
        d_s = self.options.collision_distance_m + self.options.safety_margin_m
        phi = self._phi + delta
        extras = {
            "azimuth_rad": phi,
            "branch": branch_of(self.robot, q),
            "branch_switch": False,
            "x2_active": bool(best["dist"].size and np.any(best["dist"][0] < d_s)),
            "X1": float(tasks[0]),
            "X2": float(tasks[1]),
            "X3": float(tasks[2]),
            "X4": float(tasks[3]),
            "fitness": fitness,
            "fitness_history": history,
            "grid_fallback": fallback,
            "reconfigured": False,
            "evaluations": evaluations,
            "eo_plane_error_m": float(p16 * (axis @ e_o) - D),
            "eo_norm_error": float(np.linalg.norm(e_o) - 1.0),
            "x2_projection_m": float(best["dist"][0].min()) if best["dist"].size else nan,
        }
        return StepResult(q=q, found=True, iterations=self.options.iterations, extras=extras)

    # ------------------------------------------------------------------ IKMethod hooks
    def _reset(self, q0: np.ndarray) -> None:
        self._stream.reset()
        self._start_reference(q0)

    def _start_reference(self, q0: np.ndarray) -> None:
        """e_o of q0 and its azimuth in eq. (38) with e_r0 built from itself."""
        self._e_o = self._elbow_of(q0)
        H0 = self._k.to_frame0(self.robot.fk(q0).homogeneous)
        axis, d, _ = circle_axis(H0, self._k.c)
        self._previous_circle = (axis, d)
        e_r0 = reference_vector(self._e_o, self._k.base, self.options.reference_frame)
        self._phi = initial_azimuth(axis, d, e_r0, self._e_o) if d < 1.0 else 0.0

    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        del dt  # position-level
        result = self._run(target, q_prev, self._stream.next())
        if result.found:
            self._phi = result.extras["azimuth_rad"]
            self._e_o = self._last_e_o(target, result)
        H0 = self._k.to_frame0(target.homogeneous)
        self._previous_circle = circle_axis(H0, self._k.c)[:2]
        return result

    def _last_e_o(self, target: pin.SE3, result: StepResult) -> np.ndarray:
        """The e_o eq. (38) gave for the chosen azimuth (the next step's eq. 35 input)."""
        H0 = self._k.to_frame0(target.homogeneous)
        axis, d, _ = circle_axis(H0, self._k.c)
        if self.options.eo == "stale":
            axis, d = self._previous_circle
        e_r0 = reference_vector(self._e_o, self._k.base, self.options.reference_frame)
        return self._orientations(axis, d, e_r0, np.array([result.extras["azimuth_rad"]]))[0]

    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        saved = (self._e_o.copy(), self._phi)
        self._start_reference(q_seed)
        try:
            return self._run(target, q_seed, self._solve_rand)
        finally:
            self._e_o, self._phi = saved
