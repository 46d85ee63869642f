"""Bad inputs to zdcontrol.digital: the error class and a fragment of its message."""

import math

import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.digital import export_c, extended_observer, sampled, simulate_sampled
from zdcontrol.exceptions import ArgumentError, ArgumentTypeError, OutputError

PLANT = zd.plants.flexible_joint()
CTRL = zd.zd_controller(PLANT, 10)
ZGD = zd.zgd_controller(PLANT, 10, eta=1e-5)
REF = zd.reference("pi*sin(t)/4 + pi/4", 4)
TP = np.linspace(0.0, 0.01, 3)
OTHER = zd.AffineSystem(["z1", "z2"], ["z2", 0], [0, 1], "z1")


def run(**kw):
    args = {
        "plant": PLANT,
        "controller": CTRL,
        "reference": REF,
        "dt": 5e-3,
        "timepts": TP,
    }
    args.update(kw)
    return lambda: simulate_sampled(
        args.pop("plant"),
        args.pop("controller"),
        args.pop("reference"),
        args.pop("dt"),
        args.pop("timepts"),
        **args,
    )


def export(tmp, **kw):
    return lambda: export_c(kw.pop("controller", CTRL), kw.pop("directory", tmp), **kw)


CASES = [
    # sampled
    ("dt-zero", lambda: sampled(CTRL, 0.0), ArgumentError, "dt must be > 0"),
    ("dt-negative", lambda: sampled(CTRL, -1e-3), ArgumentError, "dt must be > 0"),
    ("dt-nan", lambda: sampled(CTRL, math.nan), ArgumentError, "finite"),
    ("dt-inf", lambda: sampled(CTRL, math.inf), ArgumentError, "finite"),
    ("dt-str", lambda: sampled(CTRL, "1e-3"), ArgumentTypeError, "dt must be a real"),
    (
        "method-unknown",
        lambda: sampled(CTRL, 1e-3, "rk4"),
        ArgumentError,
        "unknown method 'rk4'",
    ),
    (
        "method-type",
        lambda: sampled(CTRL, 1e-3, 2),
        ArgumentTypeError,
        "method must be a string",
    ),
    (
        "controller-type",
        lambda: sampled(42, 1e-3),
        ArgumentTypeError,
        "controller must be a zdcontrol controller",
    ),
    (
        "already-sampled",
        lambda: sampled(sampled(CTRL, 1e-3), 1e-3),
        ArgumentTypeError,
        "already sampled",
    ),
    (
        "taylor-dynamic",
        lambda: sampled(ZGD, 1e-3, "taylor"),
        ArgumentError,
        "static (ZD) laws",
    ),
    (
        "name-type",
        lambda: sampled(CTRL, 1e-3, name=3),
        ArgumentTypeError,
        "name must be a string",
    ),
    # simulate_sampled
    ("sim-dt-zero", run(dt=0.0), ArgumentError, "dt must be > 0"),
    ("sim-dt-nan", run(dt=math.nan), ArgumentError, "finite"),
    ("sim-method", run(method="midpoint"), ArgumentError, "unknown method"),
    (
        "quantization-zero",
        run(quantization=0),
        ArgumentError,
        "quantization must be >= 1",
    ),
    (
        "quantization-negative",
        run(quantization=-4096),
        ArgumentError,
        "quantization must be >= 1",
    ),
    (
        "quantization-float",
        run(quantization=4096.5),
        ArgumentTypeError,
        "quantization must be an integer",
    ),
    ("delay-two", run(delay=2), ArgumentError, "delay must be 0 or 1"),
    ("delay-negative", run(delay=-1), ArgumentError, "delay must be >= 0"),
    ("noise-negative", run(noise=-1e-3), ArgumentError, "noise must be >= 0"),
    ("noise-nan", run(noise=math.nan), ArgumentError, "noise must be a finite"),
    ("seed-negative", run(seed=-1), ArgumentError, "seed must be >= 0"),
    ("saturation-zero", run(saturation=0.0), ArgumentError, "saturation must be > 0"),
    (
        "observer-continuous",
        run(observer=extended_observer(PLANT)),
        ArgumentTypeError,
        "give it dt",
    ),
    (
        "observer-dt",
        run(observer=extended_observer(PLANT, dt=1e-3)),
        ArgumentError,
        "build it with the loop's dt",
    ),
    (
        "observer-plant",
        run(observer=extended_observer(OTHER, dt=5e-3)),
        ArgumentError,
        "estimates the states",
    ),
    (
        "observer-measured",
        run(observer=extended_observer(PLANT, dt=5e-3), measured=["x1"]),
        ArgumentError,
        "differs from the observer",
    ),
    (
        "controller-dt",
        run(controller=sampled(CTRL, 1e-3)),
        ArgumentError,
        "sample it again with the loop's dt",
    ),
    (
        "controller-method",
        run(controller=sampled(CTRL, 5e-3), method="zoh"),
        ArgumentError,
        "drop method=",
    ),
    ("controller-plant", run(plant=OTHER), ArgumentError, "reads the states"),
    (
        "plant-type",
        run(plant="flexible joint"),
        ArgumentTypeError,
        "plant must be a single-input",
    ),
    (
        "reference-order",
        run(reference=zd.reference("sin(t)", 2)),
        ArgumentTypeError,
        "reference must be a reference block",
    ),
    ("timepts-decreasing", run(timepts=[0.0, 0.02, 0.01]), ArgumentError, "increasing"),
    ("timepts-nan", run(timepts=[0.0, math.nan]), ArgumentError, "NaN"),
    (
        "initial-unknown",
        run(initial_state={"x9": 1.0}),
        ArgumentError,
        "unknown state 'x9'",
    ),
    ("initial-length", run(initial_state=[0.0, 0.0]), ArgumentError, "has shape (2,)"),
    ("measured-unknown", run(measured=["x9"]), ArgumentError, "measured must name"),
    # extended_observer
    (
        "obs-meas-noise",
        lambda: extended_observer(PLANT, measurement_noise=0.0),
        ArgumentError,
        "measurement_noise must be > 0",
    ),
    (
        "obs-proc-noise",
        lambda: extended_observer(PLANT, process_noise=-1.0),
        ArgumentError,
        "process_noise must be > 0",
    ),
    (
        "obs-measured",
        lambda: extended_observer(PLANT, ["x1", "x9"]),
        ArgumentError,
        "measured must name distinct states",
    ),
    (
        "obs-measured-str",
        lambda: extended_observer(PLANT, "x1"),
        ArgumentTypeError,
        "measured must be a sequence",
    ),
    (
        "obs-point",
        lambda: extended_observer(PLANT, operating_point=[0.0]),
        ArgumentError,
        "operating_point must have 4 entries",
    ),
    (
        "obs-dt",
        lambda: extended_observer(PLANT, dt=-1.0),
        ArgumentError,
        "dt must be > 0",
    ),
    (
        "obs-plant",
        lambda: extended_observer("plant"),
        ArgumentTypeError,
        "plant must be a single-input",
    ),
]


@pytest.mark.parametrize(
    "call, cls, fragment", [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_bad_input(call, cls, fragment):
    with pytest.raises(cls) as info:
        call()
    assert isinstance(info.value, zd.ZDControlError)
    assert fragment in str(info.value)


EXPORT_CASES = [
    ("name-digit", {"name": "1law"}, ArgumentError, "not usable as a C identifier"),
    ("name-keyword", {"name": "int"}, ArgumentError, "not usable as a C identifier"),
    ("name-while", {"name": "while"}, ArgumentError, "C or C++ keyword"),
    ("name-dash", {"name": "my-law"}, ArgumentError, "not usable as a C identifier"),
    ("name-dunder", {"name": "__law"}, ArgumentError, "not usable as a C identifier"),
    ("name-macro", {"name": "NAN"}, ArgumentError, "a C library macro"),
    ("name-type", {"name": 5}, ArgumentTypeError, "name must be a string"),
    ("precision", {"precision": "long double"}, ArgumentError, "unknown precision"),
    (
        "precision-type",
        {"precision": None},
        ArgumentTypeError,
        "precision must be a string",
    ),
    ("controller", {"controller": 42}, ArgumentTypeError, "controller must be"),
    (
        "directory-missing",
        {"directory": "/nonexistent/zd/dir"},
        OutputError,
        "it does not exist",
    ),
    ("directory-type", {"directory": 3}, ArgumentTypeError, "directory must be a path"),
]


@pytest.mark.parametrize(
    "kw, cls, fragment", [c[1:] for c in EXPORT_CASES], ids=[c[0] for c in EXPORT_CASES]
)
def test_bad_export(tmp_path, kw, cls, fragment):
    with pytest.raises(cls) as info:
        export(tmp_path, **dict(kw))()
    assert isinstance(info.value, zd.ZDControlError)
    assert fragment in str(info.value)


def test_export_into_a_file_path(tmp_path):
    target = tmp_path / "afile"
    target.write_text("")
    with pytest.raises(OutputError, match="it is not a directory"):
        export_c(CTRL, target)


def _with_param(name: str):
    plant = zd.AffineSystem(
        ["x1", "x2"], ["x2", f"-{name}*x1"], [0, 1], "x1", params={name: 1.0}
    )
    return zd.zd_controller(plant, 5)


#: Parameter names stay C identifiers (the fields p->K_s of the struct).
PARAM_CASES = [
    ("int", "C or C++ keyword"),
    ("new", "C or C++ keyword"),
    ("NAN", "a C library macro"),
    ("M_PI", "a C library macro"),
    ("errno", "a C library macro"),
    ("linux", "a C library macro"),
    ("dt", "a field the parameter struct has for itself"),
    ("tol", "a field the parameter struct has for itself"),
    ("θ", "not usable as a C identifier"),
    ("k" * 49, "at most 48 characters"),
]


@pytest.mark.parametrize(
    "param, fragment", PARAM_CASES, ids=[c[0][:9] for c in PARAM_CASES]
)
def test_parameter_names_that_c_cannot_keep(tmp_path, param, fragment):
    with pytest.raises(ArgumentError) as info:
        export_c(_with_param(param), tmp_path, name="law")
    assert "the model parameter" in str(info.value) and fragment in str(info.value)
    assert list(tmp_path.iterdir()) == []


PREFIXES = [
    "a*/b",
    "#include",
    "law\n",
    "??/",
    "θ",
    "_law",
    "1law",
    "",
    "a" * 49,
    "NULL",
    "bool",
    "true",
    "law;int",
    "law\u2028",
]


@pytest.mark.parametrize("prefix", PREFIXES)
def test_prefixes_that_are_not_c_identifiers(tmp_path, prefix):
    with pytest.raises(ArgumentError, match="not usable as a C identifier"):
        export_c(CTRL, tmp_path, name=prefix)
    assert list(tmp_path.iterdir()) == []


def test_a_controller_name_that_is_not_a_prefix_asks_for_name(tmp_path):
    ctrl = zd.zd_controller(PLANT, 10, name="my controller */")
    with pytest.raises(ArgumentError, match=r"pass name= to choose the C prefix"):
        export_c(ctrl, tmp_path)
    assert export_c(ctrl, tmp_path, name="mine")[0].name == "mine.c"
