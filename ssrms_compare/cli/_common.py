"""What the command-line modules share: the program name and the default seeds."""

from __future__ import annotations

__all__ = ["PANDA_Q0", "PROG"]

PROG = "ssrms-compare"
#: example-robot-data's q0 of the Panda [rad]: the default seed of ``ik --robot panda``.
PANDA_Q0 = (0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398)
