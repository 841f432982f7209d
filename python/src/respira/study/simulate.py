"""Simulated study data whose population effects match Table 2.

Model (per state): a latent bivariate normal (X_control, X_expressive) with correlation ρ; each
rating is the latent value rounded to the nearest integer and clipped to 1–10, i.e. rating k when
the latent value lies between the cut points k − ½ and k + ½ (1 and 10 take the open tails).

Calibration (:func:`population`), all computed exactly from normal and bivariate-normal CDFs:

1. Marginals: per condition, the latent mean and SD are solved so that the *discrete* 1–10 rating
   has exactly the published mean and SD (the discretisation and the clipping are accounted for).
2. Dependence: ρ is solved so that the population effect equals the published one.
   - t-test rows: the published r gives t = r·√(df/(1 − r²)) with df = 40, hence
     dz = t/√41 and the SD of the differences |Δmean|/dz; ρ is solved so that the discrete
     ratings have that SD of differences (equivalently their covariance).
   - Wilcoxon rows: ρ is solved so that the large-sample limit of |Z|/√N (N = pairs, zero
     differences dropped, average ranks, tie-corrected variance: :func:`wilcoxon_r_limit`)
     equals the published r.
   - disgust (Δmean = 0, r = 0) carries no information about ρ: it takes the median latent ρ
     of the other 13 states.

:func:`simulate` draws participants from these populations with a seeded ``numpy`` Generator and
randomises, per participant, the order of the 14 states and, within each state, the order of
the two conditions (shown one after the other), recorded in ``position``.

The second preset set (``respira2026``) is a **made-up model**, not an estimate: the same
populations with the latent mean of the expressive condition shifted by :data:`SECOND_SET_SHIFT`
for the states the set changes, and a participant's latent values of the two sets correlated
by :data:`CROSS_SET_RHO`. Within subjects every participant rates both sets (one block of 28
after the other, the order random); between subjects the participants alternate between them.
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass
from functools import cache

import numpy as np
from scipy import optimize
from scipy.stats import multivariate_normal, norm

from ..library import DEFAULT_PRESETS, PRESET_SETS, STATES
from .data import CONDITIONS, Rating
from .paper import TABLE2
from .paper import N as PAPER_N

RATINGS = np.arange(1, 11)
CUTS = np.arange(1.5, 10.0, 1.0)  # the 9 cut points between the ratings 1..10 on the latent scale
START = dt.datetime(2010, 3, 1, 9, 0, tzinfo=dt.UTC)  # simulated sessions start in the 30 days after

#: The made-up effect model of the second set: the shift of the expressive condition's latent
#: mean (rating units) for the states respira2026 changes; the control condition is unchanged.
SECOND_SET_SHIFT = {
    "relaxation": 1.0,
    "focus": 1.2,  # the paper's effect was against the hypothesis (−0.82); the shift reverses it
    "panic": 0.4,
    "disgust": 0.8,
    "surprise": 0.8,
    "sadness": 0.8,
    "joy": 1.0,
}
#: The made-up latent correlation of a participant's ratings of the same state and condition
#: in the two sets (within subjects).
CROSS_SET_RHO = 0.6
DESIGNS = ("within", "between")


# ----- the discretised normal -------------------------------------------------------------
def rating_probs(mu: float, sigma: float) -> np.ndarray:
    """P(rating = k), k = 1..10, of a latent N(mu, sigma²) rounded and clipped to 1–10."""
    cdf = norm.cdf((CUTS - mu) / sigma)
    return np.diff(np.concatenate(([0.0], cdf, [1.0])))


def moments(probs: np.ndarray) -> tuple[float, float]:
    """Mean and SD of a distribution over the ratings 1..10."""
    mean = float(probs @ RATINGS)
    return mean, float(math.sqrt(max(probs @ (RATINGS - mean) ** 2, 0.0)))


def solve_marginal(mean: float, sd: float) -> tuple[float, float]:
    """The latent (mu, sigma) whose discretised rating has exactly this mean and SD."""

    def residual(v: np.ndarray) -> np.ndarray:
        m, s = moments(rating_probs(v[0], math.exp(v[1])))
        return np.array([m - mean, s - sd])

    fit = optimize.least_squares(residual, x0=[mean, math.log(sd)], xtol=1e-14, ftol=1e-14, gtol=1e-14)
    if np.max(np.abs(fit.fun)) > 1e-8:
        raise ValueError(f"no discretised normal on 1-10 has mean {mean} and SD {sd}")
    return float(fit.x[0]), float(math.exp(fit.x[1]))


def joint_probs(mu_c: float, s_c: float, mu_e: float, s_e: float, rho: float) -> np.ndarray:
    """P(control = i+1, expressive = j+1) as a 10×10 matrix (rows: control)."""
    a = np.concatenate(([-np.inf], (CUTS - mu_c) / s_c, [np.inf]))
    b = np.concatenate(([-np.inf], (CUTS - mu_e) / s_e, [np.inf]))
    grid = np.stack(np.meshgrid(a, b, indexing="ij"), axis=-1).reshape(-1, 2)
    cdf = multivariate_normal(mean=[0.0, 0.0], cov=[[1.0, rho], [rho, 1.0]]).cdf(grid).reshape(11, 11)
    p = cdf[1:, 1:] - cdf[:-1, 1:] - cdf[1:, :-1] + cdf[:-1, :-1]
    return np.clip(p, 0.0, None) / np.clip(p, 0.0, None).sum()


def difference_probs(joint: np.ndarray) -> np.ndarray:
    """P(expressive − control = d), d = −9..9 (index d + 9)."""
    out = np.zeros(19)
    for i in range(10):
        for j in range(10):
            out[j - i + 9] += joint[i, j]
    return out


def paired_moments(joint: np.ndarray) -> dict[str, float]:
    """Means, SDs, correlation and the mean and SD of the differences of a joint distribution."""
    mc, sc = moments(joint.sum(axis=1))
    me, se = moments(joint.sum(axis=0))
    cov = float(RATINGS @ joint @ RATINGS) - mc * me
    d = difference_probs(joint)
    dvals = np.arange(-9, 10)
    dm = float(d @ dvals)
    dsd = float(math.sqrt(max(d @ (dvals - dm) ** 2, 0.0)))
    return {
        "control_mean": mc,
        "control_sd": sc,
        "expressive_mean": me,
        "expressive_sd": se,
        "corr": cov / (sc * se),
        "diff_mean": dm,
        "diff_sd": dsd,
    }


def wilcoxon_r_limit(joint: np.ndarray, n_for_r: str = "pairs") -> float:
    """The large-sample limit of the signed Z/√N of the SPSS-like Wilcoxon signed-rank test.

    With m non-zero differences among n pairs, |D| = v having share q_v among them and
    P(D > 0 | |D| = v) = p_v, average ranks give T+ ≈ m²·S with
    S = Σ_v q_v p_v (F_{v−1} + q_v/2) (F the cumulative shares), the null mean is m²/4 and the
    tie-corrected variance m³(1/12 − Σ q_v³/48), so Z/√m → (S − ¼)/√(1/12 − Σ q_v³/48).
    ``n_for_r`` picks N: ``pairs`` (N = n), ``nonzero`` (N = m) or ``observations`` (N = 2n).
    """
    d = difference_probs(joint)
    p0 = d[9]
    if p0 >= 1.0:
        return 0.0
    pos, neg = d[10:], d[:9][::-1]  # |D| = 1..9
    share = (pos + neg) / (1.0 - p0)
    p_pos = np.divide(pos, pos + neg, out=np.zeros(9), where=(pos + neg) > 0)
    below = np.concatenate(([0.0], np.cumsum(share)[:-1]))
    s = float(np.sum(share * p_pos * (below + share / 2)))
    limit = (s - 0.25) / math.sqrt(1 / 12 - float(np.sum(share**3)) / 48)
    scale = {"nonzero": 1.0, "pairs": math.sqrt(1.0 - p0), "observations": math.sqrt((1.0 - p0) / 2)}
    return limit * scale[n_for_r]


def t_r(dz: float, n: int = PAPER_N) -> float:
    """Rosenthal's r = √(t²/(t²+df)) of a paired t-test on n pairs whose t = dz·√n (signed)."""
    t = dz * math.sqrt(n)
    return t / math.sqrt(t * t + n - 1)


# ----- calibration ------------------------------------------------------------------------
@dataclass(frozen=True)
class Population:
    """One state's simulated population: latent parameters and the effects they give."""

    state: str
    control_mu: float  # latent mean and SD of the control ratings (rating scale units)
    control_sigma: float
    expressive_mu: float
    expressive_sigma: float
    rho: float  # latent correlation
    source: str  # how ρ was set: "t" (published r of a t-test), "wilcoxon", "median"
    joint: np.ndarray  # 10×10 P(control = i+1, expressive = j+1)

    @property
    def moments(self) -> dict[str, float]:
        return paired_moments(self.joint)

    @property
    def dz(self) -> float:
        """Population Cohen's dz = mean difference / SD of the differences."""
        m = self.moments
        return m["diff_mean"] / m["diff_sd"]

    def r(self, test: str, n_for_r: str = "pairs") -> float:
        """The population r of ``test`` ("t": at the paper's N = 41; "wilcoxon": its limit)."""
        return t_r(self.dz) if test == "t" else wilcoxon_r_limit(self.joint, n_for_r)


def _solve_rho(f, target: float) -> float | None:
    """ρ in [−0.98, 0.995] with f(ρ) = target (f increasing), or None if out of reach."""
    lo, hi = -0.98, 0.995
    flo, fhi = f(lo) - target, f(hi) - target
    if flo > 0 or fhi < 0:
        return None
    return float(optimize.brentq(lambda r: f(r) - target, lo, hi, xtol=1e-12))


@cache
def population() -> dict[str, Population]:
    """The calibrated populations of the 14 states (paper order)."""
    marg: dict[str, tuple[float, float, float, float]] = {}
    rho: dict[str, tuple[float, str]] = {}
    for state in STATES:
        row = TABLE2[state]
        mc, sc = solve_marginal(row.control_mean, row.control_sd)
        me, se = solve_marginal(row.expressive_mean, row.expressive_sd)
        marg[state] = (mc, sc, me, se)
        if row.direction == 0:
            continue
        if row.test == "t":
            dz = abs(row.implied_dz())
            target_sd = abs(row.difference) / dz

            def diff_sd(r, m=(mc, sc, me, se)):  # decreasing in ρ; negate to increase
                return -paired_moments(joint_probs(*m, r))["diff_sd"]

            value = _solve_rho(diff_sd, -target_sd)
        else:

            def wil(r, m=(mc, sc, me, se), sign=row.direction):
                return sign * wilcoxon_r_limit(joint_probs(*m, r))

            value = _solve_rho(wil, row.r)
        if value is None:
            raise ValueError(f"{state}: no latent correlation reproduces the published r {row.r}")
        rho[state] = (value, row.test)
    median = float(np.median([v for v, _ in rho.values()]))
    out = {}
    for state in STATES:
        value, source = rho.get(state, (median, "median"))
        m = marg[state]
        out[state] = Population(state, *m, value, source, joint_probs(*m, value))
    return out


# ----- drawing ----------------------------------------------------------------------------
def _latent(participants: int, seed: int | None, presets: str) -> dict[str, np.ndarray]:
    """Per state the (participants, 2) independent standard normals behind the ratings of a set:
    paper2010's from the seed's first stream, the second set's correlated with them by
    :data:`CROSS_SET_RHO` through a third stream."""
    streams = np.random.SeedSequence(seed).spawn(2)[0].spawn(len(STATES))
    first = {
        state: np.random.default_rng(ss).standard_normal((participants, 2))
        for state, ss in zip(STATES, streams, strict=True)
    }
    if presets == DEFAULT_PRESETS:
        return first
    own = np.random.SeedSequence(seed, spawn_key=(2, PRESET_SETS.index(presets))).spawn(len(STATES))
    k = CROSS_SET_RHO
    return {
        state: k * first[state]
        + math.sqrt(1.0 - k * k) * np.random.default_rng(ss).standard_normal((participants, 2))
        for state, ss in zip(STATES, own, strict=True)
    }


def draw_ratings(
    participants: int, seed: int | None = 0, presets: str = DEFAULT_PRESETS
) -> dict[str, np.ndarray]:
    """Per state an (participants, 2) int array of (control, expressive) ratings of a preset set.

    Participant i's ratings depend only on the seed and i (a larger sample extends a smaller one).
    """
    if presets not in PRESET_SETS:
        raise ValueError(f"presets must be one of {', '.join(PRESET_SETS)}, not {presets!r}")
    pops = population()
    latent = _latent(participants, seed, presets)
    out = {}
    for state in STATES:
        p = pops[state]
        z = latent[state]
        shift = SECOND_SET_SHIFT.get(state, 0.0) if presets != DEFAULT_PRESETS else 0.0
        xc = z[:, 0]
        xe = p.rho * z[:, 0] + math.sqrt(1.0 - p.rho**2) * z[:, 1]
        rc = 1 + np.searchsorted(CUTS, p.control_mu + p.control_sigma * xc)
        re = 1 + np.searchsorted(CUTS, p.expressive_mu + shift + p.expressive_sigma * xe)
        out[state] = np.stack([rc, re], axis=1).astype(int)
    return out


def simulate(
    participants: int,
    seed: int | None = 0,
    presets: tuple[str, ...] = (DEFAULT_PRESETS,),
    design: str = "within",
) -> list[Rating]:
    """A long-format data set (see docs/study-data.md) of ``participants`` simulated people.

    ``presets``: the preset sets rated (one or two of library.PRESET_SETS); with two, ``design``
    says whether every participant rates both (``within``: 56 ratings each) or participants
    alternate between them (``between``: the odd-numbered rate the first, the even the second).
    The default, paper2010 alone, gives the same data set as before the sets existed.
    """
    if participants < 1:
        raise ValueError(f"participants must be at least 1, not {participants}")
    presets = tuple(presets)
    unknown = [p for p in presets if p not in PRESET_SETS]
    if not presets or unknown or len(set(presets)) != len(presets):
        raise ValueError(
            f"presets must be distinct names of {', '.join(PRESET_SETS)}, not {', '.join(presets) or 'none'}"
        )
    if design not in DESIGNS:
        raise ValueError(f"design must be within or between, not {design!r}")
    ratings = {p: draw_ratings(participants, seed, p) for p in presets}
    order_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])
    width = max(3, len(str(participants)))
    rows: list[Rating] = []
    for i in range(participants):
        pid = f"P{i + 1:0{width}d}"
        clock = START + dt.timedelta(seconds=float(order_rng.uniform(0, 30 * 86400)))
        if len(presets) == 1:
            blocks = presets
        elif design == "between":
            blocks = (presets[i % len(presets)],)
        else:
            blocks = tuple(presets[k] for k in order_rng.permutation(len(presets)))
        position = 0
        for block in blocks:
            for s in order_rng.permutation(len(STATES)):
                state = STATES[s]
                for c in order_rng.permutation(2):
                    position += 1
                    rt = int(round(float(order_rng.lognormal(math.log(9000.0), 0.35))))
                    clock += dt.timedelta(milliseconds=rt + 1000)
                    rows.append(
                        Rating(
                            pid,
                            state,
                            CONDITIONS[c],
                            position,
                            int(ratings[block][state][i, c]),
                            rt,
                            clock.replace(microsecond=clock.microsecond // 1000 * 1000),
                            0,
                            block,
                        )
                    )
    return rows


def parameters_table() -> str:
    """A Markdown table of the calibrated populations (what ``simulate --parameters`` prints)."""
    head = (
        "| state | test | latent μ (SD) control | latent μ (SD) expressive | latent ρ | ρ from | "
        "mean (SD) control | mean (SD) expressive | rating corr | dz | population r | published r |"
    )
    lines = [head, "|" + "---|" * 12]
    for state, p in population().items():
        row = TABLE2[state]
        m = p.moments
        lines.append(
            f"| {state} | {row.test} | {p.control_mu:.3f} ({p.control_sigma:.3f}) | "
            f"{p.expressive_mu:.3f} ({p.expressive_sigma:.3f}) | {p.rho:.4f} | {p.source} | "
            f"{m['control_mean']:.3f} ({m['control_sd']:.3f}) | {m['expressive_mean']:.3f} "
            f"({m['expressive_sd']:.3f}) | {m['corr']:.4f} | {p.dz:+.4f} | {abs(p.r(row.test)):.4f} | "
            f"{row.r:.3f} |"
        )
    return "\n".join(lines) + "\n"
