"""Argument checks shared by the public API.

Every public function checks its arguments with these helpers, so that a bad
value is refused with the same kind of error and message everywhere: a wrong
type is an :class:`~zdcontrol.exceptions.ArgumentTypeError` (a ``TypeError``),
a value of the right type that cannot be used (NaN, inf, complex, out of
range, unknown option) is an :class:`~zdcontrol.exceptions.ArgumentError` (a
``ValueError``). Messages name the argument, what was given and what is
accepted.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping

import numpy as np

from ..exceptions import ArgumentError, ArgumentTypeError

__all__ = [
    "check_choice",
    "check_int",
    "check_mapping",
    "check_names",
    "check_real",
    "check_real_array",
    "has_bool",
    "override_values",
]


def _is_real_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def check_real(
    value,
    name: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    allow_inf: bool = False,
) -> float:
    """Return ``value`` as a float after checking it is a real number in range.

    Parameters
    ----------
    value : object
        The argument as given (Python or numpy real scalar; ``bool``, strings,
        complex numbers and arrays are refused).
    name : str
        The argument's name, for the message.
    low, high : float, optional
        Bounds (inclusive unless ``low_open``/``high_open``).
    low_open, high_open : bool, default False
        Make the matching bound strict.
    allow_inf : bool, default False
        Accept ``+inf``/``-inf`` (NaN is always refused).

    Returns
    -------
    float

    Raises
    ------
    ArgumentTypeError
        If ``value`` is not a real number.
    ArgumentError
        If it is NaN, infinite (unless allowed) or out of range.

    Examples
    --------
    >>> check_real(1e-8, "rtol", low=0, low_open=True)
    1e-08
    >>> check_real(float("nan"), "rtol", low=0, low_open=True)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: rtol ... got nan ...; pass a finite number > 0
    >>> check_real("55", "lambda")
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentTypeError: lambda must be a real number, got str '55'
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if not _is_real_number(value):
        raise ArgumentTypeError(
            f"{name} must be a real number, got {type(value).__name__} {value!r}"
        )
    try:
        number = float(value)
    except OverflowError:
        raise ArgumentError(
            f"{name} is beyond the range of double-precision numbers (magnitude "
            "at most 1.8e308); give a value in range (or rescale the units)"
        ) from None
    if math.isnan(number) or (math.isinf(number) and not allow_inf):
        bounds = [
            f"{'>' if low_open else '>='} {low:g}" if low is not None else "",
            f"{'<' if high_open else '<='} {high:g}" if high is not None else "",
        ]
        wanted = " and ".join(b for b in bounds if b)
        raise ArgumentError(
            f"{name} must be a finite real number, got {number!r} (a NaN or an "
            f"infinity, often a failed computation upstream); pass a finite "
            f"number{' ' + wanted if wanted else ''}"
        )
    if low is not None and (number < low or (low_open and number == low)):
        sign = ">" if low_open else ">="
        raise ArgumentError(f"{name} must be {sign} {low:g}, got {number:g}")
    if high is not None and (number > high or (high_open and number == high)):
        sign = "<" if high_open else "<="
        raise ArgumentError(f"{name} must be {sign} {high:g}, got {number:g}")
    return number


def check_int(value, name: str, *, low: int | None = None) -> int:
    """Return ``value`` as an int after checking it is an integer ``>= low``.

    Parameters
    ----------
    value : object
        Python or numpy integer (``bool`` and floats are refused).
    name : str
        The argument's name, for the message.
    low : int, optional
        The smallest accepted value.

    Returns
    -------
    int
        ``value`` as a Python int.

    Raises
    ------
    ArgumentTypeError
        If ``value`` is not an integer.
    ArgumentError
        If it is below ``low``.

    Examples
    --------
    >>> check_int(4, "order", low=0)
    4
    >>> check_int(True, "order")
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentTypeError: order must be an integer, got bool True
    """
    if isinstance(value, bool | np.bool_) or not isinstance(
        value, numbers.Integral | np.integer
    ):
        raise ArgumentTypeError(
            f"{name} must be an integer, got {type(value).__name__} {value!r}"
        )
    number = int(value)
    if low is not None and number < low:
        raise ArgumentError(f"{name} must be >= {low}, got {number}")
    return number


def check_choice(value, name: str, options: Iterable[str]) -> str:
    """Check that ``value`` is one of the option strings.

    Parameters
    ----------
    value : object
        The argument as given.
    name : str
        The argument's name, for the message.
    options : iterable of str
        The accepted strings.

    Returns
    -------
    str
        ``value``, one of ``options``.

    Raises
    ------
    ArgumentTypeError
        If ``value`` is not a string.
    ArgumentError
        If it is not one of ``options``.

    Examples
    --------
    >>> check_choice("LSODA", "method", ["LSODA", "RK45"])
    'LSODA'
    >>> check_choice("lsoda", "method", ["LSODA", "RK45"])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: unknown method 'lsoda'; choose one of ...
    """
    options = list(options)
    if not isinstance(value, str):
        raise ArgumentTypeError(
            f"{name} must be a string, one of {options}, got "
            f"{type(value).__name__} {value!r}"
        )
    if value not in options:
        raise ArgumentError(f"unknown {name} {value!r}; choose one of {options}")
    return value


def has_bool(value) -> bool:
    """Whether ``value`` is, or holds, a boolean (Python's, numpy's, pandas').

    Parameters
    ----------
    value : object
        A number, a sequence or an array.

    Returns
    -------
    bool

    Examples
    --------
    >>> has_bool([0.0, True]), has_bool(np.zeros(3)), has_bool(np.array([True]))
    (True, False, True)
    """
    if isinstance(value, bool | np.bool_):
        return True
    if isinstance(value, list | tuple):
        return any(has_bool(v) for v in value)
    dtype = getattr(value, "dtype", None)
    if dtype is None:
        return False
    if dtype.kind == "b":
        return True
    if not isinstance(dtype, np.dtype):  # an extension dtype (pandas')
        return str(dtype) == "boolean"
    if dtype.kind == "O":
        return any(isinstance(v, bool | np.bool_) for v in np.ravel(np.asarray(value)))
    return False


def check_real_array(
    value, name: str, *, ndim: int | None = None, allow_inf: bool = False
) -> np.ndarray:
    """Return ``value`` as a float array after checking it is real and finite.

    Parameters
    ----------
    value : array_like
        Numbers (no strings, booleans, complex values or ``None``).
    name : str
        The argument's name, for the message.
    ndim : int, optional
        The required number of dimensions.
    allow_inf : bool, default False
        Accept infinite entries (NaN is always refused).

    Returns
    -------
    numpy.ndarray
        A float copy.

    Raises
    ------
    ArgumentTypeError
        If ``value`` does not convert to a real numeric array.
    ArgumentError
        If it has the wrong dimension or a NaN/inf entry.

    Examples
    --------
    >>> check_real_array([0, 1, 2], "timepts", ndim=1)
    array([0., 1., 2.])
    >>> check_real_array([True, 0.0, 0.0], "x0")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentTypeError: x0 must be real numbers, not booleans ...
    >>> check_real_array([0, float("nan")], "timepts")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: timepts has 1 NaN or infinite entries ...
    """
    if has_bool(value):
        raise ArgumentTypeError(
            f"{name} must be real numbers, not booleans (True/False would be read "
            "as 1/0); give floats"
        )
    try:
        raw = np.asarray(value)
    except Exception as exc:
        raise ArgumentTypeError(
            f"{name} must be an array of real numbers, got {type(value).__name__}"
        ) from exc
    if raw.dtype.kind not in "iuf":
        raise ArgumentTypeError(
            f"{name} must be an array of real numbers, got {type(value).__name__}"
            f" of dtype {raw.dtype}"
        )
    array = raw.astype(float)
    if ndim is not None and array.ndim != ndim:
        raise ArgumentError(
            f"{name} must have {ndim} dimension(s), got shape {array.shape}"
        )
    bad = np.isnan(array) if allow_inf else ~np.isfinite(array)
    if np.any(bad):
        first = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ArgumentError(
            f"{name} has {int(bad.sum())} NaN or infinite entries (first at index "
            f"{first})"
        )
    return array


def check_names(names: Iterable, what: str) -> None:
    """Check that every name is a string.

    The one check (and message) for names given by the user: dict keys,
    joint names, the names of a mapping of results.

    Parameters
    ----------
    names : iterable
        The names as given.
    what : str
        What the names are, for the message (``"the params keys"``).

    Raises
    ------
    ArgumentTypeError
        For a name that is not a string.

    Examples
    --------
    >>> check_names(["K_s", "J_h"], "the params keys")
    >>> check_names(["K_s", 2], "the params keys")
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentTypeError: the params keys must be strings, got int 2
    """
    for name in names:
        if not isinstance(name, str):
            raise ArgumentTypeError(
                f"{what} must be strings, got {type(name).__name__} {name!r}"
            )


def check_mapping(value, name: str, *, allowed: Iterable[str] | None = None) -> dict:
    """Check that ``value`` is a mapping with string keys from ``allowed``.

    Parameters
    ----------
    value : object
        The argument as given; ``None`` gives ``{}``.
    name : str
        The argument's name, for the message.
    allowed : iterable of str, optional
        The accepted keys; any other key is an error naming them.

    Returns
    -------
    dict
        A shallow copy.

    Raises
    ------
    ArgumentTypeError
        If ``value`` is not a mapping or a key is not a string.
    ArgumentError
        For a key outside ``allowed``.

    Examples
    --------
    >>> check_mapping({"K_s": 1.5}, "params", allowed=["K_s", "J_h"])
    {'K_s': 1.5}
    >>> check_mapping({"Ks": 1.5}, "params", allowed=["K_s"])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: unknown name 'Ks' in params; ...
    """
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ArgumentTypeError(
            f"{name} must be a dict (name -> value), got {type(value).__name__}"
        )
    result = dict(value)
    check_names(result, f"the keys of {name}")
    if allowed is not None:
        known = sorted(set(allowed))
        for key in result:
            if key not in known:
                raise ArgumentError(
                    f"unknown name {key!r} in {name}; the known names are {known}"
                )
    return result


def override_values(defaults: Mapping[str, float], overrides, what: str) -> dict:
    """Return ``defaults`` with some values replaced by name.

    The one place where parameter values are overridden by name (models,
    plants, compiled loops).

    Parameters
    ----------
    defaults : mapping of str to float
        The known names and their default values, in order.
    overrides : mapping or None
        Name (a string, or an object with a ``name`` such as a sympy symbol)
        to new value; every value must be a finite real number.
    what : str
        What the names belong to, for the message (``"the parameters of
        plant"``).

    Returns
    -------
    dict of str to float
        Every name of ``defaults``, in order, with its value.

    Raises
    ------
    ArgumentTypeError
        If ``overrides`` is not a mapping or a value is not a real number.
    ArgumentError
        For an unknown name or a NaN/inf value.

    Examples
    --------
    >>> override_values({"a": 1.0, "b": 2.0}, {"b": 3}, "the parameters")
    {'a': 1.0, 'b': 3.0}
    >>> override_values({"a": 1.0}, {"c": 3}, "the parameters")
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: unknown name 'c' in the parameters; known: ['a']
    """
    values = {str(k): float(v) for k, v in defaults.items()}
    if overrides is None:
        return values
    if not isinstance(overrides, Mapping):
        raise ArgumentTypeError(
            f"overrides of {what} must be a dict (name -> value), got "
            f"{type(overrides).__name__}"
        )
    check_names([getattr(k, "name", k) for k in overrides], f"the names in {what}")
    for key, value in overrides.items():
        name = getattr(key, "name", key)
        if name not in values:
            raise ArgumentError(
                f"unknown name {name!r} in {what}; known: {sorted(values)}"
            )
        values[name] = check_real(value, f"{name} (in {what})")
    return values
