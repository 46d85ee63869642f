"""What a ZD law reads: the design terms of a model, in one algebra.

A ZD design of output ``i`` (relative degree ``r_i``) rests on the chain
``L_f^k h_i`` (``k < r_i``), the drift ``L_f^{r_i} h_i`` and row ``i`` of the
decoupling matrix ``A``: with ``e_i = h_i - yd_i``, ``e_i^{(k)} = L_f^k h_i -
yd_i^{(k)}`` for ``k < r_i`` and ``e_i^{(r_i)} = L_f^{r_i} h_i + (A u)_i -
yd_i^{(r_i)}``, so the ZD equation ``e_i^{(r_i)} + c_1 e_i^{(r_i-1)} + ... +
c_{r_i} e_i = 0`` reads ``(A u)_i + J_i = 0`` with :func:`residual`'s

    J_i = L_f^{r_i} h_i + sum_{k<r_i} c_k L_f^{r_i-k} h_i
          - (yd_i^{(r_i)} + sum_{k<r_i} c_k yd_i^{(r_i-k)}) + c_{r_i} e_i

The error ``e_i`` itself is the model's
(:meth:`~zdcontrol.model.base.Model.output_error`): ``h_i - yd_i``, or for
an angle read modulo ``2 pi`` the wrapped difference, whose derivatives are
those of ``h_i - yd_i``.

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

__all__ = [
    "Terms",
    "error_stages_of",
    "integral_sum",
    "model_terms",
    "numeric_terms",
    "residual",
]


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
    errors : tuple
        ``e_i`` per output (the model's
        :meth:`~zdcontrol.model.base.Model.output_error` of ``h_i`` and
        ``yd_i^{(0)}``).
    states : tuple, default ()
        The law's own states.
    """

    outputs: tuple
    chains: tuple
    drift: tuple
    A: Any
    references: tuple
    errors: tuple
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
    outputs = tuple(system.output_function(i) for i in range(len(degrees)))
    return Terms(
        outputs=outputs,
        chains=tuple(
            tuple(system.lie(i, k) for k in range(r)) for i, r in enumerate(degrees)
        ),
        drift=tuple(system.lie(i, r) for i, r in enumerate(degrees)),
        A=sp.Matrix(A),
        references=tuple(references),
        errors=_errors(system, outputs, references),
        states=tuple(states),
    )


def numeric_terms(system, x, degrees, references, states=()) -> Terms:
    """The terms of a numeric model at one state.

    Parameters
    ----------
    system : Model
        A numeric model (its :meth:`~zdcontrol.model.base.Model.design_values`).
    x : numpy.ndarray
        The plant state, shape ``(n,)``.
    degrees : tuple of int
        The relative degrees.
    references : tuple of tuple of float
        Per output, ``yd_i^{(0)} .. yd_i^{(r_i)}``.
    states : tuple of float, optional
        The law's own states.

    Returns
    -------
    Terms
    """
    outputs, chains, drift, A = system.design_values(x, degrees)
    errors = _errors(system, tuple(float(h) for h in outputs), references)
    return Terms(outputs, chains, drift, A, references, errors, tuple(states))


def _errors(system, outputs, references) -> tuple:
    return tuple(
        system.output_error(i, h, yd[0])
        for i, (h, yd) in enumerate(zip(outputs, references, strict=True))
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
    for o, chain, drift, yd, e in zip(
        outputs, terms.chains, terms.drift, terms.references, terms.errors, strict=True
    ):
        r, c = o.degree, o.coefficients
        inner = enumerate(c[: r - 1], start=1)
        rates = sum(ck * (chain[r - k] - yd[r - k]) for k, ck in inner)
        out.append(drift - yd[r] + rates + c[r - 1] * e)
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


def error_stages_of(output, chain, references, error, integrals) -> tuple:
    """The first-order stages ``e_1 .. e_n`` of one output (see ``error_stages``).

    Parameters
    ----------
    output : OutputDesign
        Its ``degree``, ``order`` and ``lambdas``.
    chain : sequence
        ``L_f^k h`` for ``k < r``.
    references : sequence
        ``yd^{(k)}`` for ``k <= r``.
    error : object
        ``e`` (the model's ``output_error``; ``chain[0] - references[0]``
        but for a wrapped angle).
    integrals : sequence
        ``xi_1 .. xi_m`` with ``m = order - degree``.

    Returns
    -------
    tuple
    """
    r, n = output.degree, output.order
    # d^j z / dt^j for j = 0 .. n-1, with z the innermost integral
    rates = (chain[j] - references[j] for j in range(1, r))
    derivs = [*reversed(list(integrals)), error, *rates]
    stages = []
    for k in range(1, n + 1):
        b = (1, *zd_coefficients(output.lambdas[: k - 1])) if k > 1 else (1,)
        stages.append(sum(bj * derivs[k - 1 - j] for j, bj in enumerate(b)))
    return tuple(stages)
