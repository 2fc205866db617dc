"""The paper's constants, defined once: the initial configuration and pose of Section V.

Every module that needs theta_ini or x_ini imports them from here (the ``ik`` command's default
seed, the config's reference start, the complexity study's joint path).
"""

from __future__ import annotations

__all__ = ["THETA_INI", "X_INI"]

#: The paper's theta_ini (Section V) [rad], as printed (2 decimals).
THETA_INI: tuple[float, ...] = (0.23, 1.57, 0.66, -2.41, 0.18, -1.34, 0.45)

#: The paper's x_ini (Section V): ``[x, y, z, eta0, etax, etay, etaz]`` [m, -], the quaternion
#: printed to 4 digits (read it with ``pose_from_paper(X_INI, normalize=True)``).
X_INI: tuple[float, ...] = (0.5969, 0.4214, -1.7, 0.0, 0.53, -0.848, 0.0)
