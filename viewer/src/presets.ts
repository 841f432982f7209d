/**
 * The study's presets, for the whole page: the two preset sets of the `respira` package (which
 * ships their files) — `paper2010` (spec/affects.json + spec/study.json, the paper's) and
 * `respira2026` (the same with the overlay spec/presets/respira2026.json) — and spec/faces.json
 * (the expression presets as ARKit face-unit weights; the default avatar carries the same table in
 * its mesh extras).
 *
 * Both libraries are built once, when the page loads. One is in use at a time ({@link usePresets}
 * installs it with the runtime's `useLibrary`, so the runtime's `gestures()`, `state()` … and the
 * panel's commands read it); the page chooses it before it stages a stimulus (render mode: the
 * `presets` option of `stage()`; live: `?presets=` and the panel). {@link stimulus} reads a named
 * set's library directly.
 */

import {
  DEFAULT_PRESETS,
  STATES,
  loadLibrary,
  useLibrary,
  type Affect,
  type Face,
  type Layer,
  type Library,
  type Pattern,
  type PresetSet,
} from "respira";
import affectsDoc from "respira/spec/affects.json";
import respira2026 from "respira/spec/presets/respira2026.json";
import studyDoc from "respira/spec/study.json";

import facesDoc from "../../spec/faces.json";

export { DEFAULT_PRESETS, PRESET_SETS, type PresetSet } from "respira";

/** The library of each preset set. */
export const LIBRARIES: Readonly<Record<PresetSet, Library>> = Object.freeze({
  paper2010: loadLibrary(affectsDoc, studyDoc),
  respira2026: loadLibrary(affectsDoc, studyDoc, respira2026),
});

let active: PresetSet = DEFAULT_PRESETS;
useLibrary(LIBRARIES[active]);

/** Make `name` the preset set in use (the runtime's `useLibrary`); returns its library. */
export function usePresets(name: PresetSet): Library {
  active = name;
  useLibrary(LIBRARIES[name]);
  return LIBRARIES[name];
}

/** The preset set in use (paper2010 until {@link usePresets} chooses another). */
export function activePresets(): PresetSet {
  return active;
}

/** `neutral` (the control pattern) and the 14 states, in the paper's order. */
export const CHOICES: readonly string[] = Object.freeze(["neutral", ...STATES]);

/** The conditions of the study (defined once, in the runtime's library). */
export { CONDITIONS, type Condition } from "respira";

/** Seconds a `neutral` stimulus lasts (it is not one of the study's videos; as `respira curve`). */
export const NEUTRAL_DURATION = 10;

/** Expression presets: name → {ARKit unit: weight ∈ [0, 1]}. */
export type Presets = Record<string, Record<string, number>>;
export const FACES: Presets = (facesDoc as { presets: Presets }).presets;

/** The 52 ARKit face units, from the presets and the blink units idle motion uses. */
export const FACE_UNITS: readonly string[] = Object.freeze([
  ...new Set(["eyeBlinkLeft", "eyeBlinkRight", ...Object.values(FACES).flatMap((p) => Object.keys(p))]),
]);

/** The face preset that shows with each gesture (spec/study.json pairs them the same way). */
export const GESTURE_FACE: Readonly<Record<string, string>> = Object.freeze({
  sigh: "sigh",
  yawn: "yawn",
  laugh: "laughter",
  startle: "startle",
});

/** A stimulus of the study, resolved: what `stage` plays. */
export interface Stimulus {
  readonly name: string;
  readonly pattern: Pattern;
  readonly event: Pattern | null;
  readonly duration: number;
  readonly eventTime: number | null;
  readonly face: Face;
  /** The gesture the expressive pattern opens with (`sigh`, `yawn`, `laugh`), or null. */
  readonly gesture: string | null;
  readonly paper: string;
  /** Layers (by name) of the pattern or event during which the staging pauses idle motion. */
  readonly still: readonly string[];
  /** The preset set it comes from. */
  readonly presets: PresetSet;
  /** Why the set changes the state from paper2010, or null. */
  readonly change: string | null;
}

/**
 * The stimulus of `name` (`neutral` or one of the 14 states) in preset set `presets` (default: the
 * one in use); throws listing the valid names.
 */
export function stimulus(name: string, presets: PresetSet = active): Stimulus {
  const library = LIBRARIES[presets];
  if (name === "neutral") {
    return {
      name,
      pattern: library.neutral(),
      event: null,
      duration: NEUTRAL_DURATION,
      eventTime: null,
      face: { preset: "neutral", weight: 1, timing: "constant" },
      gesture: null,
      paper: "Quiet breathing: 15 breaths per minute, 5 to 25% of maximum volume (the control condition).",
      still: Object.freeze([]),
      presets,
      change: null,
    };
  }
  if (!CHOICES.includes(name)) {
    throw new Error(`state: ${JSON.stringify(name)} is not one of ${CHOICES.join(", ")}`);
  }
  const a: Affect = library.state(name);
  const top = a.pattern.layers[0];
  const gesture = library.gestures().has(top.name) ? top.name : null;
  return {
    name,
    pattern: a.pattern,
    event: a.event,
    duration: a.duration,
    eventTime: a.eventTime,
    face: a.face,
    gesture,
    paper: a.paper,
    still: a.still,
    presets,
    change: a.change,
  };
}

/** The first layer of a gesture in preset set `presets` (the one its face follows). */
export function gestureLayer(name: string, presets: PresetSet = active): Layer | null {
  return LIBRARIES[presets].gestures().get(name)?.[0] ?? null;
}
