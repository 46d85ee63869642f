"""The kernel interface: the integrators bound to one loop's generated functions.

The integrators (:mod:`~zdcontrol.sim.kernels.common`,
:mod:`~zdcontrol.sim.kernels.adams`, :mod:`~zdcontrol.sim.kernels.dopri`)
call the loop through the names ``call_rhs``, ``call_jac``,
``call_outputs`` and ``call_guards``. :func:`bind` gives each of their
functions a copy bound to the loop module's namespace (the same code object,
``types.FunctionType`` with the loop's globals and, for numba's cache, the
loop module's file name), in which those names are the loop's own
functions:

- with numba, ``call_rhs`` *is* the jitted ``rhs``, and every kernel function
  is jitted there (``nogil``, ``error_model="numpy"``, no fast-math, so that
  the arithmetic is IEEE's and that of plain Python), so numba compiles
  direct calls and caches the machine code next to the loop's module;
- without numba, ``call_rhs`` wraps ``rhs`` so that Python's exceptions
  from the arithmetic (``math.sqrt`` of a negative, ``1/0.0``,
  ``math.exp(1000)``) become the code of a non-finite value, which is what
  numba's IEEE arithmetic gives there.

No source text is read or rewritten: the kernels are ordinary functions,
importable and readable where they are written.
"""

from __future__ import annotations

import hashlib
import math
import types
from collections.abc import Callable

import numpy as np

from ..codegen import RHS_NONFINITE
from . import adams, common, dopri, runs

__all__ = ["KERNEL_MODULES", "LOOP_FUNCTIONS", "bind", "bind_python", "digest"]

#: The modules whose ``KERNEL_FUNCTIONS`` are bound into a loop's module.
KERNEL_MODULES = (common, adams, dopri, runs)


#: The loop's generated functions and the interface name of each.
LOOP_FUNCTIONS = {
    "rhs": "call_rhs",
    "jac": "call_jac",
    "outputs": "call_outputs",
    "guards": "call_guards",
}


def _functions():
    return [f for module in KERNEL_MODULES for f in module.KERNEL_FUNCTIONS]


def _bound_functions():
    """Every function bound into a loop's module (the runner once)."""
    return [*_functions(), runs.run_chunk]


def digest() -> str:
    """A digest of the integrators' code (constants and tableau rows included).

    Written into every generated module, so that a new version of the
    integrators gets new cache entries.

    Returns
    -------
    str
    """
    h = hashlib.sha256()
    for f in _bound_functions():
        code = f.__code__
        h.update(f"{f.__module__}.{f.__name__}".encode())
        h.update(code.co_code)
        h.update(repr(code.co_consts).encode())
        for name in code.co_names:
            value = f.__globals__.get(name)
            if isinstance(value, int | float | tuple):
                h.update(f"{name}={value!r}".encode())
    return h.hexdigest()[:16]


def _python_safe(fn: Callable) -> Callable:
    """``fn`` returning the non-finite code where Python's arithmetic raises."""

    def call(*args):
        try:
            return fn(*args)
        except (ArithmeticError, ValueError):
            return RHS_NONFINITE

    return call


def bind(namespace: dict, jit: Callable | None, filename: str) -> None:
    """Bind the integrators into a loop's module namespace.

    Parameters
    ----------
    namespace : dict
        The loop module's globals, holding the generated ``rhs``, ``jac``,
        ``outputs``, ``guards`` (jitted already when ``jit`` is given).
    jit : callable or None
        The numba decorator (``numba.njit(...)``), or None for plain Python.
    filename : str
        The loop module's file name (numba keeps its cache next to it).

    Raises
    ------
    RuntimeError
        If two integrator modules disagree on a shared global (a bug).
    """
    for name, alias in LOOP_FUNCTIONS.items():
        fn = namespace[name]
        namespace[alias] = fn if jit is not None else _python_safe(fn)
    own = {f.__name__ for f in _functions()} | set(LOOP_FUNCTIONS.values())
    own |= {"kernel_run", *runs.ENTRY_POINTS}
    for f in _bound_functions():
        for name in f.__code__.co_names:
            if name in own or name not in f.__globals__:
                continue
            value = f.__globals__[name]
            if name in namespace and namespace[name] is not value:
                raise RuntimeError(f"kernel global {name!r} bound twice")
            namespace[name] = value
    for f in _functions():
        namespace[f.__name__] = _bound(f, namespace, f.__name__, jit, filename)
    for entry, integrator in runs.ENTRY_POINTS.items():
        own_globals = {**namespace, "kernel_run": namespace[integrator]}
        namespace[entry] = _bound(runs.run_chunk, own_globals, entry, jit, filename)


def _bound(f: Callable, namespace: dict, name: str, jit, filename: str) -> Callable:
    """``f``'s code as the function ``name`` of the loop's module ``namespace``.

    The code keeps its first line and takes the loop module's file name, so
    numba caches it next to that module under ``name`` (its qualified name).
    """
    code = f.__code__.replace(co_filename=filename)
    bound = types.FunctionType(code, namespace, name, f.__defaults__)
    bound.__module__ = namespace.get("__name__", bound.__module__)
    bound.__qualname__ = name
    return bound if jit is None else jit(bound)


def bind_python(rhs: Callable, outputs: Callable, jac=None, guards=None) -> dict:
    """The integrators bound to plain Python functions (for tests and examples).

    Parameters
    ----------
    rhs, outputs : callable
        ``rhs(t, x, p, T, U, out) -> int`` and ``outputs(t, x, p, T, U, y) ->
        int``, as generated (see :mod:`zdcontrol.sim.codegen`).
    jac, guards : callable, optional
        Default: no analytic Jacobian (forward differences) and no guards.

    Returns
    -------
    dict
        The namespace, with ``adams_run``, ``dopri_run``, ``run_adams``,
        ``ode_rhs``, ``ode_jac``...

    Examples
    --------
    Python's arithmetic errors become the non-finite code, as numba's IEEE
    arithmetic gives there:

    >>> import math, numpy as np
    >>> from zdcontrol.sim.codegen import RHS_NONFINITE
    >>> def root(t, x, p, T, U, out):
    ...     out[0] = -math.sqrt(x[0])
    ...     return 0
    >>> kernel = bind_python(root, lambda t, x, p, T, U, y: 0)
    >>> sorted(k for k in kernel if k.endswith("_run"))
    ['adams_run', 'dopri_run']
    >>> code = kernel["call_rhs"](0.0, np.array([-1.0]), None, None, None, [0.0])
    >>> code == RHS_NONFINITE
    True
    """
    namespace: dict = {
        "__name__": "zdcontrol_kernel_python",
        "math": math,
        "np": np,
        "rhs": rhs,
        "outputs": outputs,
        "jac": jac or (lambda t, x, p, T, U, out: RHS_NONFINITE),
        "guards": guards or (lambda t, x, p, T, U, g: 0),
    }
    bind(namespace, None, "<zdcontrol kernels>")
    return namespace
