"""A seeded one-dimensional particle swarm on a periodic variable (eq. 39 of the paper).

The update of particle n in generation g (synchronous: the swarm best is updated after the
whole generation, the paper's "global optimization after the r-th generation")::

    v <- w v + h1 r1 (phi_best_own - phi) + h2 r2 (phi_best_swarm - phi)
    phi <- phi + v

with r1, r2 uniform in [0, 1). Choices the paper leaves open, made here:

* the initial swarm is uniform in the search window, velocities zero;
* the variable is an angle: a particle leaving the window re-enters on the other side
  (``wrap``), and a speed is limited to the window width (a larger step is a full turn);
* the random numbers are drawn *outside* the compiled loop by a ``numpy.random.Generator``
  (:func:`draw_random`) and passed in, so a seed gives the same swarm bit for bit whether
  the loop runs compiled or as plain Python.

Layout of the random numbers of one search (:func:`random_count` floats): ``particles``
initial positions, then for every generation and particle the pair (r1, r2).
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
