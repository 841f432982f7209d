"""``python -m respira.render …``: the same as ``respira study render|verify …`` (see :mod:`respira.cli`)."""

import sys

from ..cli import main

raise SystemExit(main(["study", *sys.argv[1:]]))
