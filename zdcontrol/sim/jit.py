"""Which compiled backend a name means: numba or plain generated Python.

Kept apart from :mod:`.compiled` so that the cache and the namespace can ask
whether numba is there without loading the fused-loop machinery.
"""

from __future__ import annotations

import importlib.util
from typing import Literal

from ..exceptions import ArgumentError

__all__ = ["CompiledBackend", "jit_for", "numba_available"]

CompiledBackend = Literal["auto", "python", "numba", "compiled"]


def numba_available() -> bool:
    """Whether numba can be imported (the ``"numba"`` backend needs it).

    Returns
    -------
    bool

    Examples
    --------
    >>> import importlib.util
    >>> numba_available() == (importlib.util.find_spec("numba") is not None)
    True
    """
    return importlib.util.find_spec("numba") is not None


def jit_for(backend: str) -> bool:
    """Whether a compiled backend name means numba (after checking it).

    Parameters
    ----------
    backend : {"auto", "python", "numba", "compiled"}

    Returns
    -------
    bool

    Raises
    ------
    ArgumentError
        For another name, or ``"numba"`` without numba.
    """
    if backend == "python":
        return False
    if backend == "numba":
        if not numba_available():
            raise ArgumentError(
                "backend='numba' needs numba, which is not installed: install it "
                "(pip install numba) or use backend='python'"
            )
        return True
    if backend in ("auto", "compiled"):
        return numba_available()
    raise ArgumentError(
        f"unknown compiled backend {backend!r}; choose one of "
        "['auto', 'python', 'numba', 'compiled']"
    )
