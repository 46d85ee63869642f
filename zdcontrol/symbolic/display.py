"""Expressions shown in statements: readable and of bounded length."""

from __future__ import annotations

import sympy as sp

__all__ = ["cut", "shown"]

#: Expressions longer than this are shown to 4 digits, then cut.
SHOWN = 200
#: Exact numbers with more characters than this are shown to 4 digits.
DIGITS = 12


def cut(text: str, limit: int) -> str:
    """A text of at most about ``limit`` characters: cut, with its full length.

    The one way zdcontrol shortens what it shows (statements, summaries).

    Parameters
    ----------
    text : str
    limit : int
        The longest text kept whole.

    Returns
    -------
    str
        ``text``, or its first ``limit // 2`` characters and its length.

    Examples
    --------
    >>> cut("x" * 10, 6)
    'xxx ... (10 characters)'
    >>> cut("short", 6)
    'short'
    """
    if len(text) <= limit:
        return text
    return f"{text[: limit // 2]} ... ({len(text)} characters)"


def _numbers(expr) -> list[str]:
    items = expr if isinstance(expr, list | tuple) else [expr]
    return [str(r) for e in items for r in sp.sympify(e).atoms(sp.Rational)]


def shown(expr) -> str:
    """A readable form of an expression or a list of conditions.

    Parameters
    ----------
    expr : sympy.Basic or list of sympy.Basic

    Returns
    -------
    str
        As printed if short and its numbers are short; else with numbers to
        4 significant digits; if still longer than :data:`SHOWN` characters,
        cut, with its full length.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> shown(sp.Rational(12345678912345, 10**13) * x)
    '1.235*x'
    >>> shown(sp.Rational(1, 3) * x)
    'x/3'
    """
    text = str(expr)
    if len(text) <= SHOWN and not any(len(n) > DIGITS for n in _numbers(expr)):
        return text
    if isinstance(expr, list | tuple):
        text = str([sp.N(e, 4) for e in expr])
    else:
        text = str(sp.N(expr, 4))
    return cut(text, SHOWN)
