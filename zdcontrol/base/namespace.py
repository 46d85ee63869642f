"""Lazy public namespaces (:pep:`562`) for zdcontrol's packages.

A package lists its public names as imports under ``if TYPE_CHECKING:`` (so
type checkers and readers see them as imports) and hands its ``__init__``
file to :func:`lazy_namespace`, which reads those imports and gives the
package its ``__getattr__`` and ``__dir__``: a name is imported from its
module the first time it is used, so importing the package loads none of
them. They are set on the module object, not written in the package, so
type checkers see the names through the imports only and still report a
misspelled one.
"""

from __future__ import annotations

import ast
import importlib
import sys
import types
from collections.abc import Sequence
from difflib import get_close_matches
from pathlib import Path

__all__ = ["lazy_namespace", "type_checking_homes"]


def type_checking_homes(init_file: str) -> tuple[dict[str, str], tuple[str, ...]]:
    """Where each name of a package's ``if TYPE_CHECKING:`` imports lives.

    Parameters
    ----------
    init_file : str
        The package's ``__init__.py``.

    Returns
    -------
    homes : dict of str to str
        Name -> its module, relative to the package (``".sim.simulate"``).
    subpackages : tuple of str
        The subpackages imported as ``from . import name``.

    Examples
    --------
    >>> import zdcontrol.paper as paper
    >>> homes, subpackages = type_checking_homes(paper.__file__)
    >>> homes["reproduce"], subpackages
    ('.reproduce', ())
    """
    tree = ast.parse(Path(init_file).read_text(encoding="utf-8"))
    guard = next(
        node
        for node in tree.body
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING"
    )
    imports = [node for node in guard.body if isinstance(node, ast.ImportFrom)]
    homes = {
        a.asname or a.name: "." + node.module
        for node in imports
        if node.module is not None
        for a in node.names
    }
    subpackages = [
        a.name for node in imports if node.module is None for a in node.names
    ]
    return homes, tuple(subpackages)


def _unknown(package: str, name: str, names: Sequence[str]) -> AttributeError:
    """The error for a name a package does not have, with the close matches."""
    from ..exceptions import UnknownNameError

    # A dunder is a protocol probe (``__wrapped__``, ...), never a misspelling.
    dunder = name.startswith("__") and name.endswith("__")
    close = [] if dunder else get_close_matches(name, names, n=3)
    if close:
        *most, last = (repr(c) for c in close)
        hint = f"did you mean {', '.join(most) + ' or ' if most else ''}{last}?"
    else:
        hint = f"dir({package}) lists the public names"
    return UnknownNameError(
        f"module {package!r} has no attribute {name!r}; {hint}",
        name=name,
        obj=None,
    )


def lazy_namespace(package: str, init_file: str, public: Sequence[str]) -> None:
    """Give a package its ``__getattr__`` and ``__dir__``, importing names when used.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    init_file : str
        The package's ``__init__.py``, whose ``if TYPE_CHECKING:`` imports
        say where each name lives (:func:`type_checking_homes`).
    public : sequence of str
        The package's ``__all__``.

    Notes
    -----
    The package's ``__getattr__(name)`` imports ``name`` from its module (or
    the subpackage), keeps it in the package and returns it; an unknown name
    raises :class:`~zdcontrol.UnknownNameError` (an ``AttributeError``)
    naming the close matches. Its ``__dir__()`` lists the public names, the
    subpackages and the package's own.

    Importing a submodule binds it in its package under its name, so a
    public name that is also the name of its module (``paper.reproduce``,
    the function of ``paper/reproduce.py``) would become the module once
    another module imported it; the package keeps the public name instead
    (as an eager ``from .reproduce import reproduce`` did).

    Examples
    --------
    >>> import zdcontrol.paper as paper
    >>> paper.SCENARIOS is paper.scenarios.SCENARIOS
    True
    >>> import zdcontrol.paper.feasibility
    >>> callable(paper.feasibility)  # the function, not its module
    True
    >>> paper.reproduc  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.UnknownNameError: module 'zdcontrol.paper' has no attribute 'reproduc'; did you mean 'reproduce'?
    """  # noqa: E501
    homes, subpackages = type_checking_homes(init_file)
    names = [*public, *subpackages]
    module = sys.modules[package]
    shadowed = {name for name, home in homes.items() if home == f".{name}"}
    if shadowed:
        module.__class__ = _keeping(shadowed)

    def __getattr__(name: str) -> object:
        if name in homes:
            value = getattr(importlib.import_module(homes[name], package), name)
        elif name in subpackages:
            value = importlib.import_module(f".{name}", package)
        else:
            raise _unknown(package, name, names)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted({*vars(sys.modules[package]), *names})

    module.__getattr__ = __getattr__  # type: ignore[method-assign]
    module.__dir__ = __dir__  # type: ignore[method-assign]


def _keeping(shadowed: set[str]) -> type[types.ModuleType]:
    """A module class keeping the public names in ``shadowed`` when their
    modules are imported (see :func:`lazy_namespace`)."""

    class _Namespace(types.ModuleType):
        def __setattr__(self, name: str, value: object) -> None:
            if (
                name in shadowed
                and isinstance(value, types.ModuleType)
                and value.__name__ == f"{self.__name__}.{name}"
            ):
                value = getattr(value, name)
            super().__setattr__(name, value)

    return _Namespace
