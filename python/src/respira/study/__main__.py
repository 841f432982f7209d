"""``python -m respira.study …``: the same as ``respira study …`` (see :mod:`respira.cli`)."""

import sys

from ..cli import main

raise SystemExit(main(["study", *sys.argv[1:]]))
