"""Sliders in a live notebook, a static panel everywhere else: :func:`explore`."""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable, Mapping, Sequence

from ..base.validation import check_int
from ..exceptions import ArgumentError, ArgumentTypeError
from .checks import check_size

__all__ = ["WIDGETS_VARIABLE", "explore"]

#: Environment variable that turns the sliders off (``"off"``): the test
#: suite, the notebooks' refresh script and the documentation build set it,
#: so the stored outputs and the pages show the static panel.
WIDGETS_VARIABLE = "ZDCONTROL_WIDGETS"


def _widgets_wanted(interactive: bool | None) -> bool:
    if interactive is not None:
        return interactive
    if os.environ.get(WIDGETS_VARIABLE, "").lower() == "off":
        return False
    try:
        import ipywidgets  # noqa: F401
    except ImportError:
        return False
    return True


def _check(draw, controls, static):
    if not callable(draw):
        raise ArgumentTypeError(f"draw must be a function, got {type(draw).__name__}")
    if not isinstance(controls, Mapping) or not controls:
        raise ArgumentTypeError(
            "controls must be a non-empty mapping of parameter name to its values, "
            'for instance {"lam": [2, 5, 10]}'
        )
    accepted = inspect.signature(draw).parameters
    for name, values in controls.items():
        if name not in accepted or name == next(iter(accepted)):
            raise ArgumentError(
                f"draw has no parameter {name!r} after its axes; its parameters are "
                f"{list(accepted)}"
            )
        if isinstance(values, str) or not isinstance(values, Sequence) or not values:
            raise ArgumentTypeError(
                f"controls[{name!r}] must be a non-empty sequence of values, "
                f"got {values!r}"
            )
    rows = [dict(r) for r in static] if static is not None else None
    if rows is None:
        names = list(controls)
        longest = max(len(controls[n]) for n in names)
        rows = [
            {n: controls[n][min(i, len(controls[n]) - 1)] for n in names}
            for i in range(min(longest, 3))
        ]
    for row in rows:
        unknown = set(row) - set(controls)
        if unknown:
            raise ArgumentError(
                f"static values {sorted(unknown)} are not controls; the controls are "
                f"{list(controls)}"
            )
    return rows


def _text(value) -> str:
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    return f"{value:g}" if number else str(value)


def explore(
    draw: Callable,
    controls: Mapping[str, Sequence],
    *,
    static: Sequence[Mapping] | None = None,
    interactive: bool | None = None,
    ncols: int = 3,
    panel_size: tuple[float, float] = (4.0, 3.0),
):
    """Draw a function of a few parameters with sliders, or for fixed values.

    In a live notebook with ipywidgets installed, one slider per control
    redraws ``draw`` as it moves. Everywhere else — no ipywidgets, the
    documentation build, the test suite and the notebooks' stored outputs
    (the environment variable ``ZDCONTROL_WIDGETS=off``) — the same function
    is drawn once per row of ``static``, side by side, with the values in each
    panel's title: a reader sees the effect of the parameter without a kernel.

    Parameters
    ----------
    draw : callable
        ``draw(ax, **values)`` draws on a :class:`matplotlib.axes.Axes`; its
        keyword parameters are the controls.
    controls : mapping of str to sequence
        Parameter name to the values its slider offers, in order.
    static : sequence of mapping, optional
        The values drawn without widgets, one panel each (missing names take
        their first control value); default: the first three values of the
        controls, side by side.
    interactive : bool, optional
        Force the sliders (True) or the static panel (False); default: the
        sliders when ipywidgets is installed and ``ZDCONTROL_WIDGETS`` is not
        ``off``.
    ncols : int, default 3
        Panels per row of the static figure.
    panel_size : (float, float), default (4, 3)
        Size of one panel (inches).

    Returns
    -------
    matplotlib.figure.Figure or ipywidgets.Widget
        The static figure, or the widget (display it as the cell's result).

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For a ``draw`` that is not a function, controls that are not a mapping
        of its parameter names to non-empty sequences, or static values that
        name no control.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 2, 50)
    >>> def decay(ax, lam=1.0):
    ...     ax.plot(t, np.exp(-lam * t))
    >>> fig = explore(decay, {"lam": [1.0, 2.0, 5.0]}, interactive=False)
    >>> [ax.get_title() for ax in fig.axes]
    ['lam = 1', 'lam = 2', 'lam = 5']
    """
    from matplotlib.figure import Figure

    rows = _check(draw, controls, static)
    ncols = check_int(ncols, "ncols", low=1)
    panel_size = check_size(panel_size, "panel_size")
    first = {n: v[0] for n, v in controls.items()}
    if _widgets_wanted(interactive):
        import ipywidgets
        from IPython.display import display

        def redraw(**values):
            panel = Figure(figsize=panel_size, layout="constrained")
            draw(panel.subplots(), **values)
            display(panel)  # Jupyter's inline formatter draws a Figure

        sliders = {
            name: ipywidgets.SelectionSlider(
                options=list(values), value=values[0], description=name
            )
            for name, values in controls.items()
        }
        return ipywidgets.interactive(redraw, **sliders)
    cols = min(ncols, len(rows))
    nrows = -(-len(rows) // cols)
    fig = Figure(
        figsize=(panel_size[0] * cols, panel_size[1] * nrows), layout="constrained"
    )
    axes = fig.subplots(nrows, cols, squeeze=False).ravel()
    for ax, row in zip(axes, rows, strict=False):
        values = first | row
        draw(ax, **values)
        ax.set_title(", ".join(f"{n} = {_text(v)}" for n, v in values.items()))
    for ax in axes[len(rows) :]:
        ax.set_visible(False)
    return fig
