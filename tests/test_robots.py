"""The numeric robot model against independent results.

Pinocchio's other algorithms (M from RNEA columns against CRBA, RNEA against
ABA), finite differences computed here (Jdot v, the linearization), the
sympy model of ``zd.plants.two_link_arm`` and a URDF written with revolute
instead of continuous joints.
"""

from __future__ import annotations

import ast
import pickle
from pathlib import Path

import control as ct
import numpy as np
import pinocchio as pin
import pytest
import sympy as sp
from robot_urdfs import planar_two_link, random_chain, spatial_three_joint, write
from scipy.integrate import solve_ivp

import zdcontrol as zd
from zdcontrol.model.robot import RobotModel

PANDA_ARM = [f"panda_joint{k}" for k in range(1, 8)]


@pytest.fixture(scope="module")
def urdfs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("urdf")
    return {
        "planar": write(folder, "planar", planar_two_link()),
        "planar_z": write(folder, "planar_z", planar_two_link(axis=(0, 0, 1))),
        "spatial": write(folder, "spatial", spatial_three_joint()),
        "spatial_cont": write(
            folder,
            "spatial_cont",
            spatial_three_joint(kinds=("continuous", "revolute", "continuous")),
        ),
        "spatial_damped": write(
            folder, "spatial_damped", spatial_three_joint(damping=(0.5, 1.5, 0.25))
        ),
        "chain5": write(folder, "chain5", random_chain(7, 5)),
    }


@pytest.fixture(scope="module")
def panda():
    return zd.plants.from_urdf(
        zd.plants.example_urdf("panda"), joints=PANDA_ARM, frame="panda_hand_tcp"
    )


@pytest.fixture(scope="module")
def ur5():
    return zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")


def _random_states(model: RobotModel, count: int, seed: int):
    rng = np.random.default_rng(seed)
    low, high = model.position_limits
    low, high = np.maximum(low, -np.pi), np.minimum(high, np.pi)
    return [
        model.state(rng.uniform(low, high), rng.uniform(-1.5, 1.5, model.nv))
        for _ in range(count)
    ]


def _rnea_mass_matrix(model: RobotModel, x) -> np.ndarray:
    """M from n RNEA calls: column j = RNEA(q, 0, e_j) - RNEA(q, 0, 0)."""
    pm, data = model.pin_model, model.pin_model.createData()
    q = x[: model.nq]
    zero = np.zeros(model.nv)
    g = pin.rnea(pm, data, q, zero, zero).copy()
    return np.column_stack(
        [pin.rnea(pm, data, q, zero, e).copy() - g for e in np.eye(model.nv)]
    )


def _two_link_functions(params=None, gravity_axis="horizontal"):
    arm = zd.plants.two_link_arm(params)
    values = arm.param_values
    subs = {p: values[p.name] for p in arm.params}
    q1, q2 = arm.states[:2]
    f = sp.lambdify(arm.states, arm.f.xreplace(subs), "numpy")
    G = sp.lambdify(arm.states, arm.G.xreplace(subs), "numpy")
    # M and g typed from Spong-Hutchinson-Vidyasagar (7.87), uniform rods
    p = {**zd.plants.ARM, **(params or {})}

    def mass(x):
        c2 = np.cos(x[1])
        m11 = (
            p["m1"] * p["lc1"] ** 2
            + p["m2"] * (p["l1"] ** 2 + p["lc2"] ** 2 + 2 * p["l1"] * p["lc2"] * c2)
            + p["I1"]
            + p["I2"]
        )
        m12 = p["m2"] * (p["lc2"] ** 2 + p["l1"] * p["lc2"] * c2) + p["I2"]
        return np.array([[m11, m12], [m12, p["m2"] * p["lc2"] ** 2 + p["I2"]]])

    def gravity(x):
        g = p["g"]
        a = (p["m1"] * p["lc1"] + p["m2"] * p["l1"]) * g * np.cos(x[0])
        b = p["m2"] * p["lc2"] * g * np.cos(x[0] + x[1])
        return np.array([a + b, b])

    def rhs(x, u):
        return np.ravel(f(*x)) + np.asarray(G(*x), dtype=float) @ u

    return rhs, mass, gravity, (q1, q2)


# -- joint space: Pinocchio's algorithms against each other ----------------------


@pytest.mark.parametrize("which", ["spatial", "spatial_cont", "chain5"])
def test_mass_matrix_crba_equals_rnea_columns(urdfs, which):
    model = zd.plants.from_urdf(urdfs[which])
    for x in _random_states(model, 5, seed=1):
        M = model.mass_matrix(x)
        np.testing.assert_allclose(M, _rnea_mass_matrix(model, x), atol=1e-12)
        np.testing.assert_allclose(M, M.T, atol=0)
        terms = model.design_terms(x)
        np.testing.assert_allclose(terms.decoupling @ M, np.eye(model.nv), atol=1e-11)


def test_panda_mass_matrix_and_gravity(panda):
    for x in _random_states(panda, 5, seed=2):
        np.testing.assert_allclose(
            panda.mass_matrix(x), _rnea_mass_matrix(panda, x), atol=1e-11
        )
        zero = np.zeros(panda.nv)
        rnea = pin.rnea(
            panda.pin_model, panda.pin_model.createData(), x[:7], zero, zero
        )
        np.testing.assert_allclose(panda.gravity_torque(x), rnea, atol=1e-12)


@pytest.mark.parametrize("which", ["spatial", "spatial_cont", "spatial_damped"])
def test_joint_drift_solves_rnea_and_computed_torque_inverts_it(urdfs, which):
    model = zd.plants.from_urdf(urdfs[which])
    rng = np.random.default_rng(3)
    for x in _random_states(model, 5, seed=4):
        terms = model.design_terms(x)
        v = x[model.nq :]
        M = _rnea_mass_matrix(model, x)
        data = model.pin_model.createData()
        q = model.state(model.positions(x))[: model.nq]
        bias = pin.rnea(model.pin_model, data, q, v, np.zeros(model.nv))
        expected = np.linalg.solve(M, -(bias + model.damping * v))
        np.testing.assert_allclose(terms.drift, expected, atol=1e-10)
        np.testing.assert_allclose(terms.chain[:, 1], v)
        np.testing.assert_allclose(terms.chain[:, 0], model.positions(x))
        wanted = rng.standard_normal(model.nv)
        u = model.inverse_dynamics(x, wanted)
        np.testing.assert_allclose(
            terms.drift + terms.decoupling @ u, wanted, atol=1e-10
        )
        np.testing.assert_allclose(model.dynamics(x, u)[model.nq :], wanted, atol=1e-10)


def test_damping_is_a_viscous_torque(urdfs):
    damped = zd.plants.from_urdf(urdfs["spatial_damped"])
    plain = zd.plants.from_urdf(urdfs["spatial"])
    np.testing.assert_array_equal(damped.damping, [0.5, 1.5, 0.25])
    np.testing.assert_array_equal(plain.damping, [0.0, 0.0, 0.0])
    override = zd.plants.from_urdf(urdfs["spatial_damped"], damping=[0, 0, 0])
    rng = np.random.default_rng(5)
    for x in _random_states(plain, 4, seed=6):
        u = rng.standard_normal(3)
        v = x[3:]
        np.testing.assert_allclose(
            damped.dynamics(x, u), plain.dynamics(x, u - damped.damping * v), atol=1e-12
        )
        np.testing.assert_allclose(override.dynamics(x, u), plain.dynamics(x, u))


# -- the planar URDF arm is zd.plants.two_link_arm -------------------------------


@pytest.mark.parametrize(
    "which, gravity", [("planar", None), ("planar_z", [0, -9.81, 0])]
)
def test_planar_urdf_equals_two_link_arm(urdfs, which, gravity):
    model = zd.plants.from_urdf(urdfs[which], gravity=gravity)
    rhs, mass, grav, _ = _two_link_functions()
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = rng.uniform(-3, 3, 4)
        u = rng.uniform(-20, 20, 2)
        np.testing.assert_allclose(model.mass_matrix(x), mass(x), rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.gravity_torque(x), grav(x), rtol=0, atol=1e-12)
        np.testing.assert_allclose(model.dynamics(x, u), rhs(x, u), rtol=0, atol=1e-12)


def test_planar_urdf_block_simulates_like_two_link_arm(urdfs):
    model = zd.plants.from_urdf(urdfs["planar"])
    block = model.to_iosys()
    sym = zd.plants.two_link_arm().to_iosys()
    assert block.state_labels == ["q1", "q2", "dq1", "dq2"]
    assert block.input_labels == ["tau_q1", "tau_q2"]
    assert block.output_labels == ["y1", "y2", "q1", "q2", "dq1", "dq2"]
    t = np.linspace(0, 1, 11)
    u = np.vstack([5 * np.sin(3 * t), np.cos(t)])
    x0 = [0.3, -0.5, 0.2, 0.1]
    options = {"rtol": 1e-11, "atol": 1e-12}
    a = ct.input_output_response(block, t, u, x0, solve_ivp_kwargs=options)
    b = ct.input_output_response(sym, t, u, x0, solve_ivp_kwargs=options)
    np.testing.assert_allclose(a.states, b.states, atol=1e-8)
    np.testing.assert_allclose(a.outputs[:2], b.outputs[:2], atol=1e-8)


def test_plant_block_in_interconnect(urdfs):
    """Gravity compensation wired by names holds the arm still."""
    model = zd.plants.from_urdf(urdfs["spatial"])
    plant = model.to_iosys(name="arm")

    def hold(t, x, u, params):
        return model.gravity_torque(np.asarray(u))

    comp = ct.nlsys(
        None,
        hold,
        inputs=list(model.state_names),
        outputs=list(model.inputs),
        name="comp",
    )
    loop = ct.interconnect(
        [plant, comp],
        inplist=[],
        outlist=[f"arm.{s}" for s in (*model.state_names, *model.output_names)],
        connections=[[f"arm.{u}", f"comp.{u}"] for u in model.inputs]
        + [[f"comp.{s}", f"arm.{s}"] for s in model.state_names],
    )
    x0 = model.state([0.2, -0.4, 0.7])
    resp = ct.input_output_response(loop, [0, 0.5, 1.0], 0, x0)
    np.testing.assert_allclose(resp.outputs[:6, -1], x0, atol=1e-7)
    np.testing.assert_allclose(resp.outputs[6:, -1], x0[:3], atol=1e-7)


# -- continuous joints --------------------------------------------------------------


def test_continuous_joints_match_revolute_ones(urdfs):
    cont = zd.plants.from_urdf(urdfs["spatial_cont"])
    rev = zd.plants.from_urdf(urdfs["spatial"])
    assert (cont.nq, cont.nv) == (5, 3)
    assert tuple(cont.state_names) == (
        "base_yaw_cos",
        "base_yaw_sin",
        "shoulder_pitch",
        "elbow_pitch_cos",
        "elbow_pitch_sin",
        "dbase_yaw",
        "dshoulder_pitch",
        "delbow_pitch",
    )
    rng = np.random.default_rng(8)
    for _ in range(5):
        angles, rates = rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 3)
        u = rng.standard_normal(3)
        xc, xr = cont.state(angles, rates), rev.state(angles, rates)
        np.testing.assert_allclose(cont.positions(xc), angles, atol=1e-14)
        np.testing.assert_allclose(
            cont.dynamics(xc, u)[5:], rev.dynamics(xr, u)[3:], atol=1e-12
        )
        tc, tr = cont.design_terms(xc), rev.design_terms(xr)
        np.testing.assert_allclose(tc.decoupling, tr.decoupling, atol=1e-12)
        # d/dt (cos a, sin a) = (-sin a, cos a) da/dt
        dq = cont.dynamics(xc, u)[:5]
        a0, a2 = angles[0], angles[2]
        expected = [
            -np.sin(a0) * rates[0],
            np.cos(a0) * rates[0],
            rates[1],
            -np.sin(a2) * rates[2],
            np.cos(a2) * rates[2],
        ]
        np.testing.assert_allclose(dq, expected, atol=1e-14)


def test_continuous_pairs_are_normalized(urdfs):
    cont = zd.plants.from_urdf(urdfs["spatial_cont"])
    x = cont.state([0.4, 0.3, -1.0], [0.1, 0.2, 0.3])
    scaled = x.copy()
    scaled[[0, 1]] *= 1.5
    scaled[[3, 4]] *= 0.5
    u = np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(
        cont.dynamics(scaled, u)[5:], cont.dynamics(x, u)[5:], atol=1e-13
    )


def test_kinova_dimensions_and_names():
    kinova = zd.plants.from_urdf(zd.plants.example_urdf("kinova"))
    assert (kinova.nq, kinova.nv, kinova.nstates) == (9, 6, 15)
    assert tuple(kinova.state_names[:3]) == (
        "j2s6s200_joint_1_cos",
        "j2s6s200_joint_1_sin",
        "j2s6s200_joint_2",
    )
    lower, upper = kinova.position_limits
    assert lower[0] == -np.inf and upper[0] == np.inf
    np.testing.assert_allclose([lower[1], upper[1]], [0.820304748437, 5.46288055874])
    np.testing.assert_array_equal(kinova.torque_limits, [40, 80, 40, 20, 20, 20])


# -- task space ---------------------------------------------------------------------


def _jacobian_fd(model: RobotModel, x, h=1e-6):
    """Jdot v by central differences of J along v (q moved on its manifold)."""
    pm, data = model.pin_model, model.pin_model.createData()
    q, v = x[: model.nq], x[model.nq :]
    fid = pm.getFrameId(model.frame)
    frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def J(qq):
        return pin.computeFrameJacobian(pm, data, qq, fid, frame)[:3].copy()

    plus, minus = pin.integrate(pm, q, h * v), pin.integrate(pm, q, -h * v)
    return J(q), (J(plus) - J(minus)) / (2 * h) @ v


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_task_drift_against_finite_differences(robot, request):
    model = request.getfixturevalue(robot)
    for x in _random_states(model, 4, seed=9):
        terms = model.design_terms(x)
        J, jdot_v = _jacobian_fd(model, x)
        v = x[model.nq :]
        M = _rnea_mass_matrix(model, x)
        zero = np.zeros(model.nv)
        q = x[: model.nq]
        bias = pin.rnea(model.pin_model, model.pin_model.createData(), q, v, zero)
        qdd0 = np.linalg.solve(M, -(bias + model.damping * v))
        np.testing.assert_allclose(terms.drift, J @ qdd0 + jdot_v, atol=1e-6)
        np.testing.assert_allclose(terms.decoupling, J @ np.linalg.inv(M), atol=1e-10)
        np.testing.assert_allclose(terms.chain[:, 1], J @ v, atol=1e-12)


def test_frame_position_moves_with_its_rate(ur5):
    """d/dt of the output along the flow equals chain[:, 1]."""
    x = ur5.state([0.3, -1.0, 1.2, -0.5, 1.1, 0.2], [0.4, -0.3, 0.2, 0.5, -0.1, 0.3])
    h = 1e-6
    u = np.zeros(6)
    rate = (
        ur5.output(x + h * ur5.dynamics(x, u)) - ur5.output(x - h * ur5.dynamics(x, u))
    ) / (2 * h)
    np.testing.assert_allclose(ur5.design_terms(x).chain[:, 1], rate, atol=1e-8)


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_minimum_norm_torque_plus_projected_damping(robot, request):
    model = request.getfixturevalue(robot)
    rng = np.random.default_rng(10)
    for x in _random_states(model, 4, seed=11):
        wanted = rng.standard_normal(3)
        terms = model.design_terms(x)
        A = terms.decoupling
        u0 = model.inverse_dynamics(x, wanted, redundancy="torque", null_damping=0.0)
        np.testing.assert_allclose(
            u0, np.linalg.pinv(A) @ (wanted - terms.drift), rtol=1e-8, atol=1e-9
        )
        u = model.inverse_dynamics(x, wanted, redundancy="torque", null_damping=2.0)
        np.testing.assert_allclose(terms.drift + A @ u, wanted, atol=1e-9)
        null = np.eye(model.nv) - np.linalg.pinv(A) @ A
        v = x[model.nq :]
        expected = u0 + null @ (-2.0 * model.mass_matrix(x) @ v)
        np.testing.assert_allclose(u, expected, rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_minimum_norm_acceleration_plus_damped_self_motion(robot, request):
    model = request.getfixturevalue(robot)
    rng = np.random.default_rng(14)
    for x in _random_states(model, 4, seed=15):
        wanted = rng.standard_normal(3)
        terms = model.design_terms(x)
        J, jdot_v = _jacobian_fd(model, x)
        v = x[model.nq :]
        Jp = np.linalg.pinv(J)
        for k in (0.0, 1.5):
            u = model.inverse_dynamics(x, wanted, null_damping=k)
            np.testing.assert_allclose(
                terms.drift + terms.decoupling @ u, wanted, atol=1e-9
            )
            qdd = model.dynamics(x, u)[model.nq :]
            expected = Jp @ (wanted - jdot_v) - (np.eye(model.nv) - Jp @ J) @ (k * v)
            np.testing.assert_allclose(qdd, expected, atol=1e-5)


def _self_motion(panda, redundancy, k, horizon):
    """Hold the hand still from a pure self-motion; return |v| at the end."""
    x = panda.state([0.1, -0.4, 0.2, -2.0, 0.1, 1.8, 0.3])
    J = panda.design_terms(x).decoupling @ panda.mass_matrix(x)
    v = np.array([0.3, -0.2, 0.4, 0.1, -0.3, 0.2, 0.5])
    v = v - np.linalg.pinv(J) @ (J @ v)
    x0 = np.concatenate([x[:7], v])
    y0 = panda.output(x0)

    def rhs(t, x):
        terms = panda.design_terms(x)
        wanted = -25 * (terms.chain[:, 0] - y0) - 10 * terms.chain[:, 1]
        u = panda.inverse_dynamics(x, wanted, redundancy=redundancy, null_damping=k)
        return panda.dynamics(x, u)

    sol = solve_ivp(rhs, (0, horizon), x0, rtol=1e-6, atol=1e-8)
    assert sol.status == 0
    end = sol.y[:, -1]
    return (
        np.linalg.norm(v),
        np.linalg.norm(end[7:]),
        np.abs(panda.output(end) - y0).max(),
    )


def test_self_motion_is_damped_at_the_rate_k(panda):
    for k, low, high in ((0.0, 0.9, 1.1), (1.0, 0.02, 0.1)):
        start, end, drift = _self_motion(panda, "acceleration", k, 3.0)
        assert low * start < end < high * start, (k, start, end)
        assert drift < 1e-7


def test_minimum_norm_torque_makes_the_self_motion_unstable(panda):
    for k in (0.0, 1.0):
        start, end, drift = _self_motion(panda, "torque", k, 0.25)
        assert end > 30 > 40 * start
        assert drift < 1e-4


def test_conditioning_at_ur5_elbow_and_shoulder_singularities():
    arm = zd.plants.from_urdf(
        zd.plants.example_urdf("ur5"),
        joints=["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"],
        frame="wrist_1_link",
    )
    regular = arm.conditioning(arm.state([0.0, -1.0, 1.2]))
    assert regular.rank == 3 and np.isfinite(regular.condition_number)
    assert "numeric, at this state only" in regular.statement
    stretched = arm.conditioning(arm.state([0.0, -1.0, 0.0]))
    assert stretched.rank == 2 and stretched.condition_number == np.inf
    assert stretched.singular_values[-1] < 1e-15
    with pytest.raises(zd.SingularityError) as info:
        arm.inverse_dynamics(arm.state([0.0, -1.0, 0.0]), [0.0, 0.0, 1.0])
    assert "kinematic singularity" in str(info.value)
    near = arm.conditioning(arm.state([0.0, -1.0, 1e-4]))
    assert near.rank == 3 and near.condition_number > 1e3
    joint = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
    full = joint.conditioning(joint.state([0.0, -1.0, 0.0, 0, 0, 0]))
    assert full.rank == 6


# -- linearization ------------------------------------------------------------------


def _central(fn, x0, h=1e-6):
    """Central differences of ``fn`` at ``x0``, one column per entry of ``x0``."""
    return np.column_stack(
        [(fn(x0 + h * e) - fn(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)]
    )


@pytest.mark.parametrize("which", ["spatial", "spatial_damped"])
def test_linearization_against_finite_differences(urdfs, which):
    model = zd.plants.from_urdf(urdfs[which], frame="tool")
    x0 = model.state([0.3, -0.6, 0.9], [0.2, -0.1, 0.3])
    u0 = np.array([1.0, 5.0, -2.0])
    A, B, C = model.jacobians(x0, u0)
    Afd = _central(lambda x: model.dynamics(x, u0), x0)
    Bfd = _central(lambda u: model.dynamics(x0, u), u0)
    Cfd = _central(model.output, x0)
    np.testing.assert_allclose(A, Afd, atol=1e-6)
    np.testing.assert_allclose(B, Bfd, atol=1e-7)
    np.testing.assert_allclose(C, Cfd, atol=1e-8)


def test_linearize_is_named_state_space_at_gravity_equilibrium(urdfs):
    model = zd.plants.from_urdf(urdfs["spatial_cont"])
    x0 = model.state([0.3, -0.6, 0.9])
    sys = model.linearize(x0)
    assert isinstance(sys, ct.StateSpace)
    assert sys.state_labels == [
        "base_yaw",
        "shoulder_pitch",
        "elbow_pitch",
        "dbase_yaw",
        "dshoulder_pitch",
        "delbow_pitch",
    ]
    assert sys.output_labels == ["y1", "y2", "y3"]
    # the default input holds the arm: x0 is an equilibrium
    np.testing.assert_allclose(
        model.dynamics(x0, model.gravity_torque(x0)), 0, atol=1e-12
    )
    rev = zd.plants.from_urdf(urdfs["spatial"])
    A, B, _ = rev.jacobians(rev.state([0.3, -0.6, 0.9]))
    np.testing.assert_allclose(sys.A, A, atol=1e-12)
    np.testing.assert_allclose(sys.B, B, atol=1e-12)


# -- locking joints -----------------------------------------------------------------


def test_locked_joints_give_the_sub_block_of_the_full_model():
    path = zd.plants.example_urdf("ur5")
    full = zd.plants.from_urdf(path)
    kept = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]
    held = {"wrist_1_joint": -1.2, "wrist_2_joint": 0.4, "wrist_3_joint": 0.0}
    reduced = zd.plants.from_urdf(path, joints=kept, lock_positions=held)
    assert reduced.joints == tuple(kept)
    assert reduced.description.locked == held
    for x in _random_states(reduced, 3, seed=12):
        angles = np.concatenate([reduced.positions(x), list(held.values())])
        xf = full.state(angles)
        np.testing.assert_allclose(
            reduced.mass_matrix(x), full.mass_matrix(xf)[:3, :3], atol=1e-12
        )
        np.testing.assert_allclose(
            reduced.gravity_torque(x), full.gravity_torque(xf)[:3], atol=1e-12
        )


def test_panda_locks_into_its_limits(panda):
    assert panda.joints == tuple(PANDA_ARM)
    assert panda.description.locked == {
        "panda_finger_joint1": 0.0,
        "panda_finger_joint2": 0.0,
    }
    lower, upper = panda.position_limits
    np.testing.assert_allclose(lower[3], -3.0718)
    np.testing.assert_allclose(upper[5], 3.7525)
    np.testing.assert_allclose(panda.velocity_limits, [2.175] * 4 + [2.61] * 3)
    reduced = zd.plants.from_urdf(
        zd.plants.example_urdf("panda"), joints=PANDA_ARM[:3] + PANDA_ARM[4:]
    )
    assert reduced.description.locked["panda_joint4"] == -0.0698


# -- names, pickling ----------------------------------------------------------------


def test_names_from_odd_joint_names(tmp_path):
    from robot_urdfs import joint, link, robot

    text = robot(
        "odd robot",
        link("base"),
        link("a", 1.0, (0.2, 0, 0), (0.01, 0, 0, 0.01, 0, 0.01)),
        link("b", 1.0, (0.2, 0, 0), (0.01, 0, 0, 0.01, 0, 0.01)),
        joint("2nd-joint", "revolute", "base", "a", axis=(0, 1, 0)),
        joint("lambda", "revolute", "a", "b", xyz=(0.4, 0, 0), axis=(0, 1, 0)),
    )
    model = zd.plants.from_urdf(write(tmp_path, "odd", text))
    assert tuple(model.state_names) == (
        "j2nd_joint",
        "jlambda",
        "dj2nd_joint",
        "djlambda",
    )
    assert model.inputs == ("tau_j2nd_joint", "tau_jlambda")
    assert model.name == "odd robot"
    clash = robot(
        "clash",
        link("base"),
        link("a", 1.0, (0.2, 0, 0), (0.01, 0, 0, 0.01, 0, 0.01)),
        link("b", 1.0, (0.2, 0, 0), (0.01, 0, 0, 0.01, 0, 0.01)),
        joint("y", "revolute", "base", "a", axis=(0, 1, 0)),
        joint("dy", "revolute", "a", "b", xyz=(0.4, 0, 0), axis=(0, 1, 0)),
    )
    numbered = zd.plants.from_urdf(write(tmp_path, "clash", clash))
    assert tuple(numbered.state_names) == ("q1", "q2", "dq1", "dq2")
    assert numbered.inputs == ("tau1", "tau2")


def test_pickle_rebuilds_the_same_numbers(panda):
    copy = pickle.loads(pickle.dumps(panda))
    assert repr(copy) == repr(panda)
    for x in _random_states(panda, 3, seed=13):
        a, b = panda.design_terms(x), copy.design_terms(x)
        np.testing.assert_array_equal(a.drift, b.drift)
        np.testing.assert_array_equal(a.decoupling, b.decoupling)
        u = np.linspace(-1, 1, 7)
        np.testing.assert_array_equal(panda.dynamics(x, u), copy.dynamics(x, u))


def test_numbers_do_not_depend_on_the_kinematics_cache(ur5):
    """The per-state cache of the frame kinematics gives the numbers of a cold call."""
    states = _random_states(ur5, 6, seed=16)  # more than the cache keeps
    cold = []
    for x in states:
        fresh = pickle.loads(pickle.dumps(ur5))  # its own, empty cache
        cold.append((fresh.design_terms(x), fresh.inverse_dynamics(x, [1.0, 0, 0])))
    for _ in range(2):  # hits, misses, interleaved
        for x, (terms, u) in zip(states, cold, strict=True):
            again = ur5.design_terms(x)
            np.testing.assert_array_equal(again.drift, terms.drift)
            np.testing.assert_array_equal(again.decoupling, terms.decoupling)
            np.testing.assert_array_equal(again.chain, terms.chain)
            np.testing.assert_array_equal(ur5.inverse_dynamics(x, [1.0, 0, 0]), u)
    x = states[0].copy()
    first = ur5.output(x)
    x[0] += 0.1  # the same array, changed in place: not a cache hit
    assert not np.array_equal(ur5.output(x), first)


def test_the_kinematics_cache_keeps_the_last_states(ur5):
    """A loop evaluation sees a few states; each one's kinematics is one pass.

    A hit returns the record made by the pass (the same object), a miss
    makes a new one.
    """
    from zdcontrol.model.robot_dynamics import KINEMATICS_CACHE

    model = pickle.loads(pickle.dumps(ur5))
    states = _random_states(model, KINEMATICS_CACHE + 1, seed=18)
    first = [model._kinematics(x) for x in states[:KINEMATICS_CACHE]]
    for x, made in zip(states[:KINEMATICS_CACHE], first, strict=True):
        model.design_terms(x)
        assert model._kinematics(x) is made  # every one kept
    model.output(states[-1])  # one more evicts the first in
    assert model._kinematics(states[1]) is first[1]
    again = model._kinematics(states[0])
    assert again is not first[0]  # a miss, which evicts the second
    np.testing.assert_array_equal(again.jacobian, first[0].jacobian)
    assert model._kinematics(states[1]) is not first[1]
    kept = model.output(states[2])
    kept[:] = 0.0  # the caller's copy, not the cached array
    np.testing.assert_array_equal(model.output(states[2]), ur5.output(states[2]))


def test_threads_give_the_serial_numbers(panda):
    from concurrent.futures import ThreadPoolExecutor

    states = _random_states(panda, 40, seed=17)

    def evaluate(x):
        return panda.inverse_dynamics(x, [0.2, -0.1, 0.3]), panda.design_terms(x).drift

    serial = [evaluate(x) for x in states]
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(evaluate, states))
    for (u, d), (ut, dt) in zip(serial, threaded, strict=True):
        np.testing.assert_array_equal(u, ut)
        np.testing.assert_array_equal(d, dt)


def test_gravity_option_changes_the_gravity_torque(urdfs):
    up = zd.plants.from_urdf(urdfs["spatial"], gravity=[0, 0, 9.81])
    down = zd.plants.from_urdf(urdfs["spatial"])
    zero = zd.plants.from_urdf(urdfs["spatial"], gravity=[0, 0, 0])
    x = down.state([0.2, -0.3, 0.8])
    np.testing.assert_allclose(
        up.gravity_torque(x), -down.gravity_torque(x), atol=1e-12
    )
    np.testing.assert_allclose(zero.gravity_torque(x), 0, atol=1e-15)


class _ModuleLevelImports(ast.NodeVisitor):
    """The modules imported when a file is imported (function bodies skipped)."""

    def __init__(self):
        self.found: list[tuple[str, int]] = []

    def visit_FunctionDef(self, node):
        return None

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_Import(self, node):
        self.found += [(alias.name, node.lineno) for alias in node.names]

    def visit_ImportFrom(self, node):
        self.found.append((node.module or "", node.lineno))


def test_pinocchio_is_imported_inside_functions_only():
    """``import zdcontrol`` must not need Pinocchio: no module-level import of it."""
    package = Path(zd.__file__).parent
    eager = []
    for path in package.rglob("*.py"):
        visitor = _ModuleLevelImports()
        visitor.visit(ast.parse(path.read_text()))
        eager += [
            f"{path.name}:{line}"
            for name, line in visitor.found
            if name.split(".")[0] == "pinocchio"
        ]
    assert eager == []
    lazy = _ModuleLevelImports()
    lazy.visit(ast.parse("def f():\n    import pinocchio\nimport numpy\n"))
    assert lazy.found == [("numpy", 3)]
