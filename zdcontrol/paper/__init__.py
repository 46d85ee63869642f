"""The paper's application of the toolbox: Figures 3-8 and the comparison study.

An application built on :mod:`zdcontrol`, kept apart from it (the toolbox
never imports this package), as python-control keeps ``flatsys`` and
``optimal``:

- :mod:`.scenarios`: the paper's Figures 3-8 as :class:`FigureScenario`
  objects (:data:`SCENARIOS`), every choice the paper leaves open with its
  reason;
- :mod:`.runner`: :func:`run_controller`, one controller on one scenario,
  ending in a :class:`~zdcontrol.RunOutcome` (:class:`Run`);
- :mod:`.analysis`: numbers and verdict codes of each figure
  (:class:`FigureAnalysis`), Theorems 2 and 3;
- :mod:`.feasibility`: where a path is out of the output's reach
  (:func:`infeasible_intervals`);
- :mod:`.report`: the wording (``why``, summaries, ``report.md``,
  ``comparison.md``);
- :mod:`.figures`: the paper-style figures;
- :mod:`.reproduce`: :func:`reproduce`, behind ``zdcontrol reproduce``;
- :mod:`.comparison`: the flexible-joint and two-link arm comparison studies
  (:func:`default_controllers`, :func:`default_scenarios`,
  :func:`arm_controllers`, :func:`arm_scenarios`, :func:`run_comparison`),
  behind ``zdcontrol compare``;
- :mod:`.cli`: the ``zdcontrol`` command line.

Importing the package is cheap: a name is imported from its module the first
time it is used (:pep:`562`), so that ``zdcontrol --help`` and a bad argument
are answered before sympy and python-control are loaded.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..base.namespace import lazy_namespace

if TYPE_CHECKING:
    from .analysis import FigureAnalysis
    from .comparison import (
        ETA,
        LAMBDA,
        arm_controllers,
        arm_scenarios,
        default_controllers,
        default_scenarios,
        run_comparison,
    )
    from .feasibility import (
        feasibility,
        infeasible_intervals,
        output_lower_bound,
        path_function,
    )
    from .reproduce import FIGURES, parse_figures, reproduce
    from .runner import Run, run_controller
    from .scenarios import (
        PATHS,
        SCENARIOS,
        ControllerSpec,
        FigureScenario,
        SolverSettings,
        feasible_variant,
    )

__all__ = [
    "ETA",
    "FIGURES",
    "LAMBDA",
    "PATHS",
    "SCENARIOS",
    "ControllerSpec",
    "FigureAnalysis",
    "FigureScenario",
    "Run",
    "SolverSettings",
    "arm_controllers",
    "arm_scenarios",
    "default_controllers",
    "default_scenarios",
    "feasibility",
    "feasible_variant",
    "infeasible_intervals",
    "output_lower_bound",
    "parse_figures",
    "path_function",
    "reproduce",
    "run_comparison",
    "run_controller",
]

# The names' modules are read from the ``if TYPE_CHECKING:`` imports above.
lazy_namespace(__name__, __file__, __all__)
