"""Exception classes used throughout zdcontrol.

Every error raised by zdcontrol derives from :class:`ZDControlError` and from
the matching builtin exception, so callers can catch either the library-wide
base class or the builtin they already know (``ValueError``,
``ArithmeticError``, ``RuntimeError``).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "ArgumentError",
    "ArgumentTypeError",
    "CacheWarning",
    "DBZWarning",
    "DesignError",
    "DivergenceError",
    "ExpressionError",
    "FigureError",
    "InfeasiblePathError",
    "MissingDependencyError",
    "ModelError",
    "ModelWarning",
    "OutputError",
    "OutputExistsError",
    "PathRangeWarning",
    "ReferenceSignalError",
    "RelativeDegreeError",
    "SimulationError",
    "SingularityError",
    "TracingError",
    "UnknownNameError",
    "UnsafeDirectoryError",
    "ZDControlError",
    "ZeroDynamicsWarning",
]


class ZDControlError(Exception):
    """Base class of every exception raised by zdcontrol.

    Examples
    --------
    One ``except`` catches every kind of error zdcontrol raises:

    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> for lambdas in (-1.0, "55"):
    ...     try:
    ...         zd.zd_controller(plant, lambdas)
    ...     except zd.ZDControlError as err:
    ...         print(type(err).__name__)
    DesignError
    ArgumentTypeError
    """


class ArgumentError(ZDControlError, ValueError):
    """An argument has the right type but a value zdcontrol cannot use.

    Raised for NaN/inf numbers, values out of range, empty sequences, unknown
    option strings and unknown names (parameters, inputs, states).

    Examples
    --------
    A reference needs a derivative order of at least 0:

    >>> import zdcontrol as zd
    >>> try:
    ...     zd.reference("sin(t)", -1)
    ... except zd.ArgumentError as err:
    ...     print(isinstance(err, ValueError), err)
    True order must be >= 0, got -1
    """


class ArgumentTypeError(ZDControlError, TypeError):
    """An argument has a type zdcontrol does not accept.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> try:
    ...     zd.zd_controller(zd.plants.flexible_joint(), "55")
    ... except zd.ArgumentTypeError as err:
    ...     print(isinstance(err, TypeError), str(err).split("; ")[1])
    True write 5 or (5, 5), not a string
    """


class MissingDependencyError(ZDControlError, ImportError):
    """An optional dependency that a feature needs is not installed.

    The message names the package and the extra that installs it.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> issubclass(zd.MissingDependencyError, ImportError)
    True
    """


class UnknownNameError(ZDControlError, AttributeError):
    """A name that the ``zdcontrol`` namespace does not have.

    The message names the closest public names (a misspelling) or points to
    ``dir(zdcontrol)``.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> try:
    ...     zd.zd_controler
    ... except zd.UnknownNameError as err:
    ...     print(isinstance(err, AttributeError), err.name)
    ...     print(str(err).split("; ")[1])
    True zd_controler
    did you mean 'zd_controller', 'zgd_controller' or 'zg_controller'?
    """


class OutputError(ZDControlError, OSError):
    """A file cannot be written where zdcontrol was asked to write it.

    The directory does not exist (or cannot be created), is not a directory,
    or refuses the write; the message names the path, the reason and the fix.
    The subclasses :class:`OutputExistsError` and :class:`UnsafeDirectoryError`
    are the two refusals of :mod:`zdcontrol.base.files`.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> from zdcontrol.digital import export_c
    >>> ctrl = zd.zd_controller(zd.plants.flexible_joint(), 10)
    >>> try:
    ...     export_c(ctrl, "/no/such/directory")
    ... except zd.OutputError as err:
    ...     print(isinstance(err, OSError), str(err).split(";")[0])
    True cannot write into '/no/such/directory': it does not exist
    """


class OutputExistsError(OutputError, FileExistsError):
    """A file that zdcontrol did not write is in the way of one it writes.

    zdcontrol replaces only the files it wrote itself (listed with their
    content hashes in the directory's manifest, unchanged since); anything
    else needs ``overwrite=True`` (``--force`` on the command line).

    Examples
    --------
    >>> import os, tempfile, zdcontrol as zd
    >>> from zdcontrol.base.files import OutputDirectory
    >>> with tempfile.TemporaryDirectory() as out:
    ...     open(os.path.join(out, "notes.txt"), "w").close()  # not zdcontrol's
    ...     try:
    ...         OutputDirectory(out).write_text("notes.txt", "new")
    ...     except zd.OutputExistsError as err:
    ...         print(isinstance(err, FileExistsError), str(err).split("; ")[1])
    True move it away, or pass overwrite=True to replace it
    """


class UnsafeDirectoryError(OutputError, PermissionError):
    """A directory others can write into is refused for zdcontrol's files.

    In such a directory anyone can plant a file or a link under the names
    zdcontrol writes; a sticky directory owned by the user (others may add
    files but not replace or remove the user's) is accepted.

    Examples
    --------
    A directory of mode 777 (not sticky):

    >>> import os, tempfile, zdcontrol as zd
    >>> from zdcontrol.digital import export_c
    >>> ctrl = zd.zd_controller(zd.plants.flexible_joint(), 10)
    >>> with tempfile.TemporaryDirectory() as out:
    ...     os.chmod(out, 0o777)
    ...     try:
    ...         export_c(ctrl, out)
    ...     except PermissionError as err:
    ...         print(type(err).__name__, str(err).split(": ")[1].split(" (")[0])
    UnsafeDirectoryError it is writable by others
    """


class ModelError(ZDControlError, ValueError):
    """The symbolic model is malformed (shapes, symbols, parameters, affinity).

    Examples
    --------
    >>> import sympy as sp, zdcontrol as zd
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> zd.AffineSystem([x1, x2], [x2], [[0], [1]], x1)
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ModelError: f has 1 entries but there are 2 states
    """


class ModelWarning(UserWarning):
    """A model leaves out part of what it was built from.

    For instance the Coulomb friction of a URDF's joints, which is not a
    smooth input-affine term (the robot models keep the viscous damping).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> issubclass(zd.ModelWarning, UserWarning)
    True
    """


class ExpressionError(ModelError):
    """A string or sympy expression is not one zdcontrol accepts.

    Strings are parsed through a whitelist (numbers, known names, arithmetic,
    calls of known functions) before sympy sees them; anything else
    (attributes, subscripts, lambdas, unknown functions), complex values and
    constructs the code printers cannot handle raise this error.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> try:
    ...     zd.reference("__import__('os').system('echo hi')", 2)
    ... except zd.ExpressionError as err:
    ...     print(isinstance(err, ValueError), str(err).split(": ")[1].split(" (")[0])
    True an attribute access cannot be called
    """


class TracingError(ModelError):
    """A python-control plant's function could not be traced symbolically.

    Raised by :meth:`AffineSystem.from_nlsys
    <zdcontrol.AffineSystem.from_nlsys>` when an update or output function
    converts a state to a float (``math.sin``, ``float(x)``), branches on it,
    uses a function without a symbolic counterpart, depends on time, or has
    direct feedthrough; the message names what failed.

    Examples
    --------
    >>> import math, control as ct, zdcontrol as zd
    >>> plant = ct.nlsys(lambda t, x, u, p: [math.sin(x[0]) + u[0]], None,
    ...                  states=1, inputs=1)
    >>> try:
    ...     zd.AffineSystem.from_nlsys(plant)
    ... except zd.TracingError as err:
    ...     print(str(err)[:52], isinstance(err, ValueError))
    a traced function converted x0 to a float (math.sin, True
    """


class RelativeDegreeError(ZDControlError, ValueError):
    """The output has no (well-defined) relative degree with respect to the input.

    Examples
    --------
    A constant output is never affected by the input:

    >>> import sympy as sp, zdcontrol as zd
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> system = zd.AffineSystem([x1, x2], [x2, 0], [[0], [1]], sp.Integer(1))
    >>> try:
    ...     system.relative_degree()
    ... except zd.RelativeDegreeError as err:
    ...     print(str(err).split(":")[0])
    the output 1 of plant has no relative degree
    """


class DesignError(ZDControlError, ValueError):
    """A controller design parameter is invalid (number or sign of gains, ...).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> try:
    ...     zd.zd_controller(zd.plants.flexible_joint(), -1.0)
    ... except zd.DesignError as err:
    ...     print(isinstance(err, ValueError), str(err).split(" (")[0])
    True every lambda must be finite and > 0
    """


class ReferenceSignalError(ZDControlError, ValueError):
    """A desired path cannot serve as a reference of the requested order.

    Examples
    --------
    The message names the symbols and the fix:

    >>> import zdcontrol as zd
    >>> try:
    ...     zd.reference("k*sin(t)", 4)
    ... except zd.ReferenceSignalError as err:
    ...     problem, fix = str(err).split("; ")
    >>> problem
    "the path k*sin(t) has free symbols ['k']"
    >>> fix
    'a reference may depend on t only (substitute numbers for the other symbols)'
    """


class InfeasiblePathError(ZDControlError, ValueError):
    """A desired path leaves what the output can reach (a robot's workspace).

    No controller can follow it there: the analogue of the paper's
    infeasible paths (Figures 7-8), reported before any simulation.

    Parameters
    ----------
    message : str
        What left the workspace, where and when, and the fix.
    t : float
        The first sampled time at which the path is out of reach.
    point : array_like
        The path's point at ``t``.
    distance : float
        Its distance to the nearest reachable point found.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> err = zd.InfeasiblePathError("out of reach", 1.5, [1.0, 0, 0], 0.2)
    >>> isinstance(err, ValueError), err.t, err.distance
    (True, 1.5, 0.2)
    """

    def __init__(self, message: str, t: float, point, distance: float):
        super().__init__(message)
        self.t = float(t)
        self.point = np.asarray(point, dtype=float).copy()
        self.distance = float(distance)


class SimulationError(ZDControlError, RuntimeError):
    """The numerical integration of a loop failed.

    Parameters
    ----------
    message : str
        What went wrong.
    t : float, optional
        The last time the solver reached, when known.

    Examples
    --------
    The error keeps its time through pickling (for worker processes):

    >>> import pickle
    >>> err = SimulationError("the step size became too small", t=1.5)
    >>> copy = pickle.loads(pickle.dumps(err))
    >>> str(copy), copy.t, isinstance(copy, RuntimeError)
    ('the step size became too small', 1.5, True)
    """

    def __init__(self, message: str, t: float | None = None, x=None):
        super().__init__(message)
        self.t = None if t is None else float(t)
        self.x = None if x is None else np.asarray(x, dtype=float).copy()

    def __reduce__(self):
        return (type(self), (str(self), self.t, self.x))


class FigureError(ZDControlError, RuntimeError):
    """One of the paper's figures could not be made.

    Raised by :func:`zdcontrol.paper.reproduce` (whether the figures run in
    this process or in worker processes) when making a figure raises; the
    message names the figure and the original error, which is kept as the
    ``__cause__`` when the figure ran in this process.

    Examples
    --------
    >>> import pickle
    >>> err = FigureError("figure7 failed: ValueError: bad; rerun with --jobs 1")
    >>> copy = pickle.loads(pickle.dumps(err))
    >>> str(copy).startswith("figure7"), isinstance(copy, RuntimeError)
    (True, True)
    """


class DivergenceError(SimulationError):
    """A state or signal of the loop left the divergence bound.

    Parameters
    ----------
    message : str
        What diverged, and the bound.
    t : float, optional
        The time the bound was first exceeded.
    x : array_like, optional
        The loop state at that time.

    Examples
    --------
    >>> err = DivergenceError("|x1| exceeded 1e3", t=2.5, x=[1e3, 0.0])
    >>> isinstance(err, SimulationError), err.t
    (True, 2.5)
    """


class SingularityError(ZDControlError, ArithmeticError):
    """A controller reached a point where its law divides by (almost) zero.

    Parameters
    ----------
    message : str
        Human readable description.
    t : float
        Simulation time at which the singularity was reached.
    x : array_like
        Plant state seen by the controller at that time.
    tol : float
        Tolerance below which the divisor was considered zero.
    value : float
        The divisor's value at ``(t, x)``.

    Examples
    --------
    The ZD law of ``y2 = x1^2 + x3^2`` divides by ``a(x) ~ (x1 - x3)``, which
    is zero at the rest state:

    >>> import warnings, numpy as np, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint(output="nonlinear")
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", zd.DBZWarning)
    ...     ctrl = zd.zd_controller(plant, 5.0)
    >>> loop = zd.closed_loop(plant, ctrl, zd.reference("0.5 + 0.25*sin(t)", 2))
    >>> try:
    ...     zd.simulate(loop, np.linspace(0, 1, 11))
    ... except zd.SingularityError as err:
    ...     print(err.t, err.x, err.value, err.tol == ctrl.design.guards[0].tol)
    0.0 [0. 0. 0. 0.] 0.0 True
    """

    def __init__(self, message: str, t: float, x, tol: float, value: float):
        super().__init__(message)
        self.t = float(t)
        self.x = np.asarray(x, dtype=float).copy()
        self.tol = float(tol)
        self.value = float(value)

    def __reduce__(self):
        return (type(self), (str(self), self.t, self.x, self.tol, self.value))


class DBZWarning(UserWarning):
    """A control law divides by a term that vanishes somewhere (Case II).

    Examples
    --------
    Turned into an error, it stops the design and says where the law divides
    by zero:

    >>> import warnings, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint(output="nonlinear")
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("error", zd.DBZWarning)
    ...     try:
    ...         zd.zd_controller(plant, 5.0)
    ...     except zd.DBZWarning as warning:
    ...         print(str(warning).split(", which ")[1].split(";")[0])
    vanishes on [Eq(x1, x3)] (the DBZ set)
    """


class PathRangeWarning(UserWarning):
    """A reference path leaves the range of the output it is for.

    Raised by :func:`~zdcontrol.closed_loop` when the output ``h(x)`` is
    provably never below (or above) a value the path takes, as
    ``y2 = x1^2 + x3^2 >= 0`` against ``0.5 sin(t)``: no state gives that
    value, so the loop cannot track the path there.

    Examples
    --------
    The message gives the first time the path is out of range, and the fix:

    >>> import warnings, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint(output="nonlinear")
    >>> ctrl = zd.zgd_controller(plant, [5, 5], eta=1e3)
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("error", zd.PathRangeWarning)
    ...     try:
    ...         zd.closed_loop(plant, ctrl, zd.reference("0.5*sin(t)", 2))
    ...     except zd.PathRangeWarning as warning:
    ...         message = str(warning)
    >>> message.split(" (value")[0].split(" is ")[1]
    'below 0 at t = 3.145 s'
    >>> message.split(". ")[-1]
    "Shift or scale the path into the output's range."
    """


class CacheWarning(UserWarning):
    """The compiled-code cache could not be used; compiling in memory instead.

    Examples
    --------
    >>> import warnings, zdcontrol as zd
    >>> issubclass(zd.CacheWarning, UserWarning)
    True
    """


class ZeroDynamicsWarning(UserWarning):
    """The zero dynamics of the design are unstable (non-minimum phase).

    A ZD-type law makes the outputs follow their error equations and leaves
    the remaining ``n - sum(r_i)`` states to the zero dynamics; when these are
    unstable, the internal states diverge while the outputs track.

    Examples
    --------
    >>> import warnings, zdcontrol as zd
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     ctrl = zd.zd_controller(zd.plants.pendubot(), 5.0)
    >>> [w.category.__name__ for w in caught]
    ['ZeroDynamicsWarning']
    """
