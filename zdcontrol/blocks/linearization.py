"""The linearized plant the linear baselines are designed on.

An operating point (:func:`operating_point`), python-control's linearization
there (:func:`linearize`), and the checks every linear design runs on it:
the point is an equilibrium, each output's gradient does not vanish there
(the exact symbolic Jacobian of the model is used: finite differences would
return a tiny, meaningless gradient) and the input reaches every output to
first order (:func:`linear_degrees`).
"""

from __future__ import annotations

from collections.abc import Mapping

import control as ct
import numpy as np

from ..base.validation import check_real, check_real_array
from ..exceptions import ArgumentTypeError, DesignError
from ..model.base import is_model
from .loop import plant_block

__all__ = [
    "check_equilibrium",
    "check_outputs",
    "linear_degrees",
    "linearize",
    "operating_point",
    "point",
    "system_jacobians",
]


def _model(system):
    if not is_model(system):
        raise DesignError(
            f"a linear design needs an AffineSystem model, got {type(system).__name__}"
        )
    return system


def point(system, xeq, ueq) -> tuple[np.ndarray, np.ndarray]:
    """The operating point ``(x, u)`` as arrays (default: origin, zero input).

    Parameters
    ----------
    system : Model
    xeq, ueq : array_like or None

    Returns
    -------
    tuple of numpy.ndarray

    Raises
    ------
    DesignError
        For wrong sizes.
    ArgumentError, ArgumentTypeError
        For NaN/inf values or a wrong type.
    """
    n, m = system.nstates, system.ninputs
    x = np.zeros(n) if xeq is None else check_real_array(xeq, "xeq").reshape(-1)
    u = np.zeros(m) if ueq is None else check_real_array(ueq, "ueq").reshape(-1)
    if x.size != n or u.size != m:
        raise DesignError(
            f"the operating point needs {n} state values and {m} input value(s), "
            f"got {x.size} and {u.size}"
        )
    return x, u


def check_equilibrium(system, x, u, params) -> None:
    """Refuse a point that is not an equilibrium ``f(x) + G(x) u = 0``.

    Parameters
    ----------
    system : Model
    x, u : numpy.ndarray
    params : mapping or None

    Raises
    ------
    DesignError
        Naming ``dx/dt`` there.
    """
    block = plant_block(system, params=params)
    rate = np.asarray(block.dynamics(0.0, x, u), dtype=float).reshape(-1)
    if np.max(np.abs(rate)) > 1e-8 * max(1.0, np.max(np.abs(x))):
        raise DesignError(
            f"(xeq, ueq) = ({x}, {u}) is not an equilibrium of {system.name} "
            f"(dx/dt = {rate}); find one with operating_point()"
        )


def operating_point(
    system,
    y=0.0,
    params: Mapping[str, float] | None = None,
    x0=None,
    u0=0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """The equilibrium at which the output(s) equal ``y``.

    Solves ``f(x) + G(x) u = 0, h(x) = y`` with
    :func:`control.find_operating_point` on the plant block.

    Parameters
    ----------
    system : Model
        The model.
    y : float or sequence of float, default 0.0
        The output value at the equilibrium (one per output, or one for all).
    params : mapping, optional
        Parameter overrides, by name.
    x0 : array_like, optional
        Initial guess of the state (default: origin).
    u0 : float or sequence of float, default 0.0
        Initial guess of the input(s).

    Returns
    -------
    xeq : numpy.ndarray
        The equilibrium state.
    ueq : numpy.ndarray
        The equilibrium input, shape ``(m,)``.

    Raises
    ------
    DesignError
        If python-control's root finder does not converge.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> xeq, ueq = operating_point(flexible_joint(), y=0.0)
    >>> bool(abs(xeq).max() < 1e-9 and abs(ueq[0]) < 1e-9)
    True
    """
    system = _model(system)
    p, m = system.noutputs, system.ninputs
    if np.ndim(y) == 0:
        targets = [check_real(y, "y")] * p
    else:
        targets = list(check_real_array(y, "y").reshape(-1))
    if np.ndim(u0) == 0:
        guess_u = [check_real(u0, "u0")] * m
    else:
        guess_u = list(check_real_array(u0, "u0").reshape(-1))
    if len(targets) != p or len(guess_u) != m:
        raise DesignError(
            f"y needs {p} value(s) (one per output) and u0 {m} (one per input), "
            f"got {len(targets)} and {len(guess_u)}"
        )
    block = plant_block(system, params=params)
    guess, uguess = point(system, x0, guess_u)
    y0 = np.zeros(block.noutputs)
    y0[:p] = targets
    result = ct.find_operating_point(
        block, guess, uguess, y0=y0, iy=list(range(p)), return_result=True
    )
    op = result[0] if isinstance(result, tuple) else result
    res = op.result
    states = np.asarray(op.states, dtype=float)
    inputs = np.asarray(op.inputs, dtype=float).reshape(-1)
    if not res.success or not np.all(np.isfinite(states)):
        shown = targets[0] if p == 1 else targets
        raise DesignError(
            f"no equilibrium of {system.name} with output {shown} found: {res.message}"
        )
    return states, inputs


def linearize(
    system,
    xeq=None,
    ueq=None,
    params: Mapping[str, float] | None = None,
) -> ct.StateSpace:
    """Linearize the plant with :func:`control.linearize`.

    Parameters
    ----------
    system : Model
        The model.
    xeq, ueq : array_like, optional
        Operating point (default: origin, zero input).
    params : mapping, optional
        Parameter overrides, by name.

    Returns
    -------
    control.StateSpace
        Signals named as the plant block: inputs ``u``, outputs ``y`` (the
        output names) then the states, states ``x1 ..``; ``lin["y", "u"]`` is
        the SISO model. The matrices approximate
        :meth:`AffineSystem.jacobians` (python-control uses finite
        differences).

    Raises
    ------
    DesignError
        If ``system`` is not a model or the point has the wrong size.

    See Also
    --------
    operating_point : Where to linearize.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> lin = linearize(flexible_joint())
    >>> lin.output_labels[:2], round(float(lin.B[1, 0]), 3)
    (['y', 'x1'], 98.333)
    """
    system = _model(system)
    x, u = point(system, xeq, ueq)
    block = plant_block(system, params=params)
    return ct.linearize(block, x, u, copy_names=True, name=f"{system.name}_lin")


def system_jacobians(system, x, u, params) -> tuple[np.ndarray, ...]:
    """The model's exact ``(A, B, C)`` at ``(x, u)`` as float arrays.

    Parameters
    ----------
    system : Model
    x, u : numpy.ndarray
    params : mapping or None

    Returns
    -------
    tuple of numpy.ndarray
    """
    return tuple(
        np.atleast_2d(np.array(M, dtype=float)) for M in system.jacobians(x, u, params)
    )


def linear_degrees(A, B, C) -> tuple | None:
    """The relative degree of each output of a linear model, or None.

    ``r_i`` is the first ``k + 1`` with ``C_i A^k B`` not zero (relative to
    ``|C_i| |B| max(|A|, 1)^k``), for ``k < n``.

    Parameters
    ----------
    A, B, C : array_like
        ``n x n``, ``n x m``, ``p x n``.

    Returns
    -------
    tuple of int or None
        None if an output has no relative degree.

    Examples
    --------
    >>> import numpy as np
    >>> linear_degrees(np.array([[0, 1], [0, 0]]), np.array([[0], [1]]),
    ...                np.array([[1, 0]]))
    (2,)
    """
    A, B, C = (np.atleast_2d(np.asarray(M, dtype=float)) for M in (A, B, C))
    normA = max(float(np.linalg.norm(A)), 1.0)
    degrees = []
    for c in C:
        row, scale = c[None, :], np.linalg.norm(c) * np.linalg.norm(B)
        for k in range(A.shape[0]):
            if np.max(np.abs(row @ B)) > 1e-9 * scale * normA**k:
                degrees.append(k + 1)
                break
            row = row @ A
        else:
            return None
    return tuple(degrees)


def check_outputs(system, x, u, params, A, B, C) -> None:
    """Refuse outputs a linear design cannot see at the operating point.

    Parameters
    ----------
    system : Model
    x, u : numpy.ndarray
        The operating point.
    params : mapping or None
    A, B, C : numpy.ndarray
        The linearization.

    Raises
    ------
    DesignError
        If an output's exact gradient vanishes there, or the input does not
        reach an output to first order.
    """
    where = f"at x = {np.array2string(x, precision=4)}"
    for i, row in enumerate(np.atleast_2d(C)):
        h = system.output_function(i) if system.symbolic else system.output_names[i]
        label = "y" if system.noutputs == 1 else system.output_names[i]
        if not np.any(row):
            raise DesignError(
                f"the output {label} = {h} has a zero gradient dh/dx {where}: its "
                f"linearization is {label} = const, so a controller designed on "
                "it cannot see the output. Linearize at another operating point, "
                "or use a ZD/ZGD controller, which works with the nonlinear output."
            )
    if linear_degrees(A, B, C) is None:
        raise DesignError(
            f"the linearization of {system.name} {where} has a zero transfer "
            "function from u to an output (C A^k B = 0 for k < n): the input does "
            "not reach that output to first order there"
        )


def check_bool(value, name: str) -> bool:
    """A flag: True or False (numpy bools too).

    Parameters
    ----------
    value : object
    name : str

    Returns
    -------
    bool

    Raises
    ------
    ArgumentTypeError
        Otherwise.
    """
    if not isinstance(value, bool | np.bool_):
        raise ArgumentTypeError(
            f"{name} must be True or False, got {type(value).__name__} {value!r}"
        )
    return bool(value)
