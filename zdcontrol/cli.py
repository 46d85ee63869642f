"""The ``zdcontrol`` console entry point (also ``python -m zdcontrol``).

The command line belongs to the paper's application and lives in
:mod:`zdcontrol.paper.cli`; this module is the entry point only, the one
module outside :mod:`zdcontrol.paper` that imports it.
"""

from __future__ import annotations

import sys

from .paper.cli import main

__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main())
