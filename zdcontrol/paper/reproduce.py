"""``zdcontrol reproduce``: the paper's Figures 3-8, run, measured, judged, written.

:func:`reproduce` takes each figure's scenario (:mod:`.scenarios`), makes its
runs (:mod:`.runner`), measures them and decides the verdict
(:mod:`.analysis`), words it (:mod:`.report`) and draws it (:mod:`.figures`);
it writes ``figure3.png`` .. ``figure8.png``, ``results.json`` (an object
keyed ``"figure3"`` .. ``"figure8"``) and ``report.md`` into a directory, and
returns the results. Each entry of ``results.json`` holds:

``title``, ``in_paper`` (true), ``claim`` (the paper's), ``measured`` (numbers;
``null`` stands for "never", e.g. a settling time that is not reached within
the horizon; run statuses are :data:`~zdcontrol.base.outcome.RunStatus` values),
``verdict`` (``"reproduced"``, ``"better"`` or ``"not reproduced"``), ``why``,
``scenario`` (every setting and the reason for it), ``errata`` (the printed
formulas corrected for this figure, see ``docs/errata.md``), ``png``,
``seconds`` and ``summary`` (one line); the nonlinear-output figures add
``feasibility`` (the output's lower bound and the computed infeasible
intervals of the path) and, for Figures 7 and 8, ``feasible_variant`` (a run
that is *not in the paper*, with the Theorem 3 bound).
"""

from __future__ import annotations

import json
import math
import os
import time
import warnings
from collections.abc import Iterable

import numpy as np

from ..base.files import OutputDirectory
from ..exceptions import ArgumentError, ArgumentTypeError, DBZWarning
from .analysis import ANALYSES, FigureAnalysis
from .figures import FIGURE_MAKERS, save
from .output import prepare_out
from .report import WHY, errata, report_markdown, summary, variant_entry
from .runner import BACKEND, FIGURE_RUNS
from .scenarios import SCENARIOS, FigureScenario

__all__ = ["FIGURES", "output_files", "parse_figures", "reproduce"]

#: The figures ``zdcontrol reproduce`` can make.
FIGURES = tuple(int(k.removeprefix("figure")) for k in SCENARIOS)


def _num(value):
    """A JSON-safe number: inf and nan become None (documented as 'never')."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _clean(obj):
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, bool | str) or obj is None:
        return obj
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return _num(obj)
    return str(obj)


def _scenario_dict(scenario: FigureScenario, quick: bool) -> dict:
    return {
        "output": scenario.output,
        "path_name": scenario.path_name,
        "path": scenario.path,
        "controllers": [
            {"kind": c.kind, "lambdas": c.lambdas, "eta": c.eta, "u0": c.u0}
            for c in scenario.controllers
        ],
        "x0": dict(scenario.x0),
        "horizon": scenario.horizon,
        "t_transient": scenario.t_transient,
        "tol": scenario.tol,
        "solver": {
            "method": scenario.solver.method,
            "rtol": scenario.solver.rtol,
            "atol": scenario.solver.atol,
            "dt": scenario.solver.dt,
            "backend": BACKEND,
        },
        "n_initial": scenario.n_initial,
        "seed": scenario.seed,
        "divergence_bound": scenario.divergence_bound,
        "quick": quick,
        "reasons": dict(scenario.reasons),
    }


def parse_figures(text: str | None) -> list[int]:
    """Parse ``--figures`` (``"3,4,8"``); None means all.

    Parameters
    ----------
    text : str or None
        Comma-separated figure numbers.

    Returns
    -------
    list of int
        Sorted, without duplicates.

    Raises
    ------
    ArgumentError
        For anything that is not one of the figures 3-8.

    Examples
    --------
    >>> parse_figures("8, 3,3")
    [3, 8]
    """
    if text is None:
        return list(FIGURES)
    if not isinstance(text, str):
        raise ArgumentTypeError(
            f"figures must be a str such as '3,4,8', got {type(text).__name__}"
        )
    out = set()
    for item in text.split(","):
        item = item.strip().removeprefix("figure")
        # ASCII digits only: '²' and '３' pass str.isdigit()
        if not (item.isascii() and item.isdigit()) or int(item) not in FIGURES:
            raise ArgumentError(
                f"unknown figure {item!r}; choose from {', '.join(map(str, FIGURES))}"
            )
        out.add(int(item))
    return sorted(out)


def _figures(figures) -> list[int]:
    """The figures to make: None (all), a str for :func:`parse_figures`, or
    integers."""
    if figures is None or isinstance(figures, str):
        return parse_figures(figures)
    if not isinstance(figures, Iterable):
        raise ArgumentTypeError(
            f"figures must be a list of figure numbers, got {type(figures).__name__}"
        )
    figures = list(figures)
    for fig in figures:
        if isinstance(fig, bool | np.bool_) or not isinstance(fig, int | np.integer):
            raise ArgumentTypeError(
                f"figures must be integers from {list(FIGURES)}, got "
                f"{type(fig).__name__} {fig!r}"
            )
    unknown = sorted({int(f) for f in figures} - set(FIGURES))
    if unknown:
        raise ArgumentError(f"unknown figure(s) {unknown}; choose from {list(FIGURES)}")
    return sorted({int(f) for f in figures})


def output_files(figures) -> list[str]:
    """The files :func:`reproduce` writes for ``figures``.

    Parameters
    ----------
    figures : iterable of int or str, optional
        As for :func:`reproduce`.

    Returns
    -------
    list of str

    Examples
    --------
    >>> output_files([3, 8])
    ['figure3.png', 'figure8.png', 'results.json', 'report.md']
    """
    return [f"figure{fig}.png" for fig in _figures(figures)] + [
        "results.json",
        "report.md",
    ]


def _figure_data(scenario, runs: dict, analysis: FigureAnalysis) -> dict:
    data = {**runs, "scenario": scenario, "feasibility": analysis.feasibility}
    if "per_lambda" in analysis.measured:
        data["per_lambda"] = analysis.measured["per_lambda"]
    if analysis.variant is not None:
        data["theorem3"] = analysis.variant["measured"]["theorem3"]
    return data


def reproduce(
    out: str | os.PathLike | OutputDirectory = "zdcontrol-results",
    figures=None,
    quick: bool = False,
    progress=None,
    *,
    overwrite: bool = False,
) -> dict:
    """Run the paper's figures and write the PNGs, ``results.json``, ``report.md``.

    The files are written through
    :class:`~zdcontrol.base.files.OutputDirectory`: never through a link,
    never into a directory others can write into, and replacing only files
    zdcontrol wrote there before (all checked before anything runs).

    Parameters
    ----------
    out : path or OutputDirectory, default "zdcontrol-results"
        Output directory (created if needed).
    figures : iterable of int or str, optional
        Which of 3-8 to make (default: all); a str is read by
        :func:`parse_figures`.
    quick : bool, default False
        Shorter horizons and fewer runs (see :meth:`FigureScenario.quick`).
    progress : file-like, optional
        Where to print progress lines (default: none).
    overwrite : bool, default False
        Replace files in ``out`` that zdcontrol did not write (``--force``
        on the command line).

    Returns
    -------
    dict
        The content of ``results.json``.

    Raises
    ------
    ArgumentError
        For an unknown figure.
    ArgumentTypeError
        For figures that are not integers, or a ``quick`` that is not a bool.
    OutputError
        If ``out`` cannot be created or written.
    OutputExistsError
        If ``out`` holds, under one of the names written, a file zdcontrol
        did not write (or one changed since, or a link), without
        ``overwrite``.
    UnsafeDirectoryError
        If others can write into ``out``.

    Examples
    --------
    Figure 3 in quick mode (about a second):

    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as out:
    ...     results = reproduce(out, figures=[3], quick=True)
    ...     files = sorted(os.listdir(out))
    >>> files  # the manifest lists what zdcontrol wrote (and may replace)
    ['.zdcontrol-manifest.json', 'figure3.png', 'report.md', 'results.json']
    >>> list(results)
    ['figure3']
    >>> reproduce(out, figures=[9])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: unknown figure(s) [9]; choose from [3, ...]
    """
    figures = _figures(figures)
    if not isinstance(quick, bool | np.bool_):
        raise ArgumentTypeError(f"quick must be True or False, got {quick!r}")
    directory = prepare_out(out, output_files(figures), overwrite=overwrite)
    results, start = {}, time.perf_counter()
    for n, fig in enumerate(figures, start=1):
        key = f"figure{fig}"
        scenario = SCENARIOS[key].quick() if quick else SCENARIOS[key]
        if progress:
            print(f"[{n}/{len(figures)}] {key}: {scenario.title} ...", file=progress)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DBZWarning)
            runs = FIGURE_RUNS[key](scenario, quick)
            analysis = ANALYSES[key](scenario, runs)
        png = f"{key}.png"
        save(FIGURE_MAKERS[key](_figure_data(scenario, runs, analysis)), directory, png)
        entry = {
            "title": scenario.title,
            "in_paper": True,
            "claim": scenario.claim,
            "measured": analysis.measured,
            "verdict": analysis.verdict,
            "why": WHY[key](scenario, analysis),
        }
        if analysis.feasibility is not None:
            entry["feasibility"] = analysis.feasibility
        if analysis.variant is not None:
            entry["feasible_variant"] = variant_entry(analysis.variant)
        entry.update(
            scenario=_scenario_dict(scenario, quick),
            errata=errata(scenario),
            png=png,
            seconds=time.perf_counter() - t0,
        )
        entry["summary"] = summary(key, entry)
        results[key] = _clean(entry)
        if progress:
            print(
                f"      {entry['verdict']}: {entry['summary']} "
                f"({entry['seconds']:.1f} s)",
                file=progress,
            )
    seconds = time.perf_counter() - start
    directory.write_text("results.json", json.dumps(results, indent=2) + "\n")
    directory.write_text("report.md", report_markdown(results, quick, seconds, BACKEND))
    return results
