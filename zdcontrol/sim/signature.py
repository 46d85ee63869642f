"""A loop's signals and parameters by name, and the values given for them, checked.

:class:`LoopSignature` is what the run plan needs to know of a loop: its
name and signal labels, its blocks' short state names and default initial
state, and every parameter name its blocks know. :func:`state_vector`,
:func:`input_array` and :func:`check_params` read the values a user gives
for them (by name or by position), the same way on every entry point.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import control as ct
import numpy as np

from ..base.validation import check_real, check_real_array, has_bool
from ..exceptions import ArgumentError, ArgumentTypeError, ModelError
from .culprit import Wiring, wiring_of

__all__ = [
    "LoopSignature",
    "check_params",
    "input_array",
    "signature_of",
    "state_index",
    "state_vector",
    "subsystems",
]


@dataclass(frozen=True)
class LoopSignature:
    """A loop's names: signals, short state names, defaults and parameters.

    Attributes
    ----------
    name : str
        The loop's name.
    state_labels, input_labels, output_labels : tuple of str
        Its signals.
    issiso : bool
        As python-control's ``issiso()``.
    defaults : tuple of float
        The default initial state (each block's ``x0`` where it has one).
    short : dict
        A block's own state name -> the loop state indices that carry it.
    params : tuple of str
        Every parameter name the loop and its blocks know.
    param_values : dict
        Their values as python-control uses them (a block's own, the loop's
        on top).
    delimiter : str
        python-control's state name delimiter.
    references : tuple
        The loop's reference generators (:func:`~zdcontrol.reference`
        blocks), each ``(name, path, outputs, output_labels)`` with the sympy
        expressions of ``yd[0] .. yd[r]`` in ``t``: what a failed run's
        message checks for a pole of the path.
    wiring : Wiring or None
        The blocks as expressions (:func:`~zdcontrol.sim.culprit.wiring_of`):
        what a failed run's message evaluates to name the block that made a
        value non-finite.
    """

    name: str
    state_labels: tuple
    input_labels: tuple
    output_labels: tuple
    issiso: bool
    defaults: tuple
    short: dict
    params: tuple
    param_values: dict
    delimiter: str = "_"
    references: tuple = ()
    wiring: Wiring | None = field(default=None, compare=False, repr=False)

    @property
    def nstates(self) -> int:
        """Number of states."""
        return len(self.state_labels)


def subsystems(loop: ct.InputOutputSystem) -> list:
    """A loop's blocks (the loop itself when it is not an interconnection).

    Parameters
    ----------
    loop : control.InputOutputSystem

    Returns
    -------
    list
    """
    return list(getattr(loop, "syslist", [loop]))


def _param_values(sys_) -> dict:
    values: dict = {}
    for sub in getattr(sys_, "syslist", []):
        values.update(_param_values(sub))
    values.update(getattr(sys_, "params", None) or {})
    return values


def signature_of(loop) -> LoopSignature:
    """The signature of a python-control system.

    Parameters
    ----------
    loop : control.InputOutputSystem
        A loop or a block.

    Returns
    -------
    LoopSignature

    Raises
    ------
    ArgumentTypeError
        If ``loop`` is not a python-control system with states (a transfer
        function), or is discrete-time.
    ModelError
        If the loop's states cannot be mapped to its blocks.

    Examples
    --------
    An interconnection names its states after its blocks; the signature
    also knows them by their blocks' own names:

    >>> import control as ct
    >>> lag = ct.nlsys(lambda t, x, u, p: -p["a"] * x + u, None, inputs="u",
    ...                states="x1", outputs="x1", params={"a": 2.0}, name="lag")
    >>> gain = ct.nlsys(None, lambda t, x, u, p: -3.0 * u, inputs="x1",
    ...                 outputs="u", name="gain")
    >>> sig = signature_of(ct.interconnect([lag, gain], inputs=[], outputs="x1"))
    >>> sig.state_labels, sig.short["x1"], sig.param_values
    (('lag_x1',), [0], {'a': 2.0})
    """
    if not isinstance(loop, ct.InputOutputSystem):
        raise ArgumentTypeError(
            "loop must be a python-control system (for example the result of "
            f"zd.closed_loop), got {type(loop).__name__}"
        )
    if not isinstance(getattr(loop, "nstates", None), int):
        raise ArgumentTypeError(
            f"loop must be a system with states (a state-space or nonlinear I/O "
            f"system), got a {type(loop).__name__} without them; convert it first, "
            "for example ct.ss(sys) for a transfer function"
        )
    if loop.isdtime(strict=True):
        raise ArgumentTypeError(
            f"loop {loop.name} is discrete-time (dt = {loop.dt}); simulate "
            "integrates continuous-time loops: run a sampled controller with "
            "zd.simulate_sampled, a discrete-time system with "
            "ct.input_output_response"
        )
    labels = list(loop.state_labels)
    defaults = np.zeros(len(labels))
    short: dict[str, list[int]] = {}
    offset = 0
    blocks = subsystems(loop)
    for sub in blocks:
        sub_defaults = getattr(sub, "x0", {}) or {}
        for j, lab in enumerate(sub.state_labels):
            idx = offset + j
            if sub is not loop:
                short.setdefault(lab, []).append(idx)
            if lab in sub_defaults:
                defaults[idx] = float(sub_defaults[lab])
        offset += sub.nstates
    if blocks[0] is not loop and offset != len(labels):
        raise ModelError(f"cannot map the states of {loop.name} to its blocks")
    values = {str(k): v for k, v in _param_values(loop).items()}
    return LoopSignature(
        name=loop.name,
        state_labels=tuple(labels),
        input_labels=tuple(loop.input_labels),
        output_labels=tuple(loop.output_labels),
        issiso=bool(loop.issiso()),
        defaults=tuple(float(v) for v in defaults),
        short=short,
        params=tuple(sorted(values)),
        param_values=values,
        delimiter=ct.config.defaults.get("iosys.state_name_delim", "_"),
        references=tuple(
            (sub.name, str(sub.path), tuple(sub.sym_outputs), tuple(sub.output_labels))
            for sub in blocks
            if hasattr(sub, "path") and hasattr(sub, "sym_outputs") and not sub.nstates
        ),
        wiring=wiring_of(loop),
    )


def state_index(sig: LoopSignature, key) -> int:
    """The index of a state name (a loop name, or a block's own when unambiguous).

    Parameters
    ----------
    sig : LoopSignature
    key : str

    Returns
    -------
    int

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For an unknown or ambiguous name, or not a string.
    """
    if not isinstance(key, str):
        raise ArgumentTypeError(
            f"state names in the initial state must be strings, got {key!r}"
        )
    labels = list(sig.state_labels)
    if key in labels:
        return labels.index(key)
    found = sig.short.get(key, [])
    if len(found) == 1:
        return found[0]
    if found:
        options = [labels[i] for i in found]
        raise ArgumentError(f"state name {key!r} is ambiguous: use one of {options}")
    raise ArgumentError(
        f"unknown state {key!r} in the initial state; the loop's states are "
        f"{labels} (with delimiter {sig.delimiter!r})"
    )


def _named(value) -> Mapping | None:
    """A mapping of names for a dict or a pandas Series with string labels."""
    if isinstance(value, Mapping):
        return value
    index = getattr(value, "index", None)
    if (
        index is not None
        and hasattr(value, "to_dict")
        and getattr(value, "ndim", 0) == 1
    ):
        keys = list(index)
        if keys and all(isinstance(k, str) for k in keys):
            if len(set(keys)) != len(keys):
                twice = sorted({k for k in keys if keys.count(k) > 1})
                raise ArgumentError(
                    f"the initial state names {twice} more than once; give each "
                    "state once"
                )
            return dict(zip(keys, np.asarray(value, dtype=object), strict=True))
    return None


def state_vector(
    sig: LoopSignature, value, what: str = "the initial state"
) -> np.ndarray:
    """A loop's initial state from names or a vector.

    Parameters
    ----------
    sig : LoopSignature
        The loop.
    value : dict, pandas.Series, array_like or None
        As ``X0`` of :func:`~zdcontrol.initial_state` (which documents this
        function's rules).
    what : str, default "the initial state"
        How to name it in messages.

    Returns
    -------
    numpy.ndarray
        The ``(nstates,)`` state.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        As :func:`~zdcontrol.initial_state` (strings refused too).
    """
    x = np.array(sig.defaults, dtype=float)
    if value is None:
        return x
    named = _named(value)
    if named is None:
        if isinstance(value, str | bytes):
            raise ArgumentTypeError(
                f"{what} must be a dict of state names or a vector of {sig.nstates} "
                f"numbers, got a string {value!r}"
            )
        vec = check_real_array(value, what)
        if vec.ndim != 1 or vec.size != sig.nstates:
            raise ArgumentError(
                f"{what} has shape {vec.shape} but the loop has {sig.nstates} states "
                f"{list(sig.state_labels)}; pass a vector of {sig.nstates} values or "
                "a dict"
            )
        return vec
    given: dict[int, str] = {}
    for key, number in named.items():
        index = state_index(sig, key)
        if index in given:
            raise ArgumentError(
                f"{what} gives the state {sig.state_labels[index]} twice (as "
                f"{given[index]!r} and {key!r}); give it once"
            )
        given[index] = key
        if has_bool(number):
            raise ArgumentTypeError(
                f"{what} of {key!r} must be a real number, not a boolean"
            )
        x[index] = check_real(number, f"{what} of {key!r}")
    return x


def input_array(sig: LoopSignature, timepts: np.ndarray, inputs) -> np.ndarray:
    """A loop's inputs as a checked ``(ninputs, len(timepts))`` array.

    Parameters
    ----------
    sig : LoopSignature
        The loop.
    timepts : numpy.ndarray
        Checked sample times.
    inputs : float, array_like or dict
        A constant, one constant per input, an array ``(ninputs, N)`` (1-D
        over ``timepts`` for one input), or a dict of input name to a
        constant, an array over ``timepts`` or a callable of ``timepts``.
        For a loop without inputs only 0 (or an empty array) is accepted.

    Returns
    -------
    numpy.ndarray
        Shape ``(sig.ninputs, len(timepts))``: row i is input i at each
        sample time.

    Raises
    ------
    ArgumentError
        For an unknown input name, a shape that does not fit, inputs given to
        a loop without inputs, or a NaN/inf value.
    ArgumentTypeError
        For values that are not real numbers.
    """
    m, N = len(sig.input_labels), len(timepts)
    labels = list(sig.input_labels)
    if isinstance(inputs, Mapping):
        U = np.zeros((m, N))
        for key, value in inputs.items():
            if key not in labels:
                raise ArgumentError(
                    f"unknown input {key!r}; the loop's inputs are {labels}"
                )
            row = value(timepts) if callable(value) else value
            row = check_real_array(row, f"inputs[{key!r}]")
            try:
                U[labels.index(key)] = np.broadcast_to(row, (N,))
            except ValueError:
                raise ArgumentError(
                    f"inputs[{key!r}] has shape {row.shape}; give a constant or "
                    f"{N} values (one per time)"
                ) from None
        return U
    if callable(inputs) or isinstance(inputs, str | bytes) or inputs is None:
        raise ArgumentTypeError(
            "inputs must be a number, an array or a dict of input name to values "
            f"(callables go in the dict), got {type(inputs).__name__}"
        )
    U = check_real_array(inputs, "inputs")
    if m == 0:
        if U.size == 0 or (U.ndim == 0 and U == 0):
            return np.zeros((0, N))
        raise ArgumentError(
            f"inputs given but {sig.name} has no inputs; leave inputs=0"
        )
    if U.ndim == 0:
        return np.full((m, N), float(U))
    if U.ndim == 1 and m == 1 and U.size == N:
        return U.reshape(1, N)
    if U.ndim == 1 and U.size == m:
        return np.repeat(U.reshape(m, 1), N, axis=1)
    if U.shape != (m, N):
        raise ArgumentError(
            f"inputs of shape {U.shape} do not fit {m} input(s) {labels} over {N} "
            f"times; pass a constant, one value per input or an array of shape "
            f"({m}, {N})"
        )
    return U


def check_params(sig: LoopSignature, params) -> dict:
    """Check ``params``: a dict of known parameter names to finite reals.

    Parameters
    ----------
    sig : LoopSignature
        The loop.
    params : mapping or None
        Overrides by name.

    Returns
    -------
    dict

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For an unknown name, a value that is not a finite real number
        (booleans and strings included), or ``params`` not a dict.
    """
    if params is None:
        return {}
    if not isinstance(params, Mapping):
        raise ArgumentTypeError(
            f"params must be a dict (name -> value), got {type(params).__name__}"
        )
    checked = {}
    for key, value in params.items():
        if key not in sig.params:
            raise ArgumentError(
                f"unknown parameter {key!r} for {sig.name}; its parameters are "
                f"{list(sig.params)}"
            )
        if has_bool(value):
            raise ArgumentTypeError(
                f"params[{key!r}] must be a real number, not a boolean"
            )
        checked[key] = check_real(value, f"params[{key!r}]")
    return checked
