"""The figures of a comparative study: :func:`overlay_plot`.

One figure per scenario: each controller's output over the desired path, its
tracking error and its control input, with the signal names in mathtext.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

import control as ct
import numpy as np

from .checks import check_named
from .metrics import _signal

__all__ = ["overlay_plot"]


def overlay_plot(
    responses: Mapping[str, ct.TimeResponseData | None],
    scenario,
    notes: Mapping[str, str] | None = None,
    controls: Sequence[str] | None = None,
):
    """One figure per scenario: output, tracking error and input of every run.

    Parameters
    ----------
    responses : mapping of str to control.TimeResponseData or None
        Controller name to its response; None (a run that did not finish, or
        one left out) is not drawn.
    scenario : Scenario or str
        The scenario (or its name), for the title.
    notes : mapping of str to str, optional
        Controller name to a note listed under the title (for example
        ``"singular at t = 0"``); a controller with a note is not drawn.
    controls : sequence of str, optional
        For responses of a loop with several outputs (errors ``e1 .. ep``):
        the command names (default: the ``p`` loop outputs after ``ep``, the
        commands of a square plant); input ``j`` is drawn under output
        ``j``, and any inputs beyond the ``p``-th under the last output.

    Returns
    -------
    matplotlib.figure.Figure
        Three stacked axes sharing the time axis: ``y`` with the desired
        path, ``|e|`` on a log scale (floored at 1e-12), and the controller's
        command ``u`` (before any actuator block); for several outputs, one
        such column per output.

    Raises
    ------
    ArgumentTypeError, ArgumentError
        If ``responses`` is not a non-empty dict of name to response (or
        None).

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> t = np.linspace(0, 1, 11)
    >>> resp = ct.TimeResponseData(t, np.vstack([t, t, 0 * t + 1e-3, -t]),
    ...                            output_labels=["y", "yd", "e", "u"], issiso=False)
    >>> fig = overlay_plot({"demo": resp}, "ramp")
    >>> [ax.get_ylabel()[:6] for ax in fig.axes]
    ['output', 'tracki', 'contro']
    """
    from matplotlib.figure import Figure

    responses = check_named(
        responses, "responses", ct.TimeResponseData | type(None), "response or None"
    )
    notes = dict(notes or {})
    name = getattr(scenario, "name", str(scenario))
    text = getattr(scenario, "description", "")
    drawn = {c: r for c, r in responses.items() if r is not None and c not in notes}
    first = next(iter(drawn.values()), None)
    labels = [] if first is None else list(first.output_labels)
    p = 1
    while f"e{p + 1}" in labels:
        p += 1
    if "e1" not in labels:
        p = 0
    fig = Figure(figsize=(8 if p < 2 else 5 * p, 8), layout="constrained")
    axes = np.asarray(fig.subplots(3, max(p, 1), sharex=True, squeeze=False))
    columns = [("y", "yd", "e", "u")] if p == 0 else _mimo_signals(labels, p, controls)
    for col, (y, yd, e, u) in enumerate(columns):
        ax_y, ax_e, ax_u = axes[:, col]
        for k, (cname, resp) in enumerate(drawn.items()):
            t = resp.time
            if k == 0:
                desired = f"desired {_tex(yd)}"
                ax_y.plot(t, _signal(resp, yd), "k--", lw=1.5, label=desired)
            (line,) = ax_y.plot(t, _signal(resp, y), lw=1.2, label=cname)
            color = line.get_color()
            err = np.maximum(np.abs(_signal(resp, e)), 1e-12)
            ax_e.semilogy(t, err, lw=1.2, color=color)
            for name_u in u if isinstance(u, list) else [u]:
                ax_u.plot(t, _signal(resp, name_u), lw=1.2, color=color)
        error = f"tracking error ${_tex(e, dollars=False)}$"
        if p == 0:
            ax_y.set_ylabel("output $y$ (rad)")
            ax_e.set_ylabel(f"{error} (rad)")
            ax_u.set_ylabel("controller command $u$ (V)")
        else:
            ax_y.set_ylabel(f"output {_tex(y)}")
            ax_e.set_ylabel(error)
            ax_u.set_ylabel("command " + ", ".join(_tex(c) for c in u))
        ax_u.set_xlabel("time $t$ (s)")
        for ax in (ax_y, ax_e, ax_u):
            ax.grid(True, alpha=0.3)
        if drawn:
            ax_y.legend(loc="best", fontsize="small")
    title = text or f"scenario {name}"
    if notes:
        title += "\nnot drawn: " + "; ".join(f"{c} ({n})" for c, n in notes.items())
    fig.suptitle(title)
    return fig


#: Signal names spelled as Greek letters in the labels (``tau1`` is tau_1).
_GREEK = frozenset(
    "alpha beta gamma delta epsilon eta theta lambda mu nu xi rho sigma tau phi "
    "chi psi omega".split()
)


def _tex(name: str, *, dollars: bool = True) -> str:
    """A signal name in mathtext: ``yd1`` is y_{1d}, ``tau2`` is tau_2.

    An error ``e`` or ``e<i>`` reads ``|e_i| = |y_i - y_{id}|``
    (``dollars=False`` gives the formula without its dollar signs). Names of
    another shape are returned as they are.
    """
    match = re.fullmatch(r"([A-Za-z]+?)(d?)(\d*)", name)
    if match is None:
        return name
    base, desired, index = match.groups()
    if base == "e" and not desired:
        inner = f"|{_symbol('e', index)}| = |{_symbol('y', index)} - "
        inner += f"{_symbol('y', index + 'd')}|"
    else:
        inner = _symbol(base, index + desired)
    return f"${inner}$" if dollars else inner


def _symbol(base: str, sub: str) -> str:
    if base in _GREEK:
        base = "\\" + base
    elif len(base) > 1:
        base = f"\\mathrm{{{base}}}"
    return f"{base}_{{{sub}}}" if sub else base


def _mimo_signals(labels: list[str], p: int, controls) -> list[tuple]:
    """Per output ``i``: its name, ``yd<i>``, ``e<i>`` and the commands drawn."""
    yd_at = labels.index("yd1")
    outputs = labels[yd_at - p : yd_at]
    commands = list(controls) if controls else labels[yd_at + 2 * p : yd_at + 3 * p]
    return [
        (outputs[i - 1], f"yd{i}", f"e{i}", _commands(commands, i, p))
        for i in range(1, p + 1)
    ]


def _commands(commands: list[str], i: int, p: int) -> list[str]:
    return commands[i - 1 : i] if i < p else commands[p - 1 :]
