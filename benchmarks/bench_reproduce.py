"""Whole-process cost of ``zdcontrol reproduce``, cold and warm.

Each run is a fresh interpreter (``python -c "from zdcontrol.cli import
main; ..."``, what the ``zdcontrol`` console script does) writing into a new
output directory. A *cold* run gets an empty ``ZDCONTROL_CACHE_DIR`` (no numba
code on disk: every compilation happens in the process); a *warm* run reuses
the cache a cold run has just filled. ```import control`` in a fresh process is
the baseline measured in the same session, so that the ratios hold when the
machine's load changes; the rows alternate for the same reason.
``--full`` runs the whole reproduction (the README's command) instead of
``--quick``; ``--core`` hides numba from the child processes, as on the
README's install (``pip install .``: no optional extras).

    python benchmarks/bench_reproduce.py [--repeats 3] [--figures 3 4] [--full] [--core]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _process(code: str, cache: str) -> tuple[float, float]:
    """Wall and CPU seconds of one fresh interpreter running ``code``."""
    env = {
        **os.environ,
        "PYTHONPATH": str(ROOT),
        "ZDCONTROL_CACHE_DIR": cache,
        "MPLBACKEND": "Agg",
    }
    start, cpu = time.perf_counter(), _cpu()
    subprocess.run(
        [sys.executable, "-c", code], check=True, env=env, stdout=subprocess.DEVNULL
    )
    return time.perf_counter() - start, _cpu() - cpu


#: Run first in a ``--core`` child: numba cannot be imported (nor found).
HIDE_NUMBA = 'sys.modules["numba"] = None\n'


def _reproduce_code(out: str, figures: list[str], full: bool, core: bool) -> str:
    argv = ["reproduce", "--out", out] + ([] if full else ["--quick"])
    if figures:
        argv += ["--figures", *figures]
    hide = HIDE_NUMBA if core else ""
    run = f"from zdcontrol.cli import main\nsys.exit(main({argv!r}))\n"
    return f"import sys\n{hide}{run}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--figures", nargs="*", default=[])
    parser.add_argument("--full", action="store_true", help="not --quick")
    parser.add_argument("--core", action="store_true", help="numba hidden")
    args = parser.parse_args()
    kinds = ("import control", "cold", "warm")
    times: dict[str, list[float]] = {kind: [] for kind in kinds}
    cpus: dict[str, list[float]] = {kind: [] for kind in kinds}
    with tempfile.TemporaryDirectory(prefix="zdc-bench-reproduce-") as root:
        for k in range(args.repeats):
            cache = os.path.join(root, f"cache{k}")
            for kind in kinds:
                out = os.path.join(root, f"{kind}{k}")
                code = (
                    "import control"
                    if kind == "import control"
                    else _reproduce_code(out, args.figures, args.full, args.core)
                )
                wall, cpu = _process(code, cache)
                times[kind].append(wall)
                cpus[kind].append(cpu)
    base = statistics.median(times["import control"])
    base_cpu = statistics.median(cpus["import control"])
    figures = " ".join(args.figures) or "all"
    mode = "" if args.full else " --quick"
    install = ", numba hidden" if args.core else ""
    print(f"zdcontrol reproduce{mode} (figures: {figures}{install}), fresh processes,")
    print(f"median of {args.repeats}; CPU = user + system of the process")
    ratio = "vs control"
    print(f"{'run':<16s} {'wall s':>8s} {ratio:>11s} {'CPU s':>8s} {ratio:>11s}")
    for kind in kinds:
        wall, cpu = statistics.median(times[kind]), statistics.median(cpus[kind])
        wall_ratio, cpu_ratio = wall / base, cpu / base_cpu
        print(
            f"{kind:<16s} {wall:8.2f} {wall_ratio:10.1f}x {cpu:8.2f} {cpu_ratio:10.1f}x"
        )
    for label, values in (("wall", times), ("CPU", cpus)):
        cold, warm = (statistics.median(values[k]) for k in ("cold", "warm"))
        print(f"warm / cold ({label}): {warm / cold:.2f}")


if __name__ == "__main__":
    main()
