"""The tables of a comparative study: :func:`step_table`, :func:`markdown_table`.

The ``control.step_info`` figures of the responses to a smooth step, and a
table as Markdown (for reports).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import control as ct
import numpy as np

from ..base.validation import check_int, check_real
from ..exceptions import ArgumentError, ArgumentTypeError, MissingDependencyError
from .checks import check_named, check_response, check_rise_limits
from .metrics import _signal

__all__ = ["markdown_table", "step_table"]


def _pandas():
    try:
        import pandas as pd
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingDependencyError(
            "comparison tables need pandas; install it with "
            "`pip install 'zdcontrol[tables]'`"
        ) from exc
    return pd


def step_table(
    responses: Mapping[str, ct.TimeResponseData],
    final_value: float,
    settling_threshold: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
):
    """``control.step_info`` figures of the responses to a step reference.

    The figures are computed by :func:`control.step_info` on the sampled
    output ``y`` (and, in the first row ``"reference"``, on the desired path
    itself: a smooth step has its own rise time, which bounds what any
    controller can reach).

    Parameters
    ----------
    responses : mapping of str to control.TimeResponseData
        Controller name to its response to the step scenario.
    final_value : float
        The step's final value (the amplitude of the smooth step).
    settling_threshold : float, default 0.02
        Settling band, relative to ``final_value``.
    rise_limits : tuple, default (0.1, 0.9)
        Rise-time limits, relative to ``final_value``.

    Returns
    -------
    pandas.DataFrame
        Columns ``controller, rise_time, settling_time, overshoot`` (in %),
        ``undershoot`` (in %), ``peak``, ``peak_time``,
        ``steady_state_error`` (``|y(T) - final_value|``).

    Raises
    ------
    ArgumentTypeError
        If ``responses`` is not a dict of name to response or a number is
        not a real number.
    ArgumentError
        If ``responses`` is empty or a response has no samples or no ``y``,
        ``final_value`` is zero or not finite, ``settling_threshold`` is not
        in ``(0, 1]`` or ``rise_limits`` are not ``0 <= low < high <= 1``.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> t = np.linspace(0, 20, 20001)
    >>> y = 1 - np.exp(-t)
    >>> resp = ct.TimeResponseData(t, np.vstack([y, y]), output_labels=["y", "yd"],
    ...                            issiso=False)
    >>> row = step_table({"first order": resp}, 1.0).iloc[1]  # ln 9, ln 50
    >>> float(round(row.rise_time, 2)), float(round(row.settling_time, 2))
    (2.2, 3.91)
    """
    pd = _pandas()
    responses = check_named(responses, "responses", ct.TimeResponseData, "response")
    for name, resp in responses.items():
        check_response(resp, f"responses[{name!r}]")
    final_value = check_real(final_value, "final_value")
    if final_value == 0:
        raise ArgumentError(
            "final_value must be non-zero (the limits and the band are fractions "
            "of it); give the step's final value"
        )
    settling_threshold = check_real(
        settling_threshold, "settling_threshold", low=0, low_open=True, high=1
    )
    rise_limits = check_rise_limits(rise_limits)
    curves = [(name, resp.time, _signal(resp, "y")) for name, resp in responses.items()]
    if curves:
        first = next(iter(responses.values()))
        curves.insert(0, ("reference", first.time, _signal(first, "yd")))
    rows = []
    for cname, t, y in curves:
        info = _step_info(y, t, final_value, settling_threshold, rise_limits)
        rows.append(
            {
                "controller": cname,
                "rise_time": float(info["RiseTime"]),
                "settling_time": float(info["SettlingTime"]),
                "overshoot": float(info["Overshoot"]),
                "undershoot": float(info["Undershoot"]),
                "peak": float(info["Peak"]),
                "peak_time": float(info["PeakTime"]),
                "steady_state_error": float(abs(y[-1] - final_value)),
            }
        )
    return pd.DataFrame(rows)


def _step_info(y, t, final_value, settling_threshold, rise_limits) -> dict:
    """:func:`control.step_info` on data, with ``inf`` for times never reached.

    python-control fails on a response that never reaches the upper rise
    limit and returns NaN for one that has not settled at the last sample.
    """
    sign = np.sign(final_value)
    if np.any(sign * (y - rise_limits[1] * final_value) >= 0):
        info = ct.step_info(
            y,
            t,
            final_output=final_value,
            SettlingTimeThreshold=settling_threshold,
            RiseTimeLimits=rise_limits,
        )
        # python-control reports an unsettled response as NaN.
        if math.isnan(info["SettlingTime"]):
            info["SettlingTime"] = math.inf
        return info
    k = int(np.argmax(np.abs(y)))
    return {
        "RiseTime": math.inf,
        "SettlingTime": math.inf,
        "Overshoot": 0.0,
        "Undershoot": max(0.0, -100.0 * float(np.min(sign * y)) / abs(final_value)),
        "Peak": float(abs(y[k])),
        "PeakTime": float(t[k]),
    }


def markdown_table(table, digits: int = 4) -> str:
    """A table as Markdown, floats with ``digits`` significant digits.

    Parameters
    ----------
    table : pandas.DataFrame
        The table (e.g. from :func:`compare` or :func:`step_table`).
    digits : int, default 4
        Significant digits of the floats; NaN is written ``nan``.

    Returns
    -------
    str
        A header row, a separator row and one row per record.

    Raises
    ------
    ArgumentTypeError, ArgumentError
        If ``table`` is not a DataFrame or ``digits`` not an integer >= 1.

    Examples
    --------
    >>> import pandas as pd
    >>> print(markdown_table(pd.DataFrame({"name": ["a"], "x": [1 / 3]}), 2))
    | name | x |
    |---|---|
    | a | 0.33 |
    """
    if not hasattr(table, "columns") or not hasattr(table, "itertuples"):
        raise ArgumentTypeError(
            f"table must be a pandas DataFrame, got {type(table).__name__}"
        )
    digits = check_int(digits, "digits", low=1)
    cols = list(table.columns)

    def fmt(v):
        if isinstance(v, float | np.floating):
            return "nan" if math.isnan(v) else f"{v:.{digits}g}"
        return str(v)

    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for rec in table.itertuples(index=False):
        lines.append("| " + " | ".join(fmt(v) for v in rec) + " |")
    return "\n".join(lines)
