"""``python -m icada ...``: the ``icada`` command line (:func:`icada.cli.main`)."""

from __future__ import annotations

import sys

from icada.cli import main

__all__: list[str] = []

if __name__ == "__main__":
    sys.exit(main())
