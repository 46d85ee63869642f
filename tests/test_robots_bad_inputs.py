"""Bad input to the URDF models: each refusal is a typed ZDControlError that
names the problem and the fix."""

from __future__ import annotations

import builtins
import importlib.metadata
import warnings

import numpy as np
import pytest
from robot_urdfs import joint, link, robot, spatial_three_joint, write

import zdcontrol as zd

ROD = (0.01, 0.0, 0.0, 0.01, 0.0, 0.01)
BOTH = (zd.plants.from_urdf, zd.plants.symbolic_from_urdf)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("bad_urdf")


@pytest.fixture(scope="module")
def spatial(folder):
    return write(folder, "spatial", spatial_three_joint())


@pytest.fixture(scope="module")
def spatial_model(spatial):
    return zd.plants.from_urdf(spatial, frame="tool")


def _arm(*joints_and_links):
    return robot("bad", link("base"), *joints_and_links)


# -- the file -------------------------------------------------------------------


@pytest.mark.parametrize("build", BOTH)
def test_missing_file(build, tmp_path):
    with pytest.raises(zd.ArgumentError, match=r"does not exist.*example_urdf"):
        build(tmp_path / "nothing.urdf")
    with pytest.raises(zd.ArgumentError, match="is not a file"):
        build(tmp_path)
    with pytest.raises(zd.ArgumentTypeError, match=r"str or a pathlib\.Path"):
        build(42)


@pytest.mark.parametrize(
    "text, match",
    [
        ("<robot name='x'><link name='a'></robot>", "not well-formed XML.*line 1"),
        ("<sdf><model/></sdf>", "root element <sdf>, not <robot>"),
        (
            _arm(
                link("arm", 1.0, (0.2, 0, 0), ROD),
                joint("j", "revolute", "base", "arm", limit=None),
            ),
            "does not specify limits",
        ),
        (_arm(joint("j", "revolute", "base", "ghost")), "not a valid robot"),
    ],
)
@pytest.mark.parametrize("build", BOTH)
def test_malformed_urdf(build, folder, text, match):
    path = write(folder, "malformed", text)
    with pytest.raises(zd.ModelError, match=match):
        build(path)


def test_binary_file(folder):
    path = folder / "binary.urdf"
    path.write_bytes(b"\xff\xfe\x00robot")
    with pytest.raises(zd.ModelError, match="not UTF-8"):
        zd.plants.from_urdf(path)


# -- what the chain may hold ----------------------------------------------------


@pytest.mark.parametrize("build", BOTH)
def test_floating_joint_is_refused(build, folder):
    text = _arm(
        link("body", 2.0, (0, 0, 0), ROD),
        link("arm", 1.0, (0.2, 0, 0), ROD),
        joint("free", "floating", "base", "body"),
        joint("hinge", "revolute", "body", "arm", axis=(0, 1, 0)),
    )
    path = write(folder, "floating", text)
    with pytest.raises(zd.ModelError, match=r"floating joint.*floating-base robot"):
        build(path)
    model = zd.plants.from_urdf(path, joints=["hinge"])  # locked: bolted to the world
    assert model.joints == ("hinge",)


@pytest.mark.parametrize(
    "name",
    ["talos_data/robots/talos_reduced.urdf", "solo_description/robots/solo12.urdf"],
)
def test_humanoid_and_quadruped_are_refused(name):
    with pytest.raises(zd.ModelError, match=r"humanoid or a quadruped.*joints="):
        zd.plants.from_urdf(zd.plants.example_urdf(name))


def test_branching_tree_names_the_branches_and_a_chain(folder):
    text = _arm(
        link("a", 1.0, (0.2, 0, 0), ROD),
        link("b", 1.0, (0.2, 0, 0), ROD),
        link("c", 1.0, (0.2, 0, 0), ROD),
        joint("root", "revolute", "base", "a", axis=(0, 0, 1)),
        joint("left", "revolute", "a", "b", xyz=(0.4, 0, 0), axis=(0, 1, 0)),
        joint("right", "revolute", "a", "c", xyz=(0.4, 0, 0), axis=(0, 1, 0)),
    )
    path = write(folder, "tree", text)
    with pytest.raises(zd.ModelError, match=r"after joint 'root'.*\['left', 'right'\]"):
        zd.plants.from_urdf(path)
    assert zd.plants.from_urdf(path, joints=["root", "left"]).joints == ("root", "left")


@pytest.mark.parametrize("build", BOTH)
def test_mimic_joint_is_refused_with_the_joints_to_keep(build):
    path = zd.plants.example_urdf("panda")
    with pytest.raises(
        zd.ModelError, match="mimics joint 'panda_finger_joint1'"
    ) as info:
        build(path)
    assert "joints=['panda_joint1'" in str(info.value)


def _transmission(joint_name: str) -> str:
    return (
        f'<transmission name="{joint_name}_trans"><joint name="{joint_name}"/>'
        f'<actuator name="{joint_name}_motor"/></transmission>'
    )


@pytest.mark.parametrize("build", BOTH)
def test_passive_joint_is_refused(build, folder):
    text = _arm(
        link("a", 1.0, (0.2, 0, 0), ROD),
        link("b", 1.0, (0.2, 0, 0), ROD),
        joint("motor", "revolute", "base", "a", axis=(0, 1, 0)),
        joint("free", "revolute", "a", "b", xyz=(0.4, 0, 0), axis=(0, 1, 0)),
        _transmission("motor"),
    )
    path = write(folder, "passive", text)
    with pytest.raises(
        zd.ModelError, match=r"'free'.*no <transmission>.*passive.*joints=\['motor'\]"
    ):
        build(path)
    assert zd.plants.from_urdf(path, joints=["motor"]).joints == ("motor",)


def test_zero_limits_read_as_no_limit(folder):
    text = _arm(
        link("a", 1.0, (0.2, 0, 0), ROD),
        joint(
            "hinge", "revolute", "base", "a", axis=(0, 1, 0), limit=(-1, 1, 0.0, 0.0)
        ),
    )
    model = zd.plants.from_urdf(write(folder, "zero_limits", text))
    np.testing.assert_array_equal(model.torque_limits, [np.inf])
    np.testing.assert_array_equal(model.velocity_limits, [np.inf])
    np.testing.assert_array_equal(model.position_limits, ([-1.0], [1.0]))
    pendulum = zd.plants.from_urdf(zd.plants.example_urdf("double_pendulum"))
    np.testing.assert_array_equal(pendulum.torque_limits, [np.inf, np.inf])


def test_coulomb_friction_warns_once_and_is_left_out():
    path = zd.plants.example_urdf("z1")
    with pytest.raises(zd.ModelError, match=r"'jointGripper' .*no <transmission>"):
        zd.plants.from_urdf(path)
    arm = [f"joint{k}" for k in range(1, 7)]
    with pytest.warns(zd.ModelWarning, match="Coulomb friction") as caught:
        model = zd.plants.from_urdf(path, joints=arm)
    assert caught[0].filename == __file__
    np.testing.assert_array_equal(model.damping, [1, 2, 1, 1, 1, 1])
    import pickle

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pickle.loads(pickle.dumps(model))  # rebuilding does not warn again


# -- joints, locks, gravity, damping ---------------------------------------------


def test_bad_joint_selection(spatial):
    with pytest.raises(
        zd.ArgumentError, match=r"no movable joint 'elbow'.*elbow_pitch"
    ):
        zd.plants.from_urdf(spatial, joints=["elbow"])
    with pytest.raises(zd.ArgumentError, match="no movable joint 'tool_joint'"):
        zd.plants.from_urdf(spatial, joints=["tool_joint"])  # a fixed joint
    with pytest.raises(zd.ArgumentError, match="joints is empty"):
        zd.plants.from_urdf(spatial, joints=[])
    with pytest.raises(zd.ArgumentError, match="more than once"):
        zd.plants.from_urdf(spatial, joints=["base_yaw", "base_yaw"])
    with pytest.raises(zd.ArgumentTypeError, match="list of joint names"):
        zd.plants.from_urdf(spatial, joints="base_yaw")
    with pytest.raises(zd.ArgumentTypeError, match="joint names"):
        zd.plants.from_urdf(spatial, joints=[1, 2])


def test_bad_lock_positions(spatial):
    keep = ["base_yaw", "shoulder_pitch"]
    with pytest.raises(zd.ArgumentError, match=r"unknown name 'base_yaw'.*elbow_pitch"):
        zd.plants.from_urdf(spatial, joints=keep, lock_positions={"base_yaw": 0.1})
    with pytest.raises(zd.ArgumentError, match="finite"):
        zd.plants.from_urdf(
            spatial, joints=keep, lock_positions={"elbow_pitch": float("nan")}
        )
    with pytest.raises(zd.ArgumentTypeError, match="real number"):
        zd.plants.from_urdf(spatial, joints=keep, lock_positions={"elbow_pitch": True})
    with pytest.raises(zd.ArgumentTypeError, match="dict"):
        zd.plants.from_urdf(spatial, joints=keep, lock_positions=[0.1])


@pytest.mark.parametrize(
    "gravity, error",
    [
        ([0, -9.81], zd.ArgumentError),
        ([0, 0, np.inf], zd.ArgumentError),
        ([0, 0, 1j], zd.ArgumentTypeError),
        ("down", zd.ArgumentTypeError),
    ],
)
def test_bad_gravity(spatial, gravity, error):
    with pytest.raises(error, match="gravity"):
        zd.plants.from_urdf(spatial, gravity=gravity)


def test_bad_damping(spatial):
    with pytest.raises(
        zd.ArgumentError, match="one viscous coefficient per kept joint"
    ):
        zd.plants.from_urdf(spatial, damping=[0.1, 0.2])
    with pytest.raises(zd.ArgumentError, match=">= 0"):
        zd.plants.from_urdf(spatial, damping=[0.1, -0.2, 0.0])


def test_bad_name(spatial):
    with pytest.raises(zd.ArgumentTypeError, match="name must be a str"):
        zd.plants.from_urdf(spatial, name=3)


# -- frames ---------------------------------------------------------------------


@pytest.mark.parametrize("build", BOTH)
def test_unknown_frame_lists_the_near_ones(build):
    path = zd.plants.example_urdf("ur5")
    with pytest.raises(zd.ArgumentError, match=r"no frame 'tool1'.*\['tool0'"):
        build(path, frame="tool1", joints=["shoulder_pan_joint", "elbow_joint"])


def test_frame_type(spatial):
    with pytest.raises(zd.ArgumentTypeError, match="frame must be a frame name"):
        zd.plants.from_urdf(spatial, frame=3)


@pytest.mark.parametrize("build", BOTH)
@pytest.mark.parametrize(
    "frame, joints",
    [
        ("base_link", None),
        ("world", None),
        ("shoulder_link", ["shoulder_pan_joint"]),  # on the axis of its only joint
    ],
)
def test_frame_that_does_not_move(build, frame, joints):
    path = zd.plants.example_urdf("ur5")
    if build is zd.plants.symbolic_from_urdf and joints is None:
        joints = ["shoulder_pan_joint", "shoulder_lift_joint"]
    with pytest.raises(zd.RelativeDegreeError, match="does not move with the joints"):
        build(path, frame=frame, joints=joints)


# -- missing packages -----------------------------------------------------------


def test_missing_pinocchio_names_the_robots_extra(spatial, monkeypatch):
    real_import = builtins.__import__

    def no_pinocchio(name, *args, **kwargs):
        if name == "pinocchio" or name.startswith("pinocchio."):
            raise ImportError("No module named 'pinocchio'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pinocchio)
    for build in BOTH:
        with pytest.raises(zd.MissingDependencyError, match=r"zdcontrol\[robots\]"):
            build(spatial)


def test_missing_example_robot_data_names_the_robots_extra(monkeypatch):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    with pytest.raises(zd.MissingDependencyError, match=r"zdcontrol\[robots\]"):
        zd.plants.example_urdf("ur5")


def test_example_urdf_names():
    with pytest.raises(zd.ArgumentError, match=r"unknown example robot 'ur6'.*'ur5'"):
        zd.plants.example_urdf("ur6")
    with pytest.raises(zd.ArgumentError, match="not a file under"):
        zd.plants.example_urdf("../../../../etc/passwd")
    with pytest.raises(zd.ArgumentTypeError):
        zd.plants.example_urdf(5)


# -- the model's methods ----------------------------------------------------------


@pytest.mark.parametrize(
    "method", ["dynamics", "output", "design_terms", "conditioning", "mass_matrix"]
)
def test_bad_states(spatial_model, method):
    call = getattr(spatial_model, method)
    extra = (np.zeros(3),) if method == "dynamics" else ()
    with pytest.raises(zd.ArgumentError, match="needs 6 entries"):
        call(np.zeros(5), *extra)
    with pytest.raises(zd.ArgumentError, match="NaN or infinite"):
        call([0, 0, np.nan, 0, 0, 0], *extra)
    with pytest.raises(zd.ArgumentTypeError):
        call(["a"] * 6, *extra)
    with pytest.raises(zd.ArgumentTypeError):
        call(np.zeros(6) + 0j, *extra)
    with pytest.raises(zd.ArgumentTypeError, match="real numbers"):
        call([True, False, True, False, True, False], *extra)


def test_continuous_pair_at_the_origin(folder):
    text = spatial_three_joint(kinds=("continuous", "revolute", "revolute"))
    model = zd.plants.from_urdf(write(folder, "cont", text))
    with pytest.raises(zd.ArgumentError, match=r"\(cos, sin\) = \(0, 0\).*'base_yaw'"):
        model.dynamics(np.zeros(7), np.zeros(3))


def test_bad_inverse_dynamics_arguments(spatial_model):
    x = spatial_model.state([0.1, -0.5, 0.8])
    with pytest.raises(zd.ArgumentError, match="acceleration needs 3 entries"):
        spatial_model.inverse_dynamics(x, [1.0, 2.0])
    with pytest.raises(zd.ArgumentError, match="null_damping must be >= 0"):
        spatial_model.inverse_dynamics(x, [0, 0, 0], null_damping=-1.0)
    with pytest.raises(zd.ArgumentError, match="unknown redundancy 'torques'"):
        spatial_model.inverse_dynamics(x, [0, 0, 0], redundancy="torques")
    with pytest.raises(TypeError):
        spatial_model.inverse_dynamics(x, [0, 0, 0], damping=1.0)
    with pytest.raises(zd.ArgumentError, match="u needs 3 entries"):
        spatial_model.dynamics(x, [1.0])
    with pytest.raises(zd.ArgumentTypeError, match="u must be real numbers, not booleans"):
        spatial_model.dynamics(x, [True, True, False])
    with pytest.raises(zd.ArgumentError, match="positions needs 3 entries"):
        spatial_model.state([0.1])


def test_singular_inverse_dynamics_is_a_singularity_error():
    arm = zd.plants.from_urdf(
        zd.plants.example_urdf("ur5"),
        joints=["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"],
        frame="wrist_1_link",
    )
    x = arm.state([0.0, -1.0, 0.0])
    for how in ("acceleration", "torque"):
        with pytest.raises(zd.SingularityError, match="kinematic singularity") as info:
            arm.inverse_dynamics(x, [0.0, 0.0, 1.0], redundancy=how)
        np.testing.assert_array_equal(info.value.x, x)
        assert isinstance(info.value, ArithmeticError)
