"""zdcontrol: zeroing-dynamics tracking control on top of python-control.

The data flow is symbolic model -> design -> blocks -> closed loop ->
simulate -> analyse: :class:`AffineSystem` holds ``dx/dt = f(x) + G(x) u,
y = h(x)``; its Lie derivatives give the relative degree and the ZD/ZGD/GD
laws; :func:`zd_controller`, :func:`zgd_controller`, :func:`gd_controller`
and :func:`reference` build python-control blocks; :func:`closed_loop` wires
them with :func:`control.interconnect`; :func:`simulate` runs the loop.

The namespace holds the toolbox only. The paper's application (Figures 3-8,
the flexible-joint comparison study and the ``zdcontrol`` command line) is the
subpackage :mod:`zdcontrol.paper`, built on top of it.

Importing the package is cheap: a public name is imported from its module the
first time it is used (:pep:`562`), so ``import zdcontrol`` loads neither
python-control, sympy nor the optional extras until a name needs them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .base.namespace import lazy_namespace

if TYPE_CHECKING:
    from . import digital as digital
    from . import paper as paper
    from . import plants
    from .analysis.animate import Linkage, animate, linkage_of, save_animation
    from .analysis.explore import explore
    from .analysis.metrics import (
        TrackingMetrics,
        convergence_time,
        per_output_metrics,
        tracking_metrics,
    )
    from .analysis.robot_study import panda_study
    from .analysis.study import Scenario, compare, overlay_plot, run_loop, step_table
    from .base.outcome import RunOutcome
    from .blocks.baselines import (
        LQRDesign,
        PIDDesign,
        decentralized_pid,
        flat_reference_map,
        linearize,
        lqr_tracker,
        mimo_lqr_tracker,
        operating_point,
        pid_controller,
    )
    from .blocks.controllers import (
        ControllerBlock,
        ControllerDesign,
        MIMOControllerBlock,
        controller_block,
        gd_controller,
        zd_controller,
        zgd_controller,
    )
    from .blocks.loop import closed_loop, plant_block
    from .blocks.reference import reference, smooth_step
    from .blocks.robust import (
        error_stages,
        integral_zgd_controller,
        regularized_zd_controller,
        zg_controller,
    )
    from .blocks.saturation import saturation
    from .design.activations import finite_time_bound
    from .design.lambdas import zd_coefficients
    from .design.record import MIMODesign, ZDDesign, mimo_design, zd_design
    from .digital import (
        SampledController,
        SampledObserver,
        export_c,
        extended_observer,
        sampled,
        simulate_sampled,
    )
    from .exceptions import (
        ArgumentError,
        ArgumentTypeError,
        CacheWarning,
        DBZWarning,
        DesignError,
        DivergenceError,
        ExpressionError,
        FigureError,
        InfeasiblePathError,
        MissingDependencyError,
        ModelError,
        ModelWarning,
        OutputError,
        OutputExistsError,
        PathRangeWarning,
        ReferenceSignalError,
        RelativeDegreeError,
        SimulationError,
        SingularityError,
        TracingError,
        UnknownNameError,
        UnsafeDirectoryError,
        ZDControlError,
        ZeroDynamicsWarning,
    )
    from .model.affine import AffineSystem
    from .model.structure import (
        RelativeDegree,
        VectorRelativeDegree,
        vector_relative_degree,
    )
    from .model.zero_dynamics import ZeroDynamics, zero_dynamics
    from .sim.backends.choice import FallbackWarning
    from .sim.cache import compile_loop
    from .sim.compiled import CompiledLoop
    from .sim.many import simulate_many
    from .sim.montecarlo import monte_carlo, uncertain_params
    from .sim.response import RunInfo
    from .sim.simulate import initial_state, simulate
    from .symbolic.iosys import Guard, SymbolicIOSystem
    from .symbolic.lie import lie_derivative

__version__ = "0.1.0"

__all__ = [
    "AffineSystem",
    "ArgumentError",
    "ArgumentTypeError",
    "CacheWarning",
    "CompiledLoop",
    "ControllerBlock",
    "ControllerDesign",
    "DBZWarning",
    "DesignError",
    "DivergenceError",
    "ExpressionError",
    "FallbackWarning",
    "FigureError",
    "Guard",
    "InfeasiblePathError",
    "LQRDesign",
    "Linkage",
    "MIMOControllerBlock",
    "MIMODesign",
    "MissingDependencyError",
    "ModelError",
    "ModelWarning",
    "OutputError",
    "OutputExistsError",
    "PIDDesign",
    "PathRangeWarning",
    "ReferenceSignalError",
    "RelativeDegree",
    "RelativeDegreeError",
    "RunInfo",
    "RunOutcome",
    "SampledController",
    "SampledObserver",
    "Scenario",
    "SimulationError",
    "SingularityError",
    "SymbolicIOSystem",
    "TracingError",
    "TrackingMetrics",
    "UnknownNameError",
    "UnsafeDirectoryError",
    "VectorRelativeDegree",
    "ZDControlError",
    "ZDDesign",
    "ZeroDynamics",
    "ZeroDynamicsWarning",
    "animate",
    "closed_loop",
    "compare",
    "compile_loop",
    "controller_block",
    "convergence_time",
    "decentralized_pid",
    "error_stages",
    "explore",
    "export_c",
    "extended_observer",
    "finite_time_bound",
    "flat_reference_map",
    "gd_controller",
    "initial_state",
    "integral_zgd_controller",
    "lie_derivative",
    "linearize",
    "linkage_of",
    "lqr_tracker",
    "mimo_design",
    "mimo_lqr_tracker",
    "monte_carlo",
    "operating_point",
    "overlay_plot",
    "panda_study",
    "per_output_metrics",
    "pid_controller",
    "plant_block",
    "plants",
    "reference",
    "regularized_zd_controller",
    "run_loop",
    "sampled",
    "saturation",
    "save_animation",
    "simulate",
    "simulate_many",
    "simulate_sampled",
    "smooth_step",
    "step_table",
    "tracking_metrics",
    "uncertain_params",
    "vector_relative_degree",
    "zd_coefficients",
    "zd_controller",
    "zd_design",
    "zero_dynamics",
    "zg_controller",
    "zgd_controller",
]

# Each public name is imported, when used, from where the imports above say it
# lives, and the subpackages (``zd.plants``, ``zd.paper``, ``zd.digital``) too.
lazy_namespace(__name__, __file__, __all__)
