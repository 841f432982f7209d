"""``python -m respira.viewer …``: the same as ``respira view …`` (see :mod:`respira.cli`)."""

import sys

from ..cli import main

raise SystemExit(main(["view", *sys.argv[1:]]))
