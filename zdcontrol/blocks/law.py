"""The one place where :mod:`zdcontrol.digital` reads a controller's law.

The digital tools need a controller's symbolic law, the model it was designed
on and its own state. They read those through :func:`controller_law` only,
so that a change of the controller attributes touches this module alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..base.docstrings import FIELDS, shared
from ..exceptions import ArgumentTypeError, DesignError
from ..model.affine import AffineSystem
from ..model.base import require_siso
from ..symbolic.names import lambdify
from ..symbolic.signals import reference_signal_names, signal_index
from .controller_design import ControllerDesign

__all__ = ["ControllerLaw", "controller_law", "reference_values"]


@shared(fields=FIELDS)
@dataclass(frozen=True)
class ControllerLaw:
    """A controller's law, as the digital tools use it.

    %(fields)s
    name : str
        The controller block's name.
    kind : str
        ``"zd"``, ``"zgd"``, ``"gd"`` or another kind the block declares.
    system : AffineSystem
        The model the controller was designed on.
    degree : int
        Relative degree ``r``: the law reads ``yd[0] .. yd[r]``.
    states : tuple of sympy.Symbol
        The plant's states, as the law reads them.
    references : tuple of sympy.Symbol
        ``yd[0] .. yd[r]`` as the law's symbols.
    own_state : sympy.Symbol or None
        The controller's state (``u`` of ZGD/GD), or None for a static law.
    law : sympy.Expr
        ``u`` (static law) or ``du/dt`` (dynamic law), with the model's
        parameters symbolic.
    u0 : float
        Default initial value of the controller's state.
    tol : float or None
        The law's singularity tolerance on ``|decoupling|`` (static laws that
        divide by it), else None.
    decoupling : sympy.Expr
        ``a(x) = L_G L_f^{r-1} h``, symbolic parameters.
    umax : float, default inf
        The guard's largest admissible ``|u|`` (static laws that divide).
    advice : str, default ""
        What the guard's singularity message advises, from the model's Case
        (see :class:`~zdcontrol.symbolic.iosys.Guard`).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> law = controller_law(zd.zgd_controller(zd.plants.flexible_joint(), 10, 1e-5))
    >>> law.kind, law.degree, law.own_state, law.input_names[-1]
    ('zgd', 4, u_zgd, 'yd[4]')
    """

    name: str
    kind: str
    system: AffineSystem
    degree: int
    states: tuple
    references: tuple
    own_state: sp.Symbol | None
    law: sp.Expr
    u0: float
    tol: float | None
    decoupling: sp.Expr
    umax: float = float("inf")
    advice: str = ""

    @property
    def input_names(self) -> list[str]:
        """The controller's input signal names: the states, then ``yd[k]``."""
        return [s.name for s in self.states] + reference_signal_names(self.degree)

    @property
    def parameters(self) -> dict:
        """The model's parameters (sympy symbol to default value)."""
        return dict(self.system.params)

    def numeric(self, expr) -> sp.Expr:
        """``expr`` with the model's parameter values substituted.

        Parameters
        ----------
        expr : sympy.Expr
            An expression in the model's states and parameter symbols.

        Returns
        -------
        sympy.Expr
            The expression with the default parameter values as numbers.
        """
        return self.system.numeric(expr)


def controller_law(controller) -> ControllerLaw:
    """Read the symbolic law of a zdcontrol controller block.

    Parameters
    ----------
    controller : ControllerBlock
        A block built by :func:`~zdcontrol.zd_controller`,
        :func:`~zdcontrol.zgd_controller` or :func:`~zdcontrol.gd_controller`.

    Returns
    -------
    ControllerLaw

    Raises
    ------
    ArgumentTypeError
        If ``controller`` carries no symbolic law and design.
    DesignError
        For a controller of several inputs or outputs, or of a numeric
        model: the digital tools are single-input single-output and symbolic
        so far (the message says which limit).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> law = controller_law(zd.zd_controller(zd.plants.flexible_joint(), 10))
    >>> law.kind, law.own_state is None, round(law.tol, 6)  # 1e-6 |a|
    ('zd', True, 0.026833)
    >>> controller_law(42)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentTypeError: controller must be a zdcontrol ...
    """
    design = getattr(controller, "design", None)
    if not isinstance(design, ControllerDesign):
        raise ArgumentTypeError(
            "controller must be a zdcontrol controller block with a symbolic law "
            "(zd_controller, zgd_controller, gd_controller or controller_block), "
            f"got {type(controller).__name__}"
        )
    system = design.system
    require_siso(system, f"sampling and C export of {controller.name}")
    if not system.symbolic:
        raise DesignError(
            f"sampling and C export of {controller.name} for a numeric model: "
            f"{system.name} has no symbolic law to sample or print; the digital "
            "tools need an AffineSystem design"
        )
    if not design.states:
        own, law = None, design.law
    elif len(design.states) == 1 and design.law == design.states[0]:
        own, law = design.states[0], design.dynamics[0]
    else:
        raise ArgumentTypeError(
            f"controller {controller.name}: the digital tools take a static law "
            "u(x, yd) or a law whose one state is u itself (ZGD, GD); this one "
            f"has the states {list(design.states)} and u = {design.law}"
        )
    guards = design.guards
    guard = guards[0] if (own is None and guards) else None
    return ControllerLaw(
        name=str(controller.name),
        kind=design.kind,
        system=system,
        degree=int(design.degree),
        states=tuple(system.states),
        references=tuple(design.reference_symbols),
        own_state=own,
        law=law,
        u0=float(design.x0[0]) if design.x0 else 0.0,
        tol=None if guard is None else float(guard.tol),
        decoupling=design.decoupling,
        umax=float("inf") if guard is None else float(guard.max_ratio),
        advice="" if guard is None else guard.advice,
    )


def reference_values(reference, names, times) -> np.ndarray:
    """A reference block's outputs ``names`` at ``times`` (one row per name).

    A zdcontrol :func:`~zdcontrol.reference` block (it keeps its path as a
    sympy expression in ``path``) is evaluated vectorized; any other
    python-control block without inputs and states through its ``output``.

    Parameters
    ----------
    reference : control.InputOutputSystem
        The reference generator.
    names : sequence of str
        Its outputs to evaluate (``yd[0]`` ..).
    times : array_like
        Times.

    Returns
    -------
    numpy.ndarray
        Shape ``(len(names), len(times))``.

    Raises
    ------
    ArgumentTypeError
        If ``reference`` is not such a block or lacks one of the outputs.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> ref = zd.reference("sin(t)", 2)
    >>> reference_values(ref, ["yd[0]", "yd[2]"], [0.0, np.pi / 2]).round(12)
    array([[ 0.,  1.],
           [-0., -1.]])
    """
    labels: list[str] = list(getattr(reference, "output_labels", None) or [])
    missing = [n for n in names if n not in labels]
    dynamic = getattr(reference, "ninputs", 1) or getattr(reference, "nstates", 1)
    if missing or dynamic:
        raise ArgumentTypeError(
            "reference must be a reference block without inputs or states "
            f"(zd.reference(path, order)) with outputs {list(names)}; got "
            f"{type(reference).__name__} with outputs {labels}"
        )
    times = np.asarray(times, dtype=float)
    path = getattr(reference, "path", None)
    if isinstance(path, sp.Expr) and len(path.free_symbols) <= 1:
        t = next(iter(path.free_symbols), sp.Symbol("t"))
        rows = []
        for name in names:
            k = signal_index(name)
            func = lambdify(t, sp.diff(path, t, k), "numpy")
            rows.append(np.broadcast_to(func(times), times.shape))
        return np.array(rows, dtype=float)
    idx = [labels.index(n) for n in names]
    return np.array(
        [np.asarray(reference.output(float(t), [], []))[idx] for t in times]
    ).T.reshape(len(names), len(times))
