"""Cost of ``import zdcontrol`` against ``import control``, in fresh processes.

Each statement runs in a new interpreter (``python -X importtime -c ...``),
alternating between the statements so that a change of machine load hits
them alike; the script prints the median wall time of the process and the
median import time of the top-level module that ``-X importtime`` reports
(cumulative), and the ratio of each wall time to ``import control``'s. The
names a statement uses after the import are imported by
``importlib.import_module``, which ``-X importtime`` does not log: for those
rows only the wall time counts.

    python benchmarks/bench_import.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STATEMENTS = {
    "python (empty)": ("pass", None),
    "import control": ("import control", "control"),
    "import zdcontrol": ("import zdcontrol", "zdcontrol"),
    "import zdcontrol + first loop names": (
        "import zdcontrol as zd; zd.plants.flexible_joint; zd.zd_controller; "
        "zd.reference; zd.closed_loop; zd.simulate",
        None,
    ),
    "import zdcontrol + every public name": (
        "import zdcontrol as zd; [getattr(zd, n) for n in zd.__all__]",
        None,
    ),
}


def _run(code: str, module: str | None) -> tuple[float, float | None]:
    """Wall seconds of one fresh process, and the module's cumulative import s."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env=env,
    )
    wall = time.perf_counter() - start
    if module is None:
        return wall, None
    pattern = rf"^import time:\s+\d+ \|\s+(\d+) \|\s+{re.escape(module)}$"
    found = re.findall(pattern, done.stderr, flags=re.MULTILINE)
    return wall, int(found[-1]) * 1e-6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    walls: dict[str, list[float]] = {label: [] for label in STATEMENTS}
    imports: dict[str, list[float]] = {label: [] for label in STATEMENTS}
    for _ in range(args.repeats):
        for label, (code, module) in STATEMENTS.items():
            wall, cumulative = _run(code, module)
            walls[label].append(wall)
            if cumulative is not None:
                imports[label].append(cumulative)
    control_wall = statistics.median(walls["import control"])
    control_import = statistics.median(imports["import control"])
    print(f"median of {args.repeats} fresh processes each")
    print(f"{'statement':<38s} {'wall s':>8s} {'vs control':>11s} {'import s':>9s}")
    for label in STATEMENTS:
        wall = statistics.median(walls[label])
        line = f"{label:<38s} {wall:8.2f} {wall / control_wall:10.2f}x"
        if imports[label]:
            line += f" {statistics.median(imports[label]):9.3f}"
        print(line)
    print(f"(import control alone: {control_import:.3f} s by -X importtime)")


if __name__ == "__main__":
    main()
