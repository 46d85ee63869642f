"""Which block of a loop made a value non-finite, from the blocks' expressions.

A run that stops on a non-finite state derivative or output (a square root
or a logarithm of a negative number, a division by zero) is described by
the block that produced it: its python-control name, its function (update
or output), the signal and its expression, at the stop's time and state.
The blocks are evaluated here from their sympy expressions (a
:class:`~zdcontrol.SymbolicIOSystem`, a linear block from its matrices),
whatever integrated the run, so every backend names the same block.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import control as ct
import numpy as np

from ..base.outcome import format_state
from ..exceptions import ModelError
from ..symbolic.iosys import TIME
from ..symbolic.names import lambdify
from .fusion import Symbols, form_of

__all__ = ["BlockExpressions", "Wiring", "culprit", "wiring_of"]


@dataclass(frozen=True)
class BlockExpressions:
    """A block's name, signals and sympy functions (``f(t, x, u, p)``)."""

    name: str
    states: tuple
    inputs: tuple
    dynamics: tuple
    outputs: tuple
    params: tuple
    state_labels: tuple
    output_labels: tuple


@dataclass(frozen=True)
class Wiring:
    """A loop's blocks and python-control's maps of their inputs."""

    blocks: tuple
    connect_map: np.ndarray
    input_map: np.ndarray


def _linear(sub: ct.StateSpace) -> BlockExpressions | None:
    try:
        form = form_of(sub, Symbols())  # the fused backends' expressions
    except ModelError:  # discrete time, or non-finite matrices
        return None
    return BlockExpressions(
        sub.name,
        tuple(form.states),
        tuple(form.inputs),
        tuple(form.dynamics),
        tuple(form.outputs),
        (),
        tuple(sub.state_labels),
        tuple(sub.output_labels),
    )


def _expressions(sub) -> BlockExpressions | None:
    if hasattr(sub, "sym_dynamics"):
        return BlockExpressions(
            sub.name,
            tuple(sub.sym_states),
            tuple(sub.sym_inputs),
            tuple(sub.sym_dynamics),
            tuple(sub.sym_outputs),
            tuple((k, float(v)) for k, v in sub.sym_params.items()),
            tuple(sub.state_labels),
            tuple(sub.output_labels),
        )
    if isinstance(sub, ct.StateSpace):
        return _linear(sub)
    return None


def wiring_of(loop: ct.InputOutputSystem) -> Wiring | None:
    """The blocks of ``loop`` as expressions, or None when one has none.

    Parameters
    ----------
    loop : control.InputOutputSystem

    Returns
    -------
    Wiring or None

    Examples
    --------
    >>> import zdcontrol as zd
    >>> plant = zd.plants.pendulum()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, [2, 3]),
    ...                       zd.reference("sin(t)", 2))
    >>> [b.name for b in wiring_of(loop).blocks]
    ['pendulum', 'ref', 'zd']
    """
    if isinstance(loop, ct.InterconnectedSystem):
        blocks = tuple(_expressions(sub) for sub in loop.syslist)
        connect, inputs = loop.connect_map, loop.input_map
    else:
        blocks = (_expressions(loop),)
        connect = np.zeros((loop.ninputs, loop.noutputs))
        inputs = np.eye(loop.ninputs)
    if any(b is None for b in blocks):
        return None
    return Wiring(blocks, np.asarray(connect, float), np.asarray(inputs, float))


@functools.lru_cache(maxsize=64)
def _functions(block: BlockExpressions):
    args = [TIME, list(block.states), list(block.inputs), [k for k, _ in block.params]]
    return (
        lambdify(args, list(block.dynamics), "numpy"),
        lambdify(args, list(block.outputs), "numpy"),
    )


def _values(fun, size: int, *args) -> np.ndarray:
    if not size:
        return np.zeros(0)
    with np.errstate(all="ignore"):
        try:
            out = np.asarray(fun(*args), dtype=complex).reshape(-1)
        except (ArithmeticError, ValueError, TypeError):
            return np.full(size, np.nan)
    return np.where(np.abs(out.imag) > 0, np.nan, out.real)


def _mix(matrix: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``matrix @ values`` where a zero entry ignores a non-finite value."""
    with np.errstate(all="ignore"):
        return np.where(matrix != 0, matrix * values, 0.0).sum(axis=1)


def culprit(wiring: Wiring, params: dict, t: float, x, u) -> tuple[str, str] | None:
    """The block whose finite inputs and states give a non-finite value.

    Parameters
    ----------
    wiring : Wiring
        The loop's blocks (:func:`wiring_of`).
    params : dict
        Parameter values by name (the run's, over the blocks' own).
    t : float
        The time.
    x, u : array_like
        The loop's state and inputs there.

    Returns
    -------
    (what, cause) or None
        What is not finite ("state derivative d(x)/dt of block 'plant'") and
        the sentence naming the expression and the fix; None when every
        block is finite there (or the state itself is not).

    Examples
    --------
    The plant's ``x2' = -1 - sqrt(x2)`` at ``x2 = -0.5`` (the ZD law of
    ``y = x1`` has no square root):

    >>> import zdcontrol as zd
    >>> plant = zd.AffineSystem(["x1", "x2"], ["-x1", "-1 - sqrt(x2)"],
    ...                         ["1", "0"], "x1")
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, [2]),
    ...                       zd.reference("sin(t)", 1))
    >>> what, cause = culprit(wiring_of(loop), {}, 1.0, [0.1, -0.5], [])
    >>> what
    "state derivative d(x2)/dt of block 'plant'"
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    u = np.asarray(u, dtype=float).reshape(-1)
    if not np.all(np.isfinite(x)):
        return None
    blocks = wiring.blocks
    xs, start = [], 0
    for b in blocks:
        xs.append(x[start : start + len(b.states)])
        start += len(b.states)
    ps = [[params.get(str(k), v) for k, v in b.params] for b in blocks]
    fixed = _mix(wiring.input_map, u) if u.size else np.zeros(len(wiring.input_map))
    y = np.zeros(wiring.connect_map.shape[1])
    for _ in range(len(blocks) + 1):
        ulist = _mix(wiring.connect_map, y) + fixed
        us, parts, at = [], [], 0
        for b, xb, pb in zip(blocks, xs, ps, strict=True):
            ub = ulist[at : at + len(b.inputs)]
            at += len(b.inputs)
            us.append(ub)
            parts.append(_values(_functions(b)[1], len(b.outputs), t, xb, ub, pb))
        new = np.concatenate(parts) if parts else np.zeros(0)
        if np.array_equal(new, y, equal_nan=True):
            break
        y = new
    for b, xb, ub, pb in zip(blocks, xs, us, ps, strict=True):
        if not np.all(np.isfinite(ub)):
            continue
        dyn, out = _functions(b)
        for kind, fun, exprs, labels in (
            ("output", out, b.outputs, b.output_labels),
            ("state derivative", dyn, b.dynamics, b.state_labels),
        ):
            values = _values(fun, len(exprs), t, xb, ub, pb)
            bad = np.flatnonzero(~np.isfinite(values))
            if not bad.size:
                continue
            j = int(bad[0])
            signal = labels[j] if kind == "output" else f"d({labels[j]})/dt"
            seen = f"its states {format_state(xb)}, " if xb.size else ""
            seen += f"its inputs {format_state(ub)}" if ub.size else "no inputs"
            function = "output" if kind == "output" else "update"
            cause = (
                f"the {function} function of block {b.name!r} gives {signal} = "
                f"{exprs[j]}, which is {values[j]} there ({seen}): the loop left "
                "the region where its model is defined (a square root or "
                "logarithm of a negative number, a division by zero in that "
                "expression); check the initial state, the gains and the "
                "reference, or the block's expression"
            )
            return f"{kind} {signal} of block {b.name!r}", cause
    return None
