"""The checks of a model's arguments: states, parameters, inputs and outputs.

One place for the checks every model runs on its names and values, so that a
symbolic :class:`~zdcontrol.AffineSystem` and a numeric model refuse the same
names with the same messages. The rules for one name (identifier, reserved
words, NFKC clashes) are :mod:`zdcontrol.symbolic.names`'.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from ..exceptions import ArgumentTypeError, ModelError
from ..symbolic.names import check_distinct, check_name

__all__ = [
    "as_sequence",
    "as_symbol",
    "check_output_names",
    "check_params",
    "check_signal_names",
    "indexed_names",
]


def as_symbol(item, what: str) -> sp.Symbol:
    """A sympy symbol from a symbol or a name (a real symbol), checked.

    Parameters
    ----------
    item : sympy.Symbol or str
        The symbol or its name.
    what : str
        What it names, for the message.

    Returns
    -------
    sympy.Symbol

    Raises
    ------
    ArgumentTypeError
        For anything else.
    ModelError
        For a name :func:`check_name` refuses.

    Examples
    --------
    >>> as_symbol("theta", "a state").is_real
    True
    """
    if isinstance(item, sp.Symbol):
        check_name(item.name, what)
        return item
    if isinstance(item, str):
        return sp.Symbol(check_name(item, what), real=True)
    raise ArgumentTypeError(
        f"{what} must be a sympy Symbol or a name (str), got "
        f"{type(item).__name__} {item!r}"
    )


def as_sequence(items, what: str) -> list:
    """The entries of a list, tuple, array or sympy matrix, as a list.

    Parameters
    ----------
    items : sequence, numpy.ndarray or sympy.Matrix
        The entries.
    what : str
        The argument's name, for the message.

    Returns
    -------
    list
        A new list of the entries (a sympy matrix read row by row, a 2-D
        array as its rows).

    Raises
    ------
    ArgumentTypeError
        For a string or a non-sequence.

    Examples
    --------
    >>> as_sequence(("x1", "x2"), "states")
    ['x1', 'x2']
    """
    if isinstance(items, sp.MatrixBase):
        return list(items)
    if isinstance(items, np.ndarray):
        return list(items.ravel().tolist()) if items.ndim <= 1 else list(items)
    if isinstance(items, str) or not isinstance(items, Sequence):
        raise ArgumentTypeError(
            f"{what} must be a list (or tuple), got {type(items).__name__} "
            f"{str(items)[:80]!r}"
        )
    return list(items)


def _param_value(name: str, value) -> float:
    if value is None:
        raise ModelError(f"parameter {name!r} has no value; give it a numeric default")
    if isinstance(value, sp.Basic):
        if value.is_number and value.is_real:
            value = float(value)
        else:
            raise ModelError(
                f"parameter {name!r} must have a real numeric value, got {value}"
            )
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise ModelError(
            f"parameter {name!r} must have a real numeric value, got "
            f"{type(value).__name__} {value!r}"
        )
    try:
        number = float(value)
    except OverflowError:  # an integer or fraction beyond double range
        shown = str(sp.N(sp.Rational(value), 3))
        number = math.inf
    else:
        shown = repr(number)
    if not math.isfinite(number):
        raise ModelError(
            f"parameter {name!r} must be finite in double precision (magnitude at "
            f"most 1.8e308), got {shown}; rescale the units"
        )
    return number


def check_params(params) -> dict[sp.Symbol, float]:
    """Named parameters with finite real defaults, as ``{symbol: value}``.

    Parameters
    ----------
    params : mapping or None
        Parameter (symbol or name) to its default value.

    Returns
    -------
    dict of sympy.Symbol to float

    Raises
    ------
    ArgumentTypeError
        If ``params`` is not a mapping.
    ModelError
        For a bad name, a duplicate or a value that is not finite and real.

    Examples
    --------
    >>> check_params({"k": 2})
    {k: 2.0}
    """
    if params is None:
        return {}
    if not isinstance(params, Mapping):
        raise ArgumentTypeError(
            f"params must be a dict (name -> numeric value), got "
            f"{type(params).__name__}"
        )
    out: dict[sp.Symbol, float] = {}
    names = []
    for key, value in params.items():
        sym = as_symbol(key, "a parameter name")
        names.append(sym.name)
        out[sym] = _param_value(sym.name, value)
    check_distinct(names, "parameters")
    return out


def indexed_names(base: str, count: int) -> tuple[str, ...]:
    """Signal names for ``count`` signals of one kind: ``base``, or numbered.

    Parameters
    ----------
    base : str
        The name of a single signal (``"y"``, ``"xi"``).
    count : int
        How many signals; above one they are numbered from 1.

    Returns
    -------
    tuple of str

    Examples
    --------
    >>> indexed_names("y", 1), indexed_names("xi", 3)
    (('y',), ('xi1', 'xi2', 'xi3'))
    """
    return (base,) if count == 1 else tuple(f"{base}{i + 1}" for i in range(count))


def check_output_names(output, outputs, p: int) -> tuple[str, ...]:
    """The ``p`` output signal names from ``output=`` or ``outputs=``.

    Parameters
    ----------
    output : str
        The name of a single output (``"y"`` by default).
    outputs : sequence of str or None
        The names of ``p`` outputs (default ``y1 .. yp`` for ``p > 1``).
    p : int
        Number of outputs.

    Returns
    -------
    tuple of str

    Raises
    ------
    ModelError
        For a count mismatch, duplicates, or both keywords given.
    ArgumentTypeError
        For names that are not non-empty strings.

    Examples
    --------
    >>> check_output_names("y", None, 2)
    ('y1', 'y2')
    """
    if outputs is None:
        if p == 1:
            return (output,)
        if output != "y":
            raise ModelError(
                f"output={output!r} names one output but h has {p}; pass "
                f"outputs=[...] with {p} names"
            )
        return indexed_names("y", p)
    names = tuple(as_sequence(outputs, "outputs"))
    if output != "y" and names != (output,):
        raise ModelError(
            f"give output= (one output) or outputs= (a list), not both: got "
            f"output={output!r} and outputs={list(names)}"
        )
    if len(names) != p:
        raise ModelError(f"h has {p} output(s) but {len(names)} output names")
    for name in names:
        if not isinstance(name, str) or not name:
            raise ArgumentTypeError(
                f"output names must be non-empty strings, got {name!r}"
            )
    if len(set(names)) != len(names):
        raise ModelError(f"duplicate output names {list(names)}")
    return names


def check_signal_names(model) -> None:
    """Check that a model's inputs, outputs and states are distinct signals.

    Parameters
    ----------
    model : Model
        Its ``states``, ``inputs``, ``output_names`` and ``name`` are read.

    Raises
    ------
    ModelError
        For duplicate inputs, an output named like an input, or a state named
        like a signal (the plant block exposes its states as outputs next to
        them).
    ArgumentTypeError
        For input names that are not non-empty strings.
    """
    for name in model.inputs:
        if not isinstance(name, str) or not name:
            raise ArgumentTypeError(
                f"input names must be non-empty strings, got {name!r}"
            )
    if len(set(model.inputs)) != len(model.inputs):
        raise ModelError(f"duplicate input names {list(model.inputs)}")
    signals = {name: "an input" for name in model.inputs}
    for output in model.output_names:
        signals.setdefault(output, "the output")
        if output in model.inputs:
            raise ModelError(
                f"the output name {output!r} is also an input name; "
                "pass another output= (outputs=) or inputs="
            )
    for state in (s.name for s in model.states):
        if state in signals:
            raise ModelError(
                f"the state {state!r} has the name of {signals[state]} signal of "
                f"{model.name}; the plant block exposes its states as outputs "
                "next to the input and the output, so rename the state (or pass "
                "another inputs=/output=)"
            )
