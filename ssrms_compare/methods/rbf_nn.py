"""RBF-NN: a Gaussian radial-basis-function network from tool pose to joint angles, eq. (57).

Trained offline in :meth:`~RbfNeuralNetworkIK.prepare` on FK samples along the experiment's
waypoints (outside every clock; k-means or grid centres, ridge least squares with a bias), then
evaluated once per waypoint, clipped to the joint limits: no Jacobian, no polishing, so the
error is the network's own. SSRMS only. Sampler and readings of eq. (57): docs/baselines.md.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import pinocchio as pin
import scipy.cluster.vq
import scipy.spatial
import scipy.spatial.distance

from ssrms_compare.errors import InvalidInputError
from ssrms_compare.methods._differential import pose_error_norms
from ssrms_compare.methods.base import IKMethod, StepResult, register
from ssrms_compare.model.options import MethodOptions, above, at_least, option
from ssrms_compare.model.poses import check_pose

__all__ = ["RbfNetwork", "RbfNeuralNetworkIK", "RbfNnOptions", "kmeans_pp_seeds"]

_BATCH = 16


def kmeans_pp_seeds(data: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """The k-means++ seeds of ``scipy.cluster.vq.kmeans2(data, count, minit="++", seed=rng)``.

    The same draws from ``rng`` and the same seeds, bit for bit (tested): scipy's seeding
    recomputes the distance of every point to every seed chosen so far at each new seed
    (O(n k^2), most of a training's time); this keeps each point's smallest squared distance
    and updates it with the new seed only (O(n k)).

    Args:
        data: The points, one a row.
        count: Seeds to draw (>= 1).
        rng: The random stream (``kmeans2``'s ``seed``).

    Returns:
        The seeds, ``(count, data.shape[1])``.
    """
    seeds = np.empty((count, data.shape[1]))
    seeds[0] = data[rng.integers(data.shape[0])]
    nearest = None
    for i in range(1, count):
        new = scipy.spatial.distance.cdist(seeds[i - 1 : i], data, metric="sqeuclidean")[0]
        nearest = new if nearest is None else np.minimum(nearest, new)
        cumulative = (nearest / nearest.sum()).cumsum()
        seeds[i] = data[int(np.searchsorted(cumulative, rng.uniform()))]
    return seeds


@dataclass(frozen=True)
class RbfNnOptions(MethodOptions):
    """Options of ``rbf-nn``.

    Attributes:
        training_samples: Size of the training set (about; a multiple of the batch of 16).
        samples_per_waypoint: Configurations drawn per sampled waypoint when the trajectory
            has more than ``training_samples / samples_per_waypoint`` waypoints (with fewer,
            the budget is shared among all of them).
        joint_spread_rad: Standard deviation of the sampling cloud around the centre [rad].
        centres: Number of Gaussian units m.
        centre_placement: ``kmeans`` or ``grid``.
        width_factor: sigma_i over the nearest-centre distance (or the grid step) [-].
        regularization: Relative ridge weight of the output least squares [-].
        orientation_scale_m: Length that turns 1 rad of orientation into the input space [m].
        seed: Seed of the sampler and of k-means.
        position_tolerance_m: ``solve`` reports found when the position error is below this
            [m] ...
        orientation_tolerance_rad: ... and the rotation angle below this [rad].
    """

    training_samples: int = option(4000, at_least(_BATCH))
    samples_per_waypoint: int = option(64, at_least(_BATCH))
    joint_spread_rad: float = option(0.02, above(0), unit="rad")
    centres: int = option(300, at_least(2))
    centre_placement: Literal["kmeans", "grid"] = "kmeans"
    width_factor: float = option(5.0, above(0))
    regularization: float = option(1e-9, at_least(0))
    orientation_scale_m: float = option(1.0, above(0), unit="m")
    seed: int = option(0, at_least(0))
    position_tolerance_m: float = option(1e-6, above(0), unit="m")
    orientation_tolerance_rad: float = option(1e-6, above(0), unit="rad")

    def check(self) -> None:
        """``training_samples >= samples_per_waypoint``."""
        if self.training_samples < self.samples_per_waypoint:
            raise ValueError(
                f"training_samples ({self.training_samples}) must be >= samples_per_waypoint "
                f"({self.samples_per_waypoint})"
            )


@dataclass(frozen=True)
class RbfNetwork:
    """A trained network of eq. (57).

    Attributes:
        centres: o_i, m x 6 [m].
        inverse_widths_sq: 1 / sigma_i^2, m [1/m^2].
        weights: w, m x n [rad].
        bias: b, n [rad].
        reference_rotation: R_ref of the input feature.
        orientation_scale_m: l_o of the input feature [m].
    """

    centres: np.ndarray
    inverse_widths_sq: np.ndarray
    weights: np.ndarray
    bias: np.ndarray
    reference_rotation: np.ndarray
    orientation_scale_m: float

    def features(self, pose: pin.SE3) -> np.ndarray:
        """The input ``[p, l_o log3(R_ref^T R)]`` of a pose [m]."""
        rotation = pin.log3(self.reference_rotation.T @ pose.rotation)
        return np.concatenate([pose.translation, self.orientation_scale_m * rotation])

    def hidden(self, features: np.ndarray) -> np.ndarray:
        """Outputs of the m Gaussian units for inputs ``features`` (k x 6 or 6)."""
        difference = features[..., None, :] - self.centres
        squared = np.einsum("...ij,...ij->...i", difference, difference)
        return np.exp(-0.5 * squared * self.inverse_widths_sq)

    def __call__(self, pose: pin.SE3) -> np.ndarray:
        """Joint angles for a pose [rad] (not clipped)."""
        return self.hidden(self.features(pose)) @ self.weights + self.bias


@register
class RbfNeuralNetworkIK(IKMethod):
    """RBF-NN, eq. (57): Gaussian RBF network pose -> joint angles, trained offline on FK."""

    name = "rbf-nn"
    description = (
        "RBF-NN, eq. (57): Gaussian RBF network pose -> joint angles, trained offline on FK "
        "samples along the trajectory (no polishing)"
    )
    Options = RbfNnOptions
    NEEDS_PREPARE = True

    def __init__(self, robot, obstacles=(), **options) -> None:
        super().__init__(robot, obstacles, **options)
        self._data = robot.new_data()
        self.network: RbfNetwork | None = None
        self.training_report: dict[str, Any] = {}
        self._report_extras: dict[str, Any] = {}

    @classmethod
    def not_applicable_reason(cls, robot) -> str | None:
        """The SSRMS-type arm only: the network is trained for its experiments."""
        if robot.is_ssrms:
            return None
        return (
            "the RBF network of eq. (57) is a baseline of the paper's SSRMS-type arm; it is "
            "trained for that arm's experiments only"
        )

    # ------------------------------------------------------------------ training
    def _feature_of_q(self, q: np.ndarray, reference_rotation: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.robot.model, self._data, q)
        pose = self._data.oMf[self.robot.tool_frame_id]
        rotation = pin.log3(reference_rotation.T @ pose.rotation)
        return np.concatenate([pose.translation, self.options.orientation_scale_m * rotation])

    def _sample(
        self, waypoints: Sequence[pin.SE3], q0: np.ndarray, reference_rotation: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Training inputs, labels, and the inputs of the waypoints (see the module docstring)."""
        opts = self.options
        rng = np.random.default_rng(opts.seed)
        lower, upper = self.robot.model.lowerPositionLimit, self.robot.model.upperPositionLimit
        goals = np.array(
            [
                np.concatenate(
                    [
                        pose.translation,
                        opts.orientation_scale_m * pin.log3(reference_rotation.T @ pose.rotation),
                    ]
                )
                for pose in waypoints
            ]
        )
        n_guides = max(1, min(len(waypoints), opts.training_samples // opts.samples_per_waypoint))
        guides = np.unique(np.round(np.linspace(0, len(waypoints) - 1, n_guides)).astype(int))
        # The walk approaches each waypoint from behind; it visits the last one twice so that
        # the end of the trajectory, too, lies inside a cloud rather than at its edge.
        guides = np.append(guides, guides[-1])
        # Fewer waypoints than the budget allows: draw more around each of them.
        batches = max(1, opts.training_samples // (len(guides) * _BATCH))
        inputs, labels = [], []
        centre = q0.copy()
        for guide in guides:
            goal = goals[guide]
            centre_distance = float(
                np.linalg.norm(self._feature_of_q(centre, reference_rotation) - goal)
            )
            for _ in range(batches):
                drawn = np.clip(
                    centre + rng.normal(0.0, opts.joint_spread_rad, (_BATCH, centre.shape[0])),
                    lower,
                    upper,
                )
                features = np.array([self._feature_of_q(q, reference_rotation) for q in drawn])
                inputs.append(features)
                labels.append(drawn)
                distances = np.linalg.norm(features - goal, axis=1)
                best = int(np.argmin(distances))
                if distances[best] < centre_distance:
                    centre, centre_distance = drawn[best].copy(), float(distances[best])
        return np.concatenate(inputs), np.concatenate(labels), goals

    def _centres(
        self, inputs: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """Centres and 1 / sigma^2 of the Gaussian units."""
        opts = self.options
        count = min(opts.centres, inputs.shape[0])
        if opts.centre_placement == "kmeans":
            seeds = kmeans_pp_seeds(inputs, count, rng)
            centres, _ = scipy.cluster.vq.kmeans2(inputs, seeds, minit="matrix")
            centres = np.unique(centres, axis=0)
            nearest, _ = scipy.spatial.cKDTree(centres).query(centres, k=2)
            widths = opts.width_factor * np.maximum(nearest[:, 1], 1e-9)
            return centres, 1.0 / widths**2
        # Grid: a step h such that the box holds about `count` cells; keep occupied cells.
        low, high = inputs.min(axis=0), inputs.max(axis=0)
        extent = np.maximum(high - low, 1e-9)
        step_low, step_high = 1e-6, float(extent.max())
        for _ in range(60):
            step = 0.5 * (step_low + step_high)
            cells = np.prod(np.maximum(1, np.ceil(extent / step)))
            step_low, step_high = (step, step_high) if cells > count else (step_low, step)
        step = step_high
        index = np.minimum(np.floor((inputs - low) / step), np.ceil(extent / step) - 1)
        occupied = np.unique(index, axis=0)
        centres = low + (occupied + 0.5) * step
        return centres, np.full(centres.shape[0], 1.0 / (opts.width_factor * step) ** 2)

    def prepare(self, waypoints: Sequence[pin.SE3], q0: np.ndarray) -> dict[str, Any]:
        """Train the network on configurations sampled along ``waypoints`` from ``q0``.

        Returns:
            The training report (also in every step's ``extras``): ``training_samples``,
            ``training_time_s``, ``centres``, ``fit_rms_rad`` (RMS label error on the training
            set), ``coverage_max_m`` / ``coverage_median_m`` (input-space distance from each
            waypoint to its nearest training sample).

        Raises:
            InvalidInputError: no waypoint, a non-finite pose or q0.
        """
        waypoints = list(waypoints)
        if not waypoints:
            raise InvalidInputError(f"{self.name}: prepare needs at least one waypoint")
        for k, pose in enumerate(waypoints):
            check_pose(pose, f"{self.name}: waypoint {k}")
        q0 = self.robot.check_q(q0, "q0")
        opts = self.options
        start = time.perf_counter()
        reference_rotation = waypoints[0].rotation.copy()
        inputs, labels, goals = self._sample(waypoints, q0, reference_rotation)
        rng = np.random.default_rng(opts.seed)
        centres, inverse_widths_sq = self._centres(inputs, rng)
        bias = labels.mean(axis=0)
        partial = RbfNetwork(
            centres, inverse_widths_sq, np.zeros((centres.shape[0], labels.shape[1])), bias,
            reference_rotation, opts.orientation_scale_m,
        )  # fmt: skip
        hidden = partial.hidden(inputs)
        gram = hidden.T @ hidden
        ridge = opts.regularization * float(np.trace(gram)) / gram.shape[0]
        weights = np.linalg.solve(gram + ridge * np.eye(gram.shape[0]), hidden.T @ (labels - bias))
        self.network = RbfNetwork(
            centres, inverse_widths_sq, weights, bias, reference_rotation, opts.orientation_scale_m
        )
        training_time = time.perf_counter() - start
        residual = hidden @ weights + bias - labels
        coverage, _ = scipy.spatial.cKDTree(inputs).query(goals)
        self.training_report = {
            "training_samples": int(inputs.shape[0]),
            "training_time_s": training_time,
            "centres": int(centres.shape[0]),
            "centre_placement": opts.centre_placement,
            "fit_rms_rad": float(np.sqrt(np.mean(residual**2))),
            "coverage_max_m": float(np.max(coverage)),
            "coverage_median_m": float(np.median(coverage)),
            "trained_on": f"{len(waypoints)} waypoints",
        }
        self._report_extras = {
            "training_samples": self.training_report["training_samples"],
            "training_time_s": training_time,
        }
        return dict(self.training_report)

    # ------------------------------------------------------------------ interface
    def _reset(self, q0: np.ndarray) -> None:
        if self.network is None:
            self.prepare([self.robot.fk(q0)], q0)
            self.training_report["trained_on"] = "the start pose only (prepare was not called)"

    def _evaluate(self, target: pin.SE3) -> np.ndarray:
        network = self.network
        assert network is not None
        return np.clip(
            network(target),
            self.robot.model.lowerPositionLimit,
            self.robot.model.upperPositionLimit,
        )

    def _step(self, target: pin.SE3, dt: float, q_prev: np.ndarray) -> StepResult:
        del dt, q_prev  # Unused: the network maps the pose alone.
        q = self._evaluate(target)
        return StepResult(q=q, found=True, iterations=1, extras=dict(self._report_extras))

    def _solve(self, target: pin.SE3, q_seed: np.ndarray) -> StepResult:
        del q_seed  # Unused: the network maps the pose alone.
        if self.network is None:
            raise InvalidInputError(
                f"{self.name}: the network is not trained; call prepare(targets, q0) first"
            )
        q = self._evaluate(target)
        pin.framesForwardKinematics(self.robot.model, self._data, q)
        position_error, orientation_error = pose_error_norms(
            self._data.oMf[self.robot.tool_frame_id], target
        )
        found = (
            position_error < self.options.position_tolerance_m
            and orientation_error < self.options.orientation_tolerance_rad
        )
        extras = dict(self._report_extras)
        extras.update(position_error_m=position_error, orientation_error_rad=orientation_error)
        return StepResult(q=q, found=bool(found), iterations=1, extras=extras)
