"""Two preset sets compared per state (docs/analysis.md §11).

Per participant, set and state, d = expressive − control (the effect the set's respiration has on
the rating). Per state, the effect of the second set against the first is the difference of the
d, tested

- **within subjects** (participants who rated both sets): on the paired differences
  d(second) − d(first), with the dependent t-test (scipy ``ttest_rel``), or the SPSS-like
  Wilcoxon signed-rank test where the normality test the main table uses rejects normality of
  those differences; r = √(t²/(t²+df)) or |Z|/√N as in Table 2;
- **between subjects** (each participant rated one set): on the two samples of d, with Welch's
  t-test (scipy ``ttest_ind(equal_var=False)``), or the Mann–Whitney U test (asymptotic, tie
  correction, no continuity correction, like the Wilcoxon test here) where the normality test
  rejects normality in either group; r = √(t²/(t²+df)) (Welch's df) or |Z|/√N with
  N = n₁ + n₂.

The design is read from the data: every participant in both sets → within; none in both →
between; some in both and some in one → within on those in both (the others are counted in
:attr:`Comparison.left_out` and the command says so on stderr).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import stats

from ..library import STATES
from .data import StudyData
from .stats import (
    MIN_PAIRS,
    NAN,
    Normality,
    Settings,
    holm,
    min_nonzero,
    normality,
    paired_t,
    wilcoxon_spss,
)

DESIGNS = ("within", "between")
DEFAULTS = Settings()
TEST_NAMES = {
    "t": "dependent t-test",
    "wilcoxon": "Wilcoxon signed-rank",
    "welch": "Welch's t-test",
    "mann-whitney": "Mann–Whitney U",
    "": "–",
}
NORMALITY_NAMES = {"ks": "Lilliefors K-S", "ks-uncorrected": "uncorrected K-S", "sw": "Shapiro-Wilk"}
NORMALITY_KEYS = {"ks": "ks_p", "ks-uncorrected": "ks_p_uncorrected", "sw": "sw_p"}


@dataclass(frozen=True)
class StateComparison:
    """One state: the mean d of each set, their difference and its test."""

    state: str
    design: str  # "within" or "between"
    first_d: np.ndarray = field(repr=False)  # within: per pair, in the same participant order
    second_d: np.ndarray = field(repr=False)
    participants: tuple[str, ...]  # within: the pairs; between: first's then second's
    first_mean: float  # mean d of the first set
    second_mean: float
    difference: float  # second_mean − first_mean
    normality: tuple[Normality, ...]  # within: of the paired differences; between: of each group
    test: str  # "t", "wilcoxon" (within), "welch", "mann-whitney" (between), "" (none)
    reason: str
    statistic: float  # t, or Z (signed: + when the second set's d is the larger)
    df: float  # t's degrees of freedom (Welch's: not an integer); NaN for the rank tests
    p: float
    r: float  # unsigned
    r_n: int  # N of r = |Z|/√N (0 for the t-tests)
    u: float = NAN  # Mann–Whitney U of the second set's d (between)
    p_holm: float = NAN

    @property
    def n_first(self) -> int:
        return len(self.first_d)

    @property
    def n_second(self) -> int:
        return len(self.second_d)

    @property
    def n(self) -> int:
        """The pairs (within) or the participants of both groups (between)."""
        return self.n_first if self.design == "within" else self.n_first + self.n_second

    def significant(self, alpha: float) -> bool:
        return bool(self.p < alpha)


@dataclass(frozen=True)
class Comparison:
    """The second preset set against the first, per state (paper order)."""

    source: str
    settings: Settings
    first: str
    second: str
    design: str
    results: tuple[StateComparison, ...]
    in_both: int  # participants who rated both sets
    only_first: int  # participants who rated only the first set
    only_second: int

    @property
    def left_out(self) -> int:
        """Participants a within-subjects comparison leaves out (they rated one set only)."""
        return self.only_first + self.only_second if self.design == "within" else 0

    @property
    def mixed(self) -> bool:
        return self.design == "within" and self.left_out > 0

    def __getitem__(self, state: str) -> StateComparison:
        return next(r for r in self.results if r.state == state)


# ----- the tests ----------------------------------------------------------------------------
@dataclass(frozen=True)
class MannWhitney:
    """Mann–Whitney U of sample ``y`` against ``x``, asymptotic with the tie-corrected variance."""

    u: float  # U of y: the pairs (x_i, y_j) with y_j > x_i, ties counted ½
    z: float  # signed: positive when y ranks higher
    p: float
    r: float  # |Z|/√N, N = n_x + n_y


def mann_whitney(x: np.ndarray, y: np.ndarray) -> MannWhitney:
    x, y = np.asarray(x, float), np.asarray(y, float)
    nx, ny = len(x), len(y)
    n = nx + ny
    if nx == 0 or ny == 0:
        return MannWhitney(NAN, NAN, NAN, NAN)
    both = np.concatenate([x, y])
    ranks = stats.rankdata(both)
    u = float(ranks[nx:].sum() - ny * (ny + 1) / 2)
    _, counts = np.unique(both, return_counts=True)
    ties = float(np.sum(counts.astype(float) ** 3 - counts))
    var = nx * ny / 12.0 * ((n + 1) - ties / (n * (n - 1))) if n > 1 else 0.0
    if var <= 0:  # every value the same: no evidence either way
        return MannWhitney(u, NAN, NAN, NAN)
    z = (u - nx * ny / 2.0) / math.sqrt(var)
    p = float(min(1.0, 2.0 * stats.norm.sf(abs(z))))
    return MannWhitney(u, float(z), p, abs(z) / math.sqrt(n))


def _failed(nm: Normality, settings: Settings) -> str | None:
    """Why ``nm`` fails the normality test of the settings (None when it passes)."""
    if nm.passes(settings.normality, settings.alpha):
        return None
    p = getattr(nm, NORMALITY_KEYS[settings.normality])
    if not math.isfinite(p):
        return "not computable"
    digits = 4 if round(p, 3) == settings.alpha else 3
    return f"p = {p:.{digits}f} < {settings.alpha:g}"


def _rank_wanted(settings: Settings, checks: list[tuple[str, Normality]]) -> tuple[bool, str]:
    """Whether the rank test is chosen (and why): by ``--test``, else by the normality test."""
    if settings.test == "t":
        return False, "forced (--test)"
    if settings.test == "wilcoxon":
        return True, "forced (--test)"
    name = NORMALITY_NAMES[settings.normality]
    failed = [f"{what} {why}" for what, nm in checks if (why := _failed(nm, settings)) is not None]
    if failed:
        return True, f"{name}: {', '.join(failed)}"
    what = " and ".join(w for w, _ in checks)
    return False, f"{name} p ≥ {settings.alpha:g} ({what})"


def compare_within(
    state: str,
    participants: tuple[str, ...],
    first_d: np.ndarray,
    second_d: np.ndarray,
    settings: Settings = DEFAULTS,
) -> StateComparison:
    """The paired test of d(second) − d(first) over the participants who have both."""
    first_d, second_d = np.asarray(first_d, float), np.asarray(second_d, float)
    n = len(first_d)
    diff = second_d - first_d
    nm = normality(diff, settings.lilliefors_p, settings.alpha)
    t = paired_t(first_d, second_d)
    w = wilcoxon_spss(first_d, second_d, settings.n_for_r) if n else None
    rank, reason = _rank_wanted(settings, [("differences", nm)])
    if n and np.ptp(diff) == 0 and settings.test != "wilcoxon":  # not a normality question
        rank, reason = False, ""
    test = "wilcoxon" if rank else "t"
    if n < MIN_PAIRS:
        test, reason = "", f"too few pairs for a test (n = {n}; at least {MIN_PAIRS})"
    elif test == "t" and not math.isfinite(t.p):
        if w is not None and w.n_nonzero == 0:
            test, reason = (
                "",
                "every difference is 0 (the same effect in both sets for everyone): nothing to test",
            )
        elif settings.test != "t" and w is not None and w.n_nonzero >= min_nonzero(settings.alpha):
            test, reason = "wilcoxon", "every difference is the same: no variance for the t-test"
        else:
            test, reason = "", "t-test not computable (the differences have no variance)"
    if test == "wilcoxon" and w is not None and w.n_nonzero < min_nonzero(settings.alpha):
        test, reason = (
            "",
            (
                f"too few non-zero differences for the Wilcoxon test ({w.n_nonzero}; with fewer than "
                f"{min_nonzero(settings.alpha)} no two-sided p below {settings.alpha:g} is possible)"
            ),
        )
    if test == "t":
        statistic, df, p, r, r_n = t.t, float(t.df), t.p, t.r, 0
    elif test == "wilcoxon":
        statistic, df, p, r, r_n = w.z, NAN, w.p, w.r, w.r_n
    else:
        statistic, df, p, r, r_n = NAN, NAN, NAN, NAN, 0
    m1 = float(first_d.mean()) if n else NAN
    m2 = float(second_d.mean()) if n else NAN
    return StateComparison(
        state, "within", first_d, second_d, participants, m1, m2, m2 - m1, (nm,),
        test, reason, statistic, df, p, r, r_n,
    )  # fmt: skip


def compare_between(
    state: str,
    first: tuple[tuple[str, ...], np.ndarray],
    second: tuple[tuple[str, ...], np.ndarray],
    settings: Settings = DEFAULTS,
) -> StateComparison:
    """The two samples of d compared: Welch's t-test or the Mann–Whitney U test."""
    (ids1, d1), (ids2, d2) = first, second
    d1, d2 = np.asarray(d1, float), np.asarray(d2, float)
    n1, n2 = len(d1), len(d2)
    nm1 = normality(d1, settings.lilliefors_p, settings.alpha)
    nm2 = normality(d2, settings.lilliefors_p, settings.alpha)
    rank, reason = _rank_wanted(settings, [("first set", nm1), ("second set", nm2)])
    welch_ok = n1 >= 2 and n2 >= 2 and (np.ptp(d1) > 0 or np.ptp(d2) > 0)
    if n1 and n2 and not welch_ok and settings.test != "wilcoxon":  # not a normality question
        rank, reason = False, ""
    test = "mann-whitney" if rank else "welch"
    mw = mann_whitney(d1, d2)
    if min(n1, n2) < MIN_PAIRS:
        test, reason = "", f"too few participants for a test (n = {n1} and {n2}; at least {MIN_PAIRS} each)"
    elif test == "welch" and not welch_ok:
        if not math.isfinite(mw.p):
            test, reason = "", "every difference is the same in both sets: nothing to test"
        elif settings.test != "t":
            test, reason = "mann-whitney", "every difference is the same within each set: no variance for t"
        else:
            test, reason = "", "Welch's t-test not computable (no variance in either set)"
    if test == "mann-whitney" and not math.isfinite(mw.p):
        test, reason = "", "every difference is the same in both sets: nothing to test"
    elif test == "mann-whitney" and (least := 2.0 / math.comb(n1 + n2, n1)) >= settings.alpha:
        # the normal approximation would report p < α where the exact test cannot (3 + 3: 0.1)
        test, reason = (
            "",
            f"too few participants for the Mann–Whitney test (n = {n1} and {n2}: its smallest exact "
            f"two-sided p is {least:.3g}, not below {settings.alpha:g})",
        )
    statistic = df = p = r = NAN
    r_n = 0
    if test == "welch":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            res = stats.ttest_ind(d2, d1, equal_var=False)
        statistic, df, p = float(res.statistic), float(res.df), float(res.pvalue)
        r = math.sqrt(statistic**2 / (statistic**2 + df))
    elif test == "mann-whitney":
        statistic, p, r, r_n = mw.z, mw.p, mw.r, n1 + n2
    m1 = float(d1.mean()) if n1 else NAN
    m2 = float(d2.mean()) if n2 else NAN
    return StateComparison(
        state, "between", d1, d2, tuple(ids1) + tuple(ids2), m1, m2, m2 - m1, (nm1, nm2),
        test, reason, statistic, df, p, r, r_n, mw.u,
    )  # fmt: skip


# ----- the data ------------------------------------------------------------------------------
def differences(data: StudyData, presets: str) -> dict[str, dict[str, float]]:
    """state → participant → d (expressive − control) of one set, complete pairs only."""
    by: dict[str, dict[str, dict[str, int]]] = {}
    for r in data.ratings:
        if r.presets == presets:
            by.setdefault(r.state, {}).setdefault(r.participant, {})[r.condition] = r.rating
    return {
        state: {p: float(c["expressive"] - c["control"]) for p, c in people.items() if len(c) == 2}
        for state, people in by.items()
    }


def compare(
    data: StudyData, settings: Settings = DEFAULTS, first: str | None = None, second: str | None = None
) -> Comparison:
    """The second preset set of the file against the first (library.PRESET_SETS order)."""
    sets = data.presets
    first = first or (sets[0] if sets else "")
    second = second or next((p for p in sets if p != first), "")
    if first not in sets or second not in sets or first == second:
        raise ValueError(
            f"{data.source}: two preset sets of the file are needed (it holds {', '.join(sets)})"
        )
    who = {p: {r.participant for r in data.ratings if r.presets == p} for p in (first, second)}
    both = who[first] & who[second]
    design = "within" if both else "between"
    d1, d2 = differences(data, first), differences(data, second)
    order = data.participants
    results = []
    for state in STATES:
        a, b = d1.get(state, {}), d2.get(state, {})
        if design == "within":
            ids = tuple(p for p in order if p in a and p in b)
            results.append(
                compare_within(
                    state, ids, np.array([a[p] for p in ids]), np.array([b[p] for p in ids]), settings
                )
            )
        else:
            ids1 = tuple(p for p in order if p in a)
            ids2 = tuple(p for p in order if p in b)
            results.append(
                compare_between(
                    state,
                    (ids1, np.array([a[p] for p in ids1])),
                    (ids2, np.array([b[p] for p in ids2])),
                    settings,
                )
            )
    adjusted = holm([r.p for r in results])
    results = [replace(r, p_holm=h) for r, h in zip(results, adjusted, strict=True)]
    return Comparison(
        data.source,
        settings,
        first,
        second,
        design,
        tuple(results),
        len(both),
        len(who[first] - both),
        len(who[second] - both),
    )
