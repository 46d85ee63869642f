"""The record of a controller block: :class:`ControllerDesign`.

A :class:`~zdcontrol.ZDDesign` completed by a control law (its kind, the law
or its program, the controller's own states and their dynamics, the guards,
the settings), as every :class:`~zdcontrol.ControllerBlock` holds it in its
``design`` attribute, and what ``print(design)`` shows of it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

from ..design.laws import Law
from ..design.record import ZDDesign
from ..model.summary import shorten

__all__ = ["ControllerDesign"]


@dataclass(frozen=True, repr=False)
class ControllerDesign(ZDDesign):
    """A :class:`~zdcontrol.ZDDesign` completed by a control law.

    The record behind every :class:`~zdcontrol.ControllerBlock` (its
    ``design`` attribute), built by :func:`~zdcontrol.controller_block`. It
    holds every field of the :class:`~zdcontrol.ZDDesign` it comes from,
    then the fields below (all expressions keep the model's parameters
    symbolic).

    Parameters
    ----------
    kind : str
        What the law is (``"zd"``, ``"zgd"``, ``"gd"``, or a variant's name).
    law : sympy.Expr, sympy.ImmutableMatrix or None
        The control ``u`` in the plant states, the reference symbols and the
        controller's states: an expression for one input, a column for
        several; None for a numeric model (the block evaluates ``program``).
    states : tuple of sympy.Symbol
        The controller's own states (empty for a static law).
    dynamics : tuple of sympy.Expr or None
        Their time derivatives (None for a numeric model).
    state_names : tuple of str
        Their signal names.
    x0 : tuple of float
        Their default initial values.
    guards : tuple of Guard
        Divisors checked during a simulation.
    settings : dict
        The law's own numbers (``eta``, ``tol``, ``umax`` ...), for display.
    program : Law or None
        The law as a function of the design terms (None for a law given as
        expressions); not compared.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> ctrl = zd.zgd_controller(zd.plants.flexible_joint(), 10, eta=1e-5)
    >>> d = ctrl.design
    >>> d.kind, d.degree, d.state_names, d.x0, d.settings
    ('zgd', 4, ('u',), (0.0,), {'eta': 1e-05})
    """

    kind: str
    law: Any
    states: tuple
    dynamics: Any
    state_names: tuple
    x0: tuple
    guards: tuple
    settings: dict
    program: Law | None = field(default=None, compare=False)

    @property
    def zd(self) -> ZDDesign:
        """The :class:`~zdcontrol.ZDDesign` this law completes."""
        return ZDDesign(**{f.name: getattr(self, f.name) for f in fields(ZDDesign)})

    @property
    def commands(self) -> tuple:
        """The law's entries, one per input (symbolic models)."""
        if self.law is None:
            return ()
        return (self.law,) if self.system.ninputs == 1 else tuple(self.law)

    def summary_rows(self) -> list[tuple[str, str]]:
        """What ``print(design)`` shows: the design's rows, then the law's.

        Returns
        -------
        list of (str, str)
            Those of :meth:`ZDDesign.summary_rows
            <zdcontrol.ZDDesign.summary_rows>`, then the law's kind and
            settings, its own states, each input's command (shortened: the
            full expressions are ``law`` and ``dynamics``) and the guards.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> ctrl = zd.zgd_controller(zd.plants.flexible_joint(), 10, eta=1e-5)
        >>> rows = dict(ctrl.design.summary_rows())
        >>> rows["law"], rows["settings"], rows["d(u)/dt"][:12]
        ('zgd', 'eta = 1e-05', '-1.0e-5*K_g*')
        """
        rows = super().summary_rows()
        rows.append(("law", self.kind))
        if self.settings:
            rows.append(
                (
                    "settings",
                    ", ".join(f"{k} = {v:.6g}" for k, v in self.settings.items()),
                )
            )
        if self.law is None:
            rows.append(("commands", "evaluated numerically at every call"))
            return rows
        for name, expr in zip(self.state_names, self.dynamics, strict=True):
            rows.append((f"d({name})/dt", shorten(expr)))
        for name, expr in zip(self.system.inputs, self.commands, strict=True):
            rows.append((name, shorten(expr)))
        for guard in self.guards:
            limit = f"|{guard.description}| >= {guard.tol:.6g}"
            if guard.max_ratio != float("inf"):
                limit += f", |u| <= {guard.max_ratio:.6g}"
            rows.append(("guard", limit))
        return list(dict.fromkeys(rows))

    def __repr__(self) -> str:
        return (
            f"ControllerDesign(kind={self.kind!r}, system={self.system.name!r}, "
            f"degrees={self.degrees}, orders={self.orders}, case={self.case})"
        )
