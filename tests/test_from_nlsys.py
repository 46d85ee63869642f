"""AffineSystem.from_nlsys: python-control plants written with numpy, traced.

Expected values are the plants' own functions (evaluated by python-control at
seeded states and inputs) and hand derivations; the failures are the typed
errors of the tracing module.
"""

import math

import control as ct
import numpy as np
import pytest
import sympy as sp

import zdcontrol as zd


def pendulum_update(t, x, u, params):
    g, length, b = params["g"], params["l"], params.get("b", 0.1)
    return np.array([x[1], -g / length * np.sin(x[0]) - b * x[1] + u[0]])


def pvtol_update(t, x, u, params):
    # the planar vertical take-off and landing aircraft of python-control's
    # examples: forces F1, F2 in the body frame, rotated by theta
    m, J, r, g, c = (params[k] for k in ("m", "J", "r", "g", "c"))
    theta = x[2]
    F1, F2 = u[0], u[1]
    return np.array(
        [
            x[3],
            x[4],
            x[5],
            (F1 * np.cos(theta) - F2 * np.sin(theta) - c * x[3]) / m,
            (F1 * np.sin(theta) + F2 * np.cos(theta) - m * g - c * x[4]) / m,
            r / J * F1,
        ]
    )


def vehicle_update(t, x, u, params):
    # the kinematic car of python-control's steering example: the steering
    # angle enters through tan, so the model is not input-affine
    a, b = params.get("refoffset", 1.5), params.get("wheelbase", 3.0)
    v, delta = u[0], u[1]
    alpha = np.arctan2(a * np.tan(delta), b)
    return np.array(
        [v * np.cos(x[2] + alpha), v * np.sin(x[2] + alpha), v / a * np.sin(alpha)]
    )


PVTOL = {"m": 4.0, "J": 0.0475, "r": 0.25, "g": 9.8, "c": 0.05}


def _same_rhs(plant, nl, seed, params):
    """The traced F(x, u) against the plant's own function at seeded points."""
    rng = np.random.default_rng(seed)
    u_sym = sp.Matrix(sp.symbols(f"v0:{plant.ninputs}", real=True))
    rhs = sp.lambdify(
        [plant.states, list(u_sym)], list(plant.numeric(plant.f + plant.G * u_sym))
    )
    for _ in range(5):
        x = rng.uniform(-2, 2, nl.nstates)
        u = rng.uniform(-2, 2, nl.ninputs)
        want = nl.updfcn(0.0, x, u, params)
        np.testing.assert_allclose(rhs(x, u), want, rtol=1e-13, atol=1e-13)


def test_pendulum_traced_with_its_parameters():
    nl = ct.nlsys(
        pendulum_update,
        lambda t, x, u, params: x[0],
        states=["q", "w"],
        inputs=["tau"],
        outputs=["y"],
        params={"g": 9.81, "l": 0.5},
        name="pendulum",
    )
    plant = zd.AffineSystem.from_nlsys(nl)
    q, w = plant.states
    g, length = sp.symbols("g l", real=True)
    assert plant.f[1].equals(-g / length * sp.sin(q) - 0.1 * w)
    assert list(plant.G) == [0, 1]
    assert plant.param_values == {"g": 9.81, "l": 0.5}
    assert plant.name == "pendulum"
    assert list(plant.inputs) == ["tau"] and list(plant.output_names) == ["y"]
    assert plant.relative_degree().degree == 2
    # python-control's response of both plants: one trajectory
    t = np.linspace(0, 2, 41)
    x0, u = [0.4, 0.0], 0.3 * np.ones_like(t)
    theirs = ct.input_output_response(nl, t, u, x0, solve_ivp_kwargs={"rtol": 1e-10})
    ours = ct.input_output_response(
        plant.to_iosys(), t, u, x0, solve_ivp_kwargs={"rtol": 1e-10}
    )
    np.testing.assert_allclose(ours.outputs[0], theirs.outputs, atol=1e-8)


def test_parameter_overrides_and_default_labels():
    nl = ct.nlsys(
        pendulum_update,
        None,
        states=2,
        inputs=1,
        outputs=2,
        params={"g": 9.81, "l": 1.0},
    )
    plant = zd.AffineSystem.from_nlsys(nl, params={"l": 2.0}, name="p2")
    assert [s.name for s in plant.states] == ["x0", "x1"]  # x[0] -> x0
    assert list(plant.inputs) == ["u0"] and plant.name == "p2"
    assert plant.param_values == {"g": 9.81, "l": 2.0}
    assert list(plant.outputs_h) == list(plant.states)  # no output function: y = x
    _same_rhs(plant, nl, 1, {"g": 9.81, "l": 2.0})


def test_pvtol_two_inputs_two_outputs():
    nl = ct.nlsys(
        pvtol_update,
        lambda t, x, u, params: np.array([x[0], x[1]]),
        states=["x", "y", "th", "xd", "yd", "thd"],
        inputs=["F1", "F2"],
        outputs=["px", "py"],
        params=PVTOL,
    )
    plant = zd.AffineSystem.from_nlsys(nl)
    _same_rhs(plant, nl, 2, PVTOL)
    # by hand: y = (x, y) has degree (2, 2); A = R(theta) / m, det A = 1/m^2
    vrd = plant.vector_relative_degree()
    assert vrd.degrees == (2, 2) and vrd.case == 1
    A = vrd.decoupling.xreplace({plant.states[2]: 0.3, sp.Symbol("m", real=True): 4.0})
    R = np.array([[math.cos(0.3), -math.sin(0.3)], [math.sin(0.3), math.cos(0.3)]])
    np.testing.assert_allclose(np.array(A, dtype=float), R / 4.0, rtol=1e-13)


def test_a_plant_that_is_not_input_affine_is_refused():
    nl = ct.nlsys(
        vehicle_update, None, states=["x", "y", "th"], inputs=["v", "delta"], outputs=3
    )
    with pytest.raises(zd.ModelError, match="not affine in the input"):
        zd.AffineSystem.from_nlsys(nl)


def _plant(update, output=None, **kw):
    output = output or (lambda t, x, u, p: x[0])
    return ct.nlsys(update, output, states=2, inputs=1, outputs=1, **kw)


@pytest.mark.parametrize(
    ("update", "output", "match"),
    [
        (lambda t, x, u, p: [math.sin(x[0]), u[0]], None, "to a float .math.sin"),
        (lambda t, x, u, p: [float(x[1]), u[0]], None, "to a float"),
        (lambda t, x, u, p: [x[1] if x[0] > 0 else -x[1], u[0]], None, "compares x0"),
        (lambda t, x, u, p: [np.floor(x[1]), u[0]], None, "floor has no symbolic"),
        (lambda t, x, u, p: [x[1], u[0] + np.sin(t)], None, "depend on time"),
        (lambda t, x, u, p: [x[1]], None, "returned 1 value"),
        (
            lambda t, x, u, p: [x[1], u[0]],
            lambda t, x, u, p: x[0] + u[0],
            "feedthrough",
        ),
        (lambda t, x, u, p: [x[1], "u"], None, "combined a state with a str"),
        (
            lambda t, x, u, p: np.linalg.solve(np.eye(2), [x[1], u[0]]),
            None,
            "update function could not be traced: .* raised",
        ),
        (lambda t, x, u, p: np.array([x[1], u[0]], dtype=float), None, "to a float"),
    ],
)
def test_functions_that_cannot_be_traced_say_why(update, output, match):
    with pytest.raises(zd.TracingError, match=match) as err:
        zd.AffineSystem.from_nlsys(_plant(update, output))
    assert isinstance(err.value, ValueError)


def test_what_is_not_a_continuous_plant_with_states():
    with pytest.raises(zd.ArgumentTypeError, match=r"control\.NonlinearIOSystem"):
        zd.AffineSystem.from_nlsys(ct.tf([1], [1, 1]))
    with pytest.raises(zd.ModelError, match="discrete-time"):
        zd.AffineSystem.from_nlsys(_plant(lambda t, x, u, p: [x[1], u[0]], dt=0.1))
    with pytest.raises(zd.ModelError, match="no states"):
        zd.AffineSystem.from_nlsys(
            ct.nlsys(None, lambda t, x, u, p: u[0], inputs=1, outputs=1)
        )
