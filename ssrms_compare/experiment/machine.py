"""What a measurement ran on: the machine, the package versions and the git commit.

Run manifests (:mod:`ssrms_compare.rundir.files`), the complexity study
(:mod:`ssrms_compare.study.complexity`) and the benchmark scripts record the same facts, so
the report can name the machine and the versions behind every number.
"""

from __future__ import annotations

import functools
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path

import pinocchio as pin

__all__ = ["git_commit", "machine_info", "package_versions"]

#: Key in ``versions`` -> distribution name, for the packages that shape the numbers.
_DISTRIBUTIONS = {
    "coal": "coal",
    "numpy": "numpy",
    "scipy": "scipy",
    "numba": "numba",
    "qpsolvers": "qpsolvers",
    "osqp": "osqp",
    "daqp": "daqp",
    "proxsuite": "proxsuite",
    "pink": "pin-pink",
    "eaik": "eaik",
    "roboticstoolbox": "roboticstoolbox-python",
    "ikpy": "ikpy",
    "example_robot_data": "example-robot-data",
    "matplotlib": "matplotlib",
}


def machine_info() -> dict[str, object]:
    """CPU model, number of cores, Python version and platform of this machine.

    The model is read from ``/proc/cpuinfo``; ``platform.processor()`` (which runs ``uname -p``
    in a child process on Linux) only where that file has none.
    """
    cpu = None
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    if not cpu:
        cpu = platform.processor() or platform.machine()
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def package_versions() -> dict[str, str]:
    """Versions of ssrms_compare, Pinocchio and the installed packages that shape the numbers.

    Packages that are not installed are left out. Read once a process (a new dict each call):
    reading the 16 distributions' metadata took 34 ms, a seventh of a short sweep run.
    """
    return dict(_package_versions())


@functools.cache
def _package_versions() -> dict[str, str]:
    versions = {"ssrms_compare": metadata.version("ssrms_compare"), "pinocchio": pin.__version__}
    for key, distribution in _DISTRIBUTIONS.items():
        try:
            versions[key] = metadata.version(distribution)
        except metadata.PackageNotFoundError:
            continue
    return versions


def git_commit() -> str | None:
    """The commit of the checkout holding this package, ``+dirty`` if tracked files changed.

    ``None`` outside a git checkout (or without git).
    """
    package_dir = Path(__file__).resolve().parents[1]
    try:
        out = subprocess.run(
            ["git", "-C", str(package_dir), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
        commit = out.stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(package_dir), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    if not commit:
        return None
    return f"{commit}+dirty" if dirty else commit


def machine_line(*packages: str) -> str:
    """The CPU, cores, Python and the versions of ``packages``, in one line for benchmarks."""
    info, versions = machine_info(), package_versions()
    shown = ", ".join(f"{name} {versions.get(name, 'not installed')}" for name in packages)
    return f"{info['cpu']}, {info['cores']} cores, Python {info['python']}, {shown}"
