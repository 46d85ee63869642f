"""How regular the sympy functions are on the real line: the one table.

Three questions are asked of the functions in an expression, and answered
here for every function class the library reasons about: whether it is
continuous on the whole real line (:data:`CONTINUOUS`: a sample of a
model's term needs no care about poles), whether it is analytic
(:data:`PIECEWISE` are not: a term built with them may vanish on an open
set without vanishing identically, so a numeric zero test does not decide
it), and whether sympy can certify smoothness at all (:data:`NONSMOOTH`: a
reference path with them has no derivatives to feed forward).

Examples
--------
>>> import sympy as sp
>>> x = sp.Symbol("x", real=True)
>>> isinstance(sp.Abs(x), CONTINUOUS), isinstance(sp.Abs(x), PIECEWISE)
(True, True)
>>> angle = sp.atan2(x, sp.Symbol("y", real=True))
>>> isinstance(angle, NONSMOOTH), isinstance(angle, PIECEWISE)
(True, False)
"""

from __future__ import annotations

import sympy as sp

__all__ = ["CONTINUOUS", "NONSMOOTH", "PIECEWISE"]


def _classes(names: str) -> tuple[type, ...]:
    return tuple(getattr(sp, name) for name in names.split())


#: Functions continuous on the whole real line.
CONTINUOUS = _classes("sin cos exp sinh cosh tanh atan asinh Abs Max Min")

#: Functions that are not analytic: an expression built with them can vanish
#: on an open set without vanishing identically.
PIECEWISE = _classes("Abs sign Heaviside Max Min floor ceiling Piecewise")

#: Functions whose presence means sympy cannot certify smoothness: the
#: piecewise ones, and those singular, complex or discontinuous somewhere.
NONSMOOTH = PIECEWISE + _classes("atan2 re im arg DiracDelta frac Mod")
