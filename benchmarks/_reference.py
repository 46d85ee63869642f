"""Hand-written fused right-hand sides (numba), the speed floor of the benchmarks.

Typed by hand from eq. (17) and derived by hand, independently of zdcontrol's
sympy code, so the benchmarks also cross-check the compiled backend.

With ``b = K_s/J_l``, ``c = m g h/J_l``, ``k = K_s/J_h``,
``al = K_m^2 K_g^2/(R_m J_h)``, ``be = K_m K_g/(R_m J_h)``:

- linear output ``y = x1 + x3``: ``y' = x2 + x4``, ``y'' = -b x3 + c sin y``,
  ``y''' = -b x4 + c cos(y) y'``, ``y'''' = F + b be u`` with
  ``F = -b(-(k + b) x3 + al x2 + c sin y) - c sin(y) y'^2 + c cos(y) y''``;
  the ZD law makes ``y'''' = yd'''' - sum_k c_k e^(4-k)``.
- nonlinear output ``y = x1^2 + x3^2``: ``y' = 2(x1 x2 + x3 x4)``,
  ``y'' = Lf2 + a u`` with ``a = 2 be (x1 - x3)`` and ``Lf2 = 2(x2^2 + x4^2
  + x1(k x3 - al x2) + x3(-(k + b) x3 + al x2 + c sin(x1 + x3)))``; the ZGD
  law is ``u' = -eta a (a u + J)``, ``J = Lf2 + c1 y' + c2 y - (yd'' + c1 yd'
  + c2 yd)``.
"""

import math

import numba
import numpy as np

from zdcontrol.plants import TABLE1

P = TABLE1
B = P["K_s"] / P["J_l"]
C = P["m"] * P["g"] * P["h"] / P["J_l"]
K = P["K_s"] / P["J_h"]
AL = P["K_m"] ** 2 * P["K_g"] ** 2 / (P["R_m"] * P["J_h"])
BE = P["K_m"] * P["K_g"] / (P["R_m"] * P["J_h"])


@numba.njit(cache=True)
def _plant(x, u):
    x1, x2, x3, x4 = x[0], x[1], x[2], x[3]
    out = np.empty(4)
    out[0] = x2
    out[1] = K * x3 - AL * x2 + BE * u
    out[2] = x4
    out[3] = -K * x3 + AL * x2 - BE * u - B * x3 + C * math.sin(x1 + x3)
    return out


@numba.njit(cache=True)
def zd_linear_u(t, x, c1, c2, c3, c4):
    """The ZD law for y = x1 + x3 and yd = pi sin(t)/4 + pi/4."""
    x1, x2, x3, x4 = x[0], x[1], x[2], x[3]
    q = math.pi / 4
    s, co = math.sin(t), math.cos(t)
    yd0, yd1, yd2, yd3, yd4 = q * s + q, q * co, -q * s, -q * co, q * s
    y = x1 + x3
    y1 = x2 + x4
    y2 = -B * x3 + C * math.sin(y)
    y3 = -B * x4 + C * math.cos(y) * y1
    F = (
        -B * (-(K + B) * x3 + AL * x2 + C * math.sin(y))
        - C * math.sin(y) * y1 * y1
        + C * math.cos(y) * y2
    )
    v = yd4 - c1 * (y3 - yd3) - c2 * (y2 - yd2) - c3 * (y1 - yd1) - c4 * (y - yd0)
    return (v - F) / (B * BE)


@numba.njit(cache=True)
def zd_linear_rhs(x, t, c1, c2, c3, c4):
    """Figure 3 loop, fused by hand (odeint's argument order)."""
    return _plant(x, zd_linear_u(t, x, c1, c2, c3, c4))


@numba.njit(cache=True)
def zgd_nonlinear_rhs(z, t, eta, c1, c2):
    """ZGD loop on y = x1^2 + x3^2, yd = 0.3 + 0.1 sin t; z = (x1..x4, u)."""
    x1, x2, x3, x4, u = z[0], z[1], z[2], z[3], z[4]
    yd0, yd1, yd2 = 0.3 + 0.1 * math.sin(t), 0.1 * math.cos(t), -0.1 * math.sin(t)
    y = x1 * x1 + x3 * x3
    y1 = 2 * (x1 * x2 + x3 * x4)
    lf2 = 2 * (
        x2 * x2
        + x4 * x4
        + x1 * (K * x3 - AL * x2)
        + x3 * (-(K + B) * x3 + AL * x2 + C * math.sin(x1 + x3))
    )
    a = 2 * BE * (x1 - x3)
    J = lf2 + c1 * y1 + c2 * y - (yd2 + c1 * yd1 + c2 * yd0)
    out = np.empty(5)
    out[:4] = _plant(z[:4], u)
    out[4] = -eta * a * (a * u + J)
    return out
