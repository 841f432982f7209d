"""``python -m respira.avatar …``: the same as ``respira avatar …`` (see :mod:`respira.cli`)."""

import sys

from ..cli import main

raise SystemExit(main(["avatar", *sys.argv[1:]]))
