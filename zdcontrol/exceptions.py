"""Exception classes used throughout zdcontrol.

Every error raised by zdcontrol derives from :class:`ZDControlError` and from
the matching builtin exception, so callers can catch either the library-wide
base class or the builtin they already know (``ValueError``,
``ArithmeticError``, ``RuntimeError``).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "DBZWarning",
    "DesignError",
    "ModelError",
    "ReferenceSignalError",
    "RelativeDegreeError",
    "SimulationError",
    "SingularityError",
    "ZDControlError",
]


class ZDControlError(Exception):
    """Base class of every exception raised by zdcontrol."""


class ModelError(ZDControlError, ValueError):
    """The symbolic model is malformed (shapes, symbols, parameters, affinity)."""


class RelativeDegreeError(ZDControlError, ValueError):
    """The output has no (well-defined) relative degree with respect to the input."""


class DesignError(ZDControlError, ValueError):
    """A controller design parameter is invalid (number or sign of gains, ...)."""


class ReferenceSignalError(ZDControlError, ValueError):
    """A desired path cannot serve as a reference of the requested order."""


class SimulationError(ZDControlError, RuntimeError):
    """The numerical integration of a loop failed.

    Parameters
    ----------
    message : str
        What went wrong.
    t : float, optional
        The last time the solver reached, when known.
    """

    def __init__(self, message: str, t: float | None = None):
        super().__init__(message)
        self.t = t

    def __reduce__(self):
        return (type(self), (str(self), self.t))


class SingularityError(ZDControlError, ArithmeticError):
    """A controller reached a point where its law divides by (almost) zero.

    Parameters
    ----------
    message : str
        Human readable description.
    t : float
        Simulation time at which the singularity was reached.
    x : array_like
        Plant state seen by the controller at that time.
    tol : float
        Tolerance below which the divisor was considered zero.
    value : float
        The divisor's value at ``(t, x)``.
    """

    def __init__(self, message: str, t: float, x, tol: float, value: float):
        super().__init__(message)
        self.t = float(t)
        self.x = np.asarray(x, dtype=float).copy()
        self.tol = float(tol)
        self.value = float(value)

    def __reduce__(self):
        return (type(self), (str(self), self.t, self.x, self.tol, self.value))


class DBZWarning(UserWarning):
    """A control law divides by a term that vanishes somewhere (Case II)."""
