"""The ZD design parameters: the lambdas and the coefficients of eq. (5).

One checker (:func:`check_lambdas`) for one output or several, and one
formula (:func:`zd_coefficients`, exact elementary symmetric polynomials).
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from fractions import Fraction

import numpy as np

from ..base.validation import check_int
from ..exceptions import ArgumentTypeError, DesignError

__all__ = ["check_lambdas", "zd_coefficients"]


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _scalar(value):
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return value[()]
    return value


def _refuse(lambdas, p: int) -> ArgumentTypeError:
    what = "a sequence of them" if p == 1 else "one sequence per output"
    hint = "5 or (5, 5)" if p == 1 else "5 or [(5, 5), (5, 5)]"
    text = (
        f"lambdas must be a positive number or {what}, got "
        f"{type(lambdas).__name__} {lambdas!r}"
    )
    if isinstance(lambdas, str | bytes):
        text += f"; write {hint}, not a string"
    return ArgumentTypeError(text)


def _groups(lambdas, p: int) -> list:
    """One item per output: a number or a flat sequence."""
    lambdas = _scalar(lambdas)
    if _is_real(lambdas):
        return [lambdas] * p
    if isinstance(lambdas, str | bytes) or not isinstance(
        lambdas, Sequence | np.ndarray
    ):
        raise _refuse(lambdas, p)
    if p == 1:
        return [lambdas]
    items = list(lambdas)
    if len(items) != p:
        raise DesignError(
            f"got {len(items)} lambda group(s) for {p} outputs: give one sequence "
            "per output, e.g. [[5.0, 5.0], [5.0, 5.0]] (or one number per output)"
        )
    return items


def _group(item, count: int, prefix: str, p: int) -> tuple[float, ...]:
    item = _scalar(item)
    if _is_real(item):
        values = [item] * count
    elif isinstance(item, str | bytes) or not isinstance(item, Sequence | np.ndarray):
        raise _refuse(item, p)
    else:
        values = list(item)
    for v in values:
        if not _is_real(v):
            raise ArgumentTypeError(
                f"{prefix}every lambda must be a real number, got "
                f"{type(v).__name__} {v!r} in {item!r}"
            )
    if len(values) != count:
        raise DesignError(
            f"{prefix}got {len(values)} lambda(s) but the ZD polynomial has order "
            f"{count}: give exactly {count} lambdas (or one number, repeated)"
        )
    lams = tuple(float(v) for v in values)
    bad = [v for v in lams if not (np.isfinite(v) and v > 0)]
    if bad:
        raise DesignError(
            f"{prefix}every lambda must be finite and > 0 (they are minus the "
            f"closed-loop error poles); got {bad}"
        )
    return lams


def check_lambdas(lambdas, orders):
    """Check ZD design parameters, for one output or one group per output.

    Parameters
    ----------
    lambdas : real number or sequence
        One number for every order of every output; for one output a flat
        sequence of ``order`` numbers; for ``p`` outputs a sequence of ``p``
        items, each a number (repeated) or a flat sequence of that output's
        order. Python and numpy numbers are accepted; strings, bools and
        complex numbers are not.
    orders : int or sequence of int
        The order of the ZD polynomial (one output), or one order per output.

    Returns
    -------
    tuple
        A tuple of floats for an ``int`` order; a tuple of such tuples, one
        per output, for a sequence of orders.

    Raises
    ------
    ArgumentTypeError
        If ``lambdas`` is not a real number or sequence of them as above.
    DesignError
        On a wrong count of groups or lambdas, or a value that is not finite
        and > 0.

    Examples
    --------
    >>> import numpy as np
    >>> check_lambdas(np.int64(5), 2)
    (5.0, 5.0)
    >>> check_lambdas([3, (4, 5)], (1, 2))
    ((3.0,), (4.0, 5.0))
    >>> check_lambdas("55", 2)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentTypeError: lambdas must be ... got str '55'; ...
    """
    single = isinstance(orders, int | np.integer)
    counts = (int(orders),) if single else tuple(int(r) for r in orders)
    p = len(counts)
    groups = _groups(lambdas, p)
    checked = tuple(
        _group(item, count, "" if p == 1 else f"output {i + 1}: ", p)
        for i, (item, count) in enumerate(zip(groups, counts, strict=True))
    )
    return checked[0] if single else checked


def zd_coefficients(lambdas: Sequence[float], degree: int | None = None) -> tuple:
    """Coefficients ``c_1..c_n`` of the ZD error equation (5).

    ``c_k`` is the ``k``-th elementary symmetric polynomial of the
    ``lambda_i``, so that ``z^n + c_1 z^{n-1} + ... + c_n = prod(z + lambda_i)``
    and the characteristic roots of the error dynamics are ``-lambda_i``. The
    sums of products are exact (rational arithmetic on the floats given),
    rounded once at the end.

    Parameters
    ----------
    lambdas : sequence of float
        The ZD design parameters, all finite and positive (repeated values
        allowed).
    degree : int, optional
        The order the design is for; when given, the number of lambdas must
        equal it (and one number is repeated that often).

    Returns
    -------
    tuple of float
        ``(c_1, ..., c_n)``.

    Raises
    ------
    DesignError
        If the count does not match ``degree``, one number is given without
        ``degree``, a value is not finite and positive, or a coefficient
        exceeds the double range (``lambdas=1e300``).
    ArgumentTypeError
        For lambdas that are not real numbers.

    Examples
    --------
    >>> zd_coefficients([1, 2])
    (3.0, 2.0)
    >>> zd_coefficients(10, degree=4)
    (40.0, 600.0, 4000.0, 10000.0)
    """
    if degree is None:
        scalar = _scalar(lambdas)
        if _is_real(scalar):
            raise DesignError("give one lambda per order, as a sequence")
        if isinstance(scalar, str | bytes) or not isinstance(
            scalar, Sequence | np.ndarray
        ):
            raise _refuse(scalar, 1)
        degree = len(scalar)
        if not degree:
            raise DesignError("at least one lambda is required")
    lams = check_lambdas(lambdas, check_int(degree, "degree", low=0))
    poly = [Fraction(1)]
    for lam in map(Fraction, lams):
        poly = [
            (poly[j] if j < len(poly) else Fraction(0))
            + (lam * poly[j - 1] if j else Fraction(0))
            for j in range(len(poly) + 1)
        ]
    biggest = max(poly[1:], default=Fraction(0))
    if biggest > Fraction(np.finfo(float).max):
        k = poly.index(biggest)
        raise DesignError(
            f"the lambdas {list(lams)} give the coefficient c_{k} of "
            f"prod(s + lambda_i) beyond the double range (about 10^"
            f"{len(str(int(biggest))) - 1}): no simulation could use such a law; "
            "choose lambdas of the loop's time scale (1 to 1e3 for most plants)"
        )
    return tuple(float(c) for c in poly[1:])
