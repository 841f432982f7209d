/**
 * Validation of raw pattern JSON: every problem, with its field path and the bad value.
 *
 * Messages are part of the spec (spec/MODEL.md §7) and identical in the Python runtime
 * (`python/src/respira/validate.py`).
 *
 * @module
 */

import { DOMAINS, KINDS, type Domain, type Kind } from "./cycle.js";
import { asDouble, show } from "./errors.js";

/** Breaths per minute. */
export const RATE_RANGE: readonly [number, number] = Object.freeze([1.0, 120.0] as [number, number]);
/** Inspiration : expiration. */
export const IE_RANGE: readonly [number, number] = Object.freeze([0.1, 10.0] as [number, number]);
/** Seconds: the longest pause. */
export const PAUSE_MAX = 30.0;
/** Seconds: the longest absolute cycle or hold. */
export const LENGTH_MAX = 60.0;
/** Seconds: the shortest absolute cycle or hold. */
export const LENGTH_MIN = 0.05;
/** The closest two keyframes may be (of the cycle, or seconds if absolute). */
export const KNOT_GAP = 0.001;
/** The largest breath-to-breath irregularity. */
export const IRREGULARITY_MAX = 0.5;
/** The largest whole `repeat`. */
export const REPEAT_MAX = 1_000_000;

/** Fields of a pattern. */
export const PATTERN_FIELDS = Object.freeze(["name", "description", "balance", "layers"]);
/** Fields of a layer. */
export const LAYER_FIELDS = Object.freeze([
  "name",
  "cycle",
  "rate",
  "depth",
  "repeat",
  "balance",
  "irregularity",
]);
/** Fields of a cycle, by kind. */
export const CYCLE_FIELDS: Readonly<Record<Kind, readonly string[]>> = Object.freeze({
  linear: ["kind", "ie_ratio", "post_inspiratory_pause", "post_expiratory_pause"],
  sine: ["kind", "ie_ratio", "post_inspiratory_pause", "post_expiratory_pause"],
  keyframe: ["kind", "domain", "keyframes", "post_inspiratory_pause", "post_expiratory_pause"],
  spline: ["kind", "domain", "keyframes", "post_inspiratory_pause", "post_expiratory_pause"],
  hold: ["kind", "duration"],
});

/** A JSON object (what Python calls a dict). */
export type RawObject = Record<string, unknown>;

/** True for a plain object (a JSON object), not an array, null or a class instance. */
export function isObject(value: unknown): value is RawObject {
  if (typeof value !== "object" || value === null || Array.isArray(value)) return false;
  const proto = Object.getPrototypeOf(value) as unknown;
  return proto === Object.prototype || proto === null;
}

/** `key in obj` for own fields only (so `"constructor"` is not a field of `{}`). */
export function has(obj: RawObject, key: string): boolean {
  return Object.prototype.hasOwnProperty.call(obj, key);
}

/** `obj.get(key)`: the own field, or `fallback`. */
export function get(obj: RawObject, key: string, fallback?: unknown): unknown {
  return has(obj, key) ? obj[key] : fallback;
}

function includes(list: readonly string[], value: unknown): boolean {
  return typeof value === "string" && list.includes(value);
}

/** Names sorted by code point, as Python's `sorted()` sorts strings. */
export function sortedNames(names: Iterable<string>): string[] {
  return [...names].sort((a, b) => {
    const ca = [...a];
    const cb = [...b];
    const n = Math.min(ca.length, cb.length);
    for (let i = 0; i < n; i++) {
      const x = ca[i].codePointAt(0) as number;
      const y = cb[i].codePointAt(0) as number;
      if (x !== y) return x - y;
    }
    return ca.length - cb.length;
  });
}

/** The path of field `key` of the object at `path` (`""` is the document itself). */
export function join(path: string, key: string): string {
  return path ? `${path}.${key}` : key;
}

/** Gesture names a layer may refer to. */
export type GestureNames = { has(name: string): boolean; keys(): Iterable<string>; readonly size: number };

/** Collects `path: message` problems. */
export class Checker {
  /** Every problem found so far, in document order. */
  readonly problems: string[] = [];

  add(path: string, message: string): void {
    this.problems.push(`${path}: ${message}`);
  }

  /** The finite number at `obj[key]` within [lo, hi] (or (lo, hi]), else a problem. */
  number(
    obj: RawObject,
    key: string,
    path: string,
    lo: number,
    hi: number,
    unit = "",
    loOpen = false,
  ): number | null {
    return this.value(obj[key], join(path, key), lo, hi, unit, loOpen);
  }

  /** `value` as a finite number within [lo, hi] (or (lo, hi]), else a problem. */
  value(value: unknown, where: string, lo: number, hi: number, unit = "", loOpen = false): number | null {
    if (typeof value !== "number") {
      this.add(where, `${show(value)} is not a number`);
      return null;
    }
    const number = asDouble(value);
    if (!Number.isFinite(number)) {
      this.add(where, `${show(value)} is not a finite number`);
      return null;
    }
    if (number < lo || number > hi || (loOpen && number === lo)) {
      const left = loOpen ? "(" : "[";
      const suffix = unit ? ` ${unit}` : "";
      this.add(where, `${show(value)} is outside ${left}${show(lo)}, ${show(hi)}]${suffix}`);
      return null;
    }
    return number;
  }

  fields(obj: RawObject, allowed: readonly string[], path: string): void {
    for (const key of Object.keys(obj)) {
      if (!allowed.includes(key)) {
        this.add(join(path, key), "unknown field (expected one of " + allowed.join(", ") + ")");
      }
    }
  }

  text(obj: RawObject, key: string, path: string): void {
    if (has(obj, key) && typeof obj[key] !== "string") {
      this.add(join(path, key), `${show(obj[key])} is not a string`);
    }
  }
}

/** Problems of a raw pattern (empty when valid). `gestures`: names a layer may refer to. */
export function checkPattern(raw: unknown, gestures: GestureNames, path = ""): string[] {
  const c = new Checker();
  const root = path || "pattern";
  if (!isObject(raw)) {
    c.add(root, `${show(raw)} is not an object`);
    return c.problems;
  }
  const prefix = path ? `${path}.` : "";
  c.fields(raw, PATTERN_FIELDS, path);
  c.text(raw, "name", path);
  c.text(raw, "description", path);
  if (has(raw, "balance")) c.number(raw, "balance", path, 0.0, 1.0);
  const layers = get(raw, "layers");
  if (!has(raw, "layers")) {
    c.add(`${prefix}layers`, "missing (a pattern needs at least one layer)");
    return c.problems;
  }
  if (!Array.isArray(layers) || layers.length === 0) {
    c.add(`${prefix}layers`, `${show(layers)} is not a non-empty list of layers`);
    return c.problems;
  }
  layers.forEach((layer: unknown, i: number) => {
    const last = i === layers.length - 1;
    checkLayer(layer, gestures, `${prefix}layers[${i}]`, c, last ? "last" : `layers[${i + 1}]`);
  });
  return c.problems;
}

/**
 * Problems of one raw layer (or `{"gesture": name}` reference).
 *
 * `place`: `null` for a layer on its own; in a pattern, `"last"` for its last layer (which must
 * repeat forever), else the label of the layer after it (which an infinite one would hide).
 */
export function checkLayer(
  raw: unknown,
  gestures: GestureNames,
  path: string,
  c: Checker | null = null,
  place: string | null = null,
): string[] {
  c = c ?? new Checker();
  if (!isObject(raw)) {
    c.add(path, `${show(raw)} is not an object`);
    return c.problems;
  }
  if (has(raw, "gesture")) {
    c.fields(raw, ["gesture"], path);
    const name = raw["gesture"];
    if (typeof name !== "string" || !gestures.has(name)) {
      const known =
        gestures.size > 0 ? "one of " + sortedNames(gestures.keys()).join(", ") : "no gestures were given";
      c.add(`${path}.gesture`, `${show(name)} is not a gesture (${known})`);
    }
    if (place === "last") {
      c.add(path, "a gesture cannot be the last layer (it ends; the last layer repeats forever)");
    }
    return c.problems;
  }
  c.fields(raw, LAYER_FIELDS, path);
  c.text(raw, "name", path);
  let kind: Kind | null;
  let domain: Domain | null;
  if (has(raw, "cycle")) {
    [kind, domain] = checkCycle(raw["cycle"], `${path}.cycle`, c);
  } else {
    c.add(`${path}.cycle`, "missing");
    [kind, domain] = [null, null];
  }
  if (has(raw, "rate")) {
    if (kind !== null && (kind === "hold" || domain === "absolute")) {
      const what = kind === "hold" ? "a hold" : "an absolute cycle (its keyframe times set the rate)";
      c.add(`${path}.rate`, `not used by ${what}`);
    } else {
      c.number(raw, "rate", path, RATE_RANGE[0], RATE_RANGE[1], "breaths/min");
    }
  }
  if (has(raw, "depth")) {
    if (kind === "hold") {
      c.add(`${path}.depth`, "not used by a hold (it keeps the volume it starts from)");
    } else {
      checkDepth(raw["depth"], `${path}.depth`, c);
    }
  }
  if (has(raw, "repeat")) {
    const rep = raw["repeat"];
    const problem = repeatProblem(rep);
    if (problem) {
      c.add(`${path}.repeat`, problem);
    } else if (place === "last" && rep !== "infinite") {
      c.add(`${path}.repeat`, `${show(rep)} ends the pattern: the last layer must repeat "infinite"`);
    } else if (place !== null && place !== "last" && rep === "infinite") {
      c.add(`${path}.repeat`, `"infinite" hides the layers after it (${place} would never play)`);
    }
  }
  if (has(raw, "balance")) c.number(raw, "balance", path, 0.0, 1.0);
  if (has(raw, "irregularity")) {
    if (kind === "hold") {
      c.add(`${path}.irregularity`, "not used by a hold");
    } else {
      c.number(raw, "irregularity", path, 0.0, IRREGULARITY_MAX);
    }
  }
  return c.problems;
}

/** What is wrong with a layer's `repeat` value (`null` when it is valid). */
export function repeatProblem(rep: unknown): string | null {
  if (rep === "infinite") return null;
  if (typeof rep !== "number") return `${show(rep)} is not a whole number or "infinite"`;
  const number = asDouble(rep);
  if (!(Number.isFinite(number) && Number.isInteger(number))) {
    return `${show(rep)} is not a whole number or "infinite"`;
  }
  if (!(1 <= rep && rep <= REPEAT_MAX)) return `${show(rep)} is outside [1, ${REPEAT_MAX}]`;
  return null;
}

export function checkDepth(value: unknown, path: string, c: Checker): void {
  if (!Array.isArray(value) || value.length !== 2) {
    c.add(path, `${show(value)} is not a [low, high] pair`);
    return;
  }
  const lo = c.value(value[0], `${path}[0]`, 0.0, 1.0);
  const hi = c.value(value[1], `${path}[1]`, 0.0, 1.0);
  if (lo !== null && hi !== null && !(lo < hi)) {
    c.add(path, `${show(value)} must rise (low < high)`);
  }
}

/** Check a raw cycle; returns its [kind, domain] when those are known. */
export function checkCycle(raw: unknown, path: string, c: Checker): [Kind | null, Domain | null] {
  if (!isObject(raw)) {
    c.add(path, `${show(raw)} is not an object`);
    return [null, null];
  }
  const kind = get(raw, "kind");
  if (!has(raw, "kind")) {
    c.add(`${path}.kind`, "missing (one of " + KINDS.join(", ") + ")");
    return [null, null];
  }
  if (!includes(KINDS, kind)) {
    c.add(`${path}.kind`, `${show(kind)} is not one of ` + KINDS.join(", "));
    return [null, null];
  }
  const k = kind as Kind;
  c.fields(raw, CYCLE_FIELDS[k], path);
  if (k === "hold") {
    if (!has(raw, "duration")) {
      c.add(`${path}.duration`, "missing (seconds)");
    } else {
      c.number(raw, "duration", path, LENGTH_MIN, LENGTH_MAX, "s");
    }
    return [k, "absolute"];
  }
  let domain: Domain | null;
  if (k === "linear" || k === "sine") {
    if (has(raw, "ie_ratio")) c.number(raw, "ie_ratio", path, IE_RANGE[0], IE_RANGE[1]);
    domain = "relative";
  } else {
    const d = get(raw, "domain", "relative");
    if (!includes(DOMAINS, d)) {
      c.add(`${path}.domain`, `${show(d)} is not one of ` + DOMAINS.join(", "));
      domain = null;
    } else {
      domain = d as Domain;
    }
    checkKeyframes(raw, path, domain, c);
  }
  for (const key of ["post_inspiratory_pause", "post_expiratory_pause"]) {
    if (has(raw, key)) c.number(raw, key, path, 0.0, PAUSE_MAX, "s");
  }
  return [k, domain];
}

export function checkKeyframes(raw: RawObject, path: string, domain: Domain | null, c: Checker): void {
  const where = `${path}.keyframes`;
  const frames = get(raw, "keyframes");
  if (!has(raw, "keyframes")) {
    c.add(where, "missing (a list of {time, volume})");
    return;
  }
  if (!Array.isArray(frames) || frames.length < 2) {
    c.add(where, `${show(frames)} is not a list of at least 2 keyframes`);
    return;
  }
  let previous: number | null = null;
  frames.forEach((frame: unknown, j: number) => {
    const fpath = `${where}[${j}]`;
    if (!isObject(frame)) {
      c.add(fpath, `${show(frame)} is not a {time, volume} object`);
      previous = null;
      return;
    }
    c.fields(frame, ["time", "volume"], fpath);
    for (const key of ["time", "volume"]) {
      if (!has(frame, key)) c.add(`${fpath}.${key}`, "missing");
    }
    let t: number | null = null;
    if (has(frame, "time")) {
      const hi = domain === "relative" ? 1.0 : LENGTH_MAX;
      t = c.number(frame, "time", fpath, 0.0, hi, domain === "relative" ? "" : "s");
    }
    if (t !== null) {
      if (j === 0 && t !== 0.0) {
        c.add(`${fpath}.time`, `${show(t)} must be 0 (a cycle starts at the onset of inspiration)`);
      }
      if (previous !== null) {
        if (t < previous) {
          c.add(`${fpath}.time`, `${show(t)} is before ${show(previous)}`);
        } else if (t === previous) {
          c.add(`${fpath}.time`, `${show(t)} repeats the time of keyframes[${j - 1}]`);
        } else if (t - previous < KNOT_GAP) {
          c.add(`${fpath}.time`, `${show(t)} is less than ${show(KNOT_GAP)} after ${show(previous)}`);
        }
      }
      if (j === frames.length - 1 && domain === "relative" && t !== 1.0) {
        c.add(`${fpath}.time`, `${show(t)} must be 1 (the end of a relative cycle)`);
      }
      if (j === frames.length - 1 && domain === "absolute" && 0.0 < t && t < LENGTH_MIN) {
        c.add(`${fpath}.time`, `${show(t)} is shorter than the shortest cycle (${show(LENGTH_MIN)} s)`);
      }
    }
    if (has(frame, "volume")) c.number(frame, "volume", fpath, 0.0, 1.0);
    previous = t;
  });
}
