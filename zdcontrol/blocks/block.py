"""The controller block: one class for every ZD-type law, built from a design.

:func:`controller_block` turns a design record and a law (an expression in
the plant states, the reference symbols and the controller's own states) into
a :class:`ControllerBlock`; ZD, ZGD, GD and the robust family go through it.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields

import sympy as sp

from ..base.validation import check_mapping, check_real
from ..design.record import ZDDesign
from ..exceptions import (
    ArgumentTypeError,
    ModelError,
)
from ..symbolic.iosys import TIME, Guard, SymbolicIOSystem
from ..symbolic.names import check_distinct, normal_form
from ..symbolic.parsing import check_expression
from ..symbolic.signals import reference_signal_names


@dataclass(frozen=True)
class ControllerDesign(ZDDesign):
    """A :class:`~zdcontrol.ZDDesign` completed by a control law.

    The record behind every :class:`ControllerBlock` (its ``design``
    attribute), built by :func:`controller_block`. It holds every field of
    the :class:`~zdcontrol.ZDDesign` it comes from, then the fields below
    (all expressions keep the model's parameters symbolic).

    Parameters
    ----------
    kind : str
        What the law is (``"zd"``, ``"zgd"``, ``"gd"``, or a variant's name).
    law : sympy.Expr
        The control ``u``, in the plant states, the reference symbols and the
        controller's states.
    states : tuple of sympy.Symbol
        The controller's own states (empty for a static law).
    dynamics : tuple of sympy.Expr
        Their time derivatives.
    state_names : tuple of str
        Their signal names.
    x0 : tuple of float
        Their default initial values.
    guards : tuple of Guard
        Divisors checked during a simulation.
    settings : dict
        The law's own numbers (``eta``, ``tol``, ``umax`` ...), for display.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> ctrl = zd.zgd_controller(zd.plants.flexible_joint(), 10, eta=1e-5)
    >>> d = ctrl.design
    >>> d.kind, d.degree, d.state_names, d.x0, d.settings
    ('zgd', 4, ('u',), (0.0,), {'eta': 1e-05})
    """

    kind: str
    law: sp.Expr
    states: tuple
    dynamics: tuple
    state_names: tuple
    x0: tuple
    guards: tuple
    settings: dict

    @property
    def zd(self) -> ZDDesign:
        """The :class:`~zdcontrol.ZDDesign` this law completes."""
        return ZDDesign(**{f.name: getattr(self, f.name) for f in fields(ZDDesign)})


class ControllerBlock(SymbolicIOSystem):
    """A ZD-type controller block (a :class:`~zdcontrol.SymbolicIOSystem`).

    Build it with :func:`controller_block` (or :func:`zd_controller`,
    :func:`zgd_controller`, :func:`gd_controller`). Its inputs are the plant's
    state names, then ``yd[0] .. yd[r]``; its output is ``u``; its states are
    the law's own states. The parameters of the model are baked in.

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
        system = design.system
        num = design.numeric
        super().__init__(
            states=design.states,
            inputs=[*system.states, *design.reference_symbols],
            dynamics=[num(e) for e in design.dynamics],
            outputs=[num(design.law)],
            state_names=list(design.state_names) or None,
            input_names=[
                *system.state_names,
                *reference_signal_names(design.degree),
            ],
            output_names=["u"],
            name=name,
            guards=[
                Guard(num(g.expr), g.tol, g.description, num(g.numerator), g.max_ratio)
                for g in design.guards
            ],
            guard_state_slice=slice(0, system.nstates),
        )
        self.design = design

    @property
    def x0(self) -> dict:
        """Default initial state, by state name."""
        return dict(zip(self.design.state_names, self.design.x0, strict=True))

    def __reduce__(self):
        return (_rebuild, (self.design, self.name, dict(self.params)))

    def _repr_latex_(self) -> str:
        d = self.design
        rows = [
            rf"\dot{{{sp.latex(s)}}} &= {sp.latex(e)}"
            for s, e in zip(d.states, d.dynamics, strict=True)
        ]
        rows.append(rf"u &= {sp.latex(d.law)}")
        return r"$\begin{aligned}" + r"\\ ".join(rows) + r"\end{aligned}$"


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


def _symbols(values, what: str) -> tuple:
    values = _sequence(values, what)
    for s in values:
        if not isinstance(s, sp.Symbol):
            raise ArgumentTypeError(
                f"{what} must hold sympy symbols, got {type(s).__name__} {s!r}"
            )
    return values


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

    The public extension point: ZD, ZGD and GD are built with it, and so is
    any variant. The block reads the plant states and ``yd[0] .. yd[r]``
    (the reference symbols ``design.reference_symbols``), outputs ``u =
    law`` and integrates its own ``states`` with ``dynamics``.

    Parameters
    ----------
    design : ZDDesign
        From :func:`~zdcontrol.zd_design` (use ``order=`` for a law with more
        design parameters than the relative degree).
    law : sympy.Expr
        The control ``u`` in ``design.system.states``,
        ``design.reference_symbols``, the model's parameter symbols, time
        ``t`` and ``states``.
    states : sequence of sympy.Symbol, optional
        The controller's own states (none for a static law).
    dynamics : sequence of sympy.Expr, optional
        ``d/dt`` of each state, in the same symbols as ``law``.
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
        block's inputs, or a count mismatch of states and dynamics.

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
    for label, value in (("kind", kind), ("name", name)):
        if not isinstance(value, str) or not value:
            raise ArgumentTypeError(
                f"{label} must be a non-empty string, got {value!r}"
            )
    base = design.zd if isinstance(design, ControllerDesign) else design
    system = base.system
    own = _symbols(states, "states")
    dyn = tuple(
        _expression(e, f"dynamics[{i}]")
        for i, e in enumerate(_sequence(dynamics, "dynamics"))
    )
    if len(dyn) != len(own):
        raise ModelError(
            f"got {len(own)} state(s) and {len(dyn)} dynamics expression(s); give "
            "one d/dt expression per state"
        )
    if len(set(own)) != len(own):
        raise ModelError(f"the states {list(own)} are not distinct")
    check_distinct([s.name for s in own], "the controller's states")
    names = tuple(str(s) for s in own) if state_names is None else tuple(state_names)
    if len(names) != len(own) or not all(isinstance(n, str) for n in names):
        raise ArgumentTypeError(
            f"state_names must be {len(own)} string(s), got {state_names!r}"
        )
    readable = {*system.states, *base.reference_symbols, *system.params, TIME}
    clash = sorted(
        {normal_form(str(s)) for s in own} & {normal_form(str(s)) for s in readable}
    )
    if clash:
        raise ModelError(
            f"controller state(s) {clash} clash with the plant's states, its "
            "parameters or the reference symbols; rename them"
        )
    expr = _expression(law, "law")
    if not isinstance(guards, Sequence) or not all(
        isinstance(g, Guard) for g in guards
    ):
        raise ArgumentTypeError("guards must be a sequence of Guard objects")
    allowed = readable | set(own)
    checked = [("law", expr), *(("dynamics", e) for e in dyn)]
    checked += [("a guard", g.expr) for g in guards]
    checked += [("a guard", g.numerator) for g in guards]
    for what, e in checked:
        stray = sorted(map(str, e.free_symbols - allowed))
        if stray:
            raise ModelError(
                f"{what} uses {stray}, which the block cannot read: use the "
                f"plant states {system.state_names}, the reference symbols "
                f"{list(base.reference_symbols)}, the model's parameters or the "
                "block's own states"
            )
    start = check_mapping(x0, "x0", allowed=names)
    record = ControllerDesign(
        **{f.name: getattr(base, f.name) for f in fields(ZDDesign)},
        kind=kind,
        law=expr,
        states=own,
        dynamics=dyn,
        state_names=names,
        x0=tuple(check_real(start.get(n, 0.0), f"x0[{n!r}]") for n in names),
        guards=tuple(guards),
        settings={
            k: check_real(v, f"settings[{k!r}]", allow_inf=True)
            for k, v in check_mapping(settings, "settings").items()
        },
    )
    return ControllerBlock(record, name)


def _sequence(values, what: str) -> tuple:
    if isinstance(values, str | sp.Basic) or not isinstance(values, Sequence):
        raise ArgumentTypeError(
            f"{what} must be a sequence (list or tuple) of sympy objects, got "
            f"{type(values).__name__}"
        )
    return tuple(values)


def _check_name(name) -> str:
    if not isinstance(name, str) or not name:
        raise ArgumentTypeError(f"name must be a non-empty string, got {name!r}")
    return name
