"""ZD-type tracking controllers as python-control blocks.

Every controller here is a :class:`ControllerBlock` built by the one public
constructor :func:`controller_block` from a :class:`~zdcontrol.ZDDesign`
(what is derived from the model, see :mod:`zdcontrol.design.record`) and a
:class:`~zdcontrol.design.laws.Law` (see :mod:`zdcontrol.design.laws`), for
any number of outputs ``p`` and inputs ``m >= p``:

- ZD (eq. 14): ``u = -J / a`` (``-A^{-1} J``), a static law; with an
  activation of its last error stage or an integral of the error.
- ZGD (eq. 16): ``du/dt = -eta a (a u + J)`` (``-eta A^T (A u + J)``),
  gradient dynamics on ``|a u + J|^2 / 2``; no division, so it survives ``a
  = 0``.
- GD: the conventional gradient-dynamics controller the paper compares with,
  which uses no time-derivative information of the desired path (see
  :func:`gd_controller`).

A new ZD variant is written the same way (see the example of
:func:`controller_block`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
import sympy as sp

from ..base.validation import check_real, check_real_array
from ..design import activations
from ..design.activations import ActivationName
from ..design.laws import Law, gradient_law, zd_law
from ..design.record import ZDDesign, zd_design
from ..exceptions import ArgumentError, ArgumentTypeError, DesignError
from ..model.arguments import indexed_names
from ..model.base import is_model
from ..model.structure import vector_relative_degree
from .block import ControllerBlock, check_name, controller_block
from .controller_design import ControllerDesign
from .guards import warn_dbz

__all__ = [
    "ControllerBlock",
    "ControllerDesign",
    "MIMOControllerBlock",
    "controller_block",
    "gd_controller",
    "zd_controller",
    "zgd_controller",
]

#: A controller for several outputs is the same block class.
MIMOControllerBlock = ControllerBlock


def positive(value, name: str, meaning: str) -> float:
    """A gain or threshold: finite and > 0 (a :class:`DesignError` otherwise).

    Parameters
    ----------
    value : object
    name : str
        The argument.
    meaning : str
        What it is, for the message.

    Returns
    -------
    float

    Raises
    ------
    DesignError
        For a value that is not finite and > 0.
    ArgumentTypeError
        For a value that is not a real number.
    """
    try:
        return check_real(value, name, low=0, low_open=True)
    except ArgumentError as exc:
        raise DesignError(
            f"{name} must be finite and > 0 ({meaning}), got {value!r}"
        ) from exc


def _limit(value, name: str, allow_inf: bool) -> float | None:
    if value is None:
        return None
    return check_real(value, name, low=0, low_open=True, allow_inf=allow_inf)


def initial_commands(u0, m: int) -> list[float]:
    """The initial command(s): one number, or one per input for ``m > 1``.

    Parameters
    ----------
    u0 : float or sequence of float
    m : int
        Number of inputs.

    Returns
    -------
    list of float

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For a NaN/infinite value, a wrong count or a wrong type.
    """
    if m == 1:
        return [check_real(u0, "u0")]
    start = check_real_array(u0, "u0").ravel()
    if start.size == 1:
        start = np.full(m, float(start[0]))
    if start.size != m:
        raise ArgumentError(
            f"u0 needs one value or {m} (one per input), got {start.size}"
        )
    return [float(v) for v in start]


def tag(name: str) -> str:
    """The block name as a part of its private symbol names."""
    return name.replace("-", "_")


def own_symbols(base: str, name: str, count: int) -> list[sp.Symbol]:
    """``count`` symbols ``<base>_<name>`` (one) or ``<base>_<name>_<j>``.

    Parameters
    ----------
    base : str
        ``"u"``, ``"xi"``, ``"v"``.
    name : str
        The block name.
    count : int

    Returns
    -------
    list of sympy.Symbol
    """
    if count == 1:
        return [sp.Symbol(f"{base}_{tag(name)}", real=True)]
    return [sp.Symbol(f"{base}_{tag(name)}_{j}", real=True) for j in range(count)]


def integral_design(system, lambdas, integral) -> ZDDesign:
    """The design of a law with (``integral=True``) or without error integrals.

    Parameters
    ----------
    system : Model
    lambdas : float or sequence
        ``r_i + 1`` per output with ``integral``.
    integral : bool

    Returns
    -------
    ZDDesign
        Of order ``r_i + 1`` per output with ``integral``, else ``r_i``.

    Raises
    ------
    ArgumentTypeError
        For a non-bool ``integral``.
    DesignError
        For a wrong number of lambdas.
    """
    if not isinstance(integral, bool | np.bool_):
        raise ArgumentTypeError(
            f"integral must be True or False, got {type(integral).__name__} "
            f"{integral!r}"
        )
    if not integral or not is_model(system):
        return zd_design(system, lambdas)
    degrees = vector_relative_degree(system).degrees
    count = None if np.ndim(lambdas) == 0 else len(lambdas)
    if len(degrees) == 1 and count is not None and count != degrees[0] + 1:
        r = degrees[0]
        raise DesignError(
            f"integral=True needs r + 1 = {r + 1} lambdas (the integral state "
            f"adds one error pole to the {r} of the relative degree), got {count}"
        )
    return zd_design(system, lambdas, order=tuple(r + 1 for r in degrees))


def zd_controller(
    system,
    lambdas,
    name: str = "zd",
    tol: float | None = None,
    umax: float | None = None,
    *,
    activation: ActivationName | Callable[[sp.Symbol], sp.Expr] = "linear",
    p: float | None = None,
    integral: bool = False,
) -> ControllerBlock:
    """The ZD tracking controller (eq. 14) as a block.

    ``u = -J(x, t) / a(x)`` with ``a = L_G L_f^{r-1} h`` and ``J`` from
    eq. (15). Along any trajectory the tracking error then obeys
    ``e^{(r)} + c_1 e^{(r-1)} + ... + c_r e = 0``, whose characteristic roots
    are ``-lambda_i`` (Theorem 2). A model with several inputs or outputs
    gets ``u = -A(x)^{-1} J`` (``-A^T (A A^T)^{-1} J`` for more inputs than
    outputs) and each error ``e_i`` its own polynomial; ``lambdas`` then has
    one item per output.

    Parameters
    ----------
    system : Model
        The model the controller is designed on (its parameter values are
        baked into the block, so the plant may run with other values).
    lambdas : float or sequence
        One positive value per order (or one number, repeated); one item per
        output for several outputs.
    name : str, default "zd"
        Block name.
    tol : float, optional
        The block raises :class:`~zdcontrol.SingularityError` when the
        divisor (``|a(x)|``, ``|det A|``) falls below ``tol`` during a
        simulation. Default ``1e-6`` times the divisor's median magnitude at
        the model's sample states (see :mod:`zdcontrol.blocks.guards`).
    umax : float, optional
        It also raises it when the law would exceed ``umax`` in magnitude:
        near the DBZ set ``|u|`` grows like ``1/|a|`` and a trajectory may
        approach the set without ever reaching ``tol``. Default: ``inf`` in
        Case I (the divisor never vanishes), else ``1e6`` times the median
        command magnitude at the sample states.
    activation : str or callable, default "linear"
        The last ZD stage ``de_r/dt = -lambda_r phi(e_r)`` with ``phi`` from
        :mod:`zdcontrol.design.activations` ("linear", "power-sigmoid",
        "sinh", "sign-bi-power" (finite time)) or a callable building a sympy
        expression.
    p : float, optional
        The activation's shape parameter (sign-bi-power: 0 < p < 1).
    integral : bool, default False
        Integral-enhanced ZD: the block's state is ``xi = int e`` (one per
        output) and the ZD polynomial has order ``r + 1`` (so ``r + 1``
        lambdas).

    Returns
    -------
    ControllerBlock
        Inputs: the plant's state names, then the reference signals
        ``yd[0] .. yd[r]``; outputs named like the plant's inputs; states
        ``xi`` with ``integral``. ``design`` is its :class:`ControllerDesign`
        (``kind = "zd"``, ``"izd"``, ``"zd-<activation>"``...; ``settings``
        hold ``tol``, ``umax`` and ``p`` when it applies).

    Raises
    ------
    ArgumentTypeError
        For lambdas, tol or umax of the wrong type (``"55"``, ``True``).
    DesignError
        On a wrong number of lambdas, a lambda <= 0, or fewer inputs than
        outputs.
    ArgumentError
        For a NaN, infinite or non-positive ``tol`` or ``umax``, an unknown
        activation or a bad ``p``.
    RelativeDegreeError
        If an output has no relative degree.

    Warns
    -----
    DBZWarning
        When the divisor vanishes (Case II) or may vanish (undecided).

    See Also
    --------
    zgd_controller : The gradient law that never divides by zero.
    controller_block : Build your own ZD-type law.
    zg_controller, regularized_zd_controller : Variants near the DBZ set.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> ctrl = zd_controller(flexible_joint(), [10, 10, 10, 10])
    >>> ctrl.input_labels[-1], ctrl.output_labels
    ('yd[4]', ['u'])

    Integral-enhanced (``r + 1 = 5`` lambdas) and finite-time variants:

    >>> zd_controller(flexible_joint(), [10] * 5, integral=True).state_labels
    ['xi']
    >>> zd_controller(flexible_joint(), 10, activation="sign-bi-power").design.kind
    'zd-sign-bi-power'
    """
    name = check_name(name)
    act = activations.activation(activation, p)
    tol = _limit(tol, "tol", allow_inf=False)
    umax = _limit(umax, "umax", allow_inf=True)
    design = integral_design(system, lambdas, integral)
    warn_dbz(design, "ZD law")
    p_out = len(design.outputs)
    states = own_symbols("xi", name, p_out) if integral else []
    law = Law(
        zd_law,
        (("activation", None if act.linear else act), ("integral", bool(integral))),
        guard=True,
        tol=tol,
        umax=umax,
    )
    kind = ("izd" if integral else "zd") + ("" if act.linear else "-" + act.name)
    return controller_block(
        design,
        law,
        states=states,
        state_names=list(indexed_names("xi", p_out)) if integral else None,
        kind=kind,
        name=name,
        settings={} if act.p is None else {"p": act.p},
    )


def gradient_controller(
    system, lambdas, eta, u0, name: str, kind: str, *, integral: bool = False
) -> ControllerBlock:
    """ZGD/GD ``du/dt = -eta A^T (A u + J)`` (with integrals of the error).

    The block behind :func:`zgd_controller`, :func:`gd_controller` and
    :func:`~zdcontrol.integral_zgd_controller`: one state per input, named
    like it, and with ``integral`` one integral ``xi`` of the error per
    output.

    Parameters
    ----------
    system : Model
    lambdas : float or sequence
    eta : float
        Gradient gain, > 0.
    u0 : float or sequence of float
        Initial command(s).
    name : str
        Block name.
    kind : {"zgd", "gd", "izgd"}
        The law (GD leaves the path's derivatives out of ``J``).
    integral : bool, default False
        Add the integrals of the error.

    Returns
    -------
    ControllerBlock
    """
    name = check_name(name)
    eta = positive(eta, "eta", "it is the gradient-dynamics gain")
    design = integral_design(system, lambdas, integral)
    m, p_out = design.system.ninputs, len(design.outputs)
    start = initial_commands(u0, m)
    names = list(design.system.inputs)
    xis = own_symbols("xi", name, p_out) if integral else []
    law = Law(
        gradient_law, (("eta", eta), ("gd", kind == "gd"), ("integral", integral))
    )
    return controller_block(
        design,
        law,
        states=[*own_symbols("u", name, m), *xis],
        state_names=[*names, *(list(indexed_names("xi", p_out)) if integral else [])],
        x0=dict(zip(names, start, strict=True)),
        kind=kind,
        name=name,
        settings={"eta": eta},
    )


class GradientController(Protocol):
    """The signature of a gradient-dynamics controller (ZGD, GD, integral ZGD)."""

    def __call__(
        self, system, lambdas, eta: float, u0: float = 0.0, name: str = ...
    ) -> ControllerBlock: ...


def gradient_family(
    public: str, module: str, kind: str, doc: str, *, integral: bool = False
) -> GradientController:
    """A public gradient-dynamics controller, from the family's one signature.

    ZGD, GD and integral ZGD are one law family with the same parameters:
    each public function is made here, with the explicit signature
    ``(system, lambdas, eta, u0=0.0, name=kind)`` (a misspelled keyword is a
    ``TypeError``; ``help()``, :func:`inspect.signature` and Sphinx show every
    option), its own name, module and docstring. :class:`GradientController`
    states the same signature for type checkers.

    Parameters
    ----------
    public : str
        The function's public name.
    module : str
        The module it is published in (``__name__`` of the caller).
    kind : {"zgd", "gd", "izgd"}
        The law, also the default block name.
    doc : str
        Its docstring.
    integral : bool, default False
        Add the integrals of the error (integral ZGD).

    Returns
    -------
    GradientController
        ``controller(system, lambdas, eta, u0=0.0, name=kind)``, which calls
        :func:`gradient_controller`.

    Examples
    --------
    >>> import inspect
    >>> zgd = gradient_family("zgd", __name__, "zgd", "ZGD.")
    >>> zgd.__name__, list(inspect.signature(zgd).parameters)
    ('zgd', ['system', 'lambdas', 'eta', 'u0', 'name'])
    >>> inspect.signature(zgd).parameters["name"].default
    'zgd'
    """

    def controller(
        system, lambdas, eta: float, u0: float = 0.0, name: str = kind
    ) -> ControllerBlock:
        return gradient_controller(
            system, lambdas, eta, u0, name, kind, integral=integral
        )

    controller.__name__ = controller.__qualname__ = public
    controller.__module__ = module
    controller.__doc__ = doc
    return controller


zgd_controller = gradient_family(
    "zgd_controller",
    __name__,
    "zgd",
    """The ZGD tracking controller (eq. 16) as a block with one state per input.

``du/dt = -eta a(x) (a(x) u + J(x, t))``: gradient dynamics on the energy
``|a u + J|^2 / 2`` of the ZD equation (15). It never divides by
``a(x)``, so it keeps running through the DBZ set; away from it ``u``
converges to the ZD law at the rate ``eta a(x)^2``, and the tracking
error is bounded as in Theorem 3. A model with several inputs or outputs
gets ``du/dt = -eta A^T (A u + J)``, ``lambdas`` one item per output and
``u0`` one number or one per input.

Parameters
----------
system : Model
    The model the controller is designed on.
lambdas : float or sequence
    ZD design parameters (one per order, or one number repeated).
eta : float
    Gradient gain, > 0. Large values make the loop stiff: use an
    implicit solver (Radau/BDF).
u0 : float or sequence of float, default 0.0
    Initial control value(s) (the default initial state of the block).
name : str, default "zgd"
    Block name.

Returns
-------
ControllerBlock
    Inputs as :func:`zd_controller`; states and outputs named like the
    plant's inputs; ``design.dynamics`` holds ``du/dt``,
    ``design.settings`` is ``{"eta": eta}``.

Raises
------
ArgumentTypeError
    For lambdas, eta or u0 of the wrong type.
DesignError
    On invalid lambdas or eta not finite and > 0.
ArgumentError
    For a NaN or infinite ``u0``, or a wrong number of them.

See Also
--------
zd_controller : The static ZD law.
gd_controller : The same without the path's derivatives.

Examples
--------
>>> from zdcontrol.plants import flexible_joint
>>> ctrl = zgd_controller(flexible_joint(output="nonlinear"), [5, 5], eta=1e3)
>>> ctrl.state_labels
['u']
""",
)


gd_controller = gradient_family(
    "gd_controller",
    __name__,
    "gd",
    """The conventional gradient-dynamics (GD) controller of Figures 3e-f, 5e.

The paper compares ZD with a "GD controller" it does not define. In the
ZD literature (Zhang et al.), what separates zeroing dynamics from
conventional gradient dynamics on a time-varying problem is that GD uses
no time-derivative information of the time-varying target: it follows the
negative gradient of a squared residual in which the target is frozen at
each instant. Applied to the ZD equation (15), this gives::

    du/dt = -eta a(x) (a(x) u + J0(x, yd))
    J0 = L_f^r h + sum_k c_k L_f^{r-k} h - c_r yd

i.e. the ZGD law with the desired path's derivatives ``yd^{(1)} ..
yd^{(r)}`` left out. For a constant set point it converges like ZGD; for
a moving path it lags and its error keeps oscillating around zero, which
is the behaviour the paper reports for its GD runs. Several outputs: as
:func:`zgd_controller`.

Parameters
----------
system, lambdas, eta, u0
    As for :func:`zgd_controller`.
name : str, default "gd"
    Block name.

Returns
-------
ControllerBlock
    Same inputs as :func:`zd_controller` (it reads only ``yd[0]`` of the
    reference); states and outputs named like the plant's inputs.

Raises
------
ArgumentTypeError, DesignError, ArgumentError
    As :func:`zgd_controller`.

Examples
--------
>>> from zdcontrol.plants import flexible_joint
>>> ctrl = gd_controller(flexible_joint(), 10, eta=1e-5)
>>> ctrl.design.kind
'gd'
""",
)
