"""How big a run may be: a stated bound on the waypoints (or poses), and the memory it needs.

A run holds every waypoint as a 4x4 matrix and a pose row, and every method's configuration,
measurements and CSV rows per waypoint. :func:`check_size` refuses - one
:class:`~ssrms_compare.errors.ConfigError` line naming the key and the size, before anything
is allocated - a run of more than :data:`MAX_WAYPOINTS` waypoints (or poses), or one whose
estimated memory (:func:`estimated_bytes`) exceeds the memory available on the machine.
Single values are bounded too (:data:`MAX_LENGTH_M`, :data:`MAX_TIME_S`...), so that no
product of them (a phase ``w t``, a distance) overflows.
:func:`size_warning` is the one-line warning for a run of more than :data:`LARGE_WAYPOINTS`.
"""

from __future__ import annotations

import math
import os

from ssrms_compare.errors import ConfigError

__all__ = [
    "BYTES_PER_WAYPOINT",
    "BYTES_PER_WAYPOINT_AND_METHOD",
    "LARGE_WAYPOINTS",
    "MAX_ANGLE_RAD",
    "MAX_LENGTH_M",
    "MAX_RATE_RAD_S",
    "MAX_TIME_S",
    "MAX_WAYPOINTS",
    "available_bytes",
    "check_count",
    "check_size",
    "estimated_bytes",
    "size_warning",
]

#: No run has more waypoints (track mode) or poses (solve mode) than this.
MAX_WAYPOINTS = 1_000_000
#: A run with more waypoints than this gets a warning (it takes minutes per method).
LARGE_WAYPOINTS = 100_000
#: Bounds of single config values (far beyond any arm; they keep every product finite):
#: lengths and coordinates [m], times [s], angular rates [rad/s], joint angles [rad].
MAX_LENGTH_M = 1e6
MAX_TIME_S = 1e9
MAX_RATE_RAD_S = 1e6
MAX_ANGLE_RAD = 1e3
#: Memory of the plan per waypoint [bytes]: 4x4 matrix, pose row, time, sample (measured
#: upper bound, rounded up).
BYTES_PER_WAYPOINT = 1_000
#: Memory per waypoint and method [bytes]: the SE3 targets, configurations, measured columns,
#: extras and the CSV text of a step row (rounded up).
BYTES_PER_WAYPOINT_AND_METHOD = 3_000


def check_count(count: float, where: str, key: str, what: str) -> int:
    """``count`` (waypoints or poses) as an int, refused when not finite or over the bound.

    Raises:
        ConfigError: ``{where}: key '{key}' gives {count} {what}, more than ... allowed``.
    """
    if not math.isfinite(count) or count > MAX_WAYPOINTS:
        shown = f"{count:.3g}" if math.isfinite(count) else "infinitely many"
        raise ConfigError(
            f"{where}: key '{key}' gives {shown} {what}, more than the {MAX_WAYPOINTS:,} "
            f"allowed (docs/experiments.md, 'Sizes and reach')"
        )
    return round(count)


def estimated_bytes(n_waypoints: int, n_methods: int) -> int:
    """Memory a run of ``n_waypoints`` and ``n_methods`` methods needs, estimated [bytes]."""
    return n_waypoints * (BYTES_PER_WAYPOINT + n_methods * BYTES_PER_WAYPOINT_AND_METHOD)


def available_bytes() -> int | None:
    """Memory available to a new allocation [bytes] (``None`` when unknown)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as stream:
            for line in stream:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_size(n_waypoints: int, n_methods: int, where: str, key: str) -> None:
    """Refuse a run that would not fit in memory.

    Raises:
        ConfigError: naming ``key``, the waypoints and the memory needed and available.
    """
    need = estimated_bytes(n_waypoints, n_methods)
    have = available_bytes()
    if have is not None and need > have:
        raise ConfigError(
            f"{where}: key '{key}' gives {n_waypoints:,} waypoints for {n_methods} method(s), "
            f"about {need / 2**30:.1f} GiB, more than the {have / 2**30:.1f} GiB available"
        )


def size_warning(n_waypoints: int, n_methods: int) -> str | None:
    """The one-line warning for a large run (``None`` when it is not large)."""
    if n_waypoints <= LARGE_WAYPOINTS:
        return None
    return (
        f"a large run: {n_waypoints:,} waypoints x {n_methods} method(s) (more than "
        f"{LARGE_WAYPOINTS:,}; about {estimated_bytes(n_waypoints, n_methods) / 2**30:.1f} GiB)"
    )
