/**
 * The study's presets: spec/affects.json (patterns, gestures) and spec/study.json (stimuli).
 *
 * Both files are the single source of truth shared with the Python runtime. The core never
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
 * (immediately, at `eventTime`), and its stimulus definition.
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
  ) {
    Object.freeze(this);
  }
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

  /** Use {@link loadLibrary}. */
  constructor(gestures: Gestures, neutral: Pattern, affects: ReadonlyMap<string, Affect>) {
    this._gestures = gestures;
    this._neutral = neutral;
    this._affects = affects;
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
 * Validate and compile the presets from the parsed `affects.json` and `study.json`; throws
 * {@link PatternError} listing every problem (paths like `states.pain.pattern.layers[0]…`).
 */
export function loadLibrary(affectsDoc: unknown, studyDoc: unknown): Library {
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
    }
    const face = field(stim, "face", `study.states.${name}`) as RawObject;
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
      ),
    );
  }
  if (problems.length) throw new PatternError(problems);
  return new Library(gestures, neutral, affects);
}

let current: Library | null = null;
let provider: (() => Library) | null = null;

/**
 * Make `library` the one the module functions below and `Breather.gesture` use. A function is
 * called once, on first use (the Node entry installs one that reads the bundled JSON files);
 * `null` uninstalls.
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

/** The library in use; throws a {@link RespiraError} telling how to install one. */
export function library(): Library {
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
  return current;
}

/** The named gestures (non-respiratory movements): sigh, yawn, laugh, startle. */
export function gestures(): Map<string, readonly Layer[]> {
  return library().gestures();
}

/** Quiet breathing, the control condition: 15 breaths/min, 5–25 % of maximum volume. */
export function neutral(): Pattern {
  return library().neutral();
}

/** The 14 states of the study, in the paper's order. */
export function affects(): Map<string, Affect> {
  return library().affects();
}

/** One state of the study by name; unknown names list the valid ones. */
export function state(name: string): Affect {
  return library().state(name);
}

/** The expressive pattern of a state (`"neutral"` gives the control pattern). */
export function affect(name: string): Pattern {
  return library().affect(name);
}
