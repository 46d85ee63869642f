"""``zd.explore`` without widgets: the static grid of panels.

Where ipywidgets is missing, or ``ZDCONTROL_WIDGETS=off`` (the test suite, the
notebooks' stored outputs, the documentation build), :func:`zdcontrol.explore`
draws the function once per static row, side by side. Each test records the
values ``draw`` received and compares them, and the panels' titles and grid,
with the rows written out by hand.
"""

import sys

import numpy as np
import pytest
from matplotlib.figure import Figure

import zdcontrol as zd
from zdcontrol.analysis.explore import WIDGETS_VARIABLE


def recorder():
    """A ``draw(ax, lam, eta, path)`` that records its values and plots one line."""
    calls = []

    def draw(ax, lam=1.0, eta=0.1, path="a"):
        calls.append({"lam": lam, "eta": eta, "path": path})
        t = np.linspace(0.0, 1.0, 5)
        ax.plot(t, np.exp(-lam * t))

    return draw, calls


CONTROLS = {"lam": [2.0, 5.0, 10.0, 20.0], "eta": [0.5, 1.5], "path": ["s1"]}


def titles(fig):
    return [ax.get_title() for ax in fig.axes if ax.get_visible()]


def test_static_rows_fill_missing_names_with_the_first_control_value():
    draw, calls = recorder()
    fig = zd.explore(
        draw, CONTROLS, static=[{"lam": 5.0}, {"eta": 1.5, "path": "s1"}],
        interactive=False,
    )  # fmt: skip
    assert isinstance(fig, Figure)
    assert calls == [
        {"lam": 5.0, "eta": 0.5, "path": "s1"},
        {"lam": 2.0, "eta": 1.5, "path": "s1"},
    ]
    assert titles(fig) == [
        "lam = 5, eta = 0.5, path = s1",
        "lam = 2, eta = 1.5, path = s1",
    ]
    assert len(fig.axes) == 2  # one row of two panels, nothing hidden


def test_default_rows_are_the_first_three_values_a_short_control_repeating_its_last():
    draw, calls = recorder()
    zd.explore(draw, CONTROLS, interactive=False)
    assert calls == [
        {"lam": 2.0, "eta": 0.5, "path": "s1"},
        {"lam": 5.0, "eta": 1.5, "path": "s1"},
        {"lam": 10.0, "eta": 1.5, "path": "s1"},
    ]


def test_grid_has_ncols_columns_and_hides_the_unused_panels():
    draw, calls = recorder()
    rows = [{"lam": v} for v in (2.0, 5.0, 10.0, 20.0, 5.0)]
    fig = zd.explore(
        draw, CONTROLS, static=rows, interactive=False, ncols=2, panel_size=(3, 2)
    )
    assert len(calls) == 5
    assert len(fig.axes) == 6  # 3 rows x 2 columns
    assert [ax.get_visible() for ax in fig.axes] == [True] * 5 + [False]
    assert tuple(fig.get_size_inches()) == (6.0, 6.0)  # 2 x 3 in by 3 x 2 in
    starts = sorted({round(ax.get_position().x0, 6) for ax in fig.axes})
    assert len(starts) == 2


def test_widgets_off_by_environment_gives_the_static_figure(monkeypatch):
    monkeypatch.setenv(WIDGETS_VARIABLE, "OFF")
    draw, calls = recorder()
    fig = zd.explore(draw, {"lam": [1.0, 3.0]})
    assert isinstance(fig, Figure)
    assert titles(fig) == ["lam = 1", "lam = 3"]
    assert [c["lam"] for c in calls] == [1.0, 3.0]


def test_no_ipywidgets_gives_the_static_figure(monkeypatch):
    monkeypatch.delenv(WIDGETS_VARIABLE, raising=False)
    monkeypatch.setitem(sys.modules, "ipywidgets", None)  # import fails
    draw, calls = recorder()
    fig = zd.explore(draw, {"eta": [0.25]})
    assert isinstance(fig, Figure)
    assert titles(fig) == ["eta = 0.25"]
    assert calls == [{"lam": 1.0, "eta": 0.25, "path": "a"}]


@pytest.mark.parametrize(
    ("controls", "static", "error", "words"),
    [
        ({"mu": [1.0]}, None, zd.ArgumentError, "no parameter 'mu'"),
        ({"ax": [1.0]}, None, zd.ArgumentError, "no parameter 'ax'"),
        ({"lam": []}, None, zd.ArgumentTypeError, "non-empty sequence"),
        ({"lam": "123"}, None, zd.ArgumentTypeError, "non-empty sequence"),
        ({}, None, zd.ArgumentTypeError, "non-empty mapping"),
        ({"lam": [1.0]}, [{"mu": 2.0}], zd.ArgumentError, "['mu'] are not controls"),
    ],
)
def test_bad_controls_are_refused_before_drawing(controls, static, error, words):
    draw, calls = recorder()
    with pytest.raises(error, match=words.replace("[", r"\[").replace("]", r"\]")):
        zd.explore(draw, controls, static=static, interactive=False)
    assert calls == []


def test_the_environment_variable_is_what_turns_the_sliders_off(monkeypatch):
    import ipywidgets

    monkeypatch.delenv(WIDGETS_VARIABLE, raising=False)
    draw, _ = recorder()
    widget = zd.explore(draw, {"lam": [1.0, 3.0]})
    assert isinstance(widget, ipywidgets.Widget)
    monkeypatch.setenv(WIDGETS_VARIABLE, "off")
    assert isinstance(zd.explore(draw, {"lam": [1.0, 3.0]}), Figure)
