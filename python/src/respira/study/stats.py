"""The per-state tests of Table 2 (every decision is explained in docs/analysis.md).

Per state, on the complete pairs (difference = expressive − control):

- mean and SD (n − 1) per condition;
- normality per condition: Lilliefors-corrected Kolmogorov–Smirnov (statsmodels ``lilliefors``)
  and Shapiro–Wilk (scipy ``shapiro``);
- both tests: the dependent t-test (scipy ``ttest_rel``) and the SPSS-like Wilcoxon signed-rank
  test (scipy ``wilcoxon``: zero differences dropped, average ranks for ties, normal
  approximation with the tie-corrected variance, no continuity correction);
- the test reported, chosen as the paper did (t-test where both conditions pass the normality
  test, Wilcoxon otherwise) or as the settings say;
- Rosenthal's r, the t-based 95 % CI of the mean difference, Cohen's dz, the participants a
  two-sided test at α would need for the chosen power at the observed dz;
- Holm-adjusted p across the states tested (statsmodels ``multipletests``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import stats
from statsmodels.stats._lilliefors import get_lilliefors_table
from statsmodels.stats.diagnostic import lilliefors
from statsmodels.stats.multitest import multipletests
from statsmodels.stats.power import TTestPower

from ..library import DEFAULT_PRESETS, STATES
from .data import Incomplete, StudyData
from .paper import TABLE2

TESTS = ("auto", "paper", "t", "wilcoxon")
NORMALITY = ("ks", "ks-uncorrected", "sw")
N_FOR_R = ("pairs", "nonzero", "observations")
LILLIEFORS_P = ("approx", "table")
SPSS_KS_BOUND = 0.2  # SPSS prints Lilliefors p above .200 as ".200", "a lower bound of the true significance"
WILCOXON_ARE = 3.0 / math.pi  # asymptotic relative efficiency of the signed-rank test vs t (normal data)
NAN = float("nan")
MIN_PAIRS = 3  # fewer complete pairs: no test (and say so)
SHAPIRO_EXACT_MAX = 5000  # scipy: Shapiro–Wilk's p above this n is an approximation


@dataclass(frozen=True)
class Settings:
    """How :func:`analyze` chooses and reports (the CLI options of ``respira study analyze``)."""

    test: str = "auto"  # auto: by normality; paper: Table 2's choice; t / wilcoxon: forced
    normality: str = "ks"  # the test ``auto`` decides by: Lilliefors K-S, uncorrected K-S, Shapiro-Wilk
    alpha: float = 0.05  # for normality decisions, the "*" and the power analysis
    n_for_r: str = "pairs"  # N in r = |Z|/√N for Wilcoxon: pairs, nonzero differences, 2·pairs
    lilliefors_p: str = "approx"  # statsmodels pvalmethod: Dallal–Wilkinson (SPSS-like) or table
    power: float = 0.8

    def __post_init__(self):
        for name, allowed in (
            ("test", TESTS),
            ("normality", NORMALITY),
            ("n_for_r", N_FOR_R),
            ("lilliefors_p", LILLIEFORS_P),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {', '.join(allowed)}, not {getattr(self, name)!r}")
        for name in ("alpha", "power"):
            value = getattr(self, name)
            if not 0.0 < value < 1.0:
                raise ValueError(f"{name} must be between 0 and 1 (exclusive), not {value}")


# ----- the building blocks ----------------------------------------------------------------
@dataclass(frozen=True)
class Normality:
    """Normality tests of one condition's ratings (NaN where not computable: n < 4 or constant).

    ``ks_p`` is Lilliefors' p for D; ``ks_p_uncorrected`` is the p the same D gets from
    Kolmogorov's asymptotic distribution as if mean and SD were known (SPSS's NPAR TESTS
    one-sample K-S before version 21.0.0.1, which had no Lilliefors correction).
    """

    ks_d: float
    ks_p: float
    ks_p_uncorrected: float
    sw_w: float
    sw_p: float
    n: int = 0
    ks_p_from_table: bool = False  # near α: the table's p decided (see :func:`normality`)

    @property
    def sw_p_approximate(self) -> bool:
        """Whether scipy's Shapiro–Wilk p is an approximation (n > 5000)."""
        return self.n > SHAPIRO_EXACT_MAX

    @property
    def ks_p_is_lower_bound(self) -> bool:
        """Whether SPSS would print this p as ".200", a lower bound of the true significance."""
        return self.ks_p >= SPSS_KS_BOUND

    def passes(self, which: str, alpha: float) -> bool:
        p = {"ks": self.ks_p, "ks-uncorrected": self.ks_p_uncorrected, "sw": self.sw_p}[which]
        return bool(p >= alpha)  # NaN (not computable) fails


def normality(x: np.ndarray, lilliefors_p: str = "approx", alpha: float = 0.05) -> Normality:
    """Lilliefors K-S and Shapiro–Wilk of one condition.

    The Lilliefors p (``approx``: Dallal–Wilkinson's formula, SPSS's) is replaced by the p of
    statsmodels' table (critical values from 10⁷ simulations) where the two fall on different
    sides of ``alpha``: there the formula is the coarser (at n = 41 its 5 % cut is D = 0.1373,
    the table's 0.1371, a simulation's 0.1370), and the choice between the tests would hang on it.
    scipy's warning that Shapiro–Wilk's p is approximate for n > 5000 is not printed here: the
    result says so (:attr:`Normality.sw_p_approximate`) and the command prints one line.
    """
    x = np.asarray(x, dtype=float)
    n = len(x)
    if n < 4 or np.ptp(x) == 0:
        return Normality(NAN, NAN, NAN, NAN, NAN, n)
    d, p = lilliefors(x, dist="norm", pvalmethod=lilliefors_p)
    from_table = False
    if lilliefors_p == "approx":
        p_table = float(get_lilliefors_table(dist="norm").prob(d, n))
        if (p < alpha) != (p_table < alpha):
            p, from_table = p_table, True
    with warnings.catch_warnings():
        warnings.filterwarnings(
            "ignore", message=".*computed p-value may not be accurate", category=UserWarning
        )
        w = stats.shapiro(x)
    p_kolmogorov = stats.kstwobign.sf(math.sqrt(n) * d)
    return Normality(
        float(d), float(p), float(p_kolmogorov), float(w.statistic), float(w.pvalue), n, from_table
    )


@dataclass(frozen=True)
class TTest:
    """Dependent t-test of expressive − control."""

    t: float
    df: int
    p: float
    r: float  # √(t²/(t²+df)), unsigned
    ci_low: float  # 95 % CI of the mean difference (t-based)
    ci_high: float


def paired_t(control: np.ndarray, expressive: np.ndarray, confidence: float = 0.95) -> TTest:
    n = len(control)
    d = np.asarray(expressive, float) - np.asarray(control, float)
    if n < 2 or np.ptp(d) == 0:  # SPSS: "t cannot be computed because the SE of the difference is 0"
        return TTest(NAN, max(n - 1, 0), NAN, NAN, NAN, NAN)
    res = stats.ttest_rel(expressive, control)
    ci = res.confidence_interval(confidence)
    t, df = float(res.statistic), int(res.df)
    return TTest(t, df, float(res.pvalue), math.sqrt(t * t / (t * t + df)), float(ci.low), float(ci.high))


@dataclass(frozen=True)
class Wilcoxon:
    """SPSS-like Wilcoxon signed-rank test of expressive − control (asymptotic Z)."""

    z: float  # signed: positive when the positive ranks (expressive > control) dominate
    p: float
    t_plus: float  # sum of the ranks of the positive differences
    t_minus: float
    n_nonzero: int  # pairs ranked (zero differences dropped)
    n_zero: int  # zero differences ("ties" in SPSS's table)
    r: float  # |Z|/√N
    r_n: int  # the N used for r


def wilcoxon_spss(control: np.ndarray, expressive: np.ndarray, n_for_r: str = "pairs") -> Wilcoxon:
    d = np.asarray(expressive, float) - np.asarray(control, float)
    nonzero = d[d != 0]
    m, n = len(nonzero), len(d)
    r_n = {"pairs": n, "nonzero": m, "observations": 2 * n}[n_for_r]
    if m == 0:  # every pair tied: no evidence either way (SPSS prints Z = .000, Sig. = 1.000)
        return Wilcoxon(0.0, 1.0, 0.0, 0.0, 0, n, 0.0 if r_n else NAN, r_n)
    ranks = stats.rankdata(np.abs(nonzero))  # average ranks for ties
    t_plus, t_minus = float(ranks[nonzero > 0].sum()), float(ranks[nonzero < 0].sum())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy's "sample size too small" note
        res = stats.wilcoxon(d, zero_method="wilcox", correction=False, method="approx")
    z = math.copysign(abs(float(res.zstatistic)), t_plus - t_minus) if t_plus != t_minus else 0.0
    r = abs(z) / math.sqrt(r_n) if r_n else NAN
    return Wilcoxon(z, float(res.pvalue), t_plus, t_minus, m, n - m, r, r_n)


def participants_for_power(dz: float, test: str, alpha: float, power: float) -> int | None:
    """Pairs a two-sided test at ``alpha`` needs to reach ``power`` when the true effect is dz.

    t-test: statsmodels ``TTestPower`` (the one-sample t-test of the differences, dz).
    Wilcoxon: the t-test's n divided by the signed-rank test's asymptotic relative efficiency
    3/π (Pitman, normal differences). None when dz is 0 or not finite (no n is enough).
    """
    if not math.isfinite(dz) or dz == 0:
        return None
    n = float(
        TTestPower().solve_power(effect_size=abs(dz), alpha=alpha, power=power, alternative="two-sided")
    )
    if test == "wilcoxon":
        n /= WILCOXON_ARE
    return max(2, math.ceil(n - 1e-9))


# ----- one state, all states --------------------------------------------------------------
@dataclass(frozen=True)
class StateResult:
    """Everything Table 2 and the detail table report for one state."""

    state: str
    n: int  # complete pairs tested
    participants: tuple[str, ...]
    control: np.ndarray = field(repr=False)
    expressive: np.ndarray = field(repr=False)
    control_mean: float
    control_sd: float
    expressive_mean: float
    expressive_sd: float
    control_normality: Normality
    expressive_normality: Normality
    ttest: TTest
    wilcoxon: Wilcoxon
    test: str  # "t", "wilcoxon", or "" when no test could be computed
    reason: str  # why this test
    diff_mean: float
    diff_sd: float
    dz: float
    n_for_power: int | None
    p_holm: float = NAN

    @property
    def p(self) -> float:
        return self.ttest.p if self.test == "t" else self.wilcoxon.p if self.test == "wilcoxon" else NAN

    @property
    def r(self) -> float:
        return self.ttest.r if self.test == "t" else self.wilcoxon.r if self.test == "wilcoxon" else NAN

    @property
    def statistic(self) -> float:
        """t for the t-test, Z for the Wilcoxon test (signed: + means expressive higher)."""
        return self.ttest.t if self.test == "t" else self.wilcoxon.z if self.test == "wilcoxon" else NAN

    def significant(self, alpha: float) -> bool:
        return bool(self.p < alpha)


def _sd(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1)) if len(x) > 1 else NAN


def _choose(
    settings: Settings, state: str, nc: Normality, ne: Normality, t: TTest, w: Wilcoxon
) -> tuple[str, str]:
    if settings.test == "paper":
        test, reason = TABLE2[state].test, "the paper's choice (Table 2)"
    elif settings.test in ("t", "wilcoxon"):
        test, reason = settings.test, "forced (--test)"
    else:
        name = {"ks": "Lilliefors K-S", "ks-uncorrected": "uncorrected K-S", "sw": "Shapiro-Wilk"}[
            settings.normality
        ]
        key = {"ks": "ks_p", "ks-uncorrected": "ks_p_uncorrected", "sw": "sw_p"}[settings.normality]
        failed = []
        for condition, nm in (("control", nc), ("expressive", ne)):
            if not nm.passes(settings.normality, settings.alpha):
                p = getattr(nm, key)
                digits = 4 if round(p, 3) == settings.alpha else 3  # 0.0497, not "0.050 < 0.05"
                near = " (the table's p: near the cut)" if key == "ks_p" and nm.ks_p_from_table else ""
                failed.append(
                    f"{condition} p = {p:.{digits}f} < {settings.alpha:g}{near}"
                    if math.isfinite(p)
                    else f"{condition} not computable"
                )
        if failed:
            test, reason = "wilcoxon", f"{name}: {', '.join(failed)}"
        else:
            test, reason = "t", f"{name} p ≥ {settings.alpha:g} in both conditions"
    if test == "t" and not math.isfinite(t.p):
        if settings.test != "t" and math.isfinite(w.p) and w.n_nonzero >= min_nonzero(settings.alpha):
            # every difference is the same non-zero value: no variance for t, but the signed
            # ranks all agree, and the Wilcoxon test says how unlikely that is
            return (
                "wilcoxon",
                "every difference is the same: no variance for the t-test, so the Wilcoxon test",
            )
        return "", "t-test not computable (the differences have no variance)"
    if test == "wilcoxon" and not math.isfinite(w.p):
        return "", "Wilcoxon test not computable"
    if test == "wilcoxon" and w.n_nonzero < min_nonzero(settings.alpha):
        return "", (
            f"too few non-zero differences for the Wilcoxon test ({w.n_nonzero}; with fewer than "
            f"{min_nonzero(settings.alpha)} no two-sided p below {settings.alpha:g} is possible)"
        )
    return test, reason


def min_nonzero(alpha: float) -> int:
    """The fewest non-zero differences with which the signed-rank test can give p < alpha: the
    smallest exact two-sided p with m of them is 2 / 2^m (all signs alike)."""
    m = 1
    while 2.0 ** (1 - m) >= alpha:
        m += 1
    return m


def analyze_state(
    state: str,
    participants: tuple[str, ...],
    control: np.ndarray,
    expressive: np.ndarray,
    settings: Settings = Settings(),
) -> StateResult:
    n = len(control)
    d = expressive.astype(float) - control.astype(float)
    nc = normality(control, settings.lilliefors_p, settings.alpha)
    ne = normality(expressive, settings.lilliefors_p, settings.alpha)
    t = paired_t(control, expressive)
    w = (
        wilcoxon_spss(control, expressive, settings.n_for_r)
        if n
        else Wilcoxon(NAN, NAN, 0.0, 0.0, 0, 0, NAN, 0)
    )
    test, reason = _choose(settings, state, nc, ne, t, w)
    if n == 0:
        test, reason = "", "no complete pairs"
    elif n < MIN_PAIRS:
        test, reason = "", f"too few pairs for a test (n = {n}; at least {MIN_PAIRS})"
    diff_sd = _sd(d)
    dz = float(d.mean() / diff_sd) if n > 1 and diff_sd > 0 else NAN
    return StateResult(
        state,
        n,
        participants,
        control,
        expressive,
        float(control.mean()) if n else NAN,
        _sd(control),
        float(expressive.mean()) if n else NAN,
        _sd(expressive),
        nc,
        ne,
        t,
        w,
        test,
        reason,
        float(d.mean()) if n else NAN,
        diff_sd,
        dz,
        participants_for_power(dz, test or "t", settings.alpha, settings.power),
    )


@dataclass(frozen=True)
class Analysis:
    """The results of the 14 states (paper order) and how they were obtained."""

    source: str
    settings: Settings
    results: tuple[StateResult, ...]
    participants: int
    incomplete: tuple[Incomplete, ...]
    presets: str = DEFAULT_PRESETS  # the preset set analysed
    labelled: bool = False  # whether the tables name the set (a file of several sets, or not the default)

    def __getitem__(self, state: str) -> StateResult:
        return next(r for r in self.results if r.state == state)


def holm(p: list[float]) -> list[float]:
    """Holm-adjusted p of the finite entries (NaN stays NaN)."""
    finite = [i for i, v in enumerate(p) if math.isfinite(v)]
    out = [NAN] * len(p)
    if finite:
        adjusted = multipletests([p[i] for i in finite], method="holm")[1]
        for i, v in zip(finite, adjusted, strict=True):
            out[i] = float(v)
    return out


def analyze(data: StudyData, settings: Settings = Settings()) -> Analysis:
    """Table 2 of a file of one preset set (:func:`analyze_sets` for a file of several)."""
    if len(data.presets) > 1:
        raise ValueError(
            f"{data.source} holds the preset sets {', '.join(data.presets)}: use analyze_sets "
            f"(or analyze(data.subset(name)))"
        )
    results = []
    for state in STATES:
        pairs = data.pairs(state)
        results.append(analyze_state(state, pairs.participants, pairs.control, pairs.expressive, settings))
    adjusted = holm([r.p for r in results])
    results = [replace(r, p_holm=a) for r, a in zip(results, adjusted, strict=True)]
    presets = data.presets[0] if data.presets else DEFAULT_PRESETS
    return Analysis(
        data.source,
        settings,
        tuple(results),
        len(data.participants),
        data.incomplete,
        presets,
        presets != DEFAULT_PRESETS,
    )


@dataclass(frozen=True)
class SetsAnalysis:
    """Table 2 per preset set and, for a file of two, the comparison of the sets per state."""

    source: str
    settings: Settings
    sets: tuple[Analysis, ...]  # in library.PRESET_SETS order
    comparison: object | None = None  # compare.Comparison when the file holds two sets

    @property
    def single(self) -> Analysis | None:
        """The one set's analysis of a file of one set (reported exactly as before the sets)."""
        return self.sets[0] if len(self.sets) == 1 else None

    @property
    def incomplete(self) -> tuple[Incomplete, ...]:
        return tuple(i for a in self.sets for i in a.incomplete)


def analyze_sets(data: StudyData, settings: Settings = Settings()) -> SetsAnalysis:
    """Every preset set of the file analysed on its own (Table 2 each), then, with two sets,
    the comparison of the second against the first (:func:`respira.study.compare.compare`)."""
    if len(data.presets) <= 1:
        return SetsAnalysis(data.source, settings, (analyze(data, settings),))
    from . import compare

    sets = tuple(replace(analyze(data.subset(p), settings), labelled=True) for p in data.presets)
    return SetsAnalysis(data.source, settings, sets, compare.compare(data, settings))
