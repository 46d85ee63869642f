"""The structure of a model: relative degrees and the decoupling matrix.

One analysis for every model and every number of outputs:
:func:`vector_relative_degree` finds, for each output ``i``, the first ``r_i``
with ``L_G L_f^{r_i-1} h_i`` not zero, stacks those rows into the ``p x m``
decoupling matrix ``A``, checks its generic rank and decides whether its
determinant (``det A``, or ``det(A A^T)`` for ``m > p``; ``a = L_G
L_f^{r-1} h`` itself for one input and one output) can vanish: Case I or
Case II. :func:`relative_degree` is its one-output view
(:class:`RelativeDegree`: ``degree``, ``decoupling`` as a scalar, ``dbz_set``,
``int()``).

The three numeric decisions are each one small function, so that a better
decision replaces one function: :func:`coupling_is_zero`,
:func:`generic_rank` and :func:`decoupling_case`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import sympy as sp

from ..exceptions import (
    ArgumentTypeError,
    DesignError,
    ModelError,
    RelativeDegreeError,
)
from ..symbolic.lie import _exact_floats, _exact_values, is_zero, tidy
from ..symbolic.names import lambdify
from .base import is_model
from .cases import classify_decoupling
from .summary import html_table, structure_rows, summary_text

__all__ = [
    "RelativeDegree",
    "VectorRelativeDegree",
    "coupling_is_zero",
    "decoupling_case",
    "divisor_name",
    "generic_rank",
    "relative_degree",
    "vector_relative_degree",
]


@dataclass(frozen=True)
class VectorRelativeDegree:
    """The relative degrees of a model and its decoupling matrix.

    Returned by :func:`vector_relative_degree` (and
    :meth:`AffineSystem.vector_relative_degree`) for any number of outputs.
    Each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    degrees : tuple of int
        ``(r_1, ..., r_p)``: for each output the first ``r_i`` with ``L_G
        L_f^{r_i-1} h_i`` not zero at the model's parameter values.
    decoupling : sympy.Matrix or callable
        The ``p x m`` decoupling matrix, row ``i`` = ``L_G L_f^{r_i-1} h_i``
        (parameters symbolic); for a numeric model a callable ``x -> array
        (p, m)``.
    rank : int
        Its generic rank with the parameter values (the largest rank at 16
        seeded sample states); equal to ``p`` (otherwise an error).
    case : {1, 2, None}
        1 when the determinant (see ``determinant``) is, at the model's
        parameter values, a non-zero constant or provably never zero on the
        real state space (the ZD law is defined everywhere); 2 when it
        vanishes at some real state (the divided-by-zero, DBZ, problem);
        ``None`` when neither could be decided (see ``statement``; treat it
        like Case II to be safe).
    singular_set : list or None
        For Case II, the real states where the determinant vanishes, as the
        union of the listed conditions: an ``Eq`` in the states (``Eq(x1,
        x3)``), an ``And`` of ``Eq`` that must hold together (``x1 = x2 =
        0``), a periodic family in an integer symbol ``k`` (``Eq(x1, k*pi +
        pi/2)`` for every integer ``k``), or the implicit equation ``Eq(expr,
        0)`` when no closed form was found. Values are exact. ``None``
        otherwise.
    determinant : sympy.Expr or callable
        What the ZD law divides by: ``a`` itself for one input and one
        output, ``det A`` for ``m = p``, ``det(A A^T)`` for ``m > p``
        (parameters symbolic; a callable for a numeric model).
    statement : str
        The verdict in words, with its reason (a proof of one sign, the zero
        set, or why it is undecided), and any coupling that vanished at the
        model's parameter values.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> vrd = zd.plants.two_link_arm().vector_relative_degree()
    >>> vrd.degrees, vrd.rank, vrd.case, vrd.singular_set
    ((2, 2), 2, 1, None)
    """

    degrees: tuple
    decoupling: Any
    rank: int
    case: int | None
    singular_set: list | None
    determinant: Any
    statement: str

    @property
    def dbz_set(self) -> list | None:
        """The singular (DBZ) set, as :attr:`singular_set`."""
        return self.singular_set

    @property
    def decoupling_matrix(self) -> Any:
        """The ``p x m`` decoupling matrix (also for the one-output view)."""
        return self.decoupling

    def __str__(self) -> str:
        return summary_text(self._title(), structure_rows(self))

    def _repr_html_(self) -> str:
        return html_table(self._title(), structure_rows(self))

    def _title(self) -> str:
        case = {1: "Case I", 2: "Case II", None: "Case undecided"}[self.case]
        degrees = ", ".join(str(d) for d in self.degrees)
        return f"{type(self).__name__} ({degrees}; {case})"


@dataclass(frozen=True)
class RelativeDegree(VectorRelativeDegree):
    """The one-output view of :class:`VectorRelativeDegree`.

    Returned by :meth:`AffineSystem.relative_degree` (and
    :func:`relative_degree`): the same analysis, with the names of a single
    output. ``int()`` of it is the degree.

    Parameters
    ----------
    degrees, rank, case, singular_set, determinant, statement
        As :class:`VectorRelativeDegree` (``degrees`` has one entry).
    decoupling : sympy.Expr or sympy.Matrix
        ``L_G L_f^{r-1} h``: a scalar for one input, a ``1 x m`` row for
        ``m`` inputs (:attr:`decoupling_matrix` is always the matrix).

    Attributes
    ----------
    degree : int
        The relative degree ``r``.
    dbz_set : list or None
        The DBZ set (:attr:`singular_set`).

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

    @property
    def degree(self) -> int:
        """The relative degree ``r``."""
        return self.degrees[0]

    @property
    def decoupling_matrix(self) -> Any:
        """The ``1 x m`` decoupling matrix."""
        if isinstance(self.decoupling, sp.MatrixBase):
            return self.decoupling
        return sp.Matrix([[self.decoupling]])

    def __int__(self) -> int:
        return self.degree


class NumericDecoupling:
    """``x -> A(x)`` of a numeric model, row ``i`` = ``L_G L_f^{r_i-1} h_i``.

    Parameters
    ----------
    system : Model
        A numeric model.
    degrees : tuple of int
        Its relative degrees.
    """

    def __init__(self, system, degrees):
        self.system, self.degrees = system, tuple(degrees)

    def __repr__(self) -> str:
        p, m = len(self.degrees), self.system.ninputs
        return f"A(x) of {self.system.name}, {p} x {m}, numeric (a callable of x)"

    def __call__(self, x) -> np.ndarray:
        """``A(x)``, shape ``(p, m)``."""
        return np.vstack(
            [
                np.ravel(self.system.lie_coupling(i, r - 1)(x))
                for i, r in enumerate(self.degrees)
            ]
        )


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


def divisor_name(degrees, ninputs: int) -> str:
    """What the ZD law divides by, in words.

    Parameters
    ----------
    degrees : tuple of int
        The relative degrees (one per output).
    ninputs : int
        ``m``.

    Returns
    -------
    str
        ``"L_G L_f^{r-1} h"`` for one input and one output, ``"det A"`` for
        as many inputs as outputs, ``"det(A A^T)"`` for more inputs.

    Examples
    --------
    >>> divisor_name((4,), 1), divisor_name((2, 2), 2), divisor_name((1,), 2)
    ('L_G L_f^3 h', 'det A', 'det(A A^T)')
    """
    if ninputs == len(degrees) == 1:
        return f"L_G L_f^{degrees[0] - 1} h"
    return "det A" if ninputs == len(degrees) else "det(A A^T)"


def _at_values(expr: sp.Expr, values: dict) -> sp.Expr:
    return tidy(_exact_floats(expr.xreplace(_exact_values(values))))


def coupling_is_zero(system, row) -> bool:
    """The decision "is this coupling ``L_G L_f^k h_i`` zero?".

    Symbolic model: every entry is zero at the model's parameter values by
    the numeric zero test of :func:`~zdcontrol.symbolic.lie.is_zero` (an
    entry it cannot evaluate is decided exactly). Numeric model: the
    callable ``row`` is at most 1e-12 in magnitude at every
    :meth:`~zdcontrol.model.base.Model.sample_states` (the structural zeros
    of a numeric model are exact zeros; a scaled test replaces this one
    function).

    Parameters
    ----------
    system : Model
        The model.
    row : sympy.Matrix or callable
        ``L_G L_f^k h_i``.

    Returns
    -------
    bool

    Examples
    --------
    >>> import sympy as sp, zdcontrol as zd
    >>> b = sp.Symbol("b", real=True)
    >>> sys = zd.AffineSystem(["x"], [0], [b], "x", params={b: 0.0})
    >>> coupling_is_zero(sys, sp.Matrix([[b]]))
    True
    """
    if not system.symbolic:
        seen = np.array([np.ravel(row(x)) for x in system.sample_states()])
        return bool(np.max(np.abs(seen), initial=0.0) <= 1e-12)
    values = dict(system.params)
    for entry in row:
        verdict = is_zero(entry, values)
        if verdict is None:
            verdict = _at_values(entry, values) == 0
        if not verdict:
            return False
    return True


def _numeric_matrix(system, A):
    """``x -> array`` of a symbolic matrix with the parameter values."""
    if not system.symbolic:
        return A
    function = lambdify(list(system.states), list(system.numeric(A)), "numpy")
    shape = A.shape
    return lambda x: np.array(function(*x), dtype=float).reshape(shape)


def generic_rank(system, A) -> int:
    """The decision "the generic rank of ``A``": its largest rank at samples.

    Parameters
    ----------
    system : Model
        The model (its parameter values and sample states are used).
    A : sympy.Matrix or callable
        The decoupling matrix.

    Returns
    -------
    int
        The largest rank of ``A`` at the 16 seeded sample states where it is
        finite.

    Examples
    --------
    >>> import sympy as sp, zdcontrol as zd
    >>> arm = zd.plants.two_link_arm()
    >>> generic_rank(arm, arm.vector_relative_degree().decoupling)
    2
    """
    function = _numeric_matrix(system, A)
    best = 0
    for x in system.sample_states():
        with np.errstate(all="ignore"):
            try:
                value = np.atleast_2d(np.asarray(function(x), dtype=float))
            except (ArithmeticError, ValueError, TypeError):
                continue
        if np.all(np.isfinite(value)):
            best = max(best, int(np.linalg.matrix_rank(value)))
    return best


def _determinant(A: sp.Matrix) -> sp.Expr:
    if A.shape == (1, 1):
        return A[0, 0]
    return tidy(A.det() if A.shape[0] == A.shape[1] else (A * A.T).det())


def decoupling_case(system, A) -> tuple[Any, int | None, list | None, str]:
    """The decision "the determinant and its case".

    Parameters
    ----------
    system : Model
        The model.
    A : sympy.Matrix or callable
        The ``p x m`` decoupling matrix.

    Returns
    -------
    determinant : sympy.Expr or callable
        ``a`` (1 x 1), ``det A`` (square) or ``det(A A^T)``.
    case : {1, 2, None}
    singular_set : list or None
    verdict : str
        Starting with ``"= <determinant> ..."``; for a numeric model it says
        that the verdict is numeric.

    Examples
    --------
    >>> import sympy as sp, zdcontrol as zd
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> sys = zd.AffineSystem([x1, x2], [0, 0], [[x1, 0], [0, 1]], [x1, x2])
    >>> decoupling_case(sys, sp.diag(x1, 1))[:3]
    (x1, 2, [Eq(x1, 0)])
    """
    if system.symbolic:
        det = _determinant(A)
        case, singular, verdict = classify_decoupling(
            det, system.states, dict(system.params)
        )
        return det, case, singular, verdict
    numeric_det = NumericDeterminant(A)

    known = system.decoupling_case()
    if known is not None:
        case, reason = known
        label = {1: "I", 2: "II"}.get(case, "undecided")
        return numeric_det, case, None, f"{reason} (stated by the model): Case {label}"
    samples = [numeric_det(x) for x in system.sample_states()]
    count = len(samples)
    if all(v > 0 for v in samples) or all(v < 0 for v in samples):
        verdict = (
            f"keeps one sign at {count} sampled states (a numeric verdict, not a "
            "proof): undecided; treat it as Case II unless you can show it never "
            "vanishes"
        )
        return numeric_det, None, None, verdict
    verdict = f"changes sign between {count} sampled states (numeric verdict): Case II"
    return numeric_det, 2, None, verdict


def _no_degree(system, i: int, notes: list) -> RelativeDegreeError:
    n = system.nstates
    extra = f" ({'; '.join(notes)})" if notes else ""
    if system.noutputs == 1:
        h = system.output_function(0) if system.symbolic else system.output_names[0]
        return RelativeDegreeError(
            f"the output {h} of {system.name} has no relative degree: L_G L_f^k h "
            f"is identically zero for k = 0..{n - 1}{extra}, so the input never "
            "affects it. Choose an output that the input reaches"
            + (" or other parameter values." if notes else ".")
        )
    h = system.output_function(i) if system.symbolic else "(numeric)"
    return RelativeDegreeError(
        f"output {i + 1} ({system.output_names[i]} = {h}) of {system.name} has no "
        f"relative degree: L_G L_f^k h_{i + 1} is zero for k = 0..{n - 1}{extra}, "
        "so its row of the decoupling matrix is identically zero and no input "
        "reaches it; choose another output"
    )


def _vanished_note(system, i: int, k: int, row) -> str | None:
    """A note when a coupling is zero only at the model's parameter values."""
    if not system.symbolic or all(is_zero(e) for e in row):
        return None
    values = dict(system.params)
    used = sorted(set().union(*(e.free_symbols for e in row)) & set(values), key=str)
    shown = ", ".join(f"{p} = {values[p]!r}" for p in used)
    term = row.applyfunc(tidy)
    term = term[0, 0] if term.shape == (1, 1) else term
    label = "h" if system.noutputs == 1 else f"h_{i + 1}"
    return f"L_G L_f^{k} {label} = {term} is zero at the parameter values {shown}"


def _degree(system, i: int, notes: list) -> tuple[int, Any]:
    for k in range(system.nstates):
        row = system.lie_coupling(i, k)
        if not coupling_is_zero(system, row):
            if system.symbolic:
                row = row.applyfunc(tidy)
            return k + 1, row
        note = _vanished_note(system, i, k, row)
        if note:
            notes.append(note)
    raise _no_degree(system, i, notes)


def vector_relative_degree(system: Any) -> VectorRelativeDegree:
    """The relative degrees and decoupling matrix of a model, any ``p x m``.

    Parameters
    ----------
    system : Model
        ``p`` outputs, ``m >= p`` inputs (an :class:`~zdcontrol.AffineSystem`
        or a numeric model).

    Returns
    -------
    VectorRelativeDegree

    Raises
    ------
    ArgumentTypeError
        If ``system`` is not a zdcontrol model.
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
    cached = system.__dict__.get("_structure")
    if cached is not None:
        return cached
    m, p = system.ninputs, system.noutputs
    if m < p:
        raise DesignError(
            f"{system.name} has {p} outputs but only {m} input(s): the decoupling "
            f"matrix is {p} x {m}, of rank <= {m} < {p}, so the outputs cannot be "
            "assigned independently; drop outputs or add inputs"
        )
    notes: list[str] = []
    found = [_degree(system, i, notes) for i in range(p)]
    degrees = tuple(r for r, _ in found)
    if system.symbolic:
        A = sp.Matrix.vstack(*(row for _, row in found))
    else:
        A = NumericDecoupling(system, degrees)

    rank = generic_rank(system, A)
    if rank < p:
        shown = A.tolist() if system.symbolic else "(numeric)"
        raise RelativeDegreeError(
            f"the decoupling matrix of {system.name} (degrees {degrees}) has "
            f"rank {rank} < {p} at every sampled state: {shown}. The outputs "
            "are not independently controllable with this choice (no vector "
            "relative degree); choose other outputs (e.g. combinations that "
            "separate the inputs) or use dynamic extension"
        )
    det, case, singular, verdict = decoupling_case(system, A)
    what = divisor_name(degrees, m)
    result = VectorRelativeDegree(
        degrees=degrees,
        decoupling=A,
        rank=rank,
        case=case,
        singular_set=singular,
        determinant=det,
        statement="; ".join([*notes, f"{what} {verdict}"]),
    )
    system.__dict__["_structure"] = result
    return result


def relative_degree(system: Any) -> RelativeDegree:
    """The one-output view of :func:`vector_relative_degree`.

    Parameters
    ----------
    system : Model
        A model with one output.

    Returns
    -------
    RelativeDegree

    Raises
    ------
    ModelError
        If the model has several outputs.
    RelativeDegreeError
        If ``L_G L_f^k h`` is zero at the model's values for every ``k < n``.

    Examples
    --------
    A coupling ``b`` that is zero at the model's value raises the degree:

    >>> import zdcontrol as zd
    >>> sys = zd.AffineSystem(["x1", "x2"], ["x2", 0], ["b", 1], "x1",
    ...                       params={"b": 0.0})
    >>> rd = relative_degree(sys)
    >>> rd.degree, rd.statement.split(";")[0]
    (2, 'L_G L_f^0 h = b is zero at the parameter values b = 0.0')
    """
    if is_model(system) and system.noutputs != 1:
        raise ModelError(
            f"relative_degree() is defined for one output; {system.name} has "
            f"{system.noutputs} outputs: use vector_relative_degree() (the "
            "controllers accept several outputs)"
        )
    vrd = vector_relative_degree(system)
    A = vrd.decoupling
    term = A[0, 0] if system.symbolic and A.shape == (1, 1) else A
    values = {f.name: getattr(vrd, f.name) for f in fields(vrd)}
    return RelativeDegree(**{**values, "decoupling": term})
