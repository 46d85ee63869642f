"""A loop fused into one generated module: :class:`CompiledLoop`.

:class:`CompiledLoop` fuses a loop's blocks into one right-hand side, its
analytic Jacobian, one output map and its guards (:mod:`zdcontrol.sim.fusion`),
prints them in the one dialect of :mod:`zdcontrol.sim.codegen` and loads
them with the integrators (:mod:`zdcontrol.sim.loader`): compiled by numba
(backend ``"numba"``) or run as plain Python (backend ``"python"``), with
the same arithmetic, so both give the same numbers. Its runs (arguments,
integration, responses) are :class:`~zdcontrol.sim.compiled_runs.LoopRuns`;
which backend a name means is :mod:`zdcontrol.sim.jit`.
"""

from __future__ import annotations

import math
import time

import control as ct
import numpy as np

from . import loader
from .codegen import generate, jacobian, jacobian_printable
from .compiled_runs import LoopRuns
from .failures import GuardInfo, LoopMeta
from .fused_run import run_kernels
from .fusion import Symbols, Unfusable, form_of
from .jit import CompiledBackend, jit_for, numba_available
from .kernels import interface
from .kernels.common import ST_BOUND, ST_X
from .kernels.runs import RUNNERS
from .options import SolverOptions
from .signature import signature_of

__all__ = ["CompiledBackend", "CompiledLoop", "numba_available"]


class CompiledLoop(LoopRuns):
    """A loop fused into one compiled right-hand side, Jacobian and output map.

    Build it with :func:`~zdcontrol.compile_loop` (or let
    :func:`~zdcontrol.simulate` do it), which caches it per loop and
    content. It is picklable (it carries its generated source, not the
    loop), so it can be sent to worker processes.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop (see :func:`~zdcontrol.compile_loop`).
    backend : {"auto", "python", "numba", "compiled"}, default "auto"
        ``"numba"``: numba-compiled functions; ``"python"``: plain generated
        Python; ``"auto"`` and ``"compiled"``: numba when it is installed.

    Raises
    ------
    ModelError
        If a block cannot be fused or the loop has an algebraic loop.
    ArgumentError
        For an unknown backend, or ``"numba"`` without numba.

    Attributes
    ----------
    name : str
        The loop's name.
    signature : zdcontrol.sim.signature.LoopSignature
        Its signal and parameter names.
    state_labels, input_labels, output_labels : list of str
        The loop's signal labels.
    param_names : list of str
        The parameters that stay overridable (by name, through ``params``).
    param_defaults : dict
        Their default values.
    backend : {"python", "numba"}
        How the functions are compiled.
    fuse_time : float
        Seconds spent in sympy: composing the blocks, deriving the Jacobian,
        eliminating common subexpressions and printing the source. With the
        ``"python"`` backend the Jacobian is derived when a method first
        needs it (LSODA's stiff phase, BDF, Radau), and its seconds are added
        then.
    build_time : float
        Seconds spent loading the source and compiling it (numba, or loading
        numba's disk cache).
    source : str
        The generated Python source (reading it derives the Jacobian if it
        is not yet).

    Examples
    --------
    >>> import pickle, numpy as np, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("sin(t)", 4))
    >>> compiled = CompiledLoop(loop, backend="python")
    >>> compiled.nstates, compiled.output_labels
    (4, ['y', 'yd', 'e', 'u', 'x1', 'x2', 'x3', 'x4'])
    >>> compiled.param_defaults["K_s"]
    1.61
    >>> copy = pickle.loads(pickle.dumps(compiled))  # as sent to a worker
    >>> T = np.linspace(0, 1, 11)
    >>> resp = copy.simulate(T, np.zeros(4))
    >>> reference = zd.simulate(loop, T, backend="control")
    >>> bool(np.allclose(resp.outputs, reference.outputs, atol=1e-8))
    True
    """

    def __init__(self, loop: ct.InputOutputSystem, backend: CompiledBackend = "auto"):
        jit = jit_for(backend)
        start = time.perf_counter()
        self.signature = signature_of(loop)
        syms = Symbols()
        form = form_of(loop, syms)
        loop_params = getattr(loop, "params", None) or {}
        for name in syms.defaults:
            if name in loop_params:
                syms.defaults[name] = float(loop_params[name])
        self.param_names = list(syms.params)
        self.param_defaults = dict(syms.defaults)
        self.meta = LoopMeta(
            loop.name,
            self.signature.state_labels,
            self.signature.output_labels,
            tuple(
                GuardInfo(
                    g.block, g.description, g.tol, g.max_ratio, len(g.seen), g.advice
                )
                for g in form.guards
            ),
        )
        params = list(syms.params.values())
        self._jac: str | None = None
        self._jac_form: tuple | None = (form, params)
        self.fuse_time = 0.0
        try:
            self._base = generate(form, params, stamp=f"kernels {interface.digest()}")
            if jit or not jacobian_printable(form):
                self._jacobian()
        except NotImplementedError as exc:
            raise Unfusable(
                loop.name, f"has an expression with no code printer: {exc}"
            ) from exc
        self.fuse_time += time.perf_counter() - start
        self.backend = "numba" if jit else "python"
        self._ns: dict | None = None
        self.build_time = self._build()

    def _jacobian(self) -> str:
        """The source of ``jac``, derived at the first need (seconds in fuse_time)."""
        if self._jac is None:
            assert self._jac_form is not None
            start = time.perf_counter()
            self._jac = jacobian(*self._jac_form)
            self._jac_form = None
            self.fuse_time += time.perf_counter() - start
        return self._jac

    @property
    def source(self) -> str:
        """The generated Python source, the Jacobian included."""
        return self._base + self._jacobian()

    @property
    def compile_time(self) -> float:
        """Total compilation cost in seconds (``fuse_time + build_time``)."""
        return self.fuse_time + self.build_time

    # -- the generated module ------------------------------------------------------

    def __getstate__(self):
        self._jacobian()  # a worker gets source text, not sympy expressions
        state = dict(self.__dict__)
        state["_ns"] = None
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    def as_backend(self, backend: str) -> CompiledLoop:
        """The same fused loop for another backend (no second sympy pass).

        Parameters
        ----------
        backend : {"python", "numba"}

        Returns
        -------
        CompiledLoop
        """
        clone = object.__new__(CompiledLoop)
        clone.__setstate__(self.__getstate__())
        clone.backend = backend
        clone.fuse_time = 0.0
        clone.build_time = clone._build()
        return clone

    def _build(self) -> float:
        """Load the module (and, for numba, compile the scipy path): seconds."""
        start = time.perf_counter()
        try:
            self._warm_up()
        except Exception:  # a damaged numba cache entry: rebuild it once
            if self.backend != "numba":
                raise
            loader.forget(self.source)
            self._ns = None
            self._warm_up()
        return time.perf_counter() - start

    def functions(self) -> dict:
        """The loaded module: the loop's functions and the integrators.

        Returns
        -------
        dict
        """
        if self._ns is None:
            if self.backend == "numba" or self._jac is not None:
                self._ns = loader.load(self.source, self.backend == "numba")
            else:
                self._ns = loader.load(self._base, False, self._jacobian)
        return self._ns

    def _warm_up(self):
        # Compile (or load from numba's cache) the functions of the scipy
        # path with the argument types the integrators use, so that
        # compilation is not billed to integration; the values are discarded.
        fn = self.functions()
        if self.backend != "numba":
            return
        n, T = self.nstates, np.array([0.0, 1.0])
        p = np.array(list(self.param_defaults.values()), dtype=float)
        U = np.zeros((len(self.input_labels), 2))
        st = np.zeros(ST_X + n)
        st[ST_BOUND] = math.inf
        with np.errstate(all="ignore"):
            fn["ode_rhs"](0.0, np.zeros(n), p, T, U, st)
            fn["ode_jac"](0.0, np.zeros(n), p, T, U, st)
            fn["sample_all"](
                T, np.zeros((n, 2)), p, T, U, math.inf,
                np.zeros((len(self.output_labels), 2)),
                np.zeros(2 * len(self.meta.guards)), 2,
            )  # fmt: skip

    def kernels_ready(self, method: str) -> float:
        """Compile a batch kernel (numba) if it is not yet: seconds spent.

        Parameters
        ----------
        method : {"adams", "dopri5", "auto"}
            The kernel (``"auto"`` runs Adams).

        Returns
        -------
        float
        """
        integrator = "adams" if method == "auto" else method
        fn = self.functions()
        if self.backend != "numba" or fn[RUNNERS[integrator]].signatures:
            return 0.0
        start = time.perf_counter()
        X0 = np.zeros((1, self.nstates))
        P = np.array([list(self.param_defaults.values())], dtype=float)
        T = np.array([0.0, 1e-9])
        U = np.zeros((len(self.input_labels), 2))
        sel = np.arange(len(self.output_labels), dtype=np.int64)
        options = SolverOptions()
        try:
            run_kernels(fn, self.meta, integrator, T, X0, P, U, options, sel, True)
        except Exception:  # a damaged numba cache entry: rebuild it once
            loader.forget(self.source)
            self._ns = None
            self._warm_up()
            fn = self.functions()
            run_kernels(fn, self.meta, integrator, T, X0, P, U, options, sel, True)
        return time.perf_counter() - start
