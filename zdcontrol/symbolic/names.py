"""The rules for user names, and private names for the code printers.

Two concerns meet here:

- **Declared names** (states, parameters, inputs, controller states): a
  name is a Python identifier that is not a keyword, not reserved by the
  expression language (``t``, the functions, ``pi``, ``E``) and does not
  start with ``_``. Names are compared the way Python's parser compares
  identifiers, after Unicode NFKC normalisation (PEP 3131): ``ℓ`` *is* ``l``
  and ``ｘ`` *is* ``x`` to :mod:`ast`, so two declared names that normalise
  alike are refused (:func:`check_distinct`), and a string that spells a
  declared name in another compatible form reaches that name. A name is
  kept as it was given (the signal labels are what the user typed).
- **Printed names**: no user name reaches generated code. Before sympy's
  printers see an expression, :func:`private_symbols` maps every user
  symbol to a fresh name with a private prefix, so a parameter called ``e``
  cannot replace Euler's number, one called ``arcsin``, ``select`` or
  ``ceil`` cannot hide the printer's own functions, and two names that one
  language reads as one (``ℓ``/``l`` in Python) stay two.
  :func:`lambdify` is :func:`sympy.lambdify` through that map.
"""

from __future__ import annotations

import keyword
import linecache
import unicodedata
from collections.abc import Callable, Iterable, Sequence

import sympy as sp

from ..exceptions import ModelError
from .parsing import RESERVED_NAMES

__all__ = [
    "MAX_NAME_LENGTH",
    "check_distinct",
    "check_name",
    "lambdify",
    "normal_form",
    "private_symbols",
]

#: Longest name accepted, in characters.
MAX_NAME_LENGTH = 100

#: The prefix of the names user symbols get in generated Python.
PYTHON_PREFIX = "_zd"


def normal_form(name: str) -> str:
    """The identifier Python's parser reads for ``name`` (Unicode NFKC).

    Parameters
    ----------
    name : str

    Returns
    -------
    str

    Examples
    --------
    >>> normal_form("ℓ"), normal_form("ｘ1"), normal_form("θ")
    ('l', 'x1', 'θ')
    """
    return unicodedata.normalize("NFKC", name)


def _spelling(name: str, normal: str) -> str:
    return "" if name == normal else f" (which Python reads as {normal!r})"


def check_name(name: str, what: str) -> str:
    """Check a declared name: an identifier free for the user.

    The rules apply to the name as Python's parser reads it
    (:func:`normal_form`), so ``"ｉｆ"`` is the keyword ``if`` and ``"ｔ"``
    the time ``t``.

    Parameters
    ----------
    name : str
        The name.
    what : str
        What it names, for the messages (``"a state"``).

    Returns
    -------
    str
        ``name``, unchanged.

    Raises
    ------
    ModelError
        For a name longer than :data:`MAX_NAME_LENGTH`, one that is not a
        Python identifier or is a keyword, one reserved by the expressions
        (``t``, ``sin``, ``pi``, ``E``...), or one starting with ``_``.

    Examples
    --------
    >>> check_name("theta", "a state")
    'theta'
    >>> check_name("ｔ", "a parameter")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ModelError: a parameter 'ｔ' (which Python reads as 't') ...
    """
    if len(name) > MAX_NAME_LENGTH:
        raise ModelError(
            f"{what} {name[:40]!r}... is {len(name)} characters long; names have at "
            f"most {MAX_NAME_LENGTH}"
        )
    normal = normal_form(name)
    spelled = f"{what} {name!r}{_spelling(name, normal)}"
    if not normal.isidentifier() or keyword.iskeyword(normal):
        raise ModelError(
            f"{spelled} is not a valid name: use a Python identifier such as "
            "'x1' or 'theta' (no brackets, spaces or operators), so that strings "
            "can use it and python-control does not read it as an indexed signal"
        )
    if normal in RESERVED_NAMES:
        raise ModelError(
            f"{spelled} is reserved ('t' is time; sin, exp, pi, E... are "
            "functions and constants of the expressions); rename it"
        )
    if normal.startswith("_"):
        raise ModelError(
            f"{spelled} starts with '_', which is reserved for zdcontrol's "
            "internal symbols; rename it"
        )
    return name


def check_distinct(names: Iterable[str], what: str) -> None:
    """Refuse names that are equal, or equal once normalised as Python does.

    Parameters
    ----------
    names : iterable of str
        The declared names.
    what : str
        What they are, for the message (``"states and parameters"``).

    Returns
    -------
    None

    Raises
    ------
    ModelError
        Naming the duplicates; names that differ only in their Unicode form
        (``"ℓ"`` and ``"l"``) are named with the form Python reads.

    Examples
    --------
    >>> check_distinct(["x1", "x2", "k"], "states and parameters")
    >>> check_distinct(["ℓ", "l"], "states and parameters")
    ... # doctest: +NORMALIZE_WHITESPACE
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ModelError: duplicate name(s) ['l'] ('ℓ' and 'l' are
    one name to Python's parser, NFKC): states and parameters need distinct names
    """
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(normal_form(name), []).append(name)
    dupes = {k: v for k, v in sorted(groups.items()) if len(v) > 1}
    if not dupes:
        return
    spellings = [v for v in dupes.values() if len(set(v)) > 1]
    note = ""
    if spellings:
        pairs = "; ".join(" and ".join(map(repr, dict.fromkeys(v))) for v in spellings)
        note = f" ({pairs} are one name to Python's parser, NFKC)"
    raise ModelError(
        f"duplicate name(s) {list(dupes)}{note}: {what} need distinct names"
    )


def private_symbols(
    symbols: Iterable[sp.Symbol], prefix: str = PYTHON_PREFIX
) -> dict[sp.Symbol, sp.Symbol]:
    """Fresh, printer-safe symbols for user symbols, one per distinct symbol.

    The ``k``-th distinct symbol becomes ``<prefix><k>_<name>`` when its name
    is an ASCII identifier (readable generated code), else ``<prefix><k>``,
    with the same assumptions. The index keeps the names distinct whatever
    the user's names (two symbols with one name and different assumptions,
    names one language reads alike, names longer than a compiler looks at).

    Parameters
    ----------
    symbols : iterable of sympy.Symbol
        In the order the names are handed out; repeats are ignored.
    prefix : str, default "_zd"
        A prefix no name of the target language's namespace starts with.

    Returns
    -------
    dict of sympy.Symbol to sympy.Symbol

    Examples
    --------
    >>> import sympy as sp
    >>> e, theta = sp.symbols("e θ", real=True)
    >>> private_symbols([e, theta, e])
    {e: _zd0_e, θ: _zd1}
    """
    out: dict[sp.Symbol, sp.Symbol] = {}
    for sym in symbols:
        if sym in out:
            continue
        tail = f"_{sym.name}" if sym.name.isascii() and sym.name.isidentifier() else ""
        out[sym] = sp.Symbol(f"{prefix}{len(out)}{tail}", **sym.assumptions0)
    return out


def _flat_symbols(args) -> list[sp.Symbol]:
    if isinstance(args, sp.Symbol):
        return [args]
    if isinstance(args, list | tuple):
        return [s for a in args for s in _flat_symbols(a)]
    return []


def _renamed(args, mapping: dict):
    if isinstance(args, sp.Symbol):
        return mapping.get(args, args)
    if isinstance(args, list | tuple):
        return type(args)(_renamed(a, mapping) for a in args)
    return args


def lambdify(args, exprs, modules: str | Sequence, *, cse: bool = False) -> Callable:
    """:func:`sympy.lambdify` with every argument symbol given a private name.

    Parameters
    ----------
    args : sympy.Symbol or nested list/tuple of them
        The arguments, as for :func:`sympy.lambdify` (entries that are not
        symbols, such as an ``IndexedBase``, are passed unchanged).
    exprs : sympy.Expr or sequence of them
        What the function returns.
    modules : str or sequence
        The printer's namespace (``"numpy"``, ``"math"``, ``"mpmath"``).
    cse : bool, default False
        Share common subexpressions.

    Returns
    -------
    callable
        Called like ``sympy.lambdify(args, exprs, modules)`` would be; its
        generated source is not kept in :mod:`linecache` (so a garbage
        collection can never remove an entry while ``linecache.checkcache``
        walks them).

    Examples
    --------
    A parameter named ``e`` stays a parameter, and Euler's number stays
    Euler's number:

    >>> import sympy as sp
    >>> e, x = sp.symbols("e x", real=True)
    >>> f = lambdify([x, e], sp.E * x + e, "numpy")
    >>> round(float(f(1.0, 0.0)), 6)
    2.718282
    """
    mapping = private_symbols(_flat_symbols(args))
    many = isinstance(exprs, list | tuple)
    items = list(exprs) if many else [exprs]
    printed = [sp.sympify(e, strict=True).xreplace(mapping) for e in items]
    function = sp.lambdify(
        _renamed(args, mapping), printed if many else printed[0], modules, cse=cse
    )
    # sympy files the generated source in linecache and deletes it when the
    # function is garbage-collected; a collection inside linecache.checkcache()
    # (pdb and doctest call it, looping over every entry) then makes it raise
    # KeyError. Without the entry there is nothing to delete mid-loop.
    linecache.cache.pop(function.__code__.co_filename, None)
    return function
