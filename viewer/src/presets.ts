/**
 * The study's presets, installed once for the whole page: spec/affects.json and spec/study.json
 * (through the `respira` package, which ships them) and spec/faces.json (the expression presets
 * as ARKit face-unit weights; the default avatar carries the same table in its mesh extras).
 */

import {
  STATES,
  affect,
  gestures,
  loadLibrary,
  neutral,
  state as studyState,
  useLibrary,
  type Affect,
  type Face,
  type Layer,
  type Pattern,
} from "respira";
import affectsDoc from "respira/spec/affects.json";
import studyDoc from "respira/spec/study.json";

import facesDoc from "../../spec/faces.json";

useLibrary(loadLibrary(affectsDoc, studyDoc));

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
}

/** The stimulus of `name` (`neutral` or one of the 14 states); throws listing the valid names. */
export function stimulus(name: string): Stimulus {
  if (name === "neutral") {
    return {
      name,
      pattern: neutral(),
      event: null,
      duration: NEUTRAL_DURATION,
      eventTime: null,
      face: { preset: "neutral", weight: 1, timing: "constant" },
      gesture: null,
      paper: "Quiet breathing: 15 breaths per minute, 5 to 25% of maximum volume (the control condition).",
    };
  }
  if (!CHOICES.includes(name)) {
    throw new Error(`state: ${JSON.stringify(name)} is not one of ${CHOICES.join(", ")}`);
  }
  const a: Affect = studyState(name);
  const top = a.pattern.layers[0];
  const g = gestures();
  const gesture = g.has(top.name) ? top.name : null;
  return {
    name,
    pattern: affect(name),
    event: a.event,
    duration: a.duration,
    eventTime: a.eventTime,
    face: a.face,
    gesture,
    paper: a.paper,
  };
}

/** The first layer of a gesture (the one its face follows). */
export function gestureLayer(name: string): Layer | null {
  return gestures().get(name)?.[0] ?? null;
}
