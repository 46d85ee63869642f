"""Signal names and symbols of the references: ``yd[k]``, ``yd<i>[k]``."""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

__all__ = [
    "reference_names",
    "reference_signal_names",
    "reference_symbols",
    "signal_index",
]


def reference_signal_names(order: int, prefix: str = "yd") -> list[str]:
    """Signal names ``yd[0] .. yd[order]`` of a reference of a given order.

    Parameters
    ----------
    order : int
        Highest derivative.
    prefix : str, default "yd"
        Signal base name.

    Returns
    -------
    list of str
    """
    return [f"{prefix}[{k}]" for k in range(order + 1)]


def reference_symbols(orders):
    """The sympy symbols that stand for the reference signals in a law.

    One output of order ``r``: ``yd0 .. ydr`` for ``yd[0] .. yd[r]``. Several
    outputs: ``yd<i>_<k>`` for ``yd<i>[k]``, per output (``i`` from 1). The
    block built from a law maps them to the signals of :func:`reference_names`,
    in order.

    Parameters
    ----------
    orders : int or sequence of int
        The highest derivative (one output), or one per output.

    Returns
    -------
    tuple
        A tuple of symbols for an ``int``; one tuple per output for a
        sequence (the one-output names when it has one entry).

    Examples
    --------
    >>> reference_symbols(2)
    (yd0, yd1, yd2)
    >>> reference_symbols([1, 2])
    ((yd1_0, yd1_1), (yd2_0, yd2_1, yd2_2))
    """
    if isinstance(orders, int):
        return tuple(sp.symbols(f"yd0:{orders + 1}", real=True))
    orders = list(orders)
    if len(orders) == 1:
        return (reference_symbols(orders[0]),)
    return tuple(
        tuple(sp.Symbol(f"yd{i + 1}_{k}", real=True) for k in range(r + 1))
        for i, r in enumerate(orders)
    )


def signal_index(name: str, prefix: str = "yd") -> int | None:
    """The derivative order ``k`` of a signal named ``prefix[k]``, else None.

    Parameters
    ----------
    name : str
        A signal name such as ``"yd[3]"`` (a loop may prefix it with a block
        name and a delimiter, which are ignored when they end in ``prefix``).
    prefix : str, default "yd"
        Signal base name.

    Returns
    -------
    int or None

    Examples
    --------
    >>> signal_index("yd[3]"), signal_index("ref_yd[0]"), signal_index("u")
    (3, 0, None)
    """
    head, sep, tail = name.rpartition("[")
    if not sep or not tail.endswith("]") or not head.endswith(prefix):
        return None
    digits = tail[:-1]
    return int(digits) if digits.isdigit() else None


def reference_names(orders: Sequence[int]) -> list[list[str]]:
    """Signal names ``yd<i>[0..r_i]`` per output (``yd[k]`` for one output).

    Parameters
    ----------
    orders : sequence of int
        The highest derivative per output.

    Returns
    -------
    list of list of str

    Examples
    --------
    >>> reference_names([2]), reference_names([1, 1])
    ([['yd[0]', 'yd[1]', 'yd[2]']], [['yd1[0]', 'yd1[1]'], ['yd2[0]', 'yd2[1]']])
    """
    if len(orders) == 1:
        return [reference_signal_names(orders[0])]
    return [reference_signal_names(r, f"yd{i + 1}") for i, r in enumerate(orders)]
