"""Render the documentation's math as MathML when the HTML is built.

The pages then need no JavaScript and no network to show their formulas:
browsers render MathML natively. The conversion is latex2mathml's; a formula
it cannot convert is a build warning (an error under ``-W``) naming the page
and the formula, never raw TeX shown silently.
"""

from __future__ import annotations

from docutils import nodes
from latex2mathml.converter import convert
from sphinx.util import logging

logger = logging.getLogger(__name__)


def _mathml(translator, node: nodes.Element, latex: str, display: str) -> str:
    try:
        return convert(latex, display=display)
    except Exception as exc:  # latex2mathml raises many exception types
        logger.warning(
            "cannot render this formula as MathML (%s): %s", exc, latex, location=node
        )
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
