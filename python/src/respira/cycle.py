"""Respiration cycles: immutable shapes over normalised cycle time.

A cycle maps normalised time τ ∈ [0, 1] to a shape value s ∈ [0, 1] (0 = the layer's low depth,
1 = its high depth). It never stores a playhead: timing (rate, pauses, irregularity) belongs to
the run that plays it (see ``run.py``). See spec/MODEL.md §2.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field

from .pchip import hermite, hermite_derivative, pchip_slopes

KINDS = ("linear", "sine", "keyframe", "spline", "hold")
DOMAINS = ("relative", "absolute")
#: Default depth range of linear and sine cycles: the study's quiet breathing.
QUIET_DEPTH = (0.05, 0.25)
#: The volume a hold keeps when nothing played before it (the end of a quiet expiration).
REST_VOLUME = QUIET_DEPTH[0]


@dataclass(frozen=True)
class Cycle:
    """A compiled cycle shape.

    kind: ``linear`` | ``sine`` | ``keyframe`` | ``spline`` | ``hold``.
    domain: ``relative`` (time-warped to the layer's rate) or ``absolute`` (seconds).
    length: seconds of the breathing part for absolute cycles and holds; ``None`` if relative.
    knots: normalised knot times τ (first 0, last 1) and shape values s.
    natural_depth: the depth range the cycle was written in (keyframe volumes' min and max).
    post_inspiratory_pause / post_expiratory_pause: seconds held at the first maximum / the end.
    """

    kind: str
    domain: str
    length: float | None
    taus: tuple[float, ...]
    shape: tuple[float, ...]
    natural_depth: tuple[float, float]
    post_inspiratory_pause: float = 0.0
    post_expiratory_pause: float = 0.0
    slopes: tuple[float, ...] = field(default=(), repr=False, compare=False)
    peak_index: int = field(default=0, compare=False)

    # ----- construction -------------------------------------------------------------------
    @staticmethod
    def periodic(
        kind: str,
        ie_ratio: float = 1.0,
        post_inspiratory_pause: float = 0.0,
        post_expiratory_pause: float = 0.0,
    ) -> Cycle:
        """A ``linear`` or ``sine`` cycle: low → high → low, peak at I/(I+E)."""
        f = ie_ratio / (1.0 + ie_ratio)
        return Cycle._make(
            kind,
            "relative",
            None,
            (0.0, f, 1.0),
            (0.0, 1.0, 0.0),
            QUIET_DEPTH,
            post_inspiratory_pause,
            post_expiratory_pause,
        )

    @staticmethod
    def keyframes(
        kind: str,
        domain: str,
        times: tuple[float, ...],
        volumes: tuple[float, ...],
        post_inspiratory_pause: float = 0.0,
        post_expiratory_pause: float = 0.0,
    ) -> Cycle:
        """A ``keyframe`` (piecewise linear) or ``spline`` (PCHIP) cycle through the knots."""
        times = tuple(float(t) for t in times)
        volumes = tuple(float(v) for v in volumes)
        length = times[-1] if domain == "absolute" else None
        taus = tuple(t / times[-1] for t in times)
        lo, hi = min(volumes), max(volumes)
        span = hi - lo
        shape = tuple((v - lo) / span if span > 0 else 0.0 for v in volumes)
        return Cycle._make(
            kind, domain, length, taus, shape, (lo, hi), post_inspiratory_pause, post_expiratory_pause
        )

    @staticmethod
    def hold(duration: float) -> Cycle:
        """A breath suspension: the volume it starts from, held for ``duration`` seconds."""
        return Cycle._make("hold", "absolute", duration, (0.0, 1.0), (0.0, 0.0), (0.0, 0.0), 0.0, 0.0)

    @staticmethod
    def _make(kind, domain, length, taus, shape, natural_depth, pause_in, pause_ex) -> Cycle:
        slopes = tuple(pchip_slopes(taus, shape)) if kind == "spline" else ()
        peak = max(shape)
        peak_index = shape.index(peak)
        return Cycle(
            kind,
            domain,
            length,
            tuple(taus),
            tuple(shape),
            natural_depth,
            pause_in,
            pause_ex,
            slopes,
            peak_index,
        )

    # ----- evaluation ---------------------------------------------------------------------
    @property
    def relative(self) -> bool:
        """True when the cycle is time-warped to the layer's rate."""
        return self.domain == "relative"

    @property
    def peak(self) -> float:
        """τ of the first maximum: where inspiration ends."""
        return self.taus[self.peak_index]

    def segment(self, tau: float) -> int:
        """Index k of the knot interval [τ_k, τ_k+1] holding ``tau`` (clamped)."""
        k = bisect_right(self.taus, tau) - 1
        return 0 if k < 0 else min(k, len(self.taus) - 2)

    def __call__(self, tau: float) -> float:
        """Shape value s(τ) ∈ [0, 1] (scipy-style: ``cycle(tau)``; the same as :meth:`value`)."""
        return self.value(tau)

    def value(self, tau: float) -> float:
        """Shape value s(τ) ∈ [0, 1]; τ outside [0, 1] is clamped."""
        tau = 0.0 if tau < 0.0 else 1.0 if tau > 1.0 else tau
        taus, shape = self.taus, self.shape
        k = self.segment(tau)
        t0 = taus[k]
        h = taus[k + 1] - t0
        a = (tau - t0) / h
        y0, y1 = shape[k], shape[k + 1]
        kind = self.kind
        if kind == "spline":
            return hermite(y0, y1, self.slopes[k], self.slopes[k + 1], h, a)
        if kind == "sine":
            a = 0.5 - 0.5 * math.cos(math.pi * a)
        return y0 + (y1 - y0) * a

    def derivative(self, tau: float) -> float:
        """ds/dτ: airflow in shape units per cycle (multiply by depth span / period for 1/s)."""
        tau = 0.0 if tau < 0.0 else 1.0 if tau > 1.0 else tau
        k = self.segment(tau)
        t0 = self.taus[k]
        h = self.taus[k + 1] - t0
        a = (tau - t0) / h
        y0, y1 = self.shape[k], self.shape[k + 1]
        if self.kind == "spline":
            return hermite_derivative(y0, y1, self.slopes[k], self.slopes[k + 1], h, a)
        if self.kind == "sine":
            return (y1 - y0) * 0.5 * math.pi * math.sin(math.pi * a) / h
        return (y1 - y0) / h
