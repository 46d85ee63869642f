"""A loop fused into one generated module: :class:`CompiledLoop`.

:class:`CompiledLoop` fuses a loop's blocks into one right-hand side, its
analytic Jacobian, one output map and its guards (:mod:`zdcontrol.sim.fusion`),
prints them in the one dialect of :mod:`zdcontrol.sim.codegen` and loads
them with the integrators (:mod:`zdcontrol.sim.loader`): compiled by numba
(backend ``"numba"``) or run as plain Python (backend ``"python"``), with
the same arithmetic, so both give the same numbers. Its runs are integrated
by :mod:`zdcontrol.sim.fused_run`.
"""

from __future__ import annotations

import importlib.util
import math
import time
from collections.abc import Mapping
from typing import Literal

import control as ct
import numpy as np

from ..base.outcome import RunOutcome
from ..base.validation import check_real_array, override_values
from ..exceptions import ArgumentError
from . import loader
from .codegen import generate, jacobian, jacobian_printable
from .failures import GuardInfo, LoopMeta
from .fused_run import run_kernels, run_scipy
from .fusion import Symbols, Unfusable, form_of
from .kernels import interface
from .kernels.common import ST_BOUND, ST_X
from .kernels.runs import RUNNERS
from .options import (
    KERNEL_METHODS,
    Method,
    SolverOptions,
    check_timepts,
    solver_options,
)
from .plan import make_plan
from .response import RunInfo, check_on_failure, deliver, response
from .signature import input_array, signature_of

__all__ = ["CompiledBackend", "CompiledLoop", "numba_available"]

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


class CompiledLoop:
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

    # -- names -----------------------------------------------------------------

    @property
    def name(self) -> str:
        """The loop's name."""
        return self.signature.name

    @property
    def state_labels(self) -> list:
        """The loop's state labels."""
        return list(self.signature.state_labels)

    @property
    def input_labels(self) -> list:
        """The loop's input labels."""
        return list(self.signature.input_labels)

    @property
    def output_labels(self) -> list:
        """The loop's output labels."""
        return list(self.signature.output_labels)

    @property
    def issiso(self) -> bool:
        """Whether the loop is single-input single-output."""
        return self.signature.issiso

    @property
    def nstates(self) -> int:
        """Number of states of the loop."""
        return self.signature.nstates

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

    # -- arguments -------------------------------------------------------------

    def param_vector(self, params: Mapping[str, float] | None = None) -> np.ndarray:
        """The parameter vector for given overrides (by name).

        Parameters
        ----------
        params : mapping of str to float, optional
            Overrides of :attr:`param_defaults`.

        Returns
        -------
        numpy.ndarray
            One float per parameter, in :attr:`param_defaults`' order: the
            override where given, else the default.

        Raises
        ------
        ArgumentError
            For a name that is not a parameter of the loop, or a NaN/inf
            value.
        ArgumentTypeError
            For a value that is not a real number, or ``params`` not a dict.
        """
        values = override_values(
            self.param_defaults, params, f"the parameters of {self.name}"
        )
        return np.array(list(values.values()), dtype=float)

    def known_params(self, params: Mapping[str, float] | None) -> dict:
        """The overrides of ``params`` that name parameters of this loop.

        Names the loop knows but no fused expression uses (a loop-level
        parameter no block reads) change nothing, on every backend.

        Parameters
        ----------
        params : mapping or None
            Overrides checked against the loop.

        Returns
        -------
        dict
        """
        return {k: v for k, v in (params or {}).items() if k in self.param_defaults}

    def input_array(self, timepts: np.ndarray, inputs) -> np.ndarray:
        """Loop inputs as a ``(ninputs, len(timepts))`` array.

        Parameters
        ----------
        timepts : numpy.ndarray
            Sample times.
        inputs : float, array_like or dict
            As for :func:`~zdcontrol.simulate`.

        Returns
        -------
        numpy.ndarray
            Shape ``(ninputs, len(timepts))``, float, C-contiguous.

        Raises
        ------
        ArgumentError
            For a shape that does not fit, or a NaN/inf entry.
        ArgumentTypeError
            For values that are not real numbers.
        """
        return np.ascontiguousarray(input_array(self.signature, timepts, inputs))

    def _checked(self, timepts, x0, p, U):
        T = check_timepts(timepts)
        x0 = check_real_array(x0, "initial state", ndim=1)
        if x0.size != self.nstates:
            raise ArgumentError(
                f"the initial state has {x0.size} entries but {self.name} has "
                f"{self.nstates} states {self.state_labels}"
            )
        p = check_real_array(p, "parameter vector", ndim=1)
        if p.size != len(self.param_names):
            raise ArgumentError(
                f"the parameter vector has {p.size} entries but {self.name} has "
                f"{len(self.param_names)} parameters {self.param_names}; build it "
                "with param_vector()"
            )
        U = check_real_array(U, "inputs", ndim=2)
        if U.shape != (len(self.input_labels), T.size):
            raise ArgumentError(
                f"inputs of shape {U.shape} do not fit {len(self.input_labels)} "
                f"input(s) over {T.size} times; build them with input_array()"
            )
        return (
            T,
            np.ascontiguousarray(x0),
            np.ascontiguousarray(p),
            np.ascontiguousarray(U),
        )

    # -- runs --------------------------------------------------------------------

    def run(
        self,
        timepts,
        x0,
        p: np.ndarray,
        U: np.ndarray,
        options: SolverOptions,
        *,
        check: bool = True,
    ) -> tuple[np.ndarray, np.ndarray, RunOutcome]:
        """Integrate one run and report how it ended, without raising for it.

        Parameters
        ----------
        timepts, x0, p, U
            As :meth:`integrate`.
        options : zdcontrol.sim.options.SolverOptions
            Method, tolerances, solver options, divergence bound, step limit.
        check : bool, default True
            Check the arrays; ``False`` only for arrays checked already.

        Returns
        -------
        X, Y : numpy.ndarray
            States and outputs at every sample (NaN where the run did not
            get).
        outcome : RunOutcome
            ``"ok"``, or the failure with its time and error.

        Raises
        ------
        ArgumentError, ArgumentTypeError
            For bad arguments only.
        """
        if check:
            T, x0, p, U = self._checked(timepts, x0, p, U)
        else:
            T = timepts
        fn = self.functions()
        if options.method in KERNEL_METHODS or options.method == "auto":
            self.kernels_ready(options.method)
            X, Y, outcomes, _, _ = run_kernels(
                fn,
                self.meta,
                options.method,
                T,
                x0.reshape(1, -1),
                p.reshape(1, -1),
                U,
                options,
                np.arange(len(self.output_labels), dtype=np.int64),
                True,
            )
            return X[0], Y[0], outcomes[0]
        single = run_scipy(fn, self.meta, T, x0, p, U, options)
        return single.X, single.Y, single.outcome

    def integrate(
        self,
        timepts,
        x0,
        p: np.ndarray,
        U: np.ndarray,
        method: Method = "LSODA",
        rtol: float = 1e-8,
        atol: float = 1e-10,
        *,
        solver_kwargs: Mapping[str, float] | None = None,
        divergence_bound: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate and sample states and outputs at ``timepts``.

        Parameters
        ----------
        timepts : array_like
            Increasing sample times.
        x0 : array_like
            Initial state.
        p : numpy.ndarray
            Parameter vector (:meth:`param_vector`); its length is checked.
        U : numpy.ndarray
            Inputs (:meth:`input_array`).
        method : str, default "LSODA"
            One of :data:`~zdcontrol.sim.options.METHODS`.
        rtol, atol : float
            Solver tolerances.
        solver_kwargs : dict, optional
            ``max_step``, ``min_step``, ``first_step``.
        divergence_bound : float, optional
            Stop with a :class:`~zdcontrol.DivergenceError` when a state or
            output exceeds it in magnitude.

        Returns
        -------
        X, Y : numpy.ndarray
            States ``(nstates, N)`` and outputs ``(noutputs, N)``.

        Raises
        ------
        SingularityError
            When a controller guard trips (its divisor gets too small).
        DivergenceError
            When a state or output leaves the divergence bound.
        SimulationError
            When the solver fails or a value is not finite.
        ArgumentError, ArgumentTypeError
            For bad arguments (lengths, NaN, unknown options).
        """
        options = solver_options(method, rtol, atol, solver_kwargs, divergence_bound)
        X, Y, outcome = self.run(timepts, x0, p, U, options)
        if outcome.error is not None:
            raise outcome.error
        return X, Y

    def simulate(
        self,
        timepts,
        initial_state,
        inputs=0,
        params: Mapping[str, float] | None = None,
        *,
        method: Method = "LSODA",
        rtol: float = 1e-8,
        atol: float = 1e-10,
        solver_kwargs: Mapping[str, float] | None = None,
        divergence_bound: float | None = None,
        on_failure: Literal["raise", "return"] = "raise",
    ) -> ct.TimeResponseData:
        """Simulate and return python-control's time response.

        The arguments are checked by the run plan of every entry point and
        the response is built by the one builder
        (:mod:`zdcontrol.sim.response`).

        Parameters
        ----------
        timepts : array_like
            Increasing sample times.
        initial_state : dict or array_like
            Initial state (names or a vector).
        inputs : float, array_like or dict, default 0
            As for :func:`~zdcontrol.simulate`.
        params : mapping, optional
            Parameter overrides by name.
        method, rtol, atol, solver_kwargs, divergence_bound, on_failure
            As :func:`~zdcontrol.simulate`.

        Returns
        -------
        control.TimeResponseData
            With ``outcome`` and ``info`` (see :func:`~zdcontrol.simulate`).

        Raises
        ------
        SingularityError, DivergenceError, SimulationError
            With ``on_failure="raise"``, as :meth:`integrate`.
        ArgumentError, ArgumentTypeError
            For bad arguments.
        """
        check_on_failure(on_failure)
        plan = make_plan(
            self.signature,
            timepts,
            inputs=inputs,
            initial_state=initial_state,
            params=params,
            backend=self.backend,
            method=method,
            rtol=rtol,
            atol=atol,
            solver_kwargs=solver_kwargs,
            divergence_bound=divergence_bound,
            on_failure=on_failure,
        )
        start = time.perf_counter()
        p = self.param_vector(self.known_params(plan.params[0]))
        X, Y, outcome = self.run(
            plan.timepts, plan.initial_states[0], p, plan.inputs, plan.options,
            check=False,
        )  # fmt: skip
        info = RunInfo(
            self.backend, 0.0, time.perf_counter() - start, plan.options.method
        )
        resp = response(
            self.signature,
            plan.timepts,
            X,
            Y,
            plan.inputs,
            outcome,
            info,
            plan.params[0],
        )
        return deliver([resp], plan.on_failure)[0]

    def response(self, T, X, Y, U, params=None) -> ct.TimeResponseData:
        """Wrap sampled arrays of a finished run in a :class:`control.TimeResponseData`.

        Parameters
        ----------
        T, X, Y, U : numpy.ndarray
            Times, states, outputs and inputs.
        params : mapping, optional
            The parameter overrides used (stored on the response).

        Returns
        -------
        control.TimeResponseData
            With an ``"ok"`` outcome at ``T[-1]``.
        """
        info = RunInfo(self.backend, 0.0, 0.0)
        return response(
            self.signature, T, X, Y, U, RunOutcome("ok", float(T[-1])), info, params
        )
