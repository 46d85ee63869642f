"""Which of the paper's figures ``zdcontrol reproduce`` makes, and its files.

Kept apart from :mod:`.reproduce` (and free of its imports) so that the
command line checks ``--figures`` and ``--out`` before python-control and
sympy are loaded.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ..exceptions import ArgumentError, ArgumentTypeError

__all__ = [
    "FIGURES",
    "FIGURE_COST",
    "checked_figures",
    "output_files",
    "parse_figures",
]

#: The figures ``zdcontrol reproduce`` can make.
FIGURES = (3, 4, 5, 6, 7, 8)

#: CPU seconds of each figure of a full run, one after the other in one
#: process (core install, no numba; measured, approximate): worker processes
#: take the figures in decreasing order of this cost, so that the longest do
#: not come last. Only the order matters.
FIGURE_COST = {
    "figure3": 3.3,
    "figure4": 2.7,
    "figure5": 2.1,
    "figure6": 1.4,
    "figure7": 5.7,
    "figure8": 6.5,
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


def checked_figures(figures) -> list[int]:
    """The figures to make, checked.

    Parameters
    ----------
    figures : None, str or iterable of int
        None: all; a str: read by :func:`parse_figures`; else figure numbers.

    Returns
    -------
    list of int
        As :func:`parse_figures` returns them.

    Raises
    ------
    ArgumentTypeError
        For numbers that are not integers (bools and floats included).
    ArgumentError
        For an unknown figure.

    Examples
    --------
    >>> checked_figures([8, 3, 3]), checked_figures(None)[:2]
    ([3, 8], [3, 4])
    """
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
    return [f"figure{fig}.png" for fig in checked_figures(figures)] + [
        "results.json",
        "report.md",
    ]
