"""The zero dynamics: what a ZD-type law leaves to itself."""

from __future__ import annotations

import random
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import sympy as sp

from ..base.validation import check_real_array
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    DesignError,
    ZDControlError,
    ZeroDynamicsWarning,
)
from ..symbolic.lie import _SEED
from ..symbolic.scale import first_coupling, markov_scale, relative_rank
from .base import Model
from .structure import vector_relative_degree

__all__ = ["ZeroDynamics", "zero_dynamics"]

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
    rows, scales = [], []
    for i, r in enumerate(degrees):
        if first_coupling(A, B, C[i]) != r - 1:
            return None
        rows.append(C[i] @ np.linalg.matrix_power(A, r - 1) @ B)
        scales.append(markov_scale(A, B, C[i], r - 1))
    if relative_rank(rows, scales) < m:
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
    xi = [system.lie(i, k) for i in range(p) for k in range(degrees[i])]
    b = sp.Matrix([system.lie(i, degrees[i]) for i in range(p)])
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
    xi = [system.lie(i, k) for i in range(p) for k in range(degrees[i])]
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
        solution = sp.solve(eqs, list(system.states), dict=True, rational=False)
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
    scale = 1e-7 * float(np.max(np.abs(eigs), initial=0.0))
    if np.any(eigs.real > scale):
        return False
    if np.all(eigs.real < -scale):
        return True
    return None


def zero_dynamics(system: Model, at=None) -> ZeroDynamics:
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
        As :func:`vector_relative_degree`; a DesignError also for a numeric
        model.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> z = zd.zero_dynamics(zd.plants.pendubot())
    >>> z.dimension, z.minimum_phase
    (2, False)
    """
    if not isinstance(system, Model):
        raise ArgumentTypeError(
            f"system must be an AffineSystem, got {type(system).__name__}"
        )
    if not system.symbolic:
        raise DesignError(
            f"zero_dynamics for a numeric model: {system.name} is numeric and the "
            "normal form is symbolic so far; analyse its symbolic twin (an "
            "AffineSystem) instead"
        )
    n = system.nstates
    x = np.zeros(n) if at is None else check_real_array(at, "at").ravel()
    if x.size != n:
        raise ArgumentError(f"at needs {n} entries (one per state), got {x.size}")
    vrd = vector_relative_degree(system)
    degrees, A_dec = vrd.degrees, vrd.decoupling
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


def warn_zero_dynamics(system: Model, stacklevel: int = 3) -> None:
    """Warn (:class:`~zdcontrol.ZeroDynamicsWarning`) if the zero dynamics at the
    origin are unstable.

    Parameters
    ----------
    system : AffineSystem
        The model.
    stacklevel : int, default 3
        For :func:`warnings.warn`.
    """
    if not system.symbolic:
        return
    if sum(vector_relative_degree(system).degrees) == system.nstates:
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
