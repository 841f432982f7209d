"""Table 2 of the paper (de Melo, Kenny & Gratch 2010) as published: the numbers as data.

Each row holds what the paper prints, nothing derived: mean (SD) per condition, the test used
(``"t"`` = dependent t-test, footnote a; ``"wilcoxon"`` = Wilcoxon signed-rank, footnote b), the
two-sided significance as printed with three decimals (``0.000`` means p < .0005) and the effect
size r after Rosenthal (always printed unsigned). N = 41 participants rated every state in both
conditions. Derived values (the t implied by r, the direction) are functions below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..library import STATES

N = 41
"""Participants in the paper's study (every one rated both conditions of every state)."""

ALPHA = 0.05
"""The significance level of the paper's ``*`` (p < 0.05) and of its normality decisions."""


@dataclass(frozen=True)
class PublishedRow:
    """One row of Table 2 as printed."""

    state: str
    control_mean: float
    control_sd: float
    expressive_mean: float
    expressive_sd: float
    test: str  # "t" or "wilcoxon"
    p: float  # two-sided, three decimals as printed (0.000 means < .0005)
    r: float  # Rosenthal's r, unsigned, three decimals as printed
    significant: bool  # the row's "*"

    @property
    def difference(self) -> float:
        """Expressive minus control mean (positive: the hypothesis' direction)."""
        return self.expressive_mean - self.control_mean

    @property
    def direction(self) -> int:
        """The sign of the mean difference: +1, -1, or 0 (disgust's means are equal)."""
        d = round(self.difference, 2)
        return (d > 0) - (d < 0)

    def implied_t(self, df: int = N - 1) -> float:
        """The t that gives this row's r with ``df`` degrees of freedom (r = √(t²/(t²+df))),
        signed like the mean difference. Meaningful for the t-test rows."""
        return self.direction * self.r * math.sqrt(df / (1.0 - self.r**2))

    def implied_dz(self) -> float:
        """Cohen's dz (mean difference / SD of the differences) implied by r with N = 41."""
        return self.implied_t() / math.sqrt(N)


def _row(state, cm, csd, em, esd, test, p, r, sig) -> PublishedRow:
    return PublishedRow(state, cm, csd, em, esd, test, p, r, sig)


TABLE2: dict[str, PublishedRow] = {
    row.state: row
    for row in (
        _row("excitement", 2.51, 1.69, 4.37, 2.21, "t", 0.000, 0.657, True),
        _row("relaxation", 5.71, 2.25, 5.76, 2.50, "wilcoxon", 0.850, 0.034, False),
        _row("focus", 5.85, 2.01, 5.05, 1.99, "t", 0.003, 0.444, True),
        _row("pain", 4.88, 1.98, 6.24, 2.49, "t", 0.000, 0.696, True),
        _row("relief", 4.27, 2.12, 5.46, 2.12, "t", 0.000, 0.537, True),
        _row("boredom", 4.98, 2.06, 5.76, 2.52, "t", 0.009, 0.398, True),
        _row("anger", 5.90, 2.14, 7.07, 2.31, "t", 0.000, 0.550, True),
        _row("fear", 5.59, 2.21, 7.17, 2.13, "wilcoxon", 0.000, 0.602, True),
        _row("panic", 4.90, 2.15, 7.17, 2.26, "t", 0.000, 0.738, True),
        _row("disgust", 6.46, 2.23, 6.46, 2.35, "t", 1.000, 0.000, False),
        _row("surprise", 6.34, 2.33, 6.15, 2.37, "t", 0.587, 0.086, False),
        _row("startle", 6.56, 1.83, 7.32, 1.78, "t", 0.002, 0.468, True),
        _row("sadness", 6.46, 2.37, 6.71, 2.27, "t", 0.230, 0.189, False),
        _row("joy", 6.15, 2.19, 6.29, 2.40, "t", 0.635, 0.076, False),
    )
}

assert tuple(TABLE2) == STATES, "Table 2 lists the 14 states in the paper's order"
