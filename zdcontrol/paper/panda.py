"""The robot study behind ``zdcontrol panda``: the Panda study into a directory.

:func:`run_panda` runs :func:`~zdcontrol.panda_study` (joint or task space)
and writes its table (``panda_<space>.csv``), a Markdown page
(``panda_<space>.md``: the settings, the scenarios and the table) and one
overlay plot per scenario (``panda_<space>_<scenario>.png``) through
:class:`~zdcontrol.base.files.OutputDirectory`, every file checked before
anything is simulated (:func:`panda_files`), as ``zdcontrol reproduce`` and
``zdcontrol compare`` do.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence

from ..analysis.robot_study import (
    panda_controllers,
    panda_model,
    panda_scenarios,
    panda_study,
)
from ..analysis.tables import _pandas, markdown_table
from ..base.files import OutputDirectory
from ..base.validation import check_choice, check_real
from ..exceptions import ArgumentError
from ..sim.backends.choice import FallbackWarning
from .output import prepare_out

__all__ = ["panda_files", "run_panda", "summary"]

_SPACES = ("joint", "task")


def panda_files(space: str = "joint") -> list[str]:
    """The files :func:`run_panda` writes for one space.

    Parameters
    ----------
    space : {"joint", "task"}, default "joint"

    Returns
    -------
    list of str

    Raises
    ------
    ArgumentError
        For another ``space``.

    Examples
    --------
    >>> panda_files("task")[:3]
    ['panda_task.csv', 'panda_task.md', 'panda_task_hold.png']
    """
    check_choice(space, "space", _SPACES)
    names = [s.name for s in panda_scenarios(panda_model(space))]
    prefix = f"panda_{space}"
    return [f"{prefix}.csv", f"{prefix}.md", *(f"{prefix}_{n}.png" for n in names)]


def _chosen(space: str, controllers: Sequence[str] | None) -> list[str]:
    names = list(panda_controllers(panda_model(space)))
    if controllers is None:
        return names
    unknown = [c for c in controllers if c not in names]
    if unknown or not controllers:
        raise ArgumentError(
            f"unknown controller(s) {unknown} for the {space}-space Panda study; "
            f"choose among {names} (comma-separated)"
        )
    return list(controllers)


def summary(table):
    """The table's columns over all outputs (without the per-output ``[k]`` ones).

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`~zdcontrol.compare`'s table.

    Returns
    -------
    pandas.DataFrame
    """
    return table[[c for c in table.columns if "[" not in c]]


def _page(space: str, t_final: float, laws: list[str], table, scenarios) -> str:
    rows = "\n".join(f"- `{s.name}`: {s.description}" for s in scenarios)
    return (
        f"# Franka Panda, {space} space\n\n"
        f"`zd.panda_study({space!r}, t_final={t_final:g}, controllers={laws})`: "
        "every run starts at rest at `PANDA_HOME`, integrated by python-control "
        "(LSODA, rtol 1e-8; the robot's blocks are numeric).\n\n"
        f"Scenarios:\n\n{rows}\n\nOver all outputs (per output in "
        f"`panda_{space}.csv`):\n\n{markdown_table(summary(table))}\n"
    )


def run_panda(
    out: str | os.PathLike | OutputDirectory,
    space: str = "joint",
    *,
    t_final: float = 2.0,
    controllers: Sequence[str] | None = None,
    progress: bool = False,
    overwrite: bool = False,
):
    """Run the Panda study and write its files into ``out``.

    Parameters
    ----------
    out : path or OutputDirectory
        Output directory (created if needed).
    space : {"joint", "task"}, default "joint"
        Joint positions or the hand's position as outputs.
    t_final : float, default 2.0
        Horizon (s) of every scenario.
    controllers : sequence of str, optional
        A subset of :func:`~zdcontrol.panda_controllers`' names (default
        all).
    progress : bool, default False
        One line per run on standard error.
    overwrite : bool, default False
        Replace files in ``out`` that zdcontrol did not write.

    Returns
    -------
    pandas.DataFrame
        :func:`~zdcontrol.compare`'s table, also in ``panda_<space>.csv``.

    Raises
    ------
    ArgumentError
        For an unknown ``space`` or controller, or a bad ``t_final``
        (before anything runs).
    OutputError, OutputExistsError, UnsafeDirectoryError
        As :func:`~zdcontrol.paper.comparison.run_comparison` (the files are
        checked before the runs).

    Examples
    --------
    >>> run_panda("results", "cartesian")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: unknown space 'cartesian'; choose one of ...
    """
    check_choice(space, "space", _SPACES)
    horizon = check_real(t_final, "t_final", low=0.0, low_open=True)
    laws = _chosen(space, controllers)
    directory = prepare_out(out, panda_files(space), overwrite=overwrite)
    _pandas()
    prefix = f"panda_{space}"
    with warnings.catch_warnings():  # numeric blocks: python-control integrates
        warnings.simplefilter("ignore", FallbackWarning)
        table = panda_study(
            space,
            t_final=horizon,
            controllers=laws,
            progress=progress,
            plot_dir=directory,
            plot_prefix=f"{prefix}_",
        )
    scenarios = panda_scenarios(panda_model(space), t_final=horizon)
    directory.write_text(f"{prefix}.csv", table.to_csv(index=False))
    directory.write_text(f"{prefix}.md", _page(space, horizon, laws, table, scenarios))
    return table
