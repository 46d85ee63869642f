"""Where a real expression vanishes: exact zero sets, proofs of one sign.

:func:`zero_set` answers for one factor of a decoupling term, exactly where
it can: one sign from assumptions, real roots of a polynomial in one state,
sums of terms each bounded below with equality attainable (squares, even
powers, ``|g|``, ``1 - cos g``, ``cosh g - 1``, and groups of terms in one
state minimised exactly, polynomials by their critical points, sums of
``sin``/``cos`` of one angle through ``t = tan(x/2)``), quadratic forms,
equations linear in a state, bounds of ``sin``/``cos``, real solution sets.
What is left is sampled (:mod:`zdcontrol.model.samples`), and a sample is
never contradicted: its own zeros are looked for first.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise, product

import sympy as sp

from ..symbolic.display import shown
from .samples import sample_zero

__all__ = ["Families", "sum_rule", "zero_set"]

#: Expressions with more operations than this are not solved symbolically.
_SOLVE_OPS = 40
#: Polynomials of higher degree are not minimised through their critical
#: points (their real roots are still counted exactly).
_BOUND_DEGREE = 8


class Families:
    """Integer symbols for periodic families of zeros, named when used.

    :meth:`new` hands out anonymous integer symbols while the analysis tries
    its rules; :meth:`name` renames those left in a result ``k``, ``n``,
    ``j``, ... in order of appearance, skipping names already in use.

    Parameters
    ----------
    taken : set of str
        Names already in use (states, parameters).

    Examples
    --------
    >>> import sympy as sp
    >>> fam = Families({"k"})
    >>> a, b = fam.new(), fam.new()
    >>> fam.name([sp.Eq(sp.Symbol("x"), sp.pi * b)])
    [Eq(x, pi*n)]
    """

    def __init__(self, taken: set[str]) -> None:
        self.taken = set(taken)

    def new(self) -> sp.Symbol:
        """A new anonymous integer symbol."""
        return sp.Dummy("k", integer=True)

    def name(self, conditions: list) -> list:
        """``conditions`` with their anonymous integers named."""
        keys: dict = {}
        mask = sp.Symbol("_")
        for condition in conditions:
            for eq in condition.atoms(sp.Eq):
                dummies = [
                    d
                    for d in eq.free_symbols
                    if isinstance(d, sp.Dummy) and d.is_integer
                ]
                masked = str(eq.xreplace(dict.fromkeys(dummies, mask)))
                for d in dummies:
                    keys[d] = min(keys.get(d, masked), masked)
        order = sorted(keys, key=lambda d: keys[d])
        names = (n for n in ("k", "n", "j", "l", *(f"k{i}" for i in range(1, 99))))
        mapping = {}
        for dummy in order:
            name = next(n for n in names if n not in self.taken)
            mapping[dummy] = sp.Symbol(name, integer=True)
        return [c.xreplace(mapping) for c in conditions]


@dataclass(frozen=True)
class _Bound:
    """``f >= low`` everywhere; ``f == low`` exactly on ``where`` (a union of
    conditions), or nowhere when ``where`` is None."""

    low: sp.Expr
    where: list | None


def _sign(number: sp.Expr) -> int | None:
    """The exact sign of a real algebraic or transcendental constant."""
    if number.is_Rational:
        return int(sp.sign(number))
    value = sp.N(number, 50)
    if not value.is_real:
        return None
    if abs(value) > sp.Float("1e-30"):
        return 1 if value > 0 else -1
    if sp.count_ops(number) > _SOLVE_OPS:
        return None
    try:
        if sp.minimal_polynomial(number, sp.Dummy()).is_Symbol:
            return 0
    except (NotImplementedError, ValueError, TypeError, sp.PolynomialError):
        return None
    return None


def _solution_set(solution, x: sp.Symbol, families: Families) -> list | None:
    parts = solution.args if isinstance(solution, sp.Union) else (solution,)
    points: list = []
    periods: dict = {}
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
            periods.setdefault(abs(period), []).append(expr.subs(n, 0))
        else:
            return None
    result = [sp.Eq(x, p) for p in sorted(points, key=sp.default_sort_key)]
    for period, offsets in periods.items():
        k = families.new()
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


def _solve(equation: sp.Expr, xs: list, families: Families) -> list | None:
    """Exact real conditions for ``equation = 0`` (a union), or None."""
    if sp.count_ops(equation) > _SOLVE_OPS:
        return None
    for x in xs:
        if not equation.has(x):
            continue
        try:
            solution = sp.solveset(equation, x, sp.S.Reals)
        except (NotImplementedError, ValueError, TypeError):
            continue
        if solution is sp.S.EmptySet and len(xs) == 1:
            return []
        conditions = _solution_set(solution, x, families)
        if conditions:
            return conditions
    return None


def _vanishing(g: sp.Expr, xs: list, families: Families) -> list | None:
    """Where ``g = 0`` exactly ([] if never), None if not known."""
    inside = [x for x in xs if g.has(x)]
    verdict, conditions, _ = zero_set(g, inside, families)
    if verdict == "never":
        return []
    implicit = not g.is_Symbol and conditions == [sp.Eq(g, 0, evaluate=False)]
    if verdict == "vanishes" and not implicit:
        return conditions
    return None


def _term_bound(term: sp.Expr, xs: list, families: Families) -> _Bound | None:
    """A lower bound of one product ``c * g``, attained exactly where known."""
    c, rest = term.as_coeff_Mul()
    if not rest.has(*xs):
        return _Bound(term, [sp.true])
    factors = sp.Mul.make_args(rest)
    if len(factors) == 1:
        (g,) = factors
        if isinstance(g, sp.cos | sp.sin) and c != 0:
            target = -1 if c > 0 else 1
            reached = _solve(g - target, xs, families)
            return None if reached is None else _Bound(-abs(c), reached)
        if isinstance(g, sp.cosh) and c > 0:
            reached = _vanishing(g.args[0], xs, families)
            return None if reached is None else _Bound(c, reached or None)
    if c <= 0:
        return None
    # a product of factors that are >= 0: >= 0, = 0 where one of them is
    where: list = []
    for g in factors:
        if isinstance(g, sp.Pow) and g.exp.is_Integer and g.exp > 0 and g.exp % 2 == 0:
            base = g.base
        elif isinstance(g, sp.Abs):
            base = g.args[0]
        elif isinstance(g, sp.exp | sp.cosh) or g.is_positive or _positive(g):
            continue
        else:
            return None
        zeros = _vanishing(base, xs, families)
        if zeros is None:
            return None
        where.extend(zeros)
    return _Bound(sp.S.Zero, where or None)


def _polynomial_bound(p: sp.Expr, x: sp.Symbol) -> _Bound | None:
    poly = sp.Poly(p, x)
    degree = poly.degree()
    if degree <= 0:
        return _Bound(p, [sp.true])
    if degree % 2 or poly.LC() < 0 or degree > _BOUND_DEGREE:
        return None
    candidates = sorted(set(poly.diff(x).real_roots()), key=sp.default_sort_key)
    values = [(poly.eval(r), r) for r in candidates]
    low = min((v for v, _ in values), key=lambda v: sp.N(v, 30))
    where = [sp.Eq(x, r) for v, r in values if _sign(v - low) == 0]
    return _Bound(low, where)


def _trig_bound(F: sp.Expr, x: sp.Symbol, families: Families) -> _Bound | None:
    """Bound a polynomial in ``sin(x)``, ``cos(x)`` through ``t = tan(x/2)``."""
    s, c, t = sp.Dummy("s"), sp.Dummy("c"), sp.Dummy("t", real=True)
    P = sp.expand(sp.expand_trig(F)).xreplace({sp.sin(x): s, sp.cos(x): c})
    if P.has(x) or not P.is_polynomial(s, c):
        return None
    Q = sp.together(P.xreplace({c: (1 - t**2) / (1 + t**2), s: 2 * t / (1 + t**2)}))
    numer, denom = sp.fraction(Q)
    if sp.Poly(numer, t).degree() > 2 * _BOUND_DEGREE:
        return None
    slope = sp.Poly(sp.expand(sp.diff(numer, t) * denom - numer * sp.diff(denom, t)), t)
    if slope.is_zero:
        return _Bound(P.xreplace({s: 0, c: 1}), [sp.true])
    at_pi = P.xreplace({s: 0, c: -1})
    values = [
        (sp.cancel(Q.xreplace({t: r})), 2 * sp.atan(r)) for r in slope.real_roots()
    ]
    values.append((at_pi, sp.pi))
    low = min((v for v, _ in values), key=lambda v: sp.N(v, 30))
    n = sp.Dummy("n", integer=True)
    angles = [a for v, a in values if _sign(v - low) == 0]
    union = sp.Union(
        *(sp.ImageSet(sp.Lambda(n, a + 2 * sp.pi * n), sp.S.Integers) for a in angles)
    )
    where = _solution_set(union, x, families)
    return None if where is None else _Bound(low, where)


def _quadratic_bound(F: sp.Expr, xs: list) -> _Bound | None:
    poly = sp.Poly(F, *xs)
    if poly.total_degree() > 2:
        return None
    H = sp.hessian(F, xs)
    if not H.is_positive_semidefinite:
        return None
    grad = sp.Matrix([sp.diff(F, x) for x in xs])
    solutions = sp.solve(list(grad), xs, dict=True)
    if not solutions:
        return None
    (stationary,) = solutions
    low = sp.expand(F.xreplace(stationary))
    if low.has(*xs):
        return None
    where = sp.And(*(sp.Eq(x, v) for x, v in stationary.items()))
    return _Bound(low, [where])


def _group_bound(terms: list, xs: list, families: Families) -> _Bound | None:
    F = sp.Add(*terms)
    if len(terms) == 1:
        bound = _term_bound(F, xs, families)
        if bound is not None:
            return bound
    if len(xs) == 1:
        (x,) = xs
        if F.is_polynomial(x):
            return _polynomial_bound(F, x)
        trig = _trig_bound(F, x, families)
        if trig is not None:
            return trig
    if F.is_polynomial(*xs):
        quadratic = _quadratic_bound(F, xs)
        if quadratic is not None:
            return quadratic
    if len(terms) == 1:
        return None
    return _sum_of_bounds([_term_bound(t, xs, families) for t in terms])


def _sum_of_bounds(bounds: list, constant: sp.Expr = sp.S.Zero) -> _Bound | None:
    """The bound of a sum: the bounds added; reached where all are reached."""
    known = [b for b in bounds if b is not None]
    if len(known) < len(bounds):
        return None
    low = constant + sp.Add(*(b.low for b in known))
    wheres = [b.where for b in known]
    if any(w is None for w in wheres):
        return _Bound(low, None)
    return _Bound(low, _conjunction(wheres))


def _conjunction(unions: list) -> list:
    """The intersection of unions of conditions, as a union of ``And``."""
    result = []
    for combo in product(*unions):
        parts = [c for c in combo if c is not sp.true]
        result.append(sp.And(*parts) if parts else sp.true)
    return result


def _groups(terms: list, xs: list) -> list[tuple[list, list]]:
    """Split terms into groups sharing no state (connected components)."""
    groups: list[tuple[set, list]] = []
    for term in terms:
        used = {x for x in xs if term.has(x)}
        joined = [g for g in groups if g[0] & used]
        for g in joined:
            groups.remove(g)
            used |= g[0]
        merged = [t for g in joined for t in g[1]] + [term]
        groups.append((used, merged))
    return [([x for x in xs if x in used], ts) for used, ts in groups]


def _lower_bound(f: sp.Expr, xs: list, families: Families) -> _Bound | None:
    constant = sp.S.Zero
    terms = []
    for term in sp.Add.make_args(f):
        if term.has(*xs):
            terms.append(term)
        else:
            constant += term
    groups = _groups(terms, xs)
    return _sum_of_bounds([_group_bound(ts, g, families) for g, ts in groups], constant)


def _consistent(condition) -> bool | None:
    """Whether a conjunction of equations has a real solution (None: unknown)."""
    if condition is sp.true:
        return True
    equations = [condition] if isinstance(condition, sp.Eq) else list(condition.args)
    if not all(isinstance(e, sp.Eq) for e in equations):
        return None
    integers = {s: 0 for e in equations for s in e.free_symbols if s.is_integer}
    exprs = [(e.lhs - e.rhs).xreplace(integers) for e in equations]
    unknowns = sorted(set().union(*(e.free_symbols for e in exprs)), key=str)
    if sum(sp.count_ops(e) for e in exprs) > 4 * _SOLVE_OPS:
        return None
    try:
        solutions = sp.solve(exprs, unknowns, dict=True)
    except (NotImplementedError, ValueError, TypeError):
        return None
    if any(all(v.is_real for v in sol.values()) for sol in solutions):
        return True
    polynomial = all(e.is_polynomial(*unknowns) for e in exprs)
    return False if polynomial and not solutions else None


def sum_rule(f: sp.Expr, xs: list, families: Families) -> tuple | None:
    """Decide ``f = 0`` from a lower bound of ``f`` or of ``-f``.

    ``f`` is split into groups of terms that share no state; each group is
    bounded below (a polynomial or a sum of ``sin``/``cos`` of one state
    minimised exactly, a quadratic form, or a product of squares, even powers,
    ``|g|``, a multiple of ``cos g``, ``sin g`` or ``cosh g``), with the
    states where the bound is reached. The bounds add up to a bound of
    ``f``; where it is 0, ``f`` vanishes exactly where every group reaches
    its bound.

    Parameters
    ----------
    f : sympy.Expr
        Exact, in real states.
    xs : list of sympy.Symbol
    families : Families

    Returns
    -------
    tuple or None
        ``(verdict, conditions, reason)`` as :func:`zero_set`, or None when
        no bound decides.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> sum_rule(x1**2 + (x2 - 1)**2, [x1, x2], Families(set()))[:2]
    ('vanishes', [Eq(x1, 0) & Eq(x2, 1)])
    >>> sum_rule(x1**2 - x2, [x1, x2], Families(set())) is None
    True
    """
    for sign in (1, -1):
        g = sign * f
        forms = [sp.expand(g)] if g.is_polynomial(*xs) else []
        bound = None
        for form in [*forms, g]:
            bound = _lower_bound(form, xs, families)
            if bound is not None:
                break
        if bound is None or _sign(bound.low) not in (0, 1):
            continue
        if _sign(bound.low) == 1:
            side = "positive" if sign == 1 else "negative"
            return (
                "never",
                [],
                (
                    f"{shown(f)} is {side}: a sum of terms each bounded, "
                    f"{'' if sign == 1 else '-'}f >= {bound.low}"
                ),
            )
        where = [c for c in bound.where or [] if _consistent(c) is not False]
        if not where:
            return (
                "never",
                [],
                (
                    f"{shown(f)} is a sum of terms each bounded, the bounds add up "
                    "to 0 and are never all reached at one state"
                ),
            )
        if all(_consistent(c) for c in where):
            return "vanishes", where, ""
    return None


def _half_angle(f: sp.Expr, x: sp.Symbol):
    """``f`` as a polynomial ``N(t)`` in ``t = tan(x/2)`` times a positive
    factor, when ``f`` is a polynomial in ``sin(x)``, ``cos(x)``; and ``f`` at
    ``x = pi`` (``t`` infinite). None otherwise."""
    s, c = sp.Dummy("s"), sp.Dummy("c")
    P = sp.expand(sp.expand_trig(f)).xreplace({sp.sin(x): s, sp.cos(x): c})
    if P.has(x) or not P.is_polynomial(s, c):
        return None
    t = sp.Dummy("t", real=True)
    Q = sp.together(P.xreplace({c: (1 - t**2) / (1 + t**2), s: 2 * t / (1 + t**2)}))
    numer, _ = sp.fraction(Q)  # the denominator is a power of 1 + t^2 > 0
    return sp.Poly(sp.expand(numer), t), P.xreplace({s: 0, c: -1})


def _one_angle(f: sp.Expr, x: sp.Symbol, families: Families):
    """Exact zeros of a polynomial in ``sin(x)``, ``cos(x)``: the real roots of
    ``N(t)``, ``t = tan(x/2)``, counted by Sturm sequences, and ``x = pi``."""
    form = _half_angle(f, x)
    if form is None:
        return None
    poly, at_pi = form
    if poly.is_zero:
        return None
    count = poly.count_roots()
    if count == 0 and at_pi != 0:
        return (
            "never",
            [],
            (
                f"{shown(f)} has no real zero: in t = tan({x}/2) it is a polynomial of "
                f"degree {poly.degree()} without real roots, and it is {shown(at_pi)} "
                f"at {x} = pi"
            ),
        )
    n = sp.Dummy("n", integer=True)
    angles = [
        2 * sp.atan(r) for r in sorted(set(poly.real_roots()), key=sp.default_sort_key)
    ]
    angles += [sp.pi] if at_pi == 0 else []
    union = sp.Union(
        *(sp.ImageSet(sp.Lambda(n, a + 2 * sp.pi * n), sp.S.Integers) for a in angles)
    )
    where = _solution_set(union, x, families)
    return ("vanishes", where, "") if where else None


def _positive(expr: sp.Expr) -> bool:
    """Whether bounds of ``sin``/``cos`` make ``expr`` positive."""
    return _bounded_away(expr) and bool(
        expr.xreplace({a: 0 for a in expr.atoms(sp.sin, sp.cos)}) > 0
    )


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


def _polynomial_rules(f: sp.Expr, xs: list):
    poly = sp.Poly(f, *xs)
    if len(xs) == 1:
        try:
            roots = sorted(set(poly.real_roots()), key=sp.default_sort_key)
        except (sp.PolynomialError, NotImplementedError, sp.DomainError):
            roots = None
        if roots == []:
            return "never", [], f"the polynomial {shown(f)} has no real root"
        if roots:
            return "vanishes", [sp.Eq(xs[0], r) for r in roots], ""
    return None


def zero_set(f: sp.Expr, xs: list, families: Families) -> tuple[str, list, str]:
    """Where one real factor vanishes.

    Parameters
    ----------
    f : sympy.Expr
        Exact (rational numbers), in real symbols.
    xs : list of sympy.Symbol
        The states it depends on.
    families : Families
        Where new integer symbols for periodic families come from.

    Returns
    -------
    verdict : {"never", "vanishes", "unknown"}
    conditions : list
        For "vanishes", the exact zero set as a union of conditions (``Eq``,
        ``And`` of ``Eq``, families in integer symbols), or the implicit
        ``Eq(f, 0)`` when only its existence is known; for "unknown",
        ``[Eq(f, 0)]``.
    reason : str
        For "never", why (a proof in words); for "unknown", what the sample
        showed.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> fam = Families(set())
    >>> verdict, where, _ = zero_set(2 - sp.cos(x1) - sp.cos(x2), [x1, x2], fam)
    >>> verdict, fam.name(where)
    ('vanishes', [Eq(x1, 2*pi*k) & Eq(x2, 2*pi*n)])
    """
    try:
        if f.is_positive or f.is_negative:
            return "never", [], f"{shown(f)} is of one sign"
    except (TypeError, ValueError, RecursionError):
        pass
    if f.is_polynomial(*xs):
        decided = _polynomial_rules(f, xs)
        if decided:
            return decided
    for x in xs:
        if f.is_polynomial(x) and sp.degree(f, x) == 1:
            a = sp.diff(f, x)
            if a.is_number and a != 0:
                return "vanishes", [sp.Eq(x, sp.expand(-f.subs(x, 0) / a))], ""
    if _bounded_away(f):
        return "never", [], f"{shown(f)} is bounded away from 0 (|sin|, |cos| <= 1)"
    if len(xs) == 1:
        decided = _one_angle(f, xs[0], families)
        if decided:
            return decided
    decided = sum_rule(f, xs, families)
    if decided:
        return decided
    if sp.count_ops(f) <= (_SOLVE_OPS if len(xs) == 1 else _SOLVE_OPS // 2):
        for x in xs:
            try:
                solution = sp.solveset(f, x, sp.S.Reals)
            except (NotImplementedError, ValueError, TypeError):
                continue
            if solution is sp.S.EmptySet and len(xs) == 1:
                return "never", [], f"{shown(f)} = 0 has no real solution"
            conditions = _solution_set(solution, x, families)
            if conditions:
                return "vanishes", conditions, ""
    return sample_zero(f, xs)
