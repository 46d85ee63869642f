"""The checks of the analysis functions' arguments.

Responses, tables of responses or blocks keyed by name, sequences of one
kind of object, metric windows and step-response limits: each refused with
an :class:`~zdcontrol.ArgumentError` or :class:`~zdcontrol.ArgumentTypeError`
that names the problem and the fix, before any number is computed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import control as ct
import numpy as np

from ..base.validation import check_names, check_real
from ..exceptions import ArgumentError, ArgumentTypeError
from ..model.base import Model

__all__ = [
    "check_named",
    "check_response",
    "check_rise_limits",
    "check_sequence_of",
    "check_size",
    "check_study",
    "check_window",
]


def check_response(response, what: str = "response"):
    """Check that ``response`` is a time response with at least one sample.

    Parameters
    ----------
    response : object
    what : str, default "response"
        Its name, for the message.

    Returns
    -------
    control.TimeResponseData
        ``response`` itself.

    Raises
    ------
    ArgumentTypeError
        If it has no ``time``, ``outputs`` and ``output_labels``.
    ArgumentError
        If it has no samples.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> t = np.linspace(0, 1, 3)
    >>> resp = ct.TimeResponseData(t, t, output_labels=["y"], issiso=True)
    >>> check_response(resp) is resp
    True
    >>> check_response([resp])
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentTypeError: response must be a control.TimeResponseData (from simulate), got list
    """  # noqa: E501
    if not all(hasattr(response, a) for a in ("time", "outputs", "output_labels")):
        raise ArgumentTypeError(
            f"{what} must be a control.TimeResponseData (from simulate), got "
            f"{type(response).__name__}"
        )
    if np.size(response.time) == 0:
        raise ArgumentError(
            f"{what} has no samples; simulate on a time grid of at least one point"
        )
    return response


def check_named(value, name: str, kind: type, described: str) -> dict:
    """Check a non-empty mapping of names (strings) to objects of one kind.

    Parameters
    ----------
    value : object
        The argument as given: a mapping is expected.
    name : str
        The argument's name, for the message.
    kind : type or tuple of types
        What each value must be.
    described : str
        The kind in words (``"time response"``).

    Returns
    -------
    dict

    Raises
    ------
    ArgumentTypeError
        If ``value`` is not a mapping, a key is not a string or a value not
        of ``kind``.
    ArgumentError
        If it is empty.

    Examples
    --------
    >>> check_named({"a": 1.0}, "gains", float, "number")
    {'a': 1.0}
    >>> check_named([1.0], "gains", float, "number")
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentTypeError: gains must be a dict of name to number, got list
    """  # noqa: E501
    if not isinstance(value, Mapping):
        raise ArgumentTypeError(
            f"{name} must be a dict of name to {described}, got {type(value).__name__}"
        )
    if not value:
        raise ArgumentError(f"{name} is empty; give at least one name: {described}")
    check_names(value, f"the names of {name}")
    for key, item in value.items():
        if not isinstance(item, kind):
            raise ArgumentTypeError(
                f"{name}[{key!r}] must be a {described}, got {type(item).__name__}"
            )
    return dict(value)


def check_sequence_of(value, name: str, kind: type, described: str) -> list:
    """Check a non-empty sequence (list, tuple) of objects of one kind.

    Parameters
    ----------
    value : object
        The argument as given: a list or a tuple is expected.
    name : str
        The argument's name, for the message.
    kind : type
        What each item must be.
    described : str
        The kind in words.

    Returns
    -------
    list
        The items, in their order.

    Raises
    ------
    ArgumentTypeError
        If ``value`` is a single object, a string or a mapping, or an item is
        not of ``kind``.
    ArgumentError
        If it is empty.

    Examples
    --------
    >>> check_sequence_of((1.0, 2.0), "times", float, "number")
    [1.0, 2.0]
    >>> check_sequence_of(1.0, "times", float, "number")
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentTypeError: times must be a list of number, got float (wrap one in a list: [value])
    """  # noqa: E501
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Sequence):
        raise ArgumentTypeError(
            f"{name} must be a list of {described}, got {type(value).__name__} "
            "(wrap one in a list: [value])"
        )
    if not value:
        raise ArgumentError(f"{name} is empty; give at least one {described}")
    for i, item in enumerate(value):
        if not isinstance(item, kind):
            raise ArgumentTypeError(
                f"{name}[{i}] must be a {described}, got {type(item).__name__} {item!r}"
            )
    return list(value)


def check_window(
    t_transient: float, t_final: float | None
) -> tuple[float, float | None]:
    """Check the steady-state window ``[t_transient, t_final]`` of the metrics.

    Parameters
    ----------
    t_transient : float
        Its start.
    t_final : float or None
        The intended final time (None: the end of the response).

    Returns
    -------
    tuple of float

    Raises
    ------
    ArgumentTypeError, ArgumentError
        If one is not a finite real number, or the window ends before it
        starts.

    Examples
    --------
    >>> check_window(5, 10)
    (5.0, 10.0)
    >>> check_window(5, 2)
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: the window ends before it starts: t_final = 2 < t_transient = 5; choose t_transient <= t_final
    """  # noqa: E501
    t_transient = check_real(t_transient, "t_transient")
    if t_final is None:
        return t_transient, None
    t_final = check_real(t_final, "t_final")
    if t_final < t_transient:
        raise ArgumentError(
            f"the window ends before it starts: t_final = {t_final:g} < "
            f"t_transient = {t_transient:g}; choose t_transient <= t_final"
        )
    return t_transient, t_final


def _pair(value, name: str, described: str) -> tuple:
    """``value`` as a 2-tuple, or the error naming what the pair holds."""
    if isinstance(value, str | bytes | Mapping) or not isinstance(
        value, Sequence | np.ndarray
    ):
        raise ArgumentTypeError(
            f"{name} must be a pair {described}, got {type(value).__name__} {value!r}"
        )
    if len(value) != 2:
        raise ArgumentError(
            f"{name} must be a pair {described}, got {len(value)} values"
        )
    return tuple(value)


def check_rise_limits(rise_limits) -> tuple[float, float]:
    """Check rise-time limits: two fractions ``0 <= low < high <= 1``.

    Parameters
    ----------
    rise_limits : sequence of two real numbers

    Returns
    -------
    tuple of float
        ``(low, high)``, the fractions of the final value between which the
        rise time is measured.

    Raises
    ------
    ArgumentTypeError
        If it is not a pair of real numbers.
    ArgumentError
        If the limits are not finite, outside ``[0, 1]`` or not increasing.

    Examples
    --------
    >>> check_rise_limits([0.1, 0.9])
    (0.1, 0.9)
    >>> check_rise_limits((0.9, 0.1))
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: rise_limits must increase (low < high), got (0.9, 0.1); give them as (0.1, 0.9)
    """  # noqa: E501
    pair = _pair(
        rise_limits, "rise_limits", "(low, high) of fractions of the final value"
    )
    low, high = (check_real(v, "rise_limits", low=0, high=1) for v in pair)
    if low == high:
        raise ArgumentError(
            f"rise_limits are equal ({low:g}, {high:g}): the rise time would be 0; "
            "give two different fractions of the final value, e.g. (0.1, 0.9)"
        )
    if low > high:
        raise ArgumentError(
            f"rise_limits must increase (low < high), got ({low:g}, {high:g}); "
            f"give them as ({min(low, high):g}, {max(low, high):g})"
        )
    return low, high


def check_study(controllers, scenarios, plant, samples_per_second, responses, kind):
    """Check the arguments of :func:`~zdcontrol.compare` before anything runs.

    Parameters
    ----------
    controllers : object
        A non-empty dict of name to python-control block.
    scenarios : object
        A non-empty list of ``kind``.
    plant : object
        A :class:`~zdcontrol.model.base.Model`.
    samples_per_second : object
        A finite real number > 0.
    responses : object
        None or a dict to fill.
    kind : type
        The scenario class.

    Returns
    -------
    tuple
        ``(controllers, scenarios, samples_per_second)`` as a dict, a list
        and a float.

    Raises
    ------
    ArgumentTypeError, ArgumentError
        For the first argument that is not as described.
    """
    controllers = check_named(
        controllers, "controllers", ct.InputOutputSystem, "python-control block"
    )
    scenarios = check_sequence_of(scenarios, "scenarios", kind, kind.__name__)
    if not isinstance(plant, Model):
        raise ArgumentTypeError(
            f"plant must be a zdcontrol model (an AffineSystem, a plant of "
            f"zd.plants, a robot), got {type(plant).__name__}"
        )
    rate = check_real(samples_per_second, "samples_per_second", low=0, low_open=True)
    if responses is not None and not isinstance(responses, dict):
        raise ArgumentTypeError(
            f"responses must be None or a dict to fill, got {type(responses).__name__}"
        )
    return controllers, scenarios, rate


def check_size(value, name: str) -> tuple[float, float]:
    """Check a figure size: two finite real numbers > 0 (inches).

    Parameters
    ----------
    value : object
    name : str
        The argument's name, for the message.

    Returns
    -------
    tuple of float
        ``(width, height)`` in inches, as matplotlib's ``figsize`` takes it.

    Raises
    ------
    ArgumentTypeError
        If it is not a pair of real numbers.
    ArgumentError
        If a number is not finite and > 0.

    Examples
    --------
    >>> check_size([8, 3.5], "figsize")
    (8.0, 3.5)
    >>> check_size((0, 3), "figsize")
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: figsize[0] must be > 0, got 0
    """
    pair = _pair(value, name, "(width, height) in inches")
    width, height = (
        check_real(v, f"{name}[{i}]", low=0, low_open=True) for i, v in enumerate(pair)
    )
    return width, height
