"""Docstring parts written once: numpydoc's ``%(name)s`` substitution.

Where several functions document a parameter or a return value in the same
words, the words are written once, as a module constant, and each docstring
names the place where they go with a line ``%(name)s``; :func:`shared`
fills those places when the function is defined, so ``help()``, Sphinx and
the doctests read the whole text.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from typing import TypeVar

__all__ = ["FIELDS", "shared"]

#: The opening of a record's (a dataclass's) parameter list: its parameters
#: are its fields (``%(fields)s``, filled by ``@shared(fields=FIELDS)``).
FIELDS = """Each parameter is kept as the attribute of the same name.

Parameters
----------"""

F = TypeVar("F", bound=Callable)


def _filled(doc: str, parts: dict[str, str]) -> str:
    lines: list[str] = []
    for line in doc.splitlines():
        text = line.strip()
        if text.startswith("%(") and text.endswith(")s"):
            indent = line[: len(line) - len(line.lstrip())]
            part = textwrap.dedent(parts[text[2:-2]]).strip("\n")
            lines.extend(indent + p if p else p for p in part.splitlines())
        else:
            lines.append(line)
    return "\n".join(lines)


def shared(**parts: str) -> Callable[[F], F]:
    """Fill the ``%(name)s`` lines of a docstring with shared parts.

    Parameters
    ----------
    **parts : str
        The text of each place, by name (written without indent: it takes
        the indent of its place).

    Returns
    -------
    callable
        A decorator that fills its function's docstring and returns the
        function.

    Raises
    ------
    KeyError
        When the function is defined, for a place with no part.

    Examples
    --------
    >>> TOL = '''tol : float
    ...     The tolerance.'''
    >>> @shared(tol=TOL)
    ... def check(tol):
    ...     '''Check.
    ...
    ...     Parameters
    ...     ----------
    ...     %(tol)s
    ...     '''
    >>> check.__doc__.splitlines()[4:6]
    ['    tol : float', '        The tolerance.']
    """

    def fill(func: F) -> F:
        if func.__doc__:  # None under ``python -OO``
            func.__doc__ = _filled(func.__doc__, parts)
        return func

    return fill
