/**
 * Respiration cycles: immutable shapes over normalised cycle time.
 *
 * A cycle maps normalised time τ ∈ [0, 1] to a shape value s ∈ [0, 1] (0 = the layer's low
 * depth, 1 = its high depth). It never stores a playhead: timing (rate, pauses, irregularity)
 * belongs to the run that plays it (see `run.ts`). See spec/MODEL.md §2.
 *
 * @module
 */

import { hermite, hermiteDerivative, pchipSlopes } from "./pchip.js";

/** The cycle kinds (spec/MODEL.md §2). */
export const KINDS = Object.freeze(["linear", "sine", "keyframe", "spline", "hold"] as const);
/** A cycle kind. */
export type Kind = (typeof KINDS)[number];
/** The time domains: `relative` cycles are time-warped to the layer's rate. */
export const DOMAINS = Object.freeze(["relative", "absolute"] as const);
/** A time domain. */
export type Domain = (typeof DOMAINS)[number];
/** Default depth range of linear and sine cycles: the study's quiet breathing. */
export const QUIET_DEPTH: readonly [number, number] = Object.freeze([0.05, 0.25] as [number, number]);
/** The volume a hold keeps when nothing played before it (the end of a quiet expiration). */
export const REST_VOLUME = QUIET_DEPTH[0];

const LINEAR = 0;
const SINE = 1;
const SPLINE = 2;

/** Python's `bisect_right(taus, tau) - 1`, clamped to a knot interval. */
function segmentOf(taus: Float64Array, tau: number): number {
  let lo = 0;
  let hi = taus.length;
  while (lo < hi) {
    const mid = (lo + hi) >>> 1;
    if (tau < taus[mid]) hi = mid;
    else lo = mid + 1;
  }
  const k = lo - 1;
  const last = taus.length - 2;
  return k < 0 ? 0 : k > last ? last : k;
}

/**
 * A compiled cycle shape: immutable data. Build one with {@link Cycle.periodic},
 * {@link Cycle.keyframes} or {@link Cycle.hold} (or from JSON with `loadLayer`).
 */
export class Cycle {
  /** `linear` | `sine` | `keyframe` | `spline` | `hold`. */
  readonly kind: Kind;
  /** `relative` (time-warped to the layer's rate) or `absolute` (seconds). */
  readonly domain: Domain;
  /** Seconds of the breathing part for absolute cycles and holds; `null` if relative. */
  readonly length: number | null;
  /** Normalised knot times τ (first 0, last 1, strictly increasing). */
  readonly taus: readonly number[];
  /** Shape value s ∈ [0, 1] at each knot. */
  readonly shape: readonly number[];
  /** The depth range the cycle was written in (keyframe volumes' min and max). */
  readonly naturalDepth: readonly [number, number];
  /** Seconds held at the first maximum τp (≥ 0; default 0). */
  readonly postInspiratoryPause: number;
  /** Seconds held at the end of the cycle τ = 1 (≥ 0; default 0). */
  readonly postExpiratoryPause: number;
  /** PCHIP slopes ds/dτ at the knots (`spline` cycles only; empty otherwise). */
  readonly slopes: readonly number[];
  /** Index of the first knot whose shape value is the largest. */
  readonly peakIndex: number;
  /** τ of the first maximum: where inspiration ends (Python: the `peak` property). */
  readonly peak: number;
  /** True when the cycle is time-warped to the layer's rate (Python: the `relative` property). */
  readonly relative: boolean;
  private readonly code: number;
  // unboxed copies for evaluation
  private readonly _taus: Float64Array;
  private readonly _shape: Float64Array;
  private readonly _slopes: Float64Array;

  private constructor(
    kind: Kind,
    domain: Domain,
    length: number | null,
    taus: readonly number[],
    shape: readonly number[],
    naturalDepth: readonly [number, number],
    pauseIn: number,
    pauseEx: number,
  ) {
    this.kind = kind;
    this.domain = domain;
    this.length = length;
    this.taus = Object.freeze([...taus]);
    this.shape = Object.freeze([...shape]);
    this.naturalDepth = Object.freeze([naturalDepth[0], naturalDepth[1]] as [number, number]);
    this.postInspiratoryPause = pauseIn;
    this.postExpiratoryPause = pauseEx;
    this.slopes = Object.freeze(kind === "spline" ? pchipSlopes(taus, shape) : []);
    let peak = -Infinity;
    let peakIndex = 0;
    for (let i = 0; i < shape.length; i++) {
      if (shape[i] > peak) {
        peak = shape[i];
        peakIndex = i;
      }
    }
    this.peakIndex = peakIndex;
    this.peak = this.taus[peakIndex];
    this.relative = domain === "relative";
    this.code = kind === "spline" ? SPLINE : kind === "sine" ? SINE : LINEAR;
    this._taus = Float64Array.from(this.taus);
    this._shape = Float64Array.from(this.shape);
    this._slopes = Float64Array.from(this.slopes);
    Object.freeze(this);
  }

  // ----- construction -----------------------------------------------------------------------

  /** A `linear` or `sine` cycle: low → high → low, peak at I/(I+E). */
  static periodic(
    kind: "linear" | "sine",
    ieRatio = 1.0,
    postInspiratoryPause = 0.0,
    postExpiratoryPause = 0.0,
  ): Cycle {
    const f = ieRatio / (1.0 + ieRatio);
    return new Cycle(
      kind,
      "relative",
      null,
      [0.0, f, 1.0],
      [0.0, 1.0, 0.0],
      QUIET_DEPTH,
      postInspiratoryPause,
      postExpiratoryPause,
    );
  }

  /** A `keyframe` (piecewise linear) or `spline` (PCHIP) cycle through the knots. */
  static keyframes(
    kind: "keyframe" | "spline",
    domain: Domain,
    times: readonly number[],
    volumes: readonly number[],
    postInspiratoryPause = 0.0,
    postExpiratoryPause = 0.0,
  ): Cycle {
    const last = times[times.length - 1];
    const length = domain === "absolute" ? last : null;
    const taus = times.map((t) => t / last);
    let lo = Infinity;
    let hi = -Infinity;
    for (const v of volumes) {
      if (v < lo) lo = v;
      if (v > hi) hi = v;
    }
    const span = hi - lo;
    const shape = volumes.map((v) => (span > 0 ? (v - lo) / span : 0.0));
    return new Cycle(kind, domain, length, taus, shape, [lo, hi], postInspiratoryPause, postExpiratoryPause);
  }

  /** A breath suspension: the volume it starts from, held for `duration` seconds. */
  static hold(duration: number): Cycle {
    return new Cycle("hold", "absolute", duration, [0.0, 1.0], [0.0, 0.0], [0.0, 0.0], 0.0, 0.0);
  }

  // ----- evaluation -------------------------------------------------------------------------

  /** Index k of the knot interval [τ_k, τ_k+1] holding `tau` (clamped). */
  segment(tau: number): number {
    return segmentOf(this._taus, tau);
  }

  /** Shape value s(τ) ∈ [0, 1] (Python: `cycle(tau)`). */
  value(tau: number): number {
    tau = tau < 0.0 ? 0.0 : tau > 1.0 ? 1.0 : tau;
    const taus = this._taus;
    const k = segmentOf(taus, tau);
    const t0 = taus[k];
    const h = taus[k + 1] - t0;
    const a = (tau - t0) / h;
    const y0 = this._shape[k];
    const y1 = this._shape[k + 1];
    if (this.code === LINEAR) return y0 + (y1 - y0) * a;
    return this.curved(k, y0, y1, h, a);
  }

  private curved(k: number, y0: number, y1: number, h: number, a: number): number {
    if (this.code === SPLINE) return hermite(y0, y1, this._slopes[k], this._slopes[k + 1], h, a);
    return y0 + (y1 - y0) * (0.5 - 0.5 * Math.cos(Math.PI * a));
  }

  /** ds/dτ: airflow in shape units per cycle (multiply by depth span / period for 1/s). */
  derivative(tau: number): number {
    tau = tau < 0.0 ? 0.0 : tau > 1.0 ? 1.0 : tau;
    const k = segmentOf(this._taus, tau);
    const t0 = this._taus[k];
    const h = this._taus[k + 1] - t0;
    const a = (tau - t0) / h;
    const y0 = this._shape[k];
    const y1 = this._shape[k + 1];
    if (this.code === SPLINE) {
      return hermiteDerivative(y0, y1, this._slopes[k], this._slopes[k + 1], h, a);
    }
    if (this.code === SINE) return ((y1 - y0) * 0.5 * Math.PI * Math.sin(Math.PI * a)) / h;
    return (y1 - y0) / h;
  }
}
