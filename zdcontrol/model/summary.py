"""Readable summaries: the text of ``print()`` and Jupyter's HTML.

A structure analysis, a design record and a controller block are dataclasses
full of sympy expressions; their generic ``repr`` is a page of fields. The
functions here say what a reader wants first (the model, the degrees, the
lambdas and coefficients, the Case, the law) in a few lines, with long
expressions shortened and the full ones named by the attribute that holds
them.
"""

from __future__ import annotations

import html
from collections.abc import Sequence

from ..base.docstrings import shared
from ..symbolic.display import cut

__all__ = ["html_table", "numbers", "shorten", "structure_rows", "summary_text"]

#: The longest expression written out in full in a summary.
MAX_EXPRESSION = 240


def shorten(value, limit: int = MAX_EXPRESSION) -> str:
    """``str(value)``, cut to about ``limit`` characters.

    The text of :func:`~zdcontrol.symbolic.display.cut`.

    Parameters
    ----------
    value : object
        An expression, a number or a string.
    limit : int, default 240
        The longest text kept.

    Returns
    -------
    str

    Examples
    --------
    >>> shorten("x" * 10, 6)
    'xxx ... (10 characters)'
    """
    return cut(str(value), limit)


def numbers(values: Sequence) -> str:
    """Numbers joined with commas, in the shortest form that reads back.

    Parameters
    ----------
    values : sequence of float (or of sequences, one per output)

    Returns
    -------
    str

    Examples
    --------
    >>> numbers((10.0, 2.5)), numbers(((3.0, 4.0), (5.0,)))
    ('10, 2.5', '(3, 4), (5)')
    """
    if values and isinstance(values[0], Sequence):
        return ", ".join(f"({numbers(v)})" for v in values)
    return ", ".join(f"{float(v):.6g}" for v in values)


def structure_rows(structure) -> list[tuple[str, str]]:
    """The rows that describe a structure analysis.

    Parameters
    ----------
    structure : VectorRelativeDegree
        The analysis (a :class:`~zdcontrol.RelativeDegree` for one output).

    Returns
    -------
    list of (str, str)
        Label and value.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> rows = structure_rows(zd.plants.flexible_joint().relative_degree())
    >>> rows[0], rows[2]
    (('relative degree', '4'), ('Case', 'I (the divisor never vanishes)'))
    """
    degrees = ", ".join(str(d) for d in structure.degrees)
    case = {
        1: "I (the divisor never vanishes)",
        2: "II (the divisor vanishes: the DBZ problem)",
        None: "undecided",
    }[structure.case]
    decoupling = structure.decoupling
    if getattr(decoupling, "shape", None) == (1, 1):
        decoupling = decoupling[0, 0]
    rows = [
        ("relative degree" if len(structure.degrees) == 1 else "degrees", degrees),
        ("decoupling", shorten(decoupling)),
        ("Case", case),
    ]
    if structure.singular_set:
        rows.append(("singular set", shorten(structure.singular_set)))
    rows.append(("statement", shorten(structure.statement, 2 * MAX_EXPRESSION)))
    return rows


# The rows of a summary, and what a summary returns.
_ROWS = """rows : sequence of (str, str)
    Label and value.

Returns
-------
str"""


@shared(rows=_ROWS)
def summary_text(title: str, rows: Sequence[tuple[str, str]]) -> str:
    """A title line, then one indented ``label: value`` line per row.

    Parameters
    ----------
    title : str
        The first line.
    %(rows)s

    Examples
    --------
    >>> print(summary_text("A design", [("degree", "4"), ("Case", "I")]))
    A design
      degree: 4
      Case: I
    """
    return "\n".join([title, *(f"  {label}: {value}" for label, value in rows)])


@shared(rows=_ROWS)
def html_table(title: str, rows: Sequence[tuple[str, str]]) -> str:
    """The rows as an HTML table with a caption (for Jupyter's display).

    Values that are sympy expressions keep their text form; everything is
    escaped.

    Parameters
    ----------
    title : str
        The caption.
    %(rows)s

    Examples
    --------
    >>> html_table("A <design>", [("degree", "4")])  # doctest: +ELLIPSIS
    '<table><caption>A &lt;design&gt;</caption><tr><th ...>degree</th><td>4</td>...'
    """
    body = "".join(
        f'<tr><th style="text-align:left">{html.escape(label)}</th>'
        f"<td>{html.escape(str(value))}</td></tr>"
        for label, value in rows
    )
    return f"<table><caption>{html.escape(title)}</caption>{body}</table>"
