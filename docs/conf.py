"""Sphinx configuration of the zdcontrol documentation.

Build with ``sphinx-build -W --keep-going -b html docs docs/_build/html``; it
needs no network.

- The pages written as MyST notebooks (getting started, theory, ...) are
  executed by myst-nb, with a cache in ``docs/_build/.jupyter_cache``. The
  teaching notebooks (``docs/notebooks`` links to ``notebooks/``) are shown
  with the outputs stored in them: ``tests/test_notebooks.py`` executes them
  again and fails when a stored number drifts, so they are not run twice.
- The API reference (``docs/api/``) is written at build time from
  ``zdcontrol.__all__``: one page per stage of the data flow (the layers of
  ``docs/architecture.md``), one page per function or class (autosummary),
  with ``[source]`` links (viewcode).
- Intersphinx links to python-control, NumPy, SciPy, SymPy, Matplotlib and
  pandas through inventories written at build time from the installed
  packages (``_ext/inventories.py`` explains the URL layout of each); nothing
  is fetched.
- Math is rendered to MathML at build time (``_ext/mathml.py``): the pages
  load no script from a CDN; a malformed formula is a build error
  (``_ext/mathcheck.py``).
- The paper's reference is defined once (``_ext/paperref.py``): the
  substitution ``{{ paper }}``, the role ``{paper}`...```, and a link on the
  first mention of an equation, Table 1, a theorem, a case, DBZ or a figure
  on every page.
"""

from __future__ import annotations

import inspect
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

from inventories import write_inventories  # noqa: E402
from paperref import CITATION  # noqa: E402

import zdcontrol  # noqa: E402

project = "zdcontrol"
author = "zdcontrol developers"
copyright = "2026, zdcontrol developers"
release = zdcontrol.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.viewcode",
    "sphinx_copybutton",
    "mathml",
    "paperref",
    "numpydoc",
    "myst_nb",
]
# Math is rendered to MathML at build time (docs/_ext/mathml.py): the pages
# load no script from a CDN and show their formulas offline.
html_math_renderer = "mathml"
exclude_patterns = ["_build", "**/.ipynb_checkpoints", "Thumbs.db", ".DS_Store"]
templates_path = ["_templates"]
html_theme = "pydata_sphinx_theme"
html_title = "zdcontrol"
html_short_title = "zdcontrol"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
    "secondary_sidebar_items": ["page-toc", "sourcelink"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_sidebars = {"index": []}
html_static_path = ["_static"]
html_css_files = ["mathml.css"]

# Links out, offline: inventories of the installed packages.
intersphinx_mapping = write_inventories(HERE / "_build" / "inventories")

# Copy buttons skip the prompts of doctest examples.
copybutton_prompt_text = r">>> |\.\.\. "
copybutton_prompt_is_regexp = True
copybutton_exclude = ".linenos, .gp, .go"

# API reference: numpydoc renders the docstrings, autosummary makes the pages.
autosummary_generate = True
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = True
numpydoc_xref_ignore = {"optional", "default", "or", "of", "to", "sequence", "and"}
numpydoc_xref_aliases = {
    "TimeResponseData": "control.TimeResponseData",
    "NonlinearIOSystem": "control.NonlinearIOSystem",
    "InterconnectedSystem": "control.InterconnectedSystem",
    "Figure": "matplotlib.figure.Figure",
}
autodoc_member_order = "bysource"
autodoc_typehints = "none"

# Markdown pages and notebooks.
myst_enable_extensions = ["dollarmath", "amsmath", "substitution"]
myst_substitutions = {"paper": CITATION}
myst_heading_anchors = 3
nb_execution_mode = "cache"
nb_execution_cache_path = str(HERE / "_build" / ".jupyter_cache")
nb_execution_excludepatterns = ["notebooks/*"]
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
# Executed pages draw with a non-interactive backend and show figures as
# static images even where ipywidgets is installed (see zdcontrol.explore).
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ["ZDCONTROL_WIDGETS"] = "off"

# The API reference: one page per stage of the data flow (docs/architecture.md)
# as (page, title, the modules whose public names it lists, what it holds).
API_TOPICS = (
    (
        "symbolic",
        "Symbolic",
        ("zdcontrol.symbolic",),
        "Lie derivatives and python-control blocks generated from sympy expressions.",
    ),
    (
        "models",
        "Models",
        ("zdcontrol.model", "zdcontrol.plants"),
        "The "
        "input-affine system, its structure (relative degrees, Case I/II, zero "
        "dynamics) and the ready-made plants.",
    ),
    (
        "design",
        "Design",
        ("zdcontrol.design",),
        "The ZD design record, its lambdas and coefficients.",
    ),
    (
        "blocks",
        "Blocks",
        ("zdcontrol.blocks",),
        "Controllers, references, the "
        "closed loop and the PID/LQR baselines, as python-control blocks.",
    ),
    (
        "simulation",
        "Simulation",
        ("zdcontrol.sim", "zdcontrol.base"),
        "One entry point, its backends, many runs, and the outcome of a run.",
    ),
    (
        "analysis",
        "Analysis",
        ("zdcontrol.analysis",),
        "Metrics, comparative studies, plots and animations.",
    ),
    (
        "digital",
        "Digital",
        ("zdcontrol.digital",),
        "Sampled controllers, sampled-data simulation, observers and C export.",
    ),
    (
        "errors",
        "Errors",
        ("zdcontrol.exceptions",),
        "Every exception and warning zdcontrol raises.",
    ),
)
PAPER_MODULES = (
    "scenarios",
    "runner",
    "analysis",
    "feasibility",
    "report",
    "comparison_report",
    "figures",
    "reproduce",
    "comparison",
    "output",
    "cli",
)


def _module_of(obj) -> str:
    if inspect.ismodule(obj):
        return obj.__name__
    parts = (getattr(obj, "__module__", "") or "").split(".")
    return ".".join(parts[:2])


def _names_by_topic() -> dict[str, list[str]]:
    topic_of = {m: page for page, _, mods, _ in API_TOPICS for m in mods}
    pages: dict[str, list[str]] = {page: [] for page, *_ in API_TOPICS}
    for name in zdcontrol.__all__:
        obj = getattr(zdcontrol, name)
        module = _module_of(obj)
        if module not in topic_of:
            raise RuntimeError(
                f"zdcontrol.{name} lives in {module}, which no API page lists; "
                "add the module to API_TOPICS in docs/conf.py"
            )
        if inspect.ismodule(obj):
            pages[topic_of[module]] += [f"{name}.{n}" for n in obj.__all__]
        else:
            pages[topic_of[module]].append(name)
    return pages


def _autosummary(names) -> list[str]:
    head = [".. autosummary::", "   :toctree: generated/", "   :nosignatures:"]
    return [*head, "", *(f"   {n}" for n in names), ""]


def write_api_pages(directory: Path) -> None:
    """Write ``docs/api/``: the index, one page per topic, the paper's page."""
    directory.mkdir(exist_ok=True)
    pages = _names_by_topic()
    index = [
        "API",
        "===",
        "",
        "Every public name of ``zdcontrol`` (``import zdcontrol as zd``), on one",
        "page per stage of the data flow (see :doc:`../architecture`); the",
        "pages are generated from the docstrings of the installed package.",
        "",
        ".. toctree::",
        "   :maxdepth: 1",
        "",
        *(f"   {page}" for page, *_ in API_TOPICS),
        "   paper",
        "",
    ]
    files = {"index": index}
    for page, title, modules, what in API_TOPICS:
        listed = ", ".join(f"``{m}``" for m in modules)
        files[page] = [
            title,
            "=" * len(title),
            "",
            ".. currentmodule:: zdcontrol",
            "",
            f"{what} From {listed}.",
            "",
            *_autosummary(pages[page]),
        ]
    files["paper"] = [
        "Paper",
        "=====",
        "",
        ":mod:`zdcontrol.paper` reproduces the paper and runs the flexible-joint",
        "study on top of the toolbox (which never imports it): the scenarios of",
        "Figures 3–8 with every choice the paper leaves open, their runs, the",
        "numbers and verdicts, the report's wording, the figures and the",
        "``zdcontrol`` command line.",
        "",
        *_autosummary([f"zdcontrol.paper.{m}" for m in PAPER_MODULES]),
    ]
    for page, lines in files.items():
        text = "\n".join(lines)
        path = directory / f"{page}.rst"
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")


write_api_pages(HERE / "api")


def _skip_foreign_member(app, what, name, obj, skip, options):
    """A class page lists the members zdcontrol defines, its bases' included
    (``AffineSystem`` has its Lie derivatives from ``AffineStructure``), but
    not those inherited from python-control or the standard library."""
    if what != "class" or skip:
        return None
    module = getattr(getattr(obj, "fget", obj), "__module__", None) or ""
    return True if module and not module.startswith("zdcontrol") else None


def setup(app):
    app.connect("autodoc-skip-member", _skip_foreign_member)
    return {"parallel_read_safe": True}
