"""zd.animate: the frames' geometry against hand computations, the writers,
bad input."""

import control as ct
import numpy as np
import pytest
from matplotlib import animation

import zdcontrol as zd


class Recorder(animation.AbstractMovieWriter):
    """A writer that keeps, per frame, the arm's and the ghost's points."""

    def __init__(self):
        super().__init__(fps=10)
        self.arm, self.ghost, self.titles = [], [], []

    def setup(self, fig, outfile, dpi=None):
        super().setup(fig, outfile, dpi=dpi)

    def grab_frame(self, **savefig_kwargs):
        lines = {line.get_label(): line for line in self.fig.axes[0].lines}
        self.arm.append(lines["arm"].get_xydata().copy())
        if "reference" in lines:
            self.ghost.append(lines["reference"].get_xydata().copy())
        self.titles.append(self.fig.texts[0].get_text() if self.fig.texts else "")

    def finish(self):
        pass


def record(anim):
    writer = Recorder()
    anim.save("unused.none", writer=writer)
    return writer


def response(labels, rows, time):
    return ct.TimeResponseData(
        time, np.vstack(rows), output_labels=labels, issiso=False
    )


T = np.linspace(0.0, 1.0, 6)


def test_flexible_joint_link_tip_from_the_angles():
    plant = zd.plants.flexible_joint()
    x1, x3 = 0.3 * np.sin(3 * T), 0.1 * np.cos(2 * T)
    yd = 0.2 * T
    resp = response(["x1", "x3", "yd", "e", "u"], [x1, x3, yd, x1, 0 * T], T)
    rec = record(zd.animate(resp, plant, frames=6))
    length = 2 * zd.plants.TABLE1["h"]  # a link of length 2h: centre of mass at h
    for k, (arm, ghost) in enumerate(zip(rec.arm, rec.ghost, strict=True)):
        theta = x1[k] + x3[k]  # from the downward vertical (g < 0)
        assert np.allclose(arm[0], [0.0, 0.0])
        assert np.allclose(arm[1], [length * np.sin(theta), -length * np.cos(theta)])
        assert np.allclose(ghost[1], [length * np.sin(yd[k]), -length * np.cos(yd[k])])
    assert len(rec.arm) == 6
    assert rec.titles[2] == "$t$ = 0.40 s"


def test_two_link_arm_joints_from_the_angles():
    arm_plant = zd.plants.two_link_arm(params={"l1": 1.0, "l2": 0.7})
    q1, q2 = 0.5 + T, -0.4 * T
    resp = response(["q1", "q2", "yd1", "yd2"], [q1, q2, 0 * T, 0 * T + 0.5], T)
    rec = record(zd.animate(resp, arm_plant, frames=6, traces=()))
    for k, pts in enumerate(rec.arm):
        elbow = [np.cos(q1[k]), np.sin(q1[k])]
        tip = np.add(
            elbow, 0.7 * np.array([np.cos(q1[k] + q2[k]), np.sin(q1[k] + q2[k])])
        )
        assert np.allclose(pts, [[0, 0], elbow, tip])
        assert np.allclose(rec.ghost[k][2], [1 + 0.7 * np.cos(0.5), 0.7 * np.sin(0.5)])


def test_pendubot_angles_from_the_upward_vertical():
    q1, q2 = 0.2 * T, 0.1 + 0 * T
    resp = response(["q1", "q2", "yd"], [q1, q2, 0 * T], T)
    rec = record(zd.animate(resp, zd.plants.pendubot(), frames=6, traces=()))
    k = 5
    tip = [
        -np.sin(q1[k]) - np.sin(q1[k] + q2[k]),
        np.cos(q1[k]) + np.cos(q1[k] + q2[k]),
    ]
    assert np.allclose(rec.arm[k][2], tip)
    assert np.allclose(rec.ghost[k][1], [0.0, 1.0])  # only the held first link


def test_the_nonlinear_output_has_no_ghost_and_a_stop_note():
    plant = zd.plants.flexible_joint(output="nonlinear")
    with pytest.warns(zd.DBZWarning):
        ctrl = zd.zd_controller(plant, [5, 5])
    loop = zd.closed_loop(plant, ctrl, zd.reference("sin(0.1*pi*t)*cos(0.2*pi*t)", 2))
    resp = zd.simulate(
        loop,
        np.linspace(0, 4, 81),
        initial_state={"x1": 0.5},
        on_failure="return",
    )
    assert resp.outcome.status == "singular"
    rec = record(zd.animate(resp, plant, frames=8))
    assert rec.ghost == []  # y2 = x1^2 + x3^2 does not fix the link's angle
    assert "singular at t = 2.5" in rec.titles[-1]


def test_a_plant_that_says_how_it_draws():
    x = zd.Linkage(["2*th"], [0.5], zero="up", reference=["yd"])
    resp = response(["th", "yd"], [0.25 * np.pi + 0 * T, 0 * T], T)
    rec = record(zd.animate(resp, linkage=x, traces=(), frames=2))
    assert np.allclose(rec.arm[0][1], [-0.5, 0.0])  # 90 degrees from up: left
    assert np.allclose(rec.ghost[0][1], [0.0, 0.5])


def test_the_gif_writer(tmp_path):
    resp = response(["q1"], [T], T)
    path = tmp_path / "arm.gif"
    zd.save_animation(zd.animate(resp, linkage=zd.Linkage(["q1"], [1.0])), path)
    assert path.read_bytes()[:6] in (b"GIF87a", b"GIF89a")


@pytest.mark.filterwarnings("ignore:Animation was deleted")
def test_the_writer_never_writes_through_a_link(tmp_path):
    # the safe writer of zdcontrol.base.files (tests/test_files.py): a link
    # planted under the name is refused, and with overwrite replaced itself
    victim = tmp_path / "victim.txt"
    victim.write_text("the user's")
    (tmp_path / "out").mkdir()
    path = tmp_path / "out" / "arm.gif"
    path.symlink_to(victim)
    anim = zd.animate(response(["q1"], [T], T), linkage=zd.Linkage(["q1"], [1.0]))
    with pytest.raises(zd.OutputExistsError, match=r"symbolic link.*overwrite=True"):
        zd.save_animation(anim, path)
    zd.save_animation(anim, path, overwrite=True)
    assert not path.is_symlink() and path.read_bytes()[:3] == b"GIF"
    assert victim.read_text() == "the user's"


def test_mp4_without_ffmpeg_names_the_fix(tmp_path, monkeypatch):
    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    anim = zd.animate(response(["q1"], [T], T), linkage=zd.Linkage(["q1"], [1.0]))
    with pytest.raises(zd.MissingDependencyError, match=r"ffmpeg.*\.gif"):
        zd.save_animation(anim, tmp_path / "arm.mp4")


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda r: zd.animate(r), zd.ArgumentError, "needs the plant or a linkage"),
        (lambda r: zd.animate(r, zd.plants.pendulum()), zd.ArgumentError, "linkage="),
        (lambda r: zd.animate([1, 2]), zd.ArgumentTypeError, "TimeResponseData"),
        (lambda r: zd.animate(r, linkage="q1"), zd.ArgumentTypeError, "zd.Linkage"),
        (
            lambda r: zd.animate(r, linkage=zd.Linkage(["q9"], [1.0])),
            zd.ExpressionError,
            "q9",
        ),
        (
            lambda r: zd.animate(r, linkage=zd.Linkage(["__import__('os')"], [1.0])),
            zd.ExpressionError,
            "cannot use",
        ),
        (
            lambda r: zd.animate(r, linkage=zd.Linkage(["q1"], [1.0]), frames=0),
            zd.ArgumentError,
            "frames",
        ),
        (
            lambda r: zd.animate(r, linkage=zd.Linkage(["q1"], [1.0]), oops=1),
            TypeError,
            "oops",
        ),
        (
            lambda r: zd.save_animation(
                zd.animate(r, linkage=zd.Linkage(["q1"], [1.0])), "arm.avi"
            ),
            zd.ArgumentError,
            r"\.gif or \.mp4",
        ),
        (
            lambda r: zd.save_animation(
                zd.animate(r, linkage=zd.Linkage(["q1"], [1.0])), "arm.gif", fps=2.5
            ),
            zd.ArgumentTypeError,
            "fps",
        ),
        (
            lambda r: zd.save_animation(
                zd.animate(r, linkage=zd.Linkage(["q1"], [1.0])), "arm.gif", fps=0
            ),
            zd.ArgumentError,
            "fps",
        ),
    ],
)
@pytest.mark.filterwarnings("ignore:Animation was deleted")
def test_bad_input(call, error, match):
    with pytest.raises(error, match=match):
        call(response(["q1"], [T], T))


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"angles": [], "lengths": []}, zd.ArgumentError, "at least one link"),
        ({"angles": ["q1"], "lengths": [0.0]}, zd.ArgumentError, "lengths"),
        ({"angles": ["q1"], "lengths": [float("nan")]}, zd.ArgumentError, "lengths"),
        ({"angles": ["q1"], "lengths": [1.0, 2.0]}, zd.ArgumentError, "one length"),
        ({"angles": ["q1"], "lengths": "1"}, zd.ArgumentTypeError, "lengths"),
        ({"angles": [1.0], "lengths": [1.0]}, zd.ArgumentTypeError, "strings"),
        ({"angles": ["q1"], "lengths": [1], "zero": "left"}, zd.ArgumentError, "zero"),
        (
            {"angles": ["q1"], "lengths": [1], "relative": 1},
            zd.ArgumentTypeError,
            "relative",
        ),
        (
            {"angles": ["q1"], "lengths": [1], "reference": ["a", "b"]},
            zd.ArgumentError,
            "at most one",
        ),
    ],
)
def test_bad_linkage(kwargs, error, match):
    with pytest.raises(error, match=match):
        zd.Linkage(**kwargs)
