"""The Lie chain of a symbolic model: ``L_f^k h_i`` and ``L_G L_f^k h_i``.

One :class:`LieChain` per model keeps every derivative it has computed, so
the structure analysis, the design record, the laws and the zero dynamics
all read the same expressions.
"""

from __future__ import annotations

import sympy as sp

__all__ = ["LieChain"]


class LieChain:
    """The cached Lie derivatives of ``h_i`` along ``f`` and ``G``.

    Each step of the chain is expanded, except when ``f`` divides by the
    states (a rational field such as ``M(q)^{-1}``, where expanding would
    blow the expressions up); then the sum of the chain rule is kept as it
    is.

    Parameters
    ----------
    states : sequence of sympy.Symbol
    f : sympy.Matrix
        The drift, ``n x 1``.
    G : sympy.Matrix
        The input matrix, ``n x m``.
    outputs : sequence of sympy.Expr
        ``h_1 .. h_p``.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> chain = LieChain([x1, x2], sp.Matrix([x2, -x1]), sp.Matrix([0, 1]), [x1])
    >>> chain.lie(0, 2), chain.coupling(0, 1)
    (-x1, Matrix([[1]]))
    """

    def __init__(self, states, f: sp.Matrix, G: sp.Matrix, outputs):
        self.states, self.f, self.G = tuple(states), f, G
        self.chains = [[sp.expand(h)] for h in outputs]
        self.couplings: dict[tuple[int, int], sp.Matrix] = {}
        self.rational = any(
            isinstance(node, sp.Pow)
            and node.exp.is_negative
            and node.base.has(*self.states)
            for entry in f
            for node in sp.preorder_traversal(entry)
        )
        # only the states that an input drives: the other rows of G are 0
        self.active = [j for j in range(len(self.states)) if any(G.row(j))]

    def lie(self, i: int, k: int) -> sp.Expr:
        """``L_f^k h_i``.

        Parameters
        ----------
        i, k : int
            The output (from 0) and the order.

        Returns
        -------
        sympy.Expr
        """
        chain = self.chains[i]
        while len(chain) <= k:
            last = chain[-1]
            step = sp.Add(
                *(
                    sp.diff(last, x) * fx
                    for x, fx in zip(self.states, self.f, strict=True)
                    if fx != 0 and last.has(x)
                )
            )
            chain.append(step if self.rational else sp.expand(step))
        return chain[k]

    def coupling(self, i: int, k: int) -> sp.Matrix:
        """``L_G L_f^k h_i``, a ``1 x m`` row, expanded.

        Parameters
        ----------
        i, k : int
            The output (from 0) and the order of the inner ``L_f``.

        Returns
        -------
        sympy.Matrix
        """
        if (i, k) not in self.couplings:
            expr = self.lie(i, k)
            grad = sp.Matrix([[sp.diff(expr, self.states[j]) for j in self.active]])
            rows = self.G.extract(self.active, list(range(self.G.shape[1])))
            self.couplings[(i, k)] = (grad * rows).applyfunc(sp.expand)
        return self.couplings[(i, k)]
