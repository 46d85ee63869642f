"""How a simulation ended: one vocabulary for single runs, studies and sweeps."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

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
        from .exceptions import DivergenceError, SingularityError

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
