"""The study's analysis: the survey's ratings, the per-state tests of Table 2, simulated data,
tables, plots and the HTML report (docs/analysis.md explains every statistical decision).

    from respira import study
    data = study.load("ratings.csv")            # validated; study.DataError lists the problems
    analysis = study.analyze(data)               # 14 StateResults, paper order
    print(study.table.markdown(analysis))        # Table 2
    study.simulate.simulate(41, seed=0)          # ratings like the paper's (population effects)
    both = study.analyze_sets(data)              # Table 2 per preset set; with two, .comparison

Modules: ``data`` (CSV format), ``stats`` (tests), ``compare`` (two preset sets per state),
``table`` (Table 2 and 3 layout), ``report`` (plots, HTML), ``simulate``, ``paper`` (the
published Table 2); the commands are in
:mod:`respira.cli.study`. The heavy imports (scipy, statsmodels, matplotlib) happen on first use.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "load": ("data", "load"),
    "DataError": ("data", "DataError"),
    "StudyData": ("data", "StudyData"),
    "analyze": ("stats", "analyze"),
    "analyze_sets": ("stats", "analyze_sets"),
    "SetsAnalysis": ("stats", "SetsAnalysis"),
    "Settings": ("stats", "Settings"),
    "Analysis": ("stats", "Analysis"),
    "TABLE2": ("paper", "TABLE2"),
}
_MODULES = ("compare", "data", "paper", "report", "simulate", "stats", "table")

__all__ = sorted(_EXPORTS) + list(_MODULES)


def __getattr__(name: str):
    if name in _EXPORTS:
        module, attr = _EXPORTS[name]
        return getattr(importlib.import_module(f".{module}", __name__), attr)
    if name in _MODULES:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
