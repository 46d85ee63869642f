"""Paper-style figures of the reproduction, on :class:`matplotlib.figure.Figure`.

Each ``figure*`` function takes the runs and numbers that
:func:`~zdcontrol.paper.reproduce` collected for one figure and returns a
:class:`matplotlib.figure.Figure` (no pyplot state, no backend chosen) with
sub-panels labelled (a), (b), ... as in the paper: actual (red, solid) versus
desired (blue, dashed) output, control input, tracking error and log10 of the
residual. Infeasible intervals of a path are shaded grey.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import matplotlib
import matplotlib.cm
import matplotlib.colors
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, SymmetricalLogLocator

from ..base.files import OutputDirectory, output_directory
from .analysis import path_function

__all__ = [
    "DPI",
    "FIGURE_MAKERS",
    "figure_convergence",
    "figure_linear",
    "figure_zd_failure",
    "figure_zgd",
    "save",
]

#: Resolution of the written figures (the paper's figures are 14-15 in wide:
#: 1260-1350 pixels).
DPI = 90

_ACTUAL = {"color": "tab:red", "lw": 1.4}
_DESIRED = {"color": "tab:blue", "ls": "--", "lw": 1.4}
_FLOOR = 1e-16


#: Margins of every figure in inches: left, right, bottom, top (suptitle and
#: panel titles), and the gaps between columns and rows. Fixed margins instead
#: of a layout engine: the layout's extra passes over every text were a third
#: of the cost of writing a figure.
_MARGINS = (0.8, 0.2, 0.55, 0.75, 1.05, 0.8)


def _panels(width: float, height: float, rows: int, cols: int):
    """A figure of ``rows x cols`` panels with the fixed :data:`_MARGINS`."""
    left, right, bottom, top, wgap, hgap = _MARGINS
    fig = Figure(figsize=(width, height))
    axes_w = (width - left - right - (cols - 1) * wgap) / cols
    axes_h = (height - bottom - top - (rows - 1) * hgap) / rows
    axes = fig.subplots(
        rows,
        cols,
        squeeze=False,
        gridspec_kw={
            "left": left / width,
            "right": 1 - right / width,
            "bottom": bottom / height,
            "top": 1 - top / height,
            "wspace": wgap / axes_w,
            "hspace": hgap / axes_h,
        },
    )
    return fig, axes


def _name(scenario) -> str:
    """ "Figure 3" for the scenario keyed ``figure3``: no internal key in a title."""
    return scenario.key.replace("figure", "Figure ")


def _titled(fig: Figure, scenario, detail: str = "") -> Figure:
    """``fig``, titled by the scenario's figure, title and ``detail`` (if any)."""
    title = f"{_name(scenario)}: {_math(scenario.title)}"
    fig.suptitle(f"{title} ({detail})" if detail else title)
    return fig


def _math(text: str) -> str:
    """The scenarios' plain names in mathtext: ``y1d,s1`` is y_{1d,s1}.

    Equations of the outputs (``y2 = x1^2 + x3^2``) become one formula.
    """
    text = re.sub(r"\by(\d)d,s(\d)\b", r"$y_{\1d,s\2}$", text)

    def formula(match: re.Match) -> str:
        return "$" + re.sub(r"([xy])(\d)", r"\1_\2", match.group(0)) + "$"

    return re.sub(r"\b[xy]\d(?:\^2)?(?: [=+] [xy]\d(?:\^2)?)*", formula, text)


def _symlog(ax, linthresh: float = 1.0) -> None:
    """A symlog y axis with ticks at 1, 2, 5 per decade, printed as numbers."""
    ax.set_yscale("symlog", linthresh=linthresh)
    ax.yaxis.set_major_locator(
        SymmetricalLogLocator(base=10, linthresh=linthresh, subs=(1.0, 2.0, 5.0))
    )
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))


def _panel(ax, letter: str, title: str, ylabel: str, xlabel: str = "$t$ (s)"):
    ax.set_title(f"({letter}) {title}", fontsize=10, loc="left")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def _log_residual(ax, run, tol=None, label=None, **style):
    res = np.maximum(np.abs(run.signals["e"]), _FLOOR)
    ax.plot(run.time, np.log10(res), label=label or run.label, **(style or _ACTUAL))
    if tol is not None:
        ax.axhline(np.log10(tol), color="k", ls=":", lw=1, label=f"|e| = {tol:g}")


def _shade(ax, feasibility, label=True):
    for i, (a, b) in enumerate(feasibility["infeasible_intervals"]):
        ax.axvspan(
            a,
            b,
            color="0.85",
            zorder=0,
            label="path below the range of $y_2$" if (label and i == 0) else None,
        )


def _nonlinear_output_and_input(a, b, run, sc, tt, yd, law: str, ylim=None) -> None:
    """Panels (a) ``y2`` against the desired path and (b) the input, of one run."""
    a.plot(
        run.time, run.signals["y"], label=f"$y_2 = x_1^2 + x_3^2$ ({law})", **_ACTUAL
    )
    a.plot(tt, yd, label=f"desired {_math(sc.path_name)}", **_DESIRED)
    _stop_marker(a, run)
    if ylim is not None:
        a.set_ylim(*ylim)
    _panel(a, "a", "actual $y_2$ and desired path", "$y_2$ (rad$^2$)")
    a.legend(fontsize=8)
    b.plot(run.time, run.signals["u"], label=f"$u$ ({law})", **_ACTUAL)
    _stop_marker(b, run)
    _symlog(b)
    _panel(b, "b", "control input (symlog scale)", "$u$ (V)")
    b.legend(fontsize=8)


def _stop_marker(ax, run):
    if not run.outcome.ok:
        ax.axvline(
            run.t_stop,
            color="k",
            ls="-.",
            lw=1,
            label=f"{run.status} at {run.t_stop:.3g} s",
        )


def figure_linear(data: dict) -> Figure:
    """Figures 3 and 5: ZD (a-d) and the GD comparison (e-f).

    Parameters
    ----------
    data : dict
        ``zd``, ``gd`` (:class:`~zdcontrol.paper.Run`) and ``scenario``.

    Returns
    -------
    matplotlib.figure.Figure
        ZD in panels (a)-(d) and GD in (e)-(f); the title gives lambda.

    Examples
    --------
    With one-second runs (the reproduction uses the whole horizon):

    >>> from zdcontrol.paper import SCENARIOS
    >>> from zdcontrol.paper import run_controller
    >>> sc = SCENARIOS["figure3"]
    >>> zd_run, gd_run = (run_controller(sc, s, horizon=1.0) for s in sc.controllers)
    >>> fig = figure_linear({"zd": zd_run, "gd": gd_run, "scenario": sc})
    >>> [ax.get_title(loc="left")[:3] for ax in fig.axes]
    ['(a)', '(b)', '(c)', '(d)', '(e)', '(f)']
    >>> fig.axes[0].get_title(loc="left")
    '(a) ZD: actual $y_1$ and desired path'
    """
    zd, gd, sc = data["zd"], data["gd"], data["scenario"]
    fig, axes = _panels(14, 7.5, 2, 3)
    a, b, c, d, e, f = axes.ravel()
    for ax, run, name in ((a, zd, "ZD"), (e, gd, "GD")):
        ax.plot(
            run.time, run.signals["y"], label=f"$y_1 = x_1 + x_3$ ({name})", **_ACTUAL
        )
        desired = f"desired {_math(sc.path_name)}"
        ax.plot(run.time, run.signals["yd"], label=desired, **_DESIRED)
        _panel(
            ax,
            "a" if name == "ZD" else "e",
            f"{name}: actual $y_1$ and desired path",
            "$y_1$ (rad)",
        )
        ax.legend(fontsize=8)
    b.plot(zd.time, zd.signals["u"], label="$u$ (ZD)", **_ACTUAL)
    _panel(b, "b", "ZD: control input", "$u$ (V)")
    b.legend(fontsize=8)
    for ax, run, letter in ((c, zd, "c"), (f, gd, "f")):
        ax.plot(
            run.time,
            run.signals["e"],
            label=f"$e = y_1 - y_{{1d}}$ ({run.label})",
            **_ACTUAL,
        )
        ax.axhline(0, color="k", lw=0.6)
        _panel(ax, letter, f"{run.label}: tracking error", "$e$ (rad)")
        ax.legend(fontsize=8)
    _log_residual(d, zd, sc.tol, label="ZD")
    _log_residual(d, gd, label="GD", color="tab:green", lw=1.0)
    d.axvline(sc.t_transient, color="0.5", ls="--", lw=1, label="end of transient")
    _panel(d, "d", "log of the residual $|e|$", r"$\log_{10}|e|$ ($e$ in rad)")
    d.legend(fontsize=8)
    return _titled(fig, sc, f"$\\lambda$ = {sc.controllers[0].lambdas:g}")


def figure_convergence(data: dict) -> Figure:
    """Figure 4: trajectories for lambda = 5 (a) and 10 (b), times (c, d).

    Parameters
    ----------
    data : dict
        ``runs`` (lambda -> list of runs), ``per_lambda`` and ``scenario``.

    Returns
    -------
    matplotlib.figure.Figure
        Trajectories in (a), (b) and convergence times in (c), (d).

    Examples
    --------
    One short run per lambda and made-up convergence times:

    >>> from zdcontrol.paper import SCENARIOS
    >>> from zdcontrol.paper import run_controller
    >>> sc = SCENARIOS["figure4"]
    >>> runs = {s.lambdas: [run_controller(sc, s, horizon=1.0)]
    ...         for s in sc.controllers}
    >>> per_lambda = {"5": {"convergence_times": [2.0, 2.5]},
    ...               "10": {"convergence_times": [1.0, 1.2]}}
    >>> fig = figure_convergence({"runs": runs, "per_lambda": per_lambda,
    ...                           "scenario": sc})
    >>> [ax.get_title(loc="left")[:3] for ax in fig.axes[:4]]
    ['(a)', '(b)', '(c)', '(d)']
    >>> fig.axes[4].get_ylabel()  # colour carries the initial state
    'initial hub angle $x_1(0)$ (rad)'
    >>> [t.get_text() for t in fig.axes[3].get_xticklabels()]
    ['$\\\\lambda$ = 5', '$\\\\lambda$ = 10']
    """
    sc, runs, per = data["scenario"], data["runs"], data["per_lambda"]
    fig, axes = _panels(12, 8, 2, 2)
    (a, b), (c, d) = axes
    cmap = matplotlib.colormaps["viridis"]
    starts = [run.signals["x1"][0] for lam_runs in runs.values() for run in lam_runs]
    norm = matplotlib.colors.Normalize(
        min(starts), max(max(starts), min(starts) + 1e-9)
    )
    for ax, (lam, lam_runs), letter in zip((a, b), runs.items(), "ab", strict=True):
        for run in lam_runs:
            ax.plot(
                run.time,
                run.signals["y"],
                color=cmap(norm(run.signals["x1"][0])),
                lw=0.9,
            )
        ref = lam_runs[0]
        ax.plot(
            ref.time,
            ref.signals["yd"],
            label=f"desired {_math(sc.path_name)}",
            color="k",
            ls="--",
            lw=1.6,
        )
        _panel(
            ax,
            letter,
            f"ZD, $\\lambda$ = {lam:g}: $y_1$ from {len(lam_runs)} initial states",
            "$y_1$ (rad)",
        )
        ax.legend(fontsize=8)
    for k, (lam, lam_runs) in enumerate(runs.items()):
        for run in lam_runs:
            c.plot(
                run.time,
                np.log10(np.maximum(np.abs(run.signals["e"]), _FLOOR)),
                color=f"C{k}",
                lw=0.7,
                alpha=0.7,
                label=f"$\\lambda$ = {lam:g}" if run is lam_runs[0] else None,
            )
    c.axhline(np.log10(sc.tol), color="k", ls=":", lw=1, label=f"|e| = {sc.tol:g}")
    _panel(c, "c", "log of the residual $|e|$", r"$\log_{10}|e|$ ($e$ in rad)")
    c.legend(fontsize=8)
    fig.colorbar(
        matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap),
        ax=[a, b],
        label="initial hub angle $x_1(0)$ (rad)",
    )
    labels = list(per)
    times = [per[k]["convergence_times"] for k in labels]
    d.boxplot(times)
    d.set_xticks(range(1, len(labels) + 1), [f"$\\lambda$ = {k}" for k in labels])
    for i, ts in enumerate(times, start=1):
        d.plot(
            np.full(len(ts), i) + np.linspace(-0.08, 0.08, len(ts)),
            ts,
            "o",
            ms=3,
            alpha=0.6,
        )
    d.set_title(
        f"(d) convergence time ($|e| \\leq$ {sc.tol:g} from then on)",
        fontsize=10,
        loc="left",
    )
    d.set_ylabel("convergence time (s)")
    d.grid(True, alpha=0.3)
    return _titled(fig, sc)


def figure_zd_failure(data: dict) -> Figure:
    """Figure 6: ZD on the nonlinear output until it fails.

    Parameters
    ----------
    data : dict
        ``zd`` (run), ``scenario`` and ``feasibility``.

    Returns
    -------
    matplotlib.figure.Figure
        Output, input and distance to the DBZ set, side by side.

    Examples
    --------
    >>> import warnings
    >>> from zdcontrol.paper import SCENARIOS, infeasible_intervals
    >>> from zdcontrol.paper import run_controller
    >>> sc = SCENARIOS["figure6"]
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")
    ...     run = run_controller(sc, sc.controllers[0], horizon=1.0)
    >>> intervals = infeasible_intervals(sc.path, sc.horizon)
    >>> feasibility = {"infeasible_intervals": intervals}
    >>> feasibility["infeasible_intervals"][0]
    (2.5, 7.5)
    >>> fig = figure_zd_failure({"zd": run, "scenario": sc,
    ...                          "feasibility": feasibility})
    >>> [ax.get_title(loc="left")[:3] for ax in fig.axes]
    ['(a)', '(b)', '(c)']
    """
    run, sc, feas = data["zd"], data["scenario"], data["feasibility"]
    fig, axes = _panels(15, 4.5, 1, 3)
    a, b, c = axes[0]
    t_end = min(sc.horizon, max(run.t_stop * 2.5, 8.0))
    tt = np.linspace(0, t_end, 1001)
    yd = path_function(sc.path)[0](tt)
    _shade(
        a,
        {
            "infeasible_intervals": [
                iv for iv in feas["infeasible_intervals"] if iv[0] < t_end
            ]
        },
    )
    _nonlinear_output_and_input(a, b, run, sc, tt, yd, "ZD")
    diff = np.maximum(np.abs(run.signals["x1"] - run.signals["x3"]), _FLOOR)
    c.semilogy(
        run.time, diff, label="$|x_1 - x_3|$ ($a(x)$ is proportional to it)", **_ACTUAL
    )
    _stop_marker(c, run)
    _panel(
        c,
        "c",
        "distance to the DBZ set $x_1 = x_3$ (not in the paper)",
        "$|x_1 - x_3|$ (rad)",
    )
    c.legend(fontsize=8)
    return _titled(fig, sc)


def figure_zgd(data: dict) -> Figure:
    """Figures 7 and 8: ZGD on the paper's path (a-d), feasible variant (e-f).

    Parameters
    ----------
    data : dict
        ``zgd`` and ``variant`` runs, ``scenario``, ``variant_scenario``,
        ``feasibility`` and ``theorem3``.

    Returns
    -------
    matplotlib.figure.Figure
        Six panels on a 2 x 3 grid, titled by the scenario, lambda and eta.

    Examples
    --------
    >>> from zdcontrol.paper import SCENARIOS, feasible_variant, infeasible_intervals
    >>> from zdcontrol.paper import run_controller
    >>> sc = SCENARIOS["figure7"]
    >>> variant = feasible_variant(sc)
    >>> intervals = infeasible_intervals(sc.path, sc.horizon)
    >>> data = {
    ...     "zgd": run_controller(sc, sc.controllers[0], horizon=1.0),
    ...     "variant": run_controller(variant, variant.controllers[0], horizon=1.0),
    ...     "scenario": sc,
    ...     "variant_scenario": variant,
    ...     "feasibility": {"infeasible_intervals": intervals},
    ...     "theorem3": None,
    ... }
    >>> fig = figure_zgd(data)
    >>> [ax.get_title(loc="left")[:3] for ax in fig.axes]
    ['(a)', '(b)', '(c)', '(d)', '(e)', '(f)']
    >>> fig.get_suptitle().split(" (")[-1]
    '$\\\\lambda$ = 5, $\\\\eta$ = 10)'
    """
    run, sc, feas = data["zgd"], data["scenario"], data["feasibility"]
    vrun, vsc, th = data["variant"], data["variant_scenario"], data["theorem3"]
    tt = np.linspace(0, sc.horizon, 2001)
    yd = path_function(sc.path)[0](tt)
    fig, axes = _panels(15, 8, 2, 3)
    a, b, c, d, e, f = axes.ravel()
    for ax in (a, c, d):
        _shade(ax, feas, label=ax is a)
    ylim = (min(-1.1, yd.min() - 0.1), max(1.6, yd.max() + 0.3))
    _nonlinear_output_and_input(a, b, run, sc, tt, yd, "ZGD", ylim)
    c.plot(run.time, run.signals["e"], label="$e = y_2 - y_{2d}$", **_ACTUAL)
    c.plot(
        tt,
        np.maximum(-yd, 0),
        color="k",
        ls=":",
        lw=1,
        label="least possible $e$ ($-y_{2d}$ where $y_{2d} < 0$)",
    )
    _stop_marker(c, run)
    c.set_ylim(-1.2, 1.2)
    _panel(c, "c", "tracking error (clipped to $\\pm 1.2$)", "$e$ (rad$^2$)")
    c.legend(fontsize=8)
    _log_residual(d, run, label="ZGD")
    _stop_marker(d, run)
    _panel(d, "d", "log of the residual $|e|$ (grey: infeasible)", r"$\log_{10}|e|$")
    d.legend(fontsize=8)
    vt = np.linspace(0, vsc.horizon, 2001)
    e.plot(vrun.time, vrun.signals["y"], label="$y_2$ (ZGD)", **_ACTUAL)
    e.plot(vt, path_function(vsc.path)[0](vt), label=f"desired {vsc.path}", **_DESIRED)
    _panel(
        e, "e", "NOT IN THE PAPER: feasible variant, $y_2$ and path", "$y_2$ (rad$^2$)"
    )
    e.legend(fontsize=8)
    _log_residual(f, vrun, label="ZGD, feasible variant")
    if th:
        f.axhline(
            np.log10(th["bound"]),
            color="k",
            ls="--",
            lw=1,
            label=f"Theorem 3 bound (corrected) {th['bound']:.2g}",
        )
    f.axvline(vsc.t_transient, color="0.5", ls=":", lw=1, label="end of transient")
    _panel(f, "f", "NOT IN THE PAPER: $|e|$ against Theorem 3", r"$\log_{10}|e|$")
    f.legend(fontsize=8)
    eta = sc.controllers[0].eta
    return _titled(
        fig, sc, f"$\\lambda$ = {sc.controllers[0].lambdas:g}, $\\eta$ = {eta:g}"
    )


#: Figure key -> function making it.
FIGURE_MAKERS = {
    "figure3": figure_linear,
    "figure4": figure_convergence,
    "figure5": figure_linear,
    "figure6": figure_zd_failure,
    "figure7": figure_zgd,
    "figure8": figure_zgd,
}


def save(
    fig: Figure, out: str | os.PathLike | OutputDirectory, name: str, dpi: int = DPI
) -> Path:
    """Write a figure to a PNG file in a directory, through the safe writer.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    out : path or OutputDirectory
        The directory (see :class:`~zdcontrol.base.files.OutputDirectory`:
        no write through a link, no file replaced that zdcontrol did not
        write).
    name : str
        The file name (``"figure3.png"``).
    dpi : int, default :data:`DPI`
        Resolution.

    Returns
    -------
    pathlib.Path
        ``out / name``.

    Raises
    ------
    OutputExistsError
        If ``name`` is a file zdcontrol did not write.
    OutputError, UnsafeDirectoryError
        As :class:`~zdcontrol.base.files.OutputDirectory`.

    Examples
    --------
    >>> import os, tempfile
    >>> fig = Figure(figsize=(2, 2))
    >>> ax = fig.subplots()
    >>> with tempfile.TemporaryDirectory() as out:
    ...     save(fig, out, "plot.png", dpi=50).name
    ...     sorted(os.listdir(out))
    'plot.png'
    ['.zdcontrol-manifest.json', 'plot.png']
    """
    return output_directory(out).save_figure(name, fig, dpi=dpi)
