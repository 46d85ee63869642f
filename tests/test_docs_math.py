"""Every formula of the documentation's pages and notebooks renders as written.

The formulas are found the way MyST finds them (markdown-it with the
dollarmath plugin, MyST's settings) and judged by ``docs/_ext/mathcheck.py``,
the check the Sphinx build applies to every formula as well.
"""

import sys
from pathlib import Path

import nbformat
import pytest
from markdown_it import MarkdownIt
from mdit_py_plugins.amsmath import amsmath_plugin
from mdit_py_plugins.dollarmath import dollarmath_plugin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

from mathcheck import problems  # noqa: E402

PAGES = sorted((ROOT / "docs").glob("*.md"))
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
_MD = (
    MarkdownIt("commonmark")
    .use(dollarmath_plugin, allow_space=True, allow_digits=True, double_inline=True)
    .use(amsmath_plugin)
)
_DISPLAY = {"math_inline": "inline", "math_inline_double": "block"}


def formulas(markdown: str) -> list[tuple[str, str]]:
    """The formulas of a Markdown text as ``(latex, "inline" | "block")``."""
    found = []

    def walk(tokens):
        for token in tokens:
            if token.children:
                walk(token.children)
            if token.type in _DISPLAY:
                found.append((token.content, _DISPLAY[token.type]))
            elif token.type in ("math_block", "math_block_label", "amsmath"):
                found.append((token.content, "block"))

    walk(_MD.parse(markdown))
    return found


def _markdown_sources():
    for page in PAGES:
        yield page.name, page.read_text(encoding="utf-8")
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        for i, cell in enumerate(nb.cells):
            if cell.cell_type == "markdown":
                yield f"{path.name} cell {i}", cell.source


SOURCES = list(_markdown_sources())


def test_the_sources_are_found():
    names = {name.split()[0] for name, _ in SOURCES}
    assert {"index.md", "theory.md", "02_zd_linear_output.ipynb"} <= names
    assert sum(len(formulas(text)) for _, text in SOURCES) > 300


@pytest.mark.parametrize(
    ("latex", "display", "expected"),
    [
        (r"\lambda", "inline", []),
        (r"x_1^2 + x_3^2", "inline", []),
        (r"\\lambda", "inline", ["line break"]),
        (r"\lamda", "inline", [r"\lamda is not a command"]),
        (r"\frac{a}{", "inline", ["cannot convert"]),
        (r"a \\ b", "block", []),
    ],
)
def test_the_check_finds_what_renders_wrongly(latex, display, expected):
    found = problems(latex, display)
    assert len(found) == len(expected)
    for message, part in zip(found, expected, strict=True):
        assert part in message


def test_the_notebook_02_markup_bug_is_caught():
    # The Markdown source "$\\lambda$'s" (a doubled backslash) is the bug of
    # issue 21: a line break and an italic "lambda".
    (found,) = formulas("with its $\\\\lambda$'s and horizon")
    assert found == ("\\\\lambda", "inline")
    assert problems(*found)


@pytest.mark.parametrize(("where", "text"), SOURCES, ids=[n for n, _ in SOURCES])
def test_every_formula_renders(where, text):
    bad = [
        f"{where}: ${latex}$: {'; '.join(found)}"
        for latex, display in formulas(text)
        if (found := problems(latex, display))
    ]
    assert bad == []
