"""Lie derivatives, relative degree and the ZD coefficients of eq. (5).

Everything here is exact sympy: the formulas of the paper are *derived* from
the model, never transcribed. Whether an expression is identically zero is
decided by a numeric zero test at seeded random points (the idea of Wolfram's
``ZeroTest``), evaluated in 30 and 60 digits, before (and instead of) any
symbolic simplification, so that the symbolic work stays bounded.
"""

from __future__ import annotations

import math
import numbers
import random
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations, pairwise

import mpmath
import numpy as np
import sympy as sp

from .exceptions import (
    ArgumentError,
    ArgumentTypeError,
    DesignError,
    RelativeDegreeError,
)
from .parsing import MAX_ORDER, check_expression, to_expression
from .validation import check_int

__all__ = [
    "RelativeDegree",
    "classify_decoupling",
    "is_zero",
    "lie_derivative",
    "zd_coefficients",
]

_SEED = 20231605
# Functions that are not analytic: an expression built with them can vanish on
# an open set without vanishing identically.
_PIECEWISE = (
    sp.Abs,
    sp.sign,
    sp.Heaviside,
    sp.Max,
    sp.Min,
    sp.floor,
    sp.ceiling,
    sp.Piecewise,
)
#: Expressions with more operations than this are not simplified for display.
_TIDY_OPS = 400


def lie_derivative(expr, field: Sequence, states: Sequence, k: int = 1) -> sp.Expr:
    """Return the ``k``-th Lie derivative of a scalar along a vector field.

    Implements eq. (6) of the paper, ``L_f^k h = (dL_f^{k-1}h/dx)^T f`` with
    ``L_f^0 h = h``.

    Parameters
    ----------
    expr : sympy.Expr or str
        The scalar function ``h(x)``.
    field : sequence of sympy.Expr or str
        The vector field ``f(x)``, one entry per state.
    states : sequence of sympy.Symbol or str
        The state symbols ``x`` (strings become real symbols).
    k : int, default 1
        The order, ``k >= 0``.

    Returns
    -------
    sympy.Expr
        ``L_f^k h``, expanded.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        If ``k`` is not an integer ``>= 0`` or the field and the states have
        different lengths.
    ExpressionError
        For a string outside the whitelist of
        :func:`~zdcontrol.parsing.parse_expression`. Strings may use the
        states and the symbols of the sympy entries.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> lie_derivative(x1**2, [x2, -x1], [x1, x2])
    2*x1*x2
    >>> lie_derivative("x1**2", ["x2", "-x1"], ["x1", "x2"], k=2)
    -2*x1**2 + 2*x2**2
    """
    k = check_order(k)
    if isinstance(states, str) or not isinstance(states, Sequence):
        raise ArgumentTypeError(
            f"states must be a list of symbols or names, got {type(states).__name__}"
        )
    if isinstance(field, str) or not isinstance(field, Sequence | sp.MatrixBase):
        raise ArgumentTypeError(
            f"field must be a list of expressions, got {type(field).__name__}"
        )
    syms = []
    for s in states:
        if isinstance(s, str) and s.isidentifier():
            syms.append(sp.Symbol(s, real=True))
        elif isinstance(s, sp.Symbol):
            syms.append(s)
        else:
            raise ArgumentTypeError(f"a state must be a Symbol or a name, got {s!r}")
    field = list(field)
    if len(field) != len(syms):
        raise ArgumentError(
            f"the field has {len(field)} entries but there are {len(syms)} states"
        )
    names = {s.name: s for s in syms}
    for item in [expr, *field]:
        if isinstance(item, sp.Basic):
            names.update({s.name: s for s in item.free_symbols if s.name not in names})
    result = to_expression(expr, names, "the expression")
    vector = [to_expression(fi, names, f"field[{i}]") for i, fi in enumerate(field)]
    for _ in range(k):
        result = sp.expand(
            sum(sp.diff(result, s) * fi for s, fi in zip(syms, vector, strict=True))
        )
    return result


def check_order(k) -> int:
    """Check a derivative order: an integer in ``0 .. MAX_ORDER``.

    Parameters
    ----------
    k : int
        Python or numpy integer.

    Returns
    -------
    int

    Raises
    ------
    ArgumentTypeError
        If ``k`` is not an integer (``bool`` included).
    ArgumentError
        If it is negative or above :data:`~zdcontrol.parsing.MAX_ORDER`.

    Examples
    --------
    >>> import numpy as np
    >>> check_order(np.int64(3))
    3
    """
    k = check_int(k, "k", low=0)
    if k > MAX_ORDER:
        raise ArgumentError(f"k must be <= {MAX_ORDER}, got {k}")
    return k


def _point_value(symbol: sp.Symbol, rng: random.Random) -> mpmath.mpf:
    magnitude = rng.uniform(0.3, 2.7)
    if symbol.is_positive or symbol.is_nonnegative:
        return mpmath.mpf(magnitude)
    if symbol.is_negative or symbol.is_nonpositive:
        return mpmath.mpf(-magnitude)
    return mpmath.mpf(magnitude if rng.random() < 0.5 else -magnitude)


def is_zero(expr, values: dict | None = None, points: int = 4) -> bool | None:
    """Numeric zero test: is ``expr`` identically zero?

    The expression is evaluated, with ``values`` substituted, at ``points``
    seeded random points of its other free symbols (signs respecting their
    assumptions), in 30 and in 60 significant digits. A non-zero value shows
    up equal in both precisions; an identically zero expression gives
    rounding noise that shrinks with the precision. The answer is exact with
    probability one for analytic expressions (the idea of Wolfram's
    ``ZeroTest``); expressions with ``Abs``, ``sign``, ``Max``... are tried at
    64 points at least. No symbolic simplification is done.

    Parameters
    ----------
    expr : sympy.Expr
        The expression.
    values : dict of sympy.Symbol to float, optional
        Symbols held at fixed values (the model's parameters).
    points : int, default 4
        Valid points to evaluate at.

    Raises
    ------
    ExpressionError
        If ``expr`` is not a sympy expression zdcontrol accepts (strings are
        refused: parse them first).

    Returns
    -------
    bool or None
        ``True`` if zero at every point, ``False`` if non-zero somewhere,
        ``None`` if no point of the domain could be evaluated.

    Examples
    --------
    >>> import sympy as sp
    >>> x, k = sp.symbols("x k", real=True)
    >>> is_zero(sp.sin(x)**2 + sp.cos(x)**2 - 1)
    True
    >>> is_zero((k - 2) * x, {k: 2.0}), is_zero((k - 2) * x)
    (True, False)
    """
    expr = check_expression(expr)
    if expr.is_zero is True or expr == 0:
        return True
    fixed = {s: mpmath.mpf(repr(float(v))) for s, v in (values or {}).items()}
    free = sorted(expr.free_symbols, key=lambda s: s.name)
    try:
        function = sp.lambdify(free, expr, modules="mpmath")
    except Exception:
        return None
    if expr.has(*_PIECEWISE):
        points = max(points, 64)  # may vanish on an open set: look harder
    rng = random.Random(_SEED)
    valid = 0
    for _ in range(8 * points):
        point = [fixed[s] if s in fixed else _point_value(s, rng) for s in free]
        try:
            with mpmath.workdps(30):
                low = mpmath.mpmathify(function(*point))
            with mpmath.workdps(60):
                high = mpmath.mpmathify(function(*[mpmath.mpf(p) for p in point]))
        except (ArithmeticError, ValueError, TypeError, OverflowError):
            continue
        if isinstance(high, mpmath.mpc) and abs(high.imag) > 1e-40 * (1 + abs(high)):
            continue
        if not (mpmath.isfinite(low) and mpmath.isfinite(high)):
            continue
        valid += 1
        if high != 0 and abs(low - high) <= 1e-12 * abs(high):
            return False
        if valid >= points:
            break
    return True if valid else None


def tidy(expr: sp.Expr) -> sp.Expr:
    """A compact form of an expression, with bounded effort.

    Zero (by :func:`is_zero`) becomes ``0``; small expressions are factored
    (``sympy.factor``), larger ones are only expanded.

    Parameters
    ----------
    expr : sympy.Expr

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> import sympy as sp
    >>> x, k = sp.symbols("x k")
    >>> tidy(2*k*x - 2*k)
    2*k*(x - 1)
    """
    expr = check_expression(expr)
    if is_zero(expr):
        return sp.S.Zero
    if sp.count_ops(expr) > _TIDY_OPS:
        return sp.expand(expr)
    try:
        return sp.factor(sp.cancel(expr))
    except (sp.PolynomialError, NotImplementedError):
        return expr


@dataclass(frozen=True)
class RelativeDegree:
    """The relative degree of a single-output system and its decoupling term.

    Returned by :meth:`AffineSystem.relative_degree`; ``int()`` of it is the
    degree. Each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    degree : int
        The relative degree ``r``: the first ``r`` with ``L_G L_f^{r-1} h`` not
        zero at the model's parameter values.
    decoupling : sympy.Expr
        ``L_G L_f^{r-1} h`` (symbolic parameters kept).
    case : {1, 2, None}
        1 when the decoupling term, at the model's parameter values, is a
        non-zero constant or provably never zero on the real state space (the
        ZD law is defined everywhere); 2 when it vanishes at some real state
        (the divided-by-zero, DBZ, problem); ``None`` when neither could be
        decided (see ``statement``; treat it like Case II to be safe).
    dbz_set : list or None
        For Case II, the real states where the decoupling term vanishes, as
        the union of the listed conditions: an ``Eq`` in the states (``Eq(x1,
        x3)``), an ``And`` of ``Eq`` that must hold together (``x1 = x2 = 0``),
        a periodic family in an integer symbol ``k`` (``Eq(x1, k*pi + pi/2)``
        for every integer ``k``), or the implicit equation ``Eq(expr, 0)``
        when no closed form was found. Values are exact. ``None`` otherwise.
    statement : str, default ""
        The verdict in words, with its reason (a proof of one sign, the zero
        set, or why it is undecided), and any coupling that vanished at the
        model's parameter values.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> rd = flexible_joint().relative_degree()
    >>> rd.degree, rd.case, rd.dbz_set
    (4, 1, None)
    >>> rd.decoupling
    K_g*K_m*K_s/(J_h*J_l*R_m)
    >>> rd2 = flexible_joint(output="nonlinear").relative_degree()
    >>> int(rd2), rd2.case, rd2.dbz_set
    (2, 2, [Eq(x1, x3)])
    >>> rd3 = flexible_joint(output="x1 + sin(x1)").relative_degree()
    >>> rd3.case, rd3.dbz_set
    (2, [Eq(x1, 2*pi*k + pi)])
    """

    degree: int
    decoupling: sp.Expr
    case: int | None
    dbz_set: list | None
    statement: str = ""

    def __int__(self) -> int:
        return self.degree


def find_relative_degree(system) -> RelativeDegree:
    """The relative degree of an :class:`~zdcontrol.AffineSystem`.

    Parameters
    ----------
    system : AffineSystem
        The model; its parameter values decide what is zero.

    Returns
    -------
    RelativeDegree

    Raises
    ------
    RelativeDegreeError
        If ``L_G L_f^k h`` is zero at the model's values for every ``k < n``.

    Examples
    --------
    A coupling ``b`` that is zero at the model's value raises the degree:

    >>> import zdcontrol as zd
    >>> sys = zd.AffineSystem(["x1", "x2"], ["x2", 0], ["b", 1], "x1",
    ...                       params={"b": 0.0})
    >>> rd = find_relative_degree(sys)
    >>> rd.degree, rd.statement.split(";")[0]
    (2, 'L_G L_f^0 h = b is zero at the parameter values b = 0.0')
    """
    values = dict(system.params)
    notes = []
    for k in range(system.nstates):
        entries = list(system._lie_g_raw(k))
        zero = [_zero_at(e, values) for e in entries]
        if all(zero):
            if not all(is_zero(e) for e in entries):
                used = sorted(
                    set().union(*(e.free_symbols for e in entries)) & set(values),
                    key=str,
                )
                shown = ", ".join(f"{p} = {values[p]!r}" for p in used)
                term = system.lie_g(k)
                notes.append(
                    f"L_G L_f^{k} h = {term} is zero at the parameter values {shown}"
                )
            continue
        term = system.lie_g(k)
        scalar = term if system.ninputs == 1 else sum(e**2 for e in term)
        case, dbz, verdict = classify_decoupling(scalar, system.states, values)
        statement = "; ".join([*notes, f"L_G L_f^{k} h {verdict}"])
        return RelativeDegree(k + 1, term, case, dbz, statement)
    extra = f" ({'; '.join(notes)})" if notes else ""
    raise RelativeDegreeError(
        f"the output {system.h} of {system.name} has no relative degree: "
        f"L_G L_f^k h is identically zero for k = 0..{system.nstates - 1}{extra}, so "
        "the input never affects it. Choose an output that the input reaches"
        + (" or other parameter values." if notes else ".")
    )


def _zero_at(expr: sp.Expr, values: dict) -> bool:
    verdict = is_zero(expr, values)
    if verdict is None:
        return tidy(_exact_floats(expr.xreplace(_exact_values(values)))) == 0
    return verdict


def _exact(value: float) -> sp.Rational:
    return sp.Rational(repr(float(value)))


def _exact_values(values: dict) -> dict:
    return {p: _exact(v) for p, v in values.items()}


def _exact_floats(expr: sp.Expr) -> sp.Expr:
    return expr.xreplace({f: _exact(f) for f in expr.atoms(sp.Float)})


# Functions continuous on the whole real line.
_CONTINUOUS = (
    sp.sin,
    sp.cos,
    sp.exp,
    sp.sinh,
    sp.cosh,
    sp.tanh,
    sp.atan,
    sp.asinh,
    sp.Abs,
    sp.Max,
    sp.Min,
)


def _continuous(expr: sp.Expr) -> bool:
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Pow):
            if not (node.exp.is_Integer and node.exp >= 0):
                return False
        elif isinstance(node, sp.Function) and not isinstance(node, _CONTINUOUS):
            return False
    return True


def _sign_change(expr: sp.Expr, xs: list) -> bool:
    function = sp.lambdify(xs, expr, modules="numpy")
    rng = np.random.default_rng(_SEED)
    n = len(xs)
    points = np.concatenate(
        [rng.uniform(-4, 4, (400, n)), rng.uniform(-40, 40, (100, n)), np.zeros((1, n))]
    )
    with np.errstate(all="ignore"):
        try:
            values = np.asarray(function(*points.T), dtype=complex)
        except (ArithmeticError, ValueError, TypeError):
            return False
    values = np.broadcast_to(values, (len(points),))
    ok = np.isfinite(values) & (np.abs(values.imag) <= 1e-12 * (1 + np.abs(values)))
    real = values.real[ok]
    return bool(np.any(real > 0) and np.any(real < 0))


def _bounded_away(expr: sp.Expr) -> bool:
    trig = {a: sp.AccumBounds(-1, 1) for a in expr.atoms(sp.sin, sp.cos)}
    if not trig:
        return False
    try:
        bounds = expr.xreplace(trig)
    except (TypeError, ValueError, NotImplementedError):
        return False
    if isinstance(bounds, sp.AccumBounds):
        return bool(bounds.min > 0 or bounds.max < 0)
    return bool(bounds.is_number and bounds != 0 and bounds.is_real)


def _family_symbol(names: set) -> sp.Symbol:
    for name in ("k", "n", "j", "k_"):
        if name not in names:
            return sp.Symbol(name, integer=True)
    return sp.Dummy("k", integer=True)


def _solution_set(solution, x: sp.Symbol, k: sp.Symbol) -> list | None:
    parts = solution.args if isinstance(solution, sp.Union) else (solution,)
    points: list = []
    families: dict = {}
    for part in parts:
        if isinstance(part, sp.FiniteSet):
            if not all(p.is_real for p in part):
                return None
            points.extend(part)
        elif isinstance(part, sp.ImageSet) and part.base_sets == (sp.S.Integers,):
            (n,) = part.lamda.variables
            expr = sp.expand(part.lamda.expr)
            period = sp.diff(expr, n)
            if period.has(n) or not period.is_number or period == 0:
                return None
            families.setdefault(abs(period), []).append(expr.subs(n, 0))
        else:
            return None
    result = [sp.Eq(x, p) for p in sorted(points, key=sp.default_sort_key)]
    for period, offsets in families.items():
        base = sp.S.Zero if offsets[0].is_number else offsets[0]
        shifts = [sp.Mod(sp.expand(o - base), period) for o in offsets]
        if not all(d.is_number for d in shifts):
            return None
        reduced = sorted(set(shifts), key=float)
        count = len(reduced)
        step = period / count
        if count > 1 and all(
            sp.simplify(b - a - step) == 0 for a, b in pairwise(reduced)
        ):
            result.append(sp.Eq(x, base + reduced[0] + k * step))
        else:
            result.extend(sp.Eq(x, base + d + k * period) for d in reduced)
    return result


def _zero_set(f: sp.Expr, xs: list, k: sp.Symbol) -> tuple[str, list, str]:
    """``("never" | "vanishes" | "unknown", conditions, reason)`` for one factor."""
    try:
        if f.is_positive or f.is_negative:
            return "never", [], f"{f} is of one sign"
    except (TypeError, ValueError, RecursionError):
        pass
    if f.is_polynomial(*xs):
        poly = sp.Poly(f, *xs)
        if len(xs) == 1:
            try:
                roots = sorted(set(poly.real_roots()), key=sp.default_sort_key)
            except (sp.PolynomialError, NotImplementedError, sp.DomainError):
                roots = None
            if roots == []:
                return "never", [], f"the polynomial {f} has no real root"
            if roots:
                return "vanishes", [sp.Eq(xs[0], r) for r in roots], ""
        terms = poly.terms()
        if all(all(e % 2 == 0 for e in mono) for mono, _ in terms):
            signs = {sp.sign(c) for _, c in terms}
            if len(signs) == 1:
                if any(not any(mono) for mono, _ in terms):
                    return (
                        "never",
                        [],
                        f"{f} is a sum of even powers with coefficients of one sign",
                    )
                if all(sum(1 for e in mono if e) == 1 for mono, _ in terms):
                    return "vanishes", [sp.And(*[sp.Eq(x, 0) for x in xs])], ""
    for x in xs:
        if f.is_polynomial(x) and sp.degree(f, x) == 1:
            a = sp.diff(f, x)
            if a.is_number and a != 0:
                return "vanishes", [sp.Eq(x, sp.expand(-f.subs(x, 0) / a))], ""
    if _bounded_away(f):
        return "never", [], f"{f} is bounded away from 0 (|sin|, |cos| <= 1)"
    if sp.count_ops(f) <= (40 if len(xs) == 1 else 20):
        for x in xs:
            try:
                solution = sp.solveset(f, x, sp.S.Reals)
            except (NotImplementedError, ValueError, TypeError):
                continue
            if solution is sp.S.EmptySet and len(xs) == 1:
                return "never", [], f"{f} = 0 has no real solution"
            conditions = _solution_set(solution, x, k)
            if conditions:
                return "vanishes", conditions, ""
    if _continuous(f) and _sign_change(f, xs):
        return "vanishes", [sp.Eq(f, 0, evaluate=False)], ""
    return "unknown", [sp.Eq(f, 0, evaluate=False)], ""


def _poles(denom: sp.Expr, xs: list, k: sp.Symbol, back: dict) -> str:
    """A note on where a Case I term is infinite (its denominator vanishes)."""
    if not denom.has(*xs):
        return ""
    poles: list[sp.Basic] = []
    for factor in sp.factor_list(denom)[1]:
        inside = [x for x in xs if factor[0].has(x)]
        if inside:
            verdict, conditions, _ = _zero_set(factor[0], inside, k)
            if verdict != "never":
                poles.extend(c.xreplace(back) for c in conditions)
    if not poles:
        return ""
    return f"; note that it is infinite (undefined) on {poles}"


def classify_decoupling(
    expr: sp.Expr, states: Sequence[sp.Symbol], values: dict
) -> tuple[int | None, list | None, str]:
    """Decide whether a decoupling term can vanish (Case II) or not (Case I).

    The parameter values are substituted as exact decimals (``0.0021`` is
    ``21/10000``), the numerator is factored, and each factor is either
    proved never zero on the real state space (one sign, a polynomial
    without real roots, a sum of even powers, bounds of ``sin``/``cos``, an
    empty real solution set) or shown to vanish (an exact real zero set, or a
    sign change of a continuous factor at seeded sample points, reported as
    the implicit equation). The work is bounded: no general ``simplify`` and
    no ``solve`` of large expressions.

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

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> classify_decoupling(2 + sp.sin(x1), [x1, x2], {})[:2]
    (1, None)
    >>> classify_decoupling(x1**2 + x2**2, [x1, x2], {})[:2]
    (2, [Eq(x1, 0) & Eq(x2, 0)])
    """
    real = {s: sp.Symbol(s.name, real=True) for s in states}
    back = {v: s for s, v in real.items()}
    term = check_expression(expr, "the decoupling term")
    num = _exact_floats(term.xreplace(_exact_values(values)).xreplace(real))
    xs = [real[s] for s in states if num.has(real[s])]
    at_values = " (at the model's parameter values)" if values else ""
    if not xs:
        shown = f"{float(num):.6g}" if num.is_number else str(num)
        return 1, None, f"= {shown}{at_values} is a non-zero constant: Case I"
    small = sp.count_ops(num) <= _TIDY_OPS
    numer, denom = num, sp.S.One
    factors: list = [(num, 1)]
    if small:
        try:
            numer, denom = sp.fraction(sp.cancel(num))
            factors = sp.factor_list(numer)[1]
        except (sp.PolynomialError, NotImplementedError):
            factors = [(numer, 1)]
    k = _family_symbol({s.name for s in states} | {p.name for p in values})
    found, unknown, reasons = [], [], []
    for factor, _ in factors:
        inside = [x for x in xs if factor.has(x)]
        if not inside:
            continue
        verdict, conditions, reason = _zero_set(factor, inside, k)
        conditions = [c.xreplace(back) for c in conditions]
        if verdict == "never":
            reasons.append(reason)
        elif verdict == "vanishes":
            found.extend(conditions)
        else:
            unknown.append((factor.xreplace(back), conditions))
    shown = num.xreplace(back)
    if not found and not unknown:
        return (
            1,
            None,
            f"= {shown}{at_values} never vanishes on the real state space "
            f"({'; '.join(reasons) or 'its numerator is a non-zero constant'}): "
            "Case I" + _poles(denom, xs, k, back),
        )
    family = any(c.has(k) for c in found)
    note = f" (for every integer {k})" if family else ""
    if found:
        dbz = found + [c for _, conds in unknown for c in conds]
        text = f"= {shown}{at_values} vanishes on {dbz}{note}: Case II"
        if unknown:
            text += (
                "; whether "
                + ", ".join(f"{f} = 0" for f, _ in unknown)
                + " has real solutions was not decided (listed as equations)"
            )
        return 2, dbz, text
    return (
        None,
        None,
        f"= {shown}{at_values}: undecided; no proof that "
        + ", ".join(str(f) for f, _ in unknown)
        + " keeps one sign and no real zero found at 500 sample points. Treat it "
        "as Case II (guard the ZD law or use ZGD) unless you can show it never "
        "vanishes",
    )


def zd_coefficients(lambdas: Sequence[float], degree: int | None = None) -> tuple:
    """Coefficients ``c_1..c_n`` of the ZD error equation (5).

    ``c_k`` is the ``k``-th elementary symmetric polynomial of the
    ``lambda_i``, so that ``z^n + c_1 z^{n-1} + ... + c_n = prod(z + lambda_i)``
    and the characteristic roots of the error dynamics are ``-lambda_i``.

    Parameters
    ----------
    lambdas : sequence of float
        The ZD design parameters, all finite and positive (repeated values
        allowed).
    degree : int, optional
        The relative degree the design is for; when given, the number of
        lambdas must equal it.

    Returns
    -------
    tuple of float
        ``(c_1, ..., c_n)``.

    Raises
    ------
    DesignError
        If the count does not match ``degree`` or a value is not finite and
        positive.

    Examples
    --------
    >>> zd_coefficients([1, 2])
    (3.0, 2.0)
    """
    lams = validate_lambdas(lambdas, degree)
    return tuple(
        float(sum(math.prod(c) for c in combinations(lams, k)))
        for k in range(1, len(lams) + 1)
    )


def _real_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def validate_lambdas(lambdas, degree: int | None = None) -> tuple:
    """Check ZD design parameters and return them as a tuple of floats.

    Parameters
    ----------
    lambdas : float or sequence of float
        One value per ZD order. A single number is accepted only when
        ``degree`` is given, and is then repeated ``degree`` times.
    degree : int, optional
        The relative degree.

    Returns
    -------
    tuple of float

    Raises
    ------
    DesignError
        On a wrong count or a value that is not finite and positive.
    ArgumentTypeError
        If ``lambdas`` is not a real number or a sequence of real numbers
        (strings and booleans are refused).

    Examples
    --------
    >>> import numpy as np
    >>> validate_lambdas(np.int64(5), degree=2)
    (5.0, 5.0)
    """
    if isinstance(lambdas, np.ndarray) and lambdas.ndim == 0:
        lambdas = lambdas[()]
    if _real_number(lambdas):
        if degree is None:
            raise DesignError("give one lambda per order, as a sequence")
        lambdas = [lambdas] * check_int(degree, "degree", low=1)
    if isinstance(lambdas, str) or not isinstance(lambdas, Sequence | np.ndarray):
        raise ArgumentTypeError(
            f"lambdas must be a positive number or a sequence of them, got "
            f"{type(lambdas).__name__} {lambdas!r}"
        )
    for value in lambdas:
        if not _real_number(value):
            raise ArgumentTypeError(
                f"every lambda must be a real number, got {type(value).__name__} "
                f"{value!r}"
            )
    lams = tuple(float(v) for v in lambdas)
    if not lams:
        raise DesignError("at least one lambda is required")
    if degree is not None and len(lams) != degree:
        raise DesignError(
            f"got {len(lams)} lambda(s) but the relative degree is {degree}: "
            f"a ZD controller of order {degree} needs exactly {degree} lambdas "
            "(or one number, repeated)"
        )
    bad = [v for v in lams if not (math.isfinite(v) and v > 0)]
    if bad:
        raise DesignError(
            f"every lambda must be finite and > 0 (they are minus the closed-loop "
            f"error poles); got {bad}"
        )
    return lams
