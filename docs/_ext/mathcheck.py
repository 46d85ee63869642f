"""Find formulas that would render wrongly: the one check of the docs' math.

A formula is converted with latex2mathml, the converter the HTML build uses
(``mathml.py``), and the result is read back. It is malformed when

- the converter raises (unbalanced braces, a missing argument);
- a backslash command comes out as literal text (``\\lamda``, a typo, or a
  command latex2mathml does not know): the reader would see the backslash;
- an inline formula contains a line break ``\\\\``: in a Markdown source,
  ``$\\\\lambda$`` is the line break and an italic "lambda", never what was
  meant (the Markdown cell wanted ``$\\lambda$``).

The Sphinx build calls :func:`problems` for every formula of every page and
notebook (a warning, an error under ``-W``); ``tests/test_docs_math.py`` runs
the same function over the Markdown of the pages and the notebooks' cells,
without a build.
"""

from __future__ import annotations

import re

from latex2mathml.converter import convert

_LITERAL_COMMAND = re.compile(r"<m[ion]>(\\[A-Za-z]+)</m[ion]>")
_LINE_BREAK = 'linebreak="newline"'


def render(latex: str, display: str) -> str:
    """The MathML of a formula (``display`` is ``"inline"`` or ``"block"``)."""
    return convert(latex, display=display)


def problems(latex: str, display: str) -> list[str]:
    """What is wrong with a formula, as sentences (empty when it is fine)."""
    try:
        mathml = render(latex, display)
    except Exception as exc:  # latex2mathml raises many exception types
        return [f"latex2mathml cannot convert it ({type(exc).__name__}: {exc})"]
    found = [
        f"{command} is not a command latex2mathml knows: it would show as text"
        for command in dict.fromkeys(_LITERAL_COMMAND.findall(mathml))
    ]
    if display == "inline" and _LINE_BREAK in mathml:
        found.append(
            "an inline formula with a line break \\\\: write one backslash "
            "(a doubled backslash in Markdown is a line break)"
        )
    return found
