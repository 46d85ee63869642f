"""The symbolic URDF route against Pinocchio and the hand-written arms.

``symbolic_from_urdf`` derives M, C, g in sympy; Pinocchio's CRBA, RNEA and
ABA (through the numeric model) and ``zd.plants.two_link_arm`` /
``flexible_joint_arm`` are the independent references.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
from robot_urdfs import planar_two_link, random_chain, spatial_three_joint, write

import zdcontrol as zd
from zdcontrol.model.urdf_source import describe_robot, read_urdf
from zdcontrol.model.urdf_symbolic import chain_dynamics

UR5_3 = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]


@pytest.fixture(scope="module")
def urdfs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("urdf_sym")
    return {
        "planar": write(folder, "planar", planar_two_link()),
        "spatial": write(folder, "spatial", spatial_three_joint()),
        "prismatic": write(
            folder,
            "prismatic",
            spatial_three_joint(kinds=("revolute", "prismatic", "revolute")),
        ),
        "continuous": write(
            folder, "continuous", random_chain(3, 3, ["continuous"] * 3)
        ),
        "damped": write(
            folder, "damped", spatial_three_joint(damping=(0.5, 1.5, 0.25))
        ),
    }


def _described(path, joints=None):
    return describe_robot(read_urdf(path), str(path), joints=joints)


def _numeric(system: zd.AffineSystem):
    """f(x) + G(x) u and h(x) of an AffineSystem, lambdified here."""
    values = {p: v for p, v in system.params.items()}
    f = sp.lambdify(system.states, system.f.xreplace(values), "numpy")
    G = sp.lambdify(system.states, system.G.xreplace(values), "numpy")
    h = sp.lambdify(system.states, list(system.outputs_h), "numpy")

    def rhs(x, u):
        return np.ravel(f(*x)) + np.asarray(G(*x), dtype=float) @ np.asarray(u)

    return rhs, lambda x: np.ravel(np.asarray(h(*x), dtype=float))


def _pinocchio_q(description, angles):
    """Pinocchio's configuration for joint coordinates (cos, sin for continuous)."""
    q = []
    for kind, a in zip(description.kinds, angles, strict=True):
        q += [np.cos(a), np.sin(a)] if kind == "continuous" else [a]
    return np.array(q)


@pytest.mark.parametrize(
    "which, joints",
    [
        ("planar", None),
        ("spatial", None),
        ("prismatic", None),
        ("continuous", None),
        ("ur5", UR5_3),
    ],
)
def test_mass_matrix_gravity_and_bias_equal_pinocchio(urdfs, which, joints):
    path = zd.plants.example_urdf("ur5") if which == "ur5" else urdfs[which]
    description = _described(path, joints)
    n = description.model.nv
    q = sp.symbols(f"a0:{n}", real=True)
    dq = sp.symbols(f"w0:{n}", real=True)
    dyn = chain_dynamics(description, q, dq)
    M = sp.lambdify([*q], dyn.M, "numpy")
    g = sp.lambdify([*q], dyn.g, "numpy")
    Cdq = sp.lambdify([*q, *dq], dyn.C * sp.Matrix(dq), "numpy")
    model, data = description.model, description.model.createData()
    rng = np.random.default_rng(21)
    for _ in range(10):
        angles, rates = rng.uniform(-2.5, 2.5, n), rng.uniform(-2, 2, n)
        qp = _pinocchio_q(description, angles)
        Mp = pin.crba(model, data, qp)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        gp = pin.computeGeneralizedGravity(model, data, qp)
        bias = pin.rnea(model, data, qp, rates, np.zeros(n)) - gp
        np.testing.assert_allclose(M(*angles), Mp, rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.ravel(g(*angles)), gp, rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            np.ravel(Cdq(*angles, *rates)), bias, rtol=0, atol=1e-12
        )


def test_coriolis_matrix_makes_mdot_minus_2c_skew(urdfs):
    description = _described(urdfs["spatial"])
    q = sp.symbols("a0:3", real=True)
    dq = sp.symbols("w0:3", real=True)
    dyn = chain_dynamics(description, q, dq)
    Mdot = sum(
        (sp.diff(dyn.M, qi) * wi for qi, wi in zip(q, dq, strict=True)), sp.zeros(3)
    )
    N = sp.lambdify([*q, *dq], Mdot - 2 * dyn.C, "numpy")
    rng = np.random.default_rng(22)
    for _ in range(5):
        value = np.asarray(N(*rng.uniform(-2, 2, 6)), dtype=float)
        np.testing.assert_allclose(value, -value.T, atol=1e-12)


@pytest.mark.parametrize(
    "which", ["planar", "spatial", "prismatic", "continuous", "damped"]
)
def test_forward_dynamics_equal_the_numeric_model(urdfs, which):
    sym = zd.plants.symbolic_from_urdf(urdfs[which])
    num = zd.plants.from_urdf(urdfs[which])
    rhs, _ = _numeric(sym)
    n = num.nv
    rng = np.random.default_rng(23)
    for _ in range(10):
        angles, rates = rng.uniform(-2.5, 2.5, n), rng.uniform(-2, 2, n)
        u = rng.uniform(-10, 10, n)
        expected = num.dynamics(num.state(angles, rates), u)[num.nq :]
        np.testing.assert_allclose(
            rhs(np.concatenate([angles, rates]), u)[n:],
            expected,
            rtol=1e-12,
            atol=1e-12,
        )


def test_planar_symbolic_urdf_is_two_link_arm(urdfs):
    sym = zd.plants.symbolic_from_urdf(urdfs["planar"])
    assert sym.state_names == ["q1", "q2", "dq1", "dq2"]
    assert sym.inputs == ("tau_q1", "tau_q2")
    rhs, h = _numeric(sym)
    ref, href = _numeric(zd.plants.two_link_arm())
    rng = np.random.default_rng(24)
    for _ in range(20):
        x, u = rng.uniform(-3, 3, 4), rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(rhs(x, u), ref(x, u), rtol=0, atol=1e-12)
        np.testing.assert_allclose(h(x), href(x))
    vrd = sym.vector_relative_degree()
    assert vrd.degrees == (2, 2) and vrd.case == 1


def test_frame_position_equals_pinocchio():
    path = zd.plants.example_urdf("ur5")
    sym = zd.plants.symbolic_from_urdf(path, joints=UR5_3, frame="wrist_1_link")
    num = zd.plants.from_urdf(path, joints=UR5_3, frame="wrist_1_link")
    _, h = _numeric(sym)
    rng = np.random.default_rng(25)
    for _ in range(10):
        angles = rng.uniform(-3, 3, 3)
        x = np.concatenate([angles, np.zeros(3)])
        np.testing.assert_allclose(h(x), num.output(num.state(angles)), atol=1e-12)


def test_flexible_planar_urdf_is_flexible_joint_arm(urdfs):
    sym = zd.plants.symbolic_from_urdf(
        urdfs["planar"], stiffness=[100.0, 100.0], motor_inertia=[0.5, 0.5]
    )
    assert sym.state_names == [
        "q1",
        "q2",
        "dq1",
        "dq2",
        "q1_m",
        "q2_m",
        "dq1_m",
        "dq2_m",
    ]
    assert sym.param_values == {"k_q1": 100.0, "k_q2": 100.0, "B_q1": 0.5, "B_q2": 0.5}
    rhs, _ = _numeric(sym)
    ref, _ = _numeric(zd.plants.flexible_joint_arm())
    rng = np.random.default_rng(26)
    for _ in range(20):
        x, u = rng.uniform(-3, 3, 8), rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(rhs(x, u), ref(x, u), rtol=0, atol=1e-11)


def test_flexible_three_joint_chain_against_pinocchio(urdfs):
    k, B = np.array([80.0, 120.0, 60.0]), np.array([0.3, 0.5, 0.2])
    sym = zd.plants.symbolic_from_urdf(urdfs["spatial"], stiffness=k, motor_inertia=B)
    num = zd.plants.from_urdf(urdfs["spatial"])
    rhs, _ = _numeric(sym)
    rng = np.random.default_rng(27)
    for _ in range(5):
        q, dq, th, dth = (rng.uniform(-2, 2, 3) for _ in range(4))
        u = rng.uniform(-10, 10, 3)
        out = rhs(np.concatenate([q, dq, th, dth]), u)
        spring = k * (th - q)
        link = num.dynamics(num.state(q, dq), spring)[3:]
        np.testing.assert_allclose(out[3:6], link, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(out[9:], (u - spring) / B, rtol=1e-13)
        np.testing.assert_allclose(out[6:9], dth)


def test_flexible_two_joint_arm_has_relative_degree_four():
    path = zd.plants.example_urdf("ur5")
    sym = zd.plants.symbolic_from_urdf(
        path,
        joints=["shoulder_lift_joint", "elbow_joint"],
        stiffness=[200.0, 150.0],
        motor_inertia=[0.4, 0.3],
    )
    vrd = sym.vector_relative_degree()
    assert vrd.degrees == (4, 4)
    # decoupling M^-1 K B^-1 at a state, against Pinocchio's M
    num = zd.plants.from_urdf(path, joints=["shoulder_lift_joint", "elbow_joint"])
    values = {p: v for p, v in sym.params.items()}
    A = sp.lambdify(sym.states, vrd.decoupling.xreplace(values), "numpy")
    x = np.array([0.3, -0.8, 0.1, 0.2, 0.25, -0.7, 0.0, 0.1])
    expected = np.linalg.inv(num.mass_matrix(num.state(x[:2]))) @ np.diag(
        [200 / 0.4, 150 / 0.3]
    )
    np.testing.assert_allclose(np.asarray(A(*x), dtype=float), expected, rtol=1e-11)


@pytest.mark.parametrize(
    "options, match",
    [
        ({"stiffness": [1.0, 2.0]}, "both stiffness= and motor_inertia="),
        ({"stiffness": [1.0], "motor_inertia": [1.0, 1.0]}, "one value per kept joint"),
        ({"stiffness": [1.0, -2.0], "motor_inertia": [1.0, 1.0]}, "must be > 0"),
        ({"stiffness": [1.0, 0.0], "motor_inertia": [1.0, 1.0]}, "must be > 0"),
        ({"stiffness": [1.0, np.nan], "motor_inertia": [1.0, 1.0]}, "NaN"),
    ],
)
def test_bad_flexible_parameters(urdfs, options, match):
    with pytest.raises(zd.ArgumentError, match=match):
        zd.plants.symbolic_from_urdf(urdfs["planar"], **options)


def test_bad_flexible_parameter_types(urdfs):
    with pytest.raises(zd.ArgumentTypeError):
        zd.plants.symbolic_from_urdf(
            urdfs["planar"], stiffness="stiff", motor_inertia=[1.0, 1.0]
        )


def test_long_chains_are_refused_with_the_numeric_route_named():
    with pytest.raises(zd.ArgumentError, match=r"at most 4 rigid joints.*from_urdf"):
        zd.plants.symbolic_from_urdf(zd.plants.example_urdf("ur5"))
    with pytest.raises(zd.ArgumentError, match=r"at most 3 flexible.*Pinocchio"):
        zd.plants.symbolic_from_urdf(
            zd.plants.example_urdf("ur5"),
            joints=[*UR5_3, "wrist_1_joint"],
            stiffness=[1.0] * 4,
            motor_inertia=[1.0] * 4,
        )


def test_symbolic_frame_errors(urdfs):
    with pytest.raises(zd.ArgumentError, match="nearest frames"):
        zd.plants.symbolic_from_urdf(urdfs["spatial"], frame="tol")
    with pytest.raises(zd.RelativeDegreeError, match="does not move"):
        zd.plants.symbolic_from_urdf(urdfs["spatial"], frame="base")
