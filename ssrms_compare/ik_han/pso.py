"""A seeded one-dimensional particle swarm on a periodic variable (eq. 39 of the paper).

The velocity update :func:`swarm_velocity` (limited to the window width), :func:`wrap_to_window`
and the random numbers, drawn outside the compiled code (:func:`draw_random`,
:class:`RandomStream`; layout: ``particles`` initial positions, then (r1, r2) per generation and
particle) so a seed gives the same swarm compiled or not. The choices the paper leaves open:
docs/ik_han.md, section 2.
"""

from __future__ import annotations

import math

import numpy as np

from ssrms_compare.ik_han._jit import jit

__all__ = ["RandomStream", "draw_random", "random_count", "swarm_velocity", "wrap_to_window"]


def random_count(particles: int, iterations: int) -> int:
    """Number of uniform random numbers one search consumes."""
    return particles * (1 + 2 * iterations)


def draw_random(
    rng: np.random.Generator, particles: int, iterations: int, out: np.ndarray | None = None
) -> np.ndarray:
    """Draw the uniform [0, 1) numbers of one search (into ``out`` when given)."""
    if out is None:
        return rng.random(random_count(particles, iterations))
    rng.random(out=out)
    return out


class RandomStream:
    """The uniform numbers of successive searches, search k from a fixed seed.

    Search k (counted from :meth:`reset`) gets the numbers ``k * count .. (k + 1) * count - 1``
    of the stream of ``numpy.random.default_rng(seed)``: the same for a given seed and k,
    however the stream is cut. They are drawn ``block`` searches at a time into one buffer;
    the default 1 keeps every step's cost the same (2 us for 465 numbers; a block of 32 costs
    a little less on average but 50 us in the search that draws it).

    Args:
        seed: The seed (>= 0).
        count: Numbers per search (:func:`random_count`).
        block: Searches drawn at once.
    """

    def __init__(self, seed: int, count: int, block: int = 1) -> None:
        self.seed = seed
        self.count = count
        self.block = block
        self.reset()

    def reset(self) -> None:
        """Start again at search 0."""
        self._rng = np.random.default_rng(self.seed)
        self._numbers = np.empty((self.block, self.count))
        self._next = self.block
        self.index = 0

    def next(self) -> np.ndarray:
        """The numbers of the next search: a view, overwritten by a later call."""
        if self._next >= self.block:
            self._rng.random(out=self._numbers)  # the same buffer every time: warm in cache
            self._next = 0
        row = self._numbers[self._next]
        self._next += 1
        self.index += 1
        return row


@jit
def wrap_to_window(x, low, width):
    """The value of ``x`` mapped periodically into [low, low + width)."""
    y = x - width * math.floor((x - low) / width)
    if y >= low + width:  # rounding of floor for x just below a period boundary
        y -= width
    return y


@jit
def swarm_velocity(
    velocity, position, best_own, best_swarm, r1, r2, inertia, cognitive, social, speed_limit
):
    """The new velocity of eq. (39), limited to +-speed_limit."""
    v = (
        inertia * velocity
        + cognitive * r1 * (best_own - position)
        + social * r2 * (best_swarm - position)
    )
    return min(speed_limit, max(-speed_limit, v))
