"""Animations of a manipulator from a response: :func:`animate`.

A :class:`Linkage` says how a planar arm is drawn from the signals of a
response: the angle of each link (an expression of the signals, parsed
through the whitelist of :mod:`zdcontrol.symbolic.parsing`), the link
lengths, the direction of angle zero, an optional motor hub and the links
that the reference fixes (drawn as a grey "ghost"). The paper's flexible
joint and the arms of :mod:`zdcontrol.plants` come with their linkage
(:func:`linkage_of`); any other plant passes one.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

from ..base.files import output_directory
from ..base.validation import check_choice, check_int, check_real
from ..exceptions import ArgumentError, ArgumentTypeError, MissingDependencyError
from ..symbolic.parsing import parse_expression
from .checks import check_size

__all__ = ["Linkage", "animate", "linkage_of", "save_animation"]

#: Direction of angle zero -> its angle from the +x axis (rad).
ZERO_DIRECTIONS = {"right": 0.0, "up": math.pi / 2, "down": -math.pi / 2}


def _strings(value, name: str) -> tuple[str, ...]:
    if isinstance(value, str):
        value = (value,)
    items = tuple(value) if isinstance(value, Sequence) else None
    if items is None or not all(isinstance(v, str) for v in items):
        raise ArgumentTypeError(
            f"{name} must be a sequence of expressions as strings, got {value!r}; "
            f'write for instance {name}=("q1", "q2")'
        )
    return items


@dataclass(frozen=True)
class Linkage:
    """How a planar chain of rigid links is drawn from a response.

    Parameters
    ----------
    angles : sequence of str
        The angle of each link (rad), an expression of the response's signal
        names (``"x1 + x3"``, ``"q1"``), parsed through the whitelist.
    lengths : sequence of float
        The length of each link (m), positive.
    relative : bool, default True
        Whether each angle is measured from the previous link (joint angles,
        as ``q2`` of the two-link arm) or from the zero direction.
    zero : {"right", "up", "down"}, default "right"
        The direction of angle zero; angles grow counter-clockwise.
    hub : str, optional
        An angle drawn as a spoke on a disc at the base (a motor hub), an
        expression of the signals.
    reference : sequence of str, optional
        The angles of the first links that the reference fixes, expressions
        of the reference signals (``"yd"``, ``"yd1"``); drawn as a grey ghost.
        Empty when the output does not fix a link (``y2 = x1**2 + x3**2``).

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For no links, lengths that are not positive finite numbers or do not
        match the angles, an unknown zero direction, or more reference angles
        than links.

    Examples
    --------
    >>> import numpy as np
    >>> arm = Linkage(["q1", "q2"], [1.0, 0.5])
    >>> tip = arm.points({"q1": np.array([np.pi / 2]), "q2": np.array([-np.pi / 2])})
    >>> np.round(tip[:, :, 0], 12).tolist()
    [[0.0, 0.0], [0.0, 1.0], [0.5, 1.0]]
    """

    angles: Sequence[str]
    lengths: Sequence[float]
    relative: bool = True
    zero: str = "right"
    hub: str | None = None
    reference: Sequence[str] = ()

    def __post_init__(self):
        angles = _strings(self.angles, "angles")
        if not angles:
            raise ArgumentError("a Linkage needs at least one link; give angles=...")
        if isinstance(self.lengths, (str, bytes)) or not isinstance(
            self.lengths, Sequence | np.ndarray
        ):
            raise ArgumentTypeError(
                f"lengths must be a sequence of numbers, got {self.lengths!r}"
            )
        lengths = tuple(
            check_real(v, f"lengths[{i}]", low=0.0, low_open=True)
            for i, v in enumerate(self.lengths)
        )
        if len(lengths) != len(angles):
            raise ArgumentError(
                f"{len(angles)} angles but {len(lengths)} lengths; give one length "
                "per link"
            )
        if not isinstance(self.relative, bool):
            raise ArgumentTypeError(
                f"relative must be True or False, got {self.relative!r}"
            )
        check_choice(self.zero, "zero", ZERO_DIRECTIONS)
        if self.hub is not None and not isinstance(self.hub, str):
            raise ArgumentTypeError(
                f"hub must be an expression string, got {self.hub!r}"
            )
        reference = _strings(self.reference, "reference")
        if len(reference) > len(angles):
            raise ArgumentError(
                f"{len(reference)} reference angles for {len(angles)} links; give at "
                "most one per link"
            )
        object.__setattr__(self, "angles", angles)
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "reference", reference)

    def _chain(self, angles: list[np.ndarray]) -> np.ndarray:
        absolute = np.cumsum(angles, axis=0) if self.relative else np.asarray(angles)
        direction = absolute + ZERO_DIRECTIONS[self.zero]
        lengths = np.asarray(self.lengths[: len(angles)])[:, None]
        steps = np.stack([lengths * np.cos(direction), lengths * np.sin(direction)], 1)
        start = np.zeros((1, *steps.shape[1:]))
        return np.concatenate([start, np.cumsum(steps, axis=0)])

    def points(self, signals: Mapping[str, np.ndarray]) -> np.ndarray:
        """The joint positions, shape ``(links + 1, 2, times)``, base first.

        Parameters
        ----------
        signals : mapping of str to array_like
            Signal name to its samples (one value per time).

        Returns
        -------
        numpy.ndarray
            ``points[k, :, i]`` is the ``(x, y)`` of joint ``k`` at sample
            ``i``; the last joint is the tip.

        Raises
        ------
        ExpressionError
            For an angle that uses a name the signals do not have.
        """
        return self._chain(_evaluate(self.angles, signals, "angles"))

    def ghost(self, signals: Mapping[str, np.ndarray]) -> np.ndarray | None:
        """The joints of the reference's links, as :meth:`points`.

        None when the linkage has no reference angles or the signals hold no
        reference (no name starting with ``yd``, a plant-only response).
        """
        if not self.reference or not any(n.startswith("yd") for n in signals):
            return None
        return self._chain(_evaluate(self.reference, signals, "reference"))

    def hub_angle(self, signals: Mapping[str, np.ndarray]) -> np.ndarray | None:
        """The hub's angle from the +x axis at each sample, or None."""
        if self.hub is None:
            return None
        (angle,) = _evaluate((self.hub,), signals, "hub")
        return angle + ZERO_DIRECTIONS[self.zero]


def _evaluate(texts, signals: Mapping[str, np.ndarray], what: str) -> list[np.ndarray]:
    symbols = {n: sp.Symbol(n, real=True) for n in signals if n.isidentifier()}
    length = len(next(iter(signals.values())))
    values = []
    for i, text in enumerate(texts):
        expr = parse_expression(text, symbols, f"{what}[{i}] of the linkage")
        used = sorted(expr.free_symbols, key=lambda s: s.name)
        fn = sp.lambdify(used, expr, "numpy")
        out = fn(*(np.asarray(signals[s.name], float) for s in used))
        values.append(np.broadcast_to(np.asarray(out, float), (length,)))
    return values


def _flexible_joint_linkage(plant) -> Linkage:
    x1, _, x3, _ = plant.states
    h = float(plant.param_values["h"])
    linear = sp.simplify(next(iter(sp.Matrix([plant.h]))) - (x1 + x3)) == 0
    return Linkage(
        ["x1 + x3"],
        [2 * h],
        zero="down",
        hub="x1",
        reference=["yd"] if linear else [],
    )


def _arm_linkage(plant, zero: str) -> Linkage:
    values = plant.param_values
    outputs = list(sp.Matrix([plant.h]))
    q = plant.states[:2]
    ghost: list[str] = []
    if outputs[: len(q)] == list(q)[: len(outputs)]:
        ghost = ["yd"] if len(outputs) == 1 else [f"yd{i + 1}" for i in range(2)]
    return Linkage(
        [q[0].name, q[1].name],
        [float(values["l1"]), float(values["l2"])],
        zero=zero,
        reference=ghost,
    )


def _same_dynamics(plant, reference) -> bool:
    return (
        tuple(plant.states) == tuple(reference.states)
        and sp.Matrix(plant.f) == sp.Matrix(reference.f)
        and sp.Matrix(plant.G) == sp.Matrix(reference.G)
    )


def linkage_of(plant) -> Linkage:
    """The linkage of a ready-made plant of :mod:`zdcontrol.plants`.

    A plant is recognised by its dynamics: its ``f`` and ``G`` equal those of
    the ready-made plant built with the same parameter values (any output,
    any parameter values).

    - :func:`~zdcontrol.plants.flexible_joint`: one link of length ``2 h``
      (its centre of mass at ``h``) at the angle ``x1 + x3`` from the
      downward vertical (``g < 0``, Table 1: the link hangs at rest at 0),
      the motor hub at ``x1``; the ghost is the link at ``yd`` for the
      linear output ``y1 = x1 + x3``, none for ``y2 = x1**2 + x3**2`` (it
      does not fix the link's angle).
    - :func:`~zdcontrol.plants.two_link_arm`,
      :func:`~zdcontrol.plants.flexible_joint_arm`: links ``l1, l2`` at the
      joint angles ``q1, q2`` from the horizontal; the ghost at ``yd1, yd2``.
    - :func:`~zdcontrol.plants.pendubot`: the same from the upward vertical;
      the ghost's first link at ``yd``.

    Parameters
    ----------
    plant : AffineSystem
        The model the response came from.

    Returns
    -------
    Linkage

    Raises
    ------
    ArgumentError
        For a plant that is none of these (pass ``linkage=`` to
        :func:`animate`).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> zd.linkage_of(zd.plants.flexible_joint()).angles
    ('x1 + x3',)
    """
    from ..plants import flexible_joint, flexible_joint_arm, pendubot, two_link_arm

    values = {s.name: v for s, v in getattr(plant, "params", {}).items()}
    makers = (
        (flexible_joint, _flexible_joint_linkage),
        (two_link_arm, lambda p: _arm_linkage(p, "right")),
        (flexible_joint_arm, lambda p: _arm_linkage(p, "right")),
        (pendubot, lambda p: _arm_linkage(p, "up")),
    )
    for make, linkage in makers:
        try:
            reference = make(params=values)
        except Exception:  # another plant's parameters: not this one
            continue
        if _same_dynamics(plant, reference):
            return linkage(plant)
    name = getattr(plant, "name", type(plant).__name__)
    raise ArgumentError(
        f"zd.animate does not know how to draw the plant {name!r}: it is not one "
        "of zd.plants' arms; pass linkage=zd.Linkage(angles=..., lengths=...)"
    )


def _signals(resp) -> dict[str, np.ndarray]:
    if not hasattr(resp, "outputs") or not hasattr(resp, "time"):
        raise ArgumentTypeError(
            f"animate needs a control.TimeResponseData, got {type(resp).__name__}; "
            "pass the response of zd.simulate"
        )
    time = np.asarray(resp.time, float)
    signals: dict[str, np.ndarray] = {}
    for labels, name in ((resp.output_labels, "y"), (resp.state_labels, "x")):
        data = getattr(resp, name)  # the raw arrays: no NamedSignal of None
        if data is None or not labels:
            continue
        rows = np.asarray(data, float).reshape(len(labels), -1)
        for label, row in zip(labels, rows, strict=True):
            if row.size == time.size:
                signals.setdefault(label, row)
    if time.size < 2:
        raise ArgumentError(
            f"the response has {time.size} sample(s); animate needs at least 2"
        )
    return {"t": time, **signals}


def _frames(time: np.ndarray, frames: int) -> np.ndarray:
    return np.unique(np.linspace(0, time.size - 1, min(frames, time.size)).round())


def _stop_note(resp) -> str:
    outcome = getattr(resp, "outcome", None)
    if outcome is None or getattr(outcome, "ok", True):
        return ""
    return f"  ({outcome.status} at t = {outcome.t_stop:.3g} s)"


#: The traces :func:`animate` draws by default (those the response has).
TRACES = ("e", "u")


def animate(
    resp,
    plant=None,
    *,
    linkage: Linkage | None = None,
    traces: Sequence[str] = TRACES,
    frames: int = 60,
    interval: float = 80.0,
    figsize: tuple[float, float] = (8.0, 3.4),
    dpi: float = 72.0,
):
    """Animate an arm from a response, with the reference as a grey ghost.

    The left panel draws the arm (its links, and the motor hub when the
    linkage has one) at each frame, the reference's links as a ghost; the
    right panels show the ``traces`` over the whole run with a cursor at the
    frame's time, so a singularity (``u`` blowing up on the DBZ set) is seen
    where it happens. A run that stopped early says so in the title.

    Parameters
    ----------
    resp : control.TimeResponseData
        A response with the plant's states among its signals (the responses
        of :func:`~zdcontrol.simulate` on a :func:`~zdcontrol.closed_loop`
        have them).
    plant : AffineSystem, optional
        The model, to find its linkage (:func:`linkage_of`); not needed with
        ``linkage=``.
    linkage : Linkage, optional
        How to draw the plant; default ``linkage_of(plant)``.
    traces : sequence of str, default ("e", "u")
        Signals drawn beside the arm (the default skips those the response
        lacks; a name given that the response lacks is refused); a trace
        whose values span more than three decades is drawn on a symlog scale.
    frames : int, default 60
        Number of frames, evenly spaced over the samples (at most one per
        sample).
    interval : float, default 80
        Delay between frames (ms) when the animation plays.
    figsize : (float, float), default (8, 3.4)
        Figure size (inches).
    dpi : float, default 72
        Resolution of the frames.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Show it in a notebook with ``IPython.display.HTML(anim.to_jshtml())``
        and save it with :func:`save_animation`.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For a response that is not one, a plant that has no linkage and no
        ``linkage=``, unknown traces, or bad options (a figure size that is
        not two numbers > 0...).
    ExpressionError
        For a linkage angle naming a signal the response does not have.

    Examples
    --------
    >>> import numpy as np
    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("pi*sin(t)/4 + pi/4", 4))
    >>> resp = zd.simulate(loop, np.linspace(0, 2, 41), initial_state={"x1": 0.3})
    >>> anim = zd.animate(resp, plant, frames=5)
    >>> type(anim).__name__
    'FuncAnimation'
    >>> html = anim.to_jshtml()  # what a notebook shows
    """
    from matplotlib.animation import FuncAnimation
    from matplotlib.figure import Figure
    from matplotlib.layout_engine import ConstrainedLayoutEngine
    from matplotlib.patches import Circle

    signals = _signals(resp)
    if linkage is None:
        if plant is None:
            raise ArgumentError(
                "animate needs the plant or a linkage; call zd.animate(resp, plant) "
                "or pass linkage=zd.Linkage(...)"
            )
        linkage = linkage_of(plant)
    elif not isinstance(linkage, Linkage):
        raise ArgumentTypeError(
            f"linkage must be a zd.Linkage, got {type(linkage).__name__}"
        )
    names = _strings(traces, "traces")
    unknown = [n for n in names if n not in signals]
    if unknown and names != TRACES:  # the default draws what the loop has
        raise ArgumentError(
            f"unknown traces {unknown}: the response has no such signal; choose "
            f"among {sorted(n for n in signals if n != 't')}"
        )
    traces = [n for n in names if n in signals]
    frames = check_int(frames, "frames", low=1)
    interval = check_real(interval, "interval", low=0.0, low_open=True)
    dpi = check_real(dpi, "dpi", low=10.0)
    figsize = check_size(figsize, "figsize")
    time = signals["t"]
    joints = linkage.points(signals)
    ghost = linkage.ghost(signals)
    hub = linkage.hub_angle(signals)
    reach = float(sum(linkage.lengths))

    fig = Figure(figsize=figsize, dpi=dpi)
    grid = fig.add_gridspec(max(len(traces), 1), 2, width_ratios=(1, 1.3))
    arm_ax = fig.add_subplot(grid[:, 0])
    arm_ax.set(xlim=(-1.15 * reach, 1.15 * reach), ylim=(-1.15 * reach, 1.15 * reach))
    arm_ax.set_aspect("equal")
    arm_ax.set(xlabel="x (m)", ylabel="y (m)")
    arm_ax.grid(True, alpha=0.3)
    ghost_line = None
    if ghost is not None:
        (ghost_line,) = arm_ax.plot(
            [],
            [],
            "-",
            color="0.6",
            lw=5,
            alpha=0.5,
            solid_capstyle="round",
            label="reference",
        )
    (arm_line,) = arm_ax.plot([], [], "o-", color="tab:red", lw=3, ms=5, label="arm")
    spoke = None
    if hub is not None:
        radius = 0.25 * reach
        arm_ax.add_patch(Circle((0, 0), radius, fc="0.9", ec="k", lw=1))
        (spoke,) = arm_ax.plot([], [], "-", color="tab:blue", lw=2, label="motor hub")
    arm_ax.legend(loc="upper right", fontsize=7)
    cursors = []
    for k, name in enumerate(traces):
        ax = fig.add_subplot(grid[k, 1])
        values = signals[name]
        ax.plot(time, values, color="tab:red" if name != "u" else "tab:green", lw=1)
        big = np.nanmax(np.abs(values)) if values.size else 0.0
        small = np.nanpercentile(np.abs(values), 50) if values.size else 0.0
        if big > 0 and big > 1e3 * max(small, 1e-300):
            ax.set_yscale("symlog", linthresh=max(small, big * 1e-6))
        ax.set_title(f"${name}$", fontsize=9, loc="left")
        ax.grid(True, alpha=0.3)
        if k == len(traces) - 1:
            ax.set_xlabel("$t$ (s)")
        cursors.append(ax.axvline(time[0], color="k", lw=0.8))
    note = _stop_note(resp)
    # Lay the figure out once, around the longest title, and keep that
    # layout for every frame: re-running the constrained layout at each frame
    # costs more than drawing it.
    title = fig.suptitle(f"$t$ = {time[-1]:.2f} s{note}")
    ConstrainedLayoutEngine().execute(fig)
    title.set_text("")

    def draw(index):
        i = int(index)
        arm_line.set_data(joints[:, 0, i], joints[:, 1, i])
        artists = [arm_line, title]
        if ghost_line is not None:
            ghost_line.set_data(ghost[:, 0, i], ghost[:, 1, i])
            artists.append(ghost_line)
        if spoke is not None:
            r = 0.25 * reach
            spoke.set_data([0, r * math.cos(hub[i])], [0, r * math.sin(hub[i])])
            artists.append(spoke)
        for cursor in cursors:
            cursor.set_xdata([time[i], time[i]])
        title.set_text(f"$t$ = {time[i]:.2f} s" + (note if i == time.size - 1 else ""))
        return artists + cursors

    return FuncAnimation(
        fig, draw, frames=_frames(time, frames), interval=interval, blit=False
    )


def save_animation(
    anim, path: str | os.PathLike, *, fps: int = 12, overwrite: bool = False
) -> Path:
    """Write an animation to a GIF (Pillow, shipped with Matplotlib) or MP4 file.

    The movie is rendered in a private temporary directory, then written
    through :class:`~zdcontrol.base.files.OutputDirectory`: never through a
    link, and an existing file of that name that zdcontrol did not write is
    replaced only with ``overwrite=True``.

    Parameters
    ----------
    anim : matplotlib.animation.Animation
        For instance the result of :func:`animate`.
    path : path
        The file, in an existing directory; its suffix chooses the writer:
        ``.gif`` (Pillow) or ``.mp4`` (FFmpeg).
    fps : int, default 12
        Frames per second, a positive integer.
    overwrite : bool, default False
        Replace a file of that name that zdcontrol did not write.

    Returns
    -------
    pathlib.Path
        The movie's file, named as ``path``.

    Raises
    ------
    ArgumentError
        For another suffix.
    MissingDependencyError
        For ``.mp4`` without the ``ffmpeg`` program.
    OutputExistsError
        If ``path`` is a file zdcontrol did not write (or a link), without
        ``overwrite``.
    OutputError, UnsafeDirectoryError
        If the directory does not exist or others can write into it.

    Examples
    --------
    >>> import os, tempfile
    >>> import numpy as np
    >>> import zdcontrol as zd
    >>> import control as ct
    >>> arm = zd.Linkage(["q1"], [1.0])
    >>> t = np.linspace(0, 1, 5)  # any response with a signal q1 will do
    >>> resp = ct.TimeResponseData(t, np.vstack([t]), output_labels=["q1"],
    ...                            issiso=False)
    >>> with tempfile.TemporaryDirectory() as out:
    ...     zd.save_animation(zd.animate(resp, linkage=arm, traces=()),
    ...                       os.path.join(out, "arm.gif")).name
    'arm.gif'
    """
    from matplotlib import animation

    fps = check_int(fps, "fps", low=1)
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    writer: animation.AbstractMovieWriter
    if suffix == ".gif":
        writer = animation.PillowWriter(fps=fps)
    elif suffix == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise MissingDependencyError(
                "saving an .mp4 needs the ffmpeg program on PATH; install it or "
                "save as .gif (Pillow, shipped with Matplotlib)"
            )
        writer = animation.FFMpegWriter(fps=fps)
    else:
        raise ArgumentError(
            f"cannot tell the format of {os.fspath(path)!r}; give a .gif or .mp4 file"
        )
    target = Path(path)
    folder = output_directory(target.parent, overwrite=overwrite, create=False)
    folder.check([target.name])  # before the frames are drawn
    with tempfile.TemporaryDirectory() as private:
        movie = Path(private) / f"movie{suffix}"
        anim.save(movie, writer=writer)
        return folder.write_bytes(target.name, movie.read_bytes())
