/**
 * The study's presets: spec/affects.json (patterns, gestures) and spec/study.json (stimuli),
 * and the preset sets built on them.
 *
 * The two files are the `paper2010` set, the default. Another set is an overlay,
 * `spec/presets/<name>.json` (spec/MODEL.md §11): per state, what it changes (the pattern, the
 * event, the stimulus) with its reason and sources, plus gestures it replaces or adds;
 * {@link applyPresets} applies one to the two documents, and `loadLibrary(affects, study, set)`
 * loads the result. All files are the single source of truth shared with the Python runtime. The core never
 * reads files: {@link loadLibrary} validates the parsed JSON objects (a browser imports them,
 * e.g. `import affects from "respira/spec/affects.json"`), and {@link useLibrary} makes a
 * library the one that {@link affect}, {@link state}, {@link gestures}, {@link neutral},
 * {@link affects} and `Breather.gesture` use. In Node, `import … from "respira"` (or
 * `"respira/node"`) installs the bundled files on first use; see `node.ts`.
 *
 * @module
 */

import { PatternError, RespiraError, UnknownNameError, show } from "./errors.js";
import { INFINITE, loadLayer, loadPattern, type Gestures, type Layer, type Pattern } from "./pattern.js";
import { get, has, isObject, type RawObject } from "./validate.js";

/** The 14 states of the study, in the paper's order. */
export const STATES = Object.freeze([
  "excitement",
  "relaxation",
  "focus",
  "pain",
  "relief",
  "boredom",
  "anger",
  "fear",
  "panic",
  "disgust",
  "surprise",
  "startle",
  "sadness",
  "joy",
] as const);

/**
 * The study's two conditions (spec/MODEL.md §11): `control` plays the neutral pattern,
 * `expressive` the state's own. Video files are named `<state>_<condition>.mp4`.
 */
export const CONDITIONS = Object.freeze(["control", "expressive"] as const);
/** A condition of the study. */
export type Condition = (typeof CONDITIONS)[number];

/**
 * The preset sets: `paper2010` (the paper's patterns and stimuli, spec/affects.json and
 * spec/study.json; the default) and `respira2026` (spec/presets/respira2026.json: the changes the
 * evidence and the paper's discussion suggest, each with its reason and sources).
 */
export const PRESET_SETS = Object.freeze(["paper2010", "respira2026"] as const);
/** A preset set's name. */
export type PresetSet = (typeof PRESET_SETS)[number];
/** The preset set used when none is named. */
export const DEFAULT_PRESETS: PresetSet = "paper2010";

/**
 * The facial display of a stimulus: an expression preset, its weight in [0, 1], and when it
 * shows (`constant`; from the `event`; with the `gesture`'s layers).
 */
export interface Face {
  readonly preset: string;
  readonly weight: number;
  readonly timing: string;
}

/**
 * One state of the study: its expressive pattern, the pattern its eliciting event switches to
 * (immediately, at `eventTime`), and its stimulus definition. `still`: names of the pattern's or
 * event's layers during which the staging pauses idle motion (none in paper2010). `presets`: the
 * preset set it belongs to; `change`: why that set changes the state from paper2010 (`null`
 * where it does not).
 */
export class Affect {
  constructor(
    /** The state's name (`"panic"`). */
    readonly name: string,
    /** What the paper says of it. */
    readonly paper: string,
    /** The expressive pattern. */
    readonly pattern: Pattern,
    /** The pattern the eliciting event switches to, or `null`. */
    readonly event: Pattern | null,
    /** Seconds: the stimulus video's length. */
    readonly duration: number,
    /** Seconds from the start of the video to the event, or `null`. */
    readonly eventTime: number | null,
    /** The facial display. */
    readonly face: Face,
    /** Layers (by name) during which the staging pauses idle motion. */
    readonly still: readonly string[] = Object.freeze([]),
    /** The preset set this state belongs to. */
    readonly presets: string = DEFAULT_PRESETS,
    /** Why the set changes the state from paper2010, or `null`. */
    readonly change: string | null = null,
  ) {
    Object.freeze(this);
  }
}

const SET_KEYS = new Set(["$schema", "version", "name", "base", "description", "gestures", "changes"]);
const CHANGE_KEYS = new Set(["reason", "sources", "pattern", "event", "stimulus", "shows"]);
const STIMULUS_KEYS = new Set(["duration", "event_time", "face", "still"]);

/** `name` if it is one of {@link PRESET_SETS}, else an {@link UnknownNameError}. */
export function checkPresets(name: unknown): PresetSet {
  if (typeof name !== "string" || !(PRESET_SETS as readonly string[]).includes(name)) {
    throw new UnknownNameError(`presets: ${show(name)} is not one of ` + PRESET_SETS.join(", "));
  }
  return name as PresetSet;
}

function clone<T>(value: T): T {
  return JSON.parse(JSON.stringify(value)) as T;
}

/**
 * The documents of a preset set: copies of `affectsDoc` and `studyDoc` with the overlay `setDoc`
 * applied (its gestures replace or add to the base's; per state, its `pattern` and `event`
 * replace the state's, its `stimulus` fields replace the stimulus's). The overlay's shape is
 * checked first; every problem is listed in one {@link PatternError} (paths like
 * `changes.joy.stimulus.duration`).
 */
export function applyPresets(
  affectsDoc: unknown,
  studyDoc: unknown,
  setDoc: unknown,
): [RawObject, RawObject] {
  if (!isObject(setDoc)) throw new PatternError([`presets: expected an object, got ${show(setDoc)}`]);
  const problems: string[] = [];
  for (const key of Object.keys(setDoc))
    if (!SET_KEYS.has(key)) problems.push(`presets.${key}: not a field of a preset set`);
  const name = get(setDoc, "name", null);
  if (typeof name !== "string" || name === "") problems.push(`presets.name: ${show(name)} is not a name`);
  const base = get(setDoc, "base", null);
  if (base !== DEFAULT_PRESETS) problems.push(`presets.base: ${show(base)} is not ${DEFAULT_PRESETS}`);
  let extra = get(setDoc, "gestures", {});
  if (!isObject(extra)) {
    problems.push(`presets.gestures: expected an object, got ${show(extra)}`);
    extra = {};
  }
  const kept: RawObject = {};
  for (const [gesture, value] of Object.entries(extra as RawObject)) {
    if (isObject(value) && Array.isArray(get(value, "layers"))) kept[gesture] = value;
    else
      problems.push(
        `presets.gestures.${gesture}: expected an object with a list of layers, got ${show(value)}`,
      );
  }
  extra = kept;
  let changes = get(setDoc, "changes", null);
  if (!isObject(changes)) {
    problems.push(`presets.changes: expected an object, got ${show(changes)}`);
    changes = {};
  }
  const affectsOut = clone(affectsDoc) as RawObject;
  const studyOut = clone(studyDoc) as RawObject;
  Object.assign(field(affectsOut, "gestures", "affects") as RawObject, clone(extra));
  const states = field(affectsOut, "states", "affects") as RawObject;
  const stimuli = field(studyOut, "states", "study") as RawObject;
  for (const [state, change] of Object.entries(changes as RawObject)) {
    const path = `changes.${state}`;
    if (!(STATES as readonly string[]).includes(state)) {
      problems.push(`${path}: ${show(state)} is not one of ` + STATES.join(", "));
      continue;
    }
    if (!isObject(change)) {
      problems.push(`${path}: expected an object, got ${show(change)}`);
      continue;
    }
    for (const key of Object.keys(change))
      if (!CHANGE_KEYS.has(key)) problems.push(`${path}.${key}: not a field of a change`);
    const reason = get(change, "reason");
    if (typeof reason !== "string" || reason.trim() === "")
      problems.push(`${path}.reason: a change needs its reason (text)`);
    const sources = get(change, "sources");
    if (!Array.isArray(sources) || sources.length === 0 || !sources.every((x) => typeof x === "string"))
      problems.push(`${path}.sources: a change needs its sources (a list of source ids)`);
    const raw = field(states, state, "states") as RawObject;
    for (const key of ["pattern", "event"]) {
      if (!has(change, key)) continue;
      if (isObject(change[key])) raw[key] = clone(change[key]);
      else problems.push(`${path}.${key}: expected a pattern object, got ${show(change[key])}`);
    }
    const stimulus = get(change, "stimulus", {});
    if (!isObject(stimulus)) {
      problems.push(`${path}.stimulus: expected an object, got ${show(stimulus)}`);
      continue;
    }
    const stim = field(stimuli, state, "study.states") as RawObject;
    for (const [key, value] of Object.entries(stimulus)) {
      if (!STIMULUS_KEYS.has(key)) {
        problems.push(`${path}.stimulus.${key}: not a field of a stimulus`);
        continue;
      }
      const wrong = stimulusProblems(`${path}.stimulus.${key}`, key, value);
      problems.push(...wrong);
      if (wrong.length === 0) stim[key] = clone(value);
    }
  }
  if (problems.length) throw new PatternError(problems);
  return [affectsOut, studyOut];
}

const FACE_TIMINGS = ["constant", "event", "gesture"];

function isNumber(value: unknown): value is number {
  return typeof value === "number" && Number.isFinite(value);
}

/** What is wrong with one stimulus field of an overlay (study.schema.json's rules). */
function stimulusProblems(path: string, key: string, value: unknown): string[] {
  if (key === "duration" && !(isNumber(value) && value > 0 && value <= 3600))
    return [`${path}: ${show(value)} is not a length in (0, 3600] s`];
  if (key === "event_time" && !(isNumber(value) && value >= 0))
    return [`${path}: ${show(value)} is not a time ≥ 0 s`];
  if (key === "still" && !(Array.isArray(value) && value.every((x) => typeof x === "string" && x !== "")))
    return [`${path}: expected a list of layer names, got ${show(value)}`];
  if (key === "face") {
    if (!isObject(value)) return [`${path}: expected an object (preset, weight, timing), got ${show(value)}`];
    const out = Object.keys(value)
      .filter((k) => !["preset", "weight", "timing"].includes(k))
      .map((k) => `${path}.${k}: not a field of a face`);
    const preset = get(value, "preset", null);
    const weight = get(value, "weight", null);
    const timing = get(value, "timing", null);
    if (!(typeof preset === "string" && preset !== ""))
      out.push(`${path}.preset: ${show(preset)} is not a preset name`);
    if (!(isNumber(weight) && weight >= 0 && weight <= 1))
      out.push(`${path}.weight: ${show(weight)} is not a weight in [0, 1]`);
    if (!FACE_TIMINGS.includes(timing as string))
      out.push(`${path}.timing: ${show(timing)} is not one of ${FACE_TIMINGS.join(", ")}`);
    return out;
  }
  return [];
}

function checkStill(name: string, still: unknown, pattern: Pattern, event: Pattern | null): string[] {
  const path = `study.states.${name}.still`;
  if (!Array.isArray(still) || !still.every((x) => typeof x === "string"))
    return [`${path}: expected a list of layer names, got ${show(still)}`];
  const layers = new Set<string>();
  for (const p of [pattern, event]) if (p !== null) for (const layer of p.layers) layers.add(layer.name);
  return (still as string[])
    .filter((x) => !layers.has(x))
    .map((x) => `${path}: ${show(x)} names no layer of the pattern or event`);
}

function field(obj: unknown, key: string, path: string): unknown {
  if (!isObject(obj) || !has(obj, key)) {
    throw new PatternError([`${path}.${key}: missing`]);
  }
  return obj[key];
}

/** A validated preset library: gestures, the neutral pattern and the 14 affects. */
export class Library {
  private readonly _gestures: Gestures;
  private readonly _neutral: Pattern;
  private readonly _affects: ReadonlyMap<string, Affect>;
  /** The preset set's name (`paper2010` for the base files). */
  readonly presets: string;

  /** Use {@link loadLibrary}. */
  constructor(
    gestures: Gestures,
    neutral: Pattern,
    affects: ReadonlyMap<string, Affect>,
    presets: string = DEFAULT_PRESETS,
  ) {
    this._gestures = gestures;
    this._neutral = neutral;
    this._affects = affects;
    this.presets = presets;
  }

  /** The named gestures (non-respiratory movements): sigh, yawn, laugh, startle. A copy. */
  gestures(): Map<string, readonly Layer[]> {
    return new Map(this._gestures);
  }

  /** Quiet breathing, the control condition: 15 breaths/min, 5–25 % of maximum volume. */
  neutral(): Pattern {
    return this._neutral;
  }

  /** The 14 states of the study, in the paper's order. A copy. */
  affects(): Map<string, Affect> {
    return new Map(this._affects);
  }

  /** One state of the study by name; unknown names list the valid ones. */
  state(name: string): Affect {
    const found = typeof name === "string" ? this._affects.get(name) : undefined;
    if (found === undefined) {
      throw new UnknownNameError(
        `state: ${show(name)} is not one of ` + [...this._affects.keys()].join(", "),
      );
    }
    return found;
  }

  /** The expressive pattern of a state (`"neutral"` gives the control pattern). */
  affect(name: string): Pattern {
    if (name === "neutral") return this._neutral;
    const found = typeof name === "string" ? this._affects.get(name) : undefined;
    if (found === undefined) {
      throw new UnknownNameError(
        `state: ${show(name)} is not one of neutral, ` + [...this._affects.keys()].join(", "),
      );
    }
    return found.pattern;
  }
}

/**
 * Validate and compile the presets from the parsed `affects.json` and `study.json` — and, for a
 * preset set other than paper2010, its parsed overlay `spec/presets/<name>.json` (`setDoc`);
 * throws {@link PatternError} listing every problem (paths like `states.pain.pattern.layers[0]…`).
 */
export function loadLibrary(affectsDoc: unknown, studyDoc: unknown, setDoc?: unknown): Library {
  let presets: string = DEFAULT_PRESETS;
  let changes: RawObject = {};
  if (setDoc !== undefined && setDoc !== null) {
    [affectsDoc, studyDoc] = applyPresets(affectsDoc, studyDoc, setDoc);
    presets = (setDoc as RawObject)["name"] as string;
    changes = (setDoc as RawObject)["changes"] as RawObject;
  }
  const problems: string[] = [];
  const gestures = new Map<string, readonly Layer[]>();
  const broken = new Set<string>(); // gestures with problems: patterns using them are not built
  const rawGestures = field(affectsDoc, "gestures", "affects") as RawObject;
  for (const name of Object.keys(rawGestures)) {
    const before = problems.length;
    const gesture = rawGestures[name];
    const layers: Layer[] = [];
    const rawLayers = field(gesture, "layers", `gestures.${name}`) as unknown[];
    rawLayers.forEach((raw, i) => {
      const path = `gestures.${name}.layers[${i}]`;
      try {
        layers.push(...loadLayer(raw, gestures, path));
      } catch (error) {
        if (!(error instanceof PatternError)) throw error;
        problems.push(...error.problems);
      }
    });
    if (rawLayers.length === 0) {
      problems.push(`gestures.${name}.layers: a gesture needs at least one layer`);
    }
    if (layers.some((layer) => layer.repeat === INFINITE)) {
      problems.push(`gestures.${name}: a gesture must end (no layer may repeat "infinite")`);
    }
    gestures.set(name, Object.freeze(layers));
    if (problems.length > before) broken.add(name);
  }
  const neutral = loadPattern(field(affectsDoc, "neutral", "affects"), gestures, "neutral");
  const states = field(affectsDoc, "states", "affects");
  const stimuli = field(studyDoc, "states", "study");
  const affects = new Map<string, Affect>();
  for (const name of STATES) {
    const raw = field(states, name, "states") as RawObject;
    const stim = field(stimuli, name, "study.states") as RawObject;
    const uses: unknown[] = [];
    for (const key of ["pattern", "event"]) {
      const part = get(raw, key);
      const layers = isObject(part) ? get(part, "layers", []) : [];
      if (Array.isArray(layers))
        for (const layer of layers) if (isObject(layer)) uses.push(get(layer, "gesture"));
    }
    if (uses.some((u) => typeof u === "string" && broken.has(u))) continue;
    let pattern: Pattern;
    let event: Pattern | null;
    try {
      pattern = loadPattern(field(raw, "pattern", `states.${name}`), gestures, `states.${name}.pattern`);
      event = has(raw, "event") ? loadPattern(raw["event"], gestures, `states.${name}.event`) : null;
    } catch (error) {
      if (!(error instanceof PatternError)) throw error;
      problems.push(...error.problems);
      continue;
    }
    if ((event === null) !== !has(stim, "event_time")) {
      problems.push(`study.states.${name}: an event needs an event_time, and only then`);
    } else if (event !== null && !((stim["event_time"] as number) < (stim["duration"] as number))) {
      problems.push(
        `study.states.${name}.event_time: ${show(stim["event_time"])} is not before the video's ` +
          `end (${show(stim["duration"])} s)`,
      );
    }
    const face = field(stim, "face", `study.states.${name}`) as RawObject;
    const still = get(stim, "still", []);
    problems.push(...checkStill(name, still, pattern, event));
    const change = get(changes, name);
    affects.set(
      name,
      new Affect(
        name,
        field(raw, "paper", `states.${name}`) as string,
        pattern,
        event,
        field(stim, "duration", `study.states.${name}`) as number,
        get(stim, "event_time", null) as number | null,
        Object.freeze({
          preset: face["preset"] as string,
          weight: face["weight"] as number,
          timing: face["timing"] as string,
        }),
        Object.freeze(Array.isArray(still) ? [...(still as string[])] : []),
        presets,
        isObject(change) ? (change["reason"] as string) : null,
      ),
    );
  }
  if (problems.length) throw new PatternError(problems);
  return new Library(gestures, neutral, affects, presets);
}

let current: Library | null = null;
let provider: (() => Library) | null = null;
const others = new Map<string, Library | (() => Library)>();

/**
 * Make `library` the one the module functions below and `Breather.gesture` use when no preset
 * set is named. A function is called once, on first use (the Node entry installs one that reads
 * the bundled JSON files); `null` uninstalls.
 */
export function useLibrary(library: Library | (() => Library) | null): void {
  if (typeof library === "function") {
    provider = library;
    current = null;
  } else {
    current = library;
    provider = null;
  }
}

/**
 * Make `library` the one the module functions use when they are asked for the preset set
 * `presets` (`state("joy", "respira2026")`, as Python's `state(name, presets)`); a function is
 * called once, on first use (the Node entry provides every set); `null` removes it.
 */
export function providePresets(presets: PresetSet, library: Library | (() => Library) | null): void {
  checkPresets(presets);
  if (library === null) others.delete(presets);
  else others.set(presets, library);
}

/**
 * The library in use, or the one of the preset set `presets`; throws a {@link RespiraError}
 * telling how to install one.
 */
export function library(presets?: string): Library {
  if (current === null) {
    if (provider === null) {
      throw new RespiraError(
        "respira: no preset library loaded: call useLibrary(loadLibrary(affects, study)) with the " +
          'parsed respira/spec/affects.json and respira/spec/study.json (in Node, import "respira" ' +
          'or "respira/node", which load them)',
      );
    }
    current = provider();
  }
  if (presets === undefined || presets === current.presets) return current;
  checkPresets(presets);
  let found = others.get(presets);
  if (typeof found === "function") {
    found = found();
    others.set(presets, found);
  }
  if (found === undefined) {
    throw new RespiraError(
      `respira: no ${presets} library loaded: call providePresets("${presets}", loadLibrary(affects, ` +
        `study, overlay)) with the parsed respira/spec/presets/${presets}.json as the overlay (in Node, ` +
        'import "respira" or "respira/node", which provide every set)',
    );
  }
  return found;
}

/** The named gestures (non-respiratory movements) of a preset set (default: the library in use). */
export function gestures(presets?: string): Map<string, readonly Layer[]> {
  return library(presets).gestures();
}

/** Quiet breathing, the control condition: 15 breaths/min, 5–25 % of maximum volume. */
export function neutral(): Pattern {
  return library().neutral();
}

/** The 14 states of the study in a preset set (default: the library in use), in the paper's order. */
export function affects(presets?: string): Map<string, Affect> {
  return library(presets).affects();
}

/** One state of the study by name (in a preset set); unknown names list the valid ones. */
export function state(name: string, presets?: string): Affect {
  return library(presets).state(name);
}

/** The expressive pattern of a state in a preset set (`"neutral"` gives the control pattern). */
export function affect(name: string, presets?: string): Pattern {
  return library(presets).affect(name);
}
