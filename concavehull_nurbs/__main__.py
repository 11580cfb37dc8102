"""``python -m concavehull_nurbs``: the ``concavehull`` command line."""
from __future__ import annotations

import sys

from .cli import run

if __name__ == "__main__":
    sys.exit(run())
