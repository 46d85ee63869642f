"""Intersphinx inventories written at build time from the installed packages.

The build must work offline (CI reaches only the package index), so the
``objects.inv`` files of python-control, NumPy, SciPy, SymPy, Matplotlib and
pandas are not downloaded. Instead each inventory is written here from the
package that is installed: its public names (only objects that exist in the
installed version get an entry) and the URL layout its documentation uses,
one rule per package, read from each project's documentation sources:

- python-control: every function and class of ``control`` has the page
  ``generated/control.<name>.html`` (``doc/functions.rst`` and
  ``doc/classes.rst``: autosummary with ``:toctree: generated/``); methods are
  anchors on their class's page (``:members:`` of the class template). The URL
  carries the installed version, so a link shows the API that ran.
- NumPy: ``reference/generated/numpy.<name>.html`` for the top-level
  functions, ufuncs and classes and ``numpy.ndarray.<method>``;
  ``numpy.random.default_rng`` and ``numpy.random.Generator`` are anchors of
  ``reference/random/generator.html``.
- SciPy: ``reference/generated/scipy.<module>.<name>.html`` for the public
  names (``__all__``) of the submodules listed in ``SCIPY_MODULES``.
- SymPy: the objects of ``sympy.core`` are anchors (their full dotted name) of
  ``modules/core.html`` (``doc/src/modules/core.rst``), ``lambdify`` of
  ``modules/utilities/lambdify.html``; both the canonical name and the
  top-level ``sympy.<name>`` get an entry.
- Matplotlib: the autosummary pages ``api/_as_gen/<full name>.html`` of
  ``Figure`` and its methods (``doc/api/figure_api.rst``), of the
  ``Axes`` methods, the ``pyplot`` functions and the ``matplotlib.animation``
  classes (``doc/api/animation_api.rst``); ``Axes`` itself is an anchor of
  ``api/axes_api.html``.
- pandas: ``reference/api/pandas.<name>.html`` for the top-level names and
  ``DataFrame``/``Series`` methods.
- Python: the built-in types, constants and glossary terms that numpydoc
  links a docstring's types to (``PYTHON``, anchors of the library reference
  and the glossary), and NumPy's ``array_like`` glossary term.

A name the documentation refers to that is not in these inventories stays
plain text (and ``nitpicky`` builds report it), never a dead link.
"""

from __future__ import annotations

import importlib
import inspect
import sys
import zlib
from collections.abc import Iterable, Iterator
from pathlib import Path

SCIPY_MODULES = ("integrate", "interpolate", "linalg", "optimize", "signal")
_MATPLOTLIB_GEN = "api/_as_gen/"

Entry = tuple[str, str, str]  # name, domain:role, uri


def _role(obj) -> str:
    if inspect.isclass(obj):
        return "py:exception" if issubclass(obj, BaseException) else "py:class"
    if inspect.ismodule(obj):
        return "py:module"
    return "py:function" if callable(obj) else "py:data"


def _public(namespace, names: Iterable[str] | None = None) -> Iterator[tuple]:
    for name in sorted(names if names is not None else dir(namespace)):
        if name.startswith("_"):
            continue
        try:
            obj = getattr(namespace, name)
        except AttributeError:
            continue
        if inspect.ismodule(obj):
            continue
        yield name, obj


def _members(cls) -> Iterator[tuple[str, str]]:
    for name in sorted(vars(cls)):
        if name.startswith("_"):
            continue
        attr = inspect.getattr_static(cls, name)
        if isinstance(attr, property):
            yield name, "py:attribute"
        elif callable(attr) or isinstance(attr, (classmethod, staticmethod)):
            yield name, "py:method"


def control_entries(module) -> Iterator[Entry]:
    """Inventory entries of python-control."""
    yield "control", "py:module", "index.html"
    for name, obj in _public(module):
        if not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        if not getattr(obj, "__module__", "").startswith("control"):
            continue
        page = f"generated/control.{name}.html"
        yield f"control.{name}", _role(obj), page
        if inspect.isclass(obj):
            for klass in obj.__mro__:
                if not klass.__module__.startswith("control"):
                    continue
                for member, role in _members(klass):
                    target = f"control.{name}.{member}"
                    yield target, role, f"{page}#{target}"


def numpy_entries(module) -> Iterator[Entry]:
    """Inventory entries of NumPy."""
    yield "numpy", "py:module", "reference/index.html"
    yield "array_like", "std:term", "glossary.html#term-array_like"
    yield "arrays.scalars", "std:label", "reference/arrays.scalars.html"
    for name, obj in _public(module):
        if inspect.isclass(obj) or callable(obj):
            role = _role(obj) if inspect.isclass(obj) else "py:function"
            yield f"numpy.{name}", role, f"reference/generated/numpy.{name}.html"
    for member, role in _members(module.ndarray):
        target = f"numpy.ndarray.{member}"
        yield target, role, f"reference/generated/{target}.html"
    for name in ("default_rng", "Generator"):
        target = f"numpy.random.{name}"
        obj = getattr(module.random, name)
        yield target, _role(obj), f"reference/random/generator.html#{target}"
    for member, role in _members(module.random.Generator):
        target = f"numpy.random.Generator.{member}"
        yield target, role, f"reference/random/generated/{target}.html"


def scipy_entries(module) -> Iterator[Entry]:
    """Inventory entries of SciPy."""
    yield "scipy", "py:module", "reference/index.html"
    for sub in SCIPY_MODULES:
        mod = importlib.import_module(f"scipy.{sub}")
        yield f"scipy.{sub}", "py:module", f"reference/{sub}.html"
        for name, obj in _public(mod, getattr(mod, "__all__", None)):
            target = f"scipy.{sub}.{name}"
            yield target, _role(obj), f"reference/generated/{target}.html"


def sympy_entries(module) -> Iterator[Entry]:
    """Inventory entries of SymPy."""
    yield "sympy", "py:module", "index.html"
    for name, obj in _public(module):
        home = getattr(obj, "__module__", None) or ""
        if not home.startswith("sympy.core.") or not hasattr(obj, "__name__"):
            continue
        canonical = f"{home}.{obj.__name__}"
        uri = f"modules/core.html#{canonical}"
        for target in dict.fromkeys((f"sympy.{name}", canonical)):
            yield target, _role(obj), uri
    lambdify = "sympy.utilities.lambdify.lambdify"
    for target in ("sympy.lambdify", lambdify):
        yield target, "py:function", f"modules/utilities/lambdify.html#{lambdify}"


def matplotlib_entries(module) -> Iterator[Entry]:
    """Inventory entries of Matplotlib."""
    from matplotlib import animation, axes, figure, pyplot

    yield "matplotlib", "py:module", "api/index.html"
    yield (
        "matplotlib.figure.Figure",
        "py:class",
        (f"{_MATPLOTLIB_GEN}matplotlib.figure.Figure.html"),
    )
    for klass in figure.Figure.__mro__[:2]:
        for member, role in _members(klass):
            target = f"matplotlib.figure.Figure.{member}"
            yield target, role, f"{_MATPLOTLIB_GEN}{target}.html"
    yield "matplotlib.axes.Axes", "py:class", "api/axes_api.html#matplotlib.axes.Axes"
    for klass in axes.Axes.__mro__[:2]:
        for member, role in _members(klass):
            target = f"matplotlib.axes.Axes.{member}"
            yield target, role, f"{_MATPLOTLIB_GEN}{target}.html"
    for name, obj in _public(pyplot):
        if inspect.isfunction(obj) and obj.__module__ == "matplotlib.pyplot":
            target = f"matplotlib.pyplot.{name}"
            yield target, "py:function", f"{_MATPLOTLIB_GEN}{target}.html"
    for name, obj in _public(animation):
        if inspect.isclass(obj) and obj.__module__ == "matplotlib.animation":
            target = f"matplotlib.animation.{name}"
            yield target, "py:class", f"{_MATPLOTLIB_GEN}{target}.html"
            for member, role in _members(obj):
                yield (
                    f"{target}.{member}",
                    role,
                    f"{_MATPLOTLIB_GEN}{target}.html#{target}.{member}",
                )


#: Python's own objects that numpydoc's type links name, with their anchors.
PYTHON: tuple[Entry, ...] = (
    *(
        (name, "py:class", f"library/stdtypes.html#{name}")
        for name in ("list", "tuple", "str", "dict", "set", "frozenset")
    ),
    *(
        (name, "py:class", f"library/functions.html#{name}")
        for name in ("int", "float", "complex", "bool", "object", "range")
    ),
    ("callable", "py:function", "library/functions.html#callable"),
    *(
        (name, "py:data", f"library/constants.html#{name}")
        for name in ("None", "True", "False", "NotImplemented", "Ellipsis")
    ),
    *(
        (term, "std:term", f"glossary.html#term-{term}")
        for term in ("sequence", "iterable", "mapping", "generator", "iterator")
    ),
    ("bltin-boolean-values", "std:label", "library/stdtypes.html#bltin-boolean-values"),
    (
        "contextlib.contextmanager",
        "py:function",
        "library/contextlib.html#contextlib.contextmanager",
    ),
    (
        "collections.namedtuple",
        "py:function",
        "library/collections.html#collections.namedtuple",
    ),
)


def python_entries(module) -> Iterator[Entry]:
    """Inventory entries of Python's built-ins and glossary."""
    yield from PYTHON
    for exc in (ValueError, TypeError, RuntimeError, ArithmeticError, ImportError):
        yield exc.__name__, "py:exception", f"library/exceptions.html#{exc.__name__}"


def pandas_entries(module) -> Iterator[Entry]:
    """Inventory entries of pandas."""
    yield "pandas", "py:module", "reference/index.html"
    for name, obj in _public(module):
        if inspect.isclass(obj) or inspect.isfunction(obj):
            yield f"pandas.{name}", _role(obj), f"reference/api/pandas.{name}.html"
    for cls in (module.DataFrame, module.Series):
        for member, role in _members(cls):
            target = f"pandas.{cls.__name__}.{member}"
            yield target, role, f"reference/api/{target}.html"


#: package -> (documentation root, entries function); ``{version}`` is the
#: installed version.
PACKAGES = {
    "python": ("https://docs.python.org/3/", python_entries),
    "control": ("https://python-control.readthedocs.io/en/{version}/", control_entries),
    "numpy": ("https://numpy.org/doc/stable/", numpy_entries),
    "scipy": ("https://docs.scipy.org/doc/scipy/", scipy_entries),
    "sympy": ("https://docs.sympy.org/latest/", sympy_entries),
    "matplotlib": ("https://matplotlib.org/stable/", matplotlib_entries),
    "pandas": ("https://pandas.pydata.org/docs/", pandas_entries),
}


def inventory_bytes(project: str, version: str, entries: Iterable[Entry]) -> bytes:
    """An ``objects.inv`` (Sphinx inventory version 2) holding ``entries``."""
    lines = sorted({f"{name} {role} 1 {uri} -" for name, role, uri in entries})
    header = (
        "# Sphinx inventory version 2\n"
        f"# Project: {project}\n"
        f"# Version: {version}\n"
        "# The remainder of this file is compressed using zlib.\n"
    )
    return header.encode() + zlib.compress(("\n".join(lines) + "\n").encode())


def write_inventories(directory: Path) -> dict[str, tuple[str, str]]:
    """Write one inventory per installed package; the ``intersphinx_mapping``.

    A package that is not installed (pandas is optional) gets no mapping.
    """
    directory.mkdir(parents=True, exist_ok=True)
    mapping = {}
    for project, (root, entries) in PACKAGES.items():
        try:
            module = importlib.import_module("sys" if project == "python" else project)
        except ImportError:
            continue
        version = getattr(module, "__version__", None) or "{}.{}".format(
            *sys.version_info[:2]
        )
        path = directory / f"{project}.inv"
        path.write_bytes(inventory_bytes(project, version, entries(module)))
        mapping[project] = (root.format(version=version), str(path))
    return mapping
