"""The ``zdcontrol`` command line: ``reproduce``, ``compare`` and ``panda``.

Every sub-command checks their arguments and their output directory before
simulating anything, print errors as one line (``zdcontrol <command>: error:
<problem>; <fix>``) without a traceback, and share the exit status of
:data:`EXIT_CODES`.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any, NamedTuple, NoReturn

from ..base.files import OutputDirectory
from ..exceptions import ArgumentError, ZDControlError
from .selection import output_files, parse_figures

__all__ = ["EXIT_CODES", "EXIT_FAILURE", "EXIT_OK", "EXIT_USAGE", "main"]

#: Success: the results were written (runs that diverge or fail are results).
EXIT_OK = 0
#: A failure while running or writing the results.
EXIT_FAILURE = 1
#: A usage error or a bad argument, found before anything ran.
EXIT_USAGE = 2
#: Interrupted with Ctrl-C.
EXIT_INTERRUPTED = 130

#: The exit statuses, as printed by ``--help``.
EXIT_CODES = f"""exit status (the same for every sub-command):
  {EXIT_OK}    success: the results were written (runs that diverge or fail
       are results, reported in them)
  {EXIT_FAILURE}    failure while running or writing the results
  {EXIT_USAGE}    usage error or bad argument, found before anything ran
       (unknown option or figure, --out not a writable directory, writable
       by others, or holding a file zdcontrol did not write: see --force)
  {EXIT_INTERRUPTED}  interrupted (Ctrl-C)"""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit with status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(
            EXIT_USAGE,
            f"{self.prog}: error: {message}; see '{self.prog} --help'\n",
        )


def _jobs(text: str) -> int:
    """``--jobs``: a positive integer."""
    if not (text.isascii() and text.isdigit()) or int(text) < 1:
        raise argparse.ArgumentTypeError(
            f"--jobs must be a positive integer, got {text!r}; use 1 to make "
            "the figures one after the other"
        )
    return int(text)


def _checked_out(args: argparse.Namespace, names: list[str]) -> OutputDirectory:
    """The ``--out`` directory, every file checked before anything runs."""
    try:
        out = OutputDirectory(args.out, overwrite=args.force, override="--force")
        out.check(names)
    except OSError as exc:
        raise ArgumentError(f"--out: {exc}") from exc
    return out


def _run_reproduce(args: argparse.Namespace) -> int:
    figures = parse_figures(args.figures)
    out = _checked_out(args, output_files(figures))
    from .reproduce import reproduce

    start = time.perf_counter()
    results = reproduce(out, figures, args.quick, progress=sys.stdout, jobs=args.jobs)
    total = time.perf_counter() - start
    width = max(len(k) for k in results)
    print()
    print(
        f"zdcontrol reproduce: {len(results)} figure(s) in {total:.1f} s -> {args.out}"
    )
    for key, entry in results.items():
        print(f"  {key:<{width}}  {entry['verdict']:<15} {entry['summary']}")
    print(f"  details: {out.path / 'report.md'}, {out.path / 'results.json'}")
    return EXIT_OK


def _run_compare(args: argparse.Namespace) -> int:
    from ..analysis.study import _pandas, markdown_table
    from .comparison import comparison_files, run_comparison

    out = _checked_out(args, comparison_files(args.quick))
    _pandas()  # the tables need pandas: say so before anything is simulated
    table, steps = run_comparison(out, args.quick, args.backend, progress=True)
    print(markdown_table(table))
    print()
    print(markdown_table(steps))
    print(
        f"\nwrote {out.path / 'comparison.csv'}, comparison.md, step_info.csv, "
        "arm_comparison.csv and PNGs"
    )
    return EXIT_OK


def _positive(text: str) -> float:
    """``--t-final``: a positive, finite number of seconds."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError(
            f"--t-final must be a positive number of seconds, got {text!r}"
        )
    return value


def _names(text: str) -> list[str]:
    """``--controllers``: comma-separated names."""
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(
            f"--controllers must be comma-separated names such as ZD,ZGD, got {text!r}"
        )
    return names


def _run_panda(args: argparse.Namespace) -> int:
    from ..analysis.tables import markdown_table
    from .panda import panda_files, run_panda, summary

    table = run_panda(
        _checked_out(args, panda_files(args.space)),
        args.space,
        t_final=args.t_final,
        controllers=args.controllers,
        progress=True,
        overwrite=args.force,
    )
    print(markdown_table(summary(table)))
    prefix = f"panda_{args.space}"
    print(f"\nwrote {prefix}.csv, {prefix}.md and PNGs in {args.out}")
    return EXIT_OK


class _Backends:
    """The simulation backends, imported when ``--backend`` is checked or
    shown (not before: the simulation layer imports python-control)."""

    def _names(self) -> tuple[str, ...]:
        from ..sim.plan import BACKENDS

        return BACKENDS

    def __contains__(self, name: object) -> bool:
        return name in self._names()

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())


class _Command(NamedTuple):
    """One sub-command: its ``--help`` texts, its arguments and its runner."""

    help: str
    description: str
    arguments: tuple[tuple[str, dict[str, Any]], ...]
    run: Callable[[argparse.Namespace], int]


#: ``--force``, which every sub-command takes.
_FORCE = (
    "--force",
    {
        "action": "store_true",
        "help": "replace files in --out that zdcontrol did not write (by default "
        "only its own files, listed in --out's .zdcontrol-manifest.json, are "
        "replaced)",
    },
)

#: The sub-commands, in ``--help`` order.
_COMMANDS = {
    "reproduce": _Command(
        help="reproduce the paper's Figures 3-8",
        description="Run the paper's Figures 3-8 and write the PNGs, "
        "results.json and report.md.",
        arguments=(
            (
                "--out",
                {
                    "default": "zdcontrol-results",
                    "help": "output directory (default: ./zdcontrol-results)",
                },
            ),
            (
                "--figures",
                {
                    "default": None,
                    "help": "comma-separated figures to make, from 3-8 (default: all)",
                },
            ),
            (
                "--quick",
                {
                    "action": "store_true",
                    "help": "shorter horizons and fewer runs (a quick check, "
                    "as in the tests)",
                },
            ),
            (
                "--jobs",
                {
                    "type": _jobs,
                    "default": None,
                    "metavar": "N",
                    "help": "processes making the figures (default: the cores; "
                    "1: one after the other in this process; the numbers "
                    "are the same)",
                },
            ),
            _FORCE,
        ),
        run=_run_reproduce,
    ),
    "compare": _Command(
        help="compare ZD/ZGD/GD/PID/LQR over scenarios",
        description="Run the flexible-joint and two-link arm comparison "
        "studies and write comparison.csv, comparison.md, step_info.csv, "
        "arm_comparison.csv and one PNG per scenario.",
        arguments=(
            ("--out", {"required": True, "help": "output directory"}),
            (
                "--quick",
                {"action": "store_true", "help": "6 s horizons, 50 samples/s"},
            ),
            (
                "--backend",
                {
                    "default": "auto",
                    "choices": _Backends(),
                    "metavar": "NAME",
                    "help": "simulation backend: %(choices)s (default: %(default)s)",
                },
            ),
            _FORCE,
        ),
        run=_run_compare,
    ),
    "panda": _Command(
        help="compare ZD/ZGD with PID/LQR on the Franka Panda (robots extra)",
        description="Run zd.panda_study on the Franka Panda of "
        "example-robot-data (hold, path, payload +1 kg, torque step) and write "
        "panda_<space>.csv, panda_<space>.md and one PNG per scenario. Needs "
        "the robots and tables extras.",
        arguments=(
            ("--out", {"required": True, "help": "output directory"}),
            (
                "--space",
                {
                    "default": "joint",
                    "choices": ("joint", "task"),
                    "help": "outputs: the joint positions or the hand's position "
                    "(default: %(default)s)",
                },
            ),
            (
                "--t-final",
                {
                    "type": _positive,
                    "default": 2.0,
                    "metavar": "S",
                    "help": "horizon of every scenario, s (default: %(default)s)",
                },
            ),
            (
                "--controllers",
                {
                    "type": _names,
                    "default": None,
                    "metavar": "NAMES",
                    "help": "comma-separated subset of ZD,ZGD,PID,LQR (joint) or "
                    "ZD,ZGD,RZD,LQR (task); default all",
                },
            ),
            _FORCE,
        ),
        run=_run_panda,
    ),
}


def _parsers() -> tuple[_Parser, dict[str, _Parser]]:
    """The ``zdcontrol`` parser and its sub-commands' parsers, by name.

    Examples
    --------
    >>> parser, commands = _parsers()
    >>> args = parser.parse_args(["reproduce", "--quick", "--figures", "3,4"])
    >>> args.out, args.figures, args.quick, args.force, args.run is _run_reproduce
    ('zdcontrol-results', '3,4', True, False, True)
    >>> args = parser.parse_args(["compare", "--out", "results", "--quick"])
    >>> args.out, args.quick, args.backend, args.force, args.run is _run_compare
    ('results', True, 'auto', False, True)
    >>> args = parser.parse_args(["panda", "--out", "r", "--controllers", "ZD,LQR"])
    >>> args.space, args.t_final, args.controllers, args.run is _run_panda
    ('joint', 2.0, ['ZD', 'LQR'], True)
    """
    common: dict = {
        "epilog": EXIT_CODES,
        "formatter_class": argparse.RawDescriptionHelpFormatter,
    }
    parser = _Parser(
        prog="zdcontrol",
        description="Zeroing-dynamics tracking control: paper reproduction and "
        "comparative studies (the paper's plants, the Franka Panda).",
        **common,
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    commands = {}
    for name, command in _COMMANDS.items():
        commands[name] = sub.add_parser(
            name, help=command.help, description=command.description, **common
        )
        for flag, options in command.arguments:
            commands[name].add_argument(flag, **options)
        commands[name].set_defaults(run=command.run)
    return parser, commands


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``zdcontrol`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status (:data:`EXIT_CODES`): 0 on success, 2 for a usage
        error or a bad argument (found before anything ran), 1 for a failure
        while running or writing, 130 when interrupted.

    Examples
    --------
    >>> main(["reproduce", "--figures", "9"])
    2
    """
    parser, commands = _parsers()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:
            commands[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as exc:
        return int(exc.code or 0)
    prefix = f"zdcontrol {args.command}: error:"
    try:
        return int(args.run(args))
    except ArgumentError as exc:
        print(f"{prefix} {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (ZDControlError, OSError) as exc:
        print(f"{prefix} {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print(f"zdcontrol {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
