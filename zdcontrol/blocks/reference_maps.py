"""The reference maps of a linear tracking design: the flat and the static one.

The LQR tracker (:mod:`zdcontrol.blocks.baselines`) turns the paths into a
state and input reference ``[x_ref; u_ref]`` by a linear map ``F`` of the
reference signals: the flat map (from ``yd`` and its derivatives, when the
outputs' linear relative degrees add up to ``n``) or the static one (the
steady state for ``yd[0]``). A map that does not exist at the operating
point (a singular matrix) is a :class:`~zdcontrol.exceptions.DesignError`
naming the fix.
"""

from __future__ import annotations

import control as ct
import numpy as np

from ..exceptions import DesignError
from .linearization import linear_degrees

__all__ = ["flat_reference_map"]

#: Machine epsilon: a matrix with a larger condition number than ``1 / _EPS``
#: is singular to the working precision.
_EPS = float(np.finfo(float).eps)


def _flat_map(A, B, C) -> np.ndarray:
    n, m = B.shape
    p = C.shape[0]
    degrees = linear_degrees(A, B, C)
    total = sum(degrees) if degrees else 0
    if degrees is None or total != n:
        shown = (
            f"relative degree {degrees[0] if degrees else None}"
            if p == 1
            else f"relative degrees {degrees}"
        )
        raise DesignError(
            f"the linear model has {shown} < {n} states: y is not a flat output, "
            "so the state reference does not follow from yd (the flat feed-forward "
            "needs sum(r_i) = n; use feedforward='static')"
        )
    if m != p:
        raise DesignError(
            f"the flat feed-forward needs as many inputs as outputs (C_i A^(r_i-1) "
            f"B square); the model has {m} and {p}: use feedforward='static'"
        )
    rows, last, gains = [], [], []
    for c, r in zip(C, degrees, strict=True):
        chain = [c[None, :]]
        for _ in range(r):
            chain.append(chain[-1] @ A)
        rows += chain[:r]
        last.append(chain[r])
        gains.append(chain[r - 1] @ B)
    Tinv = _inverse(np.vstack(rows), "T = [C_i A^k] (k < r_i)")
    Linv = _inverse(np.vstack(gains), "the decoupling matrix [C_i A^(r_i-1) B]")
    low = [
        k + sum(d + 1 for d in degrees[:i])
        for i, r in enumerate(degrees)
        for k in range(r)
    ]
    top = [r + sum(d + 1 for d in degrees[:i]) for i, r in enumerate(degrees)]
    F = np.zeros((n + m, n + p))
    F[:n, low] = Tinv
    F[n:, low] = -Linv @ np.vstack(last) @ Tinv
    F[n:, top] = Linv
    return F


def _inverse(M: np.ndarray, what: str) -> np.ndarray:
    """``M^-1``, refused (:class:`DesignError`) where ``M`` is numerically singular."""
    cond = np.linalg.cond(M)
    if not cond < 1 / _EPS:
        raise DesignError(
            f"{what} of the linear model is singular at the operating point "
            f"(condition number {cond:.3g}): the outputs are not flat there, so the "
            "state reference does not follow from yd (for a robot's frame: a "
            "kinematic singularity, where J loses rank); choose another operating "
            'point (xeq) or use feedforward="static"'
        )
    return np.linalg.inv(M)


def flat_reference_map(lin: ct.StateSpace, noutputs: int = 1) -> np.ndarray:
    """The state and input reference that make the linear model follow ``yd``.

    For a linear model ``dx/dt = A x + B u``, ``y = C x`` whose outputs have
    relative degrees ``r_i`` adding up to ``n`` (the number of states), ``y``
    is a flat output: ``y_i^{(k)} = C_i A^k x`` for ``k < r_i`` and
    ``y_i^{(r_i)} = C_i A^{r_i} x + C_i A^{r_i-1} B u``. With ``T`` the rows
    ``C_i A^k`` and ``L`` the rows ``C_i A^{r_i-1} B``, the reference that
    produces ``yd`` exactly is::

        x_ref = T^{-1} [yd_i, yd_i', ..., yd_i^{(r_i-1)}]_i
        u_ref = L^{-1} ([yd_i^{(r_i)}]_i - [C_i A^{r_i}]_i x_ref)

    (one output: ``T`` is the observability matrix, ``L = C A^{n-1} B``).

    Parameters
    ----------
    lin : control.StateSpace
        The linear model; its first ``noutputs`` outputs are ``y`` (as
        returned by :func:`linearize`).
    noutputs : int, default 1
        How many outputs are tracked.

    Returns
    -------
    numpy.ndarray
        ``F`` of shape ``(n + m, n + p)`` with ``[dx_ref; du_ref] = F @
        [dyd_1, yd_1', ..., yd_1^{(r_1)}, dyd_2, ...]`` in deviations from
        the operating point.

    Raises
    ------
    DesignError
        If the relative degrees add up to less than ``n`` (then ``y`` is not a
        flat output and ``x_ref`` is not determined by ``yd``), or there are
        not as many inputs as outputs.

    Examples
    --------
    A double integrator ``y'' = u``: ``x_ref = (yd, yd')`` and ``u_ref = yd''``.

    >>> import control as ct
    >>> F = flat_reference_map(ct.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0))
    >>> bool(np.array_equal(F, np.eye(3)))
    True
    """
    A, B = np.asarray(lin.A, dtype=float), np.asarray(lin.B, dtype=float)
    return _flat_map(A, B, np.asarray(lin.C, dtype=float)[:noutputs])


def _static_map(A, B, C) -> np.ndarray:
    n, m = B.shape
    p = C.shape[0]
    M = np.block([[A, B], [C, np.zeros((p, m))]])
    rhs = np.vstack([np.zeros((n, p)), np.eye(p)])
    if m != p:
        return np.linalg.lstsq(M, rhs)[0]
    cond = np.linalg.cond(M)
    if not cond < 1 / _EPS:
        raise DesignError(
            "the linear model has a zero at s = 0 ([[A, B], [C, 0]] is singular, "
            f"condition number {cond:.3g}): no static feed-forward exists; choose "
            "another operating point (xeq) or other outputs"
        )
    return np.linalg.solve(M, rhs)
