"""The runs of a fused loop: arguments, integration and responses.

:class:`LoopRuns` is the half of :class:`~zdcontrol.sim.compiled.CompiledLoop`
that checks a run's arguments and integrates it with the loaded functions
(:mod:`zdcontrol.sim.fused_run`); the other half (:mod:`.compiled`) fuses the
loop and loads those functions.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Literal

import control as ct
import numpy as np

from ..base.outcome import RunOutcome
from ..base.validation import check_real_array, override_values
from ..exceptions import ArgumentError
from .failures import LoopMeta
from .fused_run import run_kernels, run_scipy
from .options import (
    KERNEL_METHODS,
    Method,
    SolverOptions,
    check_timepts,
    solver_options,
)
from .plan import make_plan
from .response import RunInfo, check_on_failure, deliver, response
from .signature import LoopSignature, input_array

__all__ = ["LoopRuns"]


class LoopRuns:
    """Arguments, runs and responses of a fused loop (a mixin).

    The class that mixes it in (:class:`~zdcontrol.sim.compiled.CompiledLoop`)
    provides its :class:`~zdcontrol.sim.signature.LoopSignature` (the names
    are read from it), the loop's metadata and parameters, ``backend``,
    ``functions()`` and ``kernels_ready()``.
    """

    signature: LoopSignature
    meta: LoopMeta
    backend: str
    param_names: list
    param_defaults: dict
    functions: Callable[[], dict]
    kernels_ready: Callable[[str], float]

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
