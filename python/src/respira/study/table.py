"""Table 2's layout (Markdown and CSV), the detail table, and the comparison with the paper.

Table 2 as the paper prints it: one row per state, ``Mean (SD)`` per condition with two
decimals, ``Sig. 2-sd (r)`` with three (p < .0005 prints as 0.000, as SPSS does), and the marks
``*`` (p < α), ``a`` (dependent t-test) and ``b`` (Wilcoxon signed-rank) after the state's name.
"""

from __future__ import annotations

import csv
import io
import math

from .paper import TABLE2
from .stats import Analysis, StateResult

TABLE2_HEADER = ("Variables", "Control Mean (SD)", "Expressive Mean (SD)", "Sig. 2-sd (r)")
MARK = {"t": "a", "wilcoxon": "b", "": ""}


def num(x: float | None, digits: int = 2) -> str:
    """``x`` with ``digits`` decimals; "–" when missing or not finite."""
    if x is None or not math.isfinite(x):
        return "–"
    text = f"{x:.{digits}f}"
    return "0." + "0" * digits if text == "-0." + "0" * digits else text


def _name(state: str) -> str:
    return state.capitalize()


def noted(res: StateResult) -> bool:
    """Whether the state's row needs the note ``c``: no test, or not the test it was chosen for."""
    return res.test == "" or res.reason.startswith("every difference is the same")


def marks(res: StateResult, alpha: float) -> str:
    return ("*" if res.significant(alpha) else "") + MARK[res.test] + ("c" if noted(res) else "")


def state_notes(analysis: Analysis) -> list[str]:
    """One line per state marked ``c``: why it has no test, or why the Wilcoxon test."""
    return [f"{_name(r.state)}: {r.reason}." for r in analysis.results if noted(r)]


def common_n(analysis: Analysis) -> int | None:
    """The n shared by every state, or None when incomplete pairs make them differ."""
    ns = {r.n for r in analysis.results}
    return ns.pop() if len(ns) == 1 else None


def table2_rows(analysis: Analysis) -> list[tuple[str, str, str, str, str]]:
    """(state name, marks, control, expressive, sig (r)) per state."""
    alpha = analysis.settings.alpha
    n = common_n(analysis)
    rows = []
    for r in analysis.results:
        name = _name(r.state) + ("" if n is not None else f" (n = {r.n})")
        rows.append(
            (
                name,
                marks(r, alpha),
                f"{num(r.control_mean)} ({num(r.control_sd)})",
                f"{num(r.expressive_mean)} ({num(r.expressive_sd)})",
                f"{num(r.p, 3)} ({num(r.r, 3)})",
            )
        )
    return rows


def caption(analysis: Analysis) -> str:
    n = common_n(analysis)
    size = f"N = {n}" if n is not None else f"N = {analysis.participants} participants; n per state as shown"
    label = f" (preset set {analysis.presets})" if analysis.labelled else ""
    return (
        f"Table 2{label}. Descriptive statistics, statistical significance and effect sizes for all the "
        f"affective states ({size}; {analysis.source})."
    )


def footnotes(analysis: Analysis) -> list[str]:
    s = analysis.settings
    n_text = {
        "pairs": "N = the pairs tested",
        "nonzero": "N = the pairs with a non-zero difference",
        "observations": "N = 2 × the pairs tested",
    }[s.n_for_r]
    return [
        f"*Significant difference, p < {s.alpha:g} (two-sided, not adjusted; Holm-adjusted p in the "
        f"detail table).",
        "aDependent t-test used to calculate significance; r = √(t²/(t²+df)).",
        f"bWilcoxon Signed Ranks test used to calculate significance; r = |Z|/√N, {n_text}.",
    ] + (["c" + " ".join(state_notes(analysis))] if state_notes(analysis) else [])


def markdown(analysis: Analysis) -> str:
    """Table 2 in Markdown (marks as ``<sup>``, as in the paper)."""
    lines = [f"**{caption(analysis)}**", "", "| " + " | ".join(TABLE2_HEADER) + " |", "|---|---:|---:|---:|"]
    for name, mk, c, e, sig in table2_rows(analysis):
        lines.append(f"| {name}{f'<sup>{mk}</sup>' if mk else ''} | {c} | {e} | {sig} |")
    lines.append("")
    for note in footnotes(analysis):
        lines.append(f"<sup>{note[0]}</sup>{note[1:]}  ")
    return "\n".join(lines).rstrip() + "\n"


def table2_csv(analysis: Analysis) -> str:
    """Table 2 in CSV: the four printed columns, marks after the name (``Excitement *a``)."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(TABLE2_HEADER)
    for name, mk, c, e, sig in table2_rows(analysis):
        w.writerow((f"{name} {mk}".rstrip(), c, e, sig))
    return out.getvalue()


RESULT_COLUMNS = (
    "state",
    "n",
    "control_mean",
    "control_sd",
    "expressive_mean",
    "expressive_sd",
    "control_ks_d",
    "control_ks_p",
    "control_ks_p_uncorrected",
    "control_sw_w",
    "control_sw_p",
    "expressive_ks_d",
    "expressive_ks_p",
    "expressive_ks_p_uncorrected",
    "expressive_sw_w",
    "expressive_sw_p",
    "test",
    "reason",
    "t",
    "df",
    "t_p",
    "t_r",
    "wilcoxon_z",
    "wilcoxon_p",
    "wilcoxon_r",
    "wilcoxon_r_n",
    "t_plus",
    "t_minus",
    "n_nonzero",
    "n_zero",
    "p",
    "p_holm",
    "r",
    "significant",
    "diff_mean",
    "diff_sd",
    "diff_ci95_low",
    "diff_ci95_high",
    "dz",
    "n_for_power",
    "paper_test",
    "paper_p",
    "paper_r",
)


def results_rows(analysis: Analysis) -> list[dict[str, object]]:
    rows = []
    for r in analysis.results:
        nc, ne, t, w = r.control_normality, r.expressive_normality, r.ttest, r.wilcoxon
        paper = TABLE2[r.state]
        rows.append(
            {
                "state": r.state,
                "n": r.n,
                "control_mean": r.control_mean,
                "control_sd": r.control_sd,
                "expressive_mean": r.expressive_mean,
                "expressive_sd": r.expressive_sd,
                "control_ks_d": nc.ks_d,
                "control_ks_p": nc.ks_p,
                "control_ks_p_uncorrected": nc.ks_p_uncorrected,
                "control_sw_w": nc.sw_w,
                "control_sw_p": nc.sw_p,
                "expressive_ks_d": ne.ks_d,
                "expressive_ks_p": ne.ks_p,
                "expressive_ks_p_uncorrected": ne.ks_p_uncorrected,
                "expressive_sw_w": ne.sw_w,
                "expressive_sw_p": ne.sw_p,
                "test": r.test,
                "reason": r.reason,
                "t": t.t,
                "df": t.df,
                "t_p": t.p,
                "t_r": t.r,
                "wilcoxon_z": w.z,
                "wilcoxon_p": w.p,
                "wilcoxon_r": w.r,
                "wilcoxon_r_n": w.r_n,
                "t_plus": w.t_plus,
                "t_minus": w.t_minus,
                "n_nonzero": w.n_nonzero,
                "n_zero": w.n_zero,
                "p": r.p,
                "p_holm": r.p_holm,
                "r": r.r,
                "significant": r.significant(analysis.settings.alpha),
                "diff_mean": r.diff_mean,
                "diff_sd": r.diff_sd,
                "diff_ci95_low": t.ci_low,
                "diff_ci95_high": t.ci_high,
                "dz": r.dz,
                "n_for_power": "" if r.n_for_power is None else r.n_for_power,
                "paper_test": paper.test,
                "paper_p": paper.p,
                "paper_r": paper.r,
            }
        )
    return rows


def results_csv(analysis: Analysis) -> str:
    """Every number of the analysis, full precision (``repr`` of the double; NaN left empty)."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(RESULT_COLUMNS)
    for row in results_rows(analysis):
        cells = []
        for c in RESULT_COLUMNS:
            v = row[c]
            if isinstance(v, float):
                v = "" if not math.isfinite(v) else repr(v)
            elif isinstance(v, bool):
                v = "true" if v else "false"
            cells.append(v)
        w.writerow(cells)
    return out.getvalue()


def _p_ks(p: float) -> str:
    """A Lilliefors p as SPSS prints it: ".200" marked as a lower bound above .200."""
    if not math.isfinite(p):
        return "–"
    return "≥ 0.200" if p >= 0.2 else num(p, 3)


def detail_rows(analysis: Analysis) -> list[list[str]]:
    power = f"n for {analysis.settings.power:.0%} power"
    head = [
        "State",
        "n",
        "Test",
        "Why",
        "K-S D (p) control",
        "K-S D (p) expressive",
        "S-W W (p) control",
        "S-W W (p) expressive",
        "t (df)",
        "Z",
        "T+ / T−",
        "zeros",
        "p",
        "Holm p",
        "r (N)",
        "Δ mean [95 % CI]",
        "dz",
        power,
    ]
    rows = [head]
    for r in analysis.results:
        nc, ne, t, w = r.control_normality, r.expressive_normality, r.ttest, r.wilcoxon
        r_n = f"{t.df} df" if r.test == "t" else f"N = {w.r_n}" if r.test == "wilcoxon" else ""
        rows.append(
            [
                _name(r.state),
                str(r.n),
                {"t": "t-test (a)", "wilcoxon": "Wilcoxon (b)", "": "–"}[r.test],
                r.reason,
                f"{num(nc.ks_d, 3)} ({_p_ks(nc.ks_p)})",
                f"{num(ne.ks_d, 3)} ({_p_ks(ne.ks_p)})",
                f"{num(nc.sw_w, 3)} ({num(nc.sw_p, 3)})",
                f"{num(ne.sw_w, 3)} ({num(ne.sw_p, 3)})",
                f"{num(t.t, 3)} ({t.df})",
                num(w.z, 3),
                f"{num(w.t_plus, 1)} / {num(w.t_minus, 1)}",
                str(w.n_zero),
                num(r.p, 3),
                num(r.p_holm, 3),
                f"{num(r.r, 3)} ({r_n})",
                f"{num(r.diff_mean)} [{num(t.ci_low)}, {num(t.ci_high)}]",
                num(r.dz, 3),
                "∞" if r.n_for_power is None else str(r.n_for_power),
            ]
        )
    return rows


def comparison_rows(analysis: Analysis) -> list[list[str]]:
    """Published Table 2 next to this analysis, per state."""
    alpha = analysis.settings.alpha
    rows = [
        [
            "State",
            "Control paper",
            "Control here",
            "Expressive paper",
            "Expressive here",
            "Sig. (r) paper",
            "Sig. (r) here",
            "Marks paper",
            "Marks here",
        ]
    ]
    for r in analysis.results:
        p = TABLE2[r.state]
        paper_marks = ("*" if p.significant else "") + MARK[p.test]
        rows.append(
            [
                _name(r.state),
                f"{p.control_mean:.2f} ({p.control_sd:.2f})",
                f"{num(r.control_mean)} ({num(r.control_sd)})",
                f"{p.expressive_mean:.2f} ({p.expressive_sd:.2f})",
                f"{num(r.expressive_mean)} ({num(r.expressive_sd)})",
                f"{p.p:.3f} ({p.r:.3f})",
                f"{num(r.p, 3)} ({num(r.r, 3)})",
                paper_marks,
                marks(r, alpha),
            ]
        )
    return rows


def markdown_grid(rows: list[list[str]]) -> str:
    out = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
    out += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in rows[1:]]
    return "\n".join(out) + "\n"


def markdown_report(analysis: Analysis) -> str:
    """Table 2, then the detail table and the comparison with the published table."""
    return (
        markdown(analysis)
        + "\n**Details** (difference = expressive − control).\n\n"
        + markdown_grid(detail_rows(analysis))
        + "\n**Compared with the paper's Table 2.**\n\n"
        + markdown_grid(comparison_rows(analysis))
    )


def warnings_text(analysis: Analysis) -> list[str]:
    """What ``respira study analyze`` says on stderr besides incomplete pairs: each state marked
    ``c`` (no test, or the Wilcoxon test for want of variance), and one line when Shapiro–Wilk's
    p is scipy's approximation (n > 5000) instead of its warning per condition."""
    out = [f"{r.state}: {r.reason}" for r in analysis.results if noted(r)]
    big = [
        nm.n
        for r in analysis.results
        for nm in (r.control_normality, r.expressive_normality)
        if nm.sw_p_approximate
    ]
    if big:
        out.append(
            f"Shapiro–Wilk p is approximate for n > 5000 (scipy) in {len(big)} condition"
            f"{'s' if len(big) != 1 else ''} (n up to {max(big)}); the Lilliefors K-S test decides the test"
            if analysis.settings.normality != "sw"
            else f"Shapiro–Wilk p is approximate for n > 5000 (scipy) in {len(big)} condition"
            f"{'s' if len(big) != 1 else ''} (n up to {max(big)}), and --normality sw decides by it"
        )
    return out


# ----- two preset sets ------------------------------------------------------------------------
SETS_HEADER = (
    "Variables",
    "Mean d {first}",
    "Mean d {second}",
    "Difference",
    "Test",
    "Statistic",
    "Sig. 2-sd (r)",
    "N",
)
SETS_MARK = {"t": "a", "wilcoxon": "b", "welch": "w", "mann-whitney": "u", "": ""}
SETS_TEST = {
    "t": "paired t",
    "wilcoxon": "Wilcoxon",
    "welch": "Welch t",
    "mann-whitney": "Mann–Whitney",
    "": "–",
}


def sets_noted(res) -> bool:
    """Whether a comparison row needs the note ``c``: no test, or a rank test for want of variance."""
    return res.test == "" or res.reason.startswith("every difference is the same")


def sets_marks(res, alpha: float) -> str:
    return ("*" if res.significant(alpha) else "") + SETS_MARK[res.test] + ("c" if sets_noted(res) else "")


def sets_statistic(res) -> str:
    """``t(40) = 2.31`` (Welch's df with one decimal), ``Z = 2.31``, or "–"."""
    if res.test in ("t", "welch"):
        df = f"{res.df:.0f}" if res.test == "t" else f"{res.df:.1f}"
        return f"t({df}) = {num(res.statistic)}"
    if res.test in ("wilcoxon", "mann-whitney"):
        return f"Z = {num(res.statistic)}"
    return "–"


def sets_n(res) -> str:
    return str(res.n_first) if res.design == "within" else f"{res.n_first} + {res.n_second}"


def sets_header(comparison) -> tuple[str, ...]:
    return tuple(h.format(first=comparison.first, second=comparison.second) for h in SETS_HEADER)


def sets_rows(comparison) -> list[tuple[str, ...]]:
    """(state name, marks, mean d first, mean d second, difference, test, statistic, sig (r), N)."""
    alpha = comparison.settings.alpha
    return [
        (
            _name(r.state),
            sets_marks(r, alpha),
            num(r.first_mean),
            num(r.second_mean),
            num(r.difference),
            SETS_TEST[r.test],
            sets_statistic(r),
            f"{num(r.p, 3)} ({num(r.r, 3)})",
            sets_n(r),
        )
        for r in comparison.results
    ]


def sets_caption(comparison) -> str:
    c = comparison
    if c.design == "within":
        who = f"within subjects: {c.in_both} participants rated both sets"
        if c.left_out:
            who += f", {c.left_out} rated one only and are left out"
    else:
        who = f"between subjects: {c.only_first} participants rated {c.first}, {c.only_second} {c.second}"
    return (
        f"Table 3. The preset sets compared per state: the effect d = expressive − control of "
        f"{c.second} against that of {c.first} ({who}; {c.source})."
    )


def sets_footnotes(comparison) -> list[str]:
    c, s = comparison, comparison.settings
    n_text = {
        "pairs": "N = the pairs tested",
        "nonzero": "N = the pairs with a non-zero difference",
        "observations": "N = 2 × the pairs tested",
    }[s.n_for_r]
    notes = [
        f"Mean d: the mean of expressive − control per participant; Difference = mean d {c.second} − "
        f"mean d {c.first}; N: "
        + (
            "the participants with both ratings of the state in both sets."
            if c.design == "within"
            else f"the participants with both ratings of the state, {c.first} + {c.second}."
        ),
        f"*Significant difference, p < {s.alpha:g} (two-sided, not adjusted; Holm-adjusted p in "
        f"comparison.csv).",
    ]
    if c.design == "within":
        notes += [
            f"aDependent t-test of d {c.second} − d {c.first}; r = √(t²/(t²+df)).",
            f"bWilcoxon Signed Ranks test of d {c.second} − d {c.first} (normality of those differences "
            f"rejected); r = |Z|/√N, {n_text}.",
        ]
    else:
        notes += [
            "wWelch's t-test of the two samples of d; r = √(t²/(t²+df)) with Welch's df.",
            "uMann–Whitney U test of the two samples of d (normality rejected, or not computable, in a "
            "set); r = |Z|/√N, "
            "N = both sets' participants.",
        ]
    why = [f"{_name(r.state)}: {r.reason}." for r in c.results if sets_noted(r)]
    return notes + (["c" + " ".join(why)] if why else [])


def sets_markdown(comparison) -> str:
    """Table 3 (the comparison) in Markdown."""
    head = sets_header(comparison)
    lines = [
        f"**{sets_caption(comparison)}**",
        "",
        "| " + " | ".join(head) + " |",
        "|---|" + "---:|" * (len(head) - 1),
    ]
    for name, mk, *cells in sets_rows(comparison):
        lines.append(f"| {name}{f'<sup>{mk}</sup>' if mk else ''} | " + " | ".join(cells) + " |")
    lines.append("")
    for note in sets_footnotes(comparison):
        if note[0] in "*abwuc" and not note.startswith("Mean"):
            lines.append(f"<sup>{note[0]}</sup>{note[1:]}  ")
        else:
            lines.append(f"{note}  ")
    return "\n".join(lines).rstrip() + "\n"


SETS_COLUMNS = (
    "state",
    "design",
    "first",
    "second",
    "n_first",
    "n_second",
    "first_mean_d",
    "second_mean_d",
    "difference",
    "test",
    "reason",
    "statistic",
    "df",
    "p",
    "p_holm",
    "r",
    "r_n",
    "u",
    "significant",
    "normality_a_ks_d",
    "normality_a_ks_p",
    "normality_a_sw_w",
    "normality_a_sw_p",
    "normality_b_ks_d",
    "normality_b_ks_p",
    "normality_b_sw_w",
    "normality_b_sw_p",
)


def _cell(v: object) -> object:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "" if not math.isfinite(v) else repr(v)
    return v


def sets_csv(comparison) -> str:
    """Every number of the comparison at full precision (``repr``; NaN empty). normality_a: of the
    paired differences (within) or of the first set's d (between); normality_b: the second set's."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(SETS_COLUMNS)
    alpha = comparison.settings.alpha
    for r in comparison.results:
        nms = list(r.normality) + [None] * (2 - len(r.normality))
        norm_cells = []
        for nm in nms:
            norm_cells += [math.nan] * 4 if nm is None else [nm.ks_d, nm.ks_p, nm.sw_w, nm.sw_p]
        row = [
            r.state,
            r.design,
            comparison.first,
            comparison.second,
            r.n_first,
            r.n_second,
            r.first_mean,
            r.second_mean,
            r.difference,
            r.test,
            r.reason,
            r.statistic,
            r.df,
            r.p,
            r.p_holm,
            r.r,
            r.r_n if r.r_n else "",
            r.u,
            r.significant(alpha),
            *norm_cells,
        ]
        w.writerow([_cell(v) for v in row])
    return out.getvalue()


def sets_warnings(comparison) -> list[str]:
    """The comparison's stderr lines: participants left out, states without a test."""
    c = comparison
    out = []
    if c.mixed:
        parts = []
        if c.only_first:
            parts.append(f"{c.only_first} rated only {c.first}")
        if c.only_second:
            parts.append(f"{c.only_second} rated only {c.second}")
        out.append(
            f"comparison: within subjects on the {c.in_both} participants who rated both sets; "
            f"{c.left_out} left out ({', '.join(parts)})"
        )
    out += [f"comparison, {r.state}: {r.reason}" for r in c.results if sets_noted(r)]
    return out


def sets_analysis_markdown(sets_analysis) -> str:
    """What ``analyze`` prints: Table 2 (each set's, labelled), then Table 3 for two sets."""
    if sets_analysis.single is not None:
        return markdown(sets_analysis.single)
    parts = [markdown(a) for a in sets_analysis.sets]
    if sets_analysis.comparison is not None:
        parts.append(sets_markdown(sets_analysis.comparison))
    return "\n".join(parts)


def sets_analysis_warnings(sets_analysis) -> list[str]:
    if sets_analysis.single is not None:
        return warnings_text(sets_analysis.single)
    out = [f"{a.presets}: {line}" for a in sets_analysis.sets for line in warnings_text(a)]
    if sets_analysis.comparison is not None:
        out += sets_warnings(sets_analysis.comparison)
    return out


def _prefixed_csv(texts: list[tuple[str, str]], column: str) -> str:
    """CSV texts of the same header joined, with a first column naming each one's set."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    for k, (presets, text) in enumerate(texts):
        rows = list(csv.reader(io.StringIO(text)))
        if k == 0:
            w.writerow([column, *rows[0]])
        for row in rows[1:]:
            w.writerow([presets, *row])
    return out.getvalue()


def sets_table2_csv(sets_analysis) -> str:
    if sets_analysis.single is not None:
        return table2_csv(sets_analysis.single)
    return _prefixed_csv([(a.presets, table2_csv(a)) for a in sets_analysis.sets], "Presets")


def sets_results_csv(sets_analysis) -> str:
    if sets_analysis.single is not None:
        return results_csv(sets_analysis.single)
    return _prefixed_csv([(a.presets, results_csv(a)) for a in sets_analysis.sets], "presets")


def sets_markdown_report(sets_analysis) -> str:
    if sets_analysis.single is not None:
        return markdown_report(sets_analysis.single)
    parts = [markdown_report(a) for a in sets_analysis.sets]
    if sets_analysis.comparison is not None:
        parts.append(sets_markdown(sets_analysis.comparison))
    return "\n".join(parts)
