/**
 * Many breathers at once, in typed arrays: a crowd breathing one looping layer (spec/MODEL.md
 * §2–§5, §8). The twin of Python's `respira.batch` (`python/src/respira/batch.py`).
 *
 * Scope. Every breather of a {@link BreatherBatch} plays the same single looping layer: a
 * {@link Pattern} whose only layer repeats `"infinite"` with a `relative` cycle of kind
 * `linear`, `sine`, `keyframe` or `spline` (pauses, `ie_ratio` and the layer's irregularity
 * included). Per breather it keeps the rate (breaths/min), the depth (lo, hi), the seed of the
 * irregularity, the balance and a phase offset. There is no layer stack in the arrays: no
 * gestures, suspensions, push/pop or events — use {@link Breather} for characters that need
 * them. Within that scope, breather `i` of a batch gives the same volume and weights (within
 * rounding, 1e-9) as a `Breather` playing that layer with the same rate, depth and seed, given
 * the same `setRate` / `setDepth` / `setBalance` / `speak` / `blendTo` commands at the same
 * times, whatever the step sizes (a boundary less than 1e-10 s ahead counts as reached, as for
 * a `Breather`).
 *
 * `setRate`, `setDepth` and `setBalance` act on the arrays. `speak` and `blendTo` need a stack: a
 * breather given one leaves the arrays and is played from then on by a `Breather` of its own,
 * made from its state at that moment (its run, depth and its glide, pending changes,
 * irregularity count, balance and its glide), so nothing jumps; the batch advances it in
 * `update` and reads it into `volume`, `weights`, `balance`, `depths` and `rates` (its events
 * are not kept). A breather whose speech is over and that plays the batch's own layer again
 * (its stack is that one entry, nothing queued) returns to the arrays at the next `update`;
 * after a `blendTo` it plays another layer and stays on its own `Breather`. The others keep the
 * arrays' speed: `update` and the kernels are unchanged while no breather is on its own.
 *
 * Memory: 76 bytes per breather (rate, depth, the run's start, period and its reciprocal, end,
 * anchor and span, each a `Float64Array`, and the seed), plus 16 when the layer is irregular
 * (amplitude factor, noise hash, run count), 4 for keyframe cycles of more than 8 inner knots
 * (the cached knot interval), 8 for per-breather balances (40 more once they have glided, and 8
 * for per-breather base balances), 8–16 once `at_cycle_end` changes have been given, 48 once
 * immediate depth changes have glided (the glides, and the depths and spans they give now; kept
 * for the next glide, where Python drops them), 8 once a breather has come back from its own
 * `Breather` (the count of its entries, on which a later blend's noise depends); and a
 * `Breather` for each breather on its own.
 *
 * Arithmetic: the same formulas as Python's batch, but for the kernels' speed-ups (products by
 * the reciprocals of the period, of the knot intervals and of τa, each interval's shape as a
 * polynomial in τ − τ_k, a polynomial sine): they differ from it by rounding only (about 1e-16).
 *
 * @module
 */

import { blendTarget } from "./blend.js";
import {
  AT_CYCLE_END,
  BALANCE,
  BALANCE_RAMP,
  BLEND_RANGE,
  Breather,
  DEPTH_RAMP,
  MAX_DT,
  RAMP_RANGE,
  SNAP,
  checkNumber,
  checkTransition,
  type Transition,
} from "./breather.js";
import type { Entry } from "./entry.js";
import { CommandError, PatternError, show } from "./errors.js";
import { GOLDEN, mix32 } from "./noise.js";
import { INFINITE, Pattern, type Layer } from "./pattern.js";
import { Ramp } from "./ramp.js";
import { Run } from "./run.js";
import { Utterance, checkOptions, type SpeakOptions } from "./speech.js";
import { RATE_RANGE } from "./validate.js";

/** The cycle kinds a batch plays (holds only make sense on a stack). */
export const KINDS = Object.freeze(["linear", "sine", "keyframe", "spline"] as const);
/** A cycle kind a batch plays. */
export type BatchKind = (typeof KINDS)[number];

/** Numbers for every breather: one for all, or one per breather (an array or typed array). */
export type PerBreather = number | ArrayLike<number>;
/** A depth (lo, hi) for all, or one pair per breather. */
export type DepthsArgument = readonly [number, number] | ArrayLike<readonly [number, number]>;
/**
 * Which breathers a command acts on: a boolean mask of length `n`, or indices (an array of
 * whole numbers, an integer typed array, or one index). Omitted or `null`: all of them.
 */
export type Where = ArrayLike<boolean> | ArrayLike<number> | number | null;

/** Options of a {@link BreatherBatch} (Python's keyword arguments; `null` = not given). */
export interface BatchOptions {
  /** Breaths/min in [1, 120]; one for all or one per breather (default: the layer's rate). */
  rates?: PerBreather | null;
  /** (lo, hi), 0 ≤ lo < hi ≤ 1; one pair for all or `n` pairs (default: the layer's depth). */
  depths?: DepthsArgument | null;
  /** 32-bit unsigned integers for the irregularity; one for all or `n` (default 0). */
  seeds?: PerBreather | null;
  /** In [0, 1): the fraction of its first run each breather has played at time 0 (default 0). */
  phases?: PerBreather | null;
  /** Thoracic share in [0, 1], one for all or `n` (default 0.5). */
  balance?: PerBreather;
}

/** The breathers a command acts on (Python's `where=` keyword). */
export interface WhereOption {
  where?: Where;
}

/** Options of {@link BreatherBatch.speak}: a `Breather`'s, and `where`. */
export interface BatchSpeakOptions extends SpeakOptions, WhereOption {}

/** What the batch reads and sets of a `Breather` it plays a breather on (its private state). */
interface Inside {
  _time: number;
  _next: number;
  _serial: number;
  _baseBalance: number;
  readonly _stack: Entry[];
  readonly _queue: unknown[];
  readonly _balance: Ramp;
  _emit: (...args: never[]) => void;
}

const inside = (b: Breather): Inside => b as unknown as Inside;

/** Set `ramp` to go from `start` at `t0` to `end` over `duration` (0: at `end` already). */
function setRamp(ramp: Ramp, start: number, end: number, t0: number, duration: number): void {
  ramp.to(start, t0, 0.0);
  ramp.to(end, t0, duration);
}

/** The entry a Breather's `setRate` addresses (the topmost with a relative cycle). */
function rated(b: Breather): Entry {
  const stack = inside(b)._stack;
  for (let i = stack.length - 1; i >= 0; i--) if (stack[i].layer.cycle.relative) return stack[i];
  return stack[0];
}

/** The entry a Breather's `setDepth` addresses (the topmost that is not a hold). */
function deep(b: Breather): Entry {
  const stack = inside(b)._stack;
  for (let i = stack.length - 1; i >= 0; i--) if (stack[i].layer.cycle.kind !== "hold") return stack[i];
  return stack[0];
}

/** A buffer the batch writes numbers into. */
export type Floats = Float32Array | Float64Array;

// ----- numpy's view of JavaScript values, for Python's messages --------------------------------

interface Info {
  shape: number[];
  dtype: string;
  flat: unknown[];
}

const TYPED: [abstract new (...args: never[]) => ArrayBufferView, string][] = [
  [Float64Array, "float64"],
  [Float32Array, "float32"],
  [Int8Array, "int8"],
  [Int16Array, "int16"],
  [Int32Array, "int32"],
  [Uint8Array, "uint8"],
  [Uint8ClampedArray, "uint8"],
  [Uint16Array, "uint16"],
  [Uint32Array, "uint32"],
  [BigInt64Array, "int64"],
  [BigUint64Array, "uint64"],
];

const isNumeric = (dtype: string): boolean => /^(u?int|float)\d+$/.test(dtype);
const isInteger = (dtype: string): boolean => /^u?int\d+$/.test(dtype);

/** The dtype numpy gives an array of these dtypes (the cases JSON-like values meet). */
function promote(dtypes: string[]): string {
  const first = dtypes[0];
  if (dtypes.every((d) => d === first)) return first;
  if (dtypes.includes("object")) return "object";
  if (dtypes.some((d) => d.startsWith("<U"))) {
    // numbers become strings: numpy sizes them as 5 (bool), 21 (int) or 32 (float) characters
    let size = 0;
    for (const d of dtypes) {
      const s = d.startsWith("<U") ? Number(d.slice(2)) : d === "bool" ? 5 : isInteger(d) ? 21 : 32;
      if (s > size) size = s;
    }
    return `<U${size}`;
  }
  if (dtypes.some((d) => d.startsWith("float"))) return "float64";
  if (dtypes.some((d) => isInteger(d))) return "int64";
  return "bool";
}

/** What `np.asarray(value)` would make of `value`: its shape, dtype and elements. */
function inspect(value: unknown): Info {
  if (ArrayBuffer.isView(value) && !(value instanceof DataView)) {
    const dtype = TYPED.find(([type]) => value instanceof type)?.[1] ?? "object";
    const flat = Array.from(value as unknown as ArrayLike<number | bigint>, (x) => Number(x));
    return { shape: [flat.length], dtype, flat };
  }
  if (Array.isArray(value)) {
    if (value.length === 0) return { shape: [0], dtype: "float64", flat: [] };
    const items = value.map(inspect);
    const sub = items[0].shape;
    const regular = items.every(
      (x) => x.shape.length === sub.length && x.shape.every((d, i) => d === sub[i]),
    );
    if (!regular) return { shape: [value.length], dtype: "object", flat: value };
    return {
      shape: [value.length, ...sub],
      dtype: promote(items.map((x) => x.dtype)),
      flat: items.flatMap((x) => x.flat),
    };
  }
  switch (typeof value) {
    case "number":
      return { shape: [], dtype: Number.isInteger(value) ? "int64" : "float64", flat: [value] };
    case "bigint":
      return { shape: [], dtype: "int64", flat: [Number(value)] };
    case "boolean":
      return { shape: [], dtype: "bool", flat: [value] };
    case "string":
      return { shape: [], dtype: `<U${value.length}`, flat: [value] };
    default:
      return { shape: [], dtype: "object", flat: [value] };
  }
}

/** A shape as Python prints the tuple: `()`, `(3,)`, `(3, 2)`. */
function shapeText(shape: readonly number[]): string {
  return shape.length === 1 ? `(${shape[0]},)` : `(${shape.join(", ")})`;
}

function sameShape(shape: readonly number[], ...want: number[]): boolean {
  return shape.length === want.length && shape.every((d, i) => d === want[i]);
}

/** Python's `type(value).__name__` for the values a caller may pass. */
function typeName(value: unknown): string {
  if (value === null || value === undefined) return "NoneType";
  switch (typeof value) {
    case "boolean":
      return "bool";
    case "number":
      return Number.isInteger(value) ? "int" : "float";
    case "bigint":
      return "int";
    case "string":
      return "str";
    case "function":
      return "function";
    case "symbol":
      return "symbol";
    default:
      break;
  }
  if (Array.isArray(value)) return "list";
  if (ArrayBuffer.isView(value)) return "ndarray";
  const proto = Object.getPrototypeOf(value) as object | null;
  if (proto === null || proto === Object.prototype) return "dict";
  return (proto as { constructor?: { name?: string } }).constructor?.name || "object";
}

/**
 * `value` (a number, or an array of `n` numbers) as a new Float64Array of `n`, checked to be
 * finite and in [lo, hi] (or [lo, hi) with `hiOpen`). Errors name the first bad one.
 */
function floats(
  name: string,
  value: unknown,
  n: number,
  lo: number,
  hi: number,
  unit = "",
  hiOpen = false,
): Float64Array {
  const info = inspect(value);
  if (!isNumeric(info.dtype)) {
    const what = info.shape.length === 0 ? show(value) : `an array of ${info.dtype}`;
    throw new CommandError(`${name}: ${what} is not a number or an array of ${n} numbers`);
  }
  const one = info.shape.length === 0;
  if (!one && !sameShape(info.shape, n)) {
    throw new CommandError(
      `${name}: an array of shape ${shapeText(info.shape)} is not a number or ` + `an array of shape (${n},)`,
    );
  }
  const arr = new Float64Array(n); // a copy: the caller's array is never kept
  if (one) arr.fill(info.flat[0] as number);
  else for (let i = 0; i < n; i++) arr[i] = info.flat[i] as number;
  const where = (i: number) => (one ? name : `${name}[${i}]`);
  for (let i = 0; i < n; i++) {
    if (!Number.isFinite(arr[i]))
      throw new CommandError(`${where(i)}: ${show(arr[i])} is not a finite number`);
  }
  for (let i = 0; i < n; i++) {
    const x = arr[i];
    if (x < lo || (hiOpen ? x >= hi : x > hi)) {
      const interval = `[${show(lo)}, ${show(hi)}` + (hiOpen ? ")" : "]");
      throw new CommandError(`${where(i)}: ${show(x)} is outside ${interval}` + (unit ? ` ${unit}` : ""));
    }
  }
  return arr;
}

/** `value` (one integer or an array of `n`) as seeds, each checked to be a 32-bit unsigned integer. */
function seedsOf(value: unknown, n: number): Float64Array {
  const bounds = "an integer in [0, 4294967295]";
  if ((typeof value === "number" && Number.isInteger(value)) || typeof value === "bigint") {
    const v = Number(value);
    if (!(0 <= v && v <= 0xffffffff)) throw new CommandError(`seeds: ${show(v)} is not ${bounds}`);
    return new Float64Array(n).fill(v);
  }
  const info = inspect(value);
  if (info.shape.length === 0 || !isInteger(info.dtype)) {
    const what = info.shape.length === 0 ? show(value) : `an array of ${info.dtype}`;
    throw new CommandError(`seeds: ${what} is not ${bounds} or an array of ${n} of them`);
  }
  if (!sameShape(info.shape, n)) {
    throw new CommandError(
      `seeds: an array of shape ${shapeText(info.shape)} is not an integer or ` + `an array of shape (${n},)`,
    );
  }
  const out = Float64Array.from(info.flat as number[]);
  for (let i = 0; i < n; i++) {
    if (!(0 <= out[i] && out[i] <= 0xffffffff))
      throw new CommandError(`seeds[${i}]: ${show(out[i])} is not ${bounds}`);
  }
  return out;
}

function checkDepths(value: unknown, n: number, isDefault: boolean): [Float64Array, Float64Array] {
  const info = inspect(value);
  if (!isNumeric(info.dtype)) {
    throw new CommandError(
      `depths: expected a pair (lo, hi) or an array of shape (${n}, 2), ` +
        `not ${info.shape.length === 0 ? show(value) : "an array of " + info.dtype}`,
    );
  }
  let pair: boolean;
  if (sameShape(info.shape, 2)) pair = true;
  else if (sameShape(info.shape, n, 2)) pair = false;
  else {
    throw new CommandError(
      `depths: an array of shape ${shapeText(info.shape)} is not a pair (lo, hi) ` + `or of shape (${n}, 2)`,
    );
  }
  const flat = info.flat as number[];
  const lo = new Float64Array(n);
  const hi = new Float64Array(n);
  for (let i = 0; i < n; i++) {
    lo[i] = pair ? flat[0] : flat[2 * i];
    hi[i] = pair ? flat[1] : flat[2 * i + 1];
  }
  const where = (i: number, j?: number) => {
    const base = pair ? "depths" : `depths[${i}]`;
    return j === undefined ? base : `${base}[${j}]`;
  };
  [lo, hi].forEach((col, j) => {
    for (let i = 0; i < n; i++) {
      if (!Number.isFinite(col[i]))
        throw new CommandError(`${where(i, j)}: ${show(col[i])} is not a finite number`);
    }
    for (let i = 0; i < n; i++) {
      if (col[i] < 0.0 || col[i] > 1.0)
        throw new CommandError(`${where(i, j)}: ${show(col[i])} is outside [0, 1]`);
    }
  });
  if (!isDefault) {
    // a layer's own depth may be flat (a keyframe cycle of equal volumes)
    for (let i = 0; i < n; i++) {
      if (!(lo[i] < hi[i])) {
        throw new CommandError(`${where(i)}: [${show(lo[i])}, ${show(hi[i])}] must rise (low < high)`);
      }
    }
  }
  return [lo, hi];
}

function checkPattern(pattern: unknown): asserts pattern is Pattern {
  if (!(pattern instanceof Pattern)) {
    throw new CommandError(`pattern: expected a Pattern, not ${typeName(pattern)}`);
  }
  if (pattern.layers.length !== 1) {
    throw new PatternError([
      `layers: BreatherBatch plays one looping layer; ${show(pattern.name)} ` +
        `has ${pattern.layers.length} layers (use Breather for layer stacks)`,
    ]);
  }
  const layer = pattern.layers[0];
  const cycle = layer.cycle;
  const problems: string[] = [];
  if (!(KINDS as readonly string[]).includes(cycle.kind)) {
    problems.push(
      `layers[0].cycle.kind: ${show(cycle.kind)} is not one of ` +
        KINDS.join(", ") +
        " (BreatherBatch plays breathing cycles; use Breather for holds)",
    );
  } else if (!cycle.relative) {
    problems.push(
      `layers[0].cycle.domain: ${show(cycle.domain)} is not "relative" ` +
        "(a BreatherBatch sets each breather's period from its rate)",
    );
  }
  if (layer.repeat !== INFINITE) {
    problems.push(
      `layers[0].repeat: ${show(layer.repeat)} is not "infinite" (a BreatherBatch layer loops forever)`,
    );
  }
  if (problems.length) throw new PatternError(problems);
}

/**
 * `noise(seed, 0, run, channel)` given `hash = mix32(mix32(seed ^ GOLDEN) ^ 0)` (exported for
 * the tests).
 * @internal
 */
export function noiseOf(hash: number, run: number, channel: number): number {
  return mix32(mix32(hash ^ run) ^ channel) / 2147483648.0 - 1.0;
}

function checkOut(what: string, out: Floats, need: number, per: string): void {
  if (!(out instanceof Float32Array || out instanceof Float64Array) || out.length < need) {
    throw new CommandError(
      `${what}: out must be a Float32Array or Float64Array of at least ${need} ` +
        `elements (${per}), not ${
          out instanceof Float32Array || out instanceof Float64Array ? `one of ${out.length}` : typeName(out)
        }`,
    );
  }
}

/**
 * The minimax odd polynomial of degree 17 for sin(x) on [−π/2, π/2], within 2e-19 of it:
 * sin x ≈ x + x·z·(S₀ + S₁z + … + S₇z⁷) with z = x² (S₀ one unit in the last place from the
 * fit's, so that sin(±π/2) comes out ±1 exactly).
 */
const SIN = Float64Array.of(
  -0.16666666666666663,
  0.008333333333333115,
  -0.00019841269841185962,
  2.7557319207787027e-6,
  -2.505210660664464e-8,
  1.6058927836772275e-10,
  -7.642712934980306e-13,
  2.718496439404076e-15,
);

/**
 * sin(x) for x ∈ [−π/2, π/2] by {@link SIN}'s polynomial, its coefficients given (a kernel
 * reads them into variables before its loop: as constants, V8 would materialise each one again
 * for every breather), evaluated by Estrin's scheme: the pairs are independent, so the chain of
 * dependent operations is short.
 */
function sinOf(
  x: number,
  s0: number,
  s1: number,
  s2: number,
  s3: number,
  s4: number,
  s5: number,
  s6: number,
  s7: number,
): number {
  const z = x * x;
  const z2 = z * z;
  const z4 = z2 * z2;
  const q = s0 + z * s1 + z2 * (s2 + z * s3) + z4 * (s4 + z * s5 + z2 * (s6 + z * s7));
  return x + x * (z * q);
}

/** sin(x) for x ∈ [−π/2, π/2] ({@link sinOf}). Sine cycles are its only users. */
function sinHalf(x: number): number {
  return sinOf(x, SIN[0], SIN[1], SIN[2], SIN[3], SIN[4], SIN[5], SIN[6], SIN[7]);
}

/**
 * cos(π·a) for a ∈ [0, 1], as −sin(x) with x = π(a − ½) ∈ [−π/2, π/2] by {@link sinHalf}:
 * within 5e-16 of `Math.cos(Math.PI * a)` (tested), and several times as fast in a loop
 * (`Math.cos` reduces its argument for any angle; this needs none).
 * @internal
 */
export function cosPi(a: number): number {
  return -sinHalf(Math.PI * (a - 0.5));
}

const PIECEWISE = 0; // linear, keyframe: straight between knots
const SINE = 1;
const SPLINE = 2;
const HALF_PI = 1.5707963267948966; // π/2

/**
 * `n` breathers playing one looping layer, advanced together over typed arrays (Python:
 * `BreatherBatch(pattern, n, rates=, depths=, seeds=, phases=, balance=)`).
 *
 * Breather `i` at batch time t plays as a `Breather` of that layer, rate, depth and seed at time
 * t + phase_i·D_i, D_i being the length of its first run (pauses included); commands act on all
 * breathers or on those `where` selects. `update(dt)` allocates nothing (the `Breather`s of
 * breathers on their own aside); `volume(out)`,
 * `weights(out)`, `depths(out)` and `balance(out)` fill the caller's buffer.
 *
 * ```ts
 * const crowd = new BreatherBatch(affect("neutral"), 10_000, { seeds: seeds, phases: phases });
 * const w = new Float32Array(2 * crowd.n);
 * crowd.update(1 / 60);   // each frame
 * crowd.weights(w);       // [chest0, belly0, chest1, belly1, …]
 * ```
 */
export class BreatherBatch {
  /** The number of breathers (Python: `n`, `len(batch)`). */
  readonly n: number;
  /** The pattern played. */
  readonly pattern: Pattern;
  /** Its one layer. */
  readonly layer: Layer;
  private _time: number;
  private readonly _shape: Shape; // the cycle, compiled to arrays
  private readonly _peak: number;
  private readonly _s0: number;
  private readonly _pauseIn: number;
  private readonly _pauseEx: number;
  private readonly _irr: number;
  // the balance: the base (a Breather's, set by setBalance), one for all or per breather, and
  // the balance in force, the layer's when it has one, else the base (a breather starts at it):
  // one Ramp for all while every breather has the same, else per breather the ends, and the
  // glides' starts, times and lengths once some have glided (and the balances they give now)
  private _base: number;
  private _bases: Float64Array | null;
  private _ramp: Ramp | null;
  private _balances: Float64Array | null;
  private _bStart: Float64Array | null;
  private _bT0: Float64Array | null;
  private _bDur: Float64Array | null;
  private _bNow: Float64Array | null;
  private _bGliding: boolean;
  private _bUntil: number; // every balance glide has ended at this time
  // breathers given speak or blendTo, each played by a Breather of its own
  private _solos: Map<number, Breather> | null;
  private _serials: Float64Array | null; // entries a breather back from its own has made
  private readonly _w = { breathChest: 0.0, breathBelly: 0.0 }; // a solo's weights, read
  // per breather
  private readonly _seed: Uint32Array;
  private readonly _rate: Float64Array;
  private readonly _lo: Float64Array; // the depth in force (the end of a glide while one is under way)
  private readonly _hi: Float64Array;
  private readonly _start: Float64Array;
  private readonly _period: Float64Array;
  private readonly _inv: Float64Array; // 1 / period
  private readonly _end: Float64Array;
  private readonly _anchor: Float64Array;
  private readonly _span: Float64Array; // (hi − lo) · amplitude: the run's span of the depth in force
  private readonly _amp: Float64Array | null;
  private readonly _hash: Uint32Array | null;
  private readonly _runs: Uint32Array | null;
  private readonly _seg: Int32Array | null; // the knot interval last found, for cycles of > 3 knots
  // allocated when first needed
  private _pendingRate: Float64Array | null; // NaN: none
  private _pendingLo: Float64Array | null;
  private _pendingHi: Float64Array | null;
  private _glideLo: Float64Array | null; // the depth a glide starts from, when, and how long
  private _glideHi: Float64Array | null;
  private _glideT0: Float64Array | null;
  private _glideDur: Float64Array | null;
  private _nowLo: Float64Array | null; // the depth now while depths glide, and its span
  private _nowSpan: Float64Array | null;
  // the kernels' numbers (see ARGS), written here so that V8 reads them unboxed
  private readonly _args: Float64Array;
  private _gliding: boolean;
  private _glideUntil: number; // every glide has ended at this time
  // the depth found by _depthAt
  private _dlo: number;
  private _dhi: number;

  /**
   * @param pattern a Pattern of one layer that repeats `"infinite"`, with a relative cycle of
   *   kind `linear`, `sine`, `keyframe` or `spline` (e.g. `affect("panic")`).
   * @param n the number of breathers (≥ 1).
   * @param options rates, depths, seeds, phases, balance (see {@link BatchOptions}); as for a
   *   `Breather`, the layer's `balance` wins over the pattern's, which wins over `balance`.
   */
  constructor(pattern: Pattern, n: number, options: BatchOptions = {}) {
    checkPattern(pattern);
    if (typeof n !== "number" || !Number.isInteger(n) || n < 1) {
      const what = typeof n === "number" || typeof n === "boolean" ? show(n) : typeName(n);
      throw new CommandError(`n: ${what} is not a whole number ≥ 1`);
    }
    const layer = pattern.layers[0];
    const cycle = layer.cycle;
    const { rates, depths, seeds, phases } = options;
    const rate = floats("rates", rates ?? layer.rate, n, RATE_RANGE[0], RATE_RANGE[1], "breaths/min");
    const [lo, hi] = checkDepths(depths ?? layer.depth, n, depths === undefined || depths === null);
    const seed = seedsOf(seeds ?? 0, n);
    const phase = floats("phases", phases ?? 0.0, n, 0.0, 1.0, "", true);
    const balance = options.balance === undefined ? BALANCE : options.balance;
    const base = floats("balance", balance, n, 0.0, 1.0);
    let bases: Float64Array | null = inspect(balance).shape.length === 0 ? null : base;
    let one = base[0];
    if (pattern.balance !== null) {
      // the pattern's balance wins, as in Breather
      bases = null;
      one = pattern.balance;
    }
    this._base = one;
    this._bases = bases;
    let balances = bases === null ? null : bases.slice();
    if (layer.balance !== null) {
      balances = null;
      one = layer.balance;
    }

    this.n = n;
    this._time = 0.0;
    this.pattern = pattern;
    this.layer = layer;
    this._shape = compile(cycle);
    this._peak = cycle.peak;
    this._s0 = cycle.shape[0];
    this._pauseIn = cycle.postInspiratoryPause;
    this._pauseEx = cycle.postExpiratoryPause;
    this._irr = layer.irregularity;
    this._ramp = balances === null ? new Ramp(one) : null;
    this._balances = balances;
    this._bStart = this._bT0 = this._bDur = this._bNow = null;
    this._bGliding = false;
    this._bUntil = -Infinity;
    this._solos = null;
    this._serials = null;
    // per breather
    this._seed = Uint32Array.from(seed);
    this._rate = rate;
    this._lo = lo;
    this._hi = hi;
    const period = new Float64Array(n);
    for (let i = 0; i < n; i++) period[i] = 60.0 / rate[i];
    if (this._irr > 0.0) {
      const hash = new Uint32Array(n);
      const amp = new Float64Array(n);
      for (let i = 0; i < n; i++) {
        hash[i] = mix32(mix32(seed[i] ^ GOLDEN) ^ 0); // serial 0
        period[i] = period[i] * (1.0 + this._irr * noiseOf(hash[i], 0, 0));
        amp[i] = 1.0 + this._irr * noiseOf(hash[i], 0, 1);
      }
      this._hash = hash;
      this._amp = amp;
      this._runs = new Uint32Array(n).fill(1); // runs started
    } else {
      this._hash = this._runs = this._amp = null;
    }
    const start = new Float64Array(n);
    const end = new Float64Array(n);
    const p1 = this._pauseIn;
    const p2 = this._pauseEx;
    for (let i = 0; i < n; i++) {
      start[i] = -(phase[i] * (period[i] + p1 + p2));
      end[i] = start[i] + period[i] + p1 + p2;
    }
    this._start = start;
    this._period = period;
    this._inv = period.map((T) => 1.0 / T);
    this._end = end;
    this._anchor = new Float64Array(n); // the first run has no anchor
    this._seg = this._shape.inner > FEW_KNOTS ? new Int32Array(n) : null;
    this._pendingRate = this._pendingLo = this._pendingHi = null;
    this._glideLo = this._glideHi = this._glideT0 = this._glideDur = null;
    this._nowLo = this._nowSpan = null;
    this._span = new Float64Array(n);
    for (let i = 0; i < n; i++) this._respan(i);
    this._args = argsOf(this._shape);
    this._gliding = false;
    this._glideUntil = -Infinity;
    this._dlo = this._dhi = 0.0;
  }

  // ----- reading ----------------------------------------------------------------------------

  /** Seconds since the batch was made (advanced only by {@link BreatherBatch.update}). */
  get time(): number {
    return this._time;
  }

  /**
   * The rates in force (breaths/min), a copy; pending `at_cycle_end` rates excluded (for a
   * breather on its own, the rate of the layer `setRate` addresses).
   */
  get rates(): Float64Array {
    const out = this._rate.slice();
    if (this._solos !== null) for (const [i, b] of this._solos) out[i] = rated(b).rate;
    return out;
  }

  /**
   * The depth (lo, hi) in force now (mid-glide values during a glide), as Python's array of
   * shape (n, 2) in row order: `[lo0, hi0, lo1, hi1, …]`, into `out` when given.
   */
  depths<T extends Floats = Float64Array>(out?: T): T {
    const n = this.n;
    const o = (out ?? new Float64Array(2 * n)) as T;
    checkOut("depths", o, 2 * n, "2 per breather");
    const t = this._time;
    for (let i = 0; i < n; i++) {
      this._depthAt(i, t);
      o[2 * i] = this._dlo;
      o[2 * i + 1] = this._dhi;
    }
    if (this._solos !== null) {
      for (const [i, b] of this._solos) {
        const e = deep(b);
        o[2 * i] = e.low.value(t);
        o[2 * i + 1] = e.high.value(t);
      }
    }
    return o;
  }

  /** Respiratory volume ∈ [0, 1] of every breather now: `[v0, v1, …]`, into `out` when given. */
  volume<T extends Floats = Float64Array>(out?: T): T {
    const o = (out ?? new Float64Array(this.n)) as T;
    checkOut("volume", o, this.n, "1 per breather");
    this._evaluate(o, 1);
    if (this._solos !== null) for (const [i, b] of this._solos) o[i] = b.volume();
    return o;
  }

  /** Thoracic share ∈ [0, 1] of every breather now, into `out` when given. */
  balance<T extends Floats = Float64Array>(out?: T): T {
    const o = (out ?? new Float64Array(this.n)) as T;
    checkOut("balance", o, this.n, "1 per breather");
    if (this._ramp !== null) o.fill(this._ramp.value(this._time), 0, this.n);
    else o.set(this._balancesAt(this._time));
    if (this._solos !== null) for (const [i, b] of this._solos) o[i] = b.balance();
    return o;
  }

  /**
   * Morph-target weights now, each in [0, 1], into `out` when given (no allocation: the
   * per-frame way; a `Float32Array` is what a GPU buffer wants), else a new Float64Array. The
   * layout is Python's array of shape (n, 2), columns in `TARGETS` order, row after row:
   *
   * ```text
   *   index:  0        1        2        3        …  2i       2i+1     …  2n−1
   *   value:  chest₀   belly₀   chest₁   belly₁   …  chestᵢ   bellyᵢ   …  belly₍ₙ₋₁₎
   *           └ breather 0 ┘    └ breather 1 ┘       └ breather i ┘
   * ```
   */
  weights<T extends Floats = Float64Array>(out?: T): T {
    const o = (out ?? new Float64Array(2 * this.n)) as T;
    checkOut("weights", o, 2 * this.n, "2 per breather");
    this._evaluate(o, 2);
    if (this._solos !== null) {
      const w = this._w;
      this._solos.forEach((b, i) => {
        b.weights(w);
        o[2 * i] = w.breathChest;
        o[2 * i + 1] = w.breathBelly;
      });
    }
    return o;
  }

  // ----- time -------------------------------------------------------------------------------

  /**
   * Advance every breather by `dt` ≥ 0 seconds, starting each one's next runs exactly at its
   * cycle ends (several within one `dt` if it is long). Between cycle ends this is one compare
   * per breather.
   */
  update(dt: number): void {
    if (typeof dt !== "number" || !(dt >= 0.0 && dt < Infinity)) {
      const what = typeof dt === "number" || typeof dt === "boolean" ? show(dt) : typeName(dt);
      throw new CommandError(`dt: ${what} is not a finite number of seconds ≥ 0`);
    }
    const t = this._time + dt;
    const reach = t + SNAP; // a boundary this close ahead counts as reached (MODEL §5)
    const end = this._end;
    const n = this.n;
    for (let i = 0; i < n; i++) {
      if (end[i] <= reach) this._wrap(i, reach);
    }
    this._time = t;
    if (this._gliding && t >= this._glideUntil) this._gliding = false; // every glide is over
    if (this._bGliding && t >= this._bUntil) this._bGliding = false; // every balance glide is over
    if (this._solos !== null) this._updateSolos(dt);
  }

  private _wrap(i: number, reach: number): void {
    const end = this._end;
    while (end[i] <= reach) {
      const tb = end[i];
      this._startRun(i, tb, this._volumeAt(i, tb));
    }
  }

  /** `Entry.startRun` for breather `i`, whose run ends at `tb`, anchored at `volume`. */
  private _startRun(i: number, tb: number, volume: number): void {
    const pendingRate = this._pendingRate;
    if (pendingRate !== null && pendingRate[i] === pendingRate[i]) {
      // not NaN
      this._rate[i] = pendingRate[i];
      pendingRate[i] = NaN;
    }
    const pendingLo = this._pendingLo;
    if (pendingLo !== null && pendingLo[i] === pendingLo[i]) {
      const pendingHi = this._pendingHi as Float64Array;
      this._lo[i] = pendingLo[i];
      this._hi[i] = pendingHi[i];
      pendingLo[i] = NaN;
      pendingHi[i] = NaN;
      if (this._glideDur !== null) this._glideDur[i] = 0.0; // a jump (duration 0)
    }
    let period = 60.0 / this._rate[i];
    let amp = 1.0;
    const irr = this._irr;
    if (irr > 0.0) {
      const runs = this._runs as Uint32Array;
      const hash = (this._hash as Uint32Array)[i];
      const run = runs[i];
      period *= 1.0 + irr * noiseOf(hash, run, 0);
      amp = 1.0 + irr * noiseOf(hash, run, 1);
      (this._amp as Float64Array)[i] = amp;
      runs[i] = run + 1; // wraps modulo 2³², as numpy's uint32
    }
    this._start[i] = tb;
    this._period[i] = period;
    this._inv[i] = 1.0 / period;
    this._end[i] = tb + period + this._pauseIn + this._pauseEx; // this order, exactly
    this._respan(i);
    this._depthAt(i, tb);
    let span = this._dhi - this._dlo;
    if (irr > 0.0) span *= amp;
    this._anchor[i] = volume - (this._dlo + span * this._s0);
  }

  // ----- commands ---------------------------------------------------------------------------

  /**
   * Set the rate (breaths/min, [1, 120]) of every breather, or of those `where` selects
   * (`rates`: one number or one per selected breather). Python: `set_rate`.
   *
   * `at_cycle_end` (default): each breather's next run uses it. `immediate`: the run under way
   * is re-timed now keeping its position (τ, or the time spent in a pause) and its
   * irregularity, so the volume does not jump.
   */
  setRate(rates: PerBreather, transition: Transition = AT_CYCLE_END, options: WhereOption = {}): void {
    const sel = this._selection(options.where);
    const m = sel === null ? this.n : sel.length;
    const rate = floats("rates", rates, m, RATE_RANGE[0], RATE_RANGE[1], "breaths/min");
    checkTransition(transition);
    this._forward(sel, (b, j) => b.setRate(rate[j], transition));
    if (transition === AT_CYCLE_END) {
      const pending = this._pendingRate ?? (this._pendingRate = new Float64Array(this.n).fill(NaN));
      for (let j = 0; j < m; j++) pending[sel === null ? j : sel[j]] = rate[j];
      return;
    }
    const t = this._time;
    const p1 = this._pauseIn;
    const p2 = this._pauseEx;
    const peak = this._peak;
    for (let j = 0; j < m; j++) {
      const i = sel === null ? j : sel[j];
      if (this._pendingRate !== null) this._pendingRate[i] = NaN;
      const T = this._period[i];
      const factor = T / (60.0 / this._rate[i]); // keeps this breath's irregularity
      const next = (60.0 / rate[j]) * factor;
      const x = t - this._start[i];
      const xp = T * peak;
      let x2: number;
      if (x < xp) x2 = (x * next) / T;
      else if (x < xp + p1) x2 = next * peak + (x - xp);
      else if (x < T + p1) x2 = ((x - p1) * next) / T + p1;
      else x2 = next + p1 + (x - T - p1);
      const start = t - x2;
      this._start[i] = start;
      this._period[i] = next;
      this._inv[i] = 1.0 / next;
      this._end[i] = start + next + p1 + p2;
      this._rate[i] = rate[j];
    }
    this._park();
  }

  /** The glide arrays ready for a new glide: made on the first one, cleared when every other has ended. */
  private _startGliding(): void {
    if (this._gliding) return;
    if (this._glideDur === null) {
      this._glideLo = new Float64Array(this.n);
      this._glideHi = new Float64Array(this.n);
      this._glideT0 = new Float64Array(this.n);
      this._glideDur = new Float64Array(this.n);
    } else {
      this._glideDur.fill(0.0);
    }
    this._gliding = true;
  }

  /**
   * Set the depth (lo, hi), 0 ≤ lo < hi ≤ 1, of every breather or of those `where` selects
   * (one number each, or one per selected breather). Python: `set_depth`.
   *
   * `at_cycle_end` (default): from each breather's next run. `immediate`: lo and hi glide from
   * their values now along smoothstep over `ramp` seconds ([0.05, 60]).
   */
  setDepth(
    low: PerBreather,
    high: PerBreather,
    transition: Transition = AT_CYCLE_END,
    ramp: number = DEPTH_RAMP,
    options: WhereOption = {},
  ): void {
    const sel = this._selection(options.where);
    const m = sel === null ? this.n : sel.length;
    const lo = floats("low", low, m, 0.0, 1.0);
    const hi = floats("high", high, m, 0.0, 1.0);
    for (let j = 0; j < m; j++) {
      if (!(lo[j] < hi[j])) {
        const both = inspect(low).shape.length === 0 && inspect(high).shape.length === 0;
        throw new CommandError(
          `${both ? "depth" : `depth[${j}]`}: [${show(lo[j])}, ${show(hi[j])}] must rise ` + "(low < high)",
        );
      }
    }
    ramp = checkNumber("ramp", ramp, RAMP_RANGE[0], RAMP_RANGE[1], "s");
    checkTransition(transition);
    const glideFor = ramp;
    this._forward(sel, (b, j) => b.setDepth(lo[j], hi[j], transition, glideFor));
    if (transition === AT_CYCLE_END) {
      if (this._pendingLo === null) {
        this._pendingLo = new Float64Array(this.n).fill(NaN);
        this._pendingHi = new Float64Array(this.n).fill(NaN);
      }
      const pendingHi = this._pendingHi as Float64Array;
      for (let j = 0; j < m; j++) {
        const i = sel === null ? j : sel[j];
        this._pendingLo[i] = lo[j];
        pendingHi[i] = hi[j];
      }
      return;
    }
    const t = this._time;
    this._startGliding();
    const glideLo = this._glideLo as Float64Array;
    const glideHi = this._glideHi as Float64Array;
    const glideT0 = this._glideT0 as Float64Array;
    const glideDur = this._glideDur as Float64Array;
    for (let j = 0; j < m; j++) {
      const i = sel === null ? j : sel[j];
      if (this._pendingLo !== null) {
        this._pendingLo[i] = NaN;
        (this._pendingHi as Float64Array)[i] = NaN;
      }
      this._depthAt(i, t);
      glideLo[i] = this._dlo;
      glideHi[i] = this._dhi;
      glideT0[i] = t;
      glideDur[i] = ramp;
      this._lo[i] = lo[j];
      this._hi[i] = hi[j];
      this._respan(i);
    }
    this._glideUntil = Math.max(this._glideUntil, t + ramp);
  }

  /**
   * Set the base balance (thoracic share, [0, 1]) of every breather or of those `where` selects
   * (one number, or one per selected breather), as `Breather.setBalance`: used while the layer
   * sets none, the balance glides there from its value now over `ramp` seconds ([0.05, 60]); a
   * layer's own balance stays in force. Python: `set_balance`.
   */
  setBalance(balance: PerBreather, ramp: number = BALANCE_RAMP, options: WhereOption = {}): void {
    const sel = this._selection(options.where);
    const m = sel === null ? this.n : sel.length;
    const one = inspect(balance).shape.length === 0;
    const values = one
      ? new Float64Array(m).fill(checkNumber("balance", balance, 0.0, 1.0))
      : floats("balance", balance, m, 0.0, 1.0);
    ramp = checkNumber("ramp", ramp, RAMP_RANGE[0], RAMP_RANGE[1], "s");
    const glideFor = ramp;
    this._forward(sel, (b, j) => b.setBalance(values[j], glideFor));
    const t = this._time;
    const own = this.layer.balance !== null; // the layer's balance stays in force
    if (this._ramp !== null && sel === null && one) {
      // one for all, and it stays so
      this._base = values[0];
      this._bases = null;
      if (!own && values[0] !== this._ramp.end) this._ramp.to(values[0], t, ramp);
      return;
    }
    this._perBreather();
    const bases = this._bases ?? (this._bases = new Float64Array(this.n).fill(this._base));
    const ends = this._balances as Float64Array;
    for (let j = 0; j < m; j++) {
      const i = sel === null ? j : sel[j];
      bases[i] = values[j];
      if (own || values[j] === ends[i]) continue;
      const now = this._balanceOf(i, t);
      this._bGlides();
      (this._bStart as Float64Array)[i] = now;
      (this._bT0 as Float64Array)[i] = t;
      (this._bDur as Float64Array)[i] = ramp;
      ends[i] = values[j];
      this._bUntil = Math.max(this._bUntil, t + ramp);
    }
  }

  // ----- speech and blending: a stack of its own --------------------------------------------

  /**
   * `Breather.speak` for every breather or for those `where` selects: each speaks `utterance`
   * from now (its word times count from this call), on a `Breather` of its own until the speech
   * is over (see the module's notes).
   */
  speak(utterance: Utterance, options: BatchSpeakOptions = {}): void {
    const sel = this._selection(options.where);
    if (!(utterance instanceof Utterance)) {
      throw new CommandError("speak: expected an Utterance (from load_utterance or utterance_from_text)");
    }
    const [pause, maxGroup] = checkOptions(
      options.pause === undefined ? 0.25 : options.pause,
      options.maxGroup === undefined ? null : options.maxGroup,
    );
    const m = sel === null ? this.n : sel.length;
    for (let j = 0; j < m; j++) this._own(sel === null ? j : sel[j]).speak(utterance, { pause, maxGroup });
  }

  /**
   * `Breather.blendTo` for every breather or for those `where` selects: each moves to
   * `pattern`'s breathing (one linear or sine layer) over `seconds` ∈ [0.05, 600] from the end
   * of its breath under way, on a `Breather` of its own from now on. Python: `blend_to`.
   */
  blendTo(pattern: Pattern, seconds: number, options: WhereOption = {}): void {
    const sel = this._selection(options.where);
    if (!(pattern instanceof Pattern)) throw new CommandError("blend_to: expected a Pattern");
    seconds = checkNumber("seconds", seconds, BLEND_RANGE[0], BLEND_RANGE[1], "s");
    blendTarget(pattern);
    const m = sel === null ? this.n : sel.length;
    for (let j = 0; j < m; j++) this._own(sel === null ? j : sel[j]).blendTo(pattern, seconds);
  }

  /** Give `command(breather, j)` to every selected breather on its own (j: its place in the selection). */
  private _forward(sel: Int32Array | null, command: (b: Breather, j: number) => void): void {
    const solos = this._solos;
    if (solos === null) return;
    if (sel === null) {
      for (const [i, b] of solos) command(b, i);
      return;
    }
    for (let j = 0; j < sel.length; j++) {
      const b = solos.get(sel[j]);
      if (b !== undefined) command(b, j);
    }
  }

  /** Keep the breathers on their own out of the arrays' cycle ends. */
  private _park(): void {
    if (this._solos !== null) for (const i of this._solos.keys()) this._end[i] = Infinity;
  }

  /** Breather `i` on a Breather of its own (made from its state now, if not yet). */
  private _own(i: number): Breather {
    const solos = this._solos ?? (this._solos = new Map());
    const found = solos.get(i);
    if (found !== undefined) return found;
    const t = this._time;
    const solo = new Breather(this.pattern, { seed: this._seed[i] });
    const s = inside(solo);
    s._emit = () => {}; // the batch keeps no events
    solo.drainEvents();
    const entry = s._stack[0];
    entry.rate = this._rate[i];
    const lo = this._lo[i];
    const hi = this._hi[i];
    const dur = this._glideDur;
    if (this._gliding && dur !== null && dur[i] > 0.0 && t < (this._glideT0 as Float64Array)[i] + dur[i]) {
      const t0 = (this._glideT0 as Float64Array)[i];
      setRamp(entry.low, (this._glideLo as Float64Array)[i], lo, t0, dur[i]);
      setRamp(entry.high, (this._glideHi as Float64Array)[i], hi, t0, dur[i]);
    } else {
      setRamp(entry.low, lo, lo, t, 0.0);
      setRamp(entry.high, hi, hi, t, 0.0);
    }
    const pendingRate = this._pendingRate;
    if (pendingRate !== null && pendingRate[i] === pendingRate[i]) entry.pendingRate = pendingRate[i];
    const pendingLo = this._pendingLo;
    if (pendingLo !== null && pendingLo[i] === pendingLo[i]) {
      entry.pendingDepth = Object.freeze([pendingLo[i], (this._pendingHi as Float64Array)[i]] as [
        number,
        number,
      ]);
    }
    let amp = 1.0;
    if (this._irr > 0.0) {
      entry.runs = (this._runs as Uint32Array)[i];
      amp = (this._amp as Float64Array)[i];
    }
    const run = new Run(this.layer.cycle, this._start[i], this._period[i], amp);
    run.anchor = this._anchor[i];
    run.peakPending = run.peakPending && run.peakTime > t;
    entry.run = run;
    s._time = t;
    s._next = run.nextTime;
    if (this._serials !== null) s._serial = this._serials[i]; // (the noise of a blend's entry depends on it)
    s._baseBalance = this._bases === null ? this._base : this._bases[i];
    if (this._ramp !== null) {
      const r = this._ramp;
      setRamp(s._balance, r.start, r.end, r.t0, r.duration);
    } else {
      const end = (this._balances as Float64Array)[i];
      const bDur = this._bDur;
      if (this._bGliding && bDur !== null && bDur[i] > 0.0 && t < (this._bT0 as Float64Array)[i] + bDur[i]) {
        setRamp(s._balance, (this._bStart as Float64Array)[i], end, (this._bT0 as Float64Array)[i], bDur[i]);
      } else {
        setRamp(s._balance, end, end, t, 0.0);
      }
    }
    solos.set(i, solo);
    this._end[i] = Infinity;
    return solo;
  }

  private _updateSolos(dt: number): void {
    const solos = this._solos as Map<number, Breather>;
    solos.forEach((solo, i) => {
      let left = dt;
      while (left > MAX_DT) {
        // a batch's update may be longer than a Breather's
        solo.update(MAX_DT);
        left -= MAX_DT;
      }
      solo.update(left);
      const s = inside(solo);
      // (deleting the entry being visited is safe in a Map's forEach)
      if (s._stack.length === 1 && s._stack[0].serial === 0 && s._queue.length === 0) this._back(i, solo);
    });
    if (solos.size === 0) this._solos = null;
  }

  /** Breather `i` from its own Breather back into the arrays (it plays the batch's layer, entry 0, nothing queued). */
  private _back(i: number, solo: Breather): void {
    const t = this._time;
    const s = inside(solo);
    const entry = s._stack[0];
    const run = entry.run as Run;
    this._rate[i] = entry.rate;
    this._start[i] = run.start;
    this._period[i] = run.period;
    this._inv[i] = 1.0 / run.period;
    this._end[i] = run.end;
    this._anchor[i] = run.anchor;
    if (this._irr > 0.0) {
      (this._runs as Uint32Array)[i] = entry.runs >>> 0;
      (this._amp as Float64Array)[i] = run.amp;
    }
    if (entry.pendingRate !== null || this._pendingRate !== null) {
      const pending = this._pendingRate ?? (this._pendingRate = new Float64Array(this.n).fill(NaN));
      pending[i] = entry.pendingRate ?? NaN;
    }
    if (entry.pendingDepth !== null || this._pendingLo !== null) {
      if (this._pendingLo === null) {
        this._pendingLo = new Float64Array(this.n).fill(NaN);
        this._pendingHi = new Float64Array(this.n).fill(NaN);
      }
      this._pendingLo[i] = entry.pendingDepth === null ? NaN : entry.pendingDepth[0];
      (this._pendingHi as Float64Array)[i] = entry.pendingDepth === null ? NaN : entry.pendingDepth[1];
    }
    const low = entry.low;
    const high = entry.high;
    this._lo[i] = low.end;
    this._hi[i] = high.end;
    if (low.duration > 0.0 && t < low.t0 + low.duration) {
      this._startGliding();
      (this._glideLo as Float64Array)[i] = low.start;
      (this._glideHi as Float64Array)[i] = high.start;
      (this._glideT0 as Float64Array)[i] = low.t0;
      (this._glideDur as Float64Array)[i] = low.duration;
      this._glideUntil = Math.max(this._glideUntil, low.t0 + low.duration);
    } else if (this._glideDur !== null) {
      this._glideDur[i] = 0.0;
    }
    this._respan(i);
    const r = s._balance;
    const ramp = this._ramp;
    const same =
      ramp !== null &&
      this._bases === null &&
      r.start === ramp.start &&
      r.end === ramp.end &&
      r.t0 === ramp.t0 &&
      r.duration === ramp.duration &&
      s._baseBalance === this._base;
    if (!same) {
      this._perBreather();
      const bases = this._bases ?? (this._bases = new Float64Array(this.n).fill(this._base));
      bases[i] = s._baseBalance;
      (this._balances as Float64Array)[i] = r.end;
      if (r.duration > 0.0 && t < r.t0 + r.duration) {
        this._bGlides();
        (this._bStart as Float64Array)[i] = r.start;
        (this._bT0 as Float64Array)[i] = r.t0;
        (this._bDur as Float64Array)[i] = r.duration;
        this._bUntil = Math.max(this._bUntil, r.t0 + r.duration);
      } else if (this._bDur !== null) {
        this._bDur[i] = 0.0;
      }
    }
    const serials = this._serials ?? (this._serials = new Float64Array(this.n).fill(1));
    serials[i] = s._serial;
    (this._solos as Map<number, Breather>).delete(i);
  }

  // ----- internals --------------------------------------------------------------------------

  /** From one balance Ramp for all to per-breather arrays (the same values). */
  private _perBreather(): void {
    const r = this._ramp;
    if (r === null) return;
    this._ramp = null;
    this._balances = new Float64Array(this.n).fill(r.end);
    if (r.duration > 0.0 && this._time < r.t0 + r.duration) {
      this._bGlides();
      (this._bStart as Float64Array).fill(r.start);
      (this._bT0 as Float64Array).fill(r.t0);
      (this._bDur as Float64Array).fill(r.duration);
      this._bUntil = r.t0 + r.duration;
    }
  }

  /** The per-breather balance glides, allocated (and cleared when every one had ended). */
  private _bGlides(): void {
    if (this._bGliding) return;
    if (this._bDur === null) {
      this._bStart = new Float64Array(this.n);
      this._bT0 = new Float64Array(this.n);
      this._bDur = new Float64Array(this.n);
    } else {
      this._bDur.fill(0.0);
    }
    this._bGliding = true;
  }

  /** Breather `i`'s balance in force at `t` (per-breather balances; `Ramp.value`). */
  private _balanceOf(i: number, t: number): number {
    const end = (this._balances as Float64Array)[i];
    if (!this._bGliding || t >= this._bUntil) return end;
    const d = (this._bDur as Float64Array)[i];
    const t0 = (this._bT0 as Float64Array)[i];
    if (d <= 0.0 || t >= t0 + d) return end;
    const start = (this._bStart as Float64Array)[i];
    return t <= t0 ? start : glide(start, end, (t - t0) / d);
  }

  /** The per-breather balances in force at `t` (the ends, or their values now while some glide). */
  private _balancesAt(t: number): Float64Array {
    const ends = this._balances as Float64Array;
    if (!this._bGliding || t >= this._bUntil) return ends;
    const now = this._bNow ?? (this._bNow = new Float64Array(this.n));
    for (let i = 0; i < this.n; i++) now[i] = this._balanceOf(i, t);
    return now;
  }

  /** The breathers `where` selects, as indices (`null`: all). */
  private _selection(where: unknown): Int32Array | null {
    if (where === undefined || where === null) return null;
    const n = this.n;
    const info = inspect(where);
    if (info.dtype === "bool") {
      if (!sameShape(info.shape, n)) {
        throw new CommandError(`where: a mask of shape ${shapeText(info.shape)} is not of shape (${n},)`);
      }
      const picked: number[] = [];
      info.flat.forEach((x, i) => {
        if (x) picked.push(i);
      });
      return Int32Array.from(picked);
    }
    if (!isInteger(info.dtype) || info.shape.length > 1) {
      throw new CommandError(`where: expected a boolean mask of shape (${n},) or an array of indices`);
    }
    const idx = info.flat as number[];
    idx.forEach((x, i) => {
      if (x < 0 || x >= n) throw new CommandError(`where[${i}]: ${show(x)} is outside [0, ${n - 1}]`);
    });
    if (new Set(idx).size !== idx.length) throw new CommandError("where: an index appears more than once");
    return Int32Array.from(idx);
  }

  /** `_span[i]` from the depth in force and the run's amplitude. */
  private _respan(i: number): void {
    const amp = this._amp;
    const span = this._hi[i] - this._lo[i];
    this._span[i] = amp === null ? span : span * amp[i];
  }

  /** The depth (lo, hi) of breather `i` at time `t`, into `_dlo`, `_dhi` (`Ramp.value`'s glide). */
  private _depthAt(i: number, t: number): void {
    let lo = this._lo[i];
    let hi = this._hi[i];
    if (this._gliding && t < this._glideUntil) {
      const d = (this._glideDur as Float64Array)[i];
      const t0 = (this._glideT0 as Float64Array)[i];
      if (!(d <= 0.0 || t >= t0 + d)) {
        const lo0 = (this._glideLo as Float64Array)[i];
        const hi0 = (this._glideHi as Float64Array)[i];
        if (t <= t0) {
          lo = lo0;
          hi = hi0;
        } else {
          const a = (t - t0) / d;
          lo = glide(lo0, lo, a);
          hi = glide(hi0, hi, a);
        }
      }
    }
    this._dlo = lo;
    this._dhi = hi;
  }

  /** `Run.volume` of breather `i` at time `t` (the scalar twin of {@link evaluate}). */
  private _volumeAt(i: number, t: number): number {
    const { code, table, last, peak, invAnchorTau } = this._shape;
    let x = t - this._start[i];
    const p1 = this._pauseIn;
    if (p1 !== 0.0) {
      // the time spent in the post-inspiratory pause does not advance τ
      let paused = x - this._period[i] * peak;
      paused = paused < 0.0 ? 0.0 : paused > p1 ? p1 : paused;
      x -= paused;
    }
    let tau = x * this._inv[i];
    tau = tau < 0.0 ? 0.0 : tau > 1.0 ? 1.0 : tau;
    let found = 0; // #{interval starts ≤ τ}: bisect_right − 1 is the interval, clamped to the last
    let hi = last + 1;
    while (found < hi) {
      const mid = (found + hi) >>> 1;
      if (tau < table[ROW * mid]) hi = mid;
      else found = mid + 1;
    }
    const k = found > 0 ? found - 1 : 0;
    const row = ROW * k;
    const u = tau - table[row];
    let s: number;
    if (code === PIECEWISE) s = table[row + E1] * u + table[row + Y0];
    else if (code === SINE) s = table[row + E1] * sinHalf(u * table[row + E2] - HALF_PI) + table[row + Y0];
    else s = ((table[row + E3] * u + table[row + E2]) * u + table[row + E1]) * u + table[row + Y0];
    this._depthAt(i, t);
    let span = this._dhi - this._dlo;
    if (this._amp !== null) span *= this._amp[i];
    let v = span * s + this._dlo;
    const w = 0.5 - tau * (0.5 * invAnchorTau); // the anchor, decaying over the inspiration
    v += this._anchor[i] * (w + Math.abs(w));
    return v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v;
  }

  /**
   * Every breather's volume now into `out[i]` (`stride` 1), or its weights into `out[2i]`,
   * `out[2i + 1]` (`stride` 2). While depths glide, their values now are found first (one pass
   * over the glides), so that the kernel reads one depth per breather either way.
   */
  private _evaluate(out: Floats, stride: 1 | 2): void {
    const t = this._time;
    const n = this.n;
    let lo = this._lo;
    let span = this._span;
    if (this._gliding && t < this._glideUntil) {
      const nowLo = this._nowLo ?? (this._nowLo = new Float64Array(n));
      const nowSpan = this._nowSpan ?? (this._nowSpan = new Float64Array(n));
      const amp = this._amp;
      for (let i = 0; i < n; i++) {
        this._depthAt(i, t);
        nowLo[i] = this._dlo;
        nowSpan[i] = amp === null ? this._dhi - this._dlo : (this._dhi - this._dlo) * amp[i];
      }
      lo = nowLo;
      span = nowSpan;
    }
    const ramp = this._ramp;
    const b = ramp === null ? 0.5 : ramp.value(t);
    const args = this._args;
    args[A_TIME] = t;
    args[A_CHEST] = stride === 1 ? 1.0 : Math.min(1.0, 2.0 * b);
    args[A_BELLY] = stride === 1 ? 1.0 : Math.min(1.0, 2.0 * (1.0 - b));
    const shape = this._shape;
    if (stride === 2 && ramp !== null && shape.inner <= 4) {
      // the per-frame path: one kernel per kind
      const kernel = shape.code === PIECEWISE ? piecewise : shape.code === SINE ? sine : spline;
      for (let i = 0; i < n; i += CHUNK) {
        const to = Math.min(n, i + CHUNK);
        kernel(out, i, to, args, this._start, this._period, this._inv, lo, span, this._anchor, shape.table);
      }
    } else {
      const balances = stride === 1 || ramp !== null ? null : this._balancesAt(t);
      for (let i = 0; i < n; i += CHUNK) {
        evaluate(
          out,
          stride,
          i,
          Math.min(n, i + CHUNK),
          args,
          this._start,
          this._period,
          this._inv,
          lo,
          span,
          this._anchor,
          this._seg,
          shape,
          balances,
        );
      }
    }
  }
}

/** Fields of an interval's row in {@link Shape.table}. */
const TAU = 0; // τ_k, where the interval starts
const NEXT = 1; // τ_k+1, where it ends
const Y0 = 2; // the shape with u = τ − τ_k: linear Y0 + E1·u; spline Y0 + E1·u + E2·u² + E3·u³;
const E1 = 3; // sine Y0 + E1·sin(E2·u − π/2) (Y0 = s_k + Δ/2, E1 = Δ/2, E2 = π/h; Δ = s_k+1 − s_k)
const E2 = 4;
const E3 = 5;
const ROW = 8;
/** Up to this many inner knots the interval is found by counting comparisons, beyond from a cached index. */
const FEW_KNOTS = 8;

/** A cycle compiled for {@link evaluate}. */
interface Shape {
  readonly code: number;
  /** One row of {@link ROW} numbers per knot interval (one array: one check per element, not eight). */
  readonly table: Float64Array;
  readonly inner: number; // inner knots (knots − 2)
  readonly last: number; // the last interval's index
  readonly peak: number;
  readonly invAnchorTau: number; // 1 / τa
  readonly pauseIn: number;
}

function compile(cycle: Layer["cycle"]): Shape {
  const taus = cycle.taus;
  const shape = cycle.shape;
  const slopes = cycle.slopes;
  const intervals = taus.length - 1;
  const code = cycle.kind === "spline" ? SPLINE : cycle.kind === "sine" ? SINE : PIECEWISE;
  const table = new Float64Array(ROW * intervals);
  for (let k = 0; k < intervals; k++) {
    const row = ROW * k;
    const h = taus[k + 1] - taus[k];
    const inv = 1.0 / h;
    const y0 = shape[k];
    const y1 = shape[k + 1];
    table[row + TAU] = taus[k];
    table[row + NEXT] = taus[k + 1];
    if (code === SPLINE) {
      // PCHIP: the Hermite basis of MODEL §2 gathered by powers of a = u/h, then of u
      const hd0 = h * slopes[k];
      const hd1 = h * slopes[k + 1];
      table[row + Y0] = y0;
      table[row + E1] = hd0 * inv;
      table[row + E2] = (-3.0 * y0 - 2.0 * hd0 + 3.0 * y1 - hd1) * inv * inv;
      table[row + E3] = (2.0 * y0 + hd0 - 2.0 * y1 + hd1) * inv * inv * inv;
    } else if (code === SINE) {
      // y0 + Δ(1 − cos πa)/2 = y0 + Δ/2 + (Δ/2)·sin(π(a − ½))
      table[row + Y0] = y0 + 0.5 * (y1 - y0);
      table[row + E1] = 0.5 * (y1 - y0);
      table[row + E2] = Math.PI * inv;
    } else {
      table[row + Y0] = y0;
      table[row + E1] = (y1 - y0) * inv;
    }
  }
  return Object.freeze({
    code,
    table,
    inner: taus.length - 2,
    last: intervals - 1,
    peak: cycle.peak,
    invAnchorTau: 1.0 / Math.max(taus[1], cycle.peak), // MODEL §3: τa = max(τ1, τp)
    pauseIn: cycle.postInspiratoryPause,
  });
}

/** Fields of a batch's `_args`: the numbers its kernels read before their loops. */
const A_TIME = 0;
const A_CHEST = 1; // the weights' factors (1 for the volume)
const A_BELLY = 2;
const A_PEAK = 3;
const A_PAUSE = 4; // the post-inspiratory pause (s)
const A_HALF_INV_ANCHOR = 5; // 1 / (2τa)
const A_KNOT = 6; // the first four inner knots (2 past the last one: never reached)
const A_HALF_PI = 10; // π/2 (as a constant, V8 would materialise it again for every breather)
const ARGS = 11;
/**
 * The kernels take the breathers this many at a time: V8 then optimises them as functions
 * called often (a long loop in a function called a few times is optimised "on stack
 * replacement" first, and if the function deoptimises once, it may stay on that slower code).
 */
const CHUNK = 1024;

function argsOf(shape: Shape): Float64Array {
  const args = new Float64Array(ARGS);
  args[A_PEAK] = shape.peak;
  args[A_PAUSE] = shape.pauseIn;
  args[A_HALF_INV_ANCHOR] = 0.5 * shape.invAnchorTau;
  args[A_HALF_PI] = HALF_PI;
  for (let j = 0; j < 4; j++) args[A_KNOT + j] = j < shape.inner ? shape.table[ROW * (j + 1) + TAU] : 2.0;
  return args;
}

/*
 * The kernels: `Run.volume` of breathers from…to−1 at `args[A_TIME]`, times `args[A_CHEST]` and
 * `args[A_BELLY]` into `out[2i]`, `out[2i + 1]` (or into `out[i]`: {@link evaluate}, stride 1). {@link piecewise}, {@link sine} and
 * {@link spline} are the per-frame path (weights, one balance for all, up to four inner knots),
 * one function per kind, so that each loop does only its kind's work; {@link evaluate} does the
 * rest (the volume, per-breather balances, more knots).
 *
 * Written for V8's optimiser (each point measured, see js/README.md): typed arrays only,
 * no calls but `Math.abs` and the inlined {@link sinOf} (its coefficients read into variables
 * before the loop), no division (products by the
 * reciprocals of the period, per breather, and of the knot intervals, in the table's
 * coefficients), numbers read from a Float64Array before the loop (passed as arguments, V8
 * would check and unbox them again for every breather), and no branch whose outcome varies from
 * breather to breather (the phases are random, so it would be mispredicted half the time): the
 * interval is a count of comparisons turned into numbers (four at most up to four inner knots,
 * a loop up to eight; beyond, a walk from the interval found last), and the anchor's max(0, w)
 * is w' + |w'| with w' = w/2, exactly. The branches left test loop-invariant values (pause,
 * knots, layout) or nearly constant ones (the clamps, the cached interval).
 */

/** The kernel of linear and keyframe cycles (the per-frame path). */
function piecewise(
  out: Floats,
  from: number,
  to: number,
  args: Float64Array,
  start: Float64Array,
  period: Float64Array,
  inv: Float64Array,
  lo: Float64Array,
  span: Float64Array,
  anchor: Float64Array,
  table: Float64Array,
): void {
  const now = args[A_TIME];
  const ch = args[A_CHEST];
  const be = args[A_BELLY];
  const peak = args[A_PEAK];
  const pause = args[A_PAUSE];
  const halfInvAnchorTau = args[A_HALF_INV_ANCHOR];
  const knot = args[A_KNOT];
  const knot2 = args[A_KNOT + 1];
  const knot3 = args[A_KNOT + 2];
  const knot4 = args[A_KNOT + 3];
  const one = knot2 > 1.0; // one inner knot
  if (
    start.length < to ||
    period.length < to ||
    inv.length < to ||
    lo.length < to ||
    span.length < to ||
    anchor.length < to ||
    out.length < 2 * to
  )
    throw new RangeError("short arrays"); // (never; the loop runs faster after it, as measured)
  for (let i = from; i < to; i++) {
    // τ: inspiration and expiration are one straight map; the post-inspiratory pause does not advance it
    let x = now - start[i];
    if (pause !== 0.0) {
      let paused = x - period[i] * peak;
      paused = paused < 0.0 ? 0.0 : paused > pause ? pause : paused;
      x -= paused;
    }
    let tau = x * inv[i];
    tau = tau < 0.0 ? 0.0 : tau > 1.0 ? 1.0 : tau;
    // the interval k = #{inner knots ≤ τ}: bisect_right − 1, clamped
    const k = one ? +(tau >= knot) : +(tau >= knot) + +(tau >= knot2) + +(tau >= knot3) + +(tau >= knot4);
    const row = ROW * k;
    const s = table[row + E1] * (tau - table[row]) + table[row + Y0];
    // the depth and amplitude, the anchor decaying over the inspiration: anchor · max(0, 1 − τ/τa)
    const w = 0.5 - tau * halfInvAnchorTau;
    let v = span[i] * s + lo[i] + anchor[i] * (w + Math.abs(w));
    v = v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v;
    out[2 * i] = v * ch;
    out[2 * i + 1] = v * be;
  }
}

/** The kernel of sine cycles (the per-frame path): {@link piecewise} with the sine's shape. */
function sine(
  out: Floats,
  from: number,
  to: number,
  args: Float64Array,
  start: Float64Array,
  period: Float64Array,
  inv: Float64Array,
  lo: Float64Array,
  span: Float64Array,
  anchor: Float64Array,
  table: Float64Array,
): void {
  const now = args[A_TIME];
  const ch = args[A_CHEST];
  const be = args[A_BELLY];
  const peak = args[A_PEAK];
  const pause = args[A_PAUSE];
  const halfInvAnchorTau = args[A_HALF_INV_ANCHOR];
  const knot = args[A_KNOT];
  const knot2 = args[A_KNOT + 1];
  const knot3 = args[A_KNOT + 2];
  const knot4 = args[A_KNOT + 3];
  const one = knot2 > 1.0;
  const halfPi = args[A_HALF_PI];
  const s0 = SIN[0];
  const s1 = SIN[1];
  const s2 = SIN[2];
  const s3 = SIN[3];
  const s4 = SIN[4];
  const s5 = SIN[5];
  const s6 = SIN[6];
  const s7 = SIN[7];
  if (
    start.length < to ||
    period.length < to ||
    inv.length < to ||
    lo.length < to ||
    span.length < to ||
    anchor.length < to ||
    out.length < 2 * to
  )
    throw new RangeError("short arrays");
  for (let i = from; i < to; i++) {
    let x = now - start[i];
    if (pause !== 0.0) {
      let paused = x - period[i] * peak;
      paused = paused < 0.0 ? 0.0 : paused > pause ? pause : paused;
      x -= paused;
    }
    let tau = x * inv[i];
    tau = tau < 0.0 ? 0.0 : tau > 1.0 ? 1.0 : tau;
    const k = one ? +(tau >= knot) : +(tau >= knot) + +(tau >= knot2) + +(tau >= knot3) + +(tau >= knot4);
    const row = ROW * k;
    const s =
      table[row + E1] * sinOf((tau - table[row]) * table[row + E2] - halfPi, s0, s1, s2, s3, s4, s5, s6, s7) +
      table[row + Y0];
    const w = 0.5 - tau * halfInvAnchorTau;
    let v = span[i] * s + lo[i] + anchor[i] * (w + Math.abs(w));
    v = v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v;
    out[2 * i] = v * ch;
    out[2 * i + 1] = v * be;
  }
}

/** The kernel of spline cycles (the per-frame path): {@link piecewise} with the Hermite cubic. */
function spline(
  out: Floats,
  from: number,
  to: number,
  args: Float64Array,
  start: Float64Array,
  period: Float64Array,
  inv: Float64Array,
  lo: Float64Array,
  span: Float64Array,
  anchor: Float64Array,
  table: Float64Array,
): void {
  const now = args[A_TIME];
  const ch = args[A_CHEST];
  const be = args[A_BELLY];
  const peak = args[A_PEAK];
  const pause = args[A_PAUSE];
  const halfInvAnchorTau = args[A_HALF_INV_ANCHOR];
  const knot = args[A_KNOT];
  const knot2 = args[A_KNOT + 1];
  const knot3 = args[A_KNOT + 2];
  const knot4 = args[A_KNOT + 3];
  const one = knot2 > 1.0;
  if (
    start.length < to ||
    period.length < to ||
    inv.length < to ||
    lo.length < to ||
    span.length < to ||
    anchor.length < to ||
    out.length < 2 * to
  )
    throw new RangeError("short arrays");
  for (let i = from; i < to; i++) {
    let x = now - start[i];
    if (pause !== 0.0) {
      let paused = x - period[i] * peak;
      paused = paused < 0.0 ? 0.0 : paused > pause ? pause : paused;
      x -= paused;
    }
    let tau = x * inv[i];
    tau = tau < 0.0 ? 0.0 : tau > 1.0 ? 1.0 : tau;
    const k = one ? +(tau >= knot) : +(tau >= knot) + +(tau >= knot2) + +(tau >= knot3) + +(tau >= knot4);
    const row = ROW * k;
    const u = tau - table[row];
    const s = ((table[row + E3] * u + table[row + E2]) * u + table[row + E1]) * u + table[row + Y0];
    const w = 0.5 - tau * halfInvAnchorTau;
    let v = span[i] * s + lo[i] + anchor[i] * (w + Math.abs(w));
    v = v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v;
    out[2 * i] = v * ch;
    out[2 * i + 1] = v * be;
  }
}

/**
 * The kernel of every other case: the volume into `out[i]` (stride 1), or weights with
 * per-breather balances (stride 2; `balances` given), or cycles of more than four inner knots.
 */
function evaluate(
  out: Floats,
  stride: 1 | 2,
  from: number,
  to: number,
  args: Float64Array,
  start: Float64Array,
  period: Float64Array,
  inv: Float64Array,
  lo: Float64Array,
  span: Float64Array,
  anchor: Float64Array,
  seg: Int32Array | null,
  shape: Shape,
  balances: Float64Array | null,
): void {
  const { code, table, inner, last } = shape;
  const now = args[A_TIME];
  const ch = args[A_CHEST];
  const be = args[A_BELLY];
  const peak = args[A_PEAK];
  const pause = args[A_PAUSE];
  const halfInvAnchorTau = args[A_HALF_INV_ANCHOR];
  const knot = args[A_KNOT];
  const knot2 = args[A_KNOT + 1];
  const knot3 = args[A_KNOT + 2];
  const knot4 = args[A_KNOT + 3];
  const halfPi = args[A_HALF_PI];
  const s0 = SIN[0];
  const s1 = SIN[1];
  const s2 = SIN[2];
  const s3 = SIN[3];
  const s4 = SIN[4];
  const s5 = SIN[5];
  const s6 = SIN[6];
  const s7 = SIN[7];
  if (
    start.length < to ||
    period.length < to ||
    inv.length < to ||
    lo.length < to ||
    span.length < to ||
    anchor.length < to ||
    out.length < stride * to
  )
    throw new RangeError("short arrays");
  for (let i = from; i < to; i++) {
    let x = now - start[i];
    if (pause !== 0.0) {
      let paused = x - period[i] * peak;
      paused = paused < 0.0 ? 0.0 : paused > pause ? pause : paused;
      x -= paused;
    }
    let tau = x * inv[i];
    tau = tau < 0.0 ? 0.0 : tau > 1.0 ? 1.0 : tau;
    let k = 0;
    if (inner === 1) {
      k = +(tau >= knot);
    } else if (inner <= 4) {
      k = +(tau >= knot) + +(tau >= knot2) + +(tau >= knot3) + +(tau >= knot4);
    } else if (seg === null) {
      for (let j = 1; j <= inner; j++) k += +(tau >= table[ROW * j]);
    } else {
      // from the one found last time (τ moves forward within a run; a new run starts at 0)
      k = seg[i];
      while (k < last && tau >= table[ROW * k + NEXT]) k++;
      while (k > 0 && tau < table[ROW * k]) k--;
      seg[i] = k;
    }
    const row = ROW * k;
    const u = tau - table[row];
    let s: number;
    if (code === PIECEWISE) s = table[row + E1] * u + table[row + Y0];
    else if (code === SINE)
      s =
        table[row + E1] * sinOf(u * table[row + E2] - halfPi, s0, s1, s2, s3, s4, s5, s6, s7) +
        table[row + Y0];
    else s = ((table[row + E3] * u + table[row + E2]) * u + table[row + E1]) * u + table[row + Y0];
    const w = 0.5 - tau * halfInvAnchorTau;
    let v = span[i] * s + lo[i] + anchor[i] * (w + Math.abs(w));
    v = v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v;
    if (stride === 1) {
      out[i] = v;
    } else if (balances === null) {
      out[2 * i] = v * ch;
      out[2 * i + 1] = v * be;
    } else {
      const b = balances[i];
      out[2 * i] = v * Math.min(1.0, 2.0 * b);
      out[2 * i + 1] = v * Math.min(1.0, 2.0 * (1.0 - b));
    }
  }
}

/** `Ramp.value` from start to end at `a` ∈ (0, 1) of the glide (smoothstep), never past either end. */
function glide(start: number, end: number, a: number): number {
  const v = start + (end - start) * a * a * (3.0 - 2.0 * a);
  const lo = start <= end ? start : end;
  const hi = start <= end ? end : start;
  return v < lo ? lo : v > hi ? hi : v;
}
