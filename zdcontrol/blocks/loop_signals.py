"""The names of a tracking loop's signals, and its block of tracking errors.

:func:`loop_signals` names every signal of the loop around a plant with
given outputs and inputs (one output: ``y``, ``yd``, ``e``; several: the
plant's output names, ``yd1 .. ydp``, ``e1 .. ep``), the one naming that
:func:`~zdcontrol.closed_loop` and the baselines read; :func:`error_block`
is the block that computes the errors of a model whose outputs wrap modulo
``2 pi`` (:meth:`~zdcontrol.model.base.Model.output_error`).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..symbolic.iosys import SymbolicIOSystem

__all__ = ["ERRORS", "LoopSignals", "error_block", "loop_signals"]


@dataclass(frozen=True)
class LoopSignals:
    """The signal names of a tracking loop around one plant.

    Built by :func:`loop_signals`; each parameter is kept as the attribute
    of the same name.

    Parameters
    ----------
    outputs : tuple of str
        The plant's output signals (the loop's ``y`` names).
    loop_outputs : tuple of str
        Their names as loop outputs (``y``, or the plant's output names).
    references : tuple of str
        The loop's reference outputs (``yd``, or ``yd1 .. ydp``).
    first : tuple of str
        The reference signals they read (``yd[0]``, or ``yd<i>[0]``).
    prefixes : tuple of str
        The reference signal stems (``yd``, or ``yd1 .. ydp``).
    errors : tuple of str
        ``e``, or ``e1 .. ep``.
    inputs : tuple of str
        The plant's inputs (the controller's outputs, the loop's commands).
    disturbances : tuple of str
        ``d``, or ``d[0] .. d[m-1]``.
    """

    outputs: tuple
    loop_outputs: tuple
    references: tuple
    first: tuple
    prefixes: tuple
    errors: tuple
    inputs: tuple
    disturbances: tuple


def loop_signals(outputs, inputs) -> LoopSignals:
    """The loop's names for a plant with these outputs and inputs.

    Parameters
    ----------
    outputs : sequence of str
        The plant's output names.
    inputs : sequence of str
        The plant's input names.

    Returns
    -------
    LoopSignals

    Examples
    --------
    >>> loop_signals(["y"], ["u"]).errors, loop_signals(["q1", "q2"], ["a"]).errors
    (('e',), ('e1', 'e2'))
    """
    p, m = len(outputs), len(inputs)
    prefixes = ("yd",) if p == 1 else tuple(f"yd{i + 1}" for i in range(p))
    return LoopSignals(
        outputs=tuple(outputs),
        loop_outputs=("y",) if p == 1 else tuple(outputs),
        references=prefixes,
        first=tuple(f"{s}[0]" for s in prefixes),
        prefixes=prefixes,
        errors=("e",) if p == 1 else tuple(f"e{i + 1}" for i in range(p)),
        inputs=tuple(inputs),
        disturbances=("d",) if m == 1 else tuple(f"d[{j}]" for j in range(m)),
    )


#: The name of the block of tracking errors.
ERRORS = "errors"


def error_block(system, sig: LoopSignals) -> SymbolicIOSystem | None:
    """The block of the tracking errors of a model with wrapped outputs.

    Parameters
    ----------
    system : Model
        The plant model.
    sig : LoopSignals
        Its loop's names.

    Returns
    -------
    SymbolicIOSystem or None
        Inputs the outputs then the references (loop names), outputs the
        errors, each :meth:`~zdcontrol.model.base.Model.output_error` of
        its pair; None when no output wraps (the loop subtracts).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> kinova = zd.plants.from_urdf(zd.plants.example_urdf("kinova"))
    >>> block = error_block(kinova, loop_signals(kinova.output_names, kinova.inputs))
    >>> block.name, block.input_labels[:2], block.output_labels[:2]
    ('errors', ['y1', 'y2'], ['e1', 'e2'])
    >>> block.sym_outputs[0]
    atan2(sin(y1 - yd1), cos(y1 - yd1))
    """
    if not any(system.wrapped_outputs):
        return None
    names = [*sig.loop_outputs, *sig.references]
    symbols = [sp.Symbol(n, real=True) for n in names]
    p = len(sig.errors)
    errors = [system.output_error(i, symbols[i], symbols[p + i]) for i in range(p)]
    return SymbolicIOSystem(
        states=[],
        inputs=symbols,
        dynamics=[],
        outputs=errors,
        input_names=names,
        output_names=list(sig.errors),
        name=ERRORS,
    )
