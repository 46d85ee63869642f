"""The lazy public namespace: ``import zdcontrol`` loads no heavy module.

Each check runs in a fresh interpreter, since this test process has long
imported everything.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import zdcontrol as zd
from zdcontrol.base.namespace import type_checking_homes

ROOT = Path(zd.__file__).resolve().parent.parent
# Imported only when a name needs them (optional extras, applications, sympy).
HEAVY = (
    "numba",
    "dask",
    "distributed",
    "pandas",
    "pinocchio",
    "sympy",
    "control",
    "zdcontrol.digital",
    "zdcontrol.paper",
)


def _fresh(code: str) -> object:
    """Run ``code`` in a new interpreter; return the JSON it prints."""
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"},
        timeout=300,
    )
    return json.loads(done.stdout)


def test_import_loads_no_heavy_module():
    loaded = _fresh(
        "import json, sys, zdcontrol\n"
        f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    )
    assert loaded == []


def test_a_toolbox_name_does_not_load_the_applications():
    loaded = _fresh(
        "import json, sys, zdcontrol as zd\n"
        "zd.closed_loop, zd.plants.flexible_joint\n"
        "mods = ('zdcontrol.digital', 'zdcontrol.paper', 'dask', 'pandas')\n"
        "print(json.dumps([m for m in mods if m in sys.modules]))"
    )
    assert loaded == []


def test_every_public_name_resolves_in_a_fresh_process():
    found = _fresh(
        "import json, zdcontrol as zd\n"
        "print(json.dumps({n: type(getattr(zd, n)).__name__ for n in zd.__all__}))"
    )
    assert sorted(found) == sorted(zd.__all__)
    assert found["plants"] == "module" and found["simulate"] == "function"


def test_names_are_the_objects_of_their_modules():
    from zdcontrol.blocks.controllers import zd_controller
    from zdcontrol.digital import export_c
    from zdcontrol.exceptions import ZDControlError
    from zdcontrol.sim.simulate import simulate

    assert zd.zd_controller is zd_controller
    assert zd.export_c is export_c
    assert zd.ZDControlError is ZDControlError
    assert zd.simulate is simulate
    assert zd.paper.__name__ == "zdcontrol.paper"
    assert zd.digital.__name__ == "zdcontrol.digital"


def test_from_import_works_in_a_fresh_process():
    name = _fresh(
        "import json\nfrom zdcontrol import plants, simulate, UnknownNameError\n"
        "print(json.dumps([plants.__name__, simulate.__module__,"
        " UnknownNameError.__mro__[1].__name__]))"
    )
    assert name == ["zdcontrol.plants", "zdcontrol.sim.simulate", "ZDControlError"]


def test_dir_lists_the_public_names():
    listed = _fresh("import json, zdcontrol\nprint(json.dumps(dir(zdcontrol)))")
    assert set(zd.__all__) <= set(listed)
    assert {"paper", "digital", "__version__"} <= set(listed)


def test_a_misspelled_name_names_the_close_matches():
    with pytest.raises(zd.UnknownNameError, match="did you mean 'simulate'") as err:
        zd.simulat  # noqa: B018
    assert isinstance(err.value, AttributeError) and err.value.name == "simulat"
    with pytest.raises(AttributeError, match="dir\\(zdcontrol\\) lists"):
        zd.no_such_thing_at_all  # noqa: B018
    assert not hasattr(zd, "__wrapped__")


def test_type_checkers_see_every_name():
    """The ``if TYPE_CHECKING:`` imports are the lazy table and ``__all__``."""
    tree = ast.parse(Path(zd.__file__).read_text())
    guard = next(
        n
        for n in tree.body
        if isinstance(n, ast.If) and ast.unparse(n.test) == "TYPE_CHECKING"
    )
    seen = {
        alias.asname or alias.name: "." + (node.module or alias.name)
        for node in guard.body
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }
    homes, subpackages = type_checking_homes(zd.__file__)
    table = homes | {name: "." + name for name in subpackages}
    assert seen == table
    # every imported name is public, but for the two applications
    assert set(seen) - set(zd.__all__) == {"digital", "paper"}
    assert set(zd.__all__) <= set(seen)
