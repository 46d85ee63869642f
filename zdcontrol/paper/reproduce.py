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

import numpy as np

from ..base.files import OutputDirectory, figure_bytes
from ..exceptions import ArgumentError, ArgumentTypeError, DBZWarning, FigureError
from ..sim.execute import pool_context, quiet_worker
from .analysis import ANALYSES, FigureAnalysis
from .figures import DPI, FIGURE_MAKERS
from .output import prepare_out
from .report import WHY, errata, report_markdown, summary, variant_entry
from .runner import BACKEND, FIGURE_RUNS
from .scenarios import SCENARIOS, FigureScenario
from .selection import (
    FIGURE_COST,
    FIGURES,
    checked_figures,
    output_files,
    parse_figures,
)

__all__ = [
    "FIGURES",
    "FIGURE_COST",
    "default_jobs",
    "output_files",
    "parse_figures",
    "reproduce",
]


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


def _figure_data(scenario, runs: dict, analysis: FigureAnalysis) -> dict:
    data = {**runs, "scenario": scenario, "feasibility": analysis.feasibility}
    if "per_lambda" in analysis.measured:
        data["per_lambda"] = analysis.measured["per_lambda"]
    if analysis.variant is not None:
        data["theorem3"] = analysis.variant["measured"]["theorem3"]
    return data


def default_jobs() -> int:
    """The processes :func:`reproduce` uses by default: the cores it may use.

    Returns
    -------
    int
        The cores this process may run on (at least 1).

    Examples
    --------
    >>> default_jobs() >= 1
    True
    """
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def _jobs(jobs) -> int:
    """``jobs`` checked: None (the cores) or a positive integer."""
    if jobs is None:
        return default_jobs()
    if isinstance(jobs, bool | np.bool_) or not isinstance(jobs, int | np.integer):
        raise ArgumentTypeError(
            f"jobs must be a positive integer or None, got {type(jobs).__name__} "
            f"{jobs!r}"
        )
    if jobs < 1:
        raise ArgumentError(
            f"jobs must be at least 1, got {jobs}; use 1 to make the figures "
            "one after the other in this process"
        )
    return int(jobs)


def _entry(key: str, quick: bool) -> tuple[dict, bytes]:
    """One figure: its ``results.json`` entry and its PNG."""
    scenario = SCENARIOS[key].quick() if quick else SCENARIOS[key]
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DBZWarning)
        runs = FIGURE_RUNS[key](scenario, quick)
        analysis = ANALYSES[key](scenario, runs)
    png = f"{key}.png"
    drawn = FIGURE_MAKERS[key](_figure_data(scenario, runs, analysis))
    data = figure_bytes(drawn, png, dpi=DPI)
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
    return _clean(entry), data


def _made(job: tuple[str, bool]) -> tuple[str, dict, bytes]:
    """:func:`_entry` for ``job = (key, quick)``, a failure naming the figure."""
    key, quick = job
    try:
        return (key, *_entry(key, quick))
    except Exception as exc:
        raise FigureError(
            f"{key} failed: {type(exc).__name__}: {exc}; run it alone with "
            f"'zdcontrol reproduce --figures {key.removeprefix('figure')} --jobs 1' "
            "to see the traceback"
        ) from exc


def _each_figure(keys: list[str], quick: bool, jobs: int, progress):
    """``(key, entry, png)`` of every figure, as each one is finished.

    With ``jobs > 1`` (and more than one figure), on a pool of that many
    processes, the costliest figures first (:data:`FIGURE_COST`); leaving
    (Ctrl-C, a failure) terminates the pool.
    """
    jobs = min(jobs, len(keys))
    if jobs == 1:
        for n, key in enumerate(keys, start=1):
            if progress:
                print(
                    f"[{n}/{len(keys)}] {key}: {SCENARIOS[key].title} ...",
                    file=progress,
                )
            yield _made((key, quick))
        return
    if progress:
        print(f"making {len(keys)} figures on {jobs} processes ...", file=progress)
    order = sorted(keys, key=lambda key: -FIGURE_COST[key])
    with pool_context().Pool(jobs, initializer=quiet_worker) as pool:
        yield from pool.imap_unordered(_made, [(key, quick) for key in order])


def reproduce(
    out: str | os.PathLike | OutputDirectory = "zdcontrol-results",
    figures=None,
    quick: bool = False,
    progress=None,
    *,
    overwrite: bool = False,
    jobs: int | None = None,
) -> dict:
    """Run the paper's figures and write the PNGs, ``results.json``, ``report.md``.

    The files are written through
    :class:`~zdcontrol.base.files.OutputDirectory`: never through a link,
    never into a directory others can write into, and replacing only files
    zdcontrol wrote there before (all checked before anything runs). The
    figures are made on ``jobs`` processes; the numbers do not depend on how
    many.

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
        Where to print progress lines (default: none): one as each figure is
        finished, with the time since the start.
    overwrite : bool, default False
        Replace files in ``out`` that zdcontrol did not write (``--force``
        on the command line).
    jobs : int, optional
        How many processes make the figures (default: :func:`default_jobs`,
        the cores); 1 makes them one after the other in this process.

    Returns
    -------
    dict
        The content of ``results.json``.

    Raises
    ------
    ArgumentError
        For an unknown figure, or ``jobs`` below 1.
    ArgumentTypeError
        For figures that are not integers, a ``quick`` that is not a bool or
        a ``jobs`` that is not an integer.
    FigureError
        If making a figure raised (the message names the figure).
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
    figures = checked_figures(figures)
    if not isinstance(quick, bool | np.bool_):
        raise ArgumentTypeError(f"quick must be True or False, got {quick!r}")
    jobs = _jobs(jobs)
    directory = prepare_out(out, output_files(figures), overwrite=overwrite)
    keys = [f"figure{fig}" for fig in figures]
    made, start = {}, time.perf_counter()
    for key, entry, png in _each_figure(keys, bool(quick), jobs, progress):
        directory.write_bytes(entry["png"], png)
        made[key] = entry
        if progress:
            print(
                f"  [{len(made)}/{len(keys)}] {key} {entry['verdict']}: "
                f"{entry['summary']} ({entry['seconds']:.1f} s; "
                f"{time.perf_counter() - start:.1f} s elapsed)",
                file=progress,
                flush=True,
            )
    results = {key: made[key] for key in keys}
    seconds = time.perf_counter() - start
    directory.write_text("results.json", json.dumps(results, indent=2) + "\n")
    directory.write_text("report.md", report_markdown(results, quick, seconds, BACKEND))
    return results
