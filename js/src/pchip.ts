/**
 * Monotone piecewise cubic Hermite interpolation (PCHIP).
 *
 * The slopes are those of `scipy.interpolate.PchipInterpolator` (Fritsch–Butland weighted
 * harmonic means inside, the shape-preserving three-point formula at the ends), computed with
 * the same operations in the same order as `python/src/respira/pchip.py`, so a `spline` cycle
 * gives the same numbers in both runtimes.
 *
 * @module
 */

function sign(x: number): number {
  return x > 0 ? 1 : x < 0 ? -1 : 0;
}

function edgeSlope(h0: number, h1: number, m0: number, m1: number): number {
  const d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
  if (sign(d) !== sign(m0)) return 0.0;
  if (sign(m0) !== sign(m1) && Math.abs(d) > 3.0 * Math.abs(m0)) return 3.0 * m0;
  return d;
}

/** Slopes dy/dx at each knot; `x` strictly increasing, at least two knots. */
export function pchipSlopes(x: readonly number[], y: readonly number[]): number[] {
  const n = x.length;
  const h: number[] = [];
  const m: number[] = [];
  for (let k = 0; k < n - 1; k++) h.push(x[k + 1] - x[k]);
  for (let k = 0; k < n - 1; k++) m.push((y[k + 1] - y[k]) / h[k]);
  if (n === 2) return [m[0], m[0]];
  const d: number[] = new Array<number>(n).fill(0.0);
  for (let k = 1; k < n - 1; k++) {
    const a = m[k - 1];
    const b = m[k];
    if (sign(a) !== sign(b) || a === 0.0 || b === 0.0) {
      d[k] = 0.0;
    } else {
      const w1 = 2.0 * h[k] + h[k - 1];
      const w2 = h[k] + 2.0 * h[k - 1];
      d[k] = (w1 + w2) / (w1 / a + w2 / b);
    }
  }
  d[0] = edgeSlope(h[0], h[1], m[0], m[1]);
  d[n - 1] = edgeSlope(h[n - 2], h[n - 3], m[n - 2], m[n - 3]);
  return d;
}

/** Cubic Hermite value at fraction `a` ∈ [0, 1] of a segment of width `h`. */
export function hermite(y0: number, y1: number, d0: number, d1: number, h: number, a: number): number {
  const a2 = a * a;
  const a3 = a2 * a;
  return (
    (2.0 * a3 - 3.0 * a2 + 1.0) * y0 +
    (a3 - 2.0 * a2 + a) * h * d0 +
    (-2.0 * a3 + 3.0 * a2) * y1 +
    (a3 - a2) * h * d1
  );
}

/** d/dx of {@link hermite} (per unit of x, not of `a`). */
export function hermiteDerivative(
  y0: number,
  y1: number,
  d0: number,
  d1: number,
  h: number,
  a: number,
): number {
  const a2 = a * a;
  return (
    ((6.0 * a2 - 6.0 * a) * y0) / h +
    (3.0 * a2 - 4.0 * a + 1.0) * d0 +
    ((-6.0 * a2 + 6.0 * a) * y1) / h +
    (3.0 * a2 - 2.0 * a) * d1
  );
}
