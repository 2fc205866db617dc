"""One family of typed errors for the whole toolkit.

Every error the package raises on purpose derives from :class:`SsrmsCompareError`, so a
caller (the command line, a notebook) can catch one class and print one clear line.
"""

from __future__ import annotations


class SsrmsCompareError(Exception):
    """Base class of every error raised on purpose by ``ssrms_compare``."""


class InvalidInputError(SsrmsCompareError, ValueError):
    """An argument has the wrong shape, a non-finite value or is out of its domain."""


class ModelError(SsrmsCompareError):
    """A robot model cannot be loaded (missing file, unknown frame, bad URDF)."""


class UnknownMethodError(SsrmsCompareError, KeyError):
    """A method name is not in the registry."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable.
        return str(self.args[0]) if self.args else ""


class UnknownOptionError(SsrmsCompareError, TypeError):
    """A method was given an option it does not have."""


class MethodNotApplicableError(SsrmsCompareError):
    """A method cannot run on this robot (e.g. IK-HAN on a non-SSRMS arm)."""


class SolverNotInstalledError(SsrmsCompareError, ImportError):
    """An optional backend (QP solver, Pink) is not installed; the message names the extra."""


class UnreachableTargetError(SsrmsCompareError):
    """A target pose has no inverse kinematics solution."""


class ConfigError(SsrmsCompareError):
    """An experiment configuration is malformed; the message names file, key and value."""


class SolverError(SsrmsCompareError):
    """A third-party solver (OSQP, a LAPACK routine...) failed; the message is the solver's."""


class PublishConflictError(SsrmsCompareError):
    """A result could not be put in place: its destination changed while it was computed.

    The message names the destination and where the new result was kept instead.
    """


class WorkerDiedError(SsrmsCompareError):
    """A worker process of a pool died (killed, out of memory) while it held a task."""
