"""The ``respira`` command line: one runner (:mod:`.runner`), one module per command group —
:mod:`.patterns` (``affects``, ``curve``, ``plot``), :mod:`.view`, :mod:`.render` (``render``,
``study render|verify``), :mod:`.avatar`, :mod:`.study` (``study …``) with :mod:`.survey`
(``study serve|export|placeholders``)."""

from .runner import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, CliError, main

__all__ = ["EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_OK", "EXIT_USAGE", "CliError", "main"]
