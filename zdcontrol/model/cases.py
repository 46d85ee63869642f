"""Case I or Case II: can a decoupling term vanish on the real state space?"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import pairwise

import numpy as np
import sympy as sp

from ..symbolic.lie import _SEED, _TIDY_OPS, _exact_floats, _exact_values
from ..symbolic.names import lambdify
from ..symbolic.parsing import check_expression

__all__ = ["classify_decoupling"]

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
    function = lambdify(xs, expr, "numpy")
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
