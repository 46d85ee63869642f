"""Case I or Case II: can a decoupling term, or det A, vanish on the real
state space?

The term is taken at the model's parameter values, exactly (floats become
exact decimals), normalised within a budget (:mod:`zdcontrol.symbolic.normalise`:
one fraction with common factors cancelled, so that ``LUsolve``, ``inv()``,
named or float parameters give the same function), and each factor of its
numerator is decided by :func:`~zdcontrol.model.zero_sets.zero_set`. A term
too big to normalise is sampled, and the statement says that the verdict is
numeric.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import sympy as sp

from ..base.validation import check_real
from ..exceptions import ArgumentTypeError
from ..symbolic.display import shown
from ..symbolic.lie import tidy
from ..symbolic.normalise import at_values, bounded_determinant, rational_form
from ..symbolic.parsing import check_expression
from .samples import continuous, sample
from .zero_sets import Families, sum_rule, zero_set

__all__ = ["NumericDeterminant", "classify_decoupling", "determinant_case"]

#: Numerators with more operations, or of higher degree, are only split into
#: square-free factors (cheap), not factored.
_FACTOR_OPS = 400
_FACTOR_DEGREE = 12
#: States sampled by the numeric fallback.
_NUMERIC_POINTS = 2000


def _factors(numer: sp.Expr) -> list:
    small = sp.count_ops(numer) <= _FACTOR_OPS
    try:
        degree = sp.Poly(numer).total_degree()
    except (sp.PolynomialError, sp.GeneratorsNeeded):
        degree = 0
    try:
        if small and degree <= _FACTOR_DEGREE:
            return [f for f, _ in sp.factor_list(numer)[1]]
        return [f for f, _ in sp.sqf_list(numer)[1]]
    except (sp.PolynomialError, NotImplementedError):
        return [numer]


def _compact(numer: sp.Expr, denom: sp.Expr) -> sp.Expr:
    """``numer / denom``, factored when that is cheap."""
    small = sp.count_ops(numer) + sp.count_ops(denom) <= _FACTOR_OPS
    if small:
        try:
            return sp.factor(numer) / sp.factor(denom)
        except (sp.PolynomialError, NotImplementedError):
            pass
    return numer / denom


def _poles(denom: sp.Expr, xs: list, families: Families, back: dict) -> str:
    """A note on where a Case I term is infinite (its denominator vanishes)."""
    if not denom.has(*xs):
        return ""
    poles: list[sp.Basic] = []
    for factor in _factors(denom):
        inside = [x for x in xs if factor.has(x)]
        if inside:
            verdict, conditions, _ = zero_set(factor, inside, families)
            if verdict != "never":
                poles.extend(c.xreplace(back) for c in families.name(conditions))
    if not poles:
        return ""
    return f"; note that it is infinite (undefined) on {shown(poles)}"


def _numeric(num: sp.Expr, xs: list, head: str, why: str):
    """The verdict from samples of a term too big to decide symbolically."""
    s = sample(num, xs, _NUMERIC_POINTS)
    head = f"{head}: numeric ({why}), at {s.count} sampled states it"
    undecided = (
        ": undecided. Treat it as Case II (guard the ZD law or use ZGD) unless "
        "you can show it never vanishes"
    )
    if s.zero_at is not None:
        state = ", ".join(f"{x} = {v}" for x, v in zip(xs, s.zero_at, strict=True))
        return 2, [sp.Eq(num, 0, evaluate=False)], f"{head} is 0 at {state}: Case II"
    if s.sign_change and continuous(num):
        return (
            2,
            [sp.Eq(num, 0, evaluate=False)],
            f"{head} takes both signs (from {s.low:.3g} to {s.high:.3g}) and is "
            "continuous, so it vanishes between them: Case II",
        )
    if s.count and (s.low > 0 or s.high < 0):
        sign = "> 0" if s.low > 0 else "< 0"
        return (
            None,
            None,
            f"{head} is {sign} (nearest to 0: {s.nearest_value:.3g}), not proved"
            + undecided,
        )
    return None, None, f"{head} spans [{s.low:.3g}, {s.high:.3g}]" + undecided


def _inexact(verdict: str, where: list, factor: sp.Expr) -> bool:
    """Whether a factor's verdict is unknown or only an implicit equation."""
    return verdict == "unknown" or where == [sp.Eq(factor, 0, evaluate=False)]


def _decide(num: sp.Expr, xs: list, taken: set, back: dict, at: str):
    """``(case, dbz_set, statement)`` for an exact term in real states; the
    statement starts with ``"= <term>"``."""
    families = Families(taken)
    form = rational_form(num)
    if form is None:
        head = f"= {shown(num.xreplace(back))}{at}"
        return _numeric(num, xs, head, "too large to normalise")
    numer, denom = form
    given = num if len(str(num)) <= 120 else _compact(numer, denom)
    head = f"= {shown(given.xreplace(back))}{at}"
    results = [
        (f, *zero_set(f, [x for x in xs if f.has(x)], families))
        for f in (_factors(numer) if numer.has(*xs) else [])
        if f.has(*xs)
    ]
    if num.is_Add and any(
        _inexact(verdict, where, f) for f, verdict, where, _ in results
    ):
        given = sum_rule(num, xs, families)  # the term as written may be a sum
        if given is not None:  # of squares that its expansion hides
            results = [(num, *given)]
    found, unknown, reasons = [], [], []
    for factor, verdict, conditions, reason in results:
        conditions = [c.xreplace(back) for c in conditions]
        if verdict == "never":
            reasons.append(reason)
        elif verdict == "vanishes":
            found.extend(conditions)
            reasons += [reason] if reason else []
        else:
            unknown.append((factor.xreplace(back), reason))
    if not found and not unknown:
        why = "; ".join(reasons) or "its numerator is a non-zero constant"
        return (
            1,
            None,
            f"{head} never vanishes on the real state space ({why}): Case I"
            + _poles(denom, xs, Families(taken), back),
        )
    if found:
        found = families.name(found)
        integers = sorted(
            {s for c in found for s in c.free_symbols if s.is_integer}, key=str
        )
        names = ", ".join(map(str, integers))
        note = (
            f" (for every integer {names})"
            if len(integers) == 1
            else (f" (for all integers {names})" if integers else "")
        )
        dbz = found + [sp.Eq(f, 0, evaluate=False) for f, _ in unknown]
        text = f"{head} vanishes on {shown(dbz)}{note}: Case II"
        implicit = [r for r in reasons if r]
        if implicit:
            text += f" ({'; '.join(implicit)})"
        if unknown:
            text += (
                "; whether "
                + ", ".join(f"{shown(f)} = 0" for f, _ in unknown)
                + " has real solutions was not decided (listed as equations)"
            )
        return 2, dbz, text
    return (
        None,
        None,
        f"{head}: undecided; no proof that "
        + ", ".join(shown(f) for f, _ in unknown)
        + " keeps one sign, and no zero found ("
        + "; ".join(r for _, r in unknown)
        + "). Treat it as Case II (guard the ZD law or use ZGD) unless you can "
        "show it never vanishes",
    )


def _check_arguments(states, values) -> tuple[list, dict]:
    if isinstance(states, str | sp.Basic) or not isinstance(states, Sequence):
        raise ArgumentTypeError(
            f"states must be a list of sympy Symbols, got {type(states).__name__}"
        )
    for s in states:
        if not isinstance(s, sp.Symbol):
            raise ArgumentTypeError(f"a state must be a sympy Symbol, got {s!r}")
    if not isinstance(values, Mapping):
        raise ArgumentTypeError(
            f"values must be a dict (Symbol -> number), got {type(values).__name__}"
        )
    checked = {}
    for p, v in values.items():
        if not isinstance(p, sp.Symbol):
            raise ArgumentTypeError(f"a parameter must be a sympy Symbol, got {p!r}")
        checked[p] = check_real(v, f"the value of {p}")
    return list(states), checked


def _exact_term(expr, states, values, what: str):
    real = {s: sp.Symbol(s.name, real=True) for s in states}
    back = {v: s for s, v in real.items()}
    term = check_expression(expr, what)
    num = at_values(term, values).xreplace(real)
    xs = [real[s] for s in states if num.has(real[s])]
    taken = {s.name for s in states} | {p.name for p in values}
    return num, xs, taken, back


def classify_decoupling(
    expr: sp.Expr, states: Sequence[sp.Symbol], values: dict
) -> tuple[int | None, list | None, str]:
    """Decide whether a decoupling term can vanish (Case I) or not (Case II).

    The parameter values are substituted as exact decimals (``0.0021`` is
    ``21/10000``); the term is brought to one fraction with common factors
    cancelled, and each factor of its numerator is either proved never zero
    on the real state space (one sign, a polynomial without real roots, a sum
    of terms bounded below that never reach zero together, bounds of
    ``sin``/``cos``, an empty real solution set) or shown to vanish (an exact
    real zero set, or, with the implicit equation, a sign change of a
    continuous factor or an exact zero at a sample state). The work is
    bounded: every symbolic step is sized first; a term too big to normalise
    is sampled at 2000 states and the statement says it is numeric.

    Parameters
    ----------
    expr : sympy.Expr
        The decoupling term ``L_G L_f^{r-1} h``.
    states : sequence of sympy.Symbol
        The state symbols.
    values : dict
        Numeric parameter values substituted before the analysis.

    Returns
    -------
    case : {1, 2, None}
        As in :class:`RelativeDegree` (``None``: undecided).
    dbz_set : list or None
        The zero set for Case II, as in :class:`RelativeDegree`.
    statement : str
        The verdict in words, starting with ``"= <term> ..."``.

    Raises
    ------
    ExpressionError
        If ``expr`` is not a sympy expression (strings are refused).
    ArgumentTypeError, ArgumentError
        If ``states`` is not a list of symbols, or ``values`` not a mapping
        of symbols to finite real numbers.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> classify_decoupling(2 + sp.sin(x1), [x1, x2], {})[:2]
    (1, None)
    >>> classify_decoupling(x1**2 + x2**2, [x1, x2], {})[:2]
    (2, [Eq(x1, 0) & Eq(x2, 0)])
    >>> case, dbz, _ = classify_decoupling(sp.sin(x1)**2 + x2**2, [x1, x2], {})
    >>> k = sp.Symbol("k", integer=True)
    >>> case, dbz == [sp.Eq(x1, sp.pi * k) & sp.Eq(x2, 0)]
    (2, True)
    """
    states, values = _check_arguments(states, values)
    num, xs, taken, back = _exact_term(expr, states, values, "the decoupling term")
    at = " (at the model's parameter values)" if values else ""
    if not xs:
        value = f"{float(num):.6g}" if num.is_number else str(num)
        return 1, None, f"= {value}{at} is a non-zero constant: Case I"
    return _decide(num, xs, taken, back, at)


class NumericDeterminant:
    """``x -> det A(x)`` (``det(A A^T)`` for ``m > p``) of a numeric ``A``.

    Parameters
    ----------
    A : callable
        ``x -> array (p, m)``.
    """

    def __init__(self, A):
        self.A = A

    def __repr__(self) -> str:
        return f"det of {self.A!r}"

    def __call__(self, x) -> float:
        """The determinant at ``x``."""
        value = np.atleast_2d(self.A(x))
        square = value if value.shape[0] == value.shape[1] else value @ value.T
        return float(np.linalg.det(square))


def _numeric_case(system: Any, A) -> tuple[Any, int | None, list | None, str]:
    """The Case of a numeric model: stated by the model, or from its samples."""
    det = NumericDeterminant(A)
    known = system.decoupling_case()
    if known is not None:
        case, reason = known
        label = {1: "I", 2: "II"}.get(case, "undecided")
        return det, case, None, f"{reason} (stated by the model): Case {label}"
    with np.errstate(all="ignore"):
        samples = np.array([det(x) for x in system.sample_states()])
    count = len(samples)
    if np.all(samples > 0) or np.all(samples < 0):
        sign = "> 0" if samples[0] > 0 else "< 0"
        nearest = float(samples[np.argmin(np.abs(samples))])
        return (
            det,
            None,
            None,
            (
                f"is {sign} at all {count} sampled states (nearest to 0: "
                f"{nearest:.3g}; numeric, not proved): undecided; treat it as Case II "
                "unless you can show it never vanishes"
            ),
        )
    return (
        det,
        2,
        None,
        (
            f"changes sign or vanishes between {count} sampled states (numeric "
            "verdict): Case II"
        ),
    )


def determinant_case(system: Any, A) -> tuple[Any, int | None, list | None, str]:
    """What the ZD law divides by, and its Case.

    The divisor is ``a = A[0, 0]`` for one input and one output, ``det A``
    for as many inputs as outputs and ``det(A A^T)`` for more inputs. The
    determinant kept in the record has the parameters symbolic and is
    taken without divisions (Berkowitz) and simplified only when small. Its
    Case is decided at the model's parameter values from the entries
    normalised first (each one fraction, common factors cancelled), so that
    ``M(q)^{-1}`` written with ``LUsolve`` or ``inv()``, with named or float
    parameters, gives one verdict (``det M^{-1} = 1 / det M``). A numeric
    model's Case is the one its
    :meth:`~zdcontrol.model.base.Model.decoupling_case` states, else a
    numeric verdict from its sample states, said to be numeric.

    Parameters
    ----------
    system : Model
        The model (its states and parameter values).
    A : sympy.Matrix or callable
        The ``p x m`` decoupling matrix, ``m >= p`` (``x -> array (p, m)``
        for a numeric model).

    Returns
    -------
    determinant : sympy.Expr or callable
    case : {1, 2, None}
    singular_set : list or None
    statement : str
        The verdict, to follow the divisor's name (``"= ..."`` for a
        symbolic model).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> arm = zd.plants.two_link_arm()
    >>> A = arm.vector_relative_degree().decoupling
    >>> determinant_case(arm, A)[1:3]
    (1, None)
    """
    if not system.symbolic:
        return _numeric_case(system, A)
    p, m = A.shape
    values = dict(system.params)
    if p == m == 1:
        return (A[0, 0], *classify_decoupling(A[0, 0], system.states, values))
    M = A if m == p else A * A.T
    det = bounded_determinant(M, limit=False)
    det = tidy(det) if sp.count_ops(det) <= _FACTOR_OPS else det
    at = " (at the model's parameter values)" if values else ""
    exact = M.applyfunc(lambda e: at_values(e, values))
    normal = []
    for e in exact:
        form = rational_form(e)
        normal.append(None if form is None else form[0] / form[1])
    value = None
    if all(e is not None for e in normal):
        value = bounded_determinant(sp.Matrix(M.rows, M.cols, normal))
    num, xs, taken, back = _exact_term(
        value if value is not None else det, system.states, values, "the determinant"
    )
    if not xs:
        number = f"{float(num):.6g}" if num.is_number else str(num)
        return det, 1, None, f"= {number}{at} is a non-zero constant: Case I"
    if value is None:
        head = f"= {shown(num)}{at}"
        return (det, *_numeric(num, xs, head, "too large to normalise"))
    return (det, *_decide(num, xs, taken, back, at))
