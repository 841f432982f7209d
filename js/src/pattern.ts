/**
 * Layers and patterns: immutable data, built from validated JSON (raw → validated → compiled).
 *
 * @module
 */

import { Cycle, type Domain } from "./cycle.js";
import { PatternError, show } from "./errors.js";
import {
  Checker,
  IRREGULARITY_MAX,
  RATE_RANGE,
  REPEAT_MAX,
  checkLayer,
  checkPattern,
  get,
  has,
  type RawObject,
} from "./validate.js";

/** `repeat` of a layer that never ends (Python: `math.inf`). */
export const INFINITE = Infinity;
/** Breaths per minute. */
export const DEFAULT_RATE = 15.0;

/** Optional fields of a {@link Layer}. */
export interface LayerOptions {
  /** Shown in events and `layers` (default `"layer"`). */
  name?: string;
  /** Breaths/min for relative cycles, in [1, 120] (ignored by absolute cycles and holds); 15. */
  rate?: number;
  /**
   * [low, high] volumes in [0, 1]; the cycle's shape spans them. Default: the cycle's
   * `naturalDepth` (0.05–0.25 for linear and sine, the keyframes' own range otherwise).
   */
  depth?: readonly [number, number];
  /** Whole number ≥ 1, or {@link INFINITE}; default 1. */
  repeat?: number;
  /** Thoracic share in [0, 1] while this layer plays; `null` (default) keeps the breather's. */
  balance?: number | null;
  /** Breath-to-breath variation of period and amplitude, in [0, 0.5]; default 0. */
  irregularity?: number;
}

/** One entry of a pattern: a cycle played `repeat` times. Immutable. */
export class Layer {
  /** The cycle played. */
  readonly cycle: Cycle;
  /** Shown in events and `layers`. */
  readonly name: string;
  /** Breaths/min for relative cycles, in [1, 120] (ignored by absolute cycles and holds). */
  readonly rate: number;
  /** [low, high] volumes in [0, 1]; the cycle's shape spans them. */
  readonly depth: readonly [number, number];
  /** Whole number ≥ 1, or {@link INFINITE}. */
  readonly repeat: number;
  /** Thoracic share in [0, 1] while this layer plays; `null` keeps the breather's. */
  readonly balance: number | null;
  /** Breath-to-breath variation of period and amplitude, in [0, 0.5]. */
  readonly irregularity: number;

  /**
   * Built directly, a layer is checked like one loaded from JSON (with {@link loadLayer}):
   * throws {@link PatternError} listing every problem.
   */
  constructor(cycle: Cycle, options: LayerOptions = {}) {
    const name = options.name ?? "layer";
    const rate = options.rate ?? DEFAULT_RATE;
    const depth: unknown = options.depth ?? (cycle instanceof Cycle ? cycle.naturalDepth : undefined);
    const repeat = options.repeat ?? 1;
    const balance = options.balance ?? null;
    const irregularity = options.irregularity ?? 0.0;
    const c = new Checker();
    if (!(cycle instanceof Cycle)) c.add("cycle", `${show(cycle)} is not a Cycle`);
    if (typeof name !== "string") c.add("name", `${show(name)} is not a string`);
    c.value(rate, "rate", RATE_RANGE[0], RATE_RANGE[1], "breaths/min");
    if (!Array.isArray(depth) || depth.length !== 2) {
      c.add("depth", `${show(depth)} is not a (low, high) pair`);
    } else if (cycle instanceof Cycle && cycle.kind !== "hold") {
      const lo = c.value(depth[0], "depth[0]", 0.0, 1.0);
      const hi = c.value(depth[1], "depth[1]", 0.0, 1.0);
      const flat = Math.max(...cycle.shape) === 0.0; // e.g. flat keyframes: their depth is (v, v)
      if (lo !== null && hi !== null && !(lo < hi || (flat && lo === hi))) {
        c.add("depth", `${show([...depth])} must rise (low < high)`);
      }
    }
    if (
      repeat !== INFINITE &&
      (typeof repeat !== "number" || !Number.isInteger(repeat) || !(1 <= repeat && repeat <= REPEAT_MAX))
    ) {
      c.add("repeat", `${show(repeat)} is not a whole number in [1, ${REPEAT_MAX}] or math.inf`);
    }
    if (balance !== null) c.value(balance, "balance", 0.0, 1.0);
    c.value(irregularity, "irregularity", 0.0, IRREGULARITY_MAX);
    if (c.problems.length) throw new PatternError(c.problems);
    const pair = depth as readonly [number, number];
    this.cycle = cycle;
    this.name = name;
    this.rate = rate;
    this.depth = Object.freeze([pair[0], pair[1]] as [number, number]);
    this.repeat = repeat;
    this.balance = balance;
    this.irregularity = irregularity;
    Object.freeze(this);
  }
}

/** Optional fields of a {@link Pattern}. */
export interface PatternOptions {
  /** Default `"pattern"`. */
  name?: string;
  /** Default `""`. */
  description?: string;
  /** The breather's thoracic share in [0, 1]; `null` (default) keeps the breather's. */
  balance?: number | null;
}

/** Layers in play order (`layers[0]` plays first; the last repeats forever). Immutable. */
export class Pattern {
  /** In play order. */
  readonly layers: readonly Layer[];
  readonly name: string;
  readonly description: string;
  /** The breather's thoracic share in [0, 1]; `null` keeps the breather's. */
  readonly balance: number | null;

  /**
   * Built directly, a pattern is checked (the last layer repeats forever, no other does):
   * throws {@link PatternError} listing every problem. From JSON, use {@link loadPattern}.
   */
  constructor(layers: readonly Layer[], options: PatternOptions = {}) {
    const c = new Checker();
    if (!Array.isArray(layers) || layers.length === 0 || !layers.every((x) => x instanceof Layer)) {
      c.add("layers", "expected a non-empty tuple of Layers");
    } else {
      layers.slice(0, -1).forEach((layer, i) => {
        if (layer.repeat === INFINITE) {
          c.add(
            `layers[${i}].repeat`,
            `infinite hides the layers after it (layers[${i + 1}] would never play)`,
          );
        }
      });
      const last = layers[layers.length - 1];
      if (last.repeat !== INFINITE) {
        c.add(
          `layers[${layers.length - 1}].repeat`,
          `${show(last.repeat)} ends the pattern: the last layer must repeat forever`,
        );
      }
    }
    const balance = options.balance ?? null;
    if (balance !== null) c.value(balance, "balance", 0.0, 1.0);
    if (c.problems.length) throw new PatternError(c.problems);
    this.layers = Object.freeze([...layers]);
    this.name = options.name ?? "pattern";
    this.description = options.description ?? "";
    this.balance = options.balance ?? null;
    Object.freeze(this);
  }
}

/** Named gestures: each a finite list of layers. */
export type Gestures = ReadonlyMap<string, readonly Layer[]>;

const NO_GESTURES: Gestures = new Map();

/** Compile a validated raw cycle. */
export function buildCycle(raw: RawObject): Cycle {
  const kind = raw["kind"] as string;
  if (kind === "hold") return Cycle.hold(raw["duration"] as number);
  const pauseIn = get(raw, "post_inspiratory_pause", 0.0) as number;
  const pauseEx = get(raw, "post_expiratory_pause", 0.0) as number;
  if (kind === "linear" || kind === "sine") {
    return Cycle.periodic(kind, get(raw, "ie_ratio", 1.0) as number, pauseIn, pauseEx);
  }
  const frames = raw["keyframes"] as RawObject[];
  return Cycle.keyframes(
    kind as "keyframe" | "spline",
    get(raw, "domain", "relative") as Domain,
    frames.map((f) => f["time"] as number),
    frames.map((f) => f["volume"] as number),
    pauseIn,
    pauseEx,
  );
}

/** Compile a validated raw layer. */
export function buildLayer(raw: RawObject, defaultName: string, defaultRepeat: number): Layer {
  const cycle = buildCycle(raw["cycle"] as RawObject);
  const depth = get(raw, "depth") as [number, number] | undefined;
  const rep = get(raw, "repeat", defaultRepeat === INFINITE ? "infinite" : defaultRepeat);
  return new Layer(cycle, {
    name: get(raw, "name", defaultName) as string,
    rate: get(raw, "rate", DEFAULT_RATE) as number,
    depth: depth ? [depth[0], depth[1]] : cycle.naturalDepth,
    repeat: rep === "infinite" ? INFINITE : (rep as number),
    balance: has(raw, "balance") ? (raw["balance"] as number) : null,
    irregularity: get(raw, "irregularity", 0.0) as number,
  });
}

/**
 * Build the layers, expanding gesture references; unnamed layers are named after the pattern
 * (`panic`, or `pain[0]`, `pain[1]` when there are several).
 */
function expand(rawLayers: RawObject[], gestures: Gestures, patternName: string): Layer[] {
  const layers: Layer[] = [];
  rawLayers.forEach((raw, i) => {
    if (has(raw, "gesture")) {
      layers.push(...(gestures.get(raw["gesture"] as string) as readonly Layer[]));
    } else {
      const last = i === rawLayers.length - 1;
      const name = rawLayers.length === 1 ? patternName : `${patternName}[${i}]`;
      layers.push(buildLayer(raw, name, last ? INFINITE : 1));
    }
  });
  return layers;
}

/**
 * Validate and build a pattern; throws {@link PatternError} listing every problem.
 *
 * @param raw parsed JSON (spec/schema/pattern.schema.json).
 * @param gestures the gestures `{"gesture": name}` layers may refer to (default: none).
 * @param path where the pattern lives, prefixed to every problem's path.
 */
export function loadPattern(raw: unknown, gestures: Gestures | null = null, path = ""): Pattern {
  const g = gestures ?? NO_GESTURES;
  const problems = checkPattern(raw, g, path);
  if (problems.length) throw new PatternError(problems);
  const obj = raw as RawObject;
  const name = get(obj, "name", "pattern") as string;
  return new Pattern(expand(obj["layers"] as RawObject[], g, name), {
    name,
    description: get(obj, "description", "") as string,
    balance: has(obj, "balance") ? (obj["balance"] as number) : null,
  });
}

/**
 * Validate and build one layer (default `repeat` 1) or a gesture reference's layers; throws
 * {@link PatternError} listing every problem.
 */
export function loadLayer(raw: unknown, gestures: Gestures | null = null, path = "layer"): readonly Layer[] {
  const g = gestures ?? NO_GESTURES;
  const problems = checkLayer(raw, g, path);
  if (problems.length) throw new PatternError(problems);
  const obj = raw as RawObject;
  if (has(obj, "gesture")) return g.get(obj["gesture"] as string) as readonly Layer[];
  return [buildLayer(obj, get(obj, "name", "layer") as string, 1)];
}
