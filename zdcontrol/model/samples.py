"""Sampling a real expression over the state space, honestly reported.

When no proof is found, an expression is evaluated at seeded sample states:
uniform ones in boxes of half-width 4 and 40, log-uniform magnitudes from
``1e-9`` to ``1e9`` (models scaled in their states), a lattice of multiples of
``pi/2`` and the origin. A sign change of a continuous expression proves a
zero; so does a sample state where the expression is exactly zero (checked
exactly, never by a rounded value). Otherwise the statement says what the
sample showed, and nothing it contradicts.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..base.docstrings import FIELDS, shared
from ..symbolic.display import shown
from ..symbolic.lie import _SEED, is_zero
from ..symbolic.names import lambdify
from ..symbolic.regularity import CONTINUOUS
from ..symbolic.scale import typical_size

__all__ = ["Sample", "sample", "sample_zero"]


def continuous(expr: sp.Expr) -> bool:
    """Whether ``expr`` is continuous on the whole real state space.

    Parameters
    ----------
    expr : sympy.Expr

    Returns
    -------
    bool
        True for sums and products of non-negative integer powers and the
        functions continuous on the real line (``sin``, ``exp``, ``Abs``...).

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> continuous(sp.sin(x) * x**2), continuous(1 / x)
    (True, False)
    """
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Pow):
            if not (node.exp.is_Integer and node.exp >= 0):
                return False
        elif isinstance(node, sp.Function) and not isinstance(node, CONTINUOUS):
            return False
    return True


@shared(fields=FIELDS)
@dataclass(frozen=True)
class Sample:
    """What an expression does at the sample states.

    Returned by :func:`sample`; its numbers decide the Case of a term too big
    to decide symbolically (:mod:`zdcontrol.model.cases`).

    %(fields)s
    count : int
        Sample states where it has a finite real value.
    low, high : float
        Its smallest and largest value there.
    nearest : tuple of float
        The state of smallest ``|value|``.
    nearest_value : float
        The value there.
    zero_at : tuple or None
        A sample state where it is exactly zero (exact coordinates), if any.
    """

    count: int
    low: float
    high: float
    nearest: tuple
    nearest_value: float
    zero_at: tuple | None

    @property
    def sign_change(self) -> bool:
        """Whether both signs were seen."""
        return self.count > 0 and self.low < 0 < self.high


def _lattice(n: int) -> list[tuple]:
    steps = (0, sp.pi / 2, sp.pi, -sp.pi / 2)
    if n <= 3:
        return list(itertools.product(steps, repeat=n))
    rng = np.random.default_rng(_SEED)
    return [tuple(steps[i] for i in rng.integers(0, 4, n)) for _ in range(64)]


def _points(n: int, count: int) -> tuple[np.ndarray, list[tuple]]:
    rng = np.random.default_rng(_SEED)
    uniform = count - 100 - 100
    magnitudes = 10.0 ** rng.uniform(-9, 9, (100, n))
    signs = rng.choice((-1.0, 1.0), (100, n))
    exact = [tuple(sp.S.Zero for _ in range(n)), *_lattice(n)]
    numeric = np.concatenate(
        [
            rng.uniform(-4, 4, (uniform * 4 // 5, n)),
            rng.uniform(-40, 40, (uniform - uniform * 4 // 5, n)),
            magnitudes * signs,
            rng.uniform(-1, 1, (100, n)) * 1e-3,
            np.array([[float(v) for v in p] for p in exact]),
        ]
    )
    return numeric, exact


def sample(expr: sp.Expr, xs: list, count: int = 500) -> Sample:
    """Evaluate ``expr`` at about ``count`` seeded sample states (and the
    origin and a lattice of multiples of ``pi/2``).

    Parameters
    ----------
    expr : sympy.Expr
        In the states ``xs`` only.
    xs : list of sympy.Symbol
    count : int, default 500

    Returns
    -------
    Sample

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> s = sample(sp.sin(x1)**2 + x2**2, [x1, x2])
    >>> s.zero_at, s.low >= 0
    ((0, 0), True)
    """
    n = len(xs)
    numeric, exact = _points(n, max(count, 300))
    function = lambdify(xs, expr, "numpy")
    with np.errstate(all="ignore"):
        try:
            values = np.asarray(function(*numeric.T), dtype=complex)
        except (ArithmeticError, ValueError, TypeError):
            values = np.full(len(numeric), np.nan, dtype=complex)
    values = np.broadcast_to(values, (len(numeric),))
    ok = np.isfinite(values) & (np.abs(values.imag) <= 1e-12 * np.abs(values.real))
    real = np.where(ok, values.real, np.nan)
    if not ok.any():
        return Sample(0, np.nan, np.nan, (), np.nan, None)
    nearest = int(np.nanargmin(np.abs(real)))
    typical = typical_size(real)
    zero_at = None
    for i, point in enumerate(exact):
        j = len(numeric) - len(exact) + i
        if ok[j] and abs(real[j]) <= 1e-9 * typical:
            value = expr.xreplace(dict(zip(xs, point, strict=True)))
            if is_zero(value) is True:
                zero_at = point
                break
    return Sample(
        int(ok.sum()),
        float(np.nanmin(real)),
        float(np.nanmax(real)),
        tuple(float(v) for v in numeric[nearest]),
        float(real[nearest]),
        zero_at,
    )


def _state(xs: list, point: tuple) -> str:
    return ", ".join(f"{x} = {v:.3g}" for x, v in zip(xs, point, strict=True))


def sample_zero(f: sp.Expr, xs: list) -> tuple[str, list, str]:
    """Decide ``f = 0`` from samples when no proof was found.

    Parameters
    ----------
    f : sympy.Expr
    xs : list of sympy.Symbol

    Returns
    -------
    verdict : {"vanishes", "unknown"}
    conditions : list
        ``[Eq(f, 0)]`` (the implicit zero set).
    reason : str
        What the sample showed, in words.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> sample_zero(sp.exp(x1) * x2 - sp.sin(x1 * x2), [x1, x2])[0]
    'vanishes'
    """
    implicit = [sp.Eq(f, 0, evaluate=False)]
    s = sample(f, xs)
    if s.zero_at is not None:
        state = ", ".join(f"{x} = {v}" for x, v in zip(xs, s.zero_at, strict=True))
        return "vanishes", implicit, f"{shown(f)} = 0 at the sample state {state}"
    if s.sign_change and continuous(f):
        return "vanishes", implicit, f"{shown(f)} is continuous and takes both signs"
    if s.count == 0:
        return (
            "unknown",
            implicit,
            f"{shown(f)} could not be evaluated at the sample states",
        )
    if s.sign_change:
        what = "takes both signs but has poles, so this shows no zero"
    elif s.low > 0 or s.high < 0:
        what = f"is {'positive' if s.low > 0 else 'negative'} there"
    else:
        what = "keeps one sign there but reaches 0 to rounding"
    return (
        "unknown",
        implicit,
        f"at {s.count} sample states {shown(f)} {what} (nearest to 0: "
        f"{s.nearest_value:.3g} "
        f"at {_state(xs, s.nearest)})",
    )
