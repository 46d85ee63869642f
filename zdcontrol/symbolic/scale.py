"""Zero relative to the scale of the data a number came from.

A model written with floats (a realization from ``control.ss``, a modal
transform, measured parameters) carries each number to about one unit in the
last place (ulp, ``2**-52`` relative). A coupling such as ``C B`` that is zero
for the exact system comes out as ``8e-17`` from the rounded numbers: it is
not structure. What a value may be, for data that precise, is told by its
*scale*: how much the value moves when the model's numbers move, per unit of
relative change,

``scale = sum_i |a_i dv/da_i|``

over every number ``a_i`` of the model (the float coefficients of ``f``, ``G``,
``h`` and the parameter values; exact integers and rationals do not move):
for ``C B = sum_j c_j b_j`` it is ``2 sum_j |c_j b_j|``, twice the size of the
products that were summed, and for ``C A^k B`` it sums the products along
the whole chain. It is measured by moving the numbers (finite differences of
relative size ``STEP``, one number at a time up to :data:`GROUPS` numbers, in
seeded random-sign groups beyond). A value is *zero relative to its scale* when
``|v| <= TOLERANCE * scale`` with ``TOLERANCE = 512`` ulps (``1.1e-13``): the
rounding of the data moves a value by a few ulps of its scale per product and
sum on its way (measured: under 50 ulps for realizations of order up to six
in random orthogonal or modal coordinates), while a coupling that data of 16
digits determine to even three digits is above ``1e-13`` of its scale. A
value with no scale (exact data) is zero only if it is exactly zero.

The numeric helpers for linear maps (:func:`markov_scale`,
:func:`relative_rank`) apply the same rule to Jacobians, where the
sensitivities have a closed form.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp
from numpy.typing import ArrayLike

from ..base.docstrings import FIELDS, shared

__all__ = [
    "TOLERANCE",
    "ULPS",
    "Smallness",
    "chain_scale",
    "first_coupling",
    "lift_floats",
    "markov_scale",
    "perturbations",
    "relative_rank",
    "smallness",
    "typical_size",
]

#: One unit in the last place of a float, relative.
EPS = float(np.finfo(float).eps)
#: How many ulps of its scale a value may be and still be rounding.
ULPS = 512
#: ``ULPS * EPS``: a value at most this fraction of its scale is zero.
TOLERANCE = ULPS * EPS
#: Below this fraction of its scale a kept value is reported as ill-determined.
ILL_DETERMINED = 1e-8

#: Relative size of the finite perturbation of the data (a power of 2, so the
#: perturbed numbers are exact).
STEP = 2.0**-20
#: At most this many groups of numbers are moved one group at a time; with
#: fewer numbers than this, each number is moved alone and the scale is exact.
GROUPS = 16
_SEED = 20231605


def lift_floats(exprs: Sequence[sp.Expr]) -> tuple[list[sp.Expr], dict]:
    """Give every float occurrence its own symbol, so it can move alone.

    Floats in exponents stay (they are structure, not data).

    Parameters
    ----------
    exprs : sequence of sympy.Expr

    Returns
    -------
    lifted : list of sympy.Expr
        The expressions with each float occurrence replaced by a new
        ``Dummy``.
    floats : dict of sympy.Dummy to float
        The value of each, in order of appearance.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> lifted, floats = lift_floats([0.5 * x**2.0 + 0.5])
    >>> sorted(floats.values()), lifted[0].subs(floats) == 0.5 * x**2.0 + 0.5
    ([0.5, 0.5], True)
    """
    floats: dict = {}

    def lift(expr):
        if isinstance(expr, sp.Float):
            dummy = sp.Dummy(f"a{len(floats)}", real=True)
            floats[dummy] = float(expr)
            return dummy
        if not expr.args or not isinstance(expr, sp.Expr):
            return expr
        if isinstance(expr, sp.Pow):
            return sp.Pow(lift(expr.base), expr.exp)
        return expr.func(*(lift(a) for a in expr.args))

    return [lift(sp.sympify(e)) for e in exprs], floats


def perturbations(params: dict, floats: dict) -> list[dict]:
    """The model's numbers moved by ``STEP``, one group at a time.

    Each parameter moves alone; the float occurrences are dealt into at most
    :data:`GROUPS` groups that move together with seeded random signs. Each
    move multiplies its numbers by ``1 + STEP`` or ``1 - STEP`` and leaves the
    others. With each number alone, ``sum_g |v(move g) - v| / STEP`` is
    ``sum_i |a_i dv/da_i|``, the scale.

    Parameters
    ----------
    params : dict of sympy.Symbol to float
        Parameter values.
    floats : dict of sympy.Symbol to float
        The lifted float occurrences (:func:`lift_floats`).

    Returns
    -------
    list of dict
        Per move, the values of every number (moved or not), parameters
        first (by name), then the groups of floats.

    Examples
    --------
    >>> import sympy as sp
    >>> k, a = sp.symbols("k a")
    >>> moves = perturbations({k: 4.0}, {a: 2.0})
    >>> [(m[k] / 4.0 - 1, m[a] / 2.0 - 1) for m in moves]
    [(9.5367431640625e-07, 0.0), (0.0, 9.5367431640625e-07)]
    """
    rng = random.Random(_SEED)
    base = {**params, **floats}
    groups = [[p] for p in sorted(params, key=lambda s: s.name)]
    count = min(len(floats), GROUPS)
    items = list(floats)
    groups += [items[g::count] for g in range(count)]
    moves = []
    for group in groups:
        moved = dict(base)
        for item in group:
            moved[item] = base[item] * (1.0 + STEP * rng.choice((-1.0, 1.0)))
        moves.append(moved)
    return moves


@shared(fields=FIELDS)
@dataclass(frozen=True)
class Smallness:
    """How small a value is relative to its scale, over sample points.

    Made by :func:`smallness`.

    %(fields)s
    value : float
        The largest ``|v|`` over the points.
    scale : float
        The scale at the point of the largest ratio (0 for exact data).
    ratio : float
        The largest ``|v| / scale`` over the points (``inf`` where the value is
        non-zero and has no scale; 0 where both are 0).
    zero : bool
        ``ratio <= TOLERANCE``.
    """

    value: float
    scale: float
    ratio: float
    zero: bool

    def describe(self, what: str) -> str:
        """The verdict in words, for a statement.

        Parameters
        ----------
        what : str
            The name of the value, e.g. ``"L_G L_f h"``.

        Returns
        -------
        str

        Examples
        --------
        >>> small = Smallness(8.3e-17, 1.4, 5.9e-17, True)
        >>> small.describe("L_G h")  # doctest: +ELLIPSIS
        'L_G h = 8.3e-17, zero relative to its data scale 1.4 (ratio 5.9e-17 ...
        """
        ratio = f"ratio {self.ratio:.2g}"
        if self.zero:
            return (
                f"{what} = {self.value:.2g}, zero relative to its data scale "
                f"{self.scale:.2g} ({ratio} <= {TOLERANCE:.2g}, {ULPS} ulps): "
                "treated as 0"
            )
        digits = max(0, int(np.floor(np.log10(self.ratio / EPS))))
        return (
            f"{what} = {self.value:.2g} is only {self.ratio:.2g} of its data "
            f"scale {self.scale:.2g}: kept as a coupling, but the model's numbers "
            f"determine it to about {digits} digit(s)"
        )


def smallness(values: Sequence[float], scales: Sequence[float]) -> Smallness:
    """Compare values with their scales, point by point.

    Parameters
    ----------
    values : sequence of float
        The value at each sample point.
    scales : sequence of float
        Its scale at the same points.

    Returns
    -------
    Smallness

    Examples
    --------
    >>> smallness([8.3e-17, -4e-17], [1.4, 1.1]).zero
    True
    >>> smallness([1e-20], [0.0]).zero  # exact data: only 0 is zero
    False
    """
    worst, at_value, at_scale = 0.0, 0.0, 0.0
    for v, s in zip(values, scales, strict=True):
        size = abs(float(v))
        if size == 0.0:
            continue
        ratio = size / s if s > 0 else float("inf")
        if ratio >= worst:
            worst, at_value, at_scale = ratio, size, float(s)
    largest = max((abs(float(v)) for v in values), default=0.0)
    return Smallness(max(largest, at_value), at_scale, worst, bool(worst <= TOLERANCE))


def typical_size(values: ArrayLike) -> float:
    """The typical size of a quantity: the median of its finite magnitudes.

    The one notion of a quantity's size over the model's sample states:
    the guards' defaults (``tol``, ``umax`` of the ZD laws) and the sampled
    verdicts compare with it.

    Parameters
    ----------
    values : array_like of float
        The quantity at the sample states (non-finite values are left out).

    Returns
    -------
    float
        The median of the finite ``|v|``; 0.0 when there is none.

    Examples
    --------
    >>> typical_size([-3.0, 1e-9, float("nan"), 2.0])
    2.0
    """
    finite = np.abs(np.asarray(values, dtype=float).ravel())
    finite = finite[np.isfinite(finite)]
    return float(np.median(finite)) if finite.size else 0.0


def markov_scale(A, B, c, k: int) -> np.ndarray:
    """The scale of ``c A^k B``: its sensitivities to every entry, summed.

    ``sum_i |a_i d(c A^k B)/d a_i|`` over the entries ``a_i`` of ``c``, ``A``
    and ``B``: ``|c| |A^k B| + |c A^k| |B| + sum_m |c A^m| |A| |A^(k-1-m) B|``.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    c : array_like, shape (n,)
    k : int
        The power, ``>= 0``.

    Returns
    -------
    numpy.ndarray, shape (m,)
        One scale per column of ``B``.

    Examples
    --------
    >>> import numpy as np
    >>> markov_scale(np.eye(2), np.array([[1.0], [1.0]]), np.array([1.0, -1.0]), 0)
    array([4.])
    """
    A, c = np.asarray(A, dtype=float), np.asarray(c, dtype=float)
    rows = [c]
    for _ in range(k):
        rows.append(rows[-1] @ A)
    return chain_scale(A, B, rows)


def chain_scale(A, B, rows) -> np.ndarray:
    """The scale of ``rows[k] B`` where ``rows[m+1] = rows[m] A``.

    :func:`markov_scale` with the rows ``c A^m`` given: for a nonlinear
    model, the gradients of ``L_f^m h`` at a state, with ``A``, ``B`` the
    Jacobians there (the local linear chain).

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    rows : sequence of array_like, shape (n,)
        ``c, c A, ..., c A^k``.

    Returns
    -------
    numpy.ndarray, shape (m,)

    Examples
    --------
    >>> import numpy as np
    >>> chain_scale(np.eye(2), np.array([[1.0], [1.0]]), [np.array([1.0, -1.0])])
    array([4.])
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    rows = [np.asarray(r, dtype=float) for r in rows]
    k = len(rows) - 1
    right = [B]
    for _ in range(k):
        right.append(A @ right[-1])
    scale = np.abs(rows[0]) @ np.abs(right[k]) + np.abs(rows[k]) @ np.abs(B)
    for m in range(k):
        scale = scale + np.abs(rows[m]) @ np.abs(A) @ np.abs(right[k - 1 - m])
    return np.atleast_1d(scale)


def first_coupling(A, B, c) -> int | None:
    """The first ``k`` with ``c A^k B`` not zero relative to its scale.

    An entry counts as zero when it is at most ``TOLERANCE`` times its
    :func:`markov_scale`: the relative degree of the linear map minus one.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    c : array_like, shape (n,)

    Returns
    -------
    int or None
        None if ``c A^k B`` is zero for every ``k < n``.

    Examples
    --------
    ``c B = 0.1*0.1 + 0.1*0.2 - 0.1*0.3`` is ``6.9e-18``, rounding:

    >>> import numpy as np
    >>> A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, -2.0, -3.0]])
    >>> B, c = np.array([[0.1], [0.2], [-0.3]]), np.array([0.1, 0.1, 0.1])
    >>> (c @ B).item(), first_coupling(A, B, c)
    (6.938893903907228e-18, 1)
    """
    A, B, c = (np.asarray(M, dtype=float) for M in (A, B, c))
    row = c.copy()
    for k in range(A.shape[0]):
        value = np.abs(row @ B)
        if np.any(value > TOLERANCE * markov_scale(A, B, c, k)):
            return k
        row = row @ A
    return None


def relative_rank(M, S) -> int:
    """The rank of ``M`` whose entries are known to ``TOLERANCE * S``.

    Singular values at most ``TOLERANCE * ||S||_2`` (a bound on the spectral
    norm of any perturbation within those entrywise limits) count as zero;
    the usual floating-point threshold of :func:`numpy.linalg.matrix_rank`
    applies as well.

    Parameters
    ----------
    M : array_like, shape (p, m)
    S : array_like, shape (p, m)
        Entrywise scales (0 for exact entries).

    Returns
    -------
    int

    Examples
    --------
    >>> import numpy as np
    >>> relative_rank([[1.0, 1.0], [1.0, 1.0 + 1e-16]], np.ones((2, 2)))
    1
    """
    M = np.asarray(M, dtype=float)
    S = np.abs(np.asarray(S, dtype=float))
    if M.size == 0:
        return 0
    sigma = np.linalg.svd(M, compute_uv=False)
    floor = max(
        TOLERANCE * float(np.linalg.norm(S, 2)),
        float(sigma.max(initial=0.0)) * max(M.shape) * EPS,
    )
    return int(np.sum(sigma > floor))
