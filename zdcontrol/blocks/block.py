"""The controller block: one class for every ZD-type law, built from a design.

:func:`controller_block` turns a design record and a law into a
:class:`ControllerBlock`, for any number of outputs and inputs. The law is a
:class:`~zdcontrol.design.laws.Law` (ZD, ZGD, GD and the robust family are
built so; it works for symbolic and numeric models), or sympy expressions in
the plant states, the reference symbols and the controller's own states (a
user's variant, symbolic models).

The block's inputs are the plant's state names then the reference signals
(``yd[0] .. yd[r]``; ``yd<i>[k]`` per output for several outputs); its
outputs are named after the plant's inputs (``u`` when the plant's input is
``u``), so that ``control.interconnect`` closes the loop by names.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from dataclasses import fields, replace
from itertools import pairwise

import numpy as np
import sympy as sp

from ..base.validation import check_mapping, check_real
from ..design.laws import Law
from ..design.record import ZDDesign
from ..design.terms import model_terms, numeric_terms
from ..exceptions import ArgumentTypeError, DesignError, ModelError
from ..model.algebra import NumericAlgebra, SymbolicAlgebra
from ..model.structure import divisor_name
from ..model.summary import summary_text
from ..symbolic.iosys import TIME, Guard, SymbolicIOSystem
from ..symbolic.names import check_distinct, normal_form
from ..symbolic.parsing import check_expression
from .controller_design import ControllerDesign
from .guards import advice, derived_limits, numeric_samples, symbolic_samples

__all__ = ["ControllerBlock", "check_name", "controller_block"]

#: What a numeric block's expressions hold: a symbol no backend can fuse.
NUMERIC_LAW = sp.Symbol("numeric_law", real=True)


def _references(design: ZDDesign) -> tuple[list, list]:
    symbols = [s for o in design.outputs for s in o.reference_symbols]
    names = [n for o in design.outputs for n in o.reference_names]
    return symbols, names


class ControllerBlock(SymbolicIOSystem):
    """A ZD-type controller block (a :class:`~zdcontrol.SymbolicIOSystem`).

    Build it with :func:`controller_block` (or :func:`zd_controller`,
    :func:`zgd_controller`, :func:`gd_controller` and the robust family).
    Its inputs are the plant's state names, then the reference signals; its
    outputs are named after the plant's inputs; its states are the law's own
    states. The parameters of the model are baked in. For a numeric model
    the block evaluates the law (its ``design.program``) with the numeric
    algebra at every call; the compiled backends cannot fuse it.

    Parameters
    ----------
    design : ControllerDesign
        The complete record; the block is rebuilt from it (also when it is
        unpickled).
    name : str
        Block name.

    Attributes
    ----------
    design : ControllerDesign
        The derivation and the law.
    x0 : dict
        Default initial state by state name (read by
        :func:`~zdcontrol.initial_state`).
    kind, law, settings
        Those of ``design``.

    Examples
    --------
    >>> import pickle, zdcontrol as zd
    >>> ctrl = zd.zgd_controller(zd.plants.flexible_joint(), 10, eta=1e-5)
    >>> isinstance(ctrl, zd.ControllerBlock), ctrl.design.kind, ctrl.x0
    (True, 'zgd', {'u': 0.0})
    >>> ctrl.input_labels
    ['x1', 'x2', 'x3', 'x4', 'yd[0]', 'yd[1]', 'yd[2]', 'yd[3]', 'yd[4]']
    >>> ctrl.state_labels, ctrl.output_labels, ctrl.design.degree
    (['u'], ['u'], 4)
    >>> copy = pickle.loads(pickle.dumps(ctrl))
    >>> copy.design.dynamics == ctrl.design.dynamics, copy.x0
    (True, {'u': 0.0})
    """

    def __init__(self, design: ControllerDesign, name: str):
        if not isinstance(design, ControllerDesign):
            raise ArgumentTypeError(
                f"design must be a ControllerDesign (build the block with "
                f"controller_block), got {type(design).__name__}"
            )
        self.design = design
        system = design.system
        refs, ref_names = _references(design)
        if system.symbolic:
            num = design.numeric
            dynamics = [num(e) for e in design.dynamics]
            outputs = [num(e) for e in design.commands]
            guards = [
                Guard(
                    num(g.expr),
                    g.tol,
                    g.description,
                    num(g.numerator),
                    g.max_ratio,
                    g.advice,
                )
                for g in design.guards
            ]
        else:
            dynamics = [NUMERIC_LAW] * len(design.states)
            outputs = [NUMERIC_LAW] * system.ninputs
            guards = list(design.guards)
        super().__init__(
            states=design.states,
            inputs=[*system.states, *refs],
            dynamics=dynamics,
            outputs=outputs,
            state_names=list(design.state_names) or None,
            input_names=[*system.state_names, *ref_names],
            output_names=list(system.inputs),
            name=name,
            guards=guards,
            guard_state_slice=slice(0, system.nstates),
        )

    def _build_functions(self):
        if self.design.system.symbolic:
            super()._build_functions()
            return
        evaluate = _numeric_evaluator(self.design)
        self._out_fun = lambda t, x, u, p: list(evaluate(t, x, u).command)
        self._upd_fun = (
            (lambda t, x, u, p: list(evaluate(t, x, u).dynamics))
            if self.design.states
            else None
        )
        self._guard_fun = (
            (lambda t, x, u, p: _guard_values(evaluate(t, x, u)))
            if self.guards
            else None
        )

    @property
    def x0(self) -> dict:
        """Default initial state, by state name."""
        return dict(zip(self.design.state_names, self.design.x0, strict=True))

    @property
    def kind(self) -> str:
        """The law's kind (``design.kind``)."""
        return self.design.kind

    @property
    def law(self):
        """The law's expression(s) (``design.law``)."""
        return self.design.law

    @property
    def settings(self) -> dict:
        """The law's own numbers (``design.settings``)."""
        return self.design.settings

    def __reduce__(self):
        return (_rebuild, (self.design, self.name, dict(self.params)))

    def __str__(self) -> str:
        title = (
            f"<ControllerBlock>: {self.name} ({self.design.kind} law for "
            f"{self.design.system.name})"
        )
        rows = [
            (f"inputs ({self.ninputs})", ", ".join(self.input_labels)),
            (f"outputs ({self.noutputs})", ", ".join(self.output_labels)),
            (f"states ({self.nstates})", ", ".join(self.state_labels) or "none"),
            *self.design.summary_rows(),
        ]
        return summary_text(title, rows)

    def _repr_latex_(self) -> str:
        d = self.design
        if d.law is None:
            return rf"$\text{{{d.kind} law of the numeric model {d.system.name}}}$"
        rows = [
            rf"\dot{{{sp.latex(s)}}} &= {sp.latex(e)}"
            for s, e in zip(d.states, d.dynamics, strict=True)
        ]
        names = [sp.latex(sp.Symbol(n)) for n in d.system.inputs]
        rows += [
            rf"{n} &= {sp.latex(e)}" for n, e in zip(names, d.commands, strict=True)
        ]
        return r"$\begin{aligned}" + r"\\ ".join(rows) + r"\end{aligned}$"


def _guard_values(value) -> list:
    return [v for num in value.numerators for v in (value.divisor, num)]


#: How many evaluations a numeric block keeps: python-control evaluates a
#: static block first with inputs not yet propagated (zeros), then with the
#: loop's signals, several times each per step.
_MEMO = 2


def _remember(memo: dict, key, value):
    if len(memo) >= _MEMO:
        del memo[next(iter(memo))]
    memo[key] = value
    return value


def _numeric_evaluator(design: ControllerDesign):
    """``(t, x, u) -> LawValue`` of a numeric model's block, last calls cached.

    A law reads the time only through its inputs (the reference signals), so
    the cache is keyed by the block's state and inputs; the model's design
    terms, which read the inputs only, are cached by the inputs (a block
    with states meets the same unpropagated inputs at every step, with
    another state of its own).
    """
    system = design.system
    algebra = system.algebra() or NumericAlgebra()
    n, degrees = system.nstates, design.degrees
    cuts = np.cumsum([n, *(r + 1 for r in degrees)])
    memo: dict = {}
    terms_memo: dict = {}

    def evaluate(t, x, u):
        x, u = np.ravel(x), np.asarray(u, dtype=float).ravel()
        inputs = u.tobytes()
        key = (x.tobytes(), inputs)
        value = memo.get(key)
        if value is None:
            terms = terms_memo.get(inputs)
            if terms is None:
                refs = tuple(tuple(u[a:b]) for a, b in pairwise(cuts))
                terms = numeric_terms(system, u[:n], degrees, refs)
                _remember(terms_memo, inputs, terms)
            own = replace(terms, states=tuple(x))
            value = _remember(memo, key, design.program(design, own, algebra))
        return value

    return evaluate


def check_name(value, label: str = "name") -> str:
    """Refuse a block name (or a law's ``kind``) that is not a non-empty string.

    Parameters
    ----------
    value : object
        What was given.
    label : str, default "name"
        The argument, for the message.

    Returns
    -------
    str
        ``value`` itself.

    Raises
    ------
    ArgumentTypeError
        For an empty string or another type.
    """
    if not isinstance(value, str) or not value:
        raise ArgumentTypeError(f"{label} must be a non-empty string, got {value!r}")
    return value


def _rebuild(design: ControllerDesign, name: str, params: dict) -> ControllerBlock:
    block = ControllerBlock(design, name)
    block.params = params
    return block


def _expression(value, what: str) -> sp.Expr:
    if isinstance(value, str):
        raise ArgumentTypeError(
            f"{what} must be a sympy expression, got the string {value!r}; build "
            "it from design.system.states, design.reference_symbols and your "
            "own sympy symbols"
        )
    if isinstance(value, bool) or not isinstance(value, sp.Basic | numbers.Real):
        raise ArgumentTypeError(
            f"{what} must be a sympy expression, got {type(value).__name__}"
        )
    return check_expression(value, what)


def _sequence(values, what: str) -> tuple:
    if isinstance(values, str | sp.Basic) or not isinstance(values, Sequence):
        raise ArgumentTypeError(
            f"{what} must be a sequence (list or tuple) of sympy objects, got "
            f"{type(values).__name__}"
        )
    return tuple(values)


def _symbols(values, what: str) -> tuple:
    values = _sequence(values, what)
    for s in values:
        if not isinstance(s, sp.Symbol):
            raise ArgumentTypeError(
                f"{what} must hold sympy symbols, got {type(s).__name__} {s!r}"
            )
    return values


def _commands(law, m: int) -> tuple:
    """The law's entries: one expression for one input, ``m`` otherwise."""
    if m == 1:
        return (_expression(law, "law"),)
    entries = list(law) if isinstance(law, sp.MatrixBase | list | tuple) else None
    if entries is None or len(entries) != m:
        raise ModelError(
            f"the plant has {m} inputs: give the law as {m} expressions (a list or "
            f"a column matrix, one per input), got {law!r}"
        )
    return tuple(_expression(e, f"law[{j}]") for j, e in enumerate(entries))


def _evaluate(base: ZDDesign, program: Law, own: tuple, given: tuple):
    """Expressions and guards of a :class:`Law` on a symbolic model."""
    system = base.system
    terms = model_terms(
        system,
        base.degrees,
        [o.reference_symbols for o in base.outputs],
        base.decoupling_matrix,
        own,
    )
    value = program(base, terms, SymbolicAlgebra())
    guards = list(given)
    limits: dict = {}
    if program.guard:
        tol, umax = derived_limits(
            base, program.tol, program.umax, symbolic_samples(base, value)
        )
        what = divisor_name(base.degrees, system.ninputs)
        text = advice(base)
        guards += [
            Guard(value.divisor, tol, what, num, umax, text) for num in value.numerators
        ]
        limits = {"tol": tol, "umax": umax}
    return value.command, value.dynamics, tuple(guards), limits


def _numeric_guards(base: ZDDesign, program: Law, own: tuple) -> tuple:
    system = base.system
    if not program.guard:
        return (), {}
    algebra = system.algebra() or NumericAlgebra()
    sampler = numeric_samples(base, program, algebra, len(own))
    tol, umax = derived_limits(base, program.tol, program.umax, sampler)
    what, text = divisor_name(base.degrees, system.ninputs), advice(base)
    guard = Guard(NUMERIC_LAW, tol, what, NUMERIC_LAW, umax, text)
    return (guard,) * system.ninputs, {"tol": tol, "umax": umax}


def controller_block(
    design: ZDDesign,
    law,
    *,
    states: Sequence[sp.Symbol] = (),
    dynamics: Sequence[sp.Expr] = (),
    x0: Mapping[str, float] | None = None,
    state_names: Sequence[str] | None = None,
    guards: Sequence[Guard] = (),
    kind: str = "custom",
    name: str = "controller",
    settings: Mapping[str, float] | None = None,
) -> ControllerBlock:
    """Build a ZD-type controller block from a design and a law.

    The public extension point: ZD, ZGD, GD and the robust family are built
    with it, and so is any variant. The block reads the plant states and the
    reference signals (the symbols ``design.reference_symbols``), outputs
    ``u = law`` under the plant's input names and integrates its own
    ``states`` with ``dynamics``.

    Parameters
    ----------
    design : ZDDesign
        From :func:`~zdcontrol.zd_design` (use ``order=`` for a law with more
        design parameters than the relative degree).
    law : sympy.Expr, sequence of sympy.Expr, or Law
        The control ``u`` in ``design.system.states``,
        ``design.reference_symbols``, the model's parameter symbols, time
        ``t`` and ``states``: one expression for one input, one per input
        otherwise (a symbolic model). Or a
        :class:`~zdcontrol.design.laws.Law` (any model): the block evaluates
        it on the design terms, and it gives the dynamics and the guard.
    states : sequence of sympy.Symbol, optional
        The controller's own states (none for a static law).
    dynamics : sequence of sympy.Expr, optional
        ``d/dt`` of each state, in the same symbols as ``law`` (not with a
        :class:`~zdcontrol.design.laws.Law`, which gives them).
    x0 : mapping of str to float, optional
        Default initial values by state name (missing states start at 0).
    state_names : sequence of str, optional
        Signal names of the states (default: the symbol names).
    guards : sequence of Guard, optional
        Divisors to watch during a simulation (see
        :class:`~zdcontrol.symbolic.iosys.Guard`), in the same symbols.
    kind : str, default "custom"
        A short name of the law, kept in the record.
    name : str, default "controller"
        Block name.
    settings : mapping of str to float, optional
        The law's own numbers (gains, tolerances), kept in the record.

    Returns
    -------
    ControllerBlock
        Its ``design`` is a :class:`ControllerDesign`.

    Raises
    ------
    ArgumentTypeError
        For arguments of the wrong type (a law given as a string, a state
        that is not a symbol, ...).
    ExpressionError
        If an expression is complex, infinite or not a scalar.
    ModelError
        For symbols the block cannot read, state names that clash with the
        block's inputs, a count mismatch of states and dynamics or of the
        law's entries and the plant's inputs.
    DesignError
        For a law given as expressions on a numeric model.

    See Also
    --------
    zd_design : The design record a law is written in.
    zd_controller : The ZD law built with it.

    Examples
    --------
    An integral-enhanced ZD law, from public names only: with ``xi = int e``
    and the ZD polynomial of order ``r + 1`` on ``xi``, ``a u + J + c_{r+1}
    xi = 0``, so ``u = -(J + c_{r+1} xi) / a``:

    >>> import numpy as np, sympy as sp, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> design = zd.zd_design(plant, 10, order=5)  # r + 1 = 5 lambdas
    >>> xi = sp.Symbol("xi", real=True)
    >>> law = -(design.J + design.integral_terms([xi])) / design.decoupling
    >>> izd = zd.controller_block(design, law, states=[xi],
    ...                           dynamics=[design.error], kind="izd", name="izd")
    >>> izd.state_labels, izd.x0, izd.design.kind
    (['xi'], {'xi': 0.0}, 'izd')

    Under a constant input disturbance of 0.5 V the error still vanishes:

    >>> loop = zd.closed_loop(plant, izd, zd.reference("sin(t)", 4),
    ...                       disturbance=True)
    >>> resp = zd.simulate(loop, np.linspace(0, 6, 61), inputs={"d": 0.5})
    >>> bool(abs(resp.outputs[2, -1]) < 1e-6)
    True
    """
    if not isinstance(design, ZDDesign):
        raise ArgumentTypeError(
            f"design must be a ZDDesign from zd_design(), got {type(design).__name__}"
        )
    check_name(kind, "kind")
    check_name(name)
    base = design.zd if isinstance(design, ControllerDesign) else design
    system = base.system
    own = _symbols(states, "states")
    if len(set(own)) != len(own):
        raise ModelError(f"the states {list(own)} are not distinct")
    check_distinct([s.name for s in own], "the controller's states")
    names = tuple(str(s) for s in own) if state_names is None else tuple(state_names)
    if len(names) != len(own) or not all(isinstance(n, str) for n in names):
        raise ArgumentTypeError(
            f"state_names must be {len(own)} string(s), got {state_names!r}"
        )
    refs, _ = _references(base)
    readable = {*system.states, *refs, *system.params, TIME}
    clash = sorted(
        {normal_form(str(s)) for s in own} & {normal_form(str(s)) for s in readable}
    )
    if clash:
        raise ModelError(
            f"controller state(s) {clash} clash with the plant's states, its "
            "parameters or the reference symbols; rename them"
        )
    if not isinstance(guards, Sequence) or not all(
        isinstance(g, Guard) for g in guards
    ):
        raise ArgumentTypeError("guards must be a sequence of Guard objects")
    extra = {
        k: check_real(v, f"settings[{k!r}]", allow_inf=True)
        for k, v in check_mapping(settings, "settings").items()
    }
    program = law if isinstance(law, Law) else None
    if program is not None and _sequence(dynamics, "dynamics"):
        raise ModelError(
            "a Law gives the dynamics of its states itself; pass states= only"
        )
    if program is not None and not system.symbolic:
        commands, dyn = None, None
        checked_guards, limits = _numeric_guards(base, program, own)
    elif program is not None:
        commands, dyn, checked_guards, limits = _evaluate(
            base, program, own, tuple(guards)
        )
    elif not system.symbolic:
        raise DesignError(
            f"a law written as sympy expressions needs a symbolic model; "
            f"{system.name} is numeric: pass a Law (zdcontrol.design.laws), as "
            "zd_controller and the other factories do"
        )
    else:
        commands = _commands(law, system.ninputs)
        dyn = tuple(
            _expression(e, f"dynamics[{i}]")
            for i, e in enumerate(_sequence(dynamics, "dynamics"))
        )
        checked_guards, limits = tuple(guards), {}
    if dyn is not None and len(dyn) != len(own):
        raise ModelError(
            f"got {len(own)} state(s) and {len(dyn)} dynamics expression(s); give "
            "one d/dt expression per state"
        )
    if commands is not None and dyn is not None:
        allowed = readable | set(own)
        checked = [("law", e) for e in commands]
        checked += [("dynamics", e) for e in dyn]
        checked += [("a guard", g.expr) for g in checked_guards]
        checked += [("a guard", g.numerator) for g in checked_guards]
        for what, e in checked:
            stray = sorted(map(str, e.free_symbols - allowed))
            if stray:
                raise ModelError(
                    f"{what} uses {stray}, which the block cannot read: use the "
                    f"plant states {system.state_names}, the reference symbols "
                    f"{refs}, the model's parameters or the block's own states"
                )
    start = check_mapping(x0, "x0", allowed=names)
    record = ControllerDesign(
        **{f.name: getattr(base, f.name) for f in fields(ZDDesign)},
        kind=kind,
        law=None
        if commands is None
        else (commands[0] if len(commands) == 1 else sp.ImmutableMatrix(commands)),
        states=own,
        dynamics=None if dyn is None else tuple(dyn),
        state_names=names,
        x0=tuple(check_real(start.get(n, 0.0), f"x0[{n!r}]") for n in names),
        guards=tuple(checked_guards),
        settings={**limits, **extra},
        program=program,
    )
    return ControllerBlock(record, name)
