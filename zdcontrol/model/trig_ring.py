"""Polynomials in ``cos q_j, sin q_j`` reduced by ``sin^2 + cos^2 = 1``.

The symbolic robot dynamics (:mod:`zdcontrol.model.urdf_symbolic`) are
polynomials in the cosines and sines of the revolute joint angles, the
prismatic joint displacements and the joint rates. :class:`TrigRing` does
their arithmetic in sympy's sparse polynomial rings (much faster than
expression trees) and keeps every result in the normal form modulo the ideal
``(s_j^2 + c_j^2 - 1)``: no power of ``s_j`` above 1 (the polynomials
``s_j^2 + c_j^2 - 1`` form a Groebner basis for the lexicographic order with
the sines first, so the remainder is unique). Matrices are lists of rows.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sympy as sp
from sympy.polys.domains import RR
from sympy.polys.rings import ring

__all__ = ["TrigRing"]

#: Entries of the URDF's numbers below this are rounding residue (set to 0).
_TINY = 1e-15


class TrigRing:
    """The ring of a chain: sines and cosines of its revolute joints.

    Parameters
    ----------
    q : sequence of sympy.Symbol
        The joint coordinates.
    revolute : sequence of bool
        Per joint, revolute (angle) or prismatic (displacement).
    rates : sequence of sympy.Symbol, optional
        Further polynomial variables (the joint rates), kept as they are.

    Examples
    --------
    >>> import sympy as sp
    >>> a, b = sp.symbols("a b", real=True)
    >>> R = TrigRing([a, b], [True, False])
    >>> c, s = R.cos(0), R.sin(0)
    >>> R.expr(R.reduce(s**2 + c**2 + R.coordinate(1)))
    b + 1
    >>> R.expr(R.diff(s * c, 0))
    2*cos(a)**2 - 1
    """

    def __init__(
        self,
        q: Sequence[sp.Symbol],
        revolute: Sequence[bool],
        rates: Sequence[sp.Symbol] = (),
    ):
        self.q = tuple(q)
        self.revolute = tuple(revolute)
        rev = [j for j, r in enumerate(revolute) if r]
        pri = [j for j, r in enumerate(revolute) if not r]
        names = (
            [f"s{j}" for j in rev]
            + [f"c{j}" for j in rev]
            + [f"d{j}" for j in pri]
            + [f"r{k}" for k in range(len(rates))]
        )
        self.ring, *gens = ring(names, RR)
        count = len(rev)
        self._sin = dict(zip(rev, gens[:count], strict=True))
        self._cos = dict(zip(rev, gens[count : 2 * count], strict=True))
        self._disp = dict(zip(pri, gens[2 * count : 2 * count + len(pri)], strict=True))
        self._rates = tuple(gens[2 * count + len(pri) :])
        self._ideal = [self._sin[j] ** 2 + self._cos[j] ** 2 - 1 for j in rev]
        images = (
            [sp.sin(q[j]) for j in rev]
            + [sp.cos(q[j]) for j in rev]
            + [q[j] for j in pri]
            + list(rates)
        )
        self._images = images

    # -- elements -------------------------------------------------------------
    def sin(self, j: int):
        """``sin q_j``."""
        return self._sin[j]

    def cos(self, j: int):
        """``cos q_j``."""
        return self._cos[j]

    def coordinate(self, j: int):
        """The displacement ``q_j`` of a prismatic joint."""
        return self._disp[j]

    def rate(self, k: int):
        """The ``k``-th rate variable."""
        return self._rates[k]

    def number(self, value: float):
        """A constant (values below 1e-15 in magnitude are 0)."""
        value = float(value)
        return self.ring(0.0 if abs(value) < _TINY else value)

    def matrix(self, array) -> list[list]:
        """A constant matrix (or column, for a 1-D array) from numbers."""
        values = np.asarray(array, dtype=float)
        if values.ndim == 1:
            values = values[:, None]
        return [[self.number(v) for v in row] for row in values]

    # -- arithmetic -----------------------------------------------------------
    def reduce(self, p):
        """The normal form of ``p`` (no ``s_j^2``)."""
        return p.rem(self._ideal) if self._ideal else p

    def diff(self, p, j: int):
        """``dp/dq_j`` (``dc/dq = -s``, ``ds/dq = c`` for a revolute joint)."""
        if not self.revolute[j]:
            return p.diff(self._disp[j])
        c, s = self._cos[j], self._sin[j]
        return self.reduce(c * p.diff(s) - s * p.diff(c))

    def matmul(self, A: list[list], B: list[list]) -> list[list]:
        """``A B``, reduced."""
        columns = list(zip(*B, strict=True))
        return [
            [
                self.reduce(
                    sum((a * b for a, b in zip(row, col, strict=True)), self.ring.zero)
                )
                for col in columns
            ]
            for row in A
        ]

    @staticmethod
    def add(A: list[list], B: list[list]) -> list[list]:
        """``A + B``."""
        return [
            [a + b for a, b in zip(ra, rb, strict=True)]
            for ra, rb in zip(A, B, strict=True)
        ]

    @staticmethod
    def transpose(A: list[list]) -> list[list]:
        """``A^T``."""
        return [list(col) for col in zip(*A, strict=True)]

    def skew(self, p: list[list]) -> list[list]:
        """The cross-product matrix ``[p]x`` of a 3-column."""
        x, y, z = (row[0] for row in p)
        zero = self.ring.zero
        return [[zero, -z, y], [z, zero, -x], [-y, x, zero]]

    def adjugate_determinant(self, M: list[list]) -> tuple[list[list], object]:
        """``adj(M)`` and ``det M`` by cofactors (division-free, reduced).

        The minors are computed once each (Laplace expansion along the first
        rows of each minor, memoized by column set).
        """
        n = len(M)
        memo: dict[tuple, object] = {}

        def minor(rows: tuple, cols: tuple):
            key = (rows, cols)
            if key not in memo:
                if not rows:
                    memo[key] = self.ring.one
                else:
                    first, rest = rows[0], rows[1:]
                    total = self.ring.zero
                    for k, col in enumerate(cols):
                        if M[first][col]:
                            sub = minor(rest, cols[:k] + cols[k + 1 :])
                            term = M[first][col] * sub
                            total = total - term if k % 2 else total + term
                    memo[key] = self.reduce(total)
            return memo[key]

        every = tuple(range(n))
        det = minor(every, every)
        adj = [[self.ring.zero] * n for _ in range(n)]
        for i, j in ((i, j) for i in range(n) for j in range(n)):
            rows = tuple(r for r in every if r != j)
            cols = tuple(c for c in every if c != i)
            value = minor(rows, cols)
            adj[i][j] = -value if (i + j) % 2 else value
        return adj, det

    # -- cleaning and conversion ---------------------------------------------
    @staticmethod
    def chop(entries: list, relative: float) -> list:
        """Drop the coefficients below ``relative`` times the largest of ``entries``."""
        scale = max((abs(float(c)) for p in entries for c in p.values()), default=0.0)
        if scale == 0.0:
            return list(entries)
        tol = relative * scale
        return [
            p.ring.from_dict({m: c for m, c in p.items() if abs(float(c)) >= tol})
            for p in entries
        ]

    def expr(self, p) -> sp.Expr:
        """``p`` as an expression in ``sin q_j, cos q_j``, ``q_j`` and the rates."""
        terms = []
        for monom, coeff in p.items():
            value = float(coeff)
            number = sp.Integer(int(value)) if value.is_integer() else sp.Float(value)
            factors = (x**e for x, e in zip(self._images, monom, strict=True) if e)
            terms.append(sp.Mul(number, *factors))
        return sp.Add(*terms)
