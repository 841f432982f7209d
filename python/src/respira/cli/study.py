"""``respira study``: the perception study. Analyse the survey's ratings or simulate a data set
like the paper's (the ``study`` extra); ``serve``, ``export`` and ``placeholders`` come from
:mod:`respira.cli.survey`, ``render`` and ``verify`` from :mod:`respira.cli.render`.

    respira study analyze DATA.csv [-o DIR] [--test auto|paper|t|wilcoxon]
                          [--normality ks|ks-uncorrected|sw] [--alpha A] [--power P]
                          [--wilcoxon-n pairs|nonzero|observations] [--lilliefors-p approx|table]
                          [--require-complete]
    respira study simulate --participants N [--seed S] [-o FILE.csv]
                           [--presets SET[,SET]] [--design within|between]
    respira study simulate --parameters

``analyze`` prints Table 2 (Markdown) and, with ``-o``, writes table2.md, table2.csv,
results.csv, report.md, report.html and plots/*.png into DIR. A file of two preset sets gets
Table 2 per set and Table 3, the second set against the first per state (comparison.csv with
``-o``). Bad data gets a message naming the file, line and value.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..library import DEFAULT_PRESETS, PRESET_SETS
from . import render, survey
from .runner import CliError, Parser, command


def _fraction(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} {text!r} is not a number") from None
        if not 0.0 < value < 1.0:
            raise argparse.ArgumentTypeError(f"{name} {text!r} is not between 0 and 1 (exclusive)")
        return value

    return parse


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not at least 1")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is negative")
    return value


def _preset_list(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(","))
    for name in names:
        if name not in PRESET_SETS:
            raise argparse.ArgumentTypeError(f"unknown preset set {name!r} (one of {', '.join(PRESET_SETS)})")
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"{text!r} names a set twice")
    return names


def cmd_analyze(args: argparse.Namespace) -> int:
    from ..study import data, stats, table

    out = Path(args.output) if args.output else None
    if out is not None and out.exists() and not out.is_dir():
        raise CliError(f"-o: {str(out)!r} exists and is not a folder")
    study = data.load(args.data, require_complete=args.require_complete)
    settings = stats.Settings(
        test=args.test,
        normality=args.normality,
        alpha=args.alpha,
        n_for_r=args.wilcoxon_n,
        lilliefors_p=args.lilliefors_p,
        power=args.power,
    )
    analysis = stats.analyze_sets(study, settings)
    several = analysis.single is None
    for inc in analysis.incomplete:
        of_set = f" ({inc.presets})" if several else ""
        print(
            f"respira study: {args.data} line {inc.line}: participant {inc.participant!r} rated only the "
            f"{inc.present} condition of {inc.state}{of_set}; left out of that state's test",
            file=sys.stderr,
        )
    for line in table.sets_analysis_warnings(analysis):  # too few pairs, no variance, large n, …
        print(f"respira study: {line}", file=sys.stderr)
    sys.stdout.write(table.sets_analysis_markdown(analysis))
    if out is not None:
        from ..study import report

        for path in report.write_outputs(analysis, out):
            print(path, file=sys.stderr)
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from ..study import data, simulate

    if args.parameters:
        if args.participants is not None:
            raise CliError("simulate: give --participants N or --parameters, not both")
        sys.stdout.write(simulate.parameters_table())
        return 0
    if args.participants is None:
        raise CliError("simulate: --participants N is required")
    presets = tuple(args.presets) if args.presets else (DEFAULT_PRESETS,)
    if args.design is not None and len(presets) < 2:
        raise CliError("simulate: --design needs two preset sets (--presets paper2010,respira2026)")
    rows = simulate.simulate(args.participants, args.seed, presets, args.design or "within")
    with_column = True if args.presets else None  # without --presets: the file as it always was
    if args.output:
        out = Path(args.output)
        if not out.parent.is_dir():
            raise CliError(f"-o: the folder {str(out.parent)!r} does not exist")
        with open(out, "w", encoding="utf-8", newline="") as f:
            data.write(rows, f, with_column)
        print(out, file=sys.stderr)
    else:
        data.write(rows, sys.stdout, with_column)
    return 0


def register(top: argparse._SubParsersAction) -> None:
    """``respira study analyze|simulate|serve|export|placeholders|render|verify``."""
    p = top.add_parser(
        "study",
        help="the perception study: render and verify the stimuli, serve the survey, "
        "export ratings, simulate data, analyze (Table 2)",
        description="The study of the paper: its stimuli, the online survey, the analysis.",
    )
    sub = p.add_subparsers(dest="action", required=True, parser_class=Parser, metavar="COMMAND")
    survey.register_study(sub)
    render.register_study(sub)
    a = command(
        sub,
        "analyze",
        cmd_analyze,
        extra="study",
        help="Table 2 from the survey's ratings CSV (+ report with -o)",
        description="Per state: mean (SD) per condition, normality (Lilliefors K-S, "
        "Shapiro-Wilk), the dependent t-test or the SPSS-like Wilcoxon signed-rank test, "
        "two-sided p, Holm-adjusted p, Rosenthal's r, 95 % CI of the mean difference, "
        "participants needed for the power target. A file of two preset sets (column presets) "
        "gets Table 2 per set and Table 3: per state the second set's effect against the first's "
        "(within subjects: paired t / Wilcoxon on the paired differences; between: Welch / "
        "Mann-Whitney). See docs/analysis.md.",
    )
    a.add_argument("data", metavar="DATA.csv", help="ratings in the long format (docs/study-data.md)")
    a.add_argument("-o", "--output", metavar="DIR", help="write tables, plots and report.html here")
    a.add_argument(
        "--test",
        choices=("auto", "paper", "t", "wilcoxon"),
        default="auto",
        help="auto: t-test where both conditions pass the normality test, else Wilcoxon "
        "(the paper's rule; default); paper: Table 2's choice per state; t / wilcoxon: for all",
    )
    a.add_argument(
        "--normality",
        choices=("ks", "ks-uncorrected", "sw"),
        default="ks",
        help="the normality test of --test auto: Lilliefors K-S (default), K-S without the "
        "Lilliefors correction (SPSS NPAR TESTS before 21.0.0.1), Shapiro-Wilk",
    )
    a.add_argument(
        "--alpha",
        type=_fraction("--alpha"),
        default=0.05,
        help="significance level of the normality decision, the * and the power analysis (0.05)",
    )
    a.add_argument("--power", type=_fraction("--power"), default=0.8, help="power target (0.8)")
    a.add_argument(
        "--wilcoxon-n",
        choices=("pairs", "nonzero", "observations"),
        default="pairs",
        help="N in r = |Z|/sqrt(N): the pairs tested (default), the non-zero differences, "
        "or all observations (2 x pairs)",
    )
    a.add_argument(
        "--lilliefors-p",
        choices=("approx", "table"),
        default="approx",
        help="statsmodels' Lilliefors p: Dallal-Wilkinson formula below 0.1 (SPSS-like, "
        "default) or its simulated table throughout",
    )
    a.add_argument(
        "--require-complete",
        action="store_true",
        help="make a participant who rated only one condition of a state an error",
    )

    s = command(
        sub,
        "simulate",
        cmd_simulate,
        extra="study",
        help="a data set whose population effects match Table 2 (CSV)",
        description="Simulated ratings in the survey's long format: per state a latent "
        "bivariate normal, rounded and clipped to 1-10, calibrated so that the population "
        "means, SDs and effect sizes match the paper's Table 2. State and condition order "
        "are randomised per participant (column position).",
    )
    s.add_argument("--participants", type=_count, metavar="N", help="participants to simulate")
    s.add_argument("--seed", type=_seed, default=0, metavar="S", help="random seed (0)")
    s.add_argument("-o", "--output", metavar="FILE.csv", help="write here instead of stdout")
    s.add_argument(
        "--parameters", action="store_true", help="print the calibrated population parameters instead of data"
    )
    s.add_argument(
        "--presets",
        type=_preset_list,
        metavar="SET[,SET]",
        help=f"the preset sets rated, comma-separated ({', '.join(PRESET_SETS)}; default "
        f"{DEFAULT_PRESETS} alone, without the presets column); the second set's effects are a "
        "made-up model (docs/analysis.md)",
    )
    s.add_argument(
        "--design",
        choices=("within", "between"),
        help="with two sets: every participant rates both (within, the default) or one each, "
        "alternating (between)",
    )
