"""The ``zdcontrol`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

__all__ = ["main"]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="zdcontrol",
        description="Zeroing-dynamics tracking control: paper reproduction and "
        "comparative studies.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    from .reproduce import add_arguments as add_reproduce

    add_reproduce(sub.add_parser("reproduce", help="reproduce the paper's Figures 3-8"))
    from .study import add_arguments as add_compare

    add_compare(
        sub.add_parser("compare", help="compare ZD/ZGD/GD/PID/LQR over scenarios")
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``zdcontrol`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 on success, 2 on bad arguments, 1 on failure.
    """
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except (OSError, ValueError) as exc:
        print(f"zdcontrol {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
