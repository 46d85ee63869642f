"""The algebras the ZD laws are written in: exact sympy, or numpy.

The laws of :mod:`zdcontrol.design.laws` are written once, against the small
interface of :class:`Algebra`: the matrix operations they need (solve ``A u =
b``, its damped form, products with ``A`` and ``A^T``, the determinants) and
the application of a function of one variable (an activation, a blend).
Scalar arithmetic is Python's (``+``, ``*``), which sympy expressions and
numpy numbers share.

- :class:`SymbolicAlgebra` gives exact sympy expressions in the forms the
  compiled backends fuse: ``A^{-1} b = adj(A) b / det A`` (square) and
  ``A^T adj(A A^T) b / det(A A^T)`` (minimum norm, ``m > p``).
- :class:`NumericAlgebra` evaluates the same laws on numbers for a numeric
  model (``numpy.linalg.solve`` and ``lstsq``); a model may subclass it (for
  example to solve with ``A = M^{-1}`` as ``u = M b``, Pinocchio's RNEA).

Vectors are column matrices (sympy) or 1-d arrays (numpy).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp
from sympy.matrices.utilities import dotprodsimp

from ..symbolic.names import lambdify

__all__ = ["Algebra", "NumericAlgebra", "SymbolicAlgebra"]


class Algebra:
    """The operations a ZD law uses on the decoupling matrix ``A`` (p x m).

    Examples
    --------
    >>> import sympy as sp
    >>> a, b = sp.symbols("a b")
    >>> SymbolicAlgebra().solve(sp.Matrix([[a]]), sp.Matrix([b]))
    Matrix([[b/a]])
    """

    def column(self, values) -> Any:
        """A vector from its entries."""
        raise NotImplementedError

    def entries(self, vector) -> list:
        """The entries of a vector, as a list."""
        return list(vector)

    def number(self, value: float) -> Any:
        """A constant of the law (``epsilon``, ``delta``) in this algebra."""
        raise NotImplementedError

    def divisor(self, A) -> Any:
        """What :meth:`solve` divides by: ``det A``, or ``det(A A^T)``."""
        raise NotImplementedError

    def solve_parts(self, A, b) -> tuple[Any, Any]:
        """``(numerators, divisor)`` with ``solve(A, b) = numerators / divisor``."""
        raise NotImplementedError

    def solve(self, A, b) -> Any:
        """``A^{-1} b`` for square ``A``, the minimum-norm solution otherwise."""
        numerators, divisor = self.solve_parts(A, b)
        return numerators / divisor

    def command_parts(self, A, N) -> tuple[Any, Any, Any]:
        """``(solve(A, -N), numerators, divisor)`` with ``solve_parts(A, N)``'s parts.

        What a dividing law needs: its command and what its guard reads. A
        numeric algebra solves once.
        """
        numerators, divisor = self.solve_parts(A, N)
        return self.solve(A, -N), numerators, divisor

    def damped_solve(self, A, b, eps) -> Any:
        """``A^T (A A^T + eps I)^{-1} b``, finite where ``A`` loses rank."""
        raise NotImplementedError

    def gram_det(self, A) -> Any:
        """``det(A A^T)``."""
        raise NotImplementedError

    def times(self, A, v) -> Any:
        """``A v``."""
        return A * v

    def transpose_times(self, A, v) -> Any:
        """``A^T v``."""
        return A.T * v

    def command(self, A, u) -> Any:
        """The command of a torque-space law (ZGD, GD, ZG, regularized ZD).

        ``u`` itself; a model whose ``A`` has a null space it acts on (a
        redundant robot's self-motion) overrides it with a command that ``A``
        maps to the same output acceleration.
        """
        return u

    def apply(self, build, value) -> Any:
        """``build(value)``, where ``build`` makes a sympy expression of one.

        ``build`` is a hashable callable (an activation, a blend) taking a
        sympy expression and returning one.
        """
        raise NotImplementedError


class SymbolicAlgebra(Algebra):
    """Exact sympy forms (adjugates and determinants), as the backends fuse them.

    Examples
    --------
    >>> import sympy as sp
    >>> a1, a2, b = sp.symbols("a1 a2 b")
    >>> SymbolicAlgebra().solve(sp.Matrix([[a1, a2]]), sp.Matrix([b]))
    Matrix([
    [a1*b/(a1**2 + a2**2)],
    [a2*b/(a1**2 + a2**2)]])
    """

    def column(self, values) -> sp.Matrix:
        """A column matrix."""
        return sp.Matrix(list(values))

    def number(self, value: float) -> sp.Float:
        """``sympy.Float(value)``."""
        return sp.Float(value)

    def _square(self, A: sp.Matrix) -> bool:
        return A.shape[0] == A.shape[1]

    def divisor(self, A: sp.Matrix) -> sp.Expr:
        """``det A`` (square) or ``det(A A^T)``."""
        return A.det() if self._square(A) else (A * A.T).det()

    def solve_parts(self, A: sp.Matrix, b: sp.Matrix) -> tuple[sp.Matrix, sp.Expr]:
        """``(adj(A) b, det A)`` or ``(A^T adj(A A^T) b, det(A A^T))``."""
        if self._square(A):
            return A.adjugate() * b, A.det()
        gram = A * A.T
        return A.T * gram.adjugate() * b, gram.det()

    def damped_solve(self, A: sp.Matrix, b: sp.Matrix, eps) -> sp.Matrix:
        """``A^T adj(A A^T + eps I) b / det(A A^T + eps I)``.

        The adjugate and the determinant are taken with a symbol in place of
        ``eps`` (a law's ``eps`` may be a piecewise blend), which is put back
        after.
        """
        e = sp.Dummy("eps")
        with dotprodsimp(False):
            damped = A * A.T + e * sp.eye(A.shape[0])
            solution = A.T * damped.adjugate() * b / damped.det(method="berkowitz")
        return solution.xreplace({e: eps})

    def gram_det(self, A: sp.Matrix) -> sp.Expr:
        """``det(A A^T)`` (``det(A)^2`` for a square ``A``)."""
        with dotprodsimp(False):
            if self._square(A):
                return A.det(method="berkowitz") ** 2
            return (A * A.T).det(method="berkowitz")

    def apply(self, build, value) -> sp.Expr:
        """``build(value)`` itself."""
        return build(value)


class NumericAlgebra(Algebra):
    """numpy forms for numeric models (a model may override :meth:`solve`).

    Examples
    --------
    >>> import numpy as np
    >>> NumericAlgebra().solve(np.array([[1.0, 2.0]]), np.array([5.0]))
    array([1., 2.])
    """

    def column(self, values) -> np.ndarray:
        """A 1-d float array."""
        return np.array([float(v) for v in values])

    def number(self, value: float) -> float:
        """``float(value)``."""
        return float(value)

    def divisor(self, A) -> float:
        """``det A`` (square) or ``det(A A^T)``."""
        A = np.atleast_2d(A)
        return float(np.linalg.det(A if A.shape[0] == A.shape[1] else A @ A.T))

    def solve(self, A, b) -> np.ndarray:
        """``numpy.linalg.solve`` (square) or the minimum-norm ``lstsq``."""
        A = np.atleast_2d(A)
        if A.shape[0] == A.shape[1]:
            return np.linalg.solve(A, b)
        return np.linalg.lstsq(A, b, rcond=None)[0]

    def solve_parts(self, A, b) -> tuple[np.ndarray, float]:
        """``(divisor * solve(A, b), divisor)``."""
        d = self.divisor(A)
        return d * self.solve(A, b), d

    def command_parts(self, A, N) -> tuple[np.ndarray, np.ndarray, float]:
        """``(u, -divisor * u, divisor)`` with ``u = solve(A, -N)``: one solve."""
        u = self.solve(A, -N)
        d = self.divisor(A)
        return u, -d * u, d

    def damped_solve(self, A, b, eps) -> np.ndarray:
        """``A^T (A A^T + eps I)^{-1} b``."""
        A = np.atleast_2d(A)
        return A.T @ np.linalg.solve(A @ A.T + eps * np.eye(A.shape[0]), b)

    def gram_det(self, A) -> float:
        """``det(A A^T)``."""
        A = np.atleast_2d(A)
        return float(np.linalg.det(A @ A.T))

    def times(self, A, v) -> np.ndarray:
        """``A @ v``."""
        return np.atleast_2d(A) @ v

    def transpose_times(self, A, v) -> np.ndarray:
        """``A.T @ v``."""
        return np.atleast_2d(A).T @ v

    def apply(self, build, value) -> float:
        """``build`` lambdified (numpy) once, evaluated at ``value``."""
        cache = self.__dict__.setdefault("_functions", {})
        if build not in cache:
            z = sp.Dummy("z", real=True)
            cache[build] = lambdify(z, build(z), "numpy")
        return float(cache[build](value))
