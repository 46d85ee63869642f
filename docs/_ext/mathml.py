"""Render the documentation's math as MathML when the HTML is built.

The pages then need no JavaScript and no network to show their formulas:
browsers render MathML natively. The conversion is latex2mathml's; a formula
it cannot convert, or that would render wrongly (``mathcheck.problems``: a
command shown as text, a line break inside inline math), is a build warning
(an error under ``-W``) naming the page and the formula, never raw TeX shown
silently.
"""

from __future__ import annotations

from docutils import nodes
from mathcheck import problems, render
from sphinx.util import logging

logger = logging.getLogger(__name__)


def _mathml(translator, node: nodes.Element, latex: str, display: str) -> str:
    found = problems(latex, display)
    if found:
        logger.warning(
            "malformed formula %r: %s", latex, "; ".join(found), location=node
        )
    try:
        return render(latex, display)
    except Exception:  # reported above
        return f"<code>{translator.encode(latex)}</code>"


def _visit_math(translator, node: nodes.Element) -> None:
    translator.body.append(_mathml(translator, node, node.astext(), "inline"))
    raise nodes.SkipNode


def _visit_displaymath(translator, node: nodes.Element) -> None:
    latex = node.astext()
    if not node.get("nowrap") and "\\begin{" not in latex:
        parts = [p for p in latex.split("\n\n") if p.strip()]
        if len(parts) > 1:
            latex = "\\begin{aligned}" + "\\\\".join(parts) + "\\end{aligned}"
    translator.body.append('<div class="math-display">')
    if node.get("number"):
        translator.body.append(f'<span class="eqno">({node["number"]})</span>')
    translator.body.append(_mathml(translator, node, latex, "block"))
    translator.body.append("</div>\n")
    raise nodes.SkipNode


def setup(app):
    app.add_html_math_renderer(
        "mathml", (_visit_math, None), (_visit_displaymath, None)
    )
    return {"parallel_read_safe": True, "parallel_write_safe": True}
