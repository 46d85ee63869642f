"""How a run ends: :class:`RunOutcome`, and the errors that end a run.

Every backend builds its singularity, divergence and non-finite errors
here, so that one error kind has one wording.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..exceptions import (
    DivergenceError,
    SingularityError,
)

__all__ = ["STATUSES", "RunOutcome", "RunStatus"]

RunStatus = Literal["ok", "diverged", "singular", "solver failure"]


"""The four ways a run ends.

``"ok"``: the solver reached the last sample. ``"diverged"``: a state, output
or input left the divergence bound. ``"singular"``: a controller's law divided
by (almost) zero. ``"solver failure"``: the integrator stopped (step size too
small, non-finite right-hand side, ...).
"""


STATUSES: tuple[str, ...] = ("ok", "diverged", "singular", "solver failure")


@dataclass(frozen=True)
class RunOutcome:
    """The end of one simulation run.

    Parameters
    ----------
    status : {"ok", "diverged", "singular", "solver failure"}
        How the run ended.
    t_stop : float
        The time the run stopped: the last sample time for ``"ok"``, else the
        time of the failure.
    message : str, default ""
        What happened, in words (empty for ``"ok"``).
    error : Exception or None, default None
        The zdcontrol exception describing the failure, when there is one.

    Examples
    --------
    >>> RunOutcome("ok", 20.0).ok
    True
    >>> RunOutcome("diverged", 2.98, "|u| > 1e3").ok
    False
    """

    status: RunStatus
    t_stop: float
    message: str = ""
    error: Exception | None = None

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"unknown status {self.status!r}; one of {STATUSES}")

    @classmethod
    def from_error(cls, error: Exception) -> RunOutcome:
        """The outcome of a run stopped by a zdcontrol error.

        Parameters
        ----------
        error : Exception
            A :class:`~zdcontrol.SingularityError` ("singular"), a
            :class:`~zdcontrol.DivergenceError` ("diverged") or another
            :class:`~zdcontrol.SimulationError` ("solver failure"); its ``t``
            is the stop time (NaN when unknown).

        Returns
        -------
        RunOutcome

        Examples
        --------
        >>> from zdcontrol.exceptions import DivergenceError
        >>> RunOutcome.from_error(DivergenceError("|x1| > 1e3", t=2.5)).status
        'diverged'
        """
        from ..exceptions import DivergenceError, SingularityError

        status: RunStatus
        if isinstance(error, SingularityError):
            status = "singular"
        elif isinstance(error, DivergenceError):
            status = "diverged"
        else:
            status = "solver failure"
        t = getattr(error, "t", None)
        return cls(status, float("nan") if t is None else float(t), str(error), error)

    @property
    def ok(self) -> bool:
        """Whether the run reached its last sample (``status == "ok"``)."""
        return self.status == "ok"


def format_state(x) -> str:
    """A state vector for an error message (6 digits; "unknown" for None).

    Parameters
    ----------
    x : array_like or None
        The state.

    Returns
    -------
    str
    """
    if x is None:
        return "unknown"
    return np.array2string(np.asarray(x, dtype=float), precision=6)


def divergence_error(name, label, value, t, x, bound) -> DivergenceError:
    """The error of a run whose signal ``label`` left the divergence bound.

    Parameters
    ----------
    name : str
        The loop's name.
    label : str
        The state or output.
    value : float
        Its value.
    t : float
        The time.
    x : array_like
        The loop state then.
    bound : float
        The divergence bound.

    Returns
    -------
    DivergenceError
    """
    return DivergenceError(
        f"{name}: |{label}| = {abs(value):.4g} exceeded the divergence bound "
        f"{bound:g} at t = {t:.6g} (x = {format_state(x)}); the loop diverges: "
        "check the gains and the initial state, or raise divergence_bound",
        t=t,
        x=x,
    )


#: The advice of a guard that does not know its model's Case.
GENERAL_ADVICE = (
    "Start away from where it vanishes, loosen the guard (tol=, umax=), or use a "
    "law that does not divide by it (zgd_controller, regularized_zd_controller)."
)


def singularity_error(
    block: str,
    description: str,
    tol: float,
    max_ratio: float,
    t: float,
    x,
    value,
    *,
    advice: str = "",
) -> SingularityError:
    """The error raised when a guard of a block trips (for every backend).

    Parameters
    ----------
    block : str
        Name of the block.
    description, tol, max_ratio, advice
        Those of the :class:`~zdcontrol.Guard` that tripped (an empty
        ``advice`` gives :data:`GENERAL_ADVICE`).
    t : float
        Time.
    x : array_like
        Plant state seen by the block.
    value : float
        The divisor's value.

    Returns
    -------
    SingularityError

    Examples
    --------
    >>> err = singularity_error("zd", "det A", 1e-6, 1e6, 0.5, [0.0, 1.0], 1e-9)
    >>> str(err).split(";")[0]
    'zd: det A = 1.000e-09 fell below the tolerance 1e-06 at t = 0.5 (x = [0. 1.])'
    """
    reason = (
        f"fell below the tolerance {tol:g}"
        if not abs(value) >= tol
        else f"makes the law exceed {max_ratio:g} in magnitude"
    )
    return SingularityError(
        f"{block}: {description} = {value:.3e} {reason} at t = {t:.6g} "
        f"(x = {np.array2string(np.asarray(x, dtype=float), precision=6)}); the "
        f"control law divides by it. {advice or GENERAL_ADVICE}",
        t=t,
        x=x,
        tol=tol,
        value=value,
    )
