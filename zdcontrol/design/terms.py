"""What a ZD law reads: the design terms of a model, in one algebra.

A ZD design of output ``i`` (relative degree ``r_i``) rests on the chain
``L_f^k h_i`` (``k < r_i``), the drift ``L_f^{r_i} h_i`` and row ``i`` of the
decoupling matrix ``A``: with ``e_i = h_i - yd_i``, ``e_i^{(k)} = L_f^k h_i -
yd_i^{(k)}`` for ``k < r_i`` and ``e_i^{(r_i)} = L_f^{r_i} h_i + (A u)_i -
yd_i^{(r_i)}``, so the ZD equation ``e_i^{(r_i)} + c_1 e_i^{(r_i-1)} + ... +
c_{r_i} e_i = 0`` reads ``(A u)_i + J_i = 0`` with :func:`residual`'s

    J_i = L_f^{r_i} h_i + sum_k c_k L_f^{r_i-k} h_i
          - (yd_i^{(r_i)} + sum_k c_k yd_i^{(r_i-k)})

:class:`Terms` holds these values for one evaluation: sympy expressions of a
symbolic model (:func:`model_terms`, built once into the design record), or
numbers of a numeric model at one state (built at every call of its block).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import sympy as sp

from .lambdas import zd_coefficients

__all__ = ["Terms", "error_stages_of", "integral_sum", "model_terms", "residual"]


@dataclass(frozen=True)
class Terms:
    """The values a law reads, in one algebra (expressions or numbers).

    Attributes
    ----------
    outputs : tuple
        ``h_i`` per output.
    chains : tuple of tuple
        Per output, ``L_f^k h_i`` for ``k < r_i``.
    drift : tuple
        ``L_f^{r_i} h_i`` per output.
    A : object
        The ``p x m`` decoupling matrix.
    references : tuple of tuple
        Per output, ``yd_i^{(0)} .. yd_i^{(r_i)}``.
    states : tuple, default ()
        The law's own states.
    """

    outputs: tuple
    chains: tuple
    drift: tuple
    A: Any
    references: tuple
    states: tuple = ()

    def without_path_derivatives(self) -> Terms:
        """The same terms with ``yd_i^{(k)} = 0`` for ``k >= 1`` (the GD law).

        Returns
        -------
        Terms
        """
        frozen = tuple(
            (refs[0], *(0 * r for r in refs[1:])) for refs in self.references
        )
        return replace(self, references=frozen)


def model_terms(system, degrees, references, A, states=()) -> Terms:
    """The symbolic terms of a model (parameters symbolic).

    Parameters
    ----------
    system : Model
        A symbolic model.
    degrees : tuple of int
        The relative degrees.
    references : tuple of tuple of sympy.Symbol
        The reference symbols per output.
    A : sympy.Matrix
        The decoupling matrix.
    states : tuple of sympy.Symbol, optional
        The law's own states.

    Returns
    -------
    Terms
    """
    return Terms(
        outputs=tuple(system.output_function(i) for i in range(len(degrees))),
        chains=tuple(
            tuple(system.lie(i, k) for k in range(r)) for i, r in enumerate(degrees)
        ),
        drift=tuple(system.lie(i, r) for i, r in enumerate(degrees)),
        A=sp.Matrix(A),
        references=tuple(references),
        states=tuple(states),
    )


def residual(outputs: Sequence, terms: Terms) -> list:
    """``J_i`` of every output (module docstring), as a list.

    Parameters
    ----------
    outputs : sequence of OutputDesign
        Their ``degree`` and ``coefficients`` (``c_1 .. c_{r_i}`` are used).
    terms : Terms

    Returns
    -------
    list
        One ``J_i`` per output, in the algebra of ``terms``.
    """
    out = []
    for o, chain, drift, yd in zip(
        outputs, terms.chains, terms.drift, terms.references, strict=True
    ):
        r, c = o.degree, o.coefficients
        plant = drift + sum(ck * chain[r - k] for k, ck in enumerate(c[:r], start=1))
        ref = yd[r] + sum(ck * yd[r - k] for k, ck in enumerate(c[:r], start=1))
        out.append(plant - ref)
    return out


def integral_sum(output, integrals: Sequence) -> Any:
    """``c_{r+1} xi_1 + ... + c_{r+m} xi_m`` of one output of order ``r + m``.

    Parameters
    ----------
    output : OutputDesign
        Its ``degree`` and ``coefficients``.
    integrals : sequence
        ``xi_1 .. xi_m`` (``xi_j`` is the ``j``-th time integral of ``e``).

    Returns
    -------
    object
        The sum (``0`` without integrals).
    """
    return sum(
        c * xi
        for c, xi in zip(output.coefficients[output.degree :], integrals, strict=True)
    )


def error_stages_of(output, chain, references, integrals) -> tuple:
    """The first-order stages ``e_1 .. e_n`` of one output (see ``error_stages``).

    Parameters
    ----------
    output : OutputDesign
        Its ``degree``, ``order`` and ``lambdas``.
    chain : sequence
        ``L_f^k h`` for ``k < r``.
    references : sequence
        ``yd^{(k)}`` for ``k <= r``.
    integrals : sequence
        ``xi_1 .. xi_m`` with ``m = order - degree``.

    Returns
    -------
    tuple
    """
    r, n = output.degree, output.order
    # d^j z / dt^j for j = 0 .. n-1, with z the innermost integral
    derivs = [*reversed(list(integrals)), *(chain[j] - references[j] for j in range(r))]
    stages = []
    for k in range(1, n + 1):
        b = (1, *zd_coefficients(output.lambdas[: k - 1])) if k > 1 else (1,)
        stages.append(sum(bj * derivs[k - 1 - j] for j, bj in enumerate(b)))
    return tuple(stages)
