"""Whether a robot's frame can reach a desired path: its workspace, numerically.

A path that leaves the workspace (the set of frame positions within the
joint limits) cannot be followed by any controller: the analogue of the
paper's infeasible paths. :func:`path_reach` measures, at each sampled time,
the distance from the path's point to the nearest reachable point found by
a bounded least-squares inverse kinematics (SciPy's ``least_squares``, the
residual and its Jacobian from Pinocchio), started from the previous
point's solution and from seeded configurations within the limits.

The verdict is numeric: a point counts as reachable when a configuration
within ``tol`` of it is found; a local search may miss a reachable point
(more ``seeds`` make that less likely), never the reverse.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..base.validation import check_real, check_real_array
from ..exceptions import ArgumentError, InfeasiblePathError

__all__ = ["PathReach", "check_path", "path_reach"]


@dataclass(frozen=True)
class PathReach:
    """How far a sampled path is from a robot frame's workspace.

    Parameters
    ----------
    times : numpy.ndarray
        The sampled times.
    distance : numpy.ndarray
        At each time, the distance (m) from the path's point to the nearest
        reachable point found.
    positions : numpy.ndarray
        ``nv x len(times)``: the joint positions of those nearest points.
    tol : float
        The distance above which a point is out of reach.

    Examples
    --------
    >>> import numpy as np
    >>> reach = PathReach(np.array([0.0, 1.0]), np.array([0.0, 0.3]),
    ...                   np.zeros((1, 2)), 1e-6)
    >>> reach.feasible, reach.infeasible_intervals
    (False, [(1.0, 1.0)])
    """

    times: np.ndarray
    distance: np.ndarray
    positions: np.ndarray
    tol: float

    @property
    def feasible(self) -> bool:
        """Whether every sampled point is within ``tol`` of the workspace."""
        return bool(np.all(self.distance <= self.tol))

    @property
    def infeasible_intervals(self) -> list[tuple[float, float]]:
        """``(first, last)`` sampled times of each run of out-of-reach points."""
        out, start = [], None
        bad = self.distance > self.tol
        for k, b in enumerate(bad):
            if b and start is None:
                start = k
            if start is not None and (not b or k == len(bad) - 1):
                end = k if b else k - 1
                out.append((float(self.times[start]), float(self.times[end])))
                start = None
        return out


def _nearest(model, point, starts, low, high):
    def residual(angles):
        return model._output(model.state(angles)) - point

    def jacobian(angles):
        return model._kinematics(model.state(angles)).jacobian.copy()  # cached

    best = None
    for start in starts:
        fit = least_squares(
            residual,
            np.clip(start, low, high),
            jac=jacobian,
            bounds=(low, high),
            ftol=1e-15,
            xtol=1e-15,
            gtol=1e-15,
        )
        if best is None or fit.cost < best.cost:
            best = fit
        if np.sqrt(2 * best.cost) <= 1e-12:
            break
    return best.x, float(np.linalg.norm(best.fun))


def path_reach(model, times, points, *, tol: float = 1e-6, seeds: int = 8):
    """The distance of a sampled path from a robot frame's workspace.

    Parameters
    ----------
    model : RobotModel
        A model whose output is a frame's position.
    times : array_like
        The sampled times, increasing.
    points : array_like
        ``3 x len(times)``: the path's positions (m) at those times.
    tol : float, default 1e-6
        The distance (m) above which a point is out of reach.
    seeds : int, default 8
        Seeded starting configurations tried when the previous point's
        solution does not reach a point.

    Returns
    -------
    PathReach

    Raises
    ------
    ArgumentError, ArgumentTypeError
        If the model's output is not a frame, or for arrays of the wrong
        shape or with non-finite entries.
    """
    if model.frame is None:
        raise ArgumentError(
            f"{model.name}'s outputs are its joint positions, whose workspace is "
            "the box of its joint limits (model.position_limits); the reach of a "
            "path needs a frame output: from_urdf(..., frame=...)"
        )
    t = check_real_array(times, "times", ndim=1)
    p = check_real_array(points, "points", ndim=2)
    if p.shape != (3, t.size):
        raise ArgumentError(
            f"points needs shape (3, {t.size}) (one column per time), got {p.shape}"
        )
    tol = check_real(tol, "tol", low=0.0)
    low, high = model.position_limits
    samples = [model.positions(x) for x in model.sample_states(int(seeds))]
    angles = model.positions(model.sample_states(1)[0])
    distance, positions = np.empty(t.size), np.empty((model.nv, t.size))
    for k in range(t.size):
        angles, d = _nearest(model, p[:, k], [angles, *samples], low, high)
        distance[k], positions[:, k] = d, angles
    return PathReach(t, distance, positions, tol)


def check_path(model, times, points, *, tol: float = 1e-6, seeds: int = 8):
    """Check that a frame can reach every sampled point of a path.

    Parameters
    ----------
    model, times, points, tol, seeds
        As :func:`path_reach`.

    Returns
    -------
    PathReach
        When the path is feasible.

    Raises
    ------
    InfeasiblePathError
        At the first sampled time out of reach, with the point and its
        distance to the workspace.
    """
    reach = path_reach(model, times, points, tol=tol, seeds=seeds)
    if reach.feasible:
        return reach
    k = int(np.argmax(reach.distance > reach.tol))
    point = np.asarray(points, dtype=float)[:, k]
    raise InfeasiblePathError(
        f"the path of frame {model.frame!r} leaves the workspace of {model.name} "
        f"at t = {reach.times[k]:.6g} (point {np.array2string(point, precision=4)}, "
        f"{reach.distance[k]:.3g} m from the nearest reachable point; out of reach "
        f"on {reach.infeasible_intervals}): no controller can follow it there. "
        "Shrink or move the path into the workspace (numeric verdict: a bounded "
        "inverse kinematics from seeded starts)",
        t=reach.times[k],
        point=point,
        distance=reach.distance[k],
    )
