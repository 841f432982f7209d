"""``python -m respira.survey serve …``: the same as ``respira study serve …`` (see :mod:`respira.cli`)."""

import sys

from ..cli import main

raise SystemExit(main(["study", *sys.argv[1:]]))
