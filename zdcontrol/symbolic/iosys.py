"""python-control blocks generated from sympy expressions.

:class:`SymbolicIOSystem` is a :class:`control.NonlinearIOSystem` whose
update and output functions are lambdified (with common-subexpression
elimination) from sympy expressions that the block keeps, so that a
backend can later fuse a whole interconnection into one function.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import control as ct
import numpy as np
import sympy as sp

from ..base.outcome import guard_holds, singularity_error
from ..base.validation import check_real
from ..exceptions import (
    ArgumentTypeError,
    ModelError,
    SimulationError,
    SingularityError,
)
from . import pickling  # noqa: F401  (registers the loops' pickle reducers)
from .names import lambdify
from .parsing import check_expression

__all__ = ["TIME", "Guard", "SymbolicIOSystem"]

#: The time symbol used by every time-varying block of zdcontrol.
TIME = sp.Symbol("t", real=True)


@dataclass(frozen=True)
class Guard:
    """A divisor that must stay away from zero while a block is evaluated.

    The guard trips when ``|expr| < tol`` or, when a numerator is given, when
    ``|numerator / expr| > max_ratio`` (the quotient blows up before the
    divisor reaches ``tol``, as near a singular set that is approached
    asymptotically).

    Parameters
    ----------
    expr : sympy.Expr
        The divisor, in the block's inputs and states (and time).
    tol : float
        Absolute tolerance on ``|expr|``.
    description : str
        What the expression is, used in the error message.
    numerator : sympy.Expr, default 0
        What is divided by ``expr``.
    max_ratio : float, default inf
        Largest admissible ``|numerator / expr|``.
    advice : str, default ""
        What the singularity message advises when the guard trips (the
        block knows its model's Case: a Case I divisor never vanishes, a
        Case II one does on the DBZ set); empty for the general advice of
        :func:`~zdcontrol.base.outcome.singularity_error`.
    """

    expr: sp.Expr
    tol: float
    description: str
    numerator: sp.Expr = sp.S.Zero
    max_ratio: float = float("inf")
    advice: str = ""

    def __post_init__(self):
        what = f"the guard {self.description!r}"
        object.__setattr__(self, "expr", check_expression(self.expr, what))
        numerator = check_expression(self.numerator, f"the numerator of {what}")
        object.__setattr__(self, "numerator", numerator)
        object.__setattr__(self, "tol", check_real(self.tol, "tol", low=0))
        ratio = check_real(self.max_ratio, "max_ratio", low=0, allow_inf=True)
        object.__setattr__(self, "max_ratio", ratio)
        if not isinstance(self.advice, str):
            raise ArgumentTypeError(
                f"advice must be a str, got {type(self.advice).__name__}"
            )


#: The attributes holding lambdified functions (not pickled, rebuilt).
_LAMBDIFIED = ("_out_fun", "_upd_fun", "_guard_fun")


def _lambdify(args, exprs):
    # user symbols get private names: a parameter `e` or `arcsin` must not
    # shadow the printer's namespace (names.lambdify)
    return lambdify(args, list(exprs), "numpy", cse=True)


class SymbolicIOSystem(ct.NonlinearIOSystem):
    """A nonlinear I/O system defined by sympy expressions.

    Parameters
    ----------
    states : sequence of sympy.Symbol
        State symbols, in order (may be empty for a static block).
    inputs : sequence of sympy.Symbol
        Input symbols, in order.
    dynamics : sequence of sympy.Expr
        Right-hand side ``dx/dt``, one expression per state.
    outputs : sequence of sympy.Expr
        Output expressions.
    params : mapping of sympy.Symbol to float, optional
        Parameters that stay symbolic in the expressions, with their default
        values. They can be overridden through python-control's ``params``
        keyword, by name.
    state_names, input_names, output_names : list of str, optional
        Signal names; default to the symbol names (outputs default to
        ``y[i]``).
    name : str, optional
        System name.
    guards : sequence of Guard, optional
        Divisors checked each time the outputs are evaluated (python-control
        evaluates a block's outputs before its update at every step, so this
        covers blocks with states too). A failing guard is recorded in
        :attr:`singularity` (the outputs are then zero) and raised as
        :class:`SingularityError` at the block's next evaluation at another
        time, or by :func:`~zdcontrol.simulate` at the end of a run.
    guard_state_slice : slice, optional
        Which inputs to report as the plant state ``x`` in a
        :class:`SingularityError` (default: all inputs); kept as
        ``guard_slice``.

    Attributes
    ----------
    sym_states, sym_inputs, sym_dynamics, sym_outputs : tuple
        The symbolic definition of the block.
    sym_params : dict
        Symbolic parameters and their default values.
    singularity : SingularityError or None
        The pending guard failure of the latest output evaluation, if any.

    Raises
    ------
    ModelError
        If the number of dynamics expressions differs from the number of
        states.

    Notes
    -----
    Blocks pickle (for process pools): the sympy expressions are pickled and
    the lambdified functions rebuilt from them on unpickling.

    Examples
    --------
    A first-order lag ``dx/dt = -a x + u`` whose pole ``a`` stays a
    parameter:

    >>> import sympy as sp
    >>> x, u, a = sp.symbols("x u a")
    >>> lag = SymbolicIOSystem(states=[x], inputs=[u], dynamics=[-a * x + u],
    ...                        outputs=[x], params={a: 2.0}, output_names=["y"],
    ...                        name="lag")
    >>> lag.state_labels, lag.input_labels, lag.output_labels, lag.params
    (['x'], ['u'], ['y'], {'a': 2.0})
    >>> float(lag.dynamics(0, [1.0], [0.5])[0])
    -1.5
    >>> float(lag.dynamics(0, [1.0], [0.5], params={"a": 1.0})[0])
    -0.5
    >>> lag.sym_dynamics
    (-a*x + u,)
    """

    def __init__(
        self,
        *,
        states: Sequence[sp.Symbol],
        inputs: Sequence[sp.Symbol],
        dynamics: Sequence[sp.Expr],
        outputs: Sequence[sp.Expr],
        params: Mapping[sp.Symbol, float] | None = None,
        state_names: Sequence[str] | None = None,
        input_names: Sequence[str] | None = None,
        output_names: Sequence[str] | None = None,
        name: str | None = None,
        guards: Sequence[Guard] = (),
        guard_state_slice: slice | None = None,
    ):
        self.sym_states = tuple(states)
        self.sym_inputs = tuple(inputs)
        self.sym_dynamics = tuple(
            check_expression(e, f"dynamics {i} of block {name!r}")
            for i, e in enumerate(dynamics)
        )
        self.sym_outputs = tuple(
            check_expression(e, f"output {i} of block {name!r}")
            for i, e in enumerate(outputs)
        )
        self.sym_params = dict(params or {})
        self.sym_time = TIME
        self.guards = tuple(guards)
        #: a failing guard or a non-finite output, pending (see _output)
        self.singularity: SingularityError | SimulationError | None = None
        self.guard_slice = guard_state_slice or slice(None)
        if len(self.sym_dynamics) != len(self.sym_states):
            raise ModelError(
                f"block {name!r} has {len(self.sym_states)} states but "
                f"{len(self.sym_dynamics)} dynamics expressions; give one d/dt "
                "expression per state"
            )

        self._pnames = [str(p) for p in self.sym_params]
        self._pdefaults = [float(v) for v in self.sym_params.values()]
        self._build_functions()
        nstates = len(self.sym_states)
        super().__init__(
            self._update if nstates else self._no_update,
            self._output,
            params=dict(zip(self._pnames, self._pdefaults, strict=True)),
            states=list(state_names or [str(s) for s in self.sym_states]) or 0,
            inputs=list(input_names or [str(s) for s in self.sym_inputs]) or 0,
            outputs=list(output_names or [f"y[{i}]" for i in range(len(outputs))]),
            name=name,
        )

    def _build_functions(self):
        # Lambdified from the kept expressions; rebuilt after unpickling.
        psyms = list(self.sym_params)
        args = [TIME, list(self.sym_states), list(self.sym_inputs), psyms]
        self._out_fun = _lambdify(args, self.sym_outputs)
        self._upd_fun = _lambdify(args, self.sym_dynamics) if self.sym_states else None
        self._guard_fun = (
            _lambdify(args, [e for g in self.guards for e in (g.expr, g.numerator)])
            if self.guards
            else None
        )

    def __getstate__(self):
        # The lambdified functions do not pickle; the expressions they come
        # from do, and rebuild them (blocks can go to worker processes).
        state = dict(self.__dict__)
        for key in _LAMBDIFIED:
            state.pop(key, None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._build_functions()

    def __copy__(self):
        # A copy for one run (the python-control backend evaluates a private
        # copy of the loop per run): the expressions and lambdified functions
        # are shared, the per-run state is not: the parameter dictionaries,
        # the pending singularity, and python-control's update/output
        # functions, bound to the copy.
        clone = object.__new__(type(self))
        clone.__dict__.update(self.__dict__)
        clone.params = dict(self.params)
        clone._current_params = dict(getattr(self, "_current_params", self.params))
        clone.singularity = None
        clone.updfcn = clone._update if self.sym_states else clone._no_update
        clone.outfcn = clone._output
        return clone

    def _pvec(self, params):
        if not params:
            return self._pdefaults
        return [
            params.get(n, d) for n, d in zip(self._pnames, self._pdefaults, strict=True)
        ]

    def _guard_failure(self, t, x, u, p):
        """Return the first failing guard as a SingularityError, or None."""
        values = self._guard_fun(t, x, u, p)
        for i, guard in enumerate(self.guards):
            value, num = values[2 * i], values[2 * i + 1]
            if guard_holds(value, num, guard.tol, guard.max_ratio):
                continue
            seen = np.asarray(u, dtype=float)[self.guard_slice]
            return singularity_error(
                self.name,
                guard.description,
                guard.tol,
                guard.max_ratio,
                t,
                seen,
                value,
                advice=guard.advice,
                numerator=num,
            )
        return None

    def _finite(self, values, what, t):
        arr = np.asarray(values, dtype=float).reshape(-1)
        if not np.all(np.isfinite(arr)):
            raise SimulationError(
                f"{self.name}: non-finite {what} at t = {t:.6g}: {arr}", t=float(t)
            )
        return arr

    def _no_update(self, t, x, u, params):
        # a method rather than python-control's default lambda: it pickles
        return np.zeros(0)

    def _update(self, t, x, u, params):
        return self._finite(
            self._upd_fun(t, x, u, self._pvec(params)), "state derivative", t
        )

    def _output(self, t, x, u, params):
        # python-control evaluates static blocks several times per step, the
        # first time with inputs that are not yet propagated (zeros). So a
        # failing guard or a non-finite output is only *pending* until the
        # block is evaluated at the same time again: a later pass with valid
        # inputs clears it, and a call at another time confirms it and raises.
        pending = self.singularity
        if pending is not None and pending.t != t:
            self.singularity = None
            raise pending
        p = self._pvec(params)
        failure = None
        if self._guard_fun is not None:
            failure = self._guard_failure(t, x, u, p)
        if failure is None:
            y = np.asarray(self._out_fun(t, x, u, p), dtype=float).reshape(-1)
            if np.all(np.isfinite(y)):
                self.singularity = None
                return y
            failure = SimulationError(
                f"{self.name}: non-finite output at t = {t:.6g}: {y}", t=float(t)
            )
        self.singularity = failure
        return np.zeros(self.noutputs)

    @property
    def expressions(self) -> dict:
        """The block's symbolic definition as a dictionary.

        Returns
        -------
        dict
            Keys ``states``, ``inputs``, ``dynamics``, ``outputs``, ``params``
            and ``time``.
        """
        return {
            "states": self.sym_states,
            "inputs": self.sym_inputs,
            "dynamics": self.sym_dynamics,
            "outputs": self.sym_outputs,
            "params": dict(self.sym_params),
            "time": self.sym_time,
        }

    def _repr_latex_(self) -> str:
        rows = [
            rf"\dot{{{sp.latex(s)}}} &= {sp.latex(e)}"
            for s, e in zip(self.sym_states, self.sym_dynamics, strict=True)
        ]
        rows += [
            rf"\mathrm{{{name}}} &= {sp.latex(e)}".replace("[", "_{").replace("]", "}")
            for name, e in zip(self.output_labels, self.sym_outputs, strict=True)
        ]
        return r"$\begin{aligned}" + r"\\ ".join(rows) + r"\end{aligned}$"
