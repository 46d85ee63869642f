"""Several inputs and outputs: vector relative degree, decoupling matrix, MIMO ZD.

For ``p`` outputs ``y_i = h_i(x)`` and ``m >= p`` inputs, output ``i`` has
relative degree ``r_i``, the first ``r`` with ``L_G L_f^{r-1} h_i`` not zero
(at the model's parameter values, by the numeric zero test of
:func:`~zdcontrol.lie.is_zero`). The rows ``L_G L_f^{r_i-1} h_i`` form the
``p x m`` decoupling matrix ``A(x)``, and each output's ZD error equation
``e_i^{(r_i)} + c_{i1} e_i^{(r_i-1)} + ... + c_{ir_i} e_i = 0`` reads, stacked,
``A(x) u + J(x, t) = 0`` with::

    J_i = L_f^{r_i} h_i + sum_k c_ik L_f^{r_i-k} h_i
          - (yd_i^{(r_i)} + sum_k c_ik yd_i^{(r_i-k)})

The MIMO ZD law solves it, ``u = -A^{-1} J`` (square) or ``u = -A^T (A
A^T)^{-1} J`` (minimum norm, ``m > p``); MIMO ZGD follows its gradient, ``du/dt
= -eta A^T (A u + J)``; MIMO GD is ZGD without the path's derivatives.

Signal names for several outputs (``p > 1``): the plant outputs are the
model's output names (``y1 .. yp`` by default), the reference of output ``i``
(counted from 1) is ``yd<i>[0] .. yd<i>[r_i]``, and a loop reports ``y<i>``
(the output names), ``yd<i>`` and ``e<i> = y<i> - yd<i>``, then the commands
under the plant's input names, then the states. With one output the SISO
names ``yd[k]``, ``y``, ``yd``, ``e`` are kept.
"""

from __future__ import annotations

import numbers
import random
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.linalg
import sympy as sp

from .affine import AffineSystem
from .blocks import Guard, SymbolicIOSystem
from .design import check_lambdas
from .exceptions import (
    ArgumentError,
    ArgumentTypeError,
    DBZWarning,
    DesignError,
    ModelError,
    RelativeDegreeError,
    ZDControlError,
    ZeroDynamicsWarning,
)
from .lie import _SEED, _zero_at, classify_decoupling, tidy
from .reference import reference_signal_names
from .validation import check_real, check_real_array

__all__ = [
    "MIMOControllerBlock",
    "MIMODesign",
    "VectorRelativeDegree",
    "ZeroDynamics",
    "mimo_closed_loop",
    "mimo_design",
    "mimo_lqr_tracker",
    "mimo_reference_symbols",
    "vector_relative_degree",
    "zero_dynamics",
]


def _lie(system: AffineSystem, i: int, k: int) -> sp.Expr:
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


def _lie_g_row(system: AffineSystem, i: int, k: int) -> sp.Matrix:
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
        seeded random states); equal to ``p`` here (otherwise an error).
    case : {1, 2, None}
        1 if ``det A`` (``det(A A^T)`` for ``m > p``) never vanishes on the
        real state space, 2 if it does (the MIMO DBZ set), None if undecided;
        as :class:`~zdcontrol.RelativeDegree`.
    singular_set : list or None
        For Case II, where the rank drops: the zero set of the determinant, in
        the format of :attr:`~zdcontrol.RelativeDegree.dbz_set`.
    determinant : sympy.Expr
        ``det A`` or ``det(A A^T)`` (parameters symbolic).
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


def _numeric_function(system, exprs):
    values = {p: sp.Float(v) for p, v in system.params.items()}
    return sp.lambdify(
        list(system.states), [e.xreplace(values) for e in exprs], modules="numpy"
    )


def _generic_rank(system, A: sp.Matrix) -> int:
    function = _numeric_function(system, list(A))
    rng = random.Random(_SEED)
    best = 0
    for _ in range(16):
        x = [rng.uniform(-2.0, 2.0) for _ in system.states]
        with np.errstate(all="ignore"):
            try:
                value = np.array(function(*x), dtype=float).reshape(A.shape)
            except (ArithmeticError, ValueError, TypeError):
                continue
        if np.all(np.isfinite(value)):
            best = max(best, int(np.linalg.matrix_rank(value)))
    return best


def vector_relative_degree(system: AffineSystem) -> VectorRelativeDegree:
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
    if not isinstance(system, AffineSystem):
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
    values = dict(system.params)
    degrees, rows = [], []
    for i in range(p):
        for k in range(n):
            row = _lie_g_row(system, i, k)
            if not all(_zero_at(e, values) for e in row):
                degrees.append(k + 1)
                rows.append(row.applyfunc(tidy))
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
    rank = _generic_rank(system, A)
    if rank < p:
        raise RelativeDegreeError(
            f"the decoupling matrix of {system.name} (degrees {tuple(degrees)}) has "
            f"rank {rank} < {p} at every sampled state: {A.tolist()}. The outputs "
            "are not independently controllable with this choice (no vector "
            "relative degree); choose other outputs (e.g. combinations that "
            "separate the inputs) or use dynamic extension"
        )
    det = tidy(A.det() if m == p else (A * A.T).det())
    case, singular, verdict = classify_decoupling(det, system.states, values)
    what = "det A" if m == p else "det(A A^T)"
    return VectorRelativeDegree(
        degrees=tuple(degrees),
        decoupling=A,
        rank=rank,
        case=case,
        singular_set=singular,
        determinant=det,
        statement=f"{what} {verdict}",
    )


def _degrees_and_decoupling(system: AffineSystem):
    if system.noutputs == 1 and system.ninputs == 1:
        rd = system.relative_degree()
        return (rd.degree,), sp.Matrix([[rd.decoupling]])
    vrd = system.vector_relative_degree()
    return vrd.degrees, vrd.decoupling


# -- zero dynamics --------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ZeroDynamics:
    """The zero dynamics: what a ZD-type law leaves to itself.

    Returned by :meth:`AffineSystem.zero_dynamics`. Each parameter is kept
    as the attribute of the same name.

    Parameters
    ----------
    dimension : int
        ``n - sum(r_i)``.
    at : numpy.ndarray
        The operating point (an equilibrium ``f(x*) + G(x*) u* = 0``).
    u_eq : numpy.ndarray
        Its input ``u*``.
    eigenvalues : numpy.ndarray or None
        Eigenvalues of the zero dynamics linearized at ``at`` (from the
        normal form's Jacobian when it exists, else the invariant zeros);
        None when neither is defined there.
    invariant_zeros : numpy.ndarray or None
        The finite invariant zeros of the linearization (Rosenbrock pencil
        ``[[A - s I, B], [C, 0]]``, square systems), None when the
        linearization does not have the same relative degrees (its pencil is
        degenerate or its zeros would not be the zero dynamics').
    normal_form_eigenvalues : numpy.ndarray or None
        Eigenvalues of the ``eta``-block of the closed-loop Jacobian in
        coordinates ``(xi, eta)``, ``xi = (L_f^k h_i)``, ``eta`` completing
        them; None where ``d xi/dx`` is rank-deficient.
    minimum_phase : bool or None
        True: every eigenvalue in the open left half plane (or no zero
        dynamics); False: one in the open right half plane; None: undecided
        by the linearization (eigenvalues on the imaginary axis, or none
        computed).
    normal_form : dict or None
        For a constant input matrix ``G``: ``{"xi": [...], "eta": [...],
        "eta_dot": [...]}`` with ``eta = N x`` (``N G = 0``), so ``eta_dot = N
        f(x)`` does not depend on ``u``; and ``"zero_dynamics"`` (``eta_dot``
        on ``xi = 0`` in the ``eta`` symbols ``eta1 ..``) when ``xi`` is linear
        in ``x``. None otherwise.
    statement : str
        The verdict in words.

    Examples
    --------
    The paper's plant with the hub angle as output: the link oscillates,
    ``+-j sqrt((K_s - m g h)/J_l)``:

    >>> import numpy as np, zdcontrol as zd
    >>> z = zd.plants.flexible_joint(output="x1").zero_dynamics()
    >>> z.dimension, np.round(np.sort(z.eigenvalues.imag), 1), z.minimum_phase
    (2, array([-17.7,  17.7]), None)
    """

    dimension: int
    at: np.ndarray
    u_eq: np.ndarray
    eigenvalues: np.ndarray | None
    invariant_zeros: np.ndarray | None
    normal_form_eigenvalues: np.ndarray | None
    minimum_phase: bool | None
    normal_form: dict | None
    statement: str


def _equilibrium_input(system, x):
    values = {p: sp.Float(v) for p, v in system.params.items()}
    point = dict(zip(system.states, map(sp.Float, x), strict=True))
    f = np.array(system.f.xreplace(values).xreplace(point), dtype=float).ravel()
    G = np.array(system.G.xreplace(values).xreplace(point), dtype=float)
    u, *_ = np.linalg.lstsq(G, -f, rcond=None)
    residual = float(np.linalg.norm(f + G @ u))
    if residual > 1e-8 * (1.0 + float(np.linalg.norm(f))):
        raise ArgumentError(
            f"at = {list(map(float, x))} is not an equilibrium of {system.name} for "
            f"any constant input (|f + G u| >= {residual:.3g}); the zero dynamics "
            "are linearized at an equilibrium: pass one (default: the origin)"
        )
    return u


def _invariant_zeros(system, degrees, x, u) -> np.ndarray | None:
    if system.ninputs != system.noutputs:
        return None
    A, B, C = (np.array(M, dtype=float) for M in system.jacobians(x, u))
    n, m = B.shape
    rows = []
    for i, r in enumerate(degrees):
        first = next(
            (
                k
                for k in range(n)
                if np.linalg.norm(C[i] @ np.linalg.matrix_power(A, k) @ B) > 1e-10
            ),
            None,
        )
        if first != r - 1:
            return None
        rows.append(C[i] @ np.linalg.matrix_power(A, r - 1) @ B)
    if abs(np.linalg.det(np.array(rows))) < 1e-12:
        return None
    pencil = np.block([[A, B], [C, np.zeros((m, m))]])
    mass = np.block([[np.eye(n), np.zeros((n, m))], [np.zeros((m, n + m))]])
    eig = scipy.linalg.eigvals(pencil, mass)
    finite = eig[np.isfinite(eig)]
    # with a vector relative degree and a non-singular decoupling matrix there
    # are exactly n - sum(r) finite zeros; the rest are the pencil's infinite
    # eigenvalues, which rounding may return as huge finite numbers
    count = n - sum(degrees)
    finite = finite[np.argsort(np.abs(finite))][:count]
    return np.sort_complex(finite)


def _normal_form_eigenvalues(system, degrees, A_dec, x) -> np.ndarray | None:
    p = system.noutputs
    xi = [_lie(system, i, k) for i in range(p) for k in range(degrees[i])]
    b = sp.Matrix([_lie(system, i, degrees[i]) for i in range(p)])
    if system.ninputs == p:
        law = -A_dec.adjugate() * b / A_dec.det()
    else:
        AAT = A_dec * A_dec.T
        law = -A_dec.T * AAT.adjugate() * b / AAT.det()
    field = system.f + system.G * law
    values = {q: sp.Float(v) for q, v in system.params.items()}
    point = dict(zip(system.states, map(sp.Float, x), strict=True))
    D = np.array(
        sp.Matrix(xi).jacobian(system.states).xreplace(values).xreplace(point),
        dtype=float,
    )
    if np.linalg.matrix_rank(D) < len(xi):
        return None
    jac = field.jacobian(system.states).xreplace(values).xreplace(point)
    try:
        Jcl = np.array(jac.evalf(), dtype=float)
    except (TypeError, ValueError):
        return None
    if not np.all(np.isfinite(Jcl)):
        return None
    T = np.vstack([D, scipy.linalg.null_space(D).T])
    Z = T @ Jcl @ np.linalg.inv(T)
    s = len(xi)
    return np.sort_complex(np.linalg.eigvals(Z[s:, s:]))


def _normal_form(system, degrees) -> dict | None:
    values = {q: sp.Float(v) for q, v in system.params.items()}
    G = system.G
    if any(e.has(*system.states) for e in G.xreplace(values)):
        return None
    null = G.T.nullspace()
    if not null:
        return None
    x = sp.Matrix(system.states)
    p = system.noutputs
    xi = [_lie(system, i, k) for i in range(p) for k in range(degrees[i])]
    # eta: rows of the left null space of G that complete d xi/dx (tested at
    # a seeded random state), so that (xi, eta) are coordinates
    rng = random.Random(_SEED)
    probe = {s_: rng.uniform(-1.0, 1.0) for s_ in system.states}
    D = sp.Matrix(xi).jacobian(system.states).xreplace(values).xreplace(probe)
    rows = [np.array(D.evalf(), dtype=float)]
    eta = []
    for v in null:
        trial = np.vstack([*rows, np.array(v.T.xreplace(values).evalf(), dtype=float)])
        if np.linalg.matrix_rank(trial) > np.linalg.matrix_rank(np.vstack(rows)):
            rows = [trial]
            eta.append(sp.expand((v.T * x)[0]))
    if len(xi) + len(eta) != system.nstates:
        return None
    N = sp.Matrix([[sp.diff(e, s_) for s_ in system.states] for e in eta])
    form = {
        "xi": xi,
        "eta": eta,
        "eta_dot": [sp.expand(e) for e in N * system.f],
    }
    if len(xi) + len(eta) == system.nstates and all(
        sp.Poly(e, *system.states).is_linear
        if e.is_polynomial(*system.states)
        else False
        for e in xi
    ):
        etas = sp.symbols(f"eta1:{len(eta) + 1}", real=True)
        eqs = [sp.Eq(e, 0) for e in xi] + [
            sp.Eq(e, s) for e, s in zip(eta, etas, strict=True)
        ]
        solution = sp.solve(eqs, list(system.states), dict=True)
        if solution:
            form["zero_dynamics"] = [
                sp.simplify(e.xreplace(solution[0])) for e in form["eta_dot"]
            ]
    return form


def _verdict(eigs, dimension) -> bool | None:
    if dimension == 0:
        return True
    if eigs is None or len(eigs) != dimension:
        return None
    scale = 1e-7 * (1.0 + float(np.max(np.abs(eigs), initial=0.0)))
    if np.any(eigs.real > scale):
        return False
    if np.all(eigs.real < -scale):
        return True
    return None


def zero_dynamics(system: AffineSystem, at=None) -> ZeroDynamics:
    """The zero dynamics of an AffineSystem, linearized at an equilibrium.

    Parameters
    ----------
    system : AffineSystem
        One or several outputs (``m >= p``).
    at : sequence of float, optional
        The operating point, an equilibrium for some constant input
        (default: the origin).

    Returns
    -------
    ZeroDynamics

    Raises
    ------
    ArgumentError
        If ``at`` has the wrong length, is not finite, or is not an
        equilibrium for any constant input.
    RelativeDegreeError, DesignError
        As :func:`vector_relative_degree`.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> z = zd.zero_dynamics(zd.plants.pendubot())
    >>> z.dimension, z.minimum_phase
    (2, False)
    """
    if not isinstance(system, AffineSystem):
        raise ArgumentTypeError(
            f"system must be an AffineSystem, got {type(system).__name__}"
        )
    n = system.nstates
    x = np.zeros(n) if at is None else check_real_array(at, "at").ravel()
    if x.size != n:
        raise ArgumentError(f"at needs {n} entries (one per state), got {x.size}")
    degrees, A_dec = _degrees_and_decoupling(system)
    dimension = n - sum(degrees)
    u = _equilibrium_input(system, x)
    if dimension == 0:
        return ZeroDynamics(
            0,
            x,
            u,
            np.array([]),
            np.array([]),
            np.array([]),
            True,
            None,
            "sum of the relative degrees = n: no zero dynamics",
        )
    zeros = _invariant_zeros(system, degrees, x, u)
    nf = _normal_form_eigenvalues(system, degrees, A_dec, x)
    eigs = nf if nf is not None else zeros
    verdict = _verdict(eigs, dimension)
    shown_at = [float(v) for v in x]
    if eigs is None:
        text = (
            f"dimension {dimension}; not linearizable at {shown_at}: d xi/dx is "
            "rank-deficient there and the linearization has other relative "
            "degrees; pass another operating point (at=)"
        )
    else:
        shown = np.array2string(np.asarray(eigs), precision=4)
        if verdict is None:
            word = "undecided by the linearization (eigenvalues on the axis)"
        elif verdict:
            word = "minimum phase"
        else:
            word = "non-minimum phase (unstable)"
        text = f"dimension {dimension}; eigenvalues {shown} at {shown_at}: {word}"
    return ZeroDynamics(
        dimension, x, u, eigs, zeros, nf, verdict, _normal_form(system, degrees), text
    )


def warn_zero_dynamics(system: AffineSystem, stacklevel: int = 3) -> None:
    """Warn (:class:`~zdcontrol.ZeroDynamicsWarning`) if the zero dynamics at the
    origin are unstable.

    Parameters
    ----------
    system : AffineSystem
        The model.
    stacklevel : int, default 3
        For :func:`warnings.warn`.
    """
    degrees, _ = _degrees_and_decoupling(system)
    if sum(degrees) == system.nstates:
        return
    try:
        zd_ = zero_dynamics(system)
    except ZDControlError:
        return
    if zd_.minimum_phase is False:
        warnings.warn(
            f"the zero dynamics of {system.name} are unstable: {zd_.statement}. A "
            "ZD-type law tracks the output(s) while these internal states "
            "diverge; choose another output or stabilize them otherwise",
            ZeroDynamicsWarning,
            stacklevel=stacklevel,
        )


# -- MIMO design and controllers --------------------------------------------------


def mimo_reference_symbols(orders: Sequence[int]) -> tuple:
    """The sympy symbols standing for ``yd<i>[k]``: ``yd<i>_<k>``, per output.

    Parameters
    ----------
    orders : sequence of int
        ``r_i`` per output.

    Returns
    -------
    tuple of tuple of sympy.Symbol

    Examples
    --------
    >>> mimo_reference_symbols([1, 2])
    ((yd1_0, yd1_1), (yd2_0, yd2_1, yd2_2))
    """
    return tuple(
        tuple(sp.Symbol(f"yd{i + 1}_{k}", real=True) for k in range(r + 1))
        for i, r in enumerate(orders)
    )


def reference_names(orders: Sequence[int]) -> list[list[str]]:
    """Signal names ``yd<i>[0..r_i]`` per output (``yd[k]`` for one output)."""
    if len(orders) == 1:
        return [reference_signal_names(orders[0])]
    return [reference_signal_names(r, f"yd{i + 1}") for i, r in enumerate(orders)]


@dataclass(frozen=True, eq=False)
class MIMODesign:
    """The ZD ingredients for several outputs: ``A(x) u + J(x, t) = 0``.

    Build it with :func:`mimo_design`. Each parameter is kept as the
    attribute of the same name.

    Parameters
    ----------
    system : AffineSystem
        The model.
    degrees : tuple of int
        ``r_i`` per output.
    lambdas : tuple of tuple of float
        Per output.
    coefficients : tuple of tuple of float
        ``c_i1 .. c_ir_i`` per output.
    decoupling : sympy.Matrix
        ``A(x)``, ``p x m``.
    J : sympy.Matrix
        ``J(x, t)``, ``p x 1``, in the states and the reference symbols.
    reference_symbols : tuple of tuple of sympy.Symbol
        Per output, the symbols of ``yd<i>[0..r_i]``.
    reference_names : tuple of tuple of str
        Their signal names.
    case : int or None
        Of the decoupling matrix (see :class:`VectorRelativeDegree`).
    errors : tuple of sympy.Expr
        ``h_i - yd_i``.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> d = zd.mimo_design(zd.plants.two_link_arm(), [[3, 4], [5, 6]])
    >>> d.degrees, d.coefficients
    ((2, 2), ((7.0, 12.0), (11.0, 30.0)))
    """

    system: AffineSystem
    degrees: tuple
    lambdas: tuple
    coefficients: tuple
    decoupling: sp.Matrix
    J: sp.Matrix
    reference_symbols: tuple
    reference_names: tuple
    case: int | None
    errors: tuple

    def numeric(self, expr):
        """Substitute the model's parameter values.

        Parameters
        ----------
        expr : sympy.Expr or sympy.Matrix

        Returns
        -------
        sympy.Expr or sympy.Matrix
        """
        values = {p: sp.Float(v) for p, v in self.system.params.items()}
        return expr.xreplace(values)


def _per_output_lambdas(lambdas, degrees) -> tuple:
    p = len(degrees)
    if isinstance(lambdas, numbers.Real) and not isinstance(lambdas, bool):
        items = [lambdas] * p
    elif isinstance(lambdas, str | bytes) or not isinstance(
        lambdas, Sequence | np.ndarray
    ):
        raise ArgumentTypeError(
            f"lambdas must be one sequence per output (or one number for all), got "
            f"{type(lambdas).__name__} {lambdas!r}"
        )
    else:
        items = list(lambdas)
    if len(items) != p:
        raise DesignError(
            f"got {len(items)} lambda group(s) for {p} outputs with degrees "
            f"{tuple(degrees)}: give one sequence per output, e.g. "
            f"{[[5.0] * r for r in degrees]} (or one number per output)"
        )
    return tuple(check_lambdas(item, r) for item, r in zip(items, degrees, strict=True))


def _elementary(lams) -> tuple:
    poly = np.poly(-np.asarray(lams, dtype=float))
    return tuple(float(c) for c in poly[1:])


def mimo_design(system: AffineSystem, lambdas) -> MIMODesign:
    """Derive ``A(x)`` and ``J(x, t)`` of the MIMO ZD equation.

    Parameters
    ----------
    system : AffineSystem
        ``p`` outputs and ``m >= p`` inputs (one output with several inputs
        is allowed too).
    lambdas : float or sequence
        One sequence per output (``r_i`` positive values, or one number
        repeated ``r_i`` times); a single number is used for every order of
        every output.

    Returns
    -------
    MIMODesign

    Raises
    ------
    ArgumentTypeError
        If ``lambdas`` has the wrong type.
    DesignError
        On a wrong number of lambda groups or lambdas, or ``m < p``.
    RelativeDegreeError
        As :func:`vector_relative_degree`.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> d = zd.mimo_design(zd.plants.flexible_joint_arm(), 10)
    >>> d.lambdas
    ((10.0, 10.0, 10.0, 10.0), (10.0, 10.0, 10.0, 10.0))
    """
    if not isinstance(system, AffineSystem):
        raise ArgumentTypeError(
            f"system must be an AffineSystem, got {type(system).__name__}"
        )
    vrd = system.vector_relative_degree()
    degrees = vrd.degrees
    lams = _per_output_lambdas(lambdas, degrees)
    coeffs = tuple(_elementary(lam) for lam in lams)
    syms = mimo_reference_symbols(degrees)
    if system.noutputs == 1:
        syms = (tuple(sp.symbols(f"yd0:{degrees[0] + 1}", real=True)),)
    J = []
    for i, (r, c, yd) in enumerate(zip(degrees, coeffs, syms, strict=True)):
        plant = _lie(system, i, r) + sum(
            ck * _lie(system, i, r - k) for k, ck in enumerate(c, start=1)
        )
        ref = yd[r] + sum(ck * yd[r - k] for k, ck in enumerate(c, start=1))
        J.append(plant - ref)
    return MIMODesign(
        system=system,
        degrees=degrees,
        lambdas=lams,
        coefficients=coeffs,
        decoupling=vrd.decoupling,
        J=sp.Matrix(J),
        reference_symbols=syms,
        reference_names=tuple(tuple(n) for n in reference_names(degrees)),
        case=vrd.case,
        errors=tuple(h - yd[0] for h, yd in zip(system.outputs_h, syms, strict=True)),
    )


class MIMOControllerBlock(SymbolicIOSystem):
    """A MIMO ZD-type controller block (a :class:`~zdcontrol.SymbolicIOSystem`).

    Inputs: the plant's state names, then the references ``yd<i>[0..r_i]``
    of every output; outputs: the plant's input names; states: those of the
    law (one per input for ZGD/GD, named like the inputs).

    Parameters
    ----------
    design : MIMODesign
        The derivation.
    kind : str
        ``"zd"``, ``"zgd"`` or ``"gd"``.
    law : sympy.Matrix
        ``u`` (``m x 1``).
    states : sequence of sympy.Symbol
        The law's own states.
    dynamics : sequence of sympy.Expr
        Their derivatives.
    x0 : dict
        Default initial state by name.
    guards : sequence of Guard
        Divisors checked during a simulation.
    settings : dict
        The law's numbers.
    name : str
        Block name.

    Attributes
    ----------
    design, kind, law, settings, x0
        As given.
    """

    def __init__(self, design, kind, law, states, dynamics, x0, guards, settings, name):
        system = design.system
        num = design.numeric
        refs = [s for group in design.reference_symbols for s in group]
        super().__init__(
            states=list(states),
            inputs=[*system.states, *refs],
            dynamics=[num(e) for e in dynamics],
            outputs=[num(e) for e in law],
            state_names=list(system.inputs) if states else None,
            input_names=[
                *system.state_names,
                *(n for group in design.reference_names for n in group),
            ],
            output_names=list(system.inputs),
            name=name,
            guards=[
                Guard(num(g.expr), g.tol, g.description, num(g.numerator), g.max_ratio)
                for g in guards
            ],
            guard_state_slice=slice(0, system.nstates),
        )
        self.design = design
        self.kind = kind
        self.law = law
        self.settings = dict(settings)
        self.x0 = dict(x0)


def _warn_design(system, design, law_word: str) -> None:
    if design.case != 1:
        vrd = system.vector_relative_degree()
        where = (
            f"which vanishes on {vrd.singular_set}"
            if design.case == 2
            else f"which may vanish (undecided: {vrd.statement})"
        )
        what = "det A" if system.ninputs == system.noutputs else "det(A A^T)"
        warnings.warn(
            f"the {law_word} law for {system.name} needs the decoupling matrix of "
            f"full rank; {what} = {vrd.determinant}, {where} (the MIMO DBZ "
            "problem); a simulation reaching it raises SingularityError. Consider "
            "zgd_controller.",
            DBZWarning,
            stacklevel=4,
        )
    warn_zero_dynamics(system, stacklevel=4)


def _solve_parts(A: sp.Matrix):
    """``(adj, det)`` with ``u = -adj J / det`` (square or minimum norm)."""
    if A.shape[0] == A.shape[1]:
        return A.adjugate(), A.det()
    AAT = A * A.T
    return A.T * AAT.adjugate(), AAT.det()


def mimo_zd_controller(system, lambdas, name="zd", tol=1e-6, umax=1e6):
    """The MIMO ZD law ``u = -A^{-1} J`` (or minimum norm) as a static block.

    Called by :func:`~zdcontrol.zd_controller` for a model with several
    inputs or outputs; see there. The guard is on ``det A`` (``det(A A^T)``
    for ``m > p``): a simulation raises :class:`~zdcontrol.SingularityError`
    when ``|det| < tol`` or a command exceeds ``umax``.

    Parameters
    ----------
    system : AffineSystem
        The model.
    lambdas : float or sequence
        One sequence per output.
    name : str, default "zd"
        Block name.
    tol : float, default 1e-6
        Guard tolerance on the determinant.
    umax : float, default 1e6
        Largest admissible command magnitude.

    Returns
    -------
    MIMOControllerBlock
    """
    tol = check_real(tol, "tol", low=0, low_open=True)
    umax = check_real(umax, "umax", low=0, low_open=True, allow_inf=True)
    design = mimo_design(system, lambdas)
    _warn_design(system, design, "ZD")
    adj, det = _solve_parts(design.decoupling)
    numerators = -adj * design.J
    law = numerators / det
    what = "det A" if system.ninputs == system.noutputs else "det(A A^T)"
    guards = [Guard(det, tol, what, numerators[j], umax) for j in range(system.ninputs)]
    return MIMOControllerBlock(
        design, "zd", law, (), (), {}, guards, {"tol": tol, "umax": umax}, name
    )


def mimo_gradient_controller(system, lambdas, eta, u0, name, kind):
    """MIMO ZGD ``du/dt = -eta A^T (A u + J)`` (GD: J without yd derivatives).

    Called by :func:`~zdcontrol.zgd_controller` and
    :func:`~zdcontrol.gd_controller`; see there.

    Parameters
    ----------
    system : AffineSystem
        The model.
    lambdas : float or sequence
        One sequence per output.
    eta : float
        Gradient gain (checked by the caller).
    u0 : float or sequence of float
        Initial commands (one number for all inputs, or one per input).
    name : str
        Block name.
    kind : {"zgd", "gd"}
        The law.

    Returns
    -------
    MIMOControllerBlock
    """
    m = system.ninputs
    start = check_real_array(u0, "u0").ravel()
    if start.size == 1:
        start = np.full(m, float(start[0]))
    if start.size != m:
        raise ArgumentError(
            f"u0 needs one value or {m} (one per input), got {start.size}"
        )
    design = mimo_design(system, lambdas)
    _warn_design(system, design, kind.upper())
    J = design.J
    if kind == "gd":
        J = J.xreplace({s: 0 for group in design.reference_symbols for s in group[1:]})
    us = sp.Matrix([sp.Symbol(f"_u_{name}_{j}", real=True) for j in range(m)])
    A = design.decoupling
    dyn = -eta * A.T * (A * us + J)
    x0 = dict(zip(system.inputs, map(float, start), strict=True))
    return MIMOControllerBlock(
        design, kind, us, list(us), list(dyn), x0, (), {"eta": eta}, name
    )


def is_mimo(system) -> bool:
    """Whether a model needs the MIMO path (several inputs or outputs).

    Parameters
    ----------
    system : object

    Returns
    -------
    bool
    """
    return isinstance(system, AffineSystem) and (
        system.ninputs > 1 or system.noutputs > 1
    )


# -- loop ---------------------------------------------------------------------------


def mimo_closed_loop(
    plant, controller, reference, name=None, disturbance=False, params=None
):
    """The tracking loop for a model with several inputs or outputs.

    Called by :func:`~zdcontrol.closed_loop`; see the naming convention in
    the module docstring. Controller inputs are wired by name: plant states
    and outputs, reference signals, and ``e<i>`` (``e`` for one output), the
    error ``y<i> - yd<i>[0]``. Every plant input must be a controller output.

    Parameters
    ----------
    plant : AffineSystem
        With several inputs or outputs.
    controller : control.InputOutputSystem
        Outputs named like the plant's inputs.
    reference : control.InputOutputSystem
        From :func:`~zdcontrol.reference` with one path per output.
    name : str, optional
        Loop name.
    disturbance : bool, default False
        Add loop inputs ``d[0] .. d[m-1]`` added to the plant inputs.
    params : mapping, optional
        Plant parameter overrides.

    Returns
    -------
    control.InterconnectedSystem

    Raises
    ------
    ModelError
        For a signal that cannot be wired.
    """
    from .loop import plant_block

    system = plant
    pblock = plant_block(system, params=params)
    P, C, R = pblock.name, controller.name, reference.name
    if len({P, C, R}) != 3:
        raise ModelError(f"block names must be distinct, got {[P, C, R]}")
    p = system.noutputs
    ynames = list(system.output_names)
    first = [f"yd{i + 1}[0]" for i in range(p)] if p > 1 else ["yd[0]"]
    missing = [s for s in first if s not in reference.output_labels]
    if missing:
        raise ModelError(
            f"reference {R} has no output(s) {missing}; for {p} outputs build it "
            f"with zd.reference([path1, ..., path{p}], orders) (signals "
            "yd<i>[k], i from 1)"
            if p > 1
            else f"reference {R} has no output yd[0]"
        )
    enames = [f"e{i + 1}" for i in range(p)] if p > 1 else ["e"]
    ydnames = [f"yd{i + 1}" for i in range(p)] if p > 1 else ["yd"]
    loop_signals = {*ynames, *enames, *ydnames, *system.inputs, "y", "e", "yd", "u"}
    clash = sorted(set(system.state_names) & loop_signals)
    if clash:
        raise ModelError(
            f"plant state(s) {clash} of {system.name} clash with the loop signals "
            f"{sorted(loop_signals)}; rename the state(s)"
        )
    missing_u = [u for u in system.inputs if u not in controller.output_labels]
    if missing_u:
        raise ModelError(
            f"controller {C} has outputs {controller.output_labels} but the plant "
            f"inputs are {list(system.inputs)}: every plant input must be a "
            f"controller output of the same name (missing {missing_u})"
        )
    plant_out, ref_out = set(pblock.output_labels), set(reference.output_labels)
    connections = []
    for sig in controller.input_labels:
        if sig in plant_out:
            connections.append([f"{C}.{sig}", f"{P}.{sig}"])
        elif sig in ref_out:
            connections.append([f"{C}.{sig}", f"{R}.{sig}"])
        elif sig in enames:
            i = enames.index(sig)
            connections.append([f"{C}.{sig}", f"{P}.{ynames[i]}", f"-{R}.{first[i]}"])
        else:
            raise ModelError(
                f"controller input {sig!r} matches no plant output "
                f"{sorted(plant_out)}, no reference output {sorted(ref_out)}, and "
                f"is no error {enames}"
            )
    for u in system.inputs:
        connections.append([f"{P}.{u}", f"{C}.{u}"])
    inplist, inputs = [], []
    if disturbance:
        for j, u in enumerate(system.inputs):
            inplist.append([f"{P}.{u}"])
            inputs.append(f"d[{j}]")
    outlist = [
        *(f"{P}.{y}" for y in ynames),
        *(f"{R}.{s}" for s in first),
        *([f"{P}.{y}", f"-{R}.{s}"] for y, s in zip(ynames, first, strict=True)),
        *(f"{C}.{u}" for u in system.inputs),
        *(f"{P}.{s}" for s in system.state_names),
    ]
    outputs = [*ynames, *ydnames, *enames, *system.inputs, *system.state_names]
    return ct.interconnect(
        [pblock, reference, controller],
        connections=connections,
        inplist=inplist,
        outlist=outlist,
        inputs=inputs or None,
        outputs=outputs,
        name=name or f"{C}-loop",
        check_unused=False,
    )


def mimo_lqr_tracker(
    system: AffineSystem,
    Q=None,
    R=None,
    xeq=None,
    name: str = "lqr",
) -> SymbolicIOSystem:
    """An LQR tracking baseline for a square model with ``sum(r_i) = n``.

    The model is linearized at the equilibrium ``(xeq, ueq)`` (``ueq`` found
    by least squares), ``K`` comes from :func:`control.lqr`, and the
    reference state and input follow from the paths and their derivatives
    through the linearization's output chains (``xi = T dx`` with rows ``C_i
    A^k``, ``k < r_i``, and ``C_i A^{r_i - 1} B`` non-singular)::

        u = ueq + du_ref - K (x - xeq - dx_ref)

    For a linear plant started on the reference this tracks exactly; for a
    nonlinear one it is the usual linear baseline.

    Parameters
    ----------
    system : AffineSystem
        Several outputs, as many inputs, ``sum(r_i) = n``.
    Q : array_like, optional
        State weight (default ``100 I``).
    R : array_like, optional
        Input weight (default ``I``).
    xeq : sequence of float, optional
        The equilibrium (default: origin).
    name : str, default "lqr"
        Block name.

    Returns
    -------
    SymbolicIOSystem
        Inputs the plant states then ``yd<i>[0..r_i]``; outputs the plant's
        input names. Its ``K`` attribute is the gain.

    Raises
    ------
    DesignError
        If the model is not square, ``sum(r_i) < n``, or the linearization has
        other relative degrees at ``xeq``.
    ArgumentError
        If ``xeq`` is not an equilibrium or the weights have wrong shapes.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> lqr = zd.mimo_lqr_tracker(zd.plants.two_link_arm(), xeq=[-1.5708, 0, 0, 0])
    >>> lqr.output_labels, lqr.K.shape
    (['tau1', 'tau2'], (2, 4))
    """
    if not isinstance(system, AffineSystem):
        raise ArgumentTypeError(
            f"system must be an AffineSystem, got {type(system).__name__}"
        )
    n, m, p = system.nstates, system.ninputs, system.noutputs
    if m != p:
        raise DesignError(
            f"mimo_lqr_tracker needs as many inputs as outputs; {system.name} has "
            f"{m} and {p}"
        )
    degrees = system.vector_relative_degree().degrees
    if sum(degrees) != n:
        raise DesignError(
            f"mimo_lqr_tracker needs sum(r_i) = n (a full-state reference from the "
            f"paths); {system.name} has degrees {degrees} and n = {n}"
        )
    x0 = np.zeros(n) if xeq is None else check_real_array(xeq, "xeq").ravel()
    if x0.size != n:
        raise ArgumentError(f"xeq needs {n} entries, got {x0.size}")
    u0 = _equilibrium_input(system, x0)
    A, B, C = (np.array(M_, dtype=float) for M_ in system.jacobians(x0, u0))
    rows, last, top = [], [], []
    for i, r in enumerate(degrees):
        for k in range(r):
            rows.append(C[i] @ np.linalg.matrix_power(A, k))
        last.append(C[i] @ np.linalg.matrix_power(A, r))
        top.append(C[i] @ np.linalg.matrix_power(A, r - 1) @ B)
    T, L = np.array(rows), np.array(top)
    if abs(np.linalg.det(T)) < 1e-12 or abs(np.linalg.det(L)) < 1e-12:
        raise DesignError(
            f"the linearization of {system.name} at xeq = {list(map(float, x0))} does "
            f"not have the degrees {degrees} (its output chains are singular there); "
            "pass another xeq"
        )
    Qm = 100.0 * np.eye(n) if Q is None else check_real_array(Q, "Q")
    Rm = np.eye(m) if R is None else check_real_array(R, "R")
    if Qm.shape != (n, n) or Rm.shape != (m, m):
        raise ArgumentError(
            f"Q must be {n} x {n} and R {m} x {m}, got {Qm.shape} and {Rm.shape}"
        )
    K, _, _ = ct.lqr(A, B, Qm, Rm)
    syms = mimo_reference_symbols(degrees)
    y0 = [
        float(system.numeric(h).xreplace(dict(zip(system.states, x0, strict=True))))
        for h in system.outputs_h
    ]
    xi = sp.Matrix(
        [
            yd[k] - (y0[i] if k == 0 else 0)
            for i, yd in enumerate(syms)
            for k in range(degrees[i])
        ]
    )
    dx_ref = sp.Matrix(np.linalg.inv(T)) * xi
    top_ref = sp.Matrix([yd[r] for yd, r in zip(syms, degrees, strict=True)])
    du_ref = sp.Matrix(np.linalg.inv(L)) * (
        top_ref - sp.Matrix(np.array(last)) * dx_ref
    )
    x = sp.Matrix(system.states)
    law = sp.Matrix(u0) + du_ref - sp.Matrix(K) * (x - sp.Matrix(x0) - dx_ref)
    block = SymbolicIOSystem(
        states=[],
        inputs=[*system.states, *(s for g in syms for s in g)],
        dynamics=[],
        outputs=list(law),
        input_names=[
            *system.state_names,
            *(nm for g in reference_names(degrees) for nm in g),
        ],
        output_names=list(system.inputs),
        name=name,
    )
    block.K = np.asarray(K)
    return block
