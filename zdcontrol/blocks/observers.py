"""Model-based observers of the unmeasured states (output feedback).

A flexible-joint rig measures the two angles ``x1`` (hub) and ``x3`` (joint
deflection) with encoders; the ZD law also needs the rates ``x2``, ``x4``.
:func:`extended_observer` builds a constant-gain extended Kalman observer:

- prediction with the full nonlinear symbolic model ``f(x) + G(x) u`` (the
  same :func:`~zdcontrol.model.functions.plant_functions` as the hybrid
  simulation; sampled: four-stage Runge-Kutta over the hold, the held input
  known exactly),
- correction ``L (y_m - C x_hat)`` with the steady-state Kalman gain of the
  model linearized at an operating point (python-control's :func:`control.lqe`
  for the continuous observer, :func:`control.dlqe` on ``exp(A T)`` for the
  sampled one).

Why this one. A high-gain observer on the output's derivative chain needs the
chain ``y, y', y'', y'''`` to be reconstructed from one output and amplifies
the encoder's quantization by ``1/epsilon^3`` in the highest derivative; with
two measured angles the model gives the rates with far less gain. A full EKF
propagates a 4 x 4 covariance every sample; here the only nonlinearity is the
gravity torque ``m g h / J_l sin(x1 + x3)``, whose slope (at most
``|m g h / J_l| ~ 40 1/s^2``) is small against the spring terms
(``K_s/J_h + K_s/J_l ~ 1040 1/s^2``), so the gain of the linearization is
close to the EKF's at every state, and a constant gain is what a controller
board can afford (one 4 x 2 matrix, no matrix inverse). The nonlinear
prediction keeps the estimate unbiased where the linearization is not exact.
The noise covariances are the tuning: ``measurement_noise`` is the angle
noise's standard deviation (for an encoder of ``N`` counts per revolution,
``2 pi / (N sqrt(12))``), ``process_noise`` the intensity of white
disturbances on the rates of the unmeasured states (``x2'``, ``x4'``: torque
disturbances). That is where the noise must enter: put through the input
direction only, or on every state, the Kalman gain leaves two slow observer
poles at any noise ratio (measured on the flexible joint: ``-4.8 +- 14i``
and ``-1.45, -52.9`` 1/s, the zeros of the noise-to-measurement map); on
the rates every pole moves out like ``sqrt(q / r)`` (``-71`` 1/s for
``q = 1``, ``r = 1e-4``).
"""

from __future__ import annotations

from collections.abc import Sequence

import control as ct
import numpy as np
import scipy.linalg

from ..base.docstrings import shared
from ..base.validation import check_int, check_real, check_real_array
from ..exceptions import ArgumentError, ArgumentTypeError, DesignError
from ..model.affine import AffineSystem
from ..model.functions import PlantFunctions, plant_functions

__all__ = ["ContinuousObserver", "SampledObserver", "extended_observer"]


#: Noise levels are between this and its inverse: their squares (the
#: covariances) are then normal double-precision numbers.
_LOW = 1e-150


def _noise(value, name: str) -> float:
    """A noise level > 0 whose square is a normal double-precision number."""
    level = check_real(value, name, low=0, low_open=True, high=1 / _LOW)
    if level < _LOW:
        raise ArgumentError(
            f"{name} = {level:g} is below {_LOW:g}: its square (the covariance) "
            f"underflows; give a level of at least {_LOW:g}"
        )
    return level


def _measured(plant: AffineSystem, measured) -> list[str]:
    if measured is None:
        names = [s.name for s in plant.states if s in plant.h.free_symbols]
        return names or [plant.state_names[0]]
    if isinstance(measured, str) or not isinstance(measured, Sequence):
        raise ArgumentTypeError(
            f"measured must be a sequence of state names, got {measured!r}"
        )
    names = list(measured)
    unknown = [m for m in names if m not in plant.state_names]
    if unknown or not names or len(set(names)) != len(names):
        raise ArgumentError(
            f"measured must name distinct states of {plant.name} "
            f"{plant.state_names}, got {names}"
        )
    return names


def _signals(plant: AffineSystem, measured: list[str]) -> dict:
    """An observer's signal names: the measured states and ``u`` in, ``xhat[i]`` out."""
    estimate = [f"xhat[{i}]" for i in range(plant.nstates)]
    return {"inputs": [*measured, "u"], "outputs": estimate, "states": estimate}


# The parameters both observers take first (see zdcontrol.base.docstrings).
_ESTIMATED = """plant : AffineSystem
    The model.
measured : list of str
    The measured states.
gain : numpy.ndarray
    The correction gain ``L`` (n x p)."""


@shared(estimated=_ESTIMATED)
class SampledObserver(ct.NonlinearIOSystem):
    """A sampled constant-gain extended Kalman observer (``dt = T``).

    Build it with :func:`extended_observer` and a ``dt``. In python-control's
    convention its state is the predicted estimate ``x_hat_k^-``; its inputs
    are the measured signals then ``u`` (the input held over the coming
    interval); its outputs ``xhat[i]`` are the corrected estimate
    ``x_hat_k^- + L (y_k - C x_hat_k^-)``.

    Parameters
    ----------
    %(estimated)s
    dt : float
        Sample period.
    substeps : int
        Runge-Kutta steps per period in the prediction.
    functions : PlantFunctions
        The model's fused right-hand side.
    name : str
        Block name.

    Attributes
    ----------
    plant, measured, gain, substeps
        As given.
    """

    def __init__(
        self,
        plant: AffineSystem,
        measured: list,
        gain: np.ndarray,
        dt: float,
        substeps: int,
        functions: PlantFunctions,
        name: str,
    ):
        self.plant = plant
        self.measured = measured
        self.gain = gain
        self.substeps = substeps
        self._fun = functions
        self._idx = [plant.state_names.index(m) for m in measured]
        super().__init__(
            self._update, self._output, **_signals(plant, measured), dt=dt, name=name
        )

    def initial_estimate(self, measurement) -> np.ndarray:
        """The estimate at the first sample: measured states, others 0.

        Parameters
        ----------
        measurement : array_like
            The measured signals at the first sample.

        Returns
        -------
        numpy.ndarray
        """
        x = np.zeros(self.plant.nstates)
        x[self._idx] = measurement
        return x

    def correct(self, prior, measurement) -> np.ndarray:
        """The corrected estimate ``prior + L (y - C prior)``.

        Parameters
        ----------
        prior : array_like
            Predicted estimate.
        measurement : array_like
            Measured signals.

        Returns
        -------
        numpy.ndarray
        """
        prior = np.asarray(prior, dtype=float)
        return prior + self.gain @ (np.asarray(measurement) - prior[self._idx])

    def predict(self, estimate, u: float) -> np.ndarray:
        """The estimate one period later under the held input ``u`` (RK4).

        Parameters
        ----------
        estimate : array_like
            Corrected estimate at the sample.
        u : float
            The input held over the period.

        Returns
        -------
        numpy.ndarray
        """
        x = np.asarray(estimate, dtype=float)
        h = self.dt / self.substeps
        rhs = self._fun.rhs
        for _ in range(self.substeps):
            k1 = rhs(x, 0.0, u)
            k2 = rhs(x + 0.5 * h * k1, 0.0, u)
            k3 = rhs(x + 0.5 * h * k2, 0.0, u)
            k4 = rhs(x + h * k3, 0.0, u)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    def _update(self, t, x, inputs, params=None):
        p = len(self.measured)
        return self.predict(self.correct(x, inputs[:p]), float(inputs[p]))

    def _output(self, t, x, inputs, params=None):
        return self.correct(x, inputs[: len(self.measured)])

    def __reduce__(self):
        # the model's compiled functions do not pickle; the model does
        return (
            _sampled_observer,
            (self.plant, self.measured, self.gain, self.dt, self.substeps, self.name),
        )


def _sampled_observer(plant, measured, gain, dt, substeps, name) -> SampledObserver:
    return SampledObserver(
        plant, measured, gain, dt, substeps, plant_functions(plant), name
    )


@shared(estimated=_ESTIMATED)
class ContinuousObserver(ct.NonlinearIOSystem):
    """The continuous constant-gain extended Kalman observer (picklable).

    Build it with :func:`extended_observer` without ``dt``: ``dx_hat/dt =
    f(x_hat) + G(x_hat) u + L (y_m - C x_hat)``, outputs ``xhat[i]``.

    Parameters
    ----------
    %(estimated)s
    name : str
        Block name.
    functions : PlantFunctions, optional
        The model's fused right-hand side (default: built from ``plant``).

    Attributes
    ----------
    plant, measured, gain
        As given.
    """

    def __init__(
        self,
        plant: AffineSystem,
        measured: list,
        gain,
        name: str,
        functions: PlantFunctions | None = None,
    ):
        self.plant = plant
        self.measured = measured
        self.gain = np.asarray(gain, dtype=float)
        self._fun = (functions or plant_functions(plant)).rhs
        self._idx = [plant.state_names.index(m) for m in measured]
        super().__init__(
            self._update, self._output, **_signals(plant, measured), name=name
        )

    def _update(self, t, x, inputs, params=None):
        p = len(self._idx)
        correction = self.gain @ (inputs[:p] - x[self._idx])
        return self._fun(x, t, float(inputs[p])) + correction

    def _output(self, t, x, inputs, params=None):
        return x

    def __reduce__(self):
        return (type(self), (self.plant, self.measured, self.gain, self.name))


def _gain(design, args, rn: float, qn: float):
    """python-control's Kalman design, its numerical failures as a DesignError."""
    with np.errstate(all="ignore"):
        try:
            result = design(*args)
        except (ValueError, ArithmeticError, ct.ControlArgument) as exc:
            result, cause = None, f"{type(exc).__name__}: {exc}"
        else:
            cause = "non-finite gain"
    if result is None or not all(np.all(np.isfinite(r)) for r in result):
        raise DesignError(
            f"the observer gain cannot be computed for measurement_noise = {rn:g} "
            f"and process_noise = {qn:g} ({cause}); choose noise levels of "
            "closer magnitudes"
        )
    return result


def extended_observer(
    plant: AffineSystem,
    measured: Sequence[str] | None = None,
    *,
    dt: float | None = None,
    measurement_noise: float = 1e-3,
    process_noise: float = 1.0,
    operating_point: Sequence[float] | None = None,
    substeps: int = 1,
    name: str = "observer",
):
    """A constant-gain extended Kalman observer, continuous or sampled.

    See the module documentation for the design and why it was chosen.

    Parameters
    ----------
    plant : AffineSystem
        The single-input model (its parameter values are used).
    measured : sequence of str, optional
        The measured states (default: the states the output ``h`` depends
        on; ``["x1", "x3"]`` for the flexible joint).
    dt : float, optional
        Sample period: None builds the continuous observer, a number the
        sampled one.
    measurement_noise : float, default 1e-3
        Standard deviation of the measurement noise on each measured signal
        (> 0).
    process_noise : float, default 1.0
        Intensity of white disturbances on the rates of the unmeasured
        states (> 0); larger values make the observer faster and noisier.
    operating_point : sequence of float, optional
        State at which the model is linearized for the gain (default: 0).
    substeps : int, default 1
        Runge-Kutta steps per period of the sampled prediction.
    name : str, default "observer"
        Block name.

    Returns
    -------
    ContinuousObserver or SampledObserver
        Inputs: the measured signals, then ``u``; outputs (and states)
        ``xhat[0] ..``; attributes ``plant``, ``measured`` and ``gain``. Both
        pickle.

    Raises
    ------
    ArgumentTypeError
        For a plant that is not a single-input AffineSystem or arguments of
        the wrong type.
    ArgumentError
        For unknown measured states, noise levels outside ``[1e-150, 1e150]``,
        a non-positive ``dt``,
        or an operating point of the wrong length or with non-finite,
        boolean or non-real entries.
    DesignError
        If the Kalman gain cannot be computed for the noise levels (the
        Riccati equation fails).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> from zdcontrol.digital import extended_observer
    >>> obs = extended_observer(zd.plants.flexible_joint(), dt=1e-3)
    >>> obs.measured, obs.input_labels, obs.gain.shape
    (['x1', 'x3'], ['x1', 'x3', 'u'], (4, 2))
    >>> extended_observer(zd.plants.flexible_joint()).isctime(strict=True)
    True
    """
    functions = plant_functions(plant)
    names = _measured(plant, measured)
    rn = _noise(measurement_noise, "measurement_noise")
    qn = _noise(process_noise, "process_noise")
    substeps = check_int(substeps, "substeps", low=1)
    if not isinstance(name, str):
        raise ArgumentTypeError(f"name must be a string, got {type(name).__name__}")
    n = plant.nstates
    xeq = (
        np.zeros(n)
        if operating_point is None
        else check_real_array(operating_point, "operating_point")
    )
    if xeq.shape != (n,):
        raise ArgumentError(
            f"operating_point must have {n} entries (one per state), got shape "
            f"{xeq.shape}"
        )
    A = np.array(plant.jacobians(list(xeq), [0.0])[0], dtype=float)
    idx = [plant.state_names.index(m) for m in names]
    C = np.eye(n)[idx]
    G = np.eye(n)[:, [i for i in range(n) if i not in idx] or list(range(n))]
    Q = qn**2 * np.eye(G.shape[1])
    R = rn**2 * np.eye(len(names))
    if dt is None:
        return ContinuousObserver(
            plant, names, _gain(ct.lqe, (A, G, C, Q, R), rn, qn)[0], name, functions
        )
    period = check_real(dt, "dt", low=0.0, low_open=True)
    Ad = scipy.linalg.expm(A * period)
    # white noise of intensity Q over a period: covariance ~ Gd (Q / T) Gd^T
    # with Gd = int_0^T exp(A s) ds G (Van Loan, first order)
    k = G.shape[1]
    M = scipy.linalg.expm(np.block([[A, G], [np.zeros((k, n + k))]]) * period)
    Gd = M[:n, n:]
    # dlqe's gain is the predictor's, A P C' (C P C' + R)^-1; the observer
    # corrects first, with the filter gain P C' (C P C' + R)^-1 of the same P
    P = np.asarray(_gain(ct.dlqe, (Ad, Gd, C, Q / period, R), rn, qn)[1])
    Ld = P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
    return SampledObserver(plant, names, Ld, period, substeps, functions, name)
