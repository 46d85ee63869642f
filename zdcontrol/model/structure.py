"""The structure of a model: relative degrees and the decoupling matrix."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import sympy as sp

from ..exceptions import (
    ArgumentTypeError,
    DesignError,
    RelativeDegreeError,
)
from ..symbolic.lie import tidy
from .base import is_model
from .cases import classify_decoupling, determinant_case
from .couplings import coupling_decision, generic_rank

__all__ = ["RelativeDegree", "VectorRelativeDegree", "vector_relative_degree"]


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
        decision = coupling_decision(system, 0, k, system._lie_g_raw(k))
        notes += [decision.note] if decision.note else []
        if decision.zero:
            continue
        term = decision.row.applyfunc(tidy)
        term = term[0, 0] if system.ninputs == 1 else term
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


def _lie(system: Any, i: int, k: int) -> sp.Expr:
    """``L_f^k h_i``, cached on the system."""
    cache = system.__dict__.setdefault("_mimo_lie", {})
    chain = cache.setdefault(i, [sp.expand(system.outputs_h[i])])
    while len(chain) <= k:
        # not expanded: rational fields (M(q)^{-1}) would blow up
        last = chain[-1]
        chain.append(
            sp.Add(
                *(
                    sp.diff(last, x) * fx
                    for x, fx in zip(system.states, system.f, strict=True)
                    if fx != 0 and last.has(x)
                )
            )
        )
    return chain[k]


def _lie_g_row(system: Any, i: int, k: int) -> sp.Matrix:
    # only the states that an input drives: the other rows of G are zero
    active = [j for j in range(system.nstates) if any(system.G.row(j))]
    expr = _lie(system, i, k)
    grad = sp.Matrix([[sp.diff(expr, system.states[j]) for j in active]])
    return (grad * system.G.extract(active, list(range(system.ninputs)))).applyfunc(
        sp.expand
    )


@dataclass(frozen=True, eq=False)
class VectorRelativeDegree:
    """The vector relative degree of a system with several outputs.

    Returned by :meth:`AffineSystem.vector_relative_degree`. Each parameter
    is kept as the attribute of the same name.

    Parameters
    ----------
    degrees : tuple of int
        ``(r_1, ..., r_p)``.
    decoupling : sympy.Matrix
        The ``p x m`` decoupling matrix, row ``i`` = ``L_G L_f^{r_i-1} h_i``
        (parameters symbolic).
    rank : int
        Its generic rank with the parameter values (the largest rank at 16
        seeded random states, singular values within rounding of the
        entries' data scale counting as zero); equal to ``p`` here
        (otherwise an error).
    case : {1, 2, None}
        1 if ``det A`` (``det(A A^T)`` for ``m > p``) never vanishes on the
        real state space, 2 if it does (the MIMO DBZ set), None if undecided;
        as :class:`~zdcontrol.RelativeDegree`.
    singular_set : list or None
        For Case II, where the rank drops: the zero set of the determinant, in
        the format of :attr:`~zdcontrol.RelativeDegree.dbz_set`.
    determinant : sympy.Expr
        ``det A`` or ``det(A A^T)`` (parameters symbolic; simplified only
        when small).
    statement : str
        The verdict in words.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> vrd = zd.plants.two_link_arm().vector_relative_degree()
    >>> vrd.degrees, vrd.rank, vrd.case, vrd.singular_set
    ((2, 2), 2, 1, None)
    """

    degrees: tuple
    decoupling: sp.Matrix
    rank: int
    case: int | None
    singular_set: list | None
    determinant: sp.Expr
    statement: str


def vector_relative_degree(system: Any) -> VectorRelativeDegree:
    """The vector relative degree and decoupling matrix of an AffineSystem.

    Parameters
    ----------
    system : AffineSystem
        ``p`` outputs, ``m >= p`` inputs.

    Returns
    -------
    VectorRelativeDegree

    Raises
    ------
    ArgumentTypeError
        If ``system`` is not an :class:`~zdcontrol.AffineSystem`.
    DesignError
        If ``m < p``: the outputs cannot be assigned independently.
    RelativeDegreeError
        If an output has no relative degree (its row of ``A`` is zero for
        every order), or ``A`` is rank-deficient at every state.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> arm = zd.plants.flexible_joint_arm()
    >>> vrd = zd.vector_relative_degree(arm)
    >>> vrd.degrees, vrd.decoupling.shape
    ((4, 4), (2, 2))
    """
    if not is_model(system):
        raise ArgumentTypeError(
            f"system must be an AffineSystem, got {type(system).__name__}"
        )
    n, m, p = system.nstates, system.ninputs, system.noutputs
    if m < p:
        raise DesignError(
            f"{system.name} has {p} outputs but only {m} input(s): the decoupling "
            f"matrix is {p} x {m}, of rank <= {m} < {p}, so the outputs cannot be "
            "assigned independently; drop outputs or add inputs"
        )
    degrees, rows, notes = [], [], []
    for i in range(p):
        for k in range(n):
            decision = coupling_decision(system, i, k, _lie_g_row(system, i, k))
            notes += [decision.note] if decision.note else []
            if not decision.zero:
                degrees.append(k + 1)
                rows.append(decision.row.applyfunc(tidy))
                break
        else:
            raise RelativeDegreeError(
                f"output {i + 1} ({system.output_names[i]} = "
                f"{system.outputs_h[i]}) of {system.name} has no relative degree: "
                f"L_G L_f^k h_{i + 1} is zero for k = 0..{n - 1}, so its row of the "
                "decoupling matrix is identically zero and no input reaches it; "
                "choose another output"
            )
    A = sp.Matrix.vstack(*rows)
    rank = generic_rank(system, degrees, A)
    if rank < p:
        raise RelativeDegreeError(
            f"the decoupling matrix of {system.name} (degrees {tuple(degrees)}) has "
            f"rank {rank} < {p} at every sampled state: {A.tolist()}. The outputs "
            "are not independently controllable with this choice (no vector "
            "relative degree); choose other outputs (e.g. combinations that "
            "separate the inputs) or use dynamic extension"
        )
    det, case, singular, verdict = determinant_case(system, A)
    return VectorRelativeDegree(
        degrees=tuple(degrees),
        decoupling=A,
        rank=rank,
        case=case,
        singular_set=singular,
        determinant=det,
        statement="; ".join([*notes, verdict]),
    )


def _degrees_and_decoupling(system: Any):
    if system.noutputs == 1 and system.ninputs == 1:
        rd = system.relative_degree()
        return (rd.degree,), sp.Matrix([[rd.decoupling]])
    vrd = system.vector_relative_degree()
    return vrd.degrees, vrd.decoupling
