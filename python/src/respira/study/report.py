"""Plots of each state's paired ratings and the self-contained HTML report.

Each state's figure has two panels: a slopegraph (one line per distinct control → expressive
pair of ratings, its width growing with the number of participants who gave it; blue when the
expressive rating is higher, vermilion when lower, grey when equal; the condition means with
their 95 % CIs in black) and the histogram of the differences that the tests compare with 0.
``all.png`` puts the 14 slopegraphs side by side. Colours are the Okabe–Ito palette.
"""

from __future__ import annotations

import base64
import hashlib
import html
import math
import platform
from collections import Counter
from pathlib import Path

import numpy as np
from matplotlib import patheffects
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from scipy import stats

from . import table
from .stats import Analysis, SetsAnalysis, StateResult

UP, DOWN, SAME = "#0072B2", "#D55E00", "#8C8C8C"
DPI = 110


def _p_text(p: float) -> str:
    return "p < .001" if p < 0.001 else f"p = {p:.3f}".replace("0.", ".", 1)


def test_text(res: StateResult) -> str:
    """A one-line summary of the reported test: statistic, p, r and n."""
    if res.test == "t":
        return f"t({res.ttest.df}) = {res.ttest.t:.2f}, {_p_text(res.p)}, r = {res.r:.3f} (n = {res.n})"
    if res.test == "wilcoxon":
        w = res.wilcoxon
        return f"Wilcoxon Z = {w.z:.2f}, {_p_text(res.p)}, r = {res.r:.3f} (n = {res.n}, N for r = {w.r_n})"
    return f"no test ({res.reason}; n = {res.n})"


def _mean_ci(x: np.ndarray) -> tuple[float, float]:
    if len(x) < 2:
        return float(np.mean(x)) if len(x) else math.nan, math.nan
    return float(np.mean(x)), float(stats.sem(x) * stats.t.ppf(0.975, len(x) - 1))


def _slopegraph(ax, res: StateResult, compact: bool = False) -> None:
    pairs = Counter(zip(res.control.tolist(), res.expressive.tolist(), strict=True))
    kmax = max(pairs.values(), default=1)
    ordered = sorted(pairs.items(), key=lambda item: item[1])  # the most given drawn last
    ax.add_collection(  # one artist for all the pairs: 100 Line2D artists cost more than drawing them
        LineCollection(
            [[(0.1, c), (0.9, e)] for (c, e), _ in ordered],
            colors=[UP if e > c else DOWN if e < c else SAME for (c, e), _ in ordered],
            linewidths=[0.5 + (4.0 if compact else 6.0) * k / kmax for _, k in ordered],
            alpha=0.5,
            capstyle="round",
            zorder=2,
        )
    )
    for x, values in ((0.1, res.control), (0.9, res.expressive)):
        counts = Counter(values.tolist())
        if counts:
            cmax = max(counts.values())
            ax.scatter(
                [x] * len(counts),
                list(counts),
                s=[8 + 90 * v / cmax for v in counts.values()],
                color="#333333",
                zorder=3,
                linewidths=0,
            )
    means = []
    for x, values in ((-0.12, res.control), (1.12, res.expressive)):
        m, h = _mean_ci(values)
        means.append(m)
        if math.isfinite(m):
            ax.errorbar(
                [x],
                [m],
                yerr=[[h if math.isfinite(h) else 0]],
                fmt="D",
                color="black",
                ms=4 if compact else 6,
                capsize=3,
                lw=1.4,
                zorder=5,
            )
    if all(math.isfinite(m) for m in means):  # the change of the mean, drawn over the pairs
        ax.plot(
            [-0.12, 1.12],
            means,
            color="black",
            lw=2.0,
            zorder=4,
            path_effects=[patheffects.withStroke(linewidth=4.5, foreground="white")],
        )
    ax.set_xlim(-0.3, 1.3)
    ax.set_ylim(0.5, 10.5)
    ax.set_xticks([0.1, 0.9], ["control", "expressive"])
    ax.set_yticks(range(1, 11))
    ax.grid(axis="y", color="#e5e5e5", lw=0.8, zorder=0)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def plot_state(res: StateResult, path: Path, layout: list | None = None) -> Path:
    """The two-panel figure of one state (PNG).

    layout: a list. Empty, the figure is laid out by matplotlib's constrained layout and the
    axes' positions are appended to it; filled, the figure takes those positions instead (the
    14 figures share one layout: solving it once halves what they cost, docs/analysis.md).
    """
    fixed = bool(layout)
    fig = Figure(figsize=(9.0, 4.4), dpi=DPI, layout=None if fixed else "constrained")
    left, right = fig.subplots(1, 2, width_ratios=[1.0, 1.25])
    if fixed:
        left.set_position(layout[0])
        right.set_position(layout[1])
    _slopegraph(left, res)
    left.set_ylabel("rating (1 = not at all … 10 = perfectly)")
    d = res.expressive.astype(int) - res.control.astype(int)
    up, down = int(np.sum(d > 0)), int(np.sum(d < 0))
    same = len(d) - up - down
    left.set_title(f"paired ratings: {up} higher, {down} lower, {same} equal", fontsize=10)
    left.plot([], [], color=UP, lw=3, label="expressive higher")
    left.plot([], [], color=DOWN, lw=3, label="expressive lower")
    left.plot([], [], color=SAME, lw=3, label="equal")
    left.errorbar([], [], yerr=[], fmt="D-", color="black", label="means (95 % CI) and their change")
    left.legend(loc="lower center", bbox_to_anchor=(0.5, -0.32), ncol=2, fontsize=8, frameon=False)
    values = np.arange(-9, 10)
    counts = np.array([np.sum(d == v) for v in values])
    right.bar(
        values, counts, width=0.8, zorder=2, color=[UP if v > 0 else DOWN if v < 0 else SAME for v in values]
    )
    m, h = _mean_ci(d.astype(float))
    if math.isfinite(m):
        top = max(counts.max(), 1)
        if math.isfinite(h):
            right.axvspan(m - h, m + h, color="black", alpha=0.08, zorder=1)
        right.axvline(m, color="black", lw=1.4, zorder=3)
        right.text(
            m,
            top * 1.04,
            f" mean {m:+.2f}".replace("-", "−"),
            ha="left",
            va="bottom",
            fontsize=9,
            bbox={"facecolor": "white", "edgecolor": "none", "pad": 1.0},
        )
        right.set_ylim(0, top * 1.15)
    right.axvline(0, color="#555555", lw=0.8, ls=":", zorder=3)
    lo = min(-3, int(d.min()) - 1) if len(d) else -3
    hi = max(3, int(d.max()) + 1) if len(d) else 3
    right.set_xlim(lo - 0.5, hi + 0.5)
    right.set_xticks(range(lo, hi + 1))
    right.set_xlabel("difference: expressive − control")
    right.set_ylabel("participants")
    right.set_title("differences (shaded: 95 % CI of the mean)", fontsize=10)
    right.grid(axis="y", color="#e5e5e5", lw=0.8, zorder=0)
    for side in ("top", "right"):
        right.spines[side].set_visible(False)
    fig.suptitle(f"{res.state.capitalize()}: {test_text(res)}", fontsize=12, fontweight="bold")
    fig.savefig(path)
    if layout is not None and not fixed:
        layout.extend([left.get_position(), right.get_position()])
    return path


def plot_overview(analysis: Analysis, path: Path) -> Path:
    """The 14 slopegraphs in two rows (PNG)."""
    fig = Figure(figsize=(17.0, 7.6), dpi=DPI)  # margins fixed: a constrained layout costs seconds here
    axes = fig.subplots(
        2,
        7,
        sharey=True,
        gridspec_kw={
            "left": 0.035,
            "right": 0.995,
            "top": 0.87,
            "bottom": 0.045,
            "wspace": 0.12,
            "hspace": 0.38,
        },
    )
    alpha = analysis.settings.alpha
    for ax, res in zip(axes.ravel(), analysis.results, strict=True):
        _slopegraph(ax, res, compact=True)
        mk = table.marks(res, alpha)
        ax.set_title(
            f"{res.state.capitalize()} {mk}\n{table.num(res.p, 3)} ({table.num(res.r, 3)})",
            fontsize=10,
            fontweight="bold" if res.significant(alpha) else "normal",
        )
        ax.tick_params(labelsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("rating")
    n = table.common_n(analysis)
    fig.suptitle(
        f"Paired ratings per state ({'N = ' + str(n) if n is not None else 'n varies'}; "
        f"line width ∝ participants; blue: expressive higher, vermilion: lower, grey: equal; "
        f"black: means, 95 % CIs and their change). Title: Sig. 2-sd (r).",
        fontsize=11,
    )
    fig.savefig(path)
    return path


# ----- HTML -------------------------------------------------------------------------------
CSS = """
body { font: 15px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 1250px; color: #222;
       padding: 0 1em; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em; font-size: 13.5px; }
th, td { border-bottom: 1px solid #ddd; padding: 3px 9px; text-align: right; vertical-align: top; }
th { border-bottom: 2px solid #444; background: #f6f6f6; }
td:first-child, th:first-child { text-align: left; }
table.t2 { font-size: 15px; } table.t2 td { padding: 4px 16px; }
caption { caption-side: top; text-align: left; font-weight: bold; padding-bottom: 4px; }
.notes { font-size: 13px; color: #444; }
.warn { background: #fff4e0; border-left: 4px solid #e69f00; padding: 6px 12px; }
img { max-width: 100%; border: 1px solid #eee; margin: 6px 0; }
code { background: #f3f3f3; padding: 0 3px; }
.scroll { overflow-x: auto; }
table.grid td, table.grid th { white-space: nowrap; font-size: 12.5px; padding: 3px 7px; }
table.details td:nth-child(3), table.details td:nth-child(4) { text-align: left; }
table.details td:nth-child(4) { white-space: normal; min-width: 16em; }
"""

DETAIL_NOTE = (
    "K-S: Lilliefors-corrected Kolmogorov–Smirnov (p ≥ .200 is a lower bound, as SPSS prints it); "
    "S-W: Shapiro–Wilk; Z: SPSS-like asymptotic Wilcoxon Z (zero differences dropped, average ranks, "
    "tie-corrected variance, no continuity correction), signed + when expressive ranks higher; "
    "Holm p: adjusted across the {tests} tests; CI: t-based 95 % CI of the mean difference; power: the "
    "pairs a two-sided test at α = {alpha:g} needs for {power:.0%} power at the observed dz "
    "(Wilcoxon: the t-test's n divided by 3/π)."
)


def _png(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _e(text: object) -> str:
    return html.escape(str(text))


def _grid_html(rows: list[list[str]], cls: str = "") -> str:
    head = "".join(f"<th>{_e(c)}</th>" for c in rows[0])
    body = "".join("<tr>" + "".join(f"<td>{_e(c)}</td>" for c in row) + "</tr>" for row in rows[1:])
    return (
        f'<div class="scroll"><table class="grid {cls}"><thead><tr>{head}</tr></thead>'
        f"<tbody>{body}</tbody></table></div>"
    )


def _versions() -> str:
    import matplotlib
    import scipy
    import statsmodels

    return (
        f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"statsmodels {statsmodels.__version__}, matplotlib {matplotlib.__version__}"
    )


def _table2_html(analysis: Analysis) -> str:
    body = "".join(
        f"<tr><td>{_e(name)}{f'<sup>{_e(mk)}</sup>' if mk else ''}</td><td>{_e(c)}</td>"
        f"<td>{_e(e)}</td><td>{_e(sig)}</td></tr>"
        for name, mk, c, e, sig in table.table2_rows(analysis)
    )
    heads = "".join(f"<th>{_e(h)}</th>" for h in table.TABLE2_HEADER)
    notes = "<br>".join(f"<sup>{_e(n[0])}</sup>{_e(n[1:])}" for n in table.footnotes(analysis))
    return (
        f'<table class="t2"><caption>{_e(table.caption(analysis))}</caption>'
        f'<thead><tr>{heads}</tr></thead><tbody>{body}</tbody></table>\n<p class="notes">{notes}</p>'
    )


def _incomplete_html(analysis: Analysis) -> str:
    if not analysis.incomplete:
        return ""
    items = "".join(
        f"<li>{_e(i.participant)}: {_e(i.state)} has only {_e(i.present)} (line {i.line})</li>"
        for i in analysis.incomplete
    )
    return (
        f'<div class="warn"><b>{len(analysis.incomplete)} incomplete pair(s)</b>, each left out of '
        f"that state's test only (n per state in the detail table):<ul>{items}</ul></div>"
    )


def _settings_html(s) -> str:
    text = f"test choice <code>{s.test}</code>"
    if s.test == "auto":
        text += f" by <code>{s.normality}</code> at α = {s.alpha:g}"
    return (
        text + f"; Wilcoxon r with <code>{s.n_for_r}</code> N; Lilliefors p <code>{s.lilliefors_p}</code>"
        f"; power target {s.power:.0%} at α = {s.alpha:g} (two-sided)"
    )


def html_report(analysis: Analysis, plots: dict[str, Path], source_sha256: str | None) -> str:
    """The self-contained report (plots embedded as data URIs)."""
    s = analysis.settings
    figures = "".join(
        f'<h3>{_e(state.capitalize())}</h3><img alt="{_e(state)}: paired ratings" src="{_png(path)}">'
        for state, path in plots.items()
        if state != "all"
    )
    source = _e(analysis.source)
    if source_sha256:
        source += f" (SHA-256 <code>{source_sha256}</code>)"
    tests = sum(1 for r in analysis.results if math.isfinite(r.p))
    note = DETAIL_NOTE.format(tests=tests, alpha=s.alpha, power=s.power)
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>Respira study analysis: {_e(analysis.source)}</title>
<style>{CSS}</style></head><body>
<h1>Study analysis</h1>
<p>Data: {source}; {analysis.participants} participants. Settings: {_settings_html(s)}.
Difference = expressive − control. Every statistical decision is explained in
<code>docs/analysis.md</code>.</p>
{_incomplete_html(analysis)}
{_table2_html(analysis)}
<h2>Paired ratings</h2>
<img alt="all states: paired ratings" src="{_png(plots["all"])}">
<h2>Details</h2>
<p class="notes">{_e(note)}</p>
{_grid_html(table.detail_rows(analysis), "details")}
<h2>Compared with the paper</h2>
{_grid_html(table.comparison_rows(analysis))}
<h2>Each state</h2>
{figures}
<p class="notes">{_e(_versions())}</p>
</body></html>
"""


def write_outputs(analysis: Analysis | SetsAnalysis, out_dir: Path) -> list[Path]:
    """Write table2.md, table2.csv, results.csv, report.md, plots/*.png and report.html (and,
    for a file of two preset sets, comparison.csv, plots per set and plots/comparison.png)."""
    if isinstance(analysis, SetsAnalysis):
        if analysis.single is None:
            return _write_sets(analysis, out_dir)
        analysis = analysis.single
    out_dir.mkdir(parents=True, exist_ok=True)
    plot_dir = out_dir / "plots"
    plot_dir.mkdir(exist_ok=True)
    written = []
    for name, text in (
        ("table2.md", table.markdown(analysis)),
        ("table2.csv", table.table2_csv(analysis)),
        ("results.csv", table.results_csv(analysis)),
        ("report.md", table.markdown_report(analysis)),
    ):
        path = out_dir / name
        path.write_text(text, encoding="utf-8")
        written.append(path)
    layout: list = []  # solved for the first state's figure, taken by the others
    plots = {res.state: plot_state(res, plot_dir / f"{res.state}.png", layout) for res in analysis.results}
    plots["all"] = plot_overview(analysis, plot_dir / "all.png")
    written += list(plots.values())
    src = Path(analysis.source)
    sha = hashlib.sha256(src.read_bytes()).hexdigest() if src.is_file() else None
    report = out_dir / "report.html"
    report.write_text(html_report(analysis, plots, sha), encoding="utf-8")
    written.append(report)
    return written


# ----- two preset sets ------------------------------------------------------------------------
FIRST, SECOND = "#E69F00", "#0072B2"  # Okabe–Ito orange and blue


def plot_comparison(comparison, path: Path) -> Path:
    """Per state the mean d (expressive − control) of each set with its 95 % CI (PNG)."""
    from .table import sets_marks

    c = comparison
    fig = Figure(figsize=(9.0, 7.2), dpi=DPI)
    ax = fig.subplots(1, 1, gridspec_kw={})
    fig.subplots_adjust(left=0.2, right=0.97, top=0.92, bottom=0.12)
    y = np.arange(len(c.results))[::-1].astype(float)
    for offset, colour, label, attr in (
        (0.14, FIRST, c.first, "first_d"),
        (-0.14, SECOND, c.second, "second_d"),
    ):
        means, halves = [], []
        for res in c.results:
            m, h = _mean_ci(getattr(res, attr))
            means.append(m)
            halves.append(h if math.isfinite(h) else 0.0)
        ax.errorbar(means, y + offset, xerr=halves, fmt="o", color=colour, capsize=3, lw=1.4, label=label)
    ax.axvline(0, color="#555555", lw=0.8, ls=":")
    alpha = c.settings.alpha
    names = [f"{r.state.capitalize()} {sets_marks(r, alpha)}".rstrip() for r in c.results]
    ax.set_yticks(y, names)
    for tick, res in zip(ax.get_yticklabels(), c.results, strict=True):
        tick.set_fontweight("bold" if res.significant(alpha) else "normal")
    ax.set_xlabel("mean d = expressive − control (95 % CI)")
    ax.grid(axis="x", color="#e5e5e5", lw=0.8, zorder=0)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    fig.suptitle(
        f"{c.second} against {c.first}: the effect of the respiration per state ({c.design} subjects)",
        fontsize=11,
        fontweight="bold",
    )
    fig.savefig(path)
    return path


def _set_section_html(analysis: Analysis, plots: dict[str, Path], level: str = "h2") -> str:
    s = analysis.settings
    figures = "".join(
        f'<h4>{_e(state.capitalize())}</h4><img alt="{_e(state)}: paired ratings" src="{_png(path)}">'
        for state, path in plots.items()
        if state != "all"
    )
    tests = sum(1 for r in analysis.results if math.isfinite(r.p))
    note = DETAIL_NOTE.format(tests=tests, alpha=s.alpha, power=s.power)
    name = _e(analysis.presets)
    return f"""<h2 id="set-{name}">Preset set {name}</h2>
<p>{analysis.participants} participants.</p>
{_incomplete_html(analysis)}
{_table2_html(analysis)}
<h3>Paired ratings ({name})</h3>
<img alt="{name}, all states: paired ratings" src="{_png(plots["all"])}">
<h3>Details ({name})</h3>
<p class="notes">{_e(note)}</p>
{_grid_html(table.detail_rows(analysis), "details")}
<h3>Compared with the paper ({name})</h3>
{_grid_html(table.comparison_rows(analysis))}
<h3>Each state ({name})</h3>
{figures}
"""


def _sets_table_html(comparison) -> str:
    rows = table.sets_rows(comparison)
    body = "".join(
        f"<tr><td>{_e(name)}{f'<sup>{_e(mk)}</sup>' if mk else ''}</td>"
        + "".join(f"<td>{_e(cell)}</td>" for cell in cells)
        + "</tr>"
        for name, mk, *cells in rows
    )
    heads = "".join(f"<th>{_e(h)}</th>" for h in table.sets_header(comparison))
    notes = "<br>".join(
        _e(n) if n.startswith("Mean d") else f"<sup>{_e(n[0])}</sup>{_e(n[1:])}"
        for n in table.sets_footnotes(comparison)
    )
    return (
        f'<table class="t2" id="comparison"><caption>{_e(table.sets_caption(comparison))}</caption>'
        f'<thead><tr>{heads}</tr></thead><tbody>{body}</tbody></table>\n<p class="notes">{notes}</p>'
    )


def html_sets_report(
    analysis: SetsAnalysis,
    plots: dict[str, dict[str, Path]],
    comparison_plot: Path | None,
    source_sha256: str | None,
) -> str:
    """The self-contained report of a file of several preset sets: the comparison first, then
    each set's Table 2, plots and details."""
    s = analysis.settings
    source = _e(analysis.source)
    if source_sha256:
        source += f" (SHA-256 <code>{source_sha256}</code>)"
    c = analysis.comparison
    compared = ""
    if c is not None:
        left_out = (
            f'<div class="warn">{c.left_out} participant(s) rated one set only and are left out of the '
            f"within-subjects comparison ({c.in_both} rated both).</div>"
            if c.mixed
            else ""
        )
        compared = f"<h2>The preset sets compared</h2>\n{left_out}\n{_sets_table_html(c)}\n" + (
            f'<img alt="mean d per state and set" src="{_png(comparison_plot)}">' if comparison_plot else ""
        )
    sets = "".join(_set_section_html(a, plots[a.presets]) for a in analysis.sets)
    names = ", ".join(a.presets for a in analysis.sets)
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>Respira study analysis: {_e(analysis.source)}</title>
<style>{CSS}</style></head><body>
<h1>Study analysis</h1>
<p>Data: {source}; preset sets {_e(names)}. Settings: {_settings_html(s)}.
Difference = expressive − control. Every statistical decision is explained in
<code>docs/analysis.md</code>.</p>
{compared}
{sets}
<p class="notes">{_e(_versions())}</p>
</body></html>
"""


def _write_sets(analysis: SetsAnalysis, out_dir: Path) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    plot_dir = out_dir / "plots"
    plot_dir.mkdir(exist_ok=True)
    texts = [
        ("table2.md", table.sets_analysis_markdown(analysis)),
        ("table2.csv", table.sets_table2_csv(analysis)),
        ("results.csv", table.sets_results_csv(analysis)),
        ("report.md", table.sets_markdown_report(analysis)),
    ]
    if analysis.comparison is not None:
        texts.append(("comparison.csv", table.sets_csv(analysis.comparison)))
    written = []
    for name, text in texts:
        path = out_dir / name
        path.write_text(text, encoding="utf-8")
        written.append(path)
    layout: list = []
    plots: dict[str, dict[str, Path]] = {}
    for a in analysis.sets:
        folder = plot_dir / a.presets
        folder.mkdir(exist_ok=True)
        plots[a.presets] = {r.state: plot_state(r, folder / f"{r.state}.png", layout) for r in a.results}
        plots[a.presets]["all"] = plot_overview(a, folder / "all.png")
        written += list(plots[a.presets].values())
    comparison_plot = None
    if analysis.comparison is not None:
        comparison_plot = plot_comparison(analysis.comparison, plot_dir / "comparison.png")
        written.append(comparison_plot)
    src = Path(analysis.source)
    sha = hashlib.sha256(src.read_bytes()).hexdigest() if src.is_file() else None
    report = out_dir / "report.html"
    report.write_text(html_sets_report(analysis, plots, comparison_plot, sha), encoding="utf-8")
    written.append(report)
    return written
