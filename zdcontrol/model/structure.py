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

The three numeric decisions are each one function of their own module:
whether a coupling is zero, relative to the scale of the numbers it came
from (:func:`~zdcontrol.model.couplings.coupling_decision`), the generic
rank of ``A`` relative to its entries' scales
(:func:`~zdcontrol.model.couplings.generic_rank`), and the determinant and
its Case (:func:`~zdcontrol.model.cases.determinant_case`, normalised and
bounded). Numeric models go through the same three, at their sample states.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import sympy as sp

from ..base.docstrings import FIELDS, shared
from ..exceptions import (
    ArgumentTypeError,
    DesignError,
    ModelError,
    RelativeDegreeError,
)
from .base import is_model
from .cases import determinant_case
from .couplings import coupling_decision, generic_rank
from .summary import html_table, structure_rows, summary_text

__all__ = [
    "RelativeDegree",
    "VectorRelativeDegree",
    "divisor_name",
    "relative_degree",
    "vector_relative_degree",
]


@shared(fields=FIELDS)
@dataclass(frozen=True)
class VectorRelativeDegree:
    """The relative degrees of a model and its decoupling matrix.

    Returned by :func:`vector_relative_degree` (and
    :meth:`AffineSystem.vector_relative_degree`) for any number of outputs.
    %(fields)s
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


def _degree(system, i: int, notes: list) -> tuple[int, Any]:
    for k in range(system.nstates):
        decision = coupling_decision(system, i, k, system.lie_coupling(i, k))
        notes += [decision.note] if decision.note else []
        if not decision.zero:
            return k + 1, decision.row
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

    rank = generic_rank(system, degrees, A)
    if rank < p:
        shown = A.tolist() if system.symbolic else "(numeric)"
        raise RelativeDegreeError(
            f"the decoupling matrix of {system.name} (degrees {degrees}) has "
            f"rank {rank} < {p} at every sampled state: {shown}. The outputs "
            "are not independently controllable with this choice (no vector "
            "relative degree); choose other outputs (e.g. combinations that "
            "separate the inputs) or use dynamic extension"
        )
    det, case, singular, verdict = determinant_case(system, A)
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
