"""Which couplings are zero, and the rank of the decoupling matrix, at the
model's values and relative to the scale of its numbers.

The structure analysis asks two questions of a model: is ``L_G L_f^k h_i``
zero (then the degree of output ``i`` is higher), and what is the generic
rank of the decoupling matrix. Both are decided first exactly (the numeric
zero test of :func:`~zdcontrol.symbolic.lie.is_zero` with the parameter
values), and a value that is not exactly zero is then compared with the scale
of the numbers it came from (:mod:`zdcontrol.symbolic.scale`): the model is
re-derived with its float coefficients and parameter values moved in a few
seeded random directions, and a value within ``TOLERANCE`` of that scale is
rounding, reported as such and treated as 0.
"""

from __future__ import annotations

import random
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp
from sympy.polys.domains import RR
from sympy.polys.rings import ring

from ..base.docstrings import FIELDS, shared
from ..symbolic.lie import _SEED, is_zero, lie_step, tidy
from ..symbolic.names import lambdify
from ..symbolic.normalise import at_values
from ..symbolic.scale import (
    ILL_DETERMINED,
    STEP,
    TOLERANCE,
    chain_scale,
    lift_floats,
    perturbations,
    relative_rank,
    smallness,
)

__all__ = [
    "CouplingDecision",
    "coupling_decision",
    "generic_rank",
    "numeric_coupling_scale",
]

#: Sample states at which a coupling is compared with its scale.
_POINTS = 6
#: Relative step of the central differences of a numeric model's chain.
_FD_STEP = float(np.finfo(float).eps) ** (1 / 3)


@shared(fields=FIELDS)
@dataclass(frozen=True)
class CouplingDecision:
    """Whether a row ``L_G L_f^k h_i`` is zero, and what it really is.

    %(fields)s
    zero : bool
        True when every entry is zero at the model's values, exactly or
        relative to its data scale.
    row : sympy.Matrix
        The ``1 x m`` row with the entries that are rounding set to 0.
    note : str
        What the statement should say about it ("" when nothing is unusual):
        a coupling zero only at the parameter values, or rounding.
    """

    zero: bool
    row: sp.Matrix
    note: str


class _Data:
    """A model's numbers and their seeded moves, with the rows re-derived.

    Each float occurrence of ``f``, ``G``, ``h`` is lifted to a symbol of its
    own (:func:`~zdcontrol.symbolic.scale.lift_floats`), so the moved model is
    the lifted one with moved numbers substituted.
    """

    def __init__(self, system: Any) -> None:
        self.system = system
        self.values = dict(system.params)
        n, m = system.nstates, system.ninputs
        lifted, self.floats = lift_floats([*system.f, *system.G, *system.outputs_h])
        self.f = lifted[:n]
        self.G = sp.Matrix(n, m, lifted[n : n + n * m])
        self.h = lifted[n + n * m :]
        base = {**self.values, **self.floats}
        self.numbers = [base, *perturbations(self.values, self.floats)]
        self.symbols = sorted(base, key=lambda s: s.name)
        states = system.states
        self.polynomial = all(
            e.is_polynomial(*states) for e in [*self.f, *self.G, *self.h]
        )
        self._chains: dict = {}

    def rows(self, output: int, k: int, points) -> np.ndarray:
        """``L_G L_f^k h_i`` re-derived with each set of numbers (the model's,
        then the moves), at the points: shape ``(sets, points, m)``."""
        if self.polynomial:
            return np.stack(
                [
                    self._chain(d, output).row(k, points)
                    for d in range(len(self.numbers))
                ]
            )
        entries = self._chain(None, output).entries(k)
        out = np.empty((len(self.numbers), len(points), len(entries)))
        for j, entry in enumerate(entries):
            function = _function(entry, [*self.system.states, *self.symbols])
            for d, numbers in enumerate(self.numbers):
                out[d, :, j] = _evaluate(
                    function, points, [numbers[p] for p in self.symbols]
                )
        return out

    def rounding_terms(self, output: int, k: int, j: int) -> tuple[list, float]:
        """The monomials of entry ``j`` whose coefficient is rounding (at most
        ``TOLERANCE`` of its data scale), and the largest ratio among them;
        polynomial models only."""
        coefficients = [
            self._chain(d, output).entries(k)[j].to_dict()
            for d in range(len(self.numbers))
        ]
        rounding, worst = [], 0.0
        for monomial, value in coefficients[0].items():
            base = float(value)
            scale = sum(abs(float(c.get(monomial, 0)) - base) for c in coefficients[1:])
            ratio = abs(base) * STEP / scale if scale else float("inf")
            if base != 0 and ratio <= TOLERANCE:
                rounding.append(monomial)
                worst = max(worst, ratio)
        return rounding, worst

    def _chain(self, d: int | None, output: int):
        key = (d, output)
        if key not in self._chains:
            states = self.system.states
            if d is None:
                chain: Any = _ExpressionChain(states, self.f, self.G, self.h[output])
            else:
                numbers = {p: sp.Float(v) for p, v in self.numbers[d].items()}
                chain = _PolynomialChain(
                    states,
                    [e.xreplace(numbers) for e in self.f],
                    self.G.xreplace(numbers),
                    self.h[output].xreplace(numbers),
                )
            self._chains[key] = chain
        return self._chains[key]


class _ExpressionChain:
    """A Lie chain of sympy expressions in the lifted numbers (any model)."""

    def __init__(self, states, f, G, h) -> None:
        self.states, self.f, self.G, self.phi = states, f, G, [h]

    def entries(self, k: int) -> list:
        while len(self.phi) <= k:
            self.phi.append(lie_step(self.phi[-1], self.f, self.states))
        grad = sp.Matrix([[sp.diff(self.phi[k], x) for x in self.states]])
        return list(grad * self.G)


class _PolynomialChain:
    """A Lie chain of sparse float polynomials (polynomial models, fast)."""

    def __init__(self, states, f, G, h) -> None:
        self.ring, *self.gens = ring(list(states), RR)
        self.f = [self.ring.from_expr(e) for e in f]
        self.G = [[self.ring.from_expr(e) for e in G.row(i)] for i in range(G.rows)]
        self.phi = [self.ring.from_expr(h)]

    def entries(self, k: int) -> list:
        """The entries of ``L_G L_f^k h`` as sparse polynomials."""
        while len(self.phi) <= k:
            phi = self.phi[-1]
            self.phi.append(
                sum(
                    (phi.diff(x) * fx for x, fx in zip(self.gens, self.f, strict=True)),
                    self.ring.zero,
                )
            )
        grad = [self.phi[k].diff(x) for x in self.gens]
        return [
            sum((g * self.G[i][j] for i, g in enumerate(grad)), self.ring.zero)
            for j in range(len(self.G[0]))
        ]

    def row(self, k: int, points) -> np.ndarray:
        return np.column_stack(
            [_evaluate_polynomial(e, points) for e in self.entries(k)]
        )


def _evaluate_polynomial(poly, points) -> np.ndarray:
    terms = poly.terms()
    if not terms:
        return np.zeros(len(points))
    exponents = np.array([monomial for monomial, _ in terms], dtype=float)
    coefficients = np.array([float(c) for _, c in terms])
    points = np.asarray(points, dtype=float)
    with np.errstate(all="ignore"):
        powers = np.prod(points[:, None, :] ** exponents[None, :, :], axis=2)
    return powers @ coefficients


_DATA: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _data(system: Any) -> _Data:
    data = _DATA.get(system)
    if data is None:
        data = _DATA[system] = _Data(system)
    return data


def _points(states, count: int) -> np.ndarray:
    """Seeded sample states, magnitudes 0.3 .. 2.7, signs as assumed."""
    rng = random.Random(_SEED + 1)
    points = np.empty((count, len(states)))
    for i in range(count):
        for j, s in enumerate(states):
            magnitude = rng.uniform(0.3, 2.7)
            if s.is_positive or s.is_nonnegative:
                points[i, j] = magnitude
            elif s.is_negative or s.is_nonpositive:
                points[i, j] = -magnitude
            else:
                points[i, j] = magnitude if rng.random() < 0.5 else -magnitude
    return points


def _function(expr, symbols):
    try:
        return lambdify(symbols, expr, "numpy")
    except (TypeError, ValueError, SyntaxError):
        return None


def _evaluate(function, points, numbers: list) -> np.ndarray:
    """A lambdified expression at the points, NaN where undefined or not real."""
    out = np.full(len(points), np.nan)
    if function is None:
        return out
    with np.errstate(all="ignore"):
        try:
            result = function(*np.asarray(points, dtype=float).T, *numbers)
            result = np.broadcast_to(np.asarray(result, dtype=complex), len(points))
        except (ArithmeticError, ValueError, TypeError):
            return out
    real = np.abs(result.imag) <= 1e-12 * np.abs(result.real)
    return np.where(real & np.isfinite(result), result.real, np.nan)


def _entry_scales(system: Any, output: int, k: int, row: sp.Matrix, points) -> tuple:
    """Values of the row's entries at the points (shape ``(points, m)``), and
    the data scale of each there; entries that are 0 in ``row`` stay 0."""
    kept = np.array([e != 0 for e in row], dtype=float)
    values = _data(system).rows(output, k, points) * kept
    base = values[0]
    return base, np.sum(np.abs(values[1:] - base), axis=0) / STEP


def _term_name(system: Any, output: int, k: int) -> str:
    suffix = "" if system.noutputs == 1 else f"_{output + 1}"
    return f"L_G L_f^{k} h{suffix}"


def _exactly_zero(expr: sp.Expr, values: dict) -> bool:
    exact = at_values(expr, values)
    verdict = is_zero(exact)
    return tidy(exact) == 0 if verdict is None else verdict


def _identically_zero(expr: sp.Expr, values: dict) -> bool:
    """Zero for other parameter values too (seeded random ones)?"""
    rng = random.Random(_SEED + 2)
    other = {p: rng.uniform(0.3, 2.7) for p in values}
    return bool(_exactly_zero(expr, other))


def coupling_decision(system: Any, output: int, k: int, row) -> CouplingDecision:
    """Decide whether ``L_G L_f^k h_i`` is zero at the model's values.

    An entry is zero if the numeric zero test finds it exactly zero with the
    parameter values substituted, or if at every sample state it is at most
    :data:`~zdcontrol.symbolic.scale.TOLERANCE` times its data scale (the
    change of the entry, re-derived from the model, when the model's float
    coefficients and parameter values move; see
    :mod:`zdcontrol.symbolic.scale`). Models without floats or parameters
    are decided exactly.

    A numeric model (``symbolic = False``) is decided at its
    :meth:`~zdcontrol.model.base.Model.sample_states`: an entry is zero when
    it is at most ``TOLERANCE`` times :func:`numeric_coupling_scale` there
    (the statement says the verdict is numeric).

    Parameters
    ----------
    system : Model
        The model.
    output : int
        The output index ``i`` (0-based).
    k : int
        The order of the inner ``L_f`` derivative.
    row : sympy.Matrix, sequence of sympy.Expr or callable
        ``L_G L_f^k h_i`` (parameters symbolic), one entry per input; for a
        numeric model ``x -> array (m,)``.

    Returns
    -------
    CouplingDecision

    Examples
    --------
    ``0.1*0.1 + 0.1*0.2 - 0.1*0.3`` is ``6.9e-18`` in floats: rounding, not a
    coupling, so the relative degree is 2:

    >>> import zdcontrol as zd
    >>> sys = zd.AffineSystem(["x1", "x2", "x3"], ["x2", "x3", "-x1"],
    ...                       [0.1, 0.2, -0.3], "0.1*x1 + 0.1*x2 + 0.1*x3")
    >>> d = coupling_decision(sys, 0, 0, sys.lie_coupling(0, 0))
    >>> d.zero, d.note.split(" (")[0]
    (True, 'L_G L_f^0 h = 6.9e-18, zero relative to its data scale 0.12')
    >>> sys.relative_degree().degree
    2
    """
    if not system.symbolic:
        return _numeric_decision(system, output, k, row)
    row = sp.Matrix([list(row)])
    values = dict(system.params)
    name = _term_name(system, output, k)
    exact = [_exactly_zero(e, values) for e in row]
    if all(exact):
        if all(_identically_zero(e, values) for e in row):
            return CouplingDecision(True, sp.zeros(*row.shape), "")
        used = sorted(
            set().union(*(e.free_symbols for e in row)) & set(values), key=str
        )
        shown = ", ".join(f"{p} = {values[p]!r}" for p in used)
        term = row.applyfunc(tidy)
        term = term[0, 0] if len(term) == 1 else term
        return CouplingDecision(
            True,
            sp.zeros(*row.shape),
            f"{name} = {term} is zero at the parameter values {shown}",
        )
    points = _points(system.states, _POINTS)
    base, scales = _entry_scales(system, output, k, row, points)
    cleaned = row.copy()
    rounding, ill, terms = [], [], []
    for j in range(len(row)):
        if exact[j]:
            cleaned[0, j] = 0
            continue
        ok = np.isfinite(base[:, j]) & np.isfinite(scales[:, j])
        small = smallness(base[ok, j], scales[ok, j])
        if small.zero:
            cleaned[0, j] = 0
            rounding.append((j, small))
            continue
        if small.ratio < ILL_DETERMINED:
            ill.append((j, small))
        if _data(system).polynomial:
            cleaned[0, j], dropped = _drop_rounding_terms(system, output, k, j, row[j])
            terms += (
                [f"{name}{_inputs([(j, None)], row)}: {dropped}"] if dropped else []
            )
    zero = all(e == 0 for e in cleaned)
    notes = []
    if rounding:
        worst = max(rounding, key=lambda item: item[1].ratio)[1]
        notes.append(worst.describe(name + ("" if zero else _inputs(rounding, row))))
    notes += [small.describe(name + _inputs([(j, small)], row)) for j, small in ill]
    notes += terms
    kept = sp.zeros(*row.shape) if zero else cleaned.applyfunc(tidy)
    return CouplingDecision(zero, kept, "; ".join(notes))


def _gradient(function, x: np.ndarray) -> np.ndarray:
    """Central differences of ``x -> float`` (a magnitude, not a value)."""
    x = np.asarray(x, dtype=float)
    out = np.empty(x.size)
    for j in range(x.size):
        step = _FD_STEP * max(1.0, abs(x[j]))
        up, down = x.copy(), x.copy()
        up[j] += step
        down[j] -= step
        out[j] = (function(up) - function(down)) / (2.0 * step)
    return out


def numeric_coupling_scale(system: Any, output: int, k: int, x) -> np.ndarray:
    """The scale of ``L_G L_f^k h_i`` of a numeric model at one state.

    A numeric model hides its numbers, so the scale is that of the numbers
    seen at ``x``: the local linear chain's (see
    :func:`~zdcontrol.symbolic.scale.chain_scale`), with the rows the
    gradients of ``L_f^m h_i`` (central differences of
    :meth:`~zdcontrol.model.base.Model.lie`, ``m = 0..k``) and ``A = df/dx``,
    ``B = G(x)`` from :meth:`~zdcontrol.model.base.Model.jacobians` at ``x``
    (zero input). For a linear model it is the symbolic data scale of ``c A^k
    B`` with respect to the entries of ``A``, ``B`` and ``c``.

    Parameters
    ----------
    system : Model
        A numeric model.
    output, k : int
        The output (from 0) and the order.
    x : numpy.ndarray
        The state.

    Returns
    -------
    numpy.ndarray, shape (m,)

    Examples
    --------
    ``C B`` with ``C = (3, 1)``, ``B = (0, 2)``: ``|C| |B| + |C| |B| = 4``:

    >>> import numpy as np, zdcontrol as zd
    >>> from zdcontrol.model.numeric import LambdifiedModel
    >>> plant = LambdifiedModel(zd.AffineSystem(["x1", "x2"], ["x2", 0],
    ...                                         [0, 2], "3*x1 + x2"))
    >>> numeric_coupling_scale(plant, 0, 0, np.zeros(2)).round(6)
    array([4.])
    """
    x = np.asarray(x, dtype=float)
    rows = []
    for m in range(k + 1):
        phi = system.lie(output, m)
        rows.append(_gradient(lambda z, phi=phi: float(phi(z)), x))
    A, B, _ = (np.array(M, dtype=float) for M in system.jacobians(x))
    return chain_scale(A, B, rows)


def _numeric_decision(system: Any, output: int, k: int, row) -> CouplingDecision:
    """:func:`coupling_decision` for a numeric model, at its sample states."""
    points = system.sample_states()
    with np.errstate(all="ignore"):
        values = np.array([np.ravel(row(x)) for x in points], dtype=float)
        if not np.any(values):  # exact zeros need no scale
            return CouplingDecision(True, row, "")
        scales = np.array(
            [numeric_coupling_scale(system, output, k, x) for x in points]
        )
    name = _term_name(system, output, k)
    zero, notes = True, []
    for j in range(values.shape[1]):
        ok = np.isfinite(values[:, j]) & np.isfinite(scales[:, j])
        small = smallness(values[ok, j], scales[ok, j])
        if not np.any(values[ok, j]):
            continue
        label = name + _inputs([(j, small)], values[0])
        if small.zero:
            notes.append(f"{small.describe(label)} (numeric, at {ok.sum()} states)")
            continue
        zero = False
        if small.ratio < ILL_DETERMINED:
            notes.append(small.describe(label))
    return CouplingDecision(zero, row, "; ".join(notes))


def _drop_rounding_terms(system: Any, output: int, k: int, j: int, entry: sp.Expr):
    """The entry without its rounding monomials, and a note on those."""
    rounding, worst = _data(system).rounding_terms(output, k, j)
    if not rounding:
        return entry, ""

    def monomial(exponents) -> sp.Expr:
        return sp.Mul(*(x**e for x, e in zip(system.states, exponents, strict=True)))

    terms = sp.Poly(entry, *system.states).terms()
    kept = [c * monomial(m) for m, c in terms if m not in rounding]
    shown = ", ".join(str(monomial(m)) for m in rounding)
    return sp.Add(*kept), (
        f"the terms in {shown} are rounding (at most {worst:.2g} of their data "
        "scale): dropped"
    )


def _inputs(entries: list, row: sp.Matrix) -> str:
    if len(row) == 1:
        return ""
    numbers = ", ".join(str(j + 1) for j, _ in entries)
    return f" (input{'s' if len(entries) > 1 else ''} {numbers})"


def generic_rank(system: Any, degrees, A) -> int:
    """The generic rank of the decoupling matrix, relative to its data scale.

    The largest rank over the model's
    :meth:`~zdcontrol.model.base.Model.sample_states`, where singular values
    within ``TOLERANCE`` of the spectral norm of the entries' data scales
    (see :func:`coupling_decision`; for a numeric model
    :func:`numeric_coupling_scale`) count as zero.

    Parameters
    ----------
    system : Model
        The model.
    degrees : sequence of int
        The relative degrees ``r_i``: row ``i`` of ``A`` is
        ``L_G L_f^(r_i - 1) h_i``.
    A : sympy.Matrix or callable
        The ``p x m`` decoupling matrix (parameters symbolic), or ``x ->
        array (p, m)`` for a numeric model.

    Returns
    -------
    int

    Examples
    --------
    >>> import zdcontrol as zd
    >>> arm = zd.plants.two_link_arm()
    >>> vrd = arm.vector_relative_degree()
    >>> generic_rank(arm, vrd.degrees, vrd.decoupling)
    2
    """
    points = system.sample_states()
    p = len(degrees)
    if system.symbolic:
        m = A.shape[1]
        values = np.empty((len(points), p, m))
        scales = np.empty((len(points), p, m))
        for i in range(p):
            values[:, i, :], scales[:, i, :] = _entry_scales(
                system, i, degrees[i] - 1, A.row(i), points
            )
    else:
        with np.errstate(all="ignore"):
            values = np.array([np.atleast_2d(A(x)) for x in points], dtype=float)
            scales = np.array(
                [
                    [
                        numeric_coupling_scale(system, i, r - 1, x)
                        for i, r in enumerate(degrees)
                    ]
                    for x in points
                ]
            )
    best = 0
    for M, S in zip(values, scales, strict=True):
        if np.all(np.isfinite(M)) and np.all(np.isfinite(S)):
            best = max(best, relative_rank(M, S))
    return best
