"""Monotone piecewise cubic Hermite interpolation (PCHIP).

The slopes are those of ``scipy.interpolate.PchipInterpolator`` (Fritsch–Butland weighted
harmonic means inside, the shape-preserving three-point formula at the ends), so a ``spline``
cycle equals scipy's curve. The engine does not need scipy: only the tests compare against it
(and the avatar, render and study extras use it for other things).
"""

from __future__ import annotations

from collections.abc import Sequence


def _sign(x: float) -> int:
    return 1 if x > 0 else -1 if x < 0 else 0


def _edge_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if _sign(d) != _sign(m0):
        return 0.0
    if _sign(m0) != _sign(m1) and abs(d) > 3.0 * abs(m0):
        return 3.0 * m0
    return d


def pchip_slopes(x: Sequence[float], y: Sequence[float]) -> list[float]:
    """Slopes dy/dx at each knot; ``x`` strictly increasing, at least two knots."""
    n = len(x)
    h = [x[k + 1] - x[k] for k in range(n - 1)]
    m = [(y[k + 1] - y[k]) / h[k] for k in range(n - 1)]
    if n == 2:
        return [m[0], m[0]]
    d = [0.0] * n
    for k in range(1, n - 1):
        a, b = m[k - 1], m[k]
        if _sign(a) != _sign(b) or a == 0.0 or b == 0.0:
            d[k] = 0.0
        else:
            w1 = 2.0 * h[k] + h[k - 1]
            w2 = h[k] + 2.0 * h[k - 1]
            d[k] = (w1 + w2) / (w1 / a + w2 / b)
    d[0] = _edge_slope(h[0], h[1], m[0], m[1])
    d[-1] = _edge_slope(h[-1], h[-2], m[-1], m[-2])
    return d


def hermite(y0: float, y1: float, d0: float, d1: float, h: float, a: float) -> float:
    """Cubic Hermite value at fraction ``a`` ∈ [0, 1] of a segment of width ``h``."""
    a2 = a * a
    a3 = a2 * a
    return (
        (2.0 * a3 - 3.0 * a2 + 1.0) * y0
        + (a3 - 2.0 * a2 + a) * h * d0
        + (-2.0 * a3 + 3.0 * a2) * y1
        + (a3 - a2) * h * d1
    )


def hermite_derivative(y0: float, y1: float, d0: float, d1: float, h: float, a: float) -> float:
    """d/dx of :func:`hermite` (per unit of x, not of ``a``)."""
    a2 = a * a
    return (
        (6.0 * a2 - 6.0 * a) * y0 / h
        + (3.0 * a2 - 4.0 * a + 1.0) * d0
        + (-6.0 * a2 + 6.0 * a) * y1 / h
        + (3.0 * a2 - 2.0 * a) * d1
    )
